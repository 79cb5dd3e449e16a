#!/usr/bin/env bash
# `shocklog season` over N simulated sessions (default 50: autocross, 60 s each, seeds
# 1..N, half of them at other clicks): the first run's time and peak RSS, then the second
# run's over the same logs (every session cached), then one more after one new log.
# Usage: scripts/bench_season.sh [N] [SECONDS]. Debug build (`cargo build`), as the
# README's commands use; the ratio of the runs is what it measures.
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-50}
seconds=${2:-60}
dir=${BENCH_DIR:-target/bench-season}
command -v /usr/bin/time >/dev/null || { apt-get update -qq && apt-get install -y -qq time; }
cargo build -q
bin=${CARGO_TARGET_DIR:-target}/debug/shocklog
rm -rf "$dir" && mkdir -p "$dir/logs"
for i in $(seq 1 "$n"); do
  clicks=""
  if [ $((i % 2)) -eq 0 ]; then clicks="--clicks front.heave=4/5"; fi
  # shellcheck disable=SC2086
  "$bin" simulate --scenario autocross --duration "$seconds" --seed "$i" $clicks \
    --out "$dir/logs/s$(printf %03d "$i")" >/dev/null
  rm -f "$dir/logs/s$(printf %03d "$i").mcap"
done
run() {
  /usr/bin/time -f "%e s wall, %M KB peak RSS" "$bin" season "$dir/logs" --out "$dir/season" 2>&1 >/dev/null | tail -2
}
echo "== first run ($n sessions of $seconds s)"; run
echo "== second run (unchanged)"; run
"$bin" simulate --scenario autocross --duration "$seconds" --seed 999 --out "$dir/logs/new" >/dev/null
rm -f "$dir/logs/new.mcap"
echo "== third run (one new log)"; run
