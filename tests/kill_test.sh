#!/usr/bin/env bash
# Crash safety: crbm train is killed with SIGKILL at random moments, many times, while it trains
# and writes its checkpoint (every epoch) and its model. After every kill the model and the
# checkpoint present must load (crbm generate reads both). A temp file may be left only by a kill
# between the link of a complete, synced file and its rename (docs/reliability.md): it must load
# too, its writer must be gone, and the next write of its file must remove it (a last,
# uninterrupted run writes both files; after it no temp file may be left).
#   kill_test.sh CRBM_BINARY WORK_DIR [ROUNDS]
set -u
crbm=$1; work=$2; rounds=${3:-40}
rm -rf "$work"; mkdir -p "$work"
"$crbm" data synthetic -o "$work/gaits" --takes 2 --frames 200 > /dev/null || exit 1
# Reference size, so that a checkpoint (3 MB) takes a while to write.
args=(train --model fcrbm --data "$work/gaits" --hidden 600 --factors 200 --style-features 100 --order 12
      --cd 1 --checkpoint-every 1 --quiet -o "$work/m.crbm")
"$crbm" "${args[@]}" --epochs 1 > /dev/null || { echo "FAIL: the first training failed"; exit 1; }
RANDOM=7
fail=0 killed=0 finished=0 left=0
loads() { "$crbm" generate "$1" --frames 2 -o "$work/check.bvh" > "$work/check.log" 2>&1; }
for round in $(seq 1 "$rounds"); do
  "$crbm" "${args[@]}" --epochs $((1 + RANDOM % 4)) > /dev/null 2>&1 &
  pid=$!
  sleep "0.$(printf %03d $((RANDOM % 900)))"
  state=$(awk '{print $3}' "/proc/$pid/stat" 2> /dev/null)
  if [[ -n $state && $state != Z ]]; then killed=$((killed + 1)); else finished=$((finished + 1)); fi
  kill -KILL "$pid" 2> /dev/null
  wait "$pid" 2> /dev/null
  for f in "$work/m.crbm" "$work/m.crbm.ckpt"; do
    [[ -e $f ]] || continue
    loads "$f" || { echo "FAIL round $round: $f does not load:"; cat "$work/check.log"; fail=1; }
  done
  [[ -e $work/m.crbm ]] || { echo "FAIL round $round: the model file is gone"; fail=1; }
  for t in $(ls "$work" | grep '\.tmp\.'); do
    left=$((left + 1))
    pid=${t#*.tmp.}; pid=${pid%%.*}
    kill -0 "$pid" 2> /dev/null && { echo "FAIL round $round: temp file $t of a live process"; fail=1; }
    loads "$work/$t" || { echo "FAIL round $round: temp file $t left, and it does not load:"; cat "$work/check.log"; fail=1; }
  done
  [[ $fail == 0 ]] || break
done
"$crbm" "${args[@]}" --epochs 1 > /dev/null || { echo "FAIL: the last, uninterrupted training failed"; fail=1; }
if ls "$work" | grep -q '\.tmp\.'; then
  echo "FAIL: temp files left after an uninterrupted write: $(ls "$work" | grep '\.tmp\.')"; fail=1
fi
echo "$rounds rounds: $killed killed mid-run, $finished finished before the kill; model and checkpoint loaded after every one; $left complete temp files left between a link and its rename, all removed by the next write"
exit $fail
