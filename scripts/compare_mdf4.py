#!/usr/bin/env python3
"""Cross-check shocklog's MDF4 reader against python-can's MF4Writer and asammdf.

Bus logging: seeded random CAN frames (standard and extended IDs, classic 0 to 8 bytes,
CAN FD up to 64 bytes with BRS, remote and error frames among them) are written twice:
as MDF4 by python-can's `MF4Writer` (uncompressed, and transposed-deflate DZ blocks) and
as a candump `-l` log by this script. `shocklog export` decodes both with one DBC; the
two CSVs must hold the same rows (signal and value exactly, time within 0.5 us: the
writer stores float seconds since its start time), and `inspect --json` must count every
frame, remote and error frame, with no damage.

Value channels: asammdf writes several channel groups at different rates (integers with
linear and rational conversions, floats, a name shared by two groups) uncompressed,
deflated and transposed; every channel `shocklog export` gives must match asammdf's own
reading of the same file (times within 1 ns of the HD start plus the master's seconds,
values within 1e-9 relative), and channel names shared by groups are group-qualified.

`--fixtures DIR` also writes the small fixtures the Rust tests read (each < 50 KB):
  scripts/compare_mdf4.py --fixtures crates/shocklog-ingest/tests/fixtures/mdf4

Requires: `pip install python-can==$(cat scripts/python-can-version)
asammdf==$(cat scripts/asammdf-version)` (this script installs nothing).

Usage: scripts/compare_mdf4.py [--shocklog PATH] [--frames N] [--seed S] [--keep DIR]
       [--fixtures DIR]
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import random
import subprocess
import sys
import tempfile
from pathlib import Path

try:
    import can
    import numpy as np
    from asammdf import MDF, Signal
    from can.io.mf4 import MF4Writer
except ImportError:  # pragma: no cover
    sys.exit("python-can and asammdf are needed: pip install python-can==$(cat scripts/python-can-version)"
             " asammdf==$(cat scripts/asammdf-version)")

DEFAULT_SHOCKLOG = "/work/main/target/debug/shocklog"
T0_S = 1_765_432_100
FD_LENGTHS = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64]

# (ID, extended, length, fd, signals as `start|bits@order sign`)
MESSAGES = [
    (0x100, False, 8, False, ["0|16@1+", "16|16@1-", "32|12@1+", "44|4@1+", "48|16@1-"]),
    (0x101, False, 4, False, ["7|16@0+", "23|16@0-"]),
    (0x7FF, False, 2, False, ["0|8@1+", "8|8@1-"]),
    (0x18FEF1FE, True, 8, False, ["0|32@1+", "32|32@1-"]),
    (0x123, True, 6, False, ["0|24@1+", "31|24@0-"]),
    (0x200, False, 64, True, ["0|16@1+", "400|16@1-", "496|16@1+"]),
    (0x1ABCDE, True, 24, True, ["0|32@1-", "160|16@1+"]),
]


def dbc_text() -> str:
    lines = ['VERSION ""', "", "NS_ :", "", "BS_:", "", "BU_: ECU", ""]
    for can_id, extended, length, _, signals in MESSAGES:
        number = can_id | 0x8000_0000 if extended else can_id
        lines.append(f"BO_ {number} M{can_id:X}: {length} ECU")
        for i, layout in enumerate(signals):
            lines.append(f' SG_ S{i} : {layout} (0.5,-3) [0|0] "" ECU')
        lines.append("")
    return "\n".join(lines) + "\n"


def random_frames(rng: random.Random, count: int):
    """(time us since T0, kind, ID, extended, fd, brs, data or requested length)."""
    t_us = 0
    for _ in range(count):
        can_id, extended, length, fd, _ = rng.choice(MESSAGES)
        kind = rng.choices(["data", "remote", "error"], [0.94, 0.03, 0.03])[0]
        if kind == "remote":
            fd = False
        if rng.random() < 0.15:
            length = rng.choice(FD_LENGTHS) if fd else rng.randrange(0, 9)
        data = bytes(rng.getrandbits(8) for _ in range(length))
        yield t_us, kind, can_id, extended, fd, fd and rng.random() < 0.5, data
        t_us += rng.randrange(1, 2000)


def write_mf4(path: Path, frames, compression: int) -> None:
    writer = MF4Writer(str(path), compression_level=compression)
    for t_us, kind, can_id, extended, fd, brs, data in frames:
        msg = can.Message(timestamp=T0_S + t_us / 1e6, arbitration_id=can_id, is_extended_id=extended,
                          is_fd=fd, bitrate_switch=brs, data=b"" if kind == "remote" else data,
                          is_remote_frame=kind == "remote", is_error_frame=kind == "error", channel=0,
                          dlc=min(len(data), 8) if kind == "remote" else None)
        writer.on_message_received(msg)
    writer.stop()


def write_candump(path: Path, frames) -> None:
    with path.open("w") as f:
        for t_us, kind, can_id, extended, fd, brs, data in frames:
            us = T0_S * 1_000_000 + t_us
            ident = f"{can_id:08X}" if extended else f"{can_id:03X}"
            if kind == "error":
                body = f"{can_id | 0x20000000:08X}#{data[:8].hex().upper()}"
            elif kind == "remote":
                body = f"{ident}#R{min(len(data), 8) or ''}"
            elif fd:
                body = f"{ident}##{1 if brs else 0}{data.hex().upper()}"
            else:
                body = f"{ident}#{data.hex().upper()}"
            f.write(f"({us // 1_000_000}.{us % 1_000_000:06d}) can0 {body}\n")


def run(args, *command: str) -> subprocess.CompletedProcess:
    return subprocess.run([args.shocklog, *command], capture_output=True, text=True)


def read_rows(path: Path) -> list[tuple[float, str, str]]:
    with path.open() as f:
        return [(float(r["time_s"]), r["signal"], r["value"]) for r in csv.DictReader(f)]


def time_ns(text: str) -> int:
    """An exported `time_s` (`1765432100.123456789`) as integer ns, exactly."""
    whole, _, fraction = text.partition(".")
    return int(whole) * 1_000_000_000 + int((fraction + "000000000")[:9])


def compare_bus(args, workdir: Path, dbc: Path, compression: int) -> list[str]:
    name = f"can_c{compression}"
    rng = random.Random(f"{args.seed}:{name}")
    frames = list(random_frames(rng, args.frames))
    mf4, log = workdir / f"{name}.mf4", workdir / f"{name}.log"
    write_mf4(mf4, frames, compression)
    write_candump(log, frames)
    problems, outputs = [], []
    for source in (mf4, log):
        out = source.with_suffix(source.suffix + ".csv")
        proc = run(args, "export", str(source), "--dbc", str(dbc), "-o", str(out))
        if proc.returncode != 0:
            return [f"shocklog export {source.name} exited {proc.returncode}: {proc.stderr.strip()}"]
        outputs.append(read_rows(out))
    proc = run(args, "inspect", str(mf4), "--dbc", str(dbc), "--json")
    stats = json.loads(proc.stdout)["stats"] if proc.returncode == 0 else {}
    mdf = stats.get("mdf4") or {}
    want = {k: sum(f[1] == k for f in frames) for k in ("remote", "error")}
    if (stats.get("frames") != len(frames) or stats.get("remote_frames") != want["remote"]
            or stats.get("error_frames") != want["error"] or mdf.get("damage") or stats.get("format") != "mdf4"):
        problems.append(f"inspect: exit {proc.returncode}, format {stats.get('format')}, frames {stats.get('frames')}"
                        f" of {len(frames)}, remote {stats.get('remote_frames')} of {want['remote']}, error"
                        f" {stats.get('error_frames')} of {want['error']}, damage {mdf.get('damage')}: {proc.stderr.strip()}")
    from_mf4, from_log = outputs
    if len(from_mf4) != len(from_log):
        problems.append(f"{len(from_mf4)} rows from the MF4, {len(from_log)} from candump")
    for i, (a, b) in enumerate(zip(from_mf4, from_log)):
        if a[1:] != b[1:] or abs(a[0] - b[0]) > 0.5e-6:
            problems.append(f"row {i}: MF4 `{a}`, candump `{b}`")
    print(f"MDF4 bus logging, compression {compression}: frames {len(frames)}, rows {len(from_mf4)},"
          f" DZ blocks {mdf.get('compressed_blocks')}, mismatches {len(problems)}")
    return problems


def hd_start_ns(path: Path) -> int:
    """The HD block's hd_start_time_ns: after the 64-byte ID block, a 24-byte header and
    six links."""
    with path.open("rb") as f:
        f.seek(64 + 24 + 6 * 8)
        return int.from_bytes(f.read(8), "little")


def write_values(path: Path, seed: str, compression: int, samples: int) -> None:
    rng = np.random.default_rng(int.from_bytes(hashlib.sha256(seed.encode()).digest()[:4], "little"))
    mdf = MDF(version="4.10")
    for group, rate_hz, n in (("pots", 1000.0, samples), ("imu", 500.0, samples // 2), ("ecu", 10.0, 40)):
        t = np.arange(n) / rate_hz + rng.uniform(0, 1e-3)
        mdf.append([
            Signal(rng.integers(-30000, 30000, n).astype("<i2"), t, name=f"{group} raw", unit="mm",
                   conversion={"a": 0.01, "b": -2.5}),
            Signal(rng.normal(0, 3, n).astype("<f4"), t, name=f"{group} accel", unit="m/s^2"),
            Signal(rng.integers(0, 2**31, n).astype("<u4"), t, name=f"{group} count",
                   conversion={"P1": 0, "P2": 2.0, "P3": 1.0, "P4": 0, "P5": 0, "P6": 4.0}),
            Signal(rng.normal(20, 5, n), t, name="temperature", unit="degC"),
        ], acq_name=group, comment=f"{group} at {rate_hz} Hz")
    mdf.save(str(path), compression=compression, overwrite=True)


def compare_values(args, workdir: Path, compression: int) -> list[str]:
    name = f"values_c{compression}"
    mf4 = workdir / f"{name}.mf4"
    write_values(mf4, f"{args.seed}:{name}", compression, args.frames)
    out = workdir / f"{name}.csv"
    proc = run(args, "export", str(mf4), "-o", str(out))
    if proc.returncode != 0:
        return [f"shocklog export {mf4.name} exited {proc.returncode}: {proc.stderr.strip()}"]
    rows: dict[str, list[tuple[int, float]]] = {}
    with out.open() as f:
        for r in csv.DictReader(f):
            rows.setdefault(r["signal"], []).append((time_ns(r["time_s"]), float(r["value"])))
    reference = MDF(str(mf4))
    # The HD start time, exactly as stored (asammdf's datetime has microseconds only).
    start_ns = hd_start_ns(mf4)
    names = [ch.name for group in reference.groups for ch in group.channels if ch.name != "time"]
    problems, checked = [], 0
    for index, group in enumerate(reference.groups):
        acq = group.channel_group.acq_name
        for ch in group.channels:
            if ch.name == "time":
                continue
            sig = reference.get(ch.name, index)
            shown = ch.name if names.count(ch.name) == 1 else f"{acq}.{ch.name}"
            got = rows.get(shown, [])
            if len(got) != len(sig.samples):
                problems.append(f"`{shown}`: {len(got)} samples exported, asammdf reads {len(sig.samples)}")
                continue
            for (t, v), want_t, want_v in zip(got, sig.timestamps, sig.samples.astype(float)):
                checked += 1
                want_ns = start_ns + round(float(want_t) * 1e9)
                if abs(t - want_ns) > 1 + 1e-15 * abs(want_t * 1e9) or abs(v - want_v) > 1e-9 * max(1.0, abs(want_v)):
                    problems.append(f"`{shown}`: ({t} ns, {v}) exported, asammdf ({want_ns} ns, {want_v})")
                    break
    print(f"MDF4 value channels, compression {compression}: {len(names)} channels, {checked} samples,"
          f" mismatches {len(problems)}")
    return problems


def write_fixtures(directory: Path, dbc: str) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    rng = random.Random("fixture")
    frames = list(random_frames(rng, 120))
    write_mf4(directory / "mf4writer_can.mf4", frames, 2)
    write_candump(directory / "mf4writer_can.log", frames)
    (directory / "mf4writer_can.dbc").write_text(dbc)
    write_values(directory / "asammdf_values.mf4", "fixture", 2, 200)
    reference = MDF(str(directory / "asammdf_values.mf4"))
    start_ns = hd_start_ns(directory / "asammdf_values.mf4")
    expected = {}
    for index, group in enumerate(reference.groups):
        for ch in group.channels:
            if ch.name != "time":
                sig = reference.get(ch.name, index)
                key = f"{group.channel_group.acq_name}.{ch.name}"
                expected[key] = {"unit": sig.unit, "first_ns": start_ns + round(float(sig.timestamps[0]) * 1e9),
                                 "first": float(sig.samples[0]),
                                 "last_ns": start_ns + round(float(sig.timestamps[-1]) * 1e9),
                                 "last": float(sig.samples[-1]),
                                 "samples": len(sig.samples)}
    (directory / "asammdf_values.json").write_text(json.dumps(expected, indent=1, sort_keys=True) + "\n")
    for path in sorted(directory.iterdir()):
        print(f"fixture {path} ({path.stat().st_size} bytes)")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--shocklog", default=DEFAULT_SHOCKLOG, help="path to the shocklog binary")
    parser.add_argument("--frames", type=int, default=5000, help="frames (and samples) per file (default 5000)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    parser.add_argument("--keep", type=Path, help="write the files here and keep them")
    parser.add_argument("--fixtures", type=Path, help="also write the Rust tests' fixtures here")
    args = parser.parse_args()
    if args.fixtures:
        write_fixtures(args.fixtures, dbc_text())
    if not Path(args.shocklog).is_file():
        print(f"shocklog binary not found: {args.shocklog}", file=sys.stderr)
        return 2
    import asammdf
    print(f"python-can {can.__version__}, asammdf {asammdf.__version__}, shocklog {args.shocklog}, seed {args.seed}")
    failed = total = 0
    with tempfile.TemporaryDirectory(prefix="compare_mdf4_") as tmp:
        workdir = args.keep or Path(tmp)
        workdir.mkdir(parents=True, exist_ok=True)
        dbc = workdir / "mdf4.dbc"
        dbc.write_text(dbc_text())
        for check, compression in [(compare_bus, 0), (compare_bus, 2)] + [(compare_values, c) for c in (0, 1, 2)]:
            total += 1
            problems = check(args, workdir, dbc, compression) if check is compare_bus else check(args, workdir, compression)
            for line in problems[:20]:
                print(f"  {line}")
            failed += bool(problems)
    print(f"{total - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
