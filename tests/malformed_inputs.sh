#!/usr/bin/env bash
# The malformed-input corpus: damaged BVH, model, label and MAT files, bad command-line options
# and bad environment variables, each given to the crbm tool. Every case must exit non-zero
# without a crash (no signal, no sanitizer report), print a message matching its pattern, and
# leave no output file (nor a temp file) behind.
#   malformed_inputs.sh CRBM_BINARY TESTS_DATA_DIR [OPENCL_PLUGIN_BUILT=ON|OFF]
set -u
crbm=$1
src=$2
opencl_built=${3:-ON}
work=$(mktemp -d /tmp/crbm-malformed-XXXXXX)
trap 'rm -rf "$work"' EXIT
out=$work/out
mkdir -p "$out"
cases=0 failures=0

# expect NAME PATTERN [VAR=VALUE ...] -- ARGS...   (the output, if any, must be $out/result.*)
expect() {
  local name=$1 pattern=$2
  shift 2
  local env=()
  while [[ $1 != -- ]]; do env+=("$1"); shift; done
  shift
  cases=$((cases + 1))
  local log=$work/log rc
  env "${env[@]}" "$crbm" "$@" > "$log" 2>&1
  rc=$?
  local why=""
  if [[ $rc -eq 0 ]]; then why="exit code 0"
  elif [[ $rc -ge 128 ]]; then why="killed by a signal (exit $rc)"
  elif grep -q -E "Sanitizer|runtime error:" "$log"; then why="sanitizer report"
  elif ! grep -q -E -e "$pattern" "$log"; then why="message does not match /$pattern/"
  elif [[ -n $(ls -A "$out") ]]; then why="left output behind: $(ls -A "$out" | tr '\n' ' ')"
  fi
  if [[ -n $why ]]; then
    failures=$((failures + 1))
    echo "FAIL $name: $why"
    sed 's/^/    | /' "$log" | head -8
  else
    echo "ok   $name (exit $rc): $(grep -m1 -E -e "$pattern" "$log" | cut -c1-150)"
  fi
  rm -rf "${out:?}"/* "$out"/.[!.]* 2>/dev/null
}

# ---- inputs made here -------------------------------------------------------------------------
good=$work/good.bvh
cp "$src/small.bvh.in" "$good"
"$crbm" data synthetic -o "$work/gaits" --takes 1 --frames 80 > /dev/null || { echo "cannot make data"; exit 1; }
"$crbm" train --model fcrbm --data "$work/gaits" --hidden 4 --factors 3 --style-features 2 --order 2 \
  --epochs 1 --cd 1 --quiet -o "$work/m.crbm" > /dev/null || { echo "cannot train"; exit 1; }
"$crbm" train --model crbm --data "$work/gaits" --hidden 4 --order 2 --epochs 1 --quiet \
  -o "$work/c.crbm" > /dev/null || { echo "cannot train"; exit 1; }
model=$work/m.crbm
bytes=$(stat -c %s "$model")
bvh() { sed "$1" "$good" > "$work/$2"; echo "$work/$2"; }

# ---- BVH files (crbm data inspect) --------------------------------------------------------------
expect bvh.empty "empty|HIERARCHY" -- data inspect "$(: > "$work/e.bvh"; echo "$work/e.bvh")"
expect bvh.truncated "truncated.bvh:[0-9]+" -- data inspect "$(cp "$src/truncated.bvh.in" "$work/truncated.bvh"; echo "$work/truncated.bvh")"
expect bvh.no_motion "b1.bvh:[0-9]+" -- data inspect "$(bvh '/^MOTION/,$d' b1.bvh)"
expect bvh.bad_channel "b2.bvh:5.*Xposition|b2.bvh:5" -- data inspect "$(bvh 's/Xposition Yposition/Wposition Yposition/' b2.bvh)"
expect bvh.channel_count "b3.bvh:[0-9]+" -- data inspect "$(bvh 's/CHANNELS 6/CHANNELS 7/' b3.bvh)"
expect bvh.not_a_number "b4.bvh:2[3-6]" -- data inspect "$(bvh 's/^1.5 91/1.5 abc/' b4.bvh)"
expect bvh.short_row "b5.bvh:2[3-6]" -- data inspect "$(bvh 's/ 44 -15$//' b5.bvh)"
expect bvh.frames_negative "b6.bvh:2[0-3]" -- data inspect "$(bvh 's/^Frames: 3/Frames: -3/' b6.bvh)"
expect bvh.frames_huge "b7.bvh:[0-9]+" -- data inspect "$(bvh 's/^Frames: 3/Frames: 99999999999999/' b7.bvh)"
expect bvh.frame_time_zero "b8.bvh:2[0-3]" -- data inspect "$(bvh 's/^Frame Time: .*/Frame Time: 0/' b8.bvh)"
expect bvh.unbalanced_braces "b9.bvh:[0-9]+" -- data inspect "$(bvh '0,/^\t}/{/^\t}/d}' b9.bvh)"
expect bvh.binary "b10.bvh:[0-9]+|binary|NUL" -- data inspect "$(head -c 300 /dev/urandom | tr -d '\n' > "$work/b10.bvh"; printf '\0' >> "$work/b10.bvh"; echo "$work/b10.bvh")"
expect bvh.convert_bad_to_output "b4.bvh:2[3-6]" -- data convert "$work/b4.bvh" -o "$out/result.bvh"

# ---- model files (crbm generate) --------------------------------------------------------------
gen_args=(--frames 10 -o "$out/result.bvh")
head -c 100 "$model" > "$work/cut.crbm"
expect model.truncated "cut.crbm" -- generate "$work/cut.crbm" "${gen_args[@]}"
{ printf '\377\377\377\377\377\377\377\177'; tail -c +9 "$model"; } > "$work/hlen.crbm"
expect model.header_length_huge "hlen.crbm.*header" -- generate "$work/hlen.crbm" "${gen_args[@]}"
{ printf '\002\000\000\000\000\000\000\000'; tail -c +9 "$model"; } > "$work/hshort.crbm"
expect model.header_length_short "hshort.crbm" -- generate "$work/hshort.crbm" "${gen_args[@]}"
head -c $((bytes - 4)) "$model" > "$work/offsets.crbm"
expect model.offsets_past_end "offsets.crbm.*(outside|past the end)" -- generate "$work/offsets.crbm" "${gen_args[@]}"
LC_ALL=C sed 's/"F32"/"F64"/' "$model" > "$work/dtype.crbm"
expect model.wrong_dtype "dtype.crbm.*(dtype|F64)" -- generate "$work/dtype.crbm" "${gen_args[@]}"
LC_ALL=C sed 's/"Wv"/"Xv"/' "$model" > "$work/missing.crbm"
expect model.missing_tensor "missing.crbm.*(Wv|Xv)" -- generate "$work/missing.crbm" "${gen_args[@]}"
json='{"__metadata__":{"format":"pt"},"x":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}}'
{ printf "\\$(printf %03o ${#json})\\000\\000\\000\\000\\000\\000\\000"; printf '%s' "$json"; printf '\0\0\0\0'; } > "$work/foreign.crbm"
expect model.foreign_json "foreign.crbm.*(not a crbm|crbm\\.)" -- generate "$work/foreign.crbm" "${gen_args[@]}"
LC_ALL=C sed 's/"crbm.format":"1"/"crbm.format":"9"/' "$model" > "$work/version.crbm"
expect model.other_version "version.crbm.*(version|format)" -- generate "$work/version.crbm" "${gen_args[@]}"
cp "$src/damaged.crbm.in" "$work/damaged.crbm"
expect model.damaged "damaged.crbm" -- generate "$work/damaged.crbm" "${gen_args[@]}"
expect model.text_file "small.bvh.in|header|safetensors" -- generate "$src/small.bvh.in" "${gen_args[@]}"
expect model.other_type_resume "(crbm|fcrbm|type)" -- train --model fcrbm --data "$work/gaits" --epochs 1 \
  --resume "$work/c.crbm" --quiet -o "$out/result.crbm"

# ---- label files (crbm train) ------------------------------------------------------------------
printf 'name,label\nx.bvh,a\n' > "$work/nohead.csv"
expect labels.no_columns "nohead.csv:1.*file.*style" -- train --model fcrbm --data "$work/gaits" --labels "$work/nohead.csv" --quiet -o "$out/result.crbm"
printf 'file,style\nx.bvh\n' > "$work/short.csv"
expect labels.short_row "short.csv:2" -- train --model fcrbm --data "$work/gaits" --labels "$work/short.csv" --quiet -o "$out/result.crbm"
printf 'file,style\n\0\0\n' > "$work/binary.csv"
expect labels.binary "binary.csv.*NUL" -- train --model fcrbm --data "$work/gaits" --labels "$work/binary.csv" --quiet -o "$out/result.crbm"
printf 'file,style\nsomething_else.bvh,fast\n' > "$work/unknown.csv"
expect labels.covers_no_file "(label|style)" -- train --model fcrbm --data "$work/gaits" --labels "$work/unknown.csv" --quiet -o "$out/result.crbm"

# ---- MAT and CSV feature files (crbm train) ----------------------------------------------------
for f in mat_dims_tag_1gb mat_name_tag_4gb mat_sparse_cell_4gb mat_empty_variable_8tb; do
  cp "$src/fuzz/$f.mat.in" "$work/$f.mat"
  expect "mat.fuzz_$f" "$f.mat.*damaged MAT" -- train --model crbm --data "$work/$f.mat" --variable train_data --quiet -o "$out/result.crbm"
done
cp "$src/fuzz/mat_function_handle_leak.mat.in" "$work/handle.mat"
expect mat.fuzz_function_handle "handle.mat.*function handle" -- train --model crbm --data "$work/handle.mat" --variable train_data --quiet -o "$out/result.crbm"
cp "$src/cells.mat.in" "$work/cells.mat"
expect mat.missing_variable "cells.mat.*nope.*train_data" -- train --model crbm --data "$work/cells.mat" --variable nope --quiet -o "$out/result.crbm"
head -c 1000 "$work/cells.mat" > "$work/cutmat.mat"
expect mat.truncated "cutmat.mat" -- train --model crbm --data "$work/cutmat.mat" --variable train_data --quiet -o "$out/result.crbm"
echo "hello" > "$work/text.mat"
expect mat.not_mat "text.mat.*(MAT|short)" -- train --model crbm --data "$work/text.mat" --variable x --quiet -o "$out/result.crbm"
printf '1,2\n3\n' > "$work/ragged.csv"
expect csv.ragged "ragged.csv:2" -- train --model crbm --data "$work/ragged.csv" --quiet -o "$out/result.crbm"

# ---- command-line options ---------------------------------------------------------------------
expect cli.unknown_subcommand "(bogus|subcommand|extras)" -- bogus
expect cli.unknown_option "not expected: --bogus" -- generate "$model" --frames 10 --bogus -o "$out/result.bvh"
expect cli.frames_zero "frames" -- generate "$model" --frames 0 -o "$out/result.bvh"
expect cli.frames_negative "frames" -- generate "$model" --frames -5 -o "$out/result.bvh"
expect cli.unknown_model "crbm.*fcrbm.*cdbn" -- train --model bogus --data "$work/gaits" -o "$out/result.crbm"
expect cli.unknown_style "nosuch.*(normal|brisk)" -- generate "$model" --frames 10 --style nosuch -o "$out/result.bvh"
expect cli.bad_blend "blend" -- generate "$model" --frames 10 --blend normal=abc -o "$out/result.bvh"
expect cli.bad_transition "transition" -- generate "$model" --frames 10 --transition normal@x -o "$out/result.bvh"
expect cli.missing_folder "does not exist" -- generate "$model" --frames 10 -o "$out/missing/result.bvh"
expect cli.zero_streams "streams" -- generate "$model" --frames 10 --streams 0 -o "$out/result.bvh"
expect cli.bad_backend_option "cpu.*opencl" -- info --backend bogus

# ---- environment variables --------------------------------------------------------------------
expect env.backend "bogus.*cpu.*opencl" CRBM_BACKEND=bogus -- generate "$model" --frames 10 -o "$out/result.bvh"
# Without the plugin (CRBM_BUILD_OPENCL=OFF) the OpenCL settings are never read: asking for the
# backend must say that it was not built.
no_plugin="built without its OpenCL backend"
[[ $opencl_built == ON ]] && no_plugin=""
expect env.opencl_device "${no_plugin:-CRBM_OPENCL_DEVICE|device}" CRBM_BACKEND=opencl CRBM_OPENCL_DEVICE=99 -- info
mkdir -p "$work/plugins" && echo "not a library" > "$work/plugins/libcrbm-backend-opencl.so"
expect env.backend_path "plugins/libcrbm-backend-opencl.so" CRBM_BACKEND=opencl CRBM_BACKEND_PATH="$work/plugins" -- info
expect env.cache_dir_is_file "${no_plugin:-CRBM_CL_CACHE_DIR}" CRBM_BACKEND=opencl CRBM_CL_CACHE_DIR="$good" -- info
expect env.cpu_gemm "CRBM_CPU_GEMM.*(auto|openblas|eigen)" CRBM_CPU_GEMM=bogus -- info
expect env.cpu_threads "CRBM_CPU_THREADS.*1 to 256" CRBM_CPU_THREADS=zero -- info
expect cli.demo_missing_data "neither a BVH file nor a folder" -- demo --data /nonexistent/x -o "$out/result"
expect cli.demo_output_in_a_file "not a writable folder" -- demo -o "$good/x"

echo "$cases cases, $failures failures"
[[ $cases -ge 30 && $failures -eq 0 ]]
