#!/bin/sh
# Peak memory and time of `shocklog inspect` on the hostile MCAP and DBC files of issue 13
# (items 15 and 16), at the issue's own sizes. Usage:
#   cargo run -p shocklog-ingest --example make_hostile -- DIR
#   scripts/measure_hostile.sh DIR [BINARY]      (default: target/debug/shocklog)
# Prints one line per file: wall seconds, peak RSS in MB, stderr and stdout line counts,
# exit code.
set -u
dir=$1
bin=${2:-target/debug/shocklog}
printf 'x\n' > "$dir/one.log"
printf '(1.000000) can0 001#0100000000000000\n' > "$dir/frame.log"
run() {
    name=$1
    shift
    /usr/bin/time -f '%e %M' -o "$dir/time.txt" timeout 300 "$bin" "$@" \
        > "$dir/out.txt" 2> "$dir/err.txt"
    code=$?
    read -r secs kb <<TIME
$(tail -n 1 "$dir/time.txt")
TIME
    printf '%-14s %8s s %8d MB  stderr %8d lines  stdout %10d bytes  exit %s\n' \
        "$name" "$secs" $((kb / 1024)) "$(wc -l < "$dir/err.txt")" \
        "$(wc -c < "$dir/out.txt")" "$code"
}
run schemas inspect "$dir/schemas.mcap"
run channels inspect "$dir/channels.mcap"
run json inspect "$dir/json.mcap"
run crc inspect "$dir/crc.mcap"
run dbc-big inspect "$dir/frame.log" --dbc "$dir/big.dbc"
run dbc-16mb inspect "$dir/frame.log" --dbc "$dir/16mb.dbc"
run dbc-val inspect "$dir/frame.log" --dbc "$dir/val.dbc"
