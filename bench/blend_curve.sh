#!/usr/bin/env bash
# How a model's motion follows the weight of a blend between two styles A and B: clips of A
# alone, of B alone and of blends at B's weight 0.1, 0.2, ..., 0.9 (FRAMES frames each, generation
# seed SEED), measured by `crbm evaluate` against real takes. Per weight it prints where the
# clip's root speed and pose lie on the way from A to B: from the takes' A to B (the blend
# check's positions) and from the model's own A to B (the clips of A and B alone). A model whose
# motion followed the labels linearly would sit near the weight on the own scale.
#   bench/blend_curve.sh [--frames N] [--seed S] [--steps K] [--classifier "TAKE.bvh ..."]
#                        --reference "TAKE.bvh ..." MODEL.crbm A B
# (--steps K: weights 1/K, 2/K, ..., (K-1)/K; 10 by default.) docs/quality.md gives the commands
# it was run with; the build is ./build (CRBM=... overrides).
set -euo pipefail
crbm=${CRBM:-$(dirname "$0")/../build/bin/crbm}
frames=600 seed=1 steps=10 reference="" classifier=()
while (($#)); do
  case $1 in
    --frames) frames=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --reference) reference=$2; shift 2 ;;
    --classifier) read -ra takes <<< "$(echo $2)"; classifier=(--classifier-data "${takes[@]}"); shift 2 ;;
    *) break ;;
  esac
done
[[ -n $reference && $# -eq 3 && $steps =~ ^[0-9]+$ && $steps -ge 2 ]] || {
  echo "usage: $0 [--frames N] [--seed S] [--steps K >= 2] [--classifier \"TAKES\"] --reference \"TAKES\" MODEL A B" >&2
  exit 2
}
model=$1 a=$2 b=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$crbm" generate "$model" --frames "$frames" --seed "$seed" --style "$a" -o "$work/$a.bvh" > /dev/null
"$crbm" generate "$model" --frames "$frames" --seed "$seed" --style "$b" -o "$work/$b.bvh" > /dev/null
labels=()
for ((i = 1; i < steps; ++i)); do
  w=$(awk -v i="$i" -v k="$steps" 'BEGIN { printf "%.3f", i / k }')
  wa=$(awk -v w="$w" 'BEGIN { printf "%.3f", 1 - w }')
  "$crbm" generate "$model" --frames "$frames" --seed "$seed" --blend "$a=$wa,$b=$w" -o "$work/w$w.bvh" > /dev/null
  labels+=(--style "$work/w$w.bvh=$a+$b")
done
# shellcheck disable=SC2086
report=$("$crbm" evaluate "$work" "${labels[@]}" --reference $reference "${classifier[@]}")
rows=$(sed -n "s/^blend w\([0-9.]*\)\.bvh .*: speed at \(-\{0,1\}[0-9.]*\), pose at \(-\{0,1\}[0-9.]*\) of the way from [^:]*: \([a-z ]*\); from the generated .*: speed at \(-\{0,1\}[0-9.]*\), pose at \(-\{0,1\}[0-9.]*\)$/| \1 | \2 | \3 | \5 | \6 | \4 |/p" <<< "$report")
# A clip of A or B alone that is not finite leaves no own scale: say so rather than print no rows.
[[ -n $rows ]] || { echo "$0: no blend could be placed between the model's own $a and $b:" >&2; echo "$report" >&2; exit 1; }
echo "== $model ($a to $b, generation seed $seed, $frames frames per clip; positions 0 at $a, 1 at $b)"
echo "| $b's weight | speed, takes | pose, takes | speed, own | pose, own | between the takes |"
echo "|---|---|---|---|---|---|"
echo "$rows"
