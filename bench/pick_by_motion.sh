#!/usr/bin/env bash
# Choosing among checkpoints by their generated motion on validation takes. Each model generates
# one clip per style (bench/motion_quality.sh), and `crbm evaluate` counts the styles that meet
# all three per-style targets: root speed within --speed (10%) of the style's takes, foot skate
# at most --skate (1.3x) theirs, and every clip recognised by the classifier (with --strides F,
# a fourth: the stride rate within F of the takes'; with --level-drift D, the feet's ground level
# moving at most D contact heights). The best model has
# the most such styles; ties go to the lower mean |speed error|. Use validation takes here and
# report on test takes afterwards.
#   bench/pick_by_motion.sh [--speed 0.10] [--skate 1.3] [--strides F] [--level-drift D]
#                           [--frames N] [--seed S]
#                           --classifier "TAKE.bvh ..." --reference "TAKE.bvh ..." MODEL.crbm...
# docs/quality.md gives the commands it was run with.
set -euo pipefail
here=$(dirname "$0")
pass=()
while (($#)); do
  case $1 in
    --speed) pass+=(--target-speed "$2"); shift 2 ;;
    --skate) pass+=(--target-skate "$2"); shift 2 ;;
    --strides) pass+=(--target-strides "$2"); shift 2 ;;
    --level-drift) pass+=(--target-level-drift "$2"); shift 2 ;;
    --frames | --seed | --classifier | --reference) pass+=("$1" "$2"); shift 2 ;;
    *) break ;;
  esac
done
(($#)) || { echo "usage: $0 [--speed F] [--skate R] [--strides F] [--level-drift D] [--frames N] [--seed S] --classifier \"TAKES\" --reference \"TAKES\" MODEL..." >&2; exit 2; }
best="" best_count=-1 best_speed=1e9
for model in "$@"; do
  text=$("$here/motion_quality.sh" "${pass[@]}" "$model")
  line=$(grep '^targets (' <<< "$text") || { echo "$text" >&2; exit 1; }
  count=$(sed -n 's/.*: \([0-9]*\) of [0-9]* styles meet them.*/\1/p' <<< "$line")
  speed=$(sed -n 's/.*mean |speed error| \([0-9.]*\)%.*/\1/p' <<< "$text")
  echo "$model: ${line#targets }; mean |speed error| $speed%"
  if ((count > best_count)) || { ((count == best_count)) && awk -v a="$speed" -v b="$best_speed" 'BEGIN { exit !(a < b) }'; }; then
    best=$model best_count=$count best_speed=$speed
  fi
done
echo "best: $best"
