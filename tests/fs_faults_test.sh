#!/usr/bin/env bash
# File-system faults (docs/reliability.md): every output of crbm (a model, a checkpoint, BVH, a
# features CSV, a viewer page, a cleaned-up take) written
#   - past RLIMIT_FSIZE (ulimit -f),
#   - into a full file system (a 64 KiB tmpfs, where this user may mount one),
#   - into a read-only folder (a read-only bind mount as root, permissions otherwise),
#   - into a folder that vanishes while training runs,
# must fail with a clear message and exit 1, leave no partial or temporary file, and keep the
# previous file byte for byte. And a model file read while other processes keep replacing it
# gives the old model or the new one, never a mixture.
set -u
crbm=$1
work=$(mktemp -d)
mounts=()
cleanup() {
  for m in "${mounts[@]}"; do umount "$m" 2> /dev/null; done
  chmod -R u+w "$work" 2> /dev/null
  rm -rf "$work"
}
trap cleanup EXIT
failures=0
fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}

"$crbm" data synthetic -o "$work/data" --takes 1 --frames 120 > /dev/null || exit 1
model_args=(train --model crbm --data "$work/data" --hidden 40 --order 3 --epochs 2 --quiet)
"$crbm" "${model_args[@]}" -o "$work/m.crbm" > /dev/null || exit 1
"$crbm" "${model_args[@]}" --seed 2 -o "$work/m2.crbm" > /dev/null || exit 1
take=$work/data/$(ls "$work/data" | grep '\.bvh$' | head -1)

# The commands, each writing its output to $1 (a path in the folder under test).
write_model() { "$crbm" "${model_args[@]}" --seed 3 -o "$1"; }
write_checkpoint() { "$crbm" "${model_args[@]}" --seed 3 --checkpoint-every 1 -o "${1%.ckpt}"; }
write_bvh() { "$crbm" generate "$work/m.crbm" --frames 200 -o "$1"; }
write_csv() { "$crbm" generate "$work/m.crbm" --frames 400 --features "$1"; }
write_html() { "$crbm" view "$take" -o "$1"; }
write_clean() { "$crbm" data clean-feet "$take" -o "$1"; }
outputs=(model:m.crbm checkpoint:m.crbm.ckpt bvh:walk.bvh csv:f.csv html:page.html clean:clean.bvh)

# Each output in folder $1 under fault $2 ($3: a command that sets the fault, run in a subshell
# before the write; $4: a regex the message must match). The previous file is a copy of the
# first model; afterwards it must be unchanged and the folder hold nothing else.
check_fault() {
  local dir=$1 fault=$2 setup=$3 expect=$4
  for item in "${outputs[@]}"; do
    local kind=${item%%:*} file=${item#*:}
    local target=$dir/$file
    local before
    before=$(ls -A "$dir" | sort)
    out=$( (eval "$setup" && "write_$kind" "$target") 2>&1)
    rc=$?
    if [[ $rc != 1 ]]; then fail "$fault, $kind: exit $rc, not 1: $out"; fi
    if ! grep -Eq "crbm: error: .*$expect" <<< "$out"; then fail "$fault, $kind: unclear message: $out"; fi
    if ! cmp -s "$dir/previous" "$work/m.crbm"; then fail "$fault, $kind: the previous file changed"; fi
    if [[ $(ls -A "$dir" | sort) != "$before" ]]; then
      fail "$fault, $kind: the folder changed: $(ls -A "$dir" | tr '\n' ' ')"
    fi
  done
}

# 1. RLIMIT_FSIZE: 16 KiB, more than the previous file needs but less than every output.
mkdir "$work/limit"
cp "$work/m.crbm" "$work/limit/previous"
for item in "${outputs[@]}"; do cp "$work/m.crbm" "$work/limit/${item#*:}"; done
# Each output's own previous version must also survive: compare them all afterwards.
check_fault "$work/limit" "file size limit" "ulimit -f 16" "File too large"
for item in "${outputs[@]}"; do
  cmp -s "$work/limit/${item#*:}" "$work/m.crbm" || fail "file size limit: ${item#*:} was replaced or damaged"
done
echo "file size limit: checked ${#outputs[@]} outputs"

# 2. A full file system: a 64 KiB tmpfs whose free space a filler takes.
mkdir "$work/full"
if mount -t tmpfs -o size=64k tmpfs "$work/full" 2> /dev/null; then
  mounts+=("$work/full")
  cp "$work/m.crbm" "$work/full/previous"
  dd if=/dev/zero of="$work/full/filler" bs=4k 2> /dev/null
  check_fault "$work/full" "full file system" "true" "No space left on device"
  echo "full file system: checked ${#outputs[@]} outputs"
else
  echo "full file system: not checked (this user may not mount a tmpfs); RLIMIT_FSIZE above covers the write failing"
fi

# 3. A read-only folder.
mkdir "$work/ro"
cp "$work/m.crbm" "$work/ro/previous"
if [[ $(id -u) == 0 ]]; then
  if mount --bind "$work/ro" "$work/ro" && mount -o remount,ro,bind "$work/ro"; then
    mounts+=("$work/ro")
    check_fault "$work/ro" "read-only folder" "true" "Read-only file system"
  else
    echo "read-only folder: not checked (root may not bind-mount here)"
  fi
else
  chmod a-w "$work/ro"
  check_fault "$work/ro" "read-only folder" "true" "Permission denied"
fi
echo "read-only folder: done"

# 4. The output folder vanishes while training runs: the next checkpoint (or the model) fails
# with the folder named, and nothing is written anywhere else.
mkdir "$work/vanish"
"$crbm" train --model crbm --data "$work/data" --hidden 40 --order 3 --epochs 5000 --quiet \
  --checkpoint-every 1 -o "$work/vanish/m.crbm" > "$work/vanish.log" 2>&1 &
pid=$!
for _ in $(seq 1 200); do [[ -f $work/vanish/m.crbm.ckpt ]] && break; sleep 0.05; done
mv "$work/vanish" "$work/gone"  # the path vanishes at once (rm -rf would race the next checkpoint)
rm -rf "$work/gone"
wait $pid
rc=$?
[[ $rc == 1 ]] || fail "vanished folder: exit $rc, not 1: $(cat "$work/vanish.log")"
grep -q "does not exist" "$work/vanish.log" || fail "vanished folder: unclear message: $(cat "$work/vanish.log")"
[[ ! -e $work/vanish ]] || fail "vanished folder: it came back: $(ls -A "$work/vanish")"
echo "vanished folder: exit $rc"

# 5. Readers of a model file that writers keep replacing see one model or the other.
"$crbm" generate "$work/m.crbm" --frames 3 --features "$work/a.csv" > /dev/null
"$crbm" generate "$work/m2.crbm" --frames 3 --features "$work/b.csv" > /dev/null
cmp -s "$work/a.csv" "$work/b.csv" && fail "the two models generate the same frames"
cp "$work/m.crbm" "$work/shared.crbm"
(
  for i in $(seq 1 15); do
    "$crbm" "${model_args[@]}" --seed $((1 + i % 2)) -o "$work/shared.crbm" > /dev/null || exit 1
  done
) &
writer=$!
reads=0
mixed=0
while kill -0 $writer 2> /dev/null; do
  "$crbm" generate "$work/shared.crbm" --frames 3 --features "$work/read.csv" > /dev/null 2>&1 || {
    fail "a read failed while the file was replaced"
    break
  }
  reads=$((reads + 1))
  cmp -s "$work/read.csv" "$work/a.csv" || cmp -s "$work/read.csv" "$work/b.csv" || mixed=$((mixed + 1))
done
wait $writer || fail "the writer failed"
[[ $mixed == 0 ]] || fail "$mixed of $reads reads gave neither model"
((reads > 0)) || fail "no read overlapped the writes"
echo "concurrent replacement: $reads reads, each one model or the other"

leftover=$(find "$work" -name '*.tmp.*' | head -5)
[[ -z $leftover ]] || fail "temporary files left: $leftover"
if ((failures)); then
  echo "$failures failure(s)"
  exit 1
fi
echo "file-system faults OK"
