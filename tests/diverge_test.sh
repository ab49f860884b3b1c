#!/usr/bin/env bash
# Training that diverges: with --divergence-retries 0 (a learning rate 200x the release's) it stops
# with a clear message and a non-zero exit, writes no model, and keeps the last checkpoint,
# written before the divergence, intact, loadable and finite. By default training goes back to
# the start of the epoch before a diverged one and on at half the rate, up to 3 times: a run at
# 200x still stops, naming the halvings; at rates just past stable, runs finish with a warning
# per diverged epoch and the model's info lists the halvings. With --halved-rate-epochs N the
# warning names the last epoch at the halved rate (when inside the run), the info says how long each halving held,
# and its checkpoint resumes only with that span.
set -u
crbm=$1; work=$2
rm -rf "$work"; mkdir -p "$work"
"$crbm" data synthetic -o "$work/gaits" --takes 2 --frames 200 > /dev/null || exit 1
train() {  # train LR OUT EXTRA...
  local lr=$1 out=$2; shift 2
  "$crbm" train --model fcrbm --data "$work/gaits" --hidden 20 --factors 10 --style-features 5 \
    --order 3 --epochs 30 --lr-scale "$lr" --quiet -o "$out" "$@"
}
fail=0
train 200 "$work/m.crbm" --checkpoint-every 1 --divergence-retries 0 > "$work/log" 2>&1
rc=$?
cat "$work/log"
[[ $rc == 1 ]] || { echo "FAIL: exit code $rc, expected 1"; fail=1; }
grep -q "training diverged in epoch [0-9]*: .*m.crbm was not written; the last checkpoint, .*m.crbm.ckpt (epoch [0-9]*), is intact" "$work/log" \
  || { echo "FAIL: no clear message"; fail=1; }
grep -q "warning" "$work/log" && { echo "FAIL: a repeat with --divergence-retries 0"; fail=1; }
[[ ! -e $work/m.crbm ]] || { echo "FAIL: a model was written"; fail=1; }
# Loading refuses NaN/Inf parameters, so a checkpoint that generates a frame is intact and finite.
# (Longer clips from it may overflow: the parameters just before a divergence are large.)
"$crbm" generate "$work/m.crbm.ckpt" --frames 1 -o "$work/g.bvh" > "$work/log2" 2>&1 \
  || { echo "FAIL: the checkpoint does not load:"; cat "$work/log2"; fail=1; }

# The default: three halvings do not save 200x.
train 200 "$work/d.crbm" > "$work/log3" 2>&1
rc=$?
cat "$work/log3"
[[ $rc == 1 ]] || { echo "FAIL: 200x with repeats: exit code $rc, expected 1"; fail=1; }
grep -q "training diverged in epoch [0-9]* at 0.125 of the learning rate set, which had been halved 3 times after divergences (from epochs [0-9, ]*), the limit of 3 divergence retries: .*d.crbm was not written" "$work/log3" \
  || { echo "FAIL: 200x with repeats: no clear message"; fail=1; }
[[ ! -e $work/d.crbm ]] || { echo "FAIL: 200x with repeats: a model was written"; fail=1; }

# Just past stable, some of these runs diverge and finish at a lower rate (where each rate's runs
# diverge depends on the arithmetic; at least one must be saved by the repeats).
saved=0 earliest_lr=""
for lr in 20 25 30 35 40; do
  out="$work/r$lr.crbm"
  train "$lr" "$out" > "$work/log_$lr" 2> "$work/err_$lr"
  rc=$?
  warned=$(grep -c "^crbm: warning: fcrbm epoch [0-9]* diverged (NaN or Inf): training went back to the start of epoch [0-9]* and on from there at half the learning rate" "$work/err_$lr")
  # Repeats announced: one per warning, or K for "... (K times)".
  repeats=$(sed -n 's/^crbm: warning: fcrbm epoch [0-9]* diverged.*half the learning rate\( (\([0-9]*\) times)\)\{0,1\};.*/\2/p' "$work/err_$lr" \
    | awk '{ n += ($1 == "" ? 1 : $1) } END { print n + 0 }')
  if [[ $rc == 0 ]]; then
    [[ -s $out ]] || { echo "FAIL: lr $lr: exit 0 without a model"; fail=1; continue; }
    listed=$(head -c 4000 "$out" | grep -ao '"crbm.info.rate_halved_at":"[0-9,]*"' | sed 's/.*:"//; s/"//')
    count=$( [[ -n $listed ]] && echo "$listed" | tr ',' '\n' | wc -l || echo 0)
    [[ $count == "$repeats" ]] || { echo "FAIL: lr $lr: $repeats repeats announced, info lists '$listed'"; cat "$work/err_$lr"; fail=1; }
    # The info lists the epochs the warnings say training went back to, each as often.
    backs=$(sed -n 's/.*went back to the start of epoch \([0-9]*\) and on from there at half the learning rate\( (\([0-9]*\) times)\)\{0,1\};.*/\1 \3/p' "$work/err_$lr" \
      | awk '{ n = ($2 == "" ? 1 : $2); for (i = 0; i < n; i++) printf "%s%s", (c++ ? "," : ""), $1 }')
    [[ $backs == "$listed" ]] || { echo "FAIL: lr $lr: the warnings went back to '$backs', info lists '$listed'"; fail=1; }
    if (( warned > 0 )); then
      saved=$((saved + 1))
      first=${listed%%,*}
      if [[ -z $earliest_lr ]] || (( first < earliest )); then earliest=$first; earliest_lr=$lr; fi
      "$crbm" generate "$out" --frames 30 -o "$work/g$lr.bvh" > /dev/null 2>&1 \
        || { echo "FAIL: lr $lr: the saved model does not generate"; fail=1; }
    fi
    echo "lr $lr: finished, repeats at epochs '${listed}'"
  elif [[ $rc == 1 ]]; then
    grep -q "halved 3 times after divergences" "$work/err_$lr" \
      || { echo "FAIL: lr $lr: exit 1 without the limit's message"; cat "$work/err_$lr"; fail=1; }
    [[ ! -e $out ]] || { echo "FAIL: lr $lr: a model was written"; fail=1; }
    echo "lr $lr: diverged past the limit"
  else
    echo "FAIL: lr $lr: exit code $rc"; cat "$work/err_$lr"; fail=1
  fi
done
(( saved > 0 )) || { echo "FAIL: no run was saved by the repeats"; fail=1; }

# A halving that holds for 2 epochs, on the saved run that diverged first: it diverges as
# before, and each warning names the halving's last epoch (the one it went on from + 1) when that
# is inside the 30, and none otherwise. The run may diverge again when the rate returns; it then
# finishes or stops at the limit, as above.
if [[ -n $earliest_lr ]]; then
  out="$work/w.crbm"
  train "$earliest_lr" "$out" --halved-rate-epochs 2 --checkpoint-every 1 > /dev/null 2> "$work/err_w"
  rc=$?
  cat "$work/err_w"
  grep -q "^crbm: warning: fcrbm epoch [0-9]* diverged" "$work/err_w" \
    || { echo "FAIL: --halved-rate-epochs 2: no divergence"; fail=1; }
  while read -r line; do
    from=$(sed -n 's/.*went back to the start of epoch \([0-9]*\) .*/\1/p' <<< "$line")
    until=$(sed -n 's/.*half the learning rate until epoch \([0-9]*\)[ ;].*/\1/p' <<< "$line")
    expect=$(( from + 1 < 30 ? from + 1 : 0 ))
    [[ ${until:-0} == "$expect" ]] \
      || { echo "FAIL: --halved-rate-epochs 2: from epoch $from, until '${until}', expected $expect"; fail=1; }
  done < <(grep "^crbm: warning: fcrbm epoch" "$work/err_w")
  first_w=$(grep -m1 -o "epoch [0-9]* diverged" "$work/err_w")
  first_d=$(grep -m1 -o "epoch [0-9]* diverged" "$work/err_$earliest_lr")
  [[ $first_w == "$first_d" ]] || { echo "FAIL: --halved-rate-epochs 2: first '$first_w', before '$first_d'"; fail=1; }
  if [[ $rc == 0 ]]; then
    head -c 4000 "$out" | grep -aq '"crbm.info.halved_rate_epochs":"2"' \
      || { echo "FAIL: --halved-rate-epochs 2: the info does not say how long a halving held"; fail=1; }
  else
    grep -q "halved 3 times after divergences" "$work/err_w" \
      || { echo "FAIL: --halved-rate-epochs 2: exit $rc without the limit's message"; fail=1; }
  fi
  # Its last checkpoint (after the halvings) resumes only with the span it ran with: another one
  # would change the rate of the epochs already run.
  ckpt="$out.ckpt"
  if [[ -s $ckpt ]] && head -c 65536 "$ckpt" | grep -aq '"crbm.training.rate_halved_at"'; then
    head -c 65536 "$ckpt" | grep -aq '"crbm.training.halved_rate_epochs":"2"' \
      || { echo "FAIL: the checkpoint does not record the halvings' span"; fail=1; }
    train "$earliest_lr" "$work/w0.crbm" --resume "$ckpt" > /dev/null 2> "$work/err_w0"
    rc=$?
    [[ $rc == 1 ]] || { echo "FAIL: resumed with another span: exit code $rc, expected 1"; fail=1; }
    grep -q "w.crbm.ckpt: the training state halved the learning rate after a divergence, from epochs\{0,1\} [0-9, ]*, for 2 epochs; resume with halved-rate epochs 2 (this run has 0)" "$work/err_w0" \
      || { echo "FAIL: resumed with another span: no clear message"; cat "$work/err_w0"; fail=1; }
    [[ ! -e $work/w0.crbm ]] || { echo "FAIL: resumed with another span: a model was written"; fail=1; }
  else
    echo "FAIL: --halved-rate-epochs 2 --checkpoint-every 1 left no checkpoint after a halving"; fail=1
  fi
fi
[[ $fail == 0 ]] && echo "divergence OK"
exit $fail
