#!/usr/bin/env bash
# Regenerates the sample sessions of logs/: one autocross lap of the paper's car with heave
# dampers at its chosen clicks (corner 3/4, heave 5/6: the default vehicle), and the same
# lap with corner dampers only at the paper's no-heave clicks (5/6), so a report shows the
# paper's contradiction. Same seed, same bytes: rerunning changes nothing unless the
# simulator changed. The MCAP copies (`logs/*.mcap`, with the DBC and vehicle attached)
# are written too but not committed (git ignores them): run this to get them.
set -euo pipefail
cd "$(dirname "$0")/.."
run() { cargo run --quiet -- "$@"; }
run simulate --scenario autocross --out logs/autocross
run simulate --scenario autocross --clicks corner=5/6,heave=none --out logs/autocross-no-heave
