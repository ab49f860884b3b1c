#!/usr/bin/env bash
# Installs crbm into a temporary prefix, builds the consumer project (C++ via find_package, C via
# pkg-config) against it, and runs both with the installed library finding its own plugin: no
# CRBM_BACKEND_PATH, LD_LIBRARY_PATH or build tree in sight.
set -eu
# A build without the OpenCL plugin (4th argument OFF) installs and runs the CPU backend only.
# With a Python interpreter (5th argument), the installed Python module is imported from the prefix
# (6th argument: its folder under the prefix) and trains and generates there.
build=$1; source_dir=$2; sanitize=${3:-}; opencl=${4:-ON}; python=${5:-}; python_dir=${6:-lib/python3/dist-packages}
work=$(mktemp -d)
# A sanitizer build's library needs its consumers built with the same runtime.
if [[ -n $sanitize ]]; then export CFLAGS="-fsanitize=$sanitize" CXXFLAGS="-fsanitize=$sanitize" LDFLAGS="-fsanitize=$sanitize"; fi
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
if [[ $opencl == ON ]]; then ls "$work/prefix/lib"*/libcrbm-backend-opencl.so > /dev/null; fi
PKG_CONFIG_PATH=$(ls -d "$work/prefix"/lib*/pkgconfig) cmake -S "$source_dir/tests/consumer" -B "$work/consumer" \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release > "$work/configure.log" \
  || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/consumer" > "$work/build.log" 2>&1 || { cat "$work/build.log"; exit 1; }
# The header names of crbm 0.1 still compile, with a note that says what replaces them.
grep -q "crbm/fcrbm.hpp is deprecated and goes in crbm 0.3: include crbm/factored_conditional_rbm.hpp" "$work/build.log" ||
  { echo "no deprecation note for crbm/fcrbm.hpp:"; cat "$work/build.log"; exit 1; }
# The installed include tree is the user API: no implementer or internal header unless asked for.
if [[ -e $work/prefix/include/crbm/impl || -e $work/prefix/include/crbm/log.hpp ]]; then
  echo "the default install holds implementer or internal headers"; exit 1
fi
cmake --install "$build" --prefix "$work/prefix" --component implementer > /dev/null
[[ -f $work/prefix/include/crbm/impl/backend_impl.hpp && -f $work/prefix/include/crbm/impl/plugin.hpp ]] ||
  { echo "the implementer component did not install crbm/impl"; exit 1; }
unset CRBM_BACKEND_PATH LD_LIBRARY_PATH PYTHONPATH
status=0
CRBM_BACKEND=cpu "$work/consumer/consumer_cpp" || status=1
CRBM_BACKEND=cpu "$work/consumer/consumer_c" || status=1
# The Python module from the prefix alone: run from an empty folder, the build tree not on the path.
python_check() {
  [[ -n $python ]] || return 0
  mkdir -p "$work/empty"
  (cd "$work/empty" && PYTHONPATH="$work/prefix/$python_dir" CRBM_BACKEND=$1 "$python" -c "
import crbm, sys
assert crbm.__file__.startswith('$work/prefix/'), crbm.__file__
m = crbm.train(crbm.synthetic_gaits(1, 120), preset='quick', epochs=1, progress=False)
print('python module OK on', crbm.info()['backend'], 'from', crbm.__file__, '-', m.generate(10).frames, 'frames')
") || { echo "the installed Python module failed on $1"; return 1; }
}
python_check cpu || status=1
if [[ $opencl != ON ]]; then
  [[ $status == 0 ]] && echo "install OK (CPU backend only: built without the OpenCL plugin)"
  exit $status
fi
# Hide the build tree's plugin: the installed copy must be the one found.
mv "$build/lib/libcrbm-backend-opencl.so" "$work/hidden-plugin.so"
restore() { mv "$work/hidden-plugin.so" "$build/lib/libcrbm-backend-opencl.so"; }
trap 'restore; rm -rf "$work"' EXIT
if "$work/prefix/bin/crbm" backends | grep -q "opencl *available"; then
  CRBM_BACKEND=opencl "$work/consumer/consumer_cpp" || status=1
  CRBM_BACKEND=opencl "$work/consumer/consumer_c" || status=1
  python_check opencl || status=1
  "$work/prefix/bin/crbm" backends | grep plugin
elif [[ ${CRBM_REQUIRE_OPENCL:-0} == 1 ]]; then
  echo "the installed crbm does not find its OpenCL backend"; "$work/prefix/bin/crbm" backends; status=1
fi
[[ $status == 0 ]] && echo "install OK"
exit $status
