#!/usr/bin/env bash
# Times CLBlast's XgemmDirect with candidate parameter sets on the first OpenCL device (see
# tune_clblast.cpp), each in its own process with a time limit, best last. Usage:
#   bench/tune_clblast.sh [build/bin/tune_clblast]
set -u
tool=${1:-build/bin/tune_clblast}
# WGD MDIMCD NDIMCD MDIMAD NDIMBD KWID VWMD VWND PADA PADB
candidates=(
  "32 8 8 8 8 2 4 4 1 1" "32 8 8 8 8 2 1 4 0 0" "32 16 16 16 16 2 2 2 1 1" "16 4 4 4 4 2 4 4 1 1"
  "32 4 8 4 8 2 8 4 1 1" "32 8 4 8 4 2 4 8 1 1" "32 4 4 4 4 2 8 8 1 1" "32 4 4 4 4 2 8 8 0 0"
  "32 2 8 2 8 2 16 4 1 1" "64 8 8 8 8 2 8 8 1 1" "64 16 16 16 16 2 4 4 1 1" "32 4 8 4 8 8 8 4 1 1"
)
results=$(mktemp)
trap 'rm -f "$results"' EXIT
timeout 300 "$tool" | tee -a "$results"
for c in "${candidates[@]}"; do
  # shellcheck disable=SC2086
  timeout 180 "$tool" $c | tee -a "$results" || echo "$c: failed or over 180 s"
done
echo "best:"
grep "harmonic" "$results" | awk '{print $NF, $0}' | sort -g | tail -1 | cut -d' ' -f2-
