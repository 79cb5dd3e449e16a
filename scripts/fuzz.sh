#!/usr/bin/env bash
# Builds the cargo-fuzz targets in fuzz/ and runs each for SECONDS (default 60).
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]
#   FUZZ_RUNS=10000000 scripts/fuzz.sh 1800 TARGET   # stop at 10 M executions or 30 min
#
# Needs `cargo install cargo-fuzz`. The toolchain here is stable, so the nightly-only
# flags cargo-fuzz passes (-Zsanitizer=address) are enabled with RUSTC_BOOTSTRAP=1.
# Build output goes to fuzz/target, the growing corpus to fuzz/corpus/TARGET (seeded here
# from a few valid inputs), crashes to fuzz/artifacts/TARGET (all three are gitignored).
# Everything runs under `nice -n 19`. Exits 1 if any target found a crash, timeout or
# out-of-memory input.
set -euo pipefail

SECS="${1:-60}"
shift || true
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
FUZZ="$ROOT/fuzz"
ALL_TARGETS=(candump_log_line candump_stdout_line asc_lines trc_lines dbc_decode ingest_lines mcap_ingest blf mdf4 csv_ingest motec vehicle_file)
if [ "$#" -gt 0 ]; then TARGETS=("$@"); else TARGETS=("${ALL_TARGETS[@]}"); fi

# The main build (for the MCAP seeds) keeps its own target dir and a plain toolchain.
MAIN_TARGET_DIR="${CARGO_TARGET_DIR:-$ROOT/target}"
export RUSTC_BOOTSTRAP=1
export CARGO_TARGET_DIR="$FUZZ/target"
NICE=(nice -n 19)

if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "cargo-fuzz is not installed: cargo install cargo-fuzz" >&2
    exit 2
fi

echo "== building fuzz targets (release + debug assertions, ASan, coverage instrumentation)"
"${NICE[@]}" cargo fuzz build --fuzz-dir "$FUZZ"

# --- seed corpus -----------------------------------------------------------------------
seed() { # seed TARGET NAME CONTENT (printf format, so \n and \x00 work)
    local dir="$FUZZ/corpus/$1"
    mkdir -p "$dir"
    # shellcheck disable=SC2059
    printf "$3" >"$dir/seed-$2"
}

LOG_LINES=(
    '(1765432100.000000) can0 123#DEADBEEF'
    '(1765432100.000100) can0 12345678#0011223344556677'
    '(1765432100.000200) vcan1 7FF#R'
    '(1765432100.000300) can0 123#R5'
    '(1765432100.000400) can0 123#1122334455667788_C'
    '(1765432100.000500) can0 600##3000102030405060708090A0B0C0D0E0F'
    '(1765432100.000600) can0 20000080#0004000000000000 T'
    '(1765432100.000700) can0 456#11.22.33'
    'DROPCOUNT: dropped 3 CAN frames on '"'"'can0'"'"' socket (total drops 10)'
    '# comment'
)
STDOUT_LINES=(
    '  can0  123   [4]  DE AD BE EF'
    ' (1765432100.850870)  can0  123   [4]  DE AD BE EF'
    ' (2025-12-11 05:48:20.850870)  can0  600  [12]  00 11 22 33 44 55 66 77 88 99 AA BB'
    '  can0  1F334455  [2]  remote request'
    ' (000.000100)  can0  RX - -  123   [2]  01 02'
)
ASC_TEXT='date Thu Dec 11 05:48:20.000 pm 2025\nbase hex  timestamps absolute\ninternal events logged\nBegin Triggerblock Thu Dec 11 05:48:20.000 pm 2025\n   0.000000 Start of measurement\n   0.001234 1  123             Rx   d 8 11 22 33 44 55 66 77 88\n   0.002000 1  12345678x       Rx   d 2 AA BB\n   0.003000 1  456             Rx   r\n   0.004000 CANFD   1 Rx        600  name                      1 0 d 12 00 11 22 33 44 55 66 77 88 99 AA BB\n   0.005000 1  ErrorFrame\nEnd TriggerBlock\n'
ASC_DEC='base dec  timestamps relative\n   0.001000 1  291             Rx   d 2 1 2\n   0.001000 1  291             Rx   d 2 3 4\n'

# Lines are written with printf '%s' (as data, not as a format).
for i in "${!LOG_LINES[@]}"; do
    mkdir -p "$FUZZ/corpus/candump_log_line"
    printf '%s' "${LOG_LINES[$i]}" >"$FUZZ/corpus/candump_log_line/seed-$i"
done
for i in "${!STDOUT_LINES[@]}"; do
    mkdir -p "$FUZZ/corpus/candump_stdout_line"
    printf '%s' "${STDOUT_LINES[$i]}" >"$FUZZ/corpus/candump_stdout_line/seed-$i"
done
seed asc_lines 0 "$ASC_TEXT"
seed asc_lines 1 "$ASC_DEC"
TRC_V21=';$FILEVERSION=2.1\n;$STARTTIME=46006.5\n;$COLUMNS=N,O,T,B,I,d,R,L,D\n      1      1059.900 DT 1      0300 Rx -  2    12 34\n      2      1060.000 FE 2  18FEF1FE Tx -  9    00 01 02 03 04 05 06 07 08 09 0A 0B\n      3      1060.100 RR 1      0123 Rx -  4\n      4      1060.200 ER 1         - Rx -  5    04 00 08 00 00\n'
TRC_V1='     1)      1059  0300  8  00 11 22 33 44 55 66 77\n;$FILEVERSION=1.3\n     2)      1059.901 1  Rx        0300 -  2  12 34\n'
seed trc_lines 0 "$TRC_V21"
seed trc_lines 1 "$TRC_V1"

DBC_TEXT='VERSION ""\n\nNS_ :\n\nBS_:\n\nBU_: ECU\n\nBO_ 291 Intel: 8 ECU\n SG_ Speed : 0|16@1+ (0.01,0) [0|655.35] "m/s" ECU\n SG_ Temp : 16|8@1- (0.5,-40) [0|0] "degC" ECU\n\nBO_ 1110 Moto: 8 ECU\n SG_ Pos : 7|12@0+ (0.1,0) [0|0] "mm" ECU\n SG_ F : 39|32@0- (1,0) [0|0] "" ECU\n\nBO_ 2147488256 Mux: 64 ECU\n SG_ M M : 0|8@1+ (1,0) [0|0] "" ECU\n SG_ S2 m1M : 8|4@1+ (1,0) [0|0] "" ECU\n SG_ A m0 : 16|16@1+ (1,0) [0|0] "" ECU\n SG_ W : 448|64@1- (1,0) [0|0] "" ECU\n\nVAL_ 291 Temp 0 "Cold" 1 "Warm" ;\nSIG_VALTYPE_ 1110 F : 1;\nSG_MUL_VAL_ 2147488256 S2 M 1-2;\nSG_MUL_VAL_ 2147488256 A S2 0-3, 8-9;\n'
seed dbc_decode 0 "${DBC_TEXT}\\x00\\x08\\x01\\x02\\x03\\x04\\x05\\x06\\x07\\x08\\x03\\xff\\xff\\xff\\x40$(printf '\\x%02x' $(seq 0 63))"
seed dbc_decode 1 "${DBC_TEXT}"

seed ingest_lines 0 "$(printf '%s\\n' "${LOG_LINES[@]}")"
seed ingest_lines 1 "$(printf '%s\\n' "${STDOUT_LINES[@]}")"
seed ingest_lines 2 "$ASC_TEXT"
seed ingest_lines 3 '(1765432100.000000) can0 123#0102030405060708\n(1765432100.001000) can0 00001200#0100000000000000\n(1765432100.002000) can0 400##1FFFFFFFFFFFFFFFF\n'

# MCAP seeds: the fixture log exported by shocklog (zstd chunks, DBC attached, summary),
# and the same file cut short.
mkdir -p "$FUZZ/corpus/mcap_ingest"
(cd "$ROOT" && "${NICE[@]}" env -u RUSTC_BOOTSTRAP CARGO_TARGET_DIR="$MAIN_TARGET_DIR" cargo run --quiet -- export fixtures/small.log -o "$FUZZ/corpus/mcap_ingest/seed-0.mcap" 2>/dev/null || true)
if [ -f "$FUZZ/corpus/mcap_ingest/seed-0.mcap" ]; then
    head -c 700 "$FUZZ/corpus/mcap_ingest/seed-0.mcap" >"$FUZZ/corpus/mcap_ingest/seed-1"
fi
# MoTeC .ld seeds: the fixture's header, channel list and first samples, and the whole
# header alone.
mkdir -p "$FUZZ/corpus/motec"
head -c 8192 "$ROOT/fixtures/corner.ld" >"$FUZZ/corpus/motec/seed-0"
head -c 1762 "$ROOT/fixtures/corner.ld" >"$FUZZ/corpus/motec/seed-1"
# BLF: python-can's fixture (zlib containers of 1 KiB) and the same file cut short.
mkdir -p "$FUZZ/corpus/blf"
cp "$ROOT/fixtures/python-can.blf" "$FUZZ/corpus/blf/seed-0.blf"
head -c 1500 "$ROOT/fixtures/python-can.blf" >"$FUZZ/corpus/blf/seed-1"
# MDF4 seeds: python-can MF4Writer and asammdf files (scripts/compare_mdf4.py --fixtures).
mkdir -p "$FUZZ/corpus/mdf4"
for f in "$ROOT"/crates/shocklog-ingest/tests/fixtures/mdf4/*.mf4; do cp "$f" "$FUZZ/corpus/mdf4/seed-$(basename "$f")"; done

# CSV: a MoTeC-style export, an AiM-style one with `;` and decimal commas, plain with
# units in the header and bad rows.
seed csv_ingest 0 '"Format","MoTeC CSV File",,,"Workbook",""\n"Venue","Calder Park"\n"Sample Rate","500.000","Hz"\n\n"Time","Distance","Damper Pos FL"\n"s","m","mm"\n\n"0.000","0.0","25.10"\n"0.002","0.03",""\n'
seed csv_ingest 1 'Format;AiM CSV File\nTime;10:00 AM\nBeacon Markers;1,5;3,0\n\ntime;GPS Speed;Lap\ns;km/h;\n0,000;54,0;Out\n0,010;54,5;Out\n'
seed csv_ingest 2 'time_s,pot_fl [mm],pot_fr (mm)\n0.0,1,2\n0.1,1\n0.1,x,2\n0.05,1,2,3\n,1,2\n0.2,"open\n'

# Vehicle file: TOML, a NUL, then the dyno CSV. The shipped car; the car without heave
# dampers and with an inline dyno table; a CSV with comments, `bump` and negative rebound.
VEHICLE_DIR="$FUZZ/corpus/vehicle_file"
mkdir -p "$VEHICLE_DIR"
{ cat "$ROOT/vehicles/fs2019.toml"; printf '\0'; cat "$ROOT/vehicles/fs2019-dyno.csv"; } >"$VEHICLE_DIR/seed-0"
sed -e '/^\[front.heave_damper\]/,/^$/d' -e '/^\[rear.heave_damper\]/,/^$/d' \
    -e 's|^csv = "fs2019-dyno.csv"|velocities_mm_s = [25, 50, 100]\ncompression = { 3 = [680, 420, 400], 5 = [760, 680, 733] }\nrebound = { 4 = [520, 340, 320], 6 = [560, 440, 480] }|' \
    "$ROOT/vehicles/fs2019.toml" >"$VEHICLE_DIR/seed-1"
{ cat "$ROOT/vehicles/fs2019.toml"; printf '\0# comment\ndirection,setpoint,v10,v3000\nbump,3,1,2\nbump,5,3,4\nrebound,4,-1,-2\nrebound,6,5,6\n'; } >"$VEHICLE_DIR/seed-2"

# --- runs ------------------------------------------------------------------------------
status=0
summary=()
for target in "${TARGETS[@]}"; do
    log="$FUZZ/artifacts/$target.log"
    mkdir -p "$FUZZ/artifacts/$target"
    echo "== $target: fuzzing for ${SECS}s"
    started=$(date +%s)
    set +e
    # ingest_lines reads on worker threads: LeakSanitizer's check at exit can race a
    # joined thread still running its thread-local destructors (std's channel context)
    # and report that as a leak (google/sanitizers#1836), so leaks are not checked there.
    leaks=()
    if [ "$target" = ingest_lines ]; then leaks=(-detect_leaks=0); fi
    "${NICE[@]}" cargo fuzz run --fuzz-dir "$FUZZ" "$target" -- "${leaks[@]}" \
        -max_total_time="$SECS" ${FUZZ_RUNS:+-runs="$FUZZ_RUNS"} -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
        >"$log" 2>&1
    rc=$?
    set -e
    # (greps that find nothing must not end the script: || true)
    runs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -oE '[0-9]+$' | tail -1 || true)
    if [ -z "$runs" ]; then # no final stats (a crash): the last status line's #N
        runs=$(grep -oE '^#[0-9]+' "$log" | tail -1 | tr -d '#' || true)
    fi
    secs=$(grep -E '^Done [0-9]+ runs in [0-9]+ second' "$log" | tail -1 | grep -oE 'in [0-9]+' | grep -oE '[0-9]+' || true)
    if [ -z "$secs" ]; then secs=$(( $(date +%s) - started )); fi
    cov=$(grep -oE 'cov: [0-9]+' "$log" | tail -1 | grep -oE '[0-9]+' || true)
    corpus=$(find "$FUZZ/corpus/$target" -type f | wc -l)
    rate="?"
    if [ -n "${runs:-}" ] && [ -n "${secs:-}" ] && [ "$secs" -gt 0 ]; then rate=$((runs / secs)); fi
    line="$target: executions ${runs:-?} (${rate}/s), coverage ${cov:-?}, corpus $corpus"
    if [ "$rc" -ne 0 ]; then
        status=1
        artifact=$(grep -oE 'Test unit written to [^ ]+' "$log" | tail -1 | sed 's/Test unit written to //' || true)
        panic=$(grep -m1 -E "panicked at|ERROR: (libFuzzer|AddressSanitizer)" -A1 "$log" | tr '\n' ' ' || true)
        line="$line, FINDING (exit $rc): ${panic:-see $log}"
        if [ -n "${artifact:-}" ] && [ -f "$artifact" ]; then
            line="$line; input $artifact hex $(od -An -v -tx1 "$artifact" | tr -d ' \n' | cut -c1-512)"
        fi
    else
        line="$line, no crash"
    fi
    echo "$line"
    summary+=("$line")
done

echo "== summary (${SECS}s per target; logs in fuzz/artifacts/TARGET.log)"
printf '%s\n' "${summary[@]}"
exit "$status"
