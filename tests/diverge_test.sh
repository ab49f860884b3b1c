#!/usr/bin/env bash
# Training that diverges (a learning rate 200x the release's) stops with a clear message and a
# non-zero exit, writes no model, and keeps the last checkpoint, written before the divergence,
# intact, loadable and finite.
set -u
crbm=$1; work=$2
rm -rf "$work"; mkdir -p "$work"
"$crbm" data synthetic -o "$work/gaits" --takes 2 --frames 200 > /dev/null || exit 1
"$crbm" train --model fcrbm --data "$work/gaits" --hidden 20 --factors 10 --style-features 5 --order 3 \
  --epochs 30 --lr-scale 200 --checkpoint-every 1 --quiet -o "$work/m.crbm" > "$work/log" 2>&1
rc=$?
cat "$work/log"
fail=0
[[ $rc == 1 ]] || { echo "FAIL: exit code $rc, expected 1"; fail=1; }
grep -q "training diverged in epoch [0-9]*: .*m.crbm was not written; the last checkpoint, .*m.crbm.ckpt (epoch [0-9]*), is intact" "$work/log" \
  || { echo "FAIL: no clear message"; fail=1; }
[[ ! -e $work/m.crbm ]] || { echo "FAIL: a model was written"; fail=1; }
# Loading refuses NaN/Inf parameters, so a checkpoint that generates a frame is intact and finite.
# (Longer clips from it may overflow: the parameters just before a divergence are large.)
"$crbm" generate "$work/m.crbm.ckpt" --frames 1 -o "$work/g.bvh" > "$work/log2" 2>&1 \
  || { echo "FAIL: the checkpoint does not load:"; cat "$work/log2"; fail=1; }
[[ $fail == 0 ]] && echo "divergence OK"
exit $fail
