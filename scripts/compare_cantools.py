#!/usr/bin/env python3
"""Cross-check shocklog's DBC decoder against cantools, the reference decoder on PyPI.

For each of several DBC files written here (in a temp dir), a seeded random candump
`-l` log is generated; every frame is decoded with cantools and the log is run through
`shocklog export LOG --dbc D -o out.csv`. The two are compared per (frame time, signal):
the set of signals present and each value (exact for integers, relative 1e-12 for
floats, NaN equal to NaN).

Then every DBC of the opendbc package (its `dbc/*.dbc` and the DBCs it generates), with
cantools non-strict as the reference: random frames per message, every signal compared
(see `LenientReference` and `fix_for_cantools` for what the reference has to do there).

Requires: Python 3.11 or 3.12, `pip install cantools==$(cat scripts/cantools-version)` and
`pip install --no-deps opendbc==$(cat scripts/opendbc-version)` (this script installs
nothing; `--no-opendbc` skips the collection).

Usage: scripts/compare_cantools.py [--shocklog PATH] [--frames N] [--seed S] [--keep DIR]
           [--frames-per-message N] [--no-opendbc] [--verbose]

Comparison semantics (cantools behaviour mirrored, see scripts/README.md):
* Frames shorter than the DBC length: cantools is called with `allow_truncated=True`,
  which drops every signal not wholly inside the received bytes; shocklog skips the same
  signals. Frames longer than the DBC length: cantools trims them (`allow_excess`).
* A multiplexor whose value selects no signals: cantools raises `DecodeError`
  (`expected multiplexer id ...`) for the whole frame; shocklog still emits the
  unconditional signals and the multiplexor itself. This is an intended difference: for
  such frames the expected set is built with cantools' own codec (its `decode_data` on
  each multiplexing node), walking only into the nodes that exist for the values read.
  These frames are counted as `mux-no-signals` in the summary.
* Frames whose ID the DBC lacks: cantools raises `KeyError`; shocklog emits nothing.
* Extended frames are looked up with `force_extended_id=True` (cantools otherwise treats
  an extended ID <= 0x7FF as standard).
* Integer values from cantools are compared exactly (as f64) when below 2**53 in
  magnitude; above that, and for floats, within a relative 1e-12.
"""

from __future__ import annotations

import argparse
import csv
import math
import random
import re
import struct
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

try:
    import cantools
    from cantools.database.errors import DecodeError
    from cantools.database.utils import create_encode_decode_formats, decode_data
except ImportError:  # pragma: no cover
    sys.exit("cantools is not installed: pip install cantools==45.1.0")

DEFAULT_SHOCKLOG = "/work/main/target/debug/shocklog"
T0_US = 1_765_432_100 * 1_000_000
EXT = 0x8000_0000
FD_LENGTHS = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64]

HEADER = """VERSION ""

NS_ :

BS_:

BU_: ECU

"""


@dataclass
class FrameSpec:
    """A kind of frame the log generator writes."""

    can_id: int  # without bit 31
    extended: bool = False
    fd: bool = False
    lengths: list[int] = field(default_factory=lambda: [8])
    weight: int = 10
    # Optional payload shaper: (rng, bytearray) -> None
    shape: object = None


@dataclass
class Case:
    name: str
    dbc: str
    specs: list[FrameSpec]


# --------------------------------------------------------------------------- DBCs

INTEL = HEADER + """BO_ 256 Intel: 8 ECU
 SG_ U1 : 0|1@1+ (1,0) [0|1] "" ECU
 SG_ U7 : 1|7@1+ (1,0) [0|127] "" ECU
 SG_ S5 : 8|5@1- (1,0) [-16|15] "" ECU
 SG_ U11 : 13|11@1+ (0.25,-100) [-100|411.75] "deg" ECU
 SG_ S13 : 24|13@1- (0.001,2.5) [0|0] "V" ECU
 SG_ U3 : 37|3@1+ (1,0) [0|7] "" ECU
 SG_ S24 : 40|24@1- (3,-7) [0|0] "" ECU

BO_ 257 Intel64U: 8 ECU
 SG_ Big : 0|64@1+ (1,0) [0|0] "" ECU

BO_ 258 Intel64S: 8 ECU
 SG_ BigS : 0|64@1- (1,0) [0|0] "" ECU

BO_ 259 Intel64Scaled: 8 ECU
 SG_ BigScaled : 0|64@1- (0.125,1000.5) [0|0] "" ECU

BO_ 260 IntelOdd: 8 ECU
 SG_ A : 3|17@1+ (0.1,0) [0|0] "" ECU
 SG_ B : 20|31@1- (1,-1) [0|0] "" ECU
 SG_ C : 51|1@1- (1,0) [0|0] "" ECU
 SG_ D : 52|12@1+ (1,0) [0|0] "" ECU

VAL_ 256 U3 0 "Off" 1 "Low" 2 "Mid" 3 "High" 7 "Error" ;
VAL_ 256 U1 0 "No" 1 "Yes" ;
"""

MOTOROLA = HEADER + """BO_ 512 Moto: 8 ECU
 SG_ M1 : 7|1@0+ (1,0) [0|1] "" ECU
 SG_ M7 : 6|7@0+ (1,0) [0|127] "" ECU
 SG_ M12 : 15|12@0+ (0.1,0) [0|409.5] "mm" ECU
 SG_ MS10 : 19|10@0- (1,0) [-512|511] "" ECU
 SG_ MS9 : 25|9@0- (0.5,-3) [0|0] "" ECU
 SG_ M3 : 32|3@0+ (1,0) [0|7] "" ECU
 SG_ MX : 45|22@0- (0.01,100) [0|0] "" ECU

BO_ 513 Moto64U: 8 ECU
 SG_ Big : 7|64@0+ (1,0) [0|0] "" ECU

BO_ 514 Moto64S: 8 ECU
 SG_ BigS : 7|64@0- (1,0) [0|0] "" ECU

BO_ 515 MotoOdd: 8 ECU
 SG_ P : 3|13@0+ (1,0) [0|0] "" ECU
 SG_ Q : 22|25@0- (0.001,-1) [0|0] "" ECU
 SG_ R : 61|6@0- (1,0) [0|0] "" ECU
 SG_ T : 50|1@0+ (1,0) [0|0] "" ECU
 SG_ W : 49|2@0+ (1,0) [0|0] "" ECU

BO_ 516 Mixed: 8 ECU
 SG_ LE : 0|16@1- (0.5,0) [0|0] "" ECU
 SG_ BE : 23|16@0- (0.5,0) [0|0] "" ECU
 SG_ LE2 : 32|8@1+ (1,0) [0|0] "" ECU
 SG_ BE2 : 47|15@0+ (2,1) [0|0] "" ECU

VAL_ 512 M3 0 "Zero" 5 "Five" ;
"""

FLOAT = HEADER + """BO_ 768 Floats: 8 ECU
 SG_ F32a : 0|32@1- (1,0) [0|0] "" ECU
 SG_ F32b : 39|32@0- (0.5,10) [0|0] "" ECU

BO_ 769 Double: 8 ECU
 SG_ F64 : 0|64@1- (1,0) [0|0] "" ECU

BO_ 770 DoubleBE: 8 ECU
 SG_ F64be : 7|64@0- (2.5,-1) [0|0] "" ECU

BO_ 771 FloatUnsigned: 8 ECU
 SG_ F32u : 16|32@1+ (1,0) [0|0] "" ECU
 SG_ Int16 : 0|16@1- (1,0) [0|0] "" ECU
 SG_ Int8 : 48|8@1+ (1,0) [0|0] "" ECU

SIG_VALTYPE_ 768 F32a : 1;
SIG_VALTYPE_ 768 F32b : 1;
SIG_VALTYPE_ 769 F64 : 2;
SIG_VALTYPE_ 770 F64be : 2;
SIG_VALTYPE_ 771 F32u : 1;
"""

MUX = HEADER + """BO_ 1024 MuxIntel: 8 ECU
 SG_ Sel M : 0|3@1+ (1,0) [0|7] "" ECU
 SG_ Always : 56|8@1+ (1,0) [0|255] "" ECU
 SG_ A0 m0 : 8|16@1+ (0.1,0) [0|0] "" ECU
 SG_ A1 m1 : 8|16@1- (1,-5) [0|0] "" ECU
 SG_ B1 m1 : 24|8@1+ (1,0) [0|0] "" ECU
 SG_ A2 m2 : 8|32@1- (0.01,0) [0|0] "" ECU
 SG_ A4 m4 : 3|5@1+ (1,0) [0|0] "" ECU

BO_ 1025 MuxMoto: 8 ECU
 SG_ Page M : 7|4@0+ (1,0) [0|15] "" ECU
 SG_ P0 m0 : 3|12@0+ (1,0) [0|0] "" ECU
 SG_ P1 m1 : 3|20@0- (0.5,1) [0|0] "" ECU
 SG_ P9 m9 : 23|8@0+ (1,0) [0|0] "" ECU
 SG_ Tail : 63|8@0+ (1,0) [0|0] "" ECU

VAL_ 1024 Sel 0 "Zero" 1 "One" 2 "Two" 4 "Four" ;
VAL_ 1024 B1 0 "Idle" 255 "Fault" ;
"""

EXTMUX = HEADER + """BO_ 1280 ExtMux: 8 ECU
 SG_ M M : 0|4@1+ (1,0) [0|15] "" ECU
 SG_ Plain : 60|4@1+ (1,0) [0|15] "" ECU
 SG_ S2 m1M : 8|4@1+ (1,0) [0|15] "" ECU
 SG_ S3 m0 : 16|20@1- (0.5,0) [0|0] "" ECU
 SG_ S5 m4 : 16|12@1+ (1,0) [0|0] "" ECU
 SG_ S4 m3 : 36|24@1- (1,0) [0|0] "" ECU
 SG_ S6 m6 : 8|8@1+ (1,0) [0|0] "" ECU

BO_ 1281 ExtMuxMoto: 8 ECU
 SG_ Sw M : 7|8@0+ (1,0) [0|255] "" ECU
 SG_ X m0 : 15|16@0- (0.25,0) [0|0] "" ECU
 SG_ Y m100 : 15|8@0+ (1,0) [0|0] "" ECU
 SG_ Z m50 : 39|32@0+ (1,0) [0|0] "" ECU

SG_MUL_VAL_ 1280 S2 M 1-2;
SG_MUL_VAL_ 1280 S3 S2 0-3, 8-10;
SG_MUL_VAL_ 1280 S5 S2 4-7;
SG_MUL_VAL_ 1280 S4 M 3-5, 7-7;
SG_MUL_VAL_ 1280 S6 M 6-6;
SG_MUL_VAL_ 1281 X Sw 0-99;
SG_MUL_VAL_ 1281 Y Sw 100-150, 200-200;
SG_MUL_VAL_ 1281 Z Sw 50-120;
"""

EXTID_FD_SHORT = HEADER + """BO_ 2566844926 ExtId: 8 ECU
 SG_ E1 : 0|16@1+ (0.5,0) [0|0] "" ECU
 SG_ E2 : 23|12@0- (1,0) [0|0] "" ECU
 SG_ E3 : 40|24@1- (1,0) [0|0] "" ECU

BO_ 2147483939 ExtSmall: 8 ECU
 SG_ Es : 0|32@1+ (1,0) [0|0] "" ECU

BO_ 291 Std123: 8 ECU
 SG_ Ss : 0|32@1- (1,0) [0|0] "" ECU

BO_ 1536 Fd64: 64 ECU
 SG_ First : 0|8@1+ (1,0) [0|0] "" ECU
 SG_ Wide : 8|64@1- (1,0) [0|0] "" ECU
 SG_ Mid : 100|30@1- (0.001,0) [0|0] "" ECU
 SG_ MotoMid : 263|40@0+ (1,0) [0|0] "" ECU
 SG_ Dbl : 320|64@1- (1,0) [0|0] "" ECU
 SG_ Last : 504|8@1+ (1,0) [0|0] "" ECU
 SG_ LastBE : 495|3@0+ (1,0) [0|0] "" ECU

BO_ 1537 Fd64Mux: 64 ECU
 SG_ K M : 0|2@1+ (1,0) [0|3] "" ECU
 SG_ K0 m0 : 8|16@1+ (1,0) [0|0] "" ECU
 SG_ K1 m1 : 200|16@1- (1,0) [0|0] "" ECU
 SG_ K2 m2 : 500|12@1+ (1,0) [0|0] "" ECU

BO_ 1792 Short: 8 ECU
 SG_ B0 : 0|8@1+ (1,0) [0|0] "" ECU
 SG_ Cross : 12|12@1+ (1,0) [0|0] "" ECU
 SG_ MotoCross : 31|10@0- (1,0) [0|0] "" ECU
 SG_ Tail2 : 48|15@1- (0.1,0) [0|0] "" ECU
 SG_ Bit63 : 63|1@0+ (1,0) [0|0] "" ECU

BO_ 1793 ShortMux: 8 ECU
 SG_ Mx M : 40|4@1+ (1,0) [0|15] "" ECU
 SG_ Q0 m0 : 0|16@1+ (1,0) [0|0] "" ECU
 SG_ Q1 m1 : 48|16@1+ (1,0) [0|0] "" ECU
 SG_ Base : 16|8@1+ (1,0) [0|0] "" ECU

BO_ 1794 Six: 6 ECU
 SG_ Six0 : 0|24@1+ (1,0) [0|0] "" ECU
 SG_ Six1 : 24|24@1- (1,0) [0|0] "" ECU

SIG_VALTYPE_ 1536 Dbl : 2;
"""


def finite_floats(layout):
    """Payload shaper: writes random finite floats at (byte offset, size, big_endian)."""

    def shape(rng: random.Random, data: bytearray) -> None:
        if rng.random() < 0.25:
            return  # keep the random bits (NaN/inf/subnormal now and then)
        for offset, size, big in layout:
            if offset + size > len(data):
                continue
            value = rng.choice([
                rng.uniform(-1e6, 1e6),
                rng.uniform(-1, 1),
                rng.uniform(-1e30, 1e30),
                0.0,
                -0.0,
                float(rng.randint(-1000, 1000)),
            ])
            fmt = (">" if big else "<") + ("f" if size == 4 else "d")
            data[offset:offset + size] = struct.pack(fmt, value)

    return shape


def small_field(byte: int, mask: int, values: list[int]):
    """Payload shaper: biases a multiplexor field towards given values."""

    def shape(rng: random.Random, data: bytearray) -> None:
        if byte < len(data) and rng.random() < 0.7:
            shift = (mask & -mask).bit_length() - 1
            data[byte] = (data[byte] & ~mask) | ((rng.choice(values) << shift) & mask)

    return shape


def chain(*shapes):
    def shape(rng, data):
        for s in shapes:
            s(rng, data)

    return shape


CASES = [
    Case("intel", INTEL, [
        FrameSpec(256), FrameSpec(257), FrameSpec(258), FrameSpec(259), FrameSpec(260),
        FrameSpec(0x555, weight=2),  # unknown ID
    ]),
    Case("motorola", MOTOROLA, [
        FrameSpec(512), FrameSpec(513), FrameSpec(514), FrameSpec(515), FrameSpec(516),
    ]),
    Case("float", FLOAT, [
        # F32b: Motorola start 39, 32 bits: bytes 4..7, big-endian.
        FrameSpec(768, shape=finite_floats([(0, 4, False), (4, 4, True)])),
        FrameSpec(769, shape=finite_floats([(0, 8, False)])),
        FrameSpec(770, shape=finite_floats([(0, 8, True)])),
        FrameSpec(771, shape=finite_floats([(2, 4, False)])),
    ]),
    Case("mux", MUX, [
        FrameSpec(1024, weight=20),
        FrameSpec(1025, weight=20, shape=small_field(0, 0xF0, [0, 1, 9])),
    ]),
    Case("extmux", EXTMUX, [
        FrameSpec(1280, weight=20, shape=chain(
            small_field(0, 0x0F, [0, 1, 2, 3, 4, 5, 6, 7]),
            small_field(1, 0x0F, [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10]),
        )),
        FrameSpec(1281, weight=20, shape=small_field(0, 0xFF, [0, 49, 50, 99, 100, 120, 121, 150, 200])),
    ]),
    Case("extid_fd_short", EXTID_FD_SHORT, [
        FrameSpec(0x18FEF1FE, extended=True),
        FrameSpec(0x123, extended=True),
        FrameSpec(0x123),
        FrameSpec(0x18FEF1FF, extended=True, weight=2),  # unknown extended ID
        FrameSpec(0x600, fd=True, lengths=FD_LENGTHS[8:] + [64] * 6, weight=15,
                  shape=finite_floats([(40, 8, False)])),
        FrameSpec(0x601, fd=True, lengths=FD_LENGTHS, weight=10,
                  shape=small_field(0, 0x03, [0, 1, 2, 3])),
        FrameSpec(0x700, lengths=list(range(0, 9)), weight=15),
        FrameSpec(0x701, lengths=list(range(0, 9)), weight=15,
                  shape=small_field(5, 0x0F, [0, 1, 2])),
        FrameSpec(0x702, lengths=[4, 5, 6, 7, 8]),  # DBC length 6: short and long frames
        FrameSpec(0x700, fd=True, lengths=[8, 12], weight=3),  # FD frame, classic DBC entry
    ]),
]

# --------------------------------------------------------------------------- generation


def frame_text(spec: FrameSpec, data: bytes, rng: random.Random) -> str:
    ident = f"{spec.can_id:08X}" if spec.extended else f"{spec.can_id:03X}"
    if spec.fd:
        return f"{ident}##{rng.randrange(4):X}{data.hex().upper()}"
    return f"{ident}#{data.hex().upper()}"


def random_payload(rng: random.Random, length: int) -> tuple[bytearray, bool]:
    """Random bytes, and whether to shape them further: now and then all zeros or all
    ones instead (left as they are), for the edges of every range."""
    roll = rng.random()
    if roll < 0.03:
        return bytearray(length), False
    if roll < 0.06:
        return bytearray(b"\xff" * length), False
    return bytearray(rng.getrandbits(8) for _ in range(length)), True


def generate(case: Case, frames: int, seed: int) -> list[tuple[str, FrameSpec, bytes]]:
    rng = random.Random(f"{seed}:{case.name}")
    weights = [s.weight for s in case.specs]
    out = []
    for _ in range(frames):
        spec = rng.choices(case.specs, weights)[0]
        length = rng.choice(spec.lengths)
        data, shaped = random_payload(rng, length)
        if shaped and spec.shape is not None:
            spec.shape(rng, data)
        out.append((frame_text(spec, bytes(data), rng), spec, bytes(data)))
    return out


# --------------------------------------------------------------------------- decoding


class Reference:
    """cantools decoding with the comparison semantics described at the top."""

    def __init__(self, db):
        self.db = db
        self.mux_no_signals = 0

    def _node_values(self, message, node, data: bytes) -> dict:
        """The values of the signals of one node of cantools' codec tree."""
        return decode_data(data, message.length, node["signals"], node["formats"],
                           False, True, True, True)

    def _walk(self, message, node, data: bytes) -> dict:
        decoded = self._node_values(message, node, data)
        for signal, table in node["multiplexers"].items():
            if signal not in decoded:
                continue
            sub = table.get(message._get_mux_number(decoded, signal))
            if sub is not None:
                decoded.update(self._walk(message, sub, data))
        return decoded

    def decode(self, can_id: int, extended: bool, data: bytes) -> dict:
        """`MESSAGE.SIGNAL -> value` for one frame; empty for an unknown ID."""
        try:
            message = self.db.get_message_by_frame_id(can_id, force_extended_id=extended)
        except KeyError:
            return {}
        prefix = self.message_name(message)
        return {f"{prefix}.{self.signal_name(name)}": value
                for name, value in self.decode_message(message, data).items()}

    def message_name(self, message) -> str:
        return message.name

    def signal_name(self, name: str) -> str:
        return name

    def decode_message(self, message, data: bytes) -> dict:
        """`SIGNAL -> value` for one frame of `message`."""
        try:
            decoded = message.decode(data, decode_choices=False, scaling=True,
                                     allow_truncated=True)
        except DecodeError as error:
            if not str(error).startswith("expected multiplexer id"):
                raise
            self.mux_no_signals += 1
            decoded = self._walk(message, message._codecs, data)
        return decoded


def read_csv(path: Path) -> dict[str, dict[str, float]]:
    by_time: dict[str, dict[str, float]] = {}
    with path.open(newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header != ["time_s", "signal", "value"]:
            raise SystemExit(f"{path}: unexpected header {header}")
        for time_s, signal, value in reader:
            row = by_time.setdefault(time_s, {})
            if signal in row:
                raise SystemExit(f"{path}: {signal} twice at {time_s}")
            row[signal] = float(value)
    return by_time


def same(expected, got: float) -> bool:
    if isinstance(expected, int) and not isinstance(expected, bool) and abs(expected) < 2**53:
        return float(expected) == got
    expected = float(expected)
    if math.isnan(expected) or math.isnan(got):
        return math.isnan(expected) and math.isnan(got)
    if math.isinf(expected) or math.isinf(got):
        return expected == got
    return abs(expected - got) <= 1e-12 * max(abs(expected), abs(got))


def time_text(i: int) -> str:
    us = T0_US + i * 1000
    return f"{us // 1_000_000}.{us % 1_000_000:06d}"


def run_case(case: Case, args, workdir: Path) -> tuple[int, int, list[str]]:
    dbc_path = workdir / f"{case.name}.dbc"
    dbc_path.write_text(case.dbc)
    db = cantools.database.load_file(str(dbc_path), database_format="dbc", strict=True)
    frames = [(text, spec.can_id, spec.extended, data)
              for text, spec, data in generate(case, args.frames, args.seed)]
    reference = Reference(db)
    result = compare(case.name, dbc_path, frames, reference, args, workdir)
    print(f"{case.name}: frames {len(frames)}, values {result.values}, mismatches {len(result.mismatches)}"
          f" (mux-no-signals {reference.mux_no_signals})")
    return len(frames), result.values, result.mismatches


@dataclass
class Compared:
    """What one log's comparison found."""

    values: int = 0
    signals: set = field(default_factory=set)
    mismatches: list = field(default_factory=list)
    stderr: str = ""


def compare(name: str, dbc_path: Path, frames, reference, args, workdir: Path) -> Compared:
    """Writes `frames` ((candump text, ID, extended, data)) as a candump log, exports it
    with shocklog and compares every value with `reference.decode(ID, extended, data)`."""
    log_path = workdir / f"{name}.log"
    csv_path = workdir / f"{name}.csv"
    with log_path.open("w") as f:
        for i, (text, _, _, _) in enumerate(frames):
            f.write(f"({time_text(i)}) can0 {text}\n")
    proc = subprocess.run(
        [args.shocklog, "export", str(log_path), "--dbc", str(dbc_path), "-o", str(csv_path)],
        capture_output=True, text=True)
    result = Compared(stderr=proc.stderr)
    if proc.returncode != 0 or not csv_path.exists():
        result.mismatches.append(f"shocklog export exited {proc.returncode}: {proc.stderr.strip()[-2000:]}")
        return result
    got_all = read_csv(csv_path)
    for i, (text, can_id, extended, data) in enumerate(frames):
        t = time_text(i)
        expected = reference.decode(can_id, extended, data)
        got = got_all.pop(t, {})
        for signal in sorted(set(expected) | set(got)):
            if signal not in got:
                result.mismatches.append(f"frame {t} `{text}`: {signal}: cantools {expected[signal]!r}, shocklog missing")
            elif signal not in expected:
                result.mismatches.append(f"frame {t} `{text}`: {signal}: cantools missing, shocklog {got[signal]!r}")
            else:
                result.values += 1
                result.signals.add(signal)
                if not same(expected[signal], got[signal]):
                    result.mismatches.append(f"frame {t} `{text}`: {signal}: cantools {expected[signal]!r}, shocklog {got[signal]!r}")
    for t, rest in sorted(got_all.items()):
        result.mismatches.append(f"shocklog has values at {t} that match no frame: {sorted(rest)}")
    return result


# --------------------------------------------------------------------------- opendbc

OPENDBC_VERSION_FILE = Path(__file__).with_name("opendbc-version")


def opendbc_files(workdir: Path) -> list[Path]:
    """Every DBC of the opendbc package: its `dbc/*.dbc` and the DBCs it generates from
    `dbc/generator/` (`get_generated_dbcs()`, written to `workdir`)."""
    import opendbc  # its __init__ imports nothing but os

    files = sorted(Path(opendbc.DBC_PATH).glob("*.dbc"))
    generated = workdir / "opendbc-generated"
    generated.mkdir(parents=True, exist_ok=True)
    for name, text in sorted(opendbc.get_generated_dbcs().items()):
        path = generated / f"{name}.dbc"
        path.write_text(text)
        files.append(path)
    return files


def dbc_text(path: Path) -> str:
    data = path.read_bytes()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return data.decode("cp1252")


WORD_START = r"(?<![\w.])"
WORD_END = r"(?![\w.])"


def fix_for_cantools(text: str) -> tuple[str, list[str], dict[str, str]]:
    """The DBC text made loadable by cantools, where it is not, with the fix-ups made and
    the renamed names (new -> old). None of them changes how a signal decodes:

    * comments (`CM_`) dropped: cantools refuses `CM_ SG_ 304 "..."` (no signal name),
      `CM_ 145 "..."` and a `CM_` without its `;`;
    * value tables (`VAL_`) dropped: cantools refuses a `VAL_` of a signal the file
      lacks; values are compared as numbers (`decode_choices=False`) anyway;
    * `.25` written `0.25`: cantools' grammar needs the leading digit;
    * names starting with a digit (`2017_5`, `0_COUNTER`) prefixed `D_`, and named back
      in the comparison;
    * IDs over 11 bits without the extended flag (bit 31) given the flag, as shocklog
      reads them (cantools refuses them: `Standard frame id ... is more than 11 bits`);
      a message whose ID has more than 29 bits (no CAN frame has it) dropped, as shocklog
      leaves it out.
    """
    fixes = []
    renamed: dict[str, str] = {}
    out = re.sub(r'(?ms)^[ \t]*CM_ [^"]*?"(?:[^"\\]|\\.)*"[ \t]*;?', "", text)
    if out != text:
        fixes.append("comments dropped")
    text, out = out, re.sub(r"(?m)^[ \t]*VAL_ [^\n]*$", "", out)
    if out != text:
        fixes.append("value tables dropped")
    text, out = out, re.sub(r"(?<=[(\[|,])(-?)\.(\d)", r"\g<1>0.\2", out)
    if out != text:
        fixes.append("leading-dot numbers")
    names = set(re.findall(r"(?m)^[ \t]*BO_ \d+ (\d\w*):", out))
    names |= set(re.findall(r"(?m)^[ \t]*SG_ (\d\w*)[ :]", out))
    for name in sorted(names):
        out = re.sub(WORD_START + re.escape(name) + WORD_END, f"D_{name}", out)
        renamed[f"D_{name}"] = name
    if names:
        fixes.append(f"{len(names)} names starting with a digit prefixed")
    huge = {int(n) for n in re.findall(r"(?m)^[ \t]*BO_ (\d+) ", out)
            if 0x1FFF_FFFF < int(n) < 0x8000_0000}
    if huge:
        block = r"(?m)^[ \t]*BO_ ({}) [^\n]*\n(?:[ \t]+SG_ [^\n]*\n)*".format(
            "|".join(str(n) for n in sorted(huge)))
        out = re.sub(block, "", out)
        out = re.sub(r"(?m)^[ \t]*(?:SIG_VALTYPE_|SG_MUL_VAL_|BO_TX_BU_|BA_ \"[^\"]*\" (?:BO_|SG_)) ({})\b[^\n]*$"
                     .format("|".join(str(n) for n in sorted(huge))), "", out)
        fixes.append(f"{len(huge)} messages with IDs over 29 bits dropped")
    wide = {int(n) for n in re.findall(r"(?m)^[ \t]*BO_ (\d+) ", out)
            if 0x7FF < int(n) < 0x8000_0000}
    if wide:
        pattern = re.compile(r"(?m)^([ \t]*(?:BO_|SIG_VALTYPE_|SG_MUL_VAL_|BO_TX_BU_)[ \t]+|"
                             r'[ \t]*BA_ "[^"]*" (?:BO_|SG_) )(\d+)\b')
        out = pattern.sub(lambda m: m.group(1) + (str(int(m.group(2)) | 0x8000_0000)
                                                 if int(m.group(2)) in wide else m.group(2)), out)
        fixes.append(f"{len(wide)} IDs over 11 bits given the extended flag")
    return out, fixes, renamed


def signal_bytes(signal) -> int:
    """The bytes a frame needs to hold the signal."""
    if signal.byte_order == "little_endian":
        last = signal.start + signal.length - 1
    else:
        last = 8 * (signal.start // 8) + 7 - signal.start % 8 + signal.length - 1
    return last // 8 + 1


def frame_length(n: int) -> int:
    """`n` bytes rounded up to a length a (CAN FD) frame can have."""
    return n if n <= 8 else next(length for length in FD_LENGTHS if length >= min(n, 64))


def put_raw(data: bytearray, signal, raw: int) -> None:
    """Writes a signal's raw bits into `data` (the bits that fit)."""
    for k in range(signal.length):
        if signal.byte_order == "little_endian":
            linear, bit = signal.start + k, (raw >> k) & 1
            byte, position = linear // 8, linear % 8
        else:
            linear = 8 * (signal.start // 8) + 7 - signal.start % 8 + k
            bit = (raw >> (signal.length - 1 - k)) & 1
            byte, position = linear // 8, 7 - linear % 8
        if byte < len(data):
            data[byte] = (data[byte] & ~(1 << position)) | (bit << position)


def message_frames(message, rng: random.Random, count: int):
    """Random frames of `message`: mostly of its length, some shorter, some long enough
    for its signals beyond that length; multiplexors set to their pages most times."""
    need = max([message.length] + [signal_bytes(s) for s in message.signals])
    own = frame_length(min(message.length, 64))
    for _ in range(count):
        roll = rng.random()
        if roll < 0.1 and own > 0:
            length = rng.choice([n for n in range(0, 9) if n < own] + [n for n in FD_LENGTHS if 8 < n < own])
        elif roll < 0.3 and need > message.length:
            length = frame_length(min(need, 64))
        else:
            length = own
        data, shaped = random_payload(rng, length)
        if shaped:
            node = message._codecs
            while node is not None and node["multiplexers"]:
                mux_name, pages = next(iter(node["multiplexers"].items()))
                if rng.random() >= 0.8:
                    break
                page = rng.choice(sorted(pages))
                put_raw(data, message.get_signal_by_name(mux_name), page)
                node = pages[page]
        fd = length > 8 or message.length > 8
        ident = f"{message.frame_id:08X}" if message.is_extended_frame else f"{message.frame_id:03X}"
        text = f"{ident}##{rng.randrange(4):X}{data.hex().upper()}" if fd else f"{ident}#{data.hex().upper()}"
        yield text, message.frame_id, message.is_extended_frame, bytes(data)


class LenientReference(Reference):
    """cantools non-strict as the reference for a real DBC. A message cantools' strict
    check refuses (overlapping signals, a signal beyond the frame) is decoded by
    cantools as a whole into garbage or `DecodeError('unpacking failed')`: its bit
    layout is one sequence of the signals in order. For those messages each signal is
    decoded alone, with cantools' own codec (`create_encode_decode_formats` of that one
    signal, over as many bytes as it needs, and `decode_data`), the multiplexing walked
    in cantools' codec tree; every other message is decoded by `Message.decode`."""

    def __init__(self, db, renamed: dict[str, str]):
        super().__init__(db)
        self.renamed = renamed
        self.formats = {}
        self.bad = set()
        self.bad_frames = 0
        self.bad_frames_raised = 0
        self.names = {}
        counts: dict[str, int] = {}
        for message in db.messages:
            counts[message.name] = counts.get(message.name, 0) + 1
        for message in db.messages:
            try:
                message._check_signal_tree([None] * (8 * message.length), message._signal_tree)
            except cantools.database.errors.Error:
                self.bad.add(id(message))
            name = renamed.get(message.name, message.name)
            if counts[message.name] > 1:  # shocklog's `NAME[0xID]`
                key = (f"{message.frame_id:08X}" if message.is_extended_frame
                       else f"{message.frame_id:03X}")
                name = f"{name}[0x{key}]"
            self.names[id(message)] = name

    def _one(self, message, signal, data: bytes):
        key = (id(message), signal.name)
        if key not in self.formats:
            n = max(message.length, signal_bytes(signal))
            self.formats[key] = (n, create_encode_decode_formats([signal], n))
        n, formats = self.formats[key]
        if signal_bytes(signal) > 64:
            return None  # no frame holds it
        return decode_data(data, n, [signal], formats, False, True, True, True).get(signal.name)

    def _node_values(self, message, node, data: bytes) -> dict:
        if id(message) not in self.bad:
            return super()._node_values(message, node, data)
        decoded = {}
        for signal in node["signals"]:
            value = self._one(message, signal, data)
            if value is not None:
                decoded[signal.name] = value
        return decoded

    def decode_message(self, message, data: bytes) -> dict:
        if id(message) in self.bad:
            # What cantools' own decoding makes of it, counted for the summary.
            self.bad_frames += 1
            try:
                message.decode(data, decode_choices=False, scaling=True, allow_truncated=True)
            except (DecodeError, ValueError):
                self.bad_frames_raised += 1
            return self._walk(message, message._codecs, data)
        return super().decode_message(message, data)

    def message_name(self, message) -> str:
        return self.names[id(message)]

    def signal_name(self, name: str) -> str:
        return self.renamed.get(name, name)


def run_opendbc(args, workdir: Path) -> int:
    """Every opendbc DBC against cantools non-strict; prints one line per DBC with a
    problem and the totals; returns the number of DBCs that failed."""
    import opendbc

    version = getattr(opendbc, "__version__", None)
    try:
        from importlib.metadata import version as dist_version
        version = dist_version("opendbc")
    except Exception:  # pragma: no cover
        pass
    pinned = OPENDBC_VERSION_FILE.read_text().strip()
    if version != pinned:
        print(f"opendbc {version} installed, {pinned} pinned in {OPENDBC_VERSION_FILE.name}", file=sys.stderr)
        return 1
    files = opendbc_files(workdir)
    totals = dict(dbcs=0, as_is=0, fixed=0, messages=0, bad_messages=0, signals=0, defined=0,
                  frames=0, values=0, mismatches=0, warnings=0, bad_frames=0, raised=0)
    failed = 0
    for path in files:
        name = "opendbc-" + path.stem
        text = dbc_text(path)
        renamed: dict[str, str] = {}
        try:
            db = cantools.database.load_string(text, database_format="dbc", strict=False)
            totals["as_is"] += 1
            fixes = []
        except Exception:
            fixed, fixes, renamed = fix_for_cantools(text)
            try:
                db = cantools.database.load_string(fixed, database_format="dbc", strict=False)
            except Exception as error:
                print(f"{path.name}: cantools cannot load it even after {fixes}: {error}")
                failed += 1
                continue
            totals["fixed"] += 1
        rng = random.Random(f"{args.seed}:{path.name}")
        frames = []
        for message in db.messages:
            frames.extend(message_frames(message, rng, args.frames_per_message))
        reference = LenientReference(db, renamed)
        result = compare(name, path, frames, reference, args, workdir)
        warnings = result.stderr.count("warning: DBC ")
        totals["dbcs"] += 1
        totals["messages"] += len(db.messages)
        totals["bad_messages"] += len(reference.bad)
        totals["signals"] += len(result.signals)
        totals["defined"] += sum(len(m.signals) for m in db.messages)
        totals["frames"] += len(frames)
        totals["values"] += result.values
        totals["mismatches"] += len(result.mismatches)
        totals["warnings"] += warnings
        totals["bad_frames"] += reference.bad_frames
        totals["raised"] += reference.bad_frames_raised
        if result.mismatches or fixes or reference.bad or args.verbose:
            print(f"{path.name}: messages {len(db.messages)} ({len(reference.bad)} with bad signals),"
                  f" signals {len(result.signals)}, frames {len(frames)}, values {result.values},"
                  f" mismatches {len(result.mismatches)}, warning lines on stderr {warnings}"
                  + (f"; for cantools: {', '.join(fixes)}" if fixes else ""))
        if result.mismatches:
            failed += 1
            for line in result.mismatches[:args.show]:
                print(f"  {line}")
            if len(result.mismatches) > args.show:
                print(f"  ... and {len(result.mismatches) - args.show} more")
    print(f"opendbc {version}: {len(files)} DBCs, {totals['dbcs']} compared ({totals['as_is']} loaded by"
          f" cantools as they are, {totals['fixed']} after fix-ups), {totals['messages']} messages"
          f" ({totals['bad_messages']} with bad signals), {totals['signals']} of {totals['defined']} signals compared,"
          f" {totals['frames']} frames, {totals['values']} values, {totals['mismatches']} mismatches;"
          f" {len(files) - failed} passed, {failed} failed")
    print(f"  (cantools' Message.decode raised on {totals['raised']} of the {totals['bad_frames']} frames"
          " of messages with bad signals; those are compared with each signal decoded alone)")
    return failed


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--shocklog", default=DEFAULT_SHOCKLOG, help="path to the shocklog binary")
    parser.add_argument("--frames", type=int, default=5000, help="frames per DBC (default 5000)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    parser.add_argument("--keep", type=Path, help="write the DBCs, logs and CSVs here and keep them")
    parser.add_argument("--show", type=int, default=20, help="mismatches listed per DBC (default 20)")
    parser.add_argument("--frames-per-message", type=int, default=20,
                        help="random frames per message of each opendbc DBC (default 20)")
    parser.add_argument("--no-opendbc", action="store_true",
                        help="skip the opendbc collection (`pip install opendbc==VERSION --no-deps`)")
    parser.add_argument("--verbose", action="store_true", help="one line per opendbc DBC, even when clean")
    args = parser.parse_args()
    if not Path(args.shocklog).is_file():
        print(f"shocklog binary not found: {args.shocklog} (build it or pass --shocklog)", file=sys.stderr)
        return 2
    print(f"cantools {cantools.__version__}, shocklog {args.shocklog}, seed {args.seed}")
    passed = failed = 0
    with tempfile.TemporaryDirectory(prefix="compare_cantools_") as tmp:
        workdir = args.keep or Path(tmp)
        workdir.mkdir(parents=True, exist_ok=True)
        for case in CASES:
            _, _, mismatches = run_case(case, args, workdir)
            if mismatches:
                failed += 1
                for line in mismatches[:args.show]:
                    print(f"  {line}")
                if len(mismatches) > args.show:
                    print(f"  ... and {len(mismatches) - args.show} more")
            else:
                passed += 1
        print(f"{passed} passed, {failed} failed")
        if not args.no_opendbc:
            failed += run_opendbc(args, workdir)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
