#!/usr/bin/env bash
# crbm generate, evaluate and view together on the built-in gaits, on one backend:
#   evaluate_test.sh CRBM MODEL DATA OUT BACKEND
# generates a clip per style, a blend, a transition and a continuation of a real take (named so
# that `crbm evaluate` reads their styles from the names), then checks evaluate's table, its
# JSON, its refusals, and `crbm view`.
set -euo pipefail
crbm=$1 model=$2 data=$3 out=$4 backend=$5
if ! "$crbm" info --backend "$backend" > /dev/null 2>&1; then
  if [[ $backend == opencl && ${CRBM_REQUIRE_OPENCL:-0} != 1 ]]; then echo "CRBM_SKIP: no OpenCL device"; exit 0; fi
  "$crbm" info --backend "$backend"
  exit 1
fi
rm -rf "$out" && mkdir -p "$out/gen"
fail() { echo "FAIL: $*"; exit 1; }
for style in brisk normal tired; do
  "$crbm" generate "$model" --backend "$backend" --frames 90 --style "$style" -o "$out/gen/$style.bvh" > /dev/null
done
"$crbm" generate "$model" --backend "$backend" --frames 90 --blend brisk=0.5,tired=0.5 -o "$out/gen/blend_brisk_tired.bvh" > /dev/null
"$crbm" generate "$model" --backend "$backend" --frames 90 --transition normal@0,tired@45 -o "$out/gen/transition_normal_tired.bvh" > /dev/null
# A continuation written after its take: one clip, no jump at the seam.
"$crbm" generate "$model" --backend "$backend" --frames 60 --style brisk --init "$data/synthetic_brisk_1.bvh" --prepend \
  -o "$out/continued.bvh" > /dev/null

text=$("$crbm" evaluate "$out/gen" --reference "$data")
echo "$text"
grep -Eq '^\| brisk \| 1 \| [0-9.]+ \([0-9.]+\) \| [-+][0-9]+% \|' <<< "$text" || fail "no brisk row"
grep -q '^| tired | 1 |' <<< "$text" || fail "no tired row"
grep -q 'blend blend_brisk_tired.bvh (brisk + tired): speed at' <<< "$text" || fail "no blend line"
grep -q 'transition transition_normal_tired.bvh (normal -> tired): largest step' <<< "$text" || fail "no transition line"
grep -q 'the classifier on the reference takes: 10/10' <<< "$text" || fail "the classifier does not know the reference"
grep -Eq '^targets \(speed within 10%, skate at most 1.3x, recognised\): [0-3] of 3 styles meet them' <<< "$text" || fail "no targets line"
grep -q '"targets": {"speed": 0.2, "skate": 2, "strides": 0, "level_drift": 0, "met": \[' <<< "$("$crbm" evaluate "$out/gen" --reference "$data" --json --target-speed 0.2 --target-skate 2)" ||
  fail "no targets in the JSON"
# The stride rate is a target only when asked for.
strict=$("$crbm" evaluate "$out/gen" --reference "$data" --target-strides 0.25)
grep -Eq '^targets \(speed within 10%, skate at most 1.3x, strides/s within 25%, recognised\): [0-3] of 3 styles meet them' <<< "$strict" ||
  fail "no stride target in the targets line: $strict"
grep -Eq '"strides": 0.25, "level_drift": 0, "met": \[.*"stride_error": [0-9.e+-]+' <<< "$("$crbm" evaluate "$out/gen" --reference "$data" --json --target-strides 0.25)" ||
  fail "no stride target or stride error in the JSON"
if msg=$("$crbm" evaluate "$out/gen" --reference "$data" --target-strides -1 2>&1); then fail "accepted --target-strides -1"; fi
grep -q -- '--target-strides' <<< "$msg" || fail "$msg"
# So is the ground level: the line names it, the JSON gives each style's drift and its takes'.
level=$("$crbm" evaluate "$out/gen" --reference "$data" --target-level-drift 0.5)
grep -Eq '^targets \(speed within 10%, skate at most 1.3x, ground level within 0.5 h0, recognised\): [0-3] of 3 styles meet them' <<< "$level" ||
  fail "no ground level target in the targets line: $level"
grep -Eq '^\| brisk \| 1 \| .* \| [+-][0-9]+\.[0-9]{2} \([+-][0-9]+\.[0-9]{2}\) h0 \| ' <<< "$level" ||
  fail "no ground level drift column: $level"
grep -Eq '"level_drift": 0.5, "met": \[.*"level_drift": [0-9.e+-]+, "reference_level_drift": [0-9.e+-]+' <<< "$("$crbm" evaluate "$out/gen" --reference "$data" --json --target-level-drift 0.5)" ||
  fail "no ground level target or drift in the JSON"
if msg=$("$crbm" evaluate "$out/gen" --reference "$data" --target-level-drift -1 2>&1); then fail "accepted --target-level-drift -1"; fi
grep -q -- '--target-level-drift' <<< "$msg" || fail "$msg"
# Fitted on other takes (here: one take per style), and checked on the reference.
fitted=$("$crbm" evaluate "$out/gen" --reference "$data" --classifier-data "$data"/synthetic_*_1.bvh --reference-labels "$data/labels.csv")
grep -Eq 'the classifier on the reference takes: [0-9]+/10' <<< "$fitted" || fail "--classifier-data: $fitted"
json=$("$crbm" evaluate "$out/gen" --reference "$data" --json --html "$out/quality.html")
grep -q '<svg' "$out/quality.html" || fail "--html wrote no plots"
grep -q 'brisk: brisk.bvh against' "$out/quality.html" || fail "--html lacks the brisk plots"
grep -q '"styles": \[{"style": "brisk", "clips": 1, "finite": 1' <<< "$json" || fail "JSON: $json"
grep -Eq '"planted_speed": [0-9.e+-]+, "reference_planted_speed": [0-9.e+-]+, "planted_ratio": ' <<< "$json" ||
  fail "JSON without the planted foot speed: $json"
grep -Eq '"planted_fraction": [0-9.e+-]+, "reference_planted_fraction": [0-9.e+-]+' <<< "$json" ||
  fail "JSON without the planted share: $json"
grep -q 'planted foot speed per style' "$out/quality.html" || fail "--html lacks the planted foot speed"
# The continuation is one clip: the take's 150 frames, then 60 generated (the seam itself, and its
# root path, are checked in test_library; this workflow's 5-epoch model is too weak to judge).
grep -q '^Frames: 210' "$out/continued.bvh" || fail "the continued clip is not the take plus 60 frames"
# Refusals: a style the reference lacks, a file whose name says no style, a missing foot joint.
if msg=$("$crbm" evaluate "$out/gen/brisk.bvh" --style brisk.bvh=hopping --reference "$data" 2>&1); then fail "accepted an unknown style"; fi
grep -q "style 'hopping' is not one of the reference's" <<< "$msg" || fail "$msg"
cp "$out/gen/brisk.bvh" "$out/unnamed.bvh"
if msg=$("$crbm" evaluate "$out/unnamed.bvh" --reference "$data" 2>&1); then fail "guessed a style"; fi
grep -q "cannot tell the style of .*unnamed.bvh" <<< "$msg" || fail "$msg"
if msg=$("$crbm" evaluate "$out/gen" --reference "$data" --feet Tail 2>&1); then fail "accepted --feet Tail"; fi
grep -q "'Tail' is not a joint" <<< "$msg" || fail "$msg"
# Real beside generated in one page.
"$crbm" view "$data/synthetic_brisk_1.bvh" "$out/gen/brisk.bvh" "$out/continued.bvh" -o "$out/view.html" | grep -q "3 clips" ||
  fail "view"
grep -q '"name": "continued"' "$out/view.html" || fail "the page lacks a clip"
echo "evaluate_test: passed on $backend"
