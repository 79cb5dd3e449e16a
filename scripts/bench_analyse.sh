#!/usr/bin/env bash
# The cost of `analyse` on a 30-minute session (four corner pots and two heave pots at
# 1 kHz, IMU at 200 Hz): the split between reading+decoding, analysing and rendering the
# report (plots and index.html), and the peak memory of the whole run.
#
# Each configuration runs RUNS times (default 3) and the median is printed: the analysis
# on every core (rayon's default), and on one thread (RAYON_NUM_THREADS=1), which is its
# CPU cost. Ingest is single-threaded either way, so the ratios compare like with like.
# Usage: scripts/bench_analyse.sh [MINUTES...] (default 30), e.g. `30 60 360`: each length
# in turn, with the ratio of each peak to the first length's at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
lengths=("${@:-30}")
runs=${RUNS:-3}
dir=${BENCH_DIR:-target/bench-data}
mkdir -p "$dir"
command -v /usr/bin/time >/dev/null || { apt-get update -qq && apt-get install -y -qq time; }
# `cargo test --no-run` builds the binary with the same features as the tests (a plain
# `cargo build` would build polars a second time).
cargo test --no-run --quiet
bin=${CARGO_TARGET_DIR:-target}/debug/shocklog
median() { sort -n | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}'; }

measure() { # label, then env assignments for the run
  local label=$1; shift
  local read=() analysed=() report=() peak=()
  for _ in $(seq "$runs"); do
    env "$@" /usr/bin/time -v "$bin" analyse "$log" --out "$dir/reports" > "$dir/analyse.txt" 2> "$dir/analyse-time.txt"
    read+=("$(sed -nE 's/.*read and decoded .* in ([0-9.]+) s, analysed in ([0-9.]+) s.*/\1/p' "$dir/analyse-time.txt")")
    analysed+=("$(sed -nE 's/.*read and decoded .* in ([0-9.]+) s, analysed in ([0-9.]+) s.*/\2/p' "$dir/analyse-time.txt")")
    report+=("$(sed -nE 's/.*report written in ([0-9.]+) s.*/\1/p' "$dir/analyse-time.txt")")
    peak+=("$(awk -F: '/Maximum resident set size/ {gsub(/ /, "", $2); print $2 / 1000}' "$dir/analyse-time.txt")")
  done
  local r a p
  r=$(printf '%s\n' "${read[@]}" | median)
  a=$(printf '%s\n' "${analysed[@]}" | median)
  p=$(printf '%s\n' "${report[@]}" | median)
  m=$(printf '%s\n' "${peak[@]}" | median)
  awk -v l="$label" -v r="$r" -v a="$a" -v p="$p" -v m="$m" 'BEGIN {
    printf "%-28s read+decode %.2f s | analysis %.2f s (%.2fx ingest) | report %.2f s | peak RSS %.0f MB\n", l, r, a, a / r, p, m }'
}

declare -A peaks
for minutes in "${lengths[@]}"; do
  if [ ! -f "$dir/endurance-$minutes.log" ] && [ "$minutes" -gt 60 ]; then
    # The simulator stops at an hour (it holds its frames): longer sessions are the
    # 60-minute one over and over, each hour's times shifted on by 3600 s.
    if [ ! -f "$dir/endurance-60.log" ]; then
      "$bin" simulate --scenario endurance --duration 3600 --pot-rate 1000 --out "$dir/endurance-60" > /dev/null
    fi
    hours=$(( (minutes + 59) / 60 ))
    for h in $(seq 0 $((hours - 1))); do
      awk -v shift=$((h * 3600)) -v end=$((minutes * 60 - h * 3600)) '
        /^\(/ { split(substr($1, 2), t, "."); if (NR == 1) t0 = t[1];
                 if (t[1] - t0 >= end) exit;
                 print "(" (t[1] + shift) "." t[2] substr($0, index($0, ")") + 1); next }
        { print }' "$dir/endurance-60.log"
    done > "$dir/endurance-$minutes.log.tmp"
    mv "$dir/endurance-$minutes.log.tmp" "$dir/endurance-$minutes.log"
    cp "$dir/endurance-60.dbc" "$dir/endurance-$minutes.dbc"
  fi
  if [ ! -f "$dir/endurance-$minutes.log" ]; then
    "$bin" simulate --scenario endurance --duration $((minutes * 60)) --pot-rate 1000 --out "$dir/endurance-$minutes" > /dev/null
  fi
  log="$dir/endurance-$minutes.log"
  ls -l "$log" | awk -v m="$minutes" '{printf "== %s min: %s, %.0f MB\n", m, $NF, $5 / 1e6}'
  measure "analysis on every core:"
  peaks[$minutes]=$m
  if [ -z "${SKIP_ONE_THREAD:-}" ]; then measure "analysis on one thread:" RAYON_NUM_THREADS=1; fi
done
first=${lengths[0]}
for minutes in "${lengths[@]}"; do
  awk -v m="$minutes" -v p="${peaks[$minutes]}" -v f="$first" -v q="${peaks[$first]}" 'BEGIN {
    printf "peak RSS %s min: %.0f MB (%.2fx the %s-minute peak)\n", m, p, p / q, f }'
done
