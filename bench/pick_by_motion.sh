#!/usr/bin/env bash
# Choosing among checkpoints by their generated motion on validation takes. Each model generates
# one clip per style (bench/motion_quality.sh), `crbm evaluate` measures them against the
# reference takes, and this prints, per model, how many styles meet all three per-style targets:
# root speed within --speed (10%) of the style's takes, foot skate at most --skate (1.3x) theirs,
# and recognised by the classifier. The best model has the most such styles; ties go to the
# lower mean |speed error|. Use validation takes here and report on test takes afterwards.
#   bench/pick_by_motion.sh [--speed 0.10] [--skate 1.3] [--frames N] [--seed S]
#                           --classifier "TAKE.bvh ..." --reference "TAKE.bvh ..." MODEL.crbm...
# docs/quality.md gives the commands it was run with.
set -euo pipefail
here=$(dirname "$0")
speed=0.10 skate=1.3 pass=()
while (($#)); do
  case $1 in
    --speed) speed=$2; shift 2 ;;
    --skate) skate=$2; shift 2 ;;
    --frames | --seed | --classifier | --reference) pass+=("$1" "$2"); shift 2 ;;
    *) break ;;
  esac
done
(($#)) || { echo "usage: $0 [--speed F] [--skate R] [--frames N] [--seed S] --classifier \"TAKES\" --reference \"TAKES\" MODEL..." >&2; exit 2; }
best="" best_count=-1 best_speed=1e9
for model in "$@"; do
  json=$("$here/motion_quality.sh" --json "${pass[@]}" "$model" | sed -n '/^{/,$p')
  read -r count total mean failing < <(python3 -c '
import json, sys
d = json.loads(sys.argv[1]); speed = float(sys.argv[2]); skate = float(sys.argv[3])
ok = [s for s in d["styles"] if abs(s["speed_error"]) <= speed and s["skate_ratio"] <= skate and s["recognised"] == s["clips"]]
bad = [s["style"] for s in d["styles"] if s not in ok]
print(len(ok), len(d["styles"]), d["mean_abs_speed_error"], ",".join(bad) or "-")' "$json" "$speed" "$skate")
  printf '%s: %d of %d styles meet the targets (mean |speed error| %.1f%%; failing: %s)\n' \
    "$model" "$count" "$total" "$(awk -v m="$mean" 'BEGIN { print 100 * m }')" "$failing"
  if ((count > best_count)) || { ((count == best_count)) && awk -v a="$mean" -v b="$best_speed" 'BEGIN { exit !(a < b) }'; }; then
    best=$model best_count=$count best_speed=$mean
  fi
done
echo "best: $best"
