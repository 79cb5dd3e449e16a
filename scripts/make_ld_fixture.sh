#!/usr/bin/env bash
# Regenerates fixtures/corner.ld and fixtures/corner.ldx: a simulated corner session
# (shocklog simulate --scenario corner --duration 20 --seed 7) resampled to MoTeC-style
# channels and written by shocklog's own .ld writer (crates/shocklog-ingest/src/motec/
# writer.rs), through the ignored test that holds the channel list (tests/motec.rs).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --test motec -- --ignored --exact write_the_ld_fixture
ls -l fixtures/corner.ld fixtures/corner.ldx
