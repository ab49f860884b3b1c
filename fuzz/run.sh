#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan, folder build-fuzz), makes their seed
# corpora with fuzz_make_seeds, and runs each target for SECONDS (default 60) on its corpus.
# Findings (crash-*, leak-*, timeout-*, oom-*) land in fuzz/out/<target>/; the script exits 1 if
# any target found something.
#   fuzz/run.sh [SECONDS]            TARGETS="fuzz_bvh fuzz_mat" fuzz/run.sh 600
set -eu
cd "$(dirname "$0")/.."
seconds=${1:-60}
out=fuzz/out
targets=${TARGETS:-fuzz_bvh fuzz_model fuzz_csv fuzz_labels fuzz_mat}
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCRBM_FUZZ=ON -DCRBM_BUILD_TESTS=OFF -DCRBM_BUILD_BENCH=OFF -DCRBM_BUILD_EXAMPLES=OFF -DCRBM_BUILD_OPENCL=OFF \
  -DCRBM_NATIVE=OFF > /dev/null
# shellcheck disable=SC2086
cmake --build build-fuzz -j2 --target fuzz_make_seeds $targets > /dev/null
mkdir -p "$out"
ASAN_OPTIONS=detect_leaks=1 build-fuzz/bin/fuzz_make_seeds "$out/seeds" > /dev/null
found=0
for target in $targets; do
  corpus="$out/$target.corpus"
  mkdir -p "$corpus" "$out/$target"
  cp -n "$out/seeds/$target"/* "$corpus/"
  echo "== $target for ${seconds}s"
  set +e
  build-fuzz/bin/$target "$corpus" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 -timeout=10 \
    -artifact_prefix="$out/$target/" -print_final_stats=1 > "$out/$target.log" 2>&1
  rc=$?
  set -e
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb|ERROR|SUMMARY" "$out/$target.log" || true
  if [[ $rc -ne 0 ]]; then
    echo "$target: finding (exit $rc), see $out/$target.log and $out/$target/"
    found=1
  fi
done
exit $found
