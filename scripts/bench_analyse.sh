#!/usr/bin/env bash
# The cost of `analyse` on a 30-minute session (four corner pots and two heave pots at
# 1 kHz, IMU at 200 Hz): the split between reading+decoding, analysing and rendering the
# report (plots and index.html), and the peak memory of the whole run. Usage: scripts/bench_analyse.sh [MINUTES] (default 30).
set -euo pipefail
cd "$(dirname "$0")/.."
minutes=${1:-30}
dir=${BENCH_DIR:-target/bench-data}
mkdir -p "$dir"
command -v /usr/bin/time >/dev/null || { apt-get update -qq && apt-get install -y -qq time; }
# `cargo test --no-run` builds the binary with the same features as the tests (a plain
# `cargo build` would build polars a second time).
cargo test --no-run --quiet
bin=${CARGO_TARGET_DIR:-target}/debug/shocklog
"$bin" simulate --scenario endurance --duration $((minutes * 60)) --pot-rate 1000 --out "$dir/endurance"
/usr/bin/time -v "$bin" analyse "$dir/endurance.log" --out "$dir/reports" > "$dir/analyse.txt" 2> "$dir/analyse-time.txt"
grep -E "read and decoded|report written" "$dir/analyse-time.txt"
awk -F: '/Maximum resident set size/ {gsub(/ /,"",$2); printf "peak RSS %.1f MB\n", $2/1000}' "$dir/analyse-time.txt"
awk '/Elapsed \(wall clock\)/ {print "wall " $NF}' "$dir/analyse-time.txt"
