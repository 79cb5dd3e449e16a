//! Vector binary logging files (`.blf`, CANoe, CANalyzer, python-can's `BLFWriter`), as
//! the public descriptions of the format lay them out (Toby Lorenz's `vector_blf`,
//! python-can, Wireshark): all little-endian.
//!
//! - A file header: `LOGG`, its own length (144 bytes as written), the writing
//!   application and its version, the file size, the object count and the start and
//!   stop times as Windows `SYSTEMTIME`s (year, month, weekday, day, hour, minute,
//!   second, millisecond).
//! - Objects, each `LOBJ`, its header length, header version, object length and type,
//!   padded to `length % 4` bytes. At the top level they are log containers (type 10):
//!   a compression method (0 none, 2 zlib) and the uncompressed length, then the data:
//!   further objects, which may straddle from one container into the next.
//! - Inner objects have a header of version 1 (flags, client index, object version,
//!   a 64-bit time) or 2 (flags, time status, object version, time, original time); the
//!   flags say the time's unit (1: 10 µs, 2: 1 ns), from the start time.
//!
//! Read as frames: `CAN_MESSAGE` (1) and `CAN_MESSAGE2` (86), `CAN_FD_MESSAGE` (100),
//! `CAN_FD_MESSAGE_64` (101), and error frames `CAN_ERROR` (2) and `CAN_ERROR_EXT`
//! (73). Other objects are skipped by their length and counted by type. Every length is
//! bounded; damage is recorded with its byte offset and the frames before it are kept.

use crate::frame::{days_from_civil, Bus, Frame, FrameKind, MAX_TIMESTAMP_NS};
use crate::sink::FrameSink;
use crate::stats::{Ingest, EXAMPLES};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::Read;

/// Most bytes a log container may hold, compressed or not: python-can writes 128 KiB,
/// CANoe less; a length over this is damage, not an allocation.
pub const MAX_CONTAINER_BYTES: u32 = 64 << 20;
/// Most bytes one inner object may have (a CAN object has 48 to 150).
pub const MAX_OBJECT_BYTES: u32 = 64 << 20;
/// Most bytes the file header may claim (it is 144).
const MAX_FILE_HEADER_BYTES: u32 = 1 << 16;
/// The file header's fields, bytes: up to the stop time.
const FILE_HEADER_FIELDS: usize = 72;
/// Signature, header length, header version, object length, type.
const BASE_HEADER: usize = 16;
/// A log container's own header after the base header: method, uncompressed length.
const CONTAINER_HEADER: usize = 16;
/// Frames after which the signal columns are sized from the share of the file read.
const RESERVE_AFTER_FRAMES: u64 = 1 << 14;

const OBJECT_SIGNATURE: &[u8; 4] = b"LOBJ";

const CAN_MESSAGE: u32 = 1;
const CAN_ERROR: u32 = 2;
const LOG_CONTAINER: u32 = 10;
const CAN_ERROR_EXT: u32 = 73;
const CAN_MESSAGE2: u32 = 86;
const CAN_FD_MESSAGE: u32 = 100;
const CAN_FD_MESSAGE_64: u32 = 101;

/// Object header flag: the time counts 10 µs (else 1 ns).
const TIME_TEN_MICS: u32 = 1;
/// Extended-ID bit of a BLF CAN ID.
const EXTENDED_ID: u32 = 0x8000_0000;
/// `CAN_MESSAGE` and `CAN_FD_MESSAGE` flags: remote request.
const REMOTE_FLAG: u8 = 0x80;
/// `CAN_FD_MESSAGE` FD flags: FD frame, bit rate switch, error state indicator.
const FD_EDL: u8 = 0x1;
const FD_BRS: u8 = 0x2;
const FD_ESI: u8 = 0x4;
/// `CAN_FD_MESSAGE_64` flags.
const FD64_REMOTE: u32 = 0x0010;
const FD64_EDL: u32 = 0x1000;
const FD64_BRS: u32 = 0x2000;
const FD64_ESI: u32 = 0x4000;

/// What a BLF file held beyond its frames, and what could not be read.
#[derive(Clone, Debug, Default, Serialize)]
pub struct BlfStats {
    /// The writing application's number (5: python-can; CANoe and CANalyzer others)
    /// and version, and the BL library version, as the header gives them.
    pub application: String,
    /// The file header's length, bytes.
    pub header_bytes: u32,
    /// The file size the header gives (the header is written last: a file cut short
    /// while logging says less).
    pub declared_file_bytes: u64,
    /// The object count the header gives.
    pub declared_objects: u32,
    /// The header's start and stop times as written (`SYSTEMTIME`, no time zone).
    pub start: Option<String>,
    /// See `start`.
    pub stop: Option<String>,
    /// Log containers read.
    pub containers: u64,
    /// Those of them zlib-compressed.
    pub compressed_containers: u64,
    /// Objects read outside containers' own headers (frames and skipped ones).
    pub objects: u64,
    /// Objects skipped by type: not CAN frames (or an object header version other
    /// than 1 and 2, under type 0).
    pub skipped_objects: BTreeMap<u32, u64>,
    /// The first damage, each with where it is.
    pub damage: Vec<BlfDamage>,
    /// Damage past the listed.
    pub more_damage: u64,
}

impl BlfStats {
    /// Whether part of the file could not be read (exit code 3).
    pub fn is_damaged(&self) -> bool {
        !self.damage.is_empty()
    }

    /// One line per listed damage, then one for the rest.
    pub fn damage_lines(&self) -> Vec<String> {
        let mut lines: Vec<String> = self.damage.iter().map(BlfDamage::describe).collect();
        if self.more_damage > 0 {
            lines.push(format!("and {} more damaged places", self.more_damage));
        }
        lines
    }

    fn add_damage(&mut self, damage: BlfDamage) {
        if self.damage.len() < EXAMPLES {
            self.damage.push(damage);
        } else {
            self.more_damage += 1;
        }
    }
}

/// Where a BLF file is damaged and how.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct BlfDamage {
    /// Byte offset in the file: of the damage, or of the container it is in.
    pub offset: u64,
    /// Inside a log container: the offset in its uncompressed data.
    pub in_container: Option<u64>,
    /// What is wrong.
    pub what: String,
}

impl BlfDamage {
    /// `at byte 1234: ...` or `in the container at byte 1234, byte 56 of its data: ...`.
    pub fn describe(&self) -> String {
        match self.in_container {
            Some(inner) => format!(
                "in the log container at byte {}, byte {inner} of its data: {}",
                self.offset, self.what
            ),
            None => format!("at byte {}: {}", self.offset, self.what),
        }
    }
}

/// Where a run of the inner object stream came from.
#[derive(Clone, Copy, Debug)]
struct Span {
    /// Offset of its first byte in the stream.
    stream_start: u64,
    /// The container's (or the top-level object's) file offset.
    file_offset: u64,
    /// A container's data (else a top-level object's own bytes).
    container: bool,
}

/// The file as it is read, with its byte offset.
struct Input<R> {
    reader: R,
    offset: u64,
}

impl<R: Read> Input<R> {
    /// Fills `out` unless the file ends first; how many bytes came.
    fn fill(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let mut got = 0;
        while got < out.len() {
            match self.reader.read(&mut out[got..]) {
                Ok(0) => break,
                Ok(n) => got += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
        self.offset += got as u64;
        Ok(got)
    }

    /// Appends up to `n` bytes to `out`; how many came.
    fn append(&mut self, n: u64, out: &mut Vec<u8>) -> std::io::Result<u64> {
        let got = (&mut self.reader).take(n).read_to_end(out)? as u64;
        self.offset += got;
        Ok(got)
    }
}

/// The reader's state: the sink, the stats, and the inner object stream.
struct BlfReader<'s, 'a> {
    sink: &'s mut FrameSink<'a>,
    stats: BlfStats,
    /// The header's start time, epoch ns (0 when it gives none).
    start_ns: i64,
    /// The inner object stream not yet parsed, from `pos`.
    stream: Vec<u8>,
    pos: usize,
    /// The stream offset of `stream[0]`.
    base: u64,
    spans: Vec<Span>,
    /// After damage: look for the next `LOBJ` instead of expecting one.
    resync: bool,
    /// Compressed container data, reused.
    compressed: Vec<u8>,
    inflater: flate2::Decompress,
    size_bytes: Option<u64>,
    reserved: bool,
    /// The file ended inside an object (recorded): what is cut off with it is no
    /// further damage.
    cut_short: bool,
    /// The buses of channels 0 to 15, made once.
    buses: [Option<Bus>; 16],
}

/// Reads a BLF file into `sink`: its frames, the header's start time as the session's
/// start, the BLF stats. Damage ends the read where the file's framing is lost (and is
/// recorded, with its byte offset); I/O errors are errors.
pub(crate) fn read<R: Read>(
    reader: R,
    mut sink: FrameSink<'_>,
    progress: &mut dyn FnMut(u64),
    size_bytes: Option<u64>,
) -> std::io::Result<Ingest> {
    let mut input = Input { reader, offset: 0 };
    let mut blf = BlfReader {
        sink: &mut sink,
        stats: BlfStats::default(),
        start_ns: 0,
        stream: Vec::new(),
        pos: 0,
        base: 0,
        spans: Vec::new(),
        resync: false,
        compressed: Vec::new(),
        inflater: flate2::Decompress::new(true),
        size_bytes,
        reserved: false,
        cut_short: false,
        buses: [None; 16],
    };
    let start_time = blf.file_header(&mut input)?;
    if blf.stats.header_bytes > 0 {
        blf.objects(&mut input, progress)?;
    }
    let stats = blf.stats;
    sink.stats.notes.push(format!(
        "Vector BLF by {}; {} log containers ({} zlib), {} objects",
        stats.application, stats.containers, stats.compressed_containers, stats.objects
    ));
    if !stats.skipped_objects.is_empty() {
        let skipped: Vec<String> = stats
            .skipped_objects
            .iter()
            .map(|(kind, n)| format!("{n} of type {kind}"))
            .collect();
        sink.stats.notes.push(format!(
            "BLF objects skipped (not CAN frames): {}",
            skipped.join(", ")
        ));
    }
    sink.stats.blf = Some(stats);
    let mut ingest = sink.finish();
    ingest.info.start_time = start_time;
    Ok(ingest)
}

/// Reads a `u16`, `u32`, `u64` at `at` (the caller checked the length).
fn u16_at(bytes: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([bytes[at], bytes[at + 1]])
}
fn u32_at(bytes: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"))
}
fn u64_at(bytes: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"))
}

/// A `SYSTEMTIME` as epoch ns (taken as UTC, as python-can does: the file has no time
/// zone) and as ISO 8601 without a zone; `None` when it is zero or not a date.
fn system_time(bytes: &[u8]) -> Option<(i64, String)> {
    let field = |i: usize| u16_at(bytes, 2 * i);
    let (year, month, day) = (field(0), field(1), field(3));
    let (hour, minute, second, ms) = (field(4), field(5), field(6), field(7));
    let month_days = [31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31];
    let leap = (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
    let last_day = match month {
        2 if leap => 29,
        1..=12 => month_days[usize::from(month) - 1],
        _ => return None,
    };
    if !(1970..=2105).contains(&year)
        || !(1..=last_day).contains(&day)
        || hour > 23
        || minute > 59
        || second > 59
        || ms > 999
    {
        return None;
    }
    let days = days_from_civil(i64::from(year), u32::from(month), u32::from(day));
    let seconds = days * 86_400 + i64::from(hour) * 3600 + i64::from(minute) * 60;
    let ns = (seconds + i64::from(second)) * 1_000_000_000 + i64::from(ms) * 1_000_000;
    let iso = format!("{year:04}-{month:02}-{day:02}T{hour:02}:{minute:02}:{second:02}.{ms:03}");
    Some((ns, iso))
}

/// The bus of a BLF channel: `CAN1`, `CAN2`, ... as Vector's tools number them.
fn channel_bus(channel: u16) -> Bus {
    let mut name = [0u8; 8];
    name[..3].copy_from_slice(b"CAN");
    let mut digits = [0u8; 5];
    let mut n = channel;
    let mut count = 0;
    loop {
        digits[count] = b'0' + (n % 10) as u8;
        count += 1;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    for i in 0..count {
        name[3 + i] = digits[count - 1 - i];
    }
    Bus::new(&name[..3 + count]).unwrap_or_default()
}

/// A frame of an ID as BLF writes it (bit 31 extended); `Err` for a standard ID over
/// 7FF.
fn frame_for_id(raw_id: u32, timestamp_ns: i64) -> Result<Frame, String> {
    let extended = raw_id & EXTENDED_ID != 0;
    let id = raw_id & !EXTENDED_ID;
    if (extended && id > 0x1FFF_FFFF) || (!extended && id > 0x7FF) {
        return Err(format!("the CAN ID {raw_id:#010X} is not a standard (<= 7FF) or extended (<= 1FFFFFFF, bit 31 set) ID"));
    }
    Ok(Frame::new(timestamp_ns, id, extended))
}

/// A body shorter than its type needs.
fn too_short(kind: &str, body: usize, needed: usize) -> String {
    format!("a {kind} object with {body} bytes after its header; it needs {needed}")
}

/// `CAN_MESSAGE` and `CAN_MESSAGE2`: channel, flags, DLC, ID, 8 data bytes.
fn classic_message(body: &[u8], timestamp_ns: i64) -> Result<Frame, String> {
    if body.len() < 16 {
        return Err(too_short("CAN message", body.len(), 16));
    }
    let (flags, dlc) = (body[2], body[3]);
    let mut frame = frame_for_id(u32_at(body, 4), timestamp_ns)?;
    if dlc > 15 {
        return Err(format!("a CAN message with DLC {dlc}; a DLC is 0-15"));
    }
    let len = usize::from(dlc.min(8));
    if flags & REMOTE_FLAG != 0 {
        frame.kind = FrameKind::Remote;
    } else {
        frame.data[..len].copy_from_slice(&body[8..8 + len]);
        if dlc > 8 {
            frame.len8_dlc = dlc;
        }
    }
    frame.len = len as u8;
    Ok(frame)
}

/// `CAN_FD_MESSAGE`: channel, flags, DLC, ID, frame length, bit count, FD flags, valid
/// data bytes, 5 reserved, 64 data bytes.
fn fd_message(body: &[u8], timestamp_ns: i64) -> Result<Frame, String> {
    if body.len() < 20 {
        return Err(too_short("CAN FD message", body.len(), 20));
    }
    let (flags, dlc, fd_flags, valid) = (body[2], body[3], body[13], body[14]);
    let mut frame = frame_for_id(u32_at(body, 4), timestamp_ns)?;
    let fd = fd_flags & FD_EDL != 0;
    let remote = !fd && flags & REMOTE_FLAG != 0;
    let fd_bits = u8::from(fd_flags & FD_BRS != 0) | u8::from(fd_flags & FD_ESI != 0) << 1;
    fd_frame(&mut frame, body, 20, fd, remote, fd_bits, dlc, valid)?;
    Ok(frame)
}

/// `CAN_FD_MESSAGE_64`: channel, DLC, valid data bytes, TX count, ID, frame length,
/// flags, two bit-rate configurations, two time offsets, bit count, direction, the
/// offset of extended data, CRC (40 bytes), then the data. `object_bytes` and
/// `header_bytes` bound the data where the extended-data offset says nothing.
fn fd64_message(
    body: &[u8],
    timestamp_ns: i64,
    object_bytes: usize,
    header_bytes: usize,
) -> Result<Frame, String> {
    if body.len() < 40 {
        return Err(too_short("CAN FD 64 message", body.len(), 40));
    }
    let (dlc, valid, flags) = (body[1], body[2], u32_at(body, 12));
    let mut frame = frame_for_id(u32_at(body, 4), timestamp_ns)?;
    let fd = flags & FD64_EDL != 0;
    let remote = !fd && flags & FD64_REMOTE != 0;
    let fd_bits = u8::from(flags & FD64_BRS != 0) | u8::from(flags & FD64_ESI != 0) << 1;
    // The data ends at the extended data, when there is some, else with the object.
    let ext_data_offset = usize::from(body[35]);
    let data_end = if ext_data_offset != 0 {
        ext_data_offset
    } else {
        object_bytes
    };
    let room = data_end.saturating_sub(header_bytes + 40);
    let body = &body[..body.len().min(40 + room)];
    fd_frame(&mut frame, body, 40, fd, remote, fd_bits, dlc, valid)?;
    Ok(frame)
}

/// The data of an FD object's frame from `body[data_at..]`: FD frames take `valid`
/// bytes (0-64; missing bytes are zero, as CANoe reads them), classic ones up to 8.
#[allow(clippy::too_many_arguments)]
fn fd_frame(
    frame: &mut Frame,
    body: &[u8],
    data_at: usize,
    fd: bool,
    remote: bool,
    fd_bits: u8,
    dlc: u8,
    valid: u8,
) -> Result<(), String> {
    if dlc > 15 {
        return Err(format!("a CAN FD message with DLC {dlc}; a DLC is 0-15"));
    }
    let len = if fd {
        if valid > 64 {
            return Err(format!(
                "a CAN FD message with {valid} valid data bytes; at most 64"
            ));
        }
        frame.fd = true;
        frame.fd_flags = fd_bits;
        usize::from(valid)
    } else if remote {
        frame.kind = FrameKind::Remote;
        frame.len = dlc.min(8);
        return Ok(());
    } else {
        if dlc > 8 && valid >= 8 {
            frame.len8_dlc = dlc;
        }
        usize::from(valid.min(8))
    };
    let data = body.get(data_at..).unwrap_or_default();
    let present = len.min(data.len());
    frame.data[..present].copy_from_slice(&data[..present]);
    frame.len = len as u8;
    Ok(())
}

/// An error frame of `CAN_ERROR` (channel, length) or `CAN_ERROR_EXT` (channel,
/// length, flags, ECC, position, DLC, frame length, ID, ...): counted, not decoded.
fn error_frame(body: &[u8], timestamp_ns: i64, extended_object: bool) -> Result<Frame, String> {
    let needed = if extended_object { 20 } else { 4 };
    if body.len() < needed {
        return Err(too_short("CAN error frame", body.len(), needed));
    }
    let raw_id = if extended_object { u32_at(body, 16) } else { 0 };
    let mut frame = Frame::new(
        timestamp_ns,
        raw_id & 0x1FFF_FFFF,
        raw_id & EXTENDED_ID != 0,
    );
    frame.kind = FrameKind::Error;
    Ok(frame)
}

impl BlfReader<'_, '_> {
    fn damage_at(&mut self, offset: u64, what: impl Into<String>) {
        self.stats.add_damage(BlfDamage {
            offset,
            in_container: None,
            what: what.into(),
        });
    }

    /// Damage at `self.pos` in the inner stream, placed in its container.
    fn damage_in_stream(&mut self, what: impl Into<String>) {
        let at = self.base + self.pos as u64;
        let span = self
            .spans
            .iter()
            .rev()
            .find(|s| s.stream_start <= at)
            .copied();
        let damage = match span {
            Some(s) if s.container => BlfDamage {
                offset: s.file_offset,
                in_container: Some(at - s.stream_start),
                what: what.into(),
            },
            Some(s) => BlfDamage {
                offset: s.file_offset + (at - s.stream_start),
                in_container: None,
                what: what.into(),
            },
            None => BlfDamage {
                offset: 0,
                in_container: None,
                what: what.into(),
            },
        };
        self.stats.add_damage(damage);
    }

    /// The file header; the start time where it gives one. Sets `header_bytes` once read
    /// (0: unreadable, the read ends).
    fn file_header<R: Read>(&mut self, input: &mut Input<R>) -> std::io::Result<Option<String>> {
        let mut header = [0u8; FILE_HEADER_FIELDS];
        let got = input.fill(&mut header)?;
        if got < 4 || &header[..4] != b"LOGG" {
            self.damage_at(0, "not a BLF file: it does not start `LOGG`");
            return Ok(None);
        }
        if got < FILE_HEADER_FIELDS {
            self.damage_at(
                got as u64,
                format!("the file ends inside its {FILE_HEADER_FIELDS}-byte header"),
            );
            return Ok(None);
        }
        let header_bytes = u32_at(&header, 4);
        if !(FILE_HEADER_FIELDS as u32..=MAX_FILE_HEADER_BYTES).contains(&header_bytes) {
            self.damage_at(
                4,
                format!("a file header of {header_bytes} bytes; expected {FILE_HEADER_FIELDS} to {MAX_FILE_HEADER_BYTES}"),
            );
            return Ok(None);
        }
        let rest = u64::from(header_bytes) - FILE_HEADER_FIELDS as u64;
        if std::io::copy(&mut (&mut input.reader).take(rest), &mut std::io::sink())? < rest {
            self.damage_at(
                input.offset,
                format!("the file ends inside its {header_bytes}-byte header"),
            );
            return Ok(None);
        }
        input.offset += rest;
        self.stats.header_bytes = header_bytes;
        self.stats.application = format!(
            "application {} {}.{}.{} (BL {}.{}.{}.{})",
            header[8],
            header[9],
            header[10],
            header[11],
            header[12],
            header[13],
            header[14],
            header[15]
        );
        self.stats.declared_file_bytes = u64_at(&header, 16);
        self.stats.declared_objects = u32_at(&header, 32);
        let start = system_time(&header[40..56]);
        let stop = system_time(&header[56..72]);
        self.stats.stop = stop.map(|(_, iso)| iso);
        Ok(start.map(|(ns, iso)| {
            self.start_ns = ns;
            self.stats.start = Some(iso.clone());
            iso
        }))
    }

    /// The top-level objects: containers (their data into the inner stream) and objects
    /// outside containers.
    fn objects<R: Read>(
        &mut self,
        input: &mut Input<R>,
        progress: &mut dyn FnMut(u64),
    ) -> std::io::Result<()> {
        while let Some(header) = self.top_header(input)? {
            let at = input.offset - BASE_HEADER as u64;
            let object_bytes = u32_at(&header, 8);
            let kind = u32_at(&header, 12);
            let limit = if kind == LOG_CONTAINER {
                MAX_CONTAINER_BYTES + (BASE_HEADER + CONTAINER_HEADER) as u32
            } else {
                MAX_OBJECT_BYTES
            };
            // A container's body holds at least its own header: a shorter one is a bad
            // length here, not the end of the file inside that header.
            let least = if kind == LOG_CONTAINER {
                BASE_HEADER + CONTAINER_HEADER
            } else {
                BASE_HEADER
            };
            if (object_bytes as usize) < least || object_bytes > limit {
                self.damage_at(
                    at,
                    format!("an object of type {kind} claims {object_bytes} bytes; expected {least} to {limit}"),
                );
                break;
            }
            let body = u64::from(object_bytes) - BASE_HEADER as u64;
            if kind == LOG_CONTAINER {
                let complete = self.container(input, at, body)?;
                progress(input.offset);
                if !complete {
                    break;
                }
            } else {
                // An object outside any container: into the stream with its header.
                let span = Span {
                    stream_start: self.base + self.stream.len() as u64,
                    file_offset: at,
                    container: false,
                };
                self.spans.push(span);
                self.stream.extend_from_slice(&header);
                if input.append(body, &mut self.stream)? < body {
                    self.parse_stream(false);
                    self.cut_short = true;
                    self.damage_at(
                        input.offset,
                        format!(
                            "the file ends inside the object at byte {at} ({object_bytes} bytes)"
                        ),
                    );
                    break;
                }
                self.parse_stream(false);
            }
        }
        self.parse_stream(true);
        let declared = self.stats.declared_file_bytes;
        if !self.cut_short
            && declared > u64::from(self.stats.header_bytes)
            && input.offset < declared
        {
            self.damage_at(
                input.offset,
                format!("the file ends here; its header says it has {declared} bytes"),
            );
        }
        Ok(())
    }

    /// The next top-level object header, past up to 3 padding bytes; `None` at the end
    /// of the file (or where it is damaged, recorded).
    fn top_header<R: Read>(
        &mut self,
        input: &mut Input<R>,
    ) -> std::io::Result<Option<[u8; BASE_HEADER]>> {
        let at = input.offset;
        let mut header = [0u8; BASE_HEADER];
        let got = input.fill(&mut header)?;
        if got == 0 {
            return Ok(None);
        }
        let found = (0..=3).find(|&k| header.get(k..k + 4) == Some(&OBJECT_SIGNATURE[..]));
        let Some(skip) = found else {
            // Padding at the end of the file is no damage.
            if got < 4 && header[..got].iter().all(|&b| b == 0) {
                return Ok(None);
            }
            self.damage_at(at, "expected an object (`LOBJ`)");
            return Ok(None);
        };
        let mut got = got;
        if skip > 0 {
            header.copy_within(skip..got, 0);
            got -= skip;
            got += input.fill(&mut header[got..])?;
        }
        if got < BASE_HEADER {
            self.cut_short = true;
            self.damage_at(at + skip as u64, "the file ends inside an object header");
            return Ok(None);
        }
        Ok(Some(header))
    }

    /// A log container of `body` bytes (after the base header) at file offset `at`:
    /// its data onto the inner stream, parsed. Whether the file goes on after it.
    fn container<R: Read>(
        &mut self,
        input: &mut Input<R>,
        at: u64,
        body: u64,
    ) -> std::io::Result<bool> {
        self.compressed.clear();
        let got = input.append(body, &mut self.compressed)?;
        let truncated = got < body;
        if self.compressed.len() < CONTAINER_HEADER {
            self.cut_short = true;
            self.damage_at(
                input.offset,
                format!("the file ends inside the header of the log container at byte {at}"),
            );
            return Ok(false);
        }
        self.stats.containers += 1;
        let method = u16_at(&self.compressed, 0);
        let declared = u32_at(&self.compressed, 8);
        if declared > MAX_CONTAINER_BYTES {
            self.damage_at(
                at,
                format!("a log container of {declared} bytes uncompressed; more than {MAX_CONTAINER_BYTES} are refused"),
            );
            self.lose_stream();
            return Ok(!truncated);
        }
        let stream_start = self.base + self.stream.len() as u64;
        self.spans.push(Span {
            stream_start,
            file_offset: at,
            container: true,
        });
        let before = self.stream.len();
        let mut damaged = None;
        match method {
            0 => {
                let data = &self.compressed[CONTAINER_HEADER..];
                self.stream
                    .extend_from_slice(&data[..data.len().min(declared as usize)]);
            }
            2 => {
                self.stats.compressed_containers += 1;
                damaged = self.inflate(declared as usize);
            }
            _ => {
                self.damage_at(
                    at,
                    format!(
                        "log container compression method {method}; expected 0 (none) or 2 (zlib)"
                    ),
                );
                self.lose_stream();
                return Ok(!truncated);
            }
        }
        let produced = (self.stream.len() - before) as u64;
        if damaged.is_none() && produced != u64::from(declared) && !truncated {
            damaged = Some(format!(
                "the log container holds {produced} bytes; its header says {declared}"
            ));
        }
        self.parse_stream(false);
        if truncated {
            self.cut_short = true;
            self.damage_at(
                input.offset,
                format!(
                    "the file ends inside the log container at byte {at} ({} bytes; {got} here)",
                    body + BASE_HEADER as u64
                ),
            );
            return Ok(false);
        }
        if let Some(what) = damaged {
            self.damage_at(at, format!("log container: {what}"));
            self.lose_stream();
        }
        Ok(true)
    }

    /// Inflates the container data onto the stream (at most `declared` bytes); what is
    /// wrong with it, if anything. What came out before an error is kept.
    fn inflate(&mut self, declared: usize) -> Option<String> {
        self.inflater.reset(true);
        let before = self.stream.len();
        self.stream.reserve_exact(declared);
        let data = &self.compressed[CONTAINER_HEADER..];
        // `decompress_vec` writes into the spare capacity only: at most about `declared`.
        let result =
            self.inflater
                .decompress_vec(data, &mut self.stream, flate2::FlushDecompress::Finish);
        self.stream.truncate(before + declared);
        match result {
            Ok(flate2::Status::StreamEnd) => None,
            Ok(_) => Some(format!(
                "the zlib data ends early ({} of {declared} bytes)",
                self.stream.len() - before
            )),
            Err(e) => Some(format!(
                "the zlib data is damaged after {} bytes: {e}",
                self.stream.len() - before
            )),
        }
    }

    /// The rest of the stream is lost (a damaged container): what is left of an object
    /// is dropped and the next container is searched for the next object.
    fn lose_stream(&mut self) {
        self.base += self.stream.len() as u64;
        self.stream.clear();
        self.pos = 0;
        self.resync = true;
    }

    /// Parses the complete objects of the inner stream; at the end, what is left is
    /// damage (unless it is padding).
    fn parse_stream(&mut self, at_end: bool) {
        loop {
            let available = self.stream.len() - self.pos;
            if self.resync {
                match memchr::memmem::find(&self.stream[self.pos..], OBJECT_SIGNATURE) {
                    Some(k) => self.pos += k,
                    None => {
                        self.pos = self.stream.len().saturating_sub(3);
                        break;
                    }
                }
            } else if self.stream.get(self.pos..self.pos + 4) != Some(OBJECT_SIGNATURE) {
                // Padding: up to 3 bytes before the next object.
                let found = (1..=3).find(|&k| {
                    self.stream.get(self.pos + k..self.pos + k + 4) == Some(OBJECT_SIGNATURE)
                });
                match found {
                    Some(k) => self.pos += k,
                    None if available < 7 => break,
                    None => {
                        self.damage_in_stream("expected an object (`LOBJ`)");
                        self.resync = true;
                        continue;
                    }
                }
            }
            let object = &self.stream[self.pos..];
            if object.len() < BASE_HEADER {
                break;
            }
            let header_bytes = usize::from(u16_at(object, 4));
            let version = u16_at(object, 6);
            let object_bytes = u32_at(object, 8);
            let kind = u32_at(object, 12);
            let needed_header = match version {
                1 => 32,
                2 => 40,
                _ => BASE_HEADER,
            };
            if header_bytes < needed_header
                || object_bytes as usize > MAX_OBJECT_BYTES as usize
                || (object_bytes as usize) < header_bytes
            {
                if !self.resync {
                    self.damage_in_stream(format!(
                        "an object of type {kind} with header version {version} claims {object_bytes} bytes with a {header_bytes}-byte header"
                    ));
                    self.resync = true;
                }
                self.pos += 1;
                continue;
            }
            if object.len() < object_bytes as usize {
                break;
            }
            self.resync = false;
            let object_bytes = object_bytes as usize;
            if version == 1 || version == 2 {
                self.object(kind, header_bytes, object_bytes);
            } else {
                *self.stats.skipped_objects.entry(0).or_default() += 1;
                self.stats.objects += 1;
            }
            self.pos += object_bytes;
        }
        if at_end {
            let rest = &self.stream[self.pos..];
            let padding = rest.len() < 4 && rest.iter().all(|&b| b == 0);
            if !self.resync && !self.cut_short && !padding {
                self.damage_in_stream(format!(
                    "the data ends inside an object ({} bytes of it here)",
                    rest.len()
                ));
            }
        }
        // Drop what was parsed and the spans wholly behind it.
        self.stream.drain(..self.pos);
        self.base += self.pos as u64;
        self.pos = 0;
        let base = self.base;
        let keep_from = self
            .spans
            .iter()
            .rposition(|s| s.stream_start <= base)
            .unwrap_or(0);
        self.spans.drain(..keep_from);
    }

    /// The bus of a channel, the first 16 kept.
    fn bus(&mut self, channel: u16) -> Bus {
        match self.buses.get_mut(usize::from(channel)) {
            Some(slot) => *slot.get_or_insert_with(|| channel_bus(channel)),
            None => channel_bus(channel),
        }
    }

    /// One inner object, complete, at `self.pos`: a frame to the sink, or skipped.
    fn object(&mut self, kind: u32, header_bytes: usize, object_bytes: usize) {
        self.stats.objects += 1;
        if !matches!(
            kind,
            CAN_MESSAGE
                | CAN_MESSAGE2
                | CAN_FD_MESSAGE
                | CAN_FD_MESSAGE_64
                | CAN_ERROR
                | CAN_ERROR_EXT
        ) {
            *self.stats.skipped_objects.entry(kind).or_default() += 1;
            return;
        }
        let (flags, time) = {
            let object = &self.stream[self.pos..self.pos + object_bytes];
            (u32_at(object, 16), u64_at(object, 24))
        };
        let offset_ns = if flags == TIME_TEN_MICS {
            time.checked_mul(10_000)
        } else {
            Some(time)
        };
        let Some(timestamp_ns) = offset_ns
            .and_then(|ns| i64::try_from(ns).ok())
            .and_then(|ns| ns.checked_add(self.start_ns))
            .filter(|&t| t <= MAX_TIMESTAMP_NS)
        else {
            self.damage_in_stream(format!(
                "an object of type {kind} at a time beyond 2^32 s ({time} in units of {})",
                if flags == TIME_TEN_MICS {
                    "10 µs"
                } else {
                    "1 ns"
                }
            ));
            return;
        };
        let body = &self.stream[self.pos + header_bytes..self.pos + object_bytes];
        let frame = match kind {
            CAN_MESSAGE | CAN_MESSAGE2 => classic_message(body, timestamp_ns),
            CAN_FD_MESSAGE => fd_message(body, timestamp_ns),
            CAN_FD_MESSAGE_64 => fd64_message(body, timestamp_ns, object_bytes, header_bytes),
            CAN_ERROR_EXT => error_frame(body, timestamp_ns, true),
            _ => error_frame(body, timestamp_ns, false),
        };
        // Every body has its channel first: a byte in FD 64, else two.
        let channel = if kind == CAN_FD_MESSAGE_64 {
            body.first().map_or(0, |&b| u16::from(b))
        } else {
            body.get(..2).map_or(0, |b| u16_at(b, 0))
        };
        match frame {
            Ok(mut frame) => {
                frame.bus = self.bus(channel);
                self.sink.frame(&frame);
                if !self.reserved && self.sink.stats.frames >= RESERVE_AFTER_FRAMES {
                    self.reserved = true;
                    if let Some(total) = self.size_bytes {
                        let read = self.spans.last().map_or(1, |s| s.file_offset.max(1));
                        self.sink.reserve_for(total as f64 / read as f64);
                    }
                }
            }
            Err(what) => self.damage_in_stream(what),
        }
    }
}

pub mod writer;

#[cfg(test)]
mod tests;
