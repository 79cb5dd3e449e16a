"""python-can's reader of a BLF, TRC or MF4 file: frames per second of reading (for BLF
inflating the containers; for TRC splitting and parsing the lines; a `can.Message` per
frame), nothing decoded. The reader is python-can's for the file's suffix
(`can.LogReader`).

    python3 scripts/python_can_speed.py FILE [MAX_FRAMES]

With `--trc-from CANDUMP OUT [MAX_FRAMES]` it first writes the frames of a candump log
as a TRC with python-can's `TRCWriter` (file version 2.1, its default columns), the
reference file the ingest bench's TRC leg is compared with.
"""
import sys
import time

import can


def trc_from(candump: str, out: str, limit: int) -> None:
    frames = 0
    with can.TRCWriter(out) as writer:
        for message in can.CanutilsLogReader(candump):
            writer.on_message_received(message)
            frames += 1
            if frames >= limit:
                break
    print(f"python-can {can.__version__} TRCWriter: {frames} frames of {candump} to {out}")


def main() -> None:
    if sys.argv[1] == "--trc-from":
        limit = int(sys.argv[4]) if len(sys.argv) > 4 else 10**12
        trc_from(sys.argv[2], sys.argv[3], limit)
        return
    path = sys.argv[1]
    limit = int(sys.argv[2]) if len(sys.argv) > 2 else 10**12
    frames = 0
    reader = can.LogReader(path)
    start = time.perf_counter()
    for _message in reader:
        frames += 1
        if frames >= limit:
            break
    elapsed = time.perf_counter() - start
    print(f"python-can {can.__version__} {type(reader).__name__}: {frames} frames of {path} "
          f"in {elapsed:.2f} s, {frames / elapsed / 1e6:.3f} M frames/s")


if __name__ == "__main__":
    main()
