#!/usr/bin/env bash
# Generated motion against real takes: for each model file, one clip per style (FRAMES frames,
# generation seed SEED), then `crbm evaluate` against the reference takes, per style.
#   bench/motion_quality.sh [--frames N] [--seed S] [--json] [--clean-feet] [--classifier "TAKE.bvh ..."]
#                           [--target-speed F] [--target-skate R] [--target-strides F]
#                           [--target-level-drift D] --reference "TAKE.bvh ..." MODEL.crbm...
# (--classifier: the takes to fit the style classifier on, e.g. the training takes; default: the
# reference. --clean-feet: the clips after the foot clean-up, `crbm generate --clean-feet`, which
# leaves the model's raw output otherwise unchanged)
# docs/quality.md gives the commands it was run with; the build is ./build (CRBM=... overrides).
set -euo pipefail
crbm=${CRBM:-$(dirname "$0")/../build/bin/crbm}
frames=600 seed=1 reference="" json="" classifier=() clean=() targets=()
while (($#)); do
  case $1 in
    --frames) frames=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --reference) reference=$2; shift 2 ;;
    --json) json=--json; shift ;;
    --clean-feet) clean=(--clean-feet); shift ;;
    --target-speed | --target-skate | --target-strides | --target-level-drift) targets+=("$1" "$2"); shift 2 ;;
    --classifier) read -ra takes <<< "$(echo $2)"; classifier=(--classifier-data "${takes[@]}"); shift 2 ;;
    *) break ;;
  esac
done
[[ -n $reference && $# -gt 0 ]] || { echo "usage: $0 [--frames N] [--seed S] [--json] --reference \"TAKES\" MODEL..." >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for model in "$@"; do
  out=$work/$(basename "$model" .crbm)
  mkdir -p "$out"
  # The model's styles, from its file (crbm.styles metadata, one per line).
  mapfile -t styles < <("$crbm" generate "$model" --frames 1 --features /dev/null --style __list__ 2>&1 |
    sed -n 's/.*the model.s styles are: //p' | tr ',' '\n' | sed 's/^ *//')
  for style in "${styles[@]}"; do
    "$crbm" generate "$model" --frames "$frames" --seed "$seed" --style "$style" "${clean[@]}" -o "$out/$style.bvh" > /dev/null
  done
  echo "== $model (generation seed $seed, $frames frames per style${clean:+, feet cleaned up})"
  # shellcheck disable=SC2086
  "$crbm" evaluate "$out" --reference $reference "${classifier[@]}" "${targets[@]}" $json
done
