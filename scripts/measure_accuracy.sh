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
# Item 4: frames lost at random (0.1, 1 and 10 %), found per message against the truth.
echo "## lost frames per message: shocklog simulate --drop-rate R, analyse, against the truth"
cargo build --quiet
bin="${CARGO_TARGET_DIR:-target}/debug/shocklog"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
for rate in 0.001 0.01 0.1; do
  "$bin" simulate --scenario autocross --drop-rate "$rate" --out "$work/d$rate" > /dev/null
  "$bin" analyse "$work/d$rate.log" --out "$work/out$rate" > /dev/null 2>&1
  python3 - "$work" "$rate" <<'PY'
import json, sys
work, rate = sys.argv[1], sys.argv[2]
truth = json.load(open(f"{work}/d{rate}.truth.json"))
summary = json.load(open(f"{work}/out{rate}/d{rate}/summary.json"))
dropped = {m["name"]: m["dropped"] for m in truth["sensors"]["messages"]}
for m in summary["data_lost"]["messages"]:
    print(f"drop rate {rate}: {m['name']:<11} period {m['expected_period_ms']:.3f} ms, "
          f"missing {m['frames_missing']} (truth {dropped.get(m['name'])}), {m['missing_percent']:.2f} %")
PY
done
