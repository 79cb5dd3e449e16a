#!/usr/bin/env python3
"""Cross-check shocklog's Vector BLF reader against python-can's BLFWriter.

Seeded random CAN frames (standard and extended IDs, classic 0 to 8 bytes, remote
requests, CAN FD up to 64 bytes with BRS/ESI, error frames, three channels) are written
twice: as a BLF by python-can's `BLFWriter` and as a candump `-l` log by this script,
the channels as interfaces `CAN1`..`CAN3` (shocklog names BLF channels so). Two files:

- `zlib`: zlib containers of 4 KiB (objects straddle containers), epoch times. A float
  epoch holds about 0.24 µs, and python-can stores `int((t - start) * 1e9)` ns, so the
  frames sit on a grid of 1/64 s, which a float holds exactly.
- `uncompressed`: containers stored (`compression_level=0`) of 1000 bytes, times since
  0 (python-can then writes no start time), to the microsecond.

`shocklog export` decodes both files of a pair with one DBC; the CSVs must be the same,
row for row. `inspect --json` of both must agree on the frame counts (all, remote,
error) and on every ID's count, first and last time and missing frames, and the BLF must
show no damage and the header's start time.

`--fixture DIR` also writes the small pair the Rust tests read (`python-can.blf`,
`python-can-blf.log`, 150 frames) into DIR.

Requires: `pip install python-can==$(cat scripts/python-can-version)` (this script
installs nothing).

Usage: scripts/compare_blf.py [--shocklog PATH] [--frames N] [--seed S] [--keep DIR]
       [--fixture DIR]
"""

from __future__ import annotations

import datetime
import json
import random
import sys
from pathlib import Path

try:
    import can
    from can.io.blf import BLFWriter
except ImportError:  # pragma: no cover
    sys.exit("python-can is not installed: pip install python-can==$(cat scripts/python-can-version)")

import compare_trc  # the DBC writer and the shocklog runner (beside this script)

T0_S = 1_765_432_100
FD_LENGTHS = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64]

# (ID, extended, FD, length, signals as `start|bits@order sign`)
MESSAGES = [
    (0x100, False, False, 8, ["0|16@1+", "16|16@1-", "32|12@1+", "44|4@1+", "48|16@1-"]),
    (0x101, False, False, 4, ["7|16@0+", "23|16@0-"]),
    (0x7FF, False, False, 2, ["0|8@1+", "8|8@1-"]),
    (0x18FEF1FE, True, False, 8, ["0|32@1+", "32|32@1-"]),
    (0x123, True, False, 6, ["0|24@1+", "31|24@0-"]),
    (0x200, False, True, 64, ["0|16@1+", "100|12@1-", "496|16@1+"]),
    (0x1ABCDE, True, True, 12, ["0|32@1-", "64|32@1+"]),
]


def dbc_text() -> str:
    return compare_trc.dbc_text([(i, ext, length, sigs) for i, ext, _fd, length, sigs in MESSAGES])


def random_frames(rng: random.Random, count: int, grid: bool):
    """Dicts of one frame each: `tick` (1/64 s steps, grid) or `us` since the start."""
    tick = 0
    for _ in range(count):
        roll = rng.random()
        can_id, extended, fd, length, _ = rng.choice(MESSAGES)
        frame = {"channel": rng.randrange(3), "id": can_id, "extended": extended,
                 "fd": False, "remote": False, "error": False, "brs": False, "esi": False}
        if roll < 0.05:
            frame.update(error=True, id=0, extended=False, data=b"")
        elif roll < 0.12 and not fd:
            frame.update(remote=True, data=b"", dlc=rng.randrange(0, 9))
        else:
            if fd:
                length = rng.choice([length] * 3 + FD_LENGTHS)
                frame.update(fd=True, brs=rng.random() < 0.5, esi=rng.random() < 0.2)
            elif rng.random() < 0.15:
                length = rng.randrange(0, 9)
            frame["data"] = bytes(rng.getrandbits(8) for _ in range(length))
        frame["tick" if grid else "us"] = tick
        yield frame
        tick += rng.randrange(0, 4) if grid else rng.randrange(1, 2000)


def seconds(frame) -> float:
    """The float time python-can is given: exact on the grid; for microseconds since 0,
    half a nanosecond above, so python-can's truncation to ns gives the microsecond."""
    if "tick" in frame:
        return T0_S + frame["tick"] / 64
    return (frame["us"] * 1000 + 0.5) / 1e9


def micros(frame) -> int:
    if "tick" in frame:
        return T0_S * 1_000_000 + frame["tick"] * 15_625
    return frame["us"]


def write_blf(path: Path, frames, compression_level: int, container_bytes: int) -> None:
    writer = BLFWriter(str(path), compression_level=compression_level,
                       max_container_size=container_bytes)
    for f in frames:
        writer.on_message_received(can.Message(
            timestamp=seconds(f), arbitration_id=f["id"], is_extended_id=f["extended"],
            is_remote_frame=f["remote"], is_error_frame=f["error"], is_fd=f["fd"],
            bitrate_switch=f["brs"], error_state_indicator=f["esi"], channel=f["channel"],
            dlc=f.get("dlc", len(f["data"])), data=f["data"], check=True))
    writer.stop()


def candump_line(f) -> str:
    us = micros(f)
    if f["error"]:
        body = "20000000#"
    else:
        ident = f"{f['id']:08X}" if f["extended"] else f"{f['id']:03X}"
        if f["remote"]:
            body = f"{ident}#R{f['dlc'] or ''}"
        elif f["fd"]:
            flags = int(f["brs"]) | int(f["esi"]) << 1
            body = f"{ident}##{flags:X}{f['data'].hex().upper()}"
        else:
            body = f"{ident}#{f['data'].hex().upper()}"
    return f"({us // 1_000_000}.{us % 1_000_000:06d}) CAN{f['channel'] + 1} {body}\n"


def write_candump(path: Path, frames) -> None:
    path.write_text("".join(candump_line(f) for f in frames))


def id_stats(stats: dict) -> dict:
    keep = ("count", "first_ns", "last_ns", "missing_frames")
    return {key: {k: v[k] for k in keep} for key, v in stats["per_id"].items()}


def compare(args, workdir: Path, dbc: Path, name: str) -> list[str]:
    rng = random.Random(f"{args.seed}:{name}")
    grid = name == "zlib"
    frames = list(random_frames(rng, args.frames, grid))
    blf, log = workdir / f"{name}.blf", workdir / f"{name}.log"
    if grid:
        write_blf(blf, frames, compression_level=-1, container_bytes=4096)
    else:
        write_blf(blf, frames, compression_level=0, container_bytes=1000)
    write_candump(log, frames)
    problems, outputs, inspected = [], [], []
    for source in (blf, log):
        out = source.with_suffix(source.suffix + ".csv")
        proc = compare_trc.run(args, "export", str(source), "--dbc", str(dbc), "-o", str(out))
        if proc.returncode != 0:
            return [f"shocklog export {source.name} exited {proc.returncode}: {proc.stderr.strip()}"]
        outputs.append(out.read_text().splitlines())
        proc = compare_trc.run(args, "inspect", str(source), "--dbc", str(dbc), "--json")
        if proc.returncode != 0:
            return [f"shocklog inspect {source.name} exited {proc.returncode}: {proc.stderr.strip()}"]
        inspected.append(json.loads(proc.stdout)["stats"])
    from_blf, from_log = inspected
    if from_blf.get("format") != "blf":
        problems.append(f"read as {from_blf.get('format')}, not blf")
    blf_stats = from_blf.get("blf") or {}
    if blf_stats.get("damage"):
        problems.append(f"damage: {blf_stats['damage']}")
    start = None
    if grid:
        start = datetime.datetime.fromtimestamp(T0_S, tz=datetime.timezone.utc).strftime(
            "%Y-%m-%dT%H:%M:%S.000")
    if blf_stats.get("start") != start:
        problems.append(f"start time {blf_stats.get('start')}, expected {start}")
    for key in ("frames", "remote_frames", "error_frames"):
        if from_blf[key] != from_log[key]:
            problems.append(f"{key}: BLF {from_blf[key]}, candump {from_log[key]}")
    if from_blf["frames"] != len(frames):
        problems.append(f"{from_blf['frames']} frames read of {len(frames)}")
    if id_stats(from_blf) != id_stats(from_log):
        problems.append("per-ID statistics differ")
    rows_blf, rows_log = outputs
    if len(rows_blf) != len(rows_log):
        problems.append(f"{len(rows_blf)} rows from the BLF, {len(rows_log)} from candump")
    for i, (a, b) in enumerate(zip(rows_blf, rows_log)):
        if a != b:
            problems.append(f"row {i}: BLF `{a}`, candump `{b}`")
    kinds = sum(f["fd"] for f in frames), sum(f["remote"] for f in frames), sum(f["error"] for f in frames)
    print(f"BLF {name}: frames {len(frames)} (FD {kinds[0]}, remote {kinds[1]}, error {kinds[2]}),"
          f" containers {blf_stats.get('containers')}, rows {len(rows_blf) - 1}, mismatches {len(problems)}")
    return problems


def write_fixture(directory: Path) -> None:
    """The small pair the Rust tests read: 150 frames, zlib containers of 1 KiB."""
    directory.mkdir(parents=True, exist_ok=True)
    frames = list(random_frames(random.Random("fixture"), 150, grid=True))
    write_blf(directory / "python-can.blf", frames, compression_level=-1, container_bytes=1024)
    write_candump(directory / "python-can-blf.log", frames)
    print(f"fixture: {directory / 'python-can.blf'} ({(directory / 'python-can.blf').stat().st_size} bytes)")


def main() -> int:
    parser = compare_trc.arguments(__doc__)
    parser.add_argument("--fixture", type=Path, help="write the Rust tests' fixture pair here")
    args = parser.parse_args()
    if args.fixture:
        write_fixture(args.fixture)
        return 0
    return compare_trc.run_comparisons(args, "blf", dbc_text(), [
        lambda workdir, dbc, n=name: compare(args, workdir, dbc, n)
        for name in ("zlib", "uncompressed")])


if __name__ == "__main__":
    sys.exit(main())
