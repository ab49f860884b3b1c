#!/usr/bin/env bash
# The motion-quality check on the shared takes, at a short budget: an FCRBM trained on bandai2's
# training takes (001-004 of each style), one clip per style, measured against the validation
# takes (005) by `crbm evaluate`. It fails when the mean |speed error| or the mean skate ratio
# passes its limit, or a clip freezes or is not finite; and a 10,000-frame clip through every
# style (the long-run check) must stay finite, never freeze, and never take a joint step (relative
# to the root) over 3x the data's largest: a diverged model's steps are far beyond a walk's.
#   quality_test.sh CRBM OUT SEED MAX_SPEED_ERROR MAX_SKATE_RATIO
# The limits and the figures they came from are in docs/quality.md.
set -euo pipefail
crbm=$1 out=$2 seed=$3 max_speed=$4 max_skate=$5
data=${CRBM_DATA_DIR:-$(dirname "$0")/../../shared/data}/bandai2-walk
if [[ ! -d $data ]]; then echo "CRBM_SKIP: $data not found"; exit 0; fi
rm -rf "$out" && mkdir -p "$out/gen"
styles=(active elderly exhausted feminine masculine normal youthful)
train=() val=()
for s in "${styles[@]}"; do
  for t in 001 002 003 004; do train+=("$data/dataset-2_walk_${s}_$t.bvh"); done
  val+=("$data/dataset-2_walk_${s}_005.bvh")
done
start=$SECONDS
"$crbm" train --model fcrbm --data "${train[@]}" --hidden 150 --factors 60 --style-features 20 --init-scale 0.1 \
  --past-noise 0.3 --epochs 20 --batch 50 --seed "$seed" --quiet -o "$out/m.crbm"
for s in "${styles[@]}"; do
  "$crbm" generate "$out/m.crbm" --frames 300 --seed "$seed" --style "$s" -o "$out/gen/$s.bvh" > /dev/null
done
json=$("$crbm" evaluate "$out/gen" --reference "${val[@]}" --classifier-data "${train[@]}" --json)
"$crbm" evaluate "$out/gen" --reference "${val[@]}" --classifier-data "${train[@]}"
echo "seed $seed, $((SECONDS - start)) s"
get() { sed -n "s/.*\"$1\": \([-0-9.e]*\).*/\1/p" <<< "${json%%\"styles\"*}"; }
speed=$(get mean_abs_speed_error) skate=$(get mean_skate_ratio) freeze=$(get longest_freeze) finite=$(get finite) clips=$(get clips)
echo "mean |speed error| $speed (limit $max_speed), mean skate ratio $skate (limit $max_skate), longest freeze $freeze s, $finite/$clips finite"
awk -v s="$speed" -v k="$skate" -v f="$freeze" -v ms="$max_speed" -v mk="$max_skate" -v fin="$finite" -v n="$clips" \
  'BEGIN { exit !(s <= ms && k <= mk && f < 1 && fin == n) }' || { echo "FAIL: motion quality regressed"; exit 1; }
# The long run: 10,000 frames, the style changing every 1,400.
keys=() f=0
for s in "${styles[@]}"; do keys+=("$s@$f"); f=$((f + 1400)); done
"$crbm" generate "$out/m.crbm" --frames 10000 --seed "$seed" --transition "$(IFS=,; echo "${keys[*]}")" --crossfade 60 \
  -o "$out/long.bvh" > /dev/null
long=$("$crbm" evaluate "$out/long.bvh" --style "long.bvh=active>youthful" --reference "${val[@]}" --json)
jump=$(sed -n 's/.*"jump": \([-0-9.e]*\).*/\1/p' <<< "$long") lfreeze=$(sed -n 's/.*"transitions".*"longest_freeze": \([-0-9.e]*\).*/\1/p' <<< "$long")
echo "10,000 frames through every style: largest step ${jump}x the data's largest, longest freeze $lfreeze s"
awk -v j="$jump" -v f="$lfreeze" 'BEGIN { exit !(j != "" && j <= 3 && f < 1) }' || { echo "FAIL: the long run diverges or freezes"; exit 1; }
echo "quality_test: passed"
