#!/usr/bin/env bash
# Measures issue 14's figures against the simulator's truth and prints every table of
# docs/analysis.md "Measured accuracy": the track's realism, damper velocity (rate x pot
# noise), roll identification (linear and non-linear, four roads, with and without heave
# dampers) and conditions (per scenario and condition). Debug build (dev profile,
# opt-level 2); about 10-15 minutes on two cores. Usage: scripts/measure_accuracy.sh [SEEDS]
set -euo pipefail
cd "$(dirname "$0")/.."
seeds="${1:-3}"
ex() { echo "## cargo run -p shocklog-sim --example $*"; cargo run --quiet -p shocklog-sim --example "$@"; echo; }
ex realism
ex accuracy_velocity -- --duration 120
ex accuracy_roll -- "$seeds"
ex accuracy_conditions
