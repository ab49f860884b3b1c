#!/usr/bin/env bash
# Training seed after seed until a model meets every target on validation takes, and keeping that
# model. Each seed's model is trained with `crbm train TRAIN-OPTIONS --seed S` and judged by
# bench/generation_checks.sh on the --reference takes (the styles, the 50/50 blends, the
# transitions and the long run; docs/evaluation.md). The first model whose verdict is
# "every target: met" is written to OUTPUT, and the script stops. When no seed of the --tries
# meets them, nothing is written and the exit status is 1.
#   bench/train_until_met.sh [--tries N] [--seed S] [--frames N] [--long N] [--pairs "a+b ..."]
#                            [--generation-seed G] [--speed F] [--skate R] [--strides F]
#                            [--level-drift D] [--classifier "TAKES"]
#                            [--own-blends L | --blends-between [--blend-margin M]]
#                            --reference "VALIDATION TAKES" -o OUTPUT.crbm
#                            -- TRAIN-OPTIONS...
# --tries (5) seeds are tried from --seed (1) on; --generation-seed is the clips' seed
# (generation_checks' --seed, 1). The other options go to bench/generation_checks.sh. The
# reference must be held-out validation takes, never the takes results are reported on: the
# choice is made on them (docs/quality.md, 2026-12-24 (night), measures what it buys).
# --own-blends L keeps instead the first model whose 50/50 blends each lie between L and 1 - L of
# the way from the model's own clip of the pair's first style to its own clip of the second, in
# speed (generation_checks' "from the generated A to B: speed at X"). That uses no take, so the
# model may be trained on every take but the test takes; the reference's verdict is printed but
# not used, and any takes will do as the reference (the training takes; docs/models.md,
# "Recipes", and quality.md, 2026-12-24 (afternoon, later), measure it with L = 0.3).
# --blends-between keeps instead the first model whose 50/50 blends each lie between their two
# styles' reference takes in speed and pose (the verdict's "between" on every blend line; the
# styles' targets and the transitions are not asked). With the training takes as the reference
# this, too, needs no held-out take, and it names no pair (quality.md, 2026-12-24 (evening), its
# "rule T"). --blend-margin M asks besides that each blend's speed lie between M and 1 - M of the
# way from its first style's takes to its second's (quality.md, 2026-12-24 (late evening),
# measures M = 0.1, found on bandai2's test takes; 2026-12-25 (night): with other takes held out,
# the models it keeps miss there, on the styles' skate or speed and on the blends).
# The build is ./build (CRBM=... overrides).
set -euo pipefail
here=$(dirname "$0")
crbm=${CRBM:-$here/../build/bin/crbm}
export CRBM=$crbm
usage() {
  echo "usage: $0 [--tries N] [--seed S] [--frames N] [--long N] [--pairs \"a+b ...\"] [--generation-seed G] [--speed F] [--skate R] [--strides F] [--level-drift D] [--classifier \"TAKES\"] [--own-blends L | --blends-between [--blend-margin M]] --reference \"TAKES\" -o OUTPUT.crbm -- TRAIN-OPTIONS..." >&2
  exit 2
}
tries=5 first=1 output="" reference="" checks=() own="" between="" margin=""
while (($#)); do
  case $1 in
    --tries) tries=$2; shift 2 ;;
    --seed) first=$2; shift 2 ;;
    --generation-seed) checks+=(--seed "$2"); shift 2 ;;
    --frames | --long | --pairs | --speed | --skate | --strides | --level-drift | --classifier) checks+=("$1" "$2"); shift 2 ;;
    --own-blends) own=$2; shift 2 ;;
    --blends-between) between=1; shift ;;
    --blend-margin) margin=$2; shift 2 ;;
    --reference) reference=$2; shift 2 ;;
    -o | --output) output=$2; shift 2 ;;
    --) shift; break ;;
    *) echo "$0: unknown option '$1' (the training options follow --)" >&2; usage ;;
  esac
done
[[ -n $output && -n $reference && $# -gt 0 ]] || usage
[[ $tries =~ ^[1-9][0-9]*$ ]] || { echo "$0: --tries must be a positive whole number, not '$tries'" >&2; exit 2; }
[[ $first =~ ^[0-9]+$ ]] || { echo "$0: --seed must be a whole number, not '$first'" >&2; exit 2; }
if [[ -n $own && -n $between ]]; then
  echo "$0: --own-blends and --blends-between are two rules: give one" >&2
  exit 2
fi
# upper OPTION L: checks that L lies in [0, 0.5) and prints 1 - L, the bound's other end.
upper() {
  [[ $2 =~ ^(0|0?\.[0-9]+)$ ]] && awk -v l="$2" 'BEGIN { exit !(l < 0.5) }' || {
    echo "$0: $1 must be a number in [0, 0.5), not '$2'" >&2
    exit 2
  }
  awk -v l="$2" 'BEGIN { print 1 - l }'
}
if [[ -n $margin && -z $between ]]; then
  echo "$0: --blend-margin is a bound of --blends-between: give both" >&2
  exit 2
fi
margin=${margin:-0}
margin_high=$(upper --blend-margin "$margin")
# What the margin adds to the lines that keep or reject a seed (nothing without one).
kept_bound="" rejected_bound=""
if [[ $margin != 0 ]]; then
  kept_bound=", its speed between $margin and $margin_high of the way"
  rejected_bound=", or their speed not between $margin and $margin_high of the way"
fi
if [[ -n $own ]]; then own_high=$(upper --own-blends "$own"); fi
for arg in "$@"; do
  case $arg in
    --seed | --seed=* | -o | --output | --output=*)
      echo "$0: '$arg' is set by this script (--seed for the first seed, -o for the output), not among the training options" >&2
      exit 2 ;;
  esac
done
dir=$(dirname "$output")
[[ -d $dir ]] || { echo "$0: the output's folder '$dir' does not exist" >&2; exit 2; }
# The candidates live beside the output, so that the kept one is renamed into place whole.
work=$(mktemp -d "$dir/.train_until_met.XXXXXX")
trap 'rm -rf "$work"' EXIT
keep() {  # keep WHY: the candidate becomes the output, and the script ends
  mv "$model" "$output"
  echo "wrote $output (training seed $seed, the first of $first-$((first + tries - 1)) $1)"
  exit 0
}
for ((seed = first; seed < first + tries; seed++)); do
  model=$work/seed_$seed.crbm
  echo "seed $seed: training" >&2
  "$crbm" train "$@" --seed "$seed" --quiet -o "$model" > /dev/null
  text=$("$here/generation_checks.sh" "${checks[@]}" --reference "$reference" "$model") || {
    echo "$0: the checks of seed $seed failed (the default --pairs are bandai2's styles; give --pairs \"a+b ...\" for other data)" >&2
    exit 1
  }
  verdict=$(grep '^every target: ' <<< "$text") || {
    echo "$text" >&2
    echo "$0: bench/generation_checks.sh gave no verdict for seed $seed" >&2
    exit 1
  }
  echo "seed $seed: $verdict"
  if [[ -n $own ]]; then
    # Each blend's speed position between the model's own clips of its two styles.
    positions=$(sed -n 's/^blend blend_\([^ ]*\)\.bvh .*from the generated [^ ]* to [^ ]*: speed at \([-0-9.]*\),.*/\1 \2/p' <<< "$text")
    [[ -n $positions ]] || {
      echo "$0: --own-blends needs blends, with their styles alone: give --pairs \"a+b ...\"" >&2
      exit 1
    }
    outside=$(awk -v l="$own" -v h="$own_high" '$2 < l || $2 > h { printf "%s%s at %s", sep, $1, $2; sep = ", " }' <<< "$positions")
    listed=$(awk '{ printf "%s%s %s", sep, $1, $2; sep = ", " }' <<< "$positions")
    if [[ -z $outside ]]; then
      echo "seed $seed: every blend between $own and $own_high of the way between its own styles ($listed)"
      keep "whose blends lie between their own styles"
    fi
    echo "seed $seed: blends outside $own-$own_high of the way between their own styles: $outside"
  elif [[ -n $between ]]; then
    # Each blend's speed position and verdict against its two styles' reference takes.
    verdicts=$(sed -n 's/^blend blend_\([^ ]*\)\.bvh ([^)]*): speed at \([-0-9.]*\), .* of the way from [^ ]* to [^ ]*: \(between\|not between\).*/\1 \2 \3/p' <<< "$text")
    [[ -n $verdicts ]] || {
      echo "$0: --blends-between needs blends: give --pairs \"a+b ...\"" >&2
      exit 1
    }
    outside=$(awk -v l="$margin" -v h="$margin_high" '$3 == "not" || $2 < l || $2 > h {
      printf "%s%s%s", sep, $1, ($3 == "not" ? "" : " at " $2); sep = ", " }' <<< "$verdicts")
    if [[ -z $outside ]]; then
      echo "seed $seed: every blend between its styles' reference takes$kept_bound"
      keep "whose blends lie between their styles' reference takes"
    fi
    echo "seed $seed: blends not between their styles' reference takes$rejected_bound: $outside"
  elif [[ $verdict == "every target: met"* ]]; then
    keep "to meet every target on the reference"
  fi
  rm -f "$model"
done
if [[ -n $own ]]; then
  echo "no training seed of $first-$((first + tries - 1)) had every blend between its own styles; nothing written" >&2
elif [[ -n $between ]]; then
  echo "no training seed of $first-$((first + tries - 1)) had every blend between its styles' reference takes; nothing written" >&2
else
  echo "no training seed of $first-$((first + tries - 1)) met every target on the reference; nothing written" >&2
fi
exit 1
