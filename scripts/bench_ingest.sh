#!/usr/bin/env bash
# Ingest speed and memory on the synthetic bus (4 pots at 1 kHz, IMU at 500 Hz, 20 ECU
# IDs): criterion's throughput against a line-split baseline in the same run, peak memory
# of a whole `shocklog inspect` against the size of the decoded output, and cantools on
# the same file (frames per second of each, and the ratio); the same frames as a BLF read
# by python-can's BLFReader (frames per second) beside criterion's BLF group; the first
# 1 M frames as a TRC written by python-can's TRCWriter, read by its TRCReader and by
# criterion's TRC group (SHOCKLOG_BENCH_TRC); with asammdf
# and python-can installed, the MDF4 leg (scripts/bench_mdf4.py) against MF4Reader and asammdf.
# Usage: scripts/bench_ingest.sh [FRAMES] (default 5000000). Needs python3; cantools is
# measured when it is installed (pip install cantools), python-can likewise.
set -euo pipefail
cd "$(dirname "$0")/.."
frames=${1:-5000000}
dir=${BENCH_DIR:-target/bench-data}
command -v /usr/bin/time >/dev/null || { apt-get update -qq && apt-get install -y -qq time; }
# The dev profile builds dependencies optimised and shocklog at opt-level 2, so the bench
# shares the test build instead of compiling polars a second time for `release`.
cargo run --quiet --example make_bench_log -- "$dir" "$frames" 1
bin=target/debug/shocklog
cargo build --quiet
echo "== peak memory: shocklog inspect on $frames frames"
/usr/bin/time -v "$bin" inspect "$dir/bench.log" --dbc "$dir/bench.dbc" --json > "$dir/inspect.json" 2> "$dir/time.txt" || true
peak_kb=$(awk -F: '/Maximum resident set size/ {gsub(/ /,"",$2); print $2}' "$dir/time.txt")
wall=$(awk '/Elapsed \(wall clock\)/ {print $NF}' "$dir/time.txt")
samples=$(python3 -c "import json; d=json.load(open('$dir/inspect.json')); print(sum(s['samples'] for s in d['signals']))")
python3 - "$peak_kb" "$samples" "$wall" "$frames" <<'PY'
import sys
peak_kb, samples, wall, frames = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3], int(sys.argv[4])
decoded = samples * 16  # an i64 time and an f64 value per sample
print(f"decoded samples {samples}, decoded output {decoded/1e6:.1f} MB, peak RSS {peak_kb/1e3:.1f} MB, "
      f"ratio {peak_kb*1e3/decoded:.2f} (target <= 2), wall {wall}")
PY
if python3 -c "import cantools" 2>/dev/null; then
  echo "== cantools on the first 500000 frames of the same log"
  python3 scripts/cantools_speed.py "$dir/bench.log" "$dir/bench.dbc" 500000
fi
if python3 -c "import can" 2>/dev/null; then
  echo "== python-can's BLFReader on the first 1000000 frames of bench.blf (the same frames)"
  python3 scripts/python_can_speed.py "$dir/bench.blf" 1000000
  echo "== python-can's TRCReader on the first 1000000 frames as a TRC 2.1 written by its TRCWriter"
  python3 scripts/python_can_speed.py --trc-from "$dir/bench.log" "$dir/bench.trc" 1000000
  python3 scripts/python_can_speed.py "$dir/bench.trc"
  export SHOCKLOG_BENCH_TRC="$dir/bench.trc"
fi
if python3 -c "import asammdf, can" 2>/dev/null; then
  echo "== MDF4 bench files, python-can MF4Reader and asammdf on them"
  python3 scripts/bench_mdf4.py "$dir/mdf4"
  export SHOCKLOG_BENCH_MF4_DIR="$dir/mdf4"
fi
echo "== criterion (dev profile, shocklog at opt-level 2)"
SHOCKLOG_BENCH_FRAMES=$frames cargo bench --profile dev --bench ingest -- --noplot
