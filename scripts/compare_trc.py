#!/usr/bin/env python3
"""Cross-check shocklog's PEAK TRC reader against python-can's TRCWriter.

Seeded random CAN frames (standard and extended IDs, 0 to 8 bytes) are written twice:
as a PEAK trace by python-can's `TRCWriter` (file versions 2.1 and 1.0, the two it
writes) and as a candump `-l` log by this script. `shocklog export` decodes both with one
DBC; the two CSVs must be the same, row for row, and shocklog must read every line of the
trace (exit 0, `inspect --json` counting every frame).

Times: version 2.1 writes offsets in microseconds from `$STARTTIME`, so its twin has
the same epoch times; version 1.0 writes whole milliseconds and no start time, so its
twin's frames are at whole milliseconds since 0.

Requires: `pip install python-can==$(cat scripts/python-can-version)` (this script
installs nothing).

Usage: scripts/compare_trc.py [--shocklog PATH] [--frames N] [--seed S] [--keep DIR]
"""

from __future__ import annotations

import argparse
import json
import random
import subprocess
import sys
import tempfile
from pathlib import Path

try:
    import can
    from can.io.trc import TRCFileVersion, TRCWriter
except ImportError:  # pragma: no cover
    sys.exit("python-can is not installed: pip install python-can==$(cat scripts/python-can-version)")

DEFAULT_SHOCKLOG = "/work/main/target/debug/shocklog"
T0_S = 1_765_432_100

# (ID, extended, length, signals as `start|bits@order sign`)
MESSAGES = [
    (0x100, False, 8, ["0|16@1+", "16|16@1-", "32|12@1+", "44|4@1+", "48|16@1-"]),
    (0x101, False, 4, ["7|16@0+", "23|16@0-"]),
    (0x7FF, False, 2, ["0|8@1+", "8|8@1-"]),
    (0x005, False, 1, ["0|3@1+", "3|5@1+"]),
    (0x18FEF1FE, True, 8, ["0|32@1+", "32|32@1-"]),
    (0x123, True, 6, ["0|24@1+", "31|24@0-"]),
    (0x1FFFFFFF, True, 3, ["0|24@1-"]),
]


def dbc_text(messages=MESSAGES) -> str:
    """A DBC of `messages`: (ID, extended, length, signals), each signal scaled 0.5, -3."""
    lines = ['VERSION ""', "", "NS_ :", "", "BS_:", "", "BU_: ECU", ""]
    for can_id, extended, length, signals in messages:
        number = can_id | 0x8000_0000 if extended else can_id
        lines.append(f"BO_ {number} M{can_id:X}: {length} ECU")
        for i, layout in enumerate(signals):
            lines.append(f' SG_ S{i} : {layout} (0.5,-3) [0|0] "" ECU')
        lines.append("")
    return "\n".join(lines) + "\n"


def random_frames(rng: random.Random, count: int, step_us: int):
    """(time µs since T0, ID, extended, data): lengths 0 to 8, some shorter than the DBC's."""
    t_us = 0
    for _ in range(count):
        can_id, extended, length, _ = rng.choice(MESSAGES)
        if rng.random() < 0.15:
            length = rng.randrange(0, 9)
        data = bytes(rng.getrandbits(8) for _ in range(length))
        yield t_us, can_id, extended, data
        t_us += step_us * rng.randrange(1, 2000)


def write_trc(path: Path, frames, version: TRCFileVersion) -> None:
    with path.open("w") as f:
        writer = TRCWriter(f)
        writer.file_version = version
        for t_us, can_id, extended, data in frames:
            writer.on_message_received(can.Message(
                timestamp=T0_S + t_us / 1e6, arbitration_id=can_id, is_extended_id=extended,
                data=data, is_rx=True))
        writer.stop()


def write_candump(path: Path, frames, epoch: bool) -> None:
    with path.open("w") as f:
        for t_us, can_id, extended, data in frames:
            us = (T0_S * 1_000_000 if epoch else 0) + t_us
            ident = f"{can_id:08X}" if extended else f"{can_id:03X}"
            f.write(f"({us // 1_000_000}.{us % 1_000_000:06d}) can0 {ident}#{data.hex().upper()}\n")


def run(args, *command: str) -> subprocess.CompletedProcess:
    return subprocess.run([args.shocklog, *command], capture_output=True, text=True)


def compare(args, workdir: Path, dbc: Path, version: TRCFileVersion, name: str) -> list[str]:
    rng = random.Random(f"{args.seed}:{name}")
    # 1.0 writes whole milliseconds: its frames are at whole milliseconds.
    step_us = 1000 if version == TRCFileVersion.V1_0 else 1
    frames = list(random_frames(rng, args.frames, step_us))
    trc, log = workdir / f"{name}.trc", workdir / f"{name}.log"
    write_trc(trc, frames, version)
    write_candump(log, frames, epoch=version != TRCFileVersion.V1_0)
    problems = []
    outputs = []
    for source in (trc, log):
        out = source.with_suffix(source.suffix + ".csv")
        proc = run(args, "export", str(source), "--dbc", str(dbc), "-o", str(out))
        if proc.returncode != 0:
            problems.append(f"shocklog export {source.name} exited {proc.returncode}: {proc.stderr.strip()}")
            return problems
        outputs.append(out.read_text().splitlines())
    proc = run(args, "inspect", str(trc), "--dbc", str(dbc), "--json")
    stats = json.loads(proc.stdout)["stats"] if proc.returncode == 0 else {}
    if stats.get("frames") != len(frames) or stats.get("malformed_lines") or stats.get("format") != "trc":
        problems.append(f"inspect: exit {proc.returncode}, format {stats.get('format')},"
                        f" frames {stats.get('frames')} of {len(frames)},"
                        f" malformed {stats.get('malformed_lines')}: {proc.stderr.strip()}")
    from_trc, from_log = outputs
    if len(from_trc) != len(from_log):
        problems.append(f"{len(from_trc)} rows from the TRC, {len(from_log)} from candump")
    for i, (a, b) in enumerate(zip(from_trc, from_log)):
        if a != b:
            problems.append(f"row {i}: TRC `{a}`, candump `{b}`")
    print(f"TRC {name}: frames {len(frames)}, rows {len(from_trc) - 1}, mismatches {len(problems)}")
    return problems


def arguments(doc: str) -> argparse.ArgumentParser:
    """The options every python-can comparison takes."""
    parser = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    parser.add_argument("--shocklog", default=DEFAULT_SHOCKLOG, help="path to the shocklog binary")
    parser.add_argument("--frames", type=int, default=5000, help="frames per file (default 5000)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    parser.add_argument("--keep", type=Path, help="write the files here and keep them")
    return parser


def run_comparisons(args, name: str, dbc: str, comparisons) -> int:
    """Writes the DBC into a work folder and runs each `compare(workdir, dbc_path)` of
    `comparisons` (lists of problems), printing the first problems and a tally."""
    if not Path(args.shocklog).is_file():
        print(f"shocklog binary not found: {args.shocklog}", file=sys.stderr)
        return 2
    print(f"python-can {can.__version__}, shocklog {args.shocklog}, seed {args.seed}")
    failed = 0
    with tempfile.TemporaryDirectory(prefix=f"compare_{name}_") as tmp:
        workdir = args.keep or Path(tmp)
        workdir.mkdir(parents=True, exist_ok=True)
        dbc_path = workdir / f"{name}.dbc"
        dbc_path.write_text(dbc)
        for compare_one in comparisons:
            problems = compare_one(workdir, dbc_path)
            for line in problems[:20]:
                print(f"  {line}")
            failed += bool(problems)
    print(f"{len(comparisons) - failed} passed, {failed} failed")
    return 1 if failed else 0


def main() -> int:
    args = arguments(__doc__).parse_args()
    versions = ((TRCFileVersion.V2_1, "v2_1"), (TRCFileVersion.V1_0, "v1_0"))
    return run_comparisons(args, "trc", dbc_text(), [
        lambda workdir, dbc, v=version, n=name: compare(args, workdir, dbc, v, n)
        for version, name in versions])


if __name__ == "__main__":
    sys.exit(main())
