//! PEAK trace files (`.trc`, PCAN-View and PCAN-Explorer), file versions 1.0 to 2.1, as
//! PEAK's "PCAN-Trace File Format" describes them: `;` comment and header lines
//! (`;$FILEVERSION=2.1`, `;$STARTTIME=46005.3851`, `;$COLUMNS=N,O,T,B,I,d,R,L,D`), then
//! one message a line. The columns by version:
//!
//! | version | a data frame |
//! |---|---|
//! | 1.0 | `1)  1059  0300  8  00 11 22 33 44 55 66 77` |
//! | 1.1 | `1)  1059.9  Rx  0300  8  00 ...` |
//! | 1.2 | `1)  1059.900 1  Rx  0300  8  00 ...` (bus) |
//! | 1.3 | `1)  1059.900 1  Rx  0300 -  8  00 ...` (bus, reserved) |
//! | 2.0, 2.1 | as `;$COLUMNS` orders them (2.0 default `N,O,T,I,d,l,D`, 2.1 `N,O,T,B,I,d,R,L,D`): `1  1059.900 DT 1  0300 Rx -  8  00 ...` |
//!
//! Times are offsets in milliseconds from `$STARTTIME` (days since 1899-12-30, as a
//! spreadsheet counts them), so a file with it gives epoch times; version 1.0 has none and
//! gives times since the start. An ID of more than 4 hex digits is extended. Types in 2.x:
//! `DT` data, `FD` `FB` `FE` `BI` CAN FD (BRS for FB and FE, ESI for FE and BI), `RR`
//! remote, `ER` error frames; status and events (`ST`, `EC`, `EV`, 1.x `Warng`) are
//! comments. [`TrcParser`] holds the header state; it does no I/O. Well-formed data
//! frames take a fast path (`fast`) laid out once per header; every other line, and any
//! the fast path does not take, goes through the general parser here.

use crate::candump::Record;
use crate::frame::{
    hex_value, parse_decimal_u64, parse_hex_u32, Frame, FrameKind, MAX_TIMESTAMP_NS,
};
use crate::sink::FrameSink;
use crate::text::LineParser;
use fast::{is_message_number, Layout};

mod fast;

/// The file versions PEAK defines.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum Version {
    /// No `$FILEVERSION` line: 1.0.
    #[default]
    V1_0,
    V1_1,
    V1_2,
    V1_3,
    V2_0,
    V2_1,
}

/// A column of a 2.x file, by its `$COLUMNS` letter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Column {
    /// `N`: message number.
    Number,
    /// `O`: time offset, ms.
    Offset,
    /// `T`: message type.
    Type,
    /// `B`: bus.
    Bus,
    /// `I`: ID, hex.
    Id,
    /// `d`: direction, `Rx` or `Tx`.
    Direction,
    /// `R`: reserved (`-`).
    Reserved,
    /// `l`: data length, bytes.
    Length,
    /// `L`: data length code.
    Dlc,
    /// `D`: data bytes, hex: the rest of the line.
    Data,
    /// A letter this reader does not use.
    Other,
}

/// Columns a `$COLUMNS` line may name, at most.
const MAX_COLUMNS: usize = 16;

/// Fields a line may have, at most: 64 data bytes and the columns before them.
const MAX_FIELDS: usize = 64 + MAX_COLUMNS;

/// The Unix epoch in the days `$STARTTIME` counts (from 1899-12-30).
const EPOCH_DAY: u64 = 25_569;

/// The columns of version 2.0 without `$COLUMNS`.
const V2_0_COLUMNS: [Column; 7] = [
    Column::Number,
    Column::Offset,
    Column::Type,
    Column::Id,
    Column::Direction,
    Column::Length,
    Column::Data,
];

/// The columns of version 2.1 without `$COLUMNS`.
const V2_1_COLUMNS: [Column; 9] = [
    Column::Number,
    Column::Offset,
    Column::Type,
    Column::Bus,
    Column::Id,
    Column::Direction,
    Column::Reserved,
    Column::Dlc,
    Column::Data,
];

/// A PEAK TRC parser: one line at a time, keeping the header's version, start time and
/// columns.
#[derive(Debug, Clone, PartialEq)]
pub struct TrcParser {
    version: Version,
    /// `$STARTTIME` as epoch ns (to the microsecond), 0 when the file has none.
    start_ns: i64,
    /// The 2.x columns; empty until `$COLUMNS`, then the version's default applies.
    columns: Vec<Column>,
    /// The version as written, for the note at the end.
    version_text: Option<String>,
    /// Where the fast path finds a data frame's fields, from the version and columns.
    layout: Option<Layout>,
}

impl Default for TrcParser {
    fn default() -> TrcParser {
        TrcParser {
            version: Version::default(),
            start_ns: 0,
            columns: Vec::new(),
            version_text: None,
            layout: Layout::new(Version::default(), &[]),
        }
    }
}

fn fields(line: &[u8]) -> Vec<&[u8]> {
    line.split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
        .take(MAX_FIELDS + 1)
        .collect()
}

/// CAN FD data length by DLC.
const FD_LENGTHS: [u8; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64];

impl TrcParser {
    /// Parses one line; header lines update the parser and count as comments.
    pub fn parse_line(&mut self, line: &[u8]) -> Record {
        let line = line.trim_ascii();
        if line.is_empty() {
            return Record::Comment;
        }
        if let Some(comment) = line.strip_prefix(b";") {
            let record = self.header(comment.trim_ascii());
            self.layout = Layout::new(self.version, &self.columns);
            return record;
        }
        match self.fast_data_frame(line) {
            Some(frame) => Record::Frame(frame),
            None => self.general(line),
        }
    }

    /// For the fuzz target: a message line the fast path takes, as the fast path and as
    /// the general parser read it (they must agree); `None` for any other line.
    #[doc(hidden)]
    pub fn fast_and_general(&self, line: &[u8]) -> Option<(Record, Record)> {
        let line = line.trim_ascii();
        if line.is_empty() || line.starts_with(b";") {
            return None;
        }
        let fast = self.fast_data_frame(line)?;
        Some((Record::Frame(fast), self.general(line)))
    }

    /// Any message line (trimmed, not a comment), field by field.
    fn general(&self, line: &[u8]) -> Record {
        let words = fields(line);
        if words.len() > MAX_FIELDS {
            return Record::Malformed("more fields than a TRC message line has");
        }
        match self.version {
            Version::V2_0 | Version::V2_1 => self.line_v2(&words),
            _ => self.line_v1(&words),
        }
    }

    fn header(&mut self, comment: &[u8]) -> Record {
        let Some(setting) = comment.strip_prefix(b"$") else {
            return Record::Comment;
        };
        let (key, value) = match memchr::memchr(b'=', setting) {
            Some(at) => (setting[..at].trim_ascii(), setting[at + 1..].trim_ascii()),
            None => return Record::Comment,
        };
        if key.eq_ignore_ascii_case(b"FILEVERSION") {
            self.version = match value {
                b"1.0" => Version::V1_0,
                b"1.1" => Version::V1_1,
                b"1.2" => Version::V1_2,
                b"1.3" => Version::V1_3,
                b"2.0" => Version::V2_0,
                b"2.1" => Version::V2_1,
                _ => {
                    return Record::Malformed(
                        "unknown TRC file version: expected 1.0, 1.1, 1.2, 1.3, 2.0 or 2.1",
                    )
                }
            };
            self.version_text = Some(String::from_utf8_lossy(value).into_owned());
        } else if key.eq_ignore_ascii_case(b"STARTTIME") {
            match start_time_ns(value) {
                Some(ns) => self.start_ns = ns,
                None => {
                    return Record::Malformed(
                        "`$STARTTIME` is not days since 1899-12-30 between 1970 and 2106",
                    )
                }
            }
        } else if key.eq_ignore_ascii_case(b"COLUMNS") {
            let columns: Vec<Column> = value
                .split(|&b| b == b',')
                .map(|c| match c.trim_ascii() {
                    b"N" => Column::Number,
                    b"O" => Column::Offset,
                    b"T" => Column::Type,
                    b"B" => Column::Bus,
                    b"I" => Column::Id,
                    b"d" => Column::Direction,
                    b"R" => Column::Reserved,
                    b"l" => Column::Length,
                    b"L" => Column::Dlc,
                    b"D" => Column::Data,
                    _ => Column::Other,
                })
                .collect();
            let has = |c| columns.contains(&c);
            if columns.len() > MAX_COLUMNS
                || !has(Column::Offset)
                || !has(Column::Type)
                || !has(Column::Id)
                || !(has(Column::Length) || has(Column::Dlc))
                || columns.iter().position(|&c| c == Column::Data) != Some(columns.len() - 1)
            {
                return Record::Malformed(
                    "`$COLUMNS` needs O, T, I, l or L, and D last (at most 16 columns)",
                );
            }
            self.columns = columns;
        }
        Record::Comment
    }

    /// The time of a message: `$STARTTIME` plus the offset, ms.
    fn time(&self, offset: &[u8]) -> Result<i64, &'static str> {
        let offset = offset_ns(offset)
            .ok_or("the time offset is not milliseconds (up to 6 fraction digits)")?;
        self.start_ns
            .checked_add(offset)
            .filter(|&t| t <= MAX_TIMESTAMP_NS)
            .ok_or("the time is beyond 4294967295 s (2^32 s)")
    }

    /// Versions 1.0 to 1.3: `N)` first, then fixed columns.
    fn line_v1(&self, words: &[&[u8]]) -> Record {
        if !words.first().is_some_and(|n| is_message_number(n)) {
            return Record::Malformed("expected a message number `N)` first");
        }
        // Where the direction, the ID and the DLC are, by version.
        let (direction, id, dlc) = match self.version {
            Version::V1_0 => (None, 2, 3),
            Version::V1_1 => (Some(2), 3, 4),
            Version::V1_2 => (Some(3), 4, 5),
            _ => (Some(3), 4, 6),
        };
        let Some(&offset) = words.get(1) else {
            return Record::Malformed("expected a time offset after the message number");
        };
        let timestamp_ns = match self.time(offset) {
            Ok(t) => t,
            Err(reason) => return Record::Malformed(reason),
        };
        match direction.and_then(|d| words.get(d).copied()) {
            None if direction.is_some() => return Record::Malformed("expected `Rx` or `Tx`"),
            Some(b"Rx" | b"Tx") | None => {}
            Some(b"Error") => return error_frame(timestamp_ns),
            // Bus status (`Warng`, `Busoff`...) and events: not frames.
            Some(_) => return Record::Comment,
        }
        let Some(&id_text) = words.get(id) else {
            return Record::Malformed("expected an ID");
        };
        if id_text == b"FFFFFFFF" {
            return Record::Comment; // version 1.0's bus status lines
        }
        let Some(mut frame) = frame_for_id(id_text, timestamp_ns) else {
            return Record::Malformed("the ID is not a standard (up to 4 hex digits, <= 7FF) or extended (<= 1FFFFFFF) ID");
        };
        let Some(dlc) = words.get(dlc).and_then(|d| parse_dlc(d)) else {
            return Record::Malformed("the DLC is not 0-15");
        };
        let rest =
            &words[(id + if self.version == Version::V1_3 { 3 } else { 2 }).min(words.len())..];
        if rest == [b"RTR"] {
            frame.kind = FrameKind::Remote;
            frame.len = dlc.min(8);
            return Record::Frame(frame);
        }
        if self.version == Version::V1_3 && words.get(5) != Some(&&b"-"[..]) {
            return Record::Malformed("expected the reserved column `-` before the DLC");
        }
        let len = classic_length(dlc, &mut frame);
        data(frame, rest, len)
    }

    /// Versions 2.0 and 2.1: the columns `$COLUMNS` names.
    fn line_v2(&self, words: &[&[u8]]) -> Record {
        let columns: &[Column] = match (self.columns.is_empty(), self.version) {
            (false, _) => &self.columns,
            (true, Version::V2_0) => &V2_0_COLUMNS,
            (true, _) => &V2_1_COLUMNS,
        };
        let at = |column: Column| -> Option<&[u8]> {
            let index = columns.iter().position(|&c| c == column)?;
            words.get(index).copied()
        };
        let Some(offset) = at(Column::Offset) else {
            return Record::Malformed("expected a time offset");
        };
        let timestamp_ns = match self.time(offset) {
            Ok(t) => t,
            Err(reason) => return Record::Malformed(reason),
        };
        let (fd, flags, kind) = match at(Column::Type) {
            Some(b"ER") => return error_frame(timestamp_ns),
            Some(text) => match message_type(text) {
                Some(frame_type) => frame_type,
                None => return Record::Comment, // ST, EC, EV, ...: status and events
            },
            None => return Record::Malformed("expected a message type"),
        };
        let Some(mut frame) = at(Column::Id).and_then(|id| frame_for_id(id, timestamp_ns)) else {
            return Record::Malformed("the ID is not a standard (up to 4 hex digits, <= 7FF) or extended (<= 1FFFFFFF) ID");
        };
        let len = if let Some(length) = at(Column::Length) {
            match byte_length(length, fd) {
                Some(len) => len,
                None => {
                    return Record::Malformed(
                        "the data length is not one a frame of this type can have",
                    )
                }
            }
        } else {
            match at(Column::Dlc).and_then(|dlc| dlc_length(dlc, fd, &mut frame)) {
                Some(len) => len,
                None => return Record::Malformed("the DLC is not 0-15"),
            }
        };
        frame.fd = fd;
        frame.fd_flags = flags;
        frame.kind = kind;
        if kind == FrameKind::Remote {
            frame.len = len.min(8) as u8;
            return Record::Frame(frame);
        }
        let data_at = columns.len() - 1;
        data(frame, words.get(data_at..).unwrap_or(&[]), len)
    }
}

/// A 2.x message type that is a frame with data or a remote request: (CAN FD, its
/// flags, the kind); `None` for error frames, status and events.
fn message_type(text: &[u8]) -> Option<(bool, u8, FrameKind)> {
    Some(match text {
        b"DT" => (false, 0, FrameKind::Data),
        b"FD" => (true, 0, FrameKind::Data),
        b"FB" => (true, 1, FrameKind::Data),
        b"FE" => (true, 3, FrameKind::Data),
        b"BI" => (true, 2, FrameKind::Data),
        b"RR" => (false, 0, FrameKind::Remote),
        _ => return None,
    })
}

/// A DLC, 0-15.
fn parse_dlc(text: &[u8]) -> Option<u8> {
    parse_decimal_u64(text)
        .filter(|&dlc| dlc <= 15)
        .map(|dlc| dlc as u8)
}

/// The data bytes a DLC stands for; a classic frame keeps a DLC over 8 in `len8_dlc`.
fn dlc_length(text: &[u8], fd: bool, frame: &mut Frame) -> Option<usize> {
    let dlc = parse_dlc(text)?;
    Some(if fd {
        usize::from(FD_LENGTHS[usize::from(dlc)])
    } else {
        classic_length(dlc, frame)
    })
}

/// The data bytes of a classic frame's DLC (0-15): at most 8, a DLC over 8 kept in
/// `len8_dlc`.
fn classic_length(dlc: u8, frame: &mut Frame) -> usize {
    if dlc > 8 {
        frame.len8_dlc = dlc;
    }
    usize::from(dlc.min(8))
}

/// A data length in bytes (2.x `l`), if a frame of this type can have it.
fn byte_length(text: &[u8], fd: bool) -> Option<usize> {
    let n = parse_decimal_u64(text)?;
    let possible = if fd {
        n <= 64 && FD_LENGTHS.contains(&(n as u8))
    } else {
        n <= 8
    };
    possible.then_some(n as usize)
}

/// A data byte: one or two hex digits.
#[inline]
fn data_byte(word: &[u8]) -> Option<u8> {
    match word {
        [digit] => hex_value(*digit),
        [high, low] => Some(hex_value(*high)? << 4 | hex_value(*low)?),
        _ => None,
    }
}

fn error_frame(timestamp_ns: i64) -> Record {
    let mut frame = Frame::new(timestamp_ns, 0, false);
    frame.kind = FrameKind::Error;
    Record::Frame(frame)
}

/// A frame for a hex ID: more than 4 digits is an extended ID.
fn frame_for_id(text: &[u8], timestamp_ns: i64) -> Option<Frame> {
    let id = parse_hex_u32(text)?;
    let extended = text.len() > 4;
    let limit = if extended { 0x1FFF_FFFF } else { 0x7FF };
    (id <= limit).then(|| Frame::new(timestamp_ns, id, extended))
}

/// The data bytes: exactly `len` of one or two hex digits.
fn data(mut frame: Frame, words: &[&[u8]], len: usize) -> Record {
    if words.len() != len {
        return Record::Malformed(if words.len() < len {
            "fewer data bytes than the length says"
        } else {
            "more data bytes than the length says"
        });
    }
    for (slot, word) in frame.data.iter_mut().zip(words) {
        let Some(byte) = data_byte(word) else {
            return Record::Malformed("a data byte is not one or two hex digits");
        };
        *slot = byte;
    }
    frame.len = len as u8;
    Record::Frame(frame)
}

/// `ms.fraction` (up to 6 fraction digits, so nanoseconds) as ns; at most 2^32 s.
/// One pass over the digits: this runs for every message.
fn offset_ns(text: &[u8]) -> Option<i64> {
    /// Whole milliseconds past 2^32 s.
    const MAX_MS: u64 = 4_294_967_296_000;
    let (mut ms, mut at) = (0u64, 0);
    while let Some(&byte) = text.get(at) {
        let digit = byte.wrapping_sub(b'0');
        if digit > 9 {
            break;
        }
        // Saturating: more than 19 digits are refused below, leading zeros or not.
        ms = (ms * 10 + u64::from(digit)).min(MAX_MS + 1);
        at += 1;
    }
    if at == 0 || at > 19 || ms > MAX_MS {
        return None;
    }
    let mut ns = 0u64;
    if at < text.len() {
        let fraction = text[at..].strip_prefix(b".")?;
        if fraction.len() > 6 {
            return None;
        }
        for &byte in fraction {
            let digit = byte.wrapping_sub(b'0');
            if digit > 9 {
                return None;
            }
            ns = ns * 10 + u64::from(digit);
        }
        ns *= [1, 100_000, 10_000, 1000, 100, 10, 1][fraction.len()];
    }
    Some(ms as i64 * 1_000_000 + ns as i64)
}

/// `$STARTTIME` (days since 1899-12-30, a fraction) as epoch ns, to the microsecond:
/// written as a double, it carries no more.
fn start_time_ns(text: &[u8]) -> Option<i64> {
    let (whole, fraction) = match memchr::memchr(b'.', text) {
        Some(dot) => (&text[..dot], &text[dot + 1..]),
        None => (text, &b""[..]),
    };
    if !fraction.iter().all(u8::is_ascii_digit) {
        return None;
    }
    let days = parse_decimal_u64(whole)?.checked_sub(EPOCH_DAY)?;
    // 18 digits are well below a nanosecond of a day and fit a u64.
    let digits = &fraction[..fraction.len().min(18)];
    let fraction_ns = if digits.is_empty() {
        0
    } else {
        let value = u128::from(parse_decimal_u64(digits)?);
        let scale = 10u128.pow(digits.len() as u32);
        (value * 86_400_000_000_000 + scale / 2) / scale
    };
    let ns = u128::from(days) * 86_400_000_000_000 + fraction_ns;
    let us = (ns + 500) / 1000;
    let ns = i64::try_from(us * 1000).ok()?;
    (ns <= MAX_TIMESTAMP_NS).then_some(ns)
}

impl LineParser for TrcParser {
    #[inline]
    fn parse(&mut self, text: &[u8], _sink: &mut FrameSink<'_>) -> Option<Record> {
        Some(self.parse_line(text))
    }

    /// Only the header carries state: chunks read apart.
    fn fork(&self) -> Option<Self> {
        Some(self.clone())
    }

    fn join(&mut self, start: &Self, end: Self) -> bool {
        let same = *self == *start;
        if same {
            *self = end;
        }
        same
    }

    fn finish(self, sink: &mut FrameSink<'_>) {
        let version = self
            .version_text
            .as_deref()
            .unwrap_or("1.0 (no `$FILEVERSION`)");
        sink.stats
            .notes
            .push(format!("PEAK TRC file version {version}"));
    }
}

#[cfg(test)]
mod tests;
