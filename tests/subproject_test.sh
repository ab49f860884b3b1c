#!/usr/bin/env bash
# Builds the consumer project with crbm as a subproject (add_subdirectory): the library alone, no
# OpenCL plugin or tool, in a host project that sets its own output folder. The consumer (C++
# through the umbrella header, and C) must build and run, and crbm must leave the host's settings
# alone (no build type forced on it, its programs in the host's folder).
set -eu
source_dir=$1; work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake -S "$source_dir/tests/consumer" -B "$work/build" -DCRBM_SOURCE_DIR="$source_dir" \
  -DCRBM_BUILD_OPENCL=OFF -DCRBM_BUILD_CLI=OFF > "$work/configure.log" || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/build" -j2 > "$work/build.log" || { tail -40 "$work/build.log"; exit 1; }
[[ -x $work/build/host-bin/consumer_cpp && -x $work/build/host-bin/consumer_c ]] ||
  { echo "the consumer's programs are not in the host's output folder"; ls -R "$work/build" | head -40; exit 1; }
# The host chose no build type, and crbm (which picks Release when it is the top project) keeps out.
if grep -q "^CMAKE_BUILD_TYPE:STRING=." "$work/build/CMakeCache.txt"; then echo "crbm set the host's build type"; exit 1; fi
CRBM_BACKEND=cpu "$work/build/host-bin/consumer_cpp"
CRBM_BACKEND=cpu "$work/build/host-bin/consumer_c"
echo "subproject OK"
