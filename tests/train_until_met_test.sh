#!/usr/bin/env bash
# bench/train_until_met.sh, the choice of a training seed by its verdict on validation takes:
#   - a verdict that no model can meet (a speed target of 1e-9) tries every seed, writes nothing,
#     exits 1 and leaves no candidate behind;
#   - the long run alone (--pairs ""), which the small model walks without a jump, is met by the
#     first seed: that model is written, byte for byte the file `crbm train --seed 1` writes;
#   - checks that fail (the default pairs, bandai2's styles, on other data) end it with a hint;
#   - with --own-blends a seed is kept by its blends' positions between its own styles, as its
#     line prints them, and only a kept seed's model is written;
#   - with --blends-between a seed is kept by its blends' verdicts against the reference takes
#     (and with --blend-margin, their speed positions), as the checks print them, and only a kept
#     seed's model is written;
#   - the seed or the output among the training options, a missing output and a bad
#     --own-blends or --blend-margin, both rules at once and a margin alone are usage errors.
#   tests/train_until_met_test.sh CRBM WORK
set -u
crbm=$1; work=$2
here=$(cd "$(dirname "$0")" && pwd)
script=$here/../bench/train_until_met.sh
export CRBM=$crbm CRBM_BACKEND=cpu
rm -rf "$work"; mkdir -p "$work"
"$crbm" data synthetic -o "$work/gaits" --takes 2 --frames 150 > /dev/null || exit 1
small=(--model fcrbm --data "$work/gaits" --hidden 40 --order 4 --factors 20 --style-features 8
       --init-scale 0.1 --cd 2 --batch 50 --epochs 2)
checks=(--frames 60 --long 150 --reference "$work/gaits")
fail=0
leftovers() { compgen -G "$work/.train_until_met.*" > /dev/null; }

bash "$script" --tries 2 "${checks[@]}" --pairs "normal+brisk" --speed 1e-9 -o "$work/none.crbm" \
  -- "${small[@]}" > "$work/log1" 2>&1
rc=$?
cat "$work/log1"
[[ $rc == 1 ]] || { echo "FAIL: unmeetable targets: exit code $rc, expected 1"; fail=1; }
for seed in 1 2; do
  grep -q "^seed $seed: every target: missed (0 of 2 styles, " "$work/log1" \
    || { echo "FAIL: no missed verdict for seed $seed"; fail=1; }
done
grep -q "^seed 3:" "$work/log1" && { echo "FAIL: a third seed beyond --tries 2"; fail=1; }
grep -q "no training seed of 1-2 met every target on the reference; nothing written" "$work/log1" \
  || { echo "FAIL: no clear message when no seed meets them"; fail=1; }
[[ ! -e $work/none.crbm ]] || { echo "FAIL: a model was written though no seed met every target"; fail=1; }
leftovers && { echo "FAIL: candidates left behind"; fail=1; }

bash "$script" --tries 3 "${checks[@]}" --pairs "" -o "$work/kept.crbm" -- "${small[@]}" > "$work/log2" 2>&1
rc=$?
cat "$work/log2"
[[ $rc == 0 ]] || { echo "FAIL: the long run alone: exit code $rc, expected 0"; fail=1; }
grep -q "^seed 1: every target: met (0 of 0 styles, 0 of 0 blends between, 1 of 1 transitions smooth without a freeze)" "$work/log2" \
  || { echo "FAIL: no met verdict for seed 1"; fail=1; }
grep -q "^seed 2:" "$work/log2" && { echo "FAIL: training went on after a seed met every target"; fail=1; }
grep -q "^wrote $work/kept.crbm (training seed 1, the first of 1-3 to meet every target on the reference)" "$work/log2" \
  || { echo "FAIL: no line naming the model written"; fail=1; }
leftovers && { echo "FAIL: candidates left behind"; fail=1; }
# The kept model is seed 1's, byte for byte the file `crbm train --seed 1` writes, and it generates.
"$crbm" train "${small[@]}" --seed 1 --quiet -o "$work/direct.crbm" > /dev/null || fail=1
cmp -s "$work/kept.crbm" "$work/direct.crbm" || { echo "FAIL: the kept model is not training seed 1's"; fail=1; }
"$crbm" generate "$work/kept.crbm" --frames 30 --style brisk -o "$work/kept.bvh" > /dev/null \
  || { echo "FAIL: the kept model does not generate"; fail=1; }

# The default pairs name bandai2's styles, which these takes do not have: a clear error, no model.
bash "$script" --tries 2 "${checks[@]}" -o "$work/pairs.crbm" -- "${small[@]}" > "$work/log3" 2>&1
rc=$?
cat "$work/log3"
[[ $rc == 1 ]] || { echo "FAIL: styles the data lacks: exit code $rc, expected 1"; fail=1; }
grep -q "unknown style 'active'; the model's styles are: bouncy, brisk, normal, stiff, tired" "$work/log3" \
  || { echo "FAIL: no error naming the model's styles"; fail=1; }
grep -q "the checks of seed 1 failed (the default --pairs are bandai2's styles; give --pairs" "$work/log3" \
  || { echo "FAIL: no hint at --pairs"; fail=1; }
[[ ! -e $work/pairs.crbm ]] || { echo "FAIL: a model was written though the checks failed"; fail=1; }
leftovers && { echo "FAIL: candidates left behind"; fail=1; }

# outcome WHAT NAME KEPT RC TRIES WHY NONE MODEL: a rule's run (log_NAME, NAME.crbm) ended as the
# seed its lines kept says (KEPT; "" for none): exit 0, the line naming the file written (WHY) and
# the file byte for byte MODEL, that seed's own training; or exit 1, the line saying NONE and no
# file. No candidate is left behind either way.
outcome() {
  local what=$1 name=$2 kept=$3 rc=$4 tries=$5 why=$6 none=$7 model=$8
  if [[ -n $kept ]]; then
    [[ $rc == 0 ]] || { echo "FAIL: $what kept seed $kept but exited $rc"; fail=1; }
    grep -q "^wrote $work/$name.crbm (training seed $kept, the first of 1-$tries $why)" "$work/log_$name" \
      || { echo "FAIL: $what: no line naming the model written"; fail=1; }
    cmp -s "$work/$name.crbm" "$model" || { echo "FAIL: $what kept another model"; fail=1; }
    echo "$what: kept seed $kept"
  else
    [[ $rc == 1 ]] || { echo "FAIL: $what kept no seed but exited $rc"; fail=1; }
    grep -q "no training seed of 1-$tries $none; nothing written" "$work/log_$name" \
      || { echo "FAIL: $what: no message when no seed is kept"; fail=1; }
    [[ ! -e $work/$name.crbm ]] || { echo "FAIL: $what wrote a model though no seed was kept"; fail=1; }
    echo "$what: no seed kept"
  fi
  leftovers && { echo "FAIL: candidates left behind"; fail=1; }
}

# --own-blends: each seed is kept or rejected by its blend's position between the model's own
# clips of the pair's styles, as its line prints it, and only a kept seed's model is written.
# Two bounds, so that (with this build's small models) one rejects both seeds and one keeps one;
# either outcome is checked against the printed positions.
own_run() {  # own_run L NAME
  local low=$1 name=$2 high rc line position inside kept=""
  high=$(awk -v l="$low" 'BEGIN { print 1 - l }')
  bash "$script" --tries 2 "${checks[@]}" --pairs "normal+brisk" --own-blends "$low" -o "$work/$name.crbm" \
    -- "${small[@]}" > "$work/log_$name" 2>&1
  rc=$?
  cat "$work/log_$name"
  for seed in 1 2; do
    line=$(grep "^seed $seed: \(every blend between\|blends outside\)" "$work/log_$name") || {
      echo "FAIL: --own-blends $low: no line for seed $seed"; fail=1; break
    }
    position=$(grep -o 'normal_brisk[ a-z]* -\?[0-9.]*' <<< "$line" | grep -o -- '-\?[0-9.]*$')
    inside=$(awk -v x="$position" -v l="$low" -v h="$high" 'BEGIN { print (x >= l && x <= h) ? 1 : 0 }')
    if [[ $line == *"every blend between $low and $high"* ]]; then
      [[ $inside == 1 ]] || { echo "FAIL: --own-blends $low: seed $seed kept at $position"; fail=1; }
      kept=$seed
      break
    fi
    [[ $inside == 0 ]] || { echo "FAIL: --own-blends $low: seed $seed rejected at $position"; fail=1; }
  done
  [[ -z $kept ]] || "$crbm" train "${small[@]}" --seed "$kept" --quiet -o "$work/${name}_direct.crbm" > /dev/null || fail=1
  outcome "own-blends $low" "$name" "$kept" "$rc" 2 "whose blends lie between their own styles" \
    "had every blend between its own styles" "$work/${name}_direct.crbm"
}
own_run 0.3 own_narrow
own_run 0 own_wide
bash "$script" --tries 1 "${checks[@]}" --pairs "" --own-blends 0.3 -o "$work/own2.crbm" -- "${small[@]}" > "$work/log5" 2>&1
rc=$?
[[ $rc == 1 ]] && grep -q -- "--own-blends needs blends, with their styles alone" "$work/log5" \
  || { echo "FAIL: --own-blends without blends: exit $rc"; cat "$work/log5"; fail=1; }
[[ ! -e $work/own2.crbm ]] || { echo "FAIL: --own-blends without blends wrote a model"; fail=1; }

# --blends-between: each seed is kept or rejected by its blends' verdicts against the reference
# takes (and with --blend-margin M, by their speed between M and 1 - M of the way). The checks'
# own blend lines (bench/generation_checks.sh on the same seed's model, run here beside it) say
# which seed must be kept. Three settings, so that (with this build's small models) one keeps no
# seed and one keeps the first, and a margin turns the second's keep into a rejection; each
# outcome is checked against the lines.
between_run() {  # between_run PAIR NAME [MARGIN]
  local pair=$1 name=$2 margin=${3:-0} blend=${1/+/_} rc seed line blend_line verdict speed keep kept=""
  local high extra=() kept_line rejected_line
  high=$(awk -v m="$margin" 'BEGIN { print 1 - m }')
  [[ $margin == 0 ]] || extra=(--blend-margin "$margin")
  bash "$script" --tries 3 "${checks[@]}" --pairs "$pair" --blends-between "${extra[@]}" -o "$work/$name.crbm" \
    -- "${small[@]}" > "$work/log_$name" 2>&1
  rc=$?
  cat "$work/log_$name"
  for seed in 1 2 3; do
    [[ -e $work/b_$seed.crbm ]] || "$crbm" train "${small[@]}" --seed "$seed" --quiet -o "$work/b_$seed.crbm" > /dev/null || fail=1
    blend_line=$(bash "$here/../bench/generation_checks.sh" "${checks[@]}" --pairs "$pair" "$work/b_$seed.crbm" \
      | grep "^blend blend_$blend.bvh ")
    verdict=$(grep -o ': \(not \)\?between;' <<< "$blend_line")
    speed=$(sed 's/^[^:]*: speed at \([-0-9.]*\),.*/\1/' <<< "$blend_line")  # against the takes
    keep=$(awk -v x="$speed" -v l="$margin" -v h="$high" -v v="$verdict" \
      'BEGIN { print (v == ": between;" && x >= l && x <= h) ? 1 : 0 }')
    line=$(grep "^seed $seed: \(every blend between\|blends not between\)" "$work/log_$name") || {
      echo "FAIL: --blends-between $pair $margin: no line for seed $seed ($blend_line)"; fail=1; break
    }
    if [[ $margin == 0 ]]; then
      kept_line="seed $seed: every blend between its styles' reference takes"
      rejected_line="seed $seed: blends not between their styles' reference takes: $blend"
    else
      kept_line="seed $seed: every blend between its styles' reference takes, its speed between $margin and $high of the way"
      rejected_line="seed $seed: blends not between their styles' reference takes, or their speed not between $margin and $high of the way: $blend"
      [[ $verdict == ": between;" ]] && rejected_line+=" at $speed"
    fi
    if [[ $keep == 1 ]]; then
      [[ $line == "$kept_line" ]] || { echo "FAIL: --blends-between $pair $margin: seed $seed is kept ($blend_line), but: $line"; fail=1; }
      kept=$seed
      break
    fi
    [[ $line == "$rejected_line" ]] \
      || { echo "FAIL: --blends-between $pair $margin: seed $seed is rejected ($blend_line), but: $line"; fail=1; }
  done
  outcome "blends-between $pair $margin" "$name" "$kept" "$rc" 3 \
    "whose blends lie between their styles' reference takes" \
    "had every blend between its styles' reference takes" "$work/b_$kept.crbm"
}
between_run normal+brisk between_none
between_run brisk+tired between_kept
between_run brisk+tired between_margin 0.495
bash "$script" --tries 1 "${checks[@]}" --pairs "" --blends-between -o "$work/between2.crbm" -- "${small[@]}" > "$work/log6" 2>&1
rc=$?
[[ $rc == 1 ]] && grep -q -- "--blends-between needs blends" "$work/log6" \
  || { echo "FAIL: --blends-between without blends: exit $rc"; cat "$work/log6"; fail=1; }
[[ ! -e $work/between2.crbm ]] || { echo "FAIL: --blends-between without blends wrote a model"; fail=1; }

usage() {  # usage NAME EXPECTED-MESSAGE ARGS...
  local name=$1 message=$2; shift 2
  bash "$script" "$@" > "$work/log_$name" 2>&1
  local rc=$?
  [[ $rc == 2 ]] || { echo "FAIL: $name: exit code $rc, expected 2"; cat "$work/log_$name"; fail=1; }
  grep -q -- "$message" "$work/log_$name" || { echo "FAIL: $name: no '$message'"; cat "$work/log_$name"; fail=1; }
}
usage seed_in_training "'--seed' is set by this script" "${checks[@]}" -o "$work/u.crbm" -- "${small[@]}" --seed 4
usage output_in_training "'-o' is set by this script" "${checks[@]}" -o "$work/u.crbm" -- "${small[@]}" -o "$work/v.crbm"
usage no_output "^usage: " "${checks[@]}" -- "${small[@]}"
usage bad_tries "--tries must be a positive whole number" --tries 0 "${checks[@]}" -o "$work/u.crbm" -- "${small[@]}"
usage no_folder "the output's folder '$work/no/such' does not exist" "${checks[@]}" -o "$work/no/such/u.crbm" -- "${small[@]}"
usage unknown "unknown option '--epochs' (the training options follow --)" --epochs 3 "${checks[@]}" -o "$work/u.crbm" -- "${small[@]}"
usage own_half "--own-blends must be a number in \[0, 0.5), not '0.5'" --own-blends 0.5 "${checks[@]}" -o "$work/u.crbm" -- "${small[@]}"
usage own_text "--own-blends must be a number in \[0, 0.5), not 'a'" --own-blends a "${checks[@]}" -o "$work/u.crbm" -- "${small[@]}"
usage two_rules "--own-blends and --blends-between are two rules: give one" --own-blends 0.3 --blends-between "${checks[@]}" -o "$work/u.crbm" -- "${small[@]}"
usage margin_alone "--blend-margin is a bound of --blends-between: give both" --blend-margin 0.1 "${checks[@]}" -o "$work/u.crbm" -- "${small[@]}"
usage margin_half "--blend-margin must be a number in \[0, 0.5), not '0.5'" --blends-between --blend-margin 0.5 "${checks[@]}" -o "$work/u.crbm" -- "${small[@]}"
[[ ! -e $work/u.crbm ]] || { echo "FAIL: a usage error wrote a model"; fail=1; }

((fail == 0)) && echo "PASS"
exit $fail
