#!/usr/bin/env python3
"""Write the MDF4 ingest bench's files and time the Python references on them.

`DIR/bench_can.mf4`: FRAMES CAN frames on the synthetic bench bus's schedule (per 1 ms
tick: the pot frame 0x100, IMU 0x200 or 0x201 in turn, two of the twenty ECU IDs
0x300..0x313, 0.1 ms apart; every ID periodic, as on a real bus and in the candump and
BLF bench files), 8 random bytes each, in a `CAN_DataFrame` group laid out as
python-can's MF4Writer lays it out (written through asammdf in one append, since
MF4Writer's per-message path would take hours for millions of frames), transposed-DZ
compressed. With `--random-ids` the IDs are instead drawn at random, 0.2 ms apart (the
file this bench wrote before: no ID periodic, so per-ID interval statistics cannot
reuse a bin and cost a logarithm per frame; see docs/mdf4.md). `DIR/bench_values.mf4`: 8 float64 channels at 1 kHz in two groups,
uncompressed, about VALUES_MB megabytes of records.

Then it times python-can's `MF4Reader` iterating the first 200000 frames and asammdf
reading every value channel, and prints both rates; `cargo bench --bench ingest` reads the
same files when `SHOCKLOG_BENCH_MF4_DIR=DIR` is set (scripts/bench_ingest.sh does both).

Usage: scripts/bench_mdf4.py [--random-ids] DIR [FRAMES] [VALUES_MB] (defaults 2000000, 100)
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


def bus_schedule(frames: int) -> tuple[np.ndarray, np.ndarray]:
    """IDs and times (s) of the synthetic bench bus: four frames per 1 ms tick."""
    ticks = np.arange(-(-frames // 4))
    ids = np.empty((len(ticks), 4), dtype="<u4")
    ids[:, 0] = 0x100
    ids[:, 1] = np.where(ticks % 2 == 0, 0x200, 0x201)
    ids[:, 2] = 0x300 + (2 * ticks) % 20
    ids[:, 3] = 0x300 + (2 * ticks + 1) % 20
    times = ticks[:, None] * 1e-3 + np.array([0.0, 1e-4, 2e-4, 3e-4])[None, :]
    return ids.reshape(-1)[:frames], times.reshape(-1)[:frames]


def write_can(path: Path, frames: int, random_ids: bool) -> None:
    rng = np.random.default_rng(1)
    if random_ids:
        ids = np.array([0x100, 0x200, 0x201] + [0x300 + i for i in range(20)], dtype="<u4")
        ids, timestamps = ids[rng.integers(0, len(ids), frames)], np.arange(frames) * 2e-4
    else:
        ids, timestamps = bus_schedule(frames)
    samples = np.zeros(frames, dtype=STD_DTYPE)
    samples["CAN_DataFrame.BusChannel"] = 1
    samples["CAN_DataFrame.ID"] = ids
    samples["CAN_DataFrame.DLC"] = 8
    samples["CAN_DataFrame.DataLength"] = 8
    samples["CAN_DataFrame.DataBytes"][:, :8] = rng.integers(0, 256, (frames, 8), dtype=np.uint8)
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
    args = sys.argv[1:]
    random_ids = "--random-ids" in args
    args = [a for a in args if a != "--random-ids"]
    directory = Path(args[0])
    frames = int(args[1]) if len(args) > 1 else 2_000_000
    megabytes = int(args[2]) if len(args) > 2 else 100
    directory.mkdir(parents=True, exist_ok=True)
    can_path, values_path = directory / "bench_can.mf4", directory / "bench_values.mf4"
    write_can(can_path, frames, random_ids)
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
