"""python-can's BLFReader on a BLF: frames per second of reading (inflating the
containers and making a `can.Message` per frame), nothing decoded.

Usage: python3 scripts/python_can_blf_speed.py BLF [MAX_FRAMES]
"""
import sys
import time

import can


def main() -> None:
    path = sys.argv[1]
    limit = int(sys.argv[2]) if len(sys.argv) > 2 else 10**12
    frames = 0
    start = time.perf_counter()
    for _message in can.BLFReader(path):
        frames += 1
        if frames >= limit:
            break
    elapsed = time.perf_counter() - start
    print(f"python-can {can.__version__} BLFReader: {frames} frames in {elapsed:.2f} s, "
          f"{frames / elapsed / 1e6:.3f} M frames/s")


if __name__ == "__main__":
    main()
