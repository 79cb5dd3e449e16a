#!/usr/bin/env python3
"""Write the MDF4 ingest bench's files and time the Python references on them.

`DIR/bench_can.mf4`: FRAMES CAN frames (IDs 0x100, 0x200, 0x201 and 20 ECU IDs as the
synthetic bench bus has them, 8 random bytes) in a `CAN_DataFrame` group laid out as
python-can's MF4Writer lays it out (written through asammdf in one append, since
MF4Writer's per-message path would take hours for millions of frames), transposed-DZ
compressed. `DIR/bench_values.mf4`: 8 float64 channels at 1 kHz in two groups,
uncompressed, about VALUES_MB megabytes of records.

Then it times python-can's `MF4Reader` iterating the first 200000 frames and asammdf
reading every value channel, and prints both rates; `cargo bench --bench ingest` reads the
same files when `SHOCKLOG_BENCH_MF4_DIR=DIR` is set (scripts/bench_ingest.sh does both).

Usage: scripts/bench_mdf4.py DIR [FRAMES] [VALUES_MB] (defaults 2000000, 100)
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from asammdf import MDF, Signal
from asammdf.blocks.v4_blocks import SourceInformation
from asammdf.blocks import v4_constants as v4c
from can.io.mf4 import MF4Reader, STD_DTYPE


def write_can(path: Path, frames: int) -> None:
    rng = np.random.default_rng(1)
    ids = np.array([0x100, 0x200, 0x201] + [0x300 + i for i in range(20)], dtype="<u4")
    samples = np.zeros(frames, dtype=STD_DTYPE)
    samples["CAN_DataFrame.BusChannel"] = 1
    samples["CAN_DataFrame.ID"] = ids[rng.integers(0, len(ids), frames)]
    samples["CAN_DataFrame.DLC"] = 8
    samples["CAN_DataFrame.DataLength"] = 8
    samples["CAN_DataFrame.DataBytes"][:, :8] = rng.integers(0, 256, (frames, 8), dtype=np.uint8)
    timestamps = np.arange(frames) * 2e-4
    mdf = MDF(version="4.10")
    source = SourceInformation(source_type=v4c.SOURCE_BUS, bus_type=v4c.BUS_TYPE_CAN)
    mdf.append(Signal(name="CAN_DataFrame", samples=samples, timestamps=timestamps,
                      source=source, flags=Signal.Flags.stream_sync), acq_name="CAN",
               acq_source=source)
    mdf.save(str(path), compression=2, overwrite=True)


def write_values(path: Path, megabytes: int) -> None:
    rng = np.random.default_rng(2)
    records = megabytes * 1_000_000 // (2 * 8 * 5)
    mdf = MDF(version="4.10")
    for group in ("front", "rear"):
        t = np.arange(records) * 1e-3
        mdf.append([Signal(rng.normal(0, 1, records), t, name=f"{group} {i}", unit="mm") for i in range(4)],
                   acq_name=group)
    mdf.save(str(path), compression=0, overwrite=True)


def main() -> int:
    directory = Path(sys.argv[1])
    frames = int(sys.argv[2]) if len(sys.argv) > 2 else 2_000_000
    megabytes = int(sys.argv[3]) if len(sys.argv) > 3 else 100
    directory.mkdir(parents=True, exist_ok=True)
    can_path, values_path = directory / "bench_can.mf4", directory / "bench_values.mf4"
    write_can(can_path, frames)
    write_values(values_path, megabytes)
    print(f"wrote {can_path} ({can_path.stat().st_size / 1e6:.1f} MB, {frames} frames),"
          f" {values_path} ({values_path.stat().st_size / 1e6:.1f} MB)")
    most = 200_000
    start = time.perf_counter()
    with MF4Reader(str(can_path)) as reader:
        count = 0
        for _ in reader:
            count += 1
            if count >= most:
                break
    seconds = time.perf_counter() - start
    print(f"python-can MF4Reader: {count} frames in {seconds:.2f} s, {count / seconds / 1e6:.3f} M frames/s")
    start = time.perf_counter()
    mdf = MDF(str(values_path))
    samples = sum(len(s.samples) for s in mdf.iter_channels())
    seconds = time.perf_counter() - start
    size = values_path.stat().st_size
    print(f"asammdf: {samples} samples of {size / 1e6:.1f} MB in {seconds:.2f} s, {size / seconds / 1e6:.0f} MB/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
