#!/usr/bin/env bash
# Blends, transitions and a long run from each model, measured by `crbm evaluate` against real
# takes (docs/evaluation.md defines the measures):
#   - per PAIR a+b, a 50/50 blend (`--blend a=0.5,b=0.5`, FRAMES frames): does it lie between the
#     two styles' real takes in speed and in pose? Each style of the pairs is generated alone
#     too (FRAMES frames, the same seed), so the report also says where the blend lies between
#     the model's own two styles (a diagnostic; the check is the takes');
#   - per PAIR, a transition (a from frame 0, b from FRAMES/2, `--crossfade 60`): its largest
#     joint step over the data's largest (at most 1: no jump);
#   - one clip of LONG frames through every style in turn, each for LONG/styles frames and
#     cross-faded: finite, no freeze, and its largest step against the data's;
#   - last, the verdict over all of them (`every target: met` or `missed`, and what missed): the
#     styles' targets, every blend between its styles' takes, every transition smooth.
#   bench/generation_checks.sh [--frames N] [--long N] [--seed S] [--pairs "a+b c+d ..."] [--json]
#                              [--speed F] [--skate R] [--strides F] [--level-drift D]
#                              [--classifier "TAKE.bvh ..."]
#                              --reference "TAKE.bvh ..." MODEL.crbm...
# --speed and --skate set the styles' targets (`crbm evaluate --target-speed / --target-skate`;
# 0.10 and 1.3 by default); --strides F adds the stride rate within F of the takes'
# (`--target-strides`; not checked by default), and --level-drift D asks that no style clip's feet
# move their ground level by more than D contact heights (`--target-level-drift`; not checked by
# default; docs/evaluation.md).
# docs/quality.md gives the commands it was run with; the build is ./build (CRBM=... overrides).
set -euo pipefail
crbm=${CRBM:-$(dirname "$0")/../build/bin/crbm}
frames=600 long=10000 seed=1 reference="" json="" classifier=() targets=()
pairs="elderly+youthful normal+exhausted feminine+masculine active+elderly"
while (($#)); do
  case $1 in
    --frames) frames=$2; shift 2 ;;
    --long) long=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --pairs) pairs=$2; shift 2 ;;
    --reference) reference=$2; shift 2 ;;
    --json) json=--json; shift ;;
    --speed) targets+=(--target-speed "$2"); shift 2 ;;
    --skate) targets+=(--target-skate "$2"); shift 2 ;;
    --strides) targets+=(--target-strides "$2"); shift 2 ;;
    --level-drift) targets+=(--target-level-drift "$2"); shift 2 ;;
    --classifier) read -ra takes <<< "$(echo $2)"; classifier=(--classifier-data "${takes[@]}"); shift 2 ;;
    *) break ;;
  esac
done
[[ -n $reference && $# -gt 0 ]] || {
  echo "usage: $0 [--frames N] [--long N] [--seed S] [--pairs \"a+b ...\"] [--json] [--speed F] [--skate R] [--strides F] [--level-drift D] [--classifier \"TAKES\"] --reference \"TAKES\" MODEL..." >&2
  exit 2
}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for model in "$@"; do
  out=$work/$(basename "$model" .crbm)
  mkdir -p "$out"
  for style in $(tr ' +' '\n\n' <<< "$pairs" | sort -u); do
    "$crbm" generate "$model" --frames "$frames" --seed "$seed" --style "$style" -o "$out/$style.bvh" > /dev/null
  done
  for pair in $pairs; do
    a=${pair%+*} b=${pair#*+}
    "$crbm" generate "$model" --frames "$frames" --seed "$seed" --blend "$a=0.5,$b=0.5" -o "$out/blend_${a}_$b.bvh" > /dev/null
    "$crbm" generate "$model" --frames "$frames" --seed "$seed" --transition "$a@0,$b@$((frames / 2))" \
      --crossfade 60 -o "$out/transition_${a}_$b.bvh" > /dev/null
  done
  # The long run: every style of the model in turn (measured as a transition, first to last).
  mapfile -t styles < <("$crbm" generate "$model" --frames 1 --features /dev/null --style __list__ 2>&1 |
    sed -n 's/.*the model.s styles are: //p' | tr ',' '\n' | sed 's/^ *//')
  keys="" step=$((long / ${#styles[@]}))
  for i in "${!styles[@]}"; do keys+="${keys:+,}${styles[$i]}@$((i * step))"; done
  "$crbm" generate "$model" --frames "$long" --seed "$seed" --transition "$keys" --crossfade 60 \
    -o "$out/long_run.bvh" > /dev/null
  echo "== $model (generation seed $seed; blends, transitions and their styles alone, $frames frames each: $pairs; a $long-frame run through ${styles[*]})"
  # shellcheck disable=SC2086
  "$crbm" evaluate "$out" --style "$out/long_run.bvh=${styles[0]}>${styles[-1]}" --reference $reference \
    "${classifier[@]}" "${targets[@]}" $json
done
