"""cantools decoding speed on a candump -l log: frames per second of parse + decode.

Usage: python3 scripts/cantools_speed.py LOG DBC [MAX_FRAMES]
"""
import sys
import time

import cantools


def main() -> None:
    log, dbc_path = sys.argv[1], sys.argv[2]
    limit = int(sys.argv[3]) if len(sys.argv) > 3 else 10**12
    db = cantools.database.load_file(dbc_path)
    ids = {m.frame_id for m in db.messages}
    frames = values = 0
    start = time.perf_counter()
    with open(log) as f:
        for line in f:
            if frames >= limit:
                break
            parts = line.split()
            if len(parts) < 3 or "#" not in parts[2]:
                continue
            ident, data = parts[2].split("#", 1)
            frame_id = int(ident, 16)
            frames += 1
            if frame_id in ids:
                values += len(db.decode_message(frame_id, bytes.fromhex(data), decode_choices=False))
    elapsed = time.perf_counter() - start
    print(f"cantools {cantools.__version__}: {frames} frames, {values} values in {elapsed:.2f} s: {frames / elapsed:,.0f} frames/s")


if __name__ == "__main__":
    main()
