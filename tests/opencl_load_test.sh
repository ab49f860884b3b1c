#!/usr/bin/env bash
# OpenCL under load (docs/reliability.md): what made OpenCL runs on PoCL slow on a busy machine.
#   1. On a CPU device crbm's products never reach CLBlast, whose GEMM programs cost PoCL 50-100 s
#      of compiling in every process while PoCL's kernel cache is cold (a fresh CI machine), and
#      several times that while other processes load the cores. With an empty PoCL cache, the
#      embedding example (a model with 30 factors: products under 32 columns, which went to
#      CLBlast before) and a training step at the reference shapes and at 16 factors leave crbm's
#      kernels in the cache and none of CLBlast's.
#   2. An OpenCL process runs no crbm worker threads beside PoCL's (the CPU backend's pool is
#      made only by the CPU backend); a CPU run of the same training has them (the control).
#   opencl_load_test.sh CRBM [EXAMPLE_OPENCL_HOST]   (without the examples' build: - or nothing)
set -u
crbm=$1 example=${2:--}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() {
  echo "FAIL: $*"
  exit 1
}
export CRBM_BACKEND=opencl
if ! "$crbm" info > "$work/info" 2>&1; then
  [[ ${CRBM_REQUIRE_OPENCL:-0} == 1 ]] && { cat "$work/info"; exit 1; }
  echo "CRBM_SKIP: no OpenCL device"
  exit 0
fi
if ! grep -q "Portable Computing Language" "$work/info"; then
  echo "CRBM_SKIP: the OpenCL platform is not PoCL (this test reads PoCL's kernel cache)"
  exit 0
fi
grep -q "(CPU," "$work/info" || { echo "CRBM_SKIP: not a CPU device"; exit 0; }

# 1. No CLBlast kernel is compiled.
export POCL_CACHE_DIR=$work/pocl-cache
mkdir "$POCL_CACHE_DIR"
if [[ $example != - ]]; then
  "$example" --frames 20 > "$work/example.out" 2>&1 || { cat "$work/example.out"; fail "example_opencl_host"; }
fi
for factors in 200 16; do
  "$crbm" bench train --backend opencl --factors "$factors" --steps 2 --reps 1 --sgemm 0 > "$work/bench.out" 2>&1 ||
    { cat "$work/bench.out"; fail "crbm bench train --factors $factors"; }
done
# PoCL keeps one folder per kernel, named after it, under its program's hash.
kernels=$(find "$POCL_CACHE_DIR" -mindepth 3 -maxdepth 3 -type d -printf '%f\n' | sort -u)
echo "$kernels" | grep -q '^crbm_gemm_small$' ||
  fail "no crbm_gemm_small in PoCL's cache: its layout is not what this test reads ($(echo $kernels))"
clblast=$(echo "$kernels" | grep -E '^(Xgemm|XgemmDirect|Copy|Transpose|Pad)' | tr '\n' ' ')
[[ -z $clblast ]] || fail "CLBlast kernels were compiled: $clblast"
echo "PoCL compiled $(echo "$kernels" | wc -l) kernels, all crbm's or the example's own"

# 2. crbm's worker threads: none beside PoCL's; the CPU backend's run has them.
"$crbm" data synthetic -o "$work/data" --takes 2 --frames 300 > /dev/null || fail "crbm data synthetic"
workers() {  # BACKEND: the most threads named crbm-worker seen while a training runs
  local most=0 pid n
  CRBM_BACKEND=$1 CRBM_CPU_THREADS=2 "$crbm" train --model fcrbm --data "$work/data" --hidden 60 \
    --order 4 --factors 30 --style-features 10 --cd 3 --batch 50 --epochs 100000 --quiet \
    -o "$work/$1.crbm" > /dev/null 2>&1 &
  pid=$!
  for _ in $(seq 1 30); do
    sleep 0.1
    n=$(cat /proc/$pid/task/*/comm 2> /dev/null | grep -c '^crbm-worker$')
    ((n > most)) && most=$n
  done
  kill $pid 2> /dev/null
  wait $pid 2> /dev/null
  echo "$most"
}
cpu=$(workers cpu)
opencl=$(workers opencl)
echo "crbm-worker threads during training: cpu $cpu, opencl $opencl"
((cpu >= 1)) || fail "the CPU backend's run showed no crbm-worker thread: the check sees nothing"
((opencl == 0)) || fail "an OpenCL run has $opencl crbm worker thread(s) beside PoCL's"
echo "OK"
