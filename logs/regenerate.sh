#!/usr/bin/env bash
# Regenerates the sample sessions of logs/: the paper's car with heave dampers at its chosen
# clicks (corner 3/4, heave 5/6: the default vehicle), and the same car with corner dampers
# only at the paper's no-heave clicks (5/6), so a report shows the paper's contradiction.
# Same seed, same bytes: rerunning changes nothing unless the simulator changed.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
shocklog=${CARGO_TARGET_DIR:-target}/release/shocklog
"$shocklog" simulate --scenario slalom --out logs/slalom
"$shocklog" simulate --scenario slalom --clicks corner=5/6,heave=none --out logs/slalom-no-heave
"$shocklog" simulate --scenario autocross --out logs/autocross
"$shocklog" simulate --scenario autocross --clicks corner=5/6,heave=none --out logs/autocross-no-heave
