#!/usr/bin/env bash
# Interrupted training (docs/reliability.md): an FCRBM run with a checkpoint every epoch is killed
# with SIGKILL at KILLS random moments (each after a new checkpoint) and resumed from its checkpoint after each; the model it
# finally writes must equal, byte for byte, the model of the same run left alone (same backend,
# thread count and GEMM kernels).
#   kill_resume_test.sh CRBM BACKEND [KILLS] [EPOCHS]
set -u
crbm=$1 backend=$2 kills=${3:-20} epochs=${4:-400}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export CRBM_BACKEND=$backend CRBM_CPU_THREADS=2
if ! "$crbm" info > /dev/null 2>&1; then
  [[ ${CRBM_REQUIRE_OPENCL:-0} == 1 ]] && { "$crbm" info; exit 1; }
  echo "CRBM_SKIP: backend $backend is not available"
  exit 0
fi
"$crbm" data synthetic -o "$work/data" --takes 2 --frames 300 > /dev/null || exit 1
args=(train --model fcrbm --data "$work/data" --hidden 60 --order 4 --factors 30 --style-features 10
  --cd 3 --batch 50 --epochs "$epochs" --quiet --seed 5)
start=$SECONDS
"$crbm" "${args[@]}" -o "$work/whole.crbm" > /dev/null || exit 1
whole_s=$((SECONDS - start))

out=$work/run.crbm
killed=0 resumes=0
RANDOM=12345  # the kill moments are random, and the same on every run of the test
while ((killed < kills)); do
  resume=()
  if [[ -f $out.ckpt ]]; then
    resume=(--resume "$out.ckpt")
    resumes=$((resumes + 1))
  fi
  before=$(stat -c %i "$out.ckpt" 2> /dev/null)
  "$crbm" "${args[@]}" "${resume[@]}" --checkpoint-every 1 -o "$out" > /dev/null 2>&1 &
  pid=$!
  # After the run's first new checkpoint (each is a new file: a new inode), so that every run
  # makes progress whatever its start-up costs (OpenCL compiles its kernels), a random moment
  # 0.00-0.09 s later.
  for _ in $(seq 1 400); do
    now=$(stat -c %i "$out.ckpt" 2> /dev/null)
    [[ -n $now && $now != "$before" ]] && break
    sleep 0.025
  done
  sleep "0.0$((RANDOM % 10))"
  if kill -9 $pid 2> /dev/null; then
    wait $pid 2> /dev/null
    killed=$((killed + 1))
  else
    wait $pid
    echo "the run finished before kill $((killed + 1)); make it longer"
    exit 1
  fi
  [[ ! -e $out ]] || { echo "a killed run wrote the model"; exit 1; }
done
"$crbm" "${args[@]}" --resume "$out.ckpt" -o "$out" > /dev/null || exit 1
if ! cmp -s "$work/whole.crbm" "$out"; then
  echo "after $killed kills and $resumes resumes the model differs from the uninterrupted run's"
  exit 1
fi
echo "$backend: $killed kills, $resumes resumes from the checkpoint; the final model equals the uninterrupted run's byte for byte (that run took ${whole_s} s)"
