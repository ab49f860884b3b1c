#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for SECONDS (default 60)
# on a seed corpus made here; crashes are written to fuzz/out/<target>/.
#   fuzz/run.sh [SECONDS]
set -eu
cd "$(dirname "$0")/.."
seconds=${1:-60}
out=fuzz/out
mkdir -p "$out"
flags=(-std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
       -Iinclude -Ibuild/include -Isrc -DCRBM_INSTALL_LIBDIR='"/nonexistent"' -DCRBM_SOURCE_DATA_DIR='"/nonexistent"')
[[ -f build/include/crbm/version.hpp ]] || cmake -S . -B build > /dev/null
core=(src/error.cpp src/tensor.cpp src/backend.cpp src/log.cpp src/models/model.cpp src/io/safetensors.cpp
      src/motion/bvh.cpp)
declare -A extra=([fuzz_bvh]="" [fuzz_safetensors]="" [fuzz_csv]="src/motion/feature_files.cpp")
for target in ${TARGETS:-fuzz_bvh fuzz_safetensors fuzz_csv}; do
  mkdir -p "$out/bin"
  clang++ "${flags[@]}" fuzz/$target.cpp "${core[@]}" ${extra[$target]} -o "$out/bin/$target" $(pkg-config --libs matio)
  corpus="$out/$target.corpus"
  mkdir -p "$corpus" "$out/$target"
  case $target in
    fuzz_bvh) cp build/tests/fixtures/*.bvh "$corpus/" 2>/dev/null || true ;;
    fuzz_csv) printf 'a,b\n1,2\n3,4\n' > "$corpus/seed.csv" ;;
    fuzz_safetensors) ls build/tests/workflow/*.crbm > /dev/null 2>&1 && cp build/tests/workflow/m.crbm "$corpus/" || true ;;
  esac
  echo "== $target for ${seconds}s"
  "$out/bin/$target" "$corpus" -max_total_time="$seconds" -max_len=65536 -artifact_prefix="$out/$target/" \
    -print_final_stats=1 2>&1 | grep -E "stat::number_of_executed_units|ERROR|SUMMARY|Done" || true
done
