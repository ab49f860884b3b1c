#!/usr/bin/env bash
# Ctrl-C (SIGINT) during training: the tool exits 130, writes no model, and the last checkpoint
# stays intact and loadable (training resumes from it).
set -u
crbm=$1; data=$2; out=$3
rm -rf "$out"; mkdir -p "$out"
"$crbm" train --model fcrbm --data "$data" --hidden 40 --order 4 --factors 20 --style-features 8 \
  --init-scale 0.1 --cd 2 --batch 20 --epochs 100000 --checkpoint-every 1 -o "$out/m.crbm" > "$out/log" 2>&1 &
pid=$!
for _ in $(seq 1 100); do [[ -f $out/m.crbm.ckpt ]] && break; sleep 0.1; done
sleep 0.5
kill -INT $pid
wait $pid
rc=$?
cat "$out/log" | tail -3
fail=0
[[ $rc == 130 ]] || { echo "FAIL: exit code $rc, expected 130"; fail=1; }
[[ ! -e $out/m.crbm ]] || { echo "FAIL: a model file was written"; fail=1; }
grep -q "interrupted after epoch" "$out/log" || { echo "FAIL: no message"; fail=1; }
ls "$out" | grep -q '\.tmp\.' && { echo "FAIL: temp files left"; fail=1; }
"$crbm" train --model fcrbm --data "$data" --hidden 40 --order 4 --factors 20 --style-features 8 \
  --init-scale 0.1 --cd 2 --batch 20 --epochs 1 --resume "$out/m.crbm.ckpt" -o "$out/resumed.crbm" > "$out/log2" 2>&1
# resuming a checkpoint past epoch 1 with --epochs 1 trains nothing more but must load and write
[[ -f $out/resumed.crbm ]] || { echo "FAIL: the checkpoint could not be resumed"; cat "$out/log2"; fail=1; }
[[ $fail == 0 ]] && echo "interrupt OK"
exit $fail
