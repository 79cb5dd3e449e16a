//! can-utils candump text: the log file format (`candump -l` / `-L`:
//! `(1436509053.850870) can0 123#DEADBEEF`) and the default stdout format
//! (`  can0  123   [4]  DE AD BE EF`, optionally behind a `-ta`/`-td`/`-tz`/`-tA`
//! timestamp). Parsers take one line of bytes and do no I/O.

use crate::frame::{
    days_from_civil, decode_hex_pairs, hex_value, parse_decimal_u64, parse_hex_u32,
    parse_seconds_ns, Bus, Frame, FrameKind, SecondsError, ERROR_FLAG, MAX_TIMESTAMP_S,
};

/// Why a line with an over-long interface name is not read.
const BUS_TOO_LONG: &str = "interface name over 15 bytes (Linux's IFNAMSIZ limit)";
use crate::sink::FrameSink;
use crate::text::LineParser;

/// What one line of a text log holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Record {
    /// A CAN frame.
    Frame(Frame),
    /// A blank or comment line.
    Comment,
    /// candump's `DROPCOUNT: dropped N CAN frames ...`: frames the kernel dropped.
    DropCount(u64),
    /// The line could not be read; says what was expected.
    Malformed(&'static str),
}

/// Splits off the next run of non-space bytes, skipping any run of spaces or tabs first.
pub(crate) fn next_token<'a>(text: &mut &'a [u8]) -> Option<&'a [u8]> {
    let start = text.iter().position(|b| !b.is_ascii_whitespace())?;
    let rest = &text[start..];
    let end = rest
        .iter()
        .position(u8::is_ascii_whitespace)
        .unwrap_or(rest.len());
    *text = &rest[end..];
    Some(&rest[..end])
}

fn comment_or_dropcount(line: &[u8]) -> Option<Record> {
    let trimmed = line.trim_ascii();
    if trimmed.is_empty() || trimmed.starts_with(b"#") || trimmed.starts_with(b"//") {
        return Some(Record::Comment);
    }
    if let Some(rest) = trimmed.strip_prefix(b"DROPCOUNT") {
        // "DROPCOUNT: dropped 3 CAN frames on 'can0' socket (total drops 10)"
        let mut rest = rest;
        while let Some(token) = next_token(&mut rest) {
            if token == b"dropped" {
                return Some(match next_token(&mut rest).and_then(parse_decimal_u64) {
                    Some(n) => Record::DropCount(n),
                    None => Record::Malformed("DROPCOUNT line without a count"),
                });
            }
        }
        return Some(Record::Malformed("DROPCOUNT line without `dropped N`"));
    }
    None
}

/// Parses one line of a `candump -l` log.
pub fn parse_log_line(line: &[u8]) -> Record {
    if let Some(record) = comment_or_dropcount(line) {
        return record;
    }
    let mut rest = line;
    let Some(stamp) = next_token(&mut rest) else {
        return Record::Comment;
    };
    let Some(stamp) = stamp.strip_prefix(b"(").and_then(|s| s.strip_suffix(b")")) else {
        return Record::Malformed(
            "expected a `(seconds.fraction)` timestamp at the start of the line",
        );
    };
    let timestamp_ns = match parse_seconds_ns(stamp) {
        Ok(t) => t,
        Err(error) => return Record::Malformed(error.reason()),
    };
    let Some(iface) = next_token(&mut rest) else {
        return Record::Malformed("expected an interface name after the timestamp");
    };
    let Some(bus) = Bus::new(iface) else {
        return Record::Malformed(BUS_TOO_LONG);
    };
    let Some(frame_text) = next_token(&mut rest) else {
        return Record::Malformed("expected a frame `ID#DATA` after the interface");
    };
    // An optional direction flag (T/R) may follow; anything else is junk.
    if let Some(extra) = next_token(&mut rest) {
        if !(extra == b"T" || extra == b"R") || next_token(&mut rest).is_some() {
            return Record::Malformed("unexpected text after the frame");
        }
    }
    match parse_frame(frame_text, timestamp_ns) {
        Ok(mut frame) => {
            frame.bus = bus;
            Record::Frame(frame)
        }
        Err(reason) => Record::Malformed(reason),
    }
}

/// Parses candump's compact frame text: `123#DEADBEEF`, `12345678#R`, `123#R5`,
/// `123#1122334455667788_E`, `123##1AABB` (CAN FD with flags digit).
fn parse_frame(text: &[u8], timestamp_ns: i64) -> Result<Frame, &'static str> {
    let hash = memchr::memchr(b'#', text).ok_or("expected `ID#DATA`")?;
    let id_digits = &text[..hash];
    let raw_id = parse_hex_u32(id_digits).ok_or("the CAN ID is not hexadecimal")?;
    let mut frame = match id_digits.len() {
        3 => {
            if raw_id > 0x7FF {
                return Err("a 3-digit (standard) ID above 7FF");
            }
            Frame::new(timestamp_ns, raw_id, false)
        }
        8 => {
            let mut frame = Frame::new(timestamp_ns, raw_id & 0x1FFF_FFFF, true);
            if raw_id & ERROR_FLAG != 0 {
                frame.kind = FrameKind::Error;
                frame.extended = false;
            }
            frame
        }
        _ => return Err("the CAN ID must have 3 (standard) or 8 (extended) hex digits"),
    };
    let mut body = &text[hash + 1..];
    let max_len = if let Some(fd_body) = body.strip_prefix(b"#") {
        let (&flags, data) = fd_body
            .split_first()
            .ok_or("CAN FD frame without a flags digit")?;
        frame.fd = true;
        frame.fd_flags = hex_value(flags).ok_or("CAN FD flags digit is not hexadecimal")?;
        body = data;
        64
    } else {
        8
    };
    if !frame.fd {
        if let Some(rtr) = body.strip_prefix(b"R").or_else(|| body.strip_prefix(b"r")) {
            frame.kind = FrameKind::Remote;
            match rtr {
                [] => {}
                [digit] if digit.is_ascii_digit() && *digit <= b'8' => frame.len = digit - b'0',
                _ => return Err("remote frame length must be one digit 0-8"),
            }
            return Ok(frame);
        }
    }
    // Fast path, the common case: only hex digit pairs.
    if body.len() % 2 == 0 && !body.contains(&b'.') && !body.contains(&b'_') {
        let len = body.len() / 2;
        if len > max_len {
            return Err(if frame.fd {
                "more than 64 data bytes in a CAN FD frame"
            } else {
                "more than 8 data bytes in a classic CAN frame"
            });
        }
        if !decode_hex_pairs(body, &mut frame.data[..len]) {
            return Err("data is not hexadecimal");
        }
        frame.len = len as u8;
        return Ok(frame);
    }
    let mut len = 0usize;
    let mut i = 0;
    while i < body.len() {
        match body[i] {
            b'.' => i += 1,
            b'_' => {
                // Classic CAN DLC 9..15 after 8 data bytes.
                let dlc = body.get(i + 1).copied().and_then(hex_value);
                match (dlc, body.len() == i + 2, len == 8 && !frame.fd) {
                    (Some(dlc @ 9..=15), true, true) => {
                        frame.len8_dlc = dlc;
                        break;
                    }
                    _ => return Err("`_DLC` must be one hex digit 9-F after 8 data bytes"),
                }
            }
            high => {
                let low = *body
                    .get(i + 1)
                    .ok_or("odd number of hex digits in the data")?;
                let (Some(h), Some(l)) = (hex_value(high), hex_value(low)) else {
                    return Err("data is not hexadecimal");
                };
                if len == max_len {
                    return Err(if frame.fd {
                        "more than 64 data bytes in a CAN FD frame"
                    } else {
                        "more than 8 data bytes in a classic CAN frame"
                    });
                }
                frame.data[len] = h << 4 | l;
                len += 1;
                i += 2;
            }
        }
    }
    frame.len = len as u8;
    Ok(frame)
}

/// How a stdout-format timestamp is to be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StampKind {
    /// `-ta` epoch seconds, or `-tz` seconds since start: both absolute on their clock.
    Absolute,
    /// `-tA`: a date and time of day (read as UTC).
    DateTime,
    /// No timestamp in the line.
    None,
}

/// One line of candump's default stdout format, with the raw timestamp it carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StdoutRecord {
    /// A frame, its timestamp as written (`-td` deltas are summed by the reader).
    Frame {
        /// The frame, with the timestamp as written (ns; 0 when the line has none).
        frame: Frame,
        /// What kind of timestamp the line had.
        stamp: StampKind,
    },
    /// Anything else: a comment, a drop count, a malformed line.
    Other(Record),
}

/// Parses a line like ` (1436509053.850870)  can0  123   [4]  DE AD BE EF`,
/// `  can0  1F334455  [2]  remote request` or
/// ` (2015-07-10 08:30:53.850870)  can0  123  [12]  00 11 ..` (CAN FD: two-digit length).
pub fn parse_stdout_line(line: &[u8]) -> StdoutRecord {
    if let Some(record) = comment_or_dropcount(line) {
        return StdoutRecord::Other(record);
    }
    let trimmed = line.trim_ascii_start();
    let (stamp, timestamp_ns, mut rest) = if trimmed.starts_with(b"(") {
        let Some(close) = memchr::memchr(b')', trimmed) else {
            return StdoutRecord::Other(Record::Malformed("unclosed `(` timestamp"));
        };
        let inside = &trimmed[1..close];
        let parsed = if inside.contains(&b'-') && inside.contains(&b':') {
            parse_date_time_ns(inside)
                .map(|t| (StampKind::DateTime, t))
                .ok_or("unreadable date and time in `( )`: expected `YYYY-MM-DD hh:mm:ss.ffffff`")
        } else {
            parse_seconds_ns(inside)
                .map(|t| (StampKind::Absolute, t))
                .map_err(SecondsError::reason)
        };
        let (kind, t) = match parsed {
            Ok(stamp) => stamp,
            Err(reason) => return StdoutRecord::Other(Record::Malformed(reason)),
        };
        (kind, t, &trimmed[close + 1..])
    } else {
        (StampKind::None, 0, trimmed)
    };
    let Some(iface) = next_token(&mut rest) else {
        return StdoutRecord::Other(Record::Malformed("expected an interface name"));
    };
    let Some(bus) = Bus::new(iface) else {
        return StdoutRecord::Other(Record::Malformed(BUS_TOO_LONG));
    };
    // Tokens up to the `[len]` token: the ID is the one right before it (with -x, flags
    // such as `RX - -` stand between the interface and the ID).
    let mut previous: Option<&[u8]> = None;
    let len_token = loop {
        let Some(token) = next_token(&mut rest) else {
            return StdoutRecord::Other(Record::Malformed("expected `ID [len] data`"));
        };
        if token.starts_with(b"[") && token.ends_with(b"]") {
            break token;
        }
        previous = Some(token);
    };
    let Some(id_digits) = previous else {
        return StdoutRecord::Other(Record::Malformed("no CAN ID before `[len]`"));
    };
    let Some(raw_id) = parse_hex_u32(id_digits) else {
        return StdoutRecord::Other(Record::Malformed("the CAN ID is not hexadecimal"));
    };
    let inner = &len_token[1..len_token.len() - 1];
    let Some(len) = parse_decimal_u64(inner).filter(|&n| n <= 64) else {
        return StdoutRecord::Other(Record::Malformed("`[len]` is not a length 0-64"));
    };
    let extended = id_digits.len() > 3;
    let mut frame = Frame::new(timestamp_ns, raw_id & 0x1FFF_FFFF, extended);
    frame.bus = bus;
    if extended && raw_id & ERROR_FLAG != 0 {
        frame.kind = FrameKind::Error;
        frame.extended = false;
    }
    // FD frames print their length with two digits (`[08]`, `[64]`).
    frame.fd = inner.len() == 2 || len > 8;
    let mut data = rest;
    let mut count = 0usize;
    while let Some(token) = next_token(&mut data) {
        if token == b"remote" {
            frame.kind = FrameKind::Remote;
            frame.len = len as u8;
            return StdoutRecord::Frame { frame, stamp };
        }
        if token.starts_with(b"'") || token == b"ERRORFRAME" {
            break; // -a ASCII column or error-frame annotation
        }
        let [high, low] = token else {
            return StdoutRecord::Other(Record::Malformed("data bytes must be two hex digits"));
        };
        let (Some(h), Some(l)) = (hex_value(*high), hex_value(*low)) else {
            return StdoutRecord::Other(Record::Malformed("data is not hexadecimal"));
        };
        if count == 64 {
            return StdoutRecord::Other(Record::Malformed("more than 64 data bytes"));
        }
        frame.data[count] = h << 4 | l;
        count += 1;
    }
    if count as u64 != len && frame.kind != FrameKind::Error {
        return StdoutRecord::Other(Record::Malformed(
            "the number of data bytes differs from `[len]`",
        ));
    }
    frame.len = count as u8;
    StdoutRecord::Frame { frame, stamp }
}

/// `2015-07-10 08:30:53.850870` (UTC) to epoch nanoseconds.
fn parse_date_time_ns(text: &[u8]) -> Option<i64> {
    let mut rest = text;
    let date = next_token(&mut rest)?;
    let time = next_token(&mut rest)?;
    let mut parts = date.split(|&b| b == b'-');
    let year = parse_decimal_u64(parts.next()?)?;
    let month = parse_decimal_u64(parts.next()?)?;
    let day = parse_decimal_u64(parts.next()?)?;
    if parts.next().is_some()
        || !(1..=12).contains(&month)
        || !(1..=31).contains(&day)
        || year > 9999
    {
        return None;
    }
    let mut clock = time.split(|&b| b == b':');
    let hours = parse_decimal_u64(clock.next()?)?;
    let minutes = parse_decimal_u64(clock.next()?)?;
    let seconds_ns = parse_seconds_ns(clock.next()?).ok()?;
    if clock.next().is_some() || hours > 23 || minutes > 59 {
        return None;
    }
    // year <= 9999, so these products are far inside i64.
    let days = days_from_civil(year as i64, month as u32, day as u32);
    let whole_s = days * 86_400 + hours as i64 * 3600 + minutes as i64 * 60;
    // The same bounds as `seconds.fraction` stamps: 1970 to 2106.
    let whole_s = u64::try_from(whole_s)
        .ok()
        .filter(|&s| s <= MAX_TIMESTAMP_S)?;
    (whole_s as i64 * 1_000_000_000).checked_add(seconds_ns)
}

/// `candump -l` logs, line by line.
#[derive(Clone)]
pub(crate) struct LogLines;

impl LineParser for LogLines {
    #[inline]
    fn parse(&mut self, text: &[u8], _sink: &mut FrameSink<'_>) -> Option<Record> {
        Some(parse_log_line(text))
    }

    /// Every line stands alone: any chunk reads the same from anywhere.
    fn fork(&self) -> Option<Self> {
        Some(LogLines)
    }

    fn join(&mut self, _start: &Self, _end: Self) -> bool {
        true
    }
}

/// candump's stdout format, line by line, with its timestamps told apart.
#[derive(Clone, Default, PartialEq)]
pub(crate) struct StdoutLines {
    clock: StdoutClock,
}

impl LineParser for StdoutLines {
    fn parse(&mut self, text: &[u8], sink: &mut FrameSink<'_>) -> Option<Record> {
        match parse_stdout_line(text) {
            StdoutRecord::Frame { frame, stamp } => {
                for frame in self.clock.push(frame, stamp) {
                    sink.frame(&frame);
                }
                None
            }
            StdoutRecord::Other(record) => Some(record),
        }
    }

    /// Chunks read apart once the timestamps are known to be absolute (or before any,
    /// when a chunk that decides is read again in order); `-td` deltas sum from frame
    /// to frame, so such a log is read in order.
    fn fork(&self) -> Option<Self> {
        (self.clock.decided != Some(true)).then(|| self.clone())
    }

    fn join(&mut self, start: &Self, end: Self) -> bool {
        let same = *self == *start;
        if same {
            *self = end;
        }
        same
    }

    fn finish(mut self, sink: &mut FrameSink<'_>) {
        for frame in self.clock.finish() {
            sink.frame(&frame);
        }
        if let Some(mode) = self.clock.mode_note() {
            sink.stats.notes.push(mode);
        }
    }
}

/// candump stdout timestamps `(000.000123)` are either `-tz` (since start) or `-td`
/// (since the previous frame); they look alike. The first frames are held back until
/// the reading is clear: any decrease among them means deltas.
#[derive(Clone, Default, PartialEq)]
struct StdoutClock {
    pending: Vec<Frame>,
    decided: Option<bool>,
    elapsed_ns: i64,
}

/// Frames held back at most before the timestamps are read as absolute.
const CLOCK_LOOKAHEAD: usize = 32;

impl StdoutClock {
    fn push(&mut self, frame: Frame, stamp: StampKind) -> Vec<Frame> {
        if stamp != StampKind::Absolute {
            // No stamp or a date and time: nothing to decide.
            return vec![frame];
        }
        match self.decided {
            Some(delta) => vec![self.apply(frame, delta)],
            None => {
                self.pending.push(frame);
                let decreasing = self
                    .pending
                    .windows(2)
                    .any(|w| w[1].timestamp_ns <= w[0].timestamp_ns);
                if decreasing || self.pending.len() >= CLOCK_LOOKAHEAD {
                    self.decided = Some(decreasing);
                    self.flush()
                } else {
                    Vec::new()
                }
            }
        }
    }

    fn apply(&mut self, mut frame: Frame, delta: bool) -> Frame {
        if delta {
            self.elapsed_ns = self.elapsed_ns.saturating_add(frame.timestamp_ns);
            frame.timestamp_ns = self.elapsed_ns;
        }
        frame
    }

    fn flush(&mut self) -> Vec<Frame> {
        let delta = self.decided.unwrap_or(false);
        let pending = std::mem::take(&mut self.pending);
        pending.into_iter().map(|f| self.apply(f, delta)).collect()
    }

    fn finish(&mut self) -> Vec<Frame> {
        if self.decided.is_none() && !self.pending.is_empty() {
            let decreasing = self
                .pending
                .windows(2)
                .any(|w| w[1].timestamp_ns <= w[0].timestamp_ns);
            self.decided = Some(decreasing);
        }
        self.flush()
    }

    fn mode_note(&self) -> Option<String> {
        match self.decided {
            Some(true) => Some("timestamps read as -td deltas (they decrease) and summed".into()),
            Some(false) => {
                Some("timestamps read as absolute (-ta epoch or -tz since start)".into())
            }
            None => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(line: &str) -> Frame {
        match parse_log_line(line.as_bytes()) {
            Record::Frame(frame) => frame,
            other => panic!("{line}: {other:?}"),
        }
    }

    fn malformed(line: &str) -> &'static str {
        match parse_log_line(line.as_bytes()) {
            Record::Malformed(reason) => reason,
            other => panic!("{line} parsed: {other:?}"),
        }
    }

    #[test]
    fn standard_and_extended_frames() {
        let f = frame("(1436509053.850870) can0 123#DEADBEEF");
        assert_eq!(f.timestamp_ns, 1_436_509_053_850_870_000);
        assert_eq!((f.id, f.extended, f.len), (0x123, false, 4));
        assert_eq!(f.payload(), &[0xDE, 0xAD, 0xBE, 0xEF]);
        let f = frame("(1436509053.850870123) vcan1 1F334455#11.22.33");
        assert_eq!(f.timestamp_ns, 1_436_509_053_850_870_123);
        assert_eq!(
            (f.id, f.extended, f.payload()),
            (0x1F33_4455, true, &[0x11, 0x22, 0x33][..])
        );
        assert_eq!(frame("(0.000001) can0 7FF#").len, 0);
    }

    #[test]
    fn padded_interfaces_and_direction_flags() {
        let f = frame("(1.000000)   can0      123#01   T");
        assert_eq!((f.id, f.payload()), (0x123, &[1u8][..]));
    }

    #[test]
    fn remote_frames() {
        let f = frame("(1.000000) can0 123#R");
        assert_eq!((f.kind, f.len), (FrameKind::Remote, 0));
        let f = frame("(1.000000) can0 12345678#R5");
        assert_eq!((f.kind, f.len, f.extended), (FrameKind::Remote, 5, true));
    }

    #[test]
    fn classic_dlc_above_eight() {
        let f = frame("(1.000000) can0 123#1122334455667788_E");
        assert_eq!((f.len, f.len8_dlc), (8, 14));
        assert!(malformed("(1.000000) can0 123#11_E").contains("after 8 data bytes"));
    }

    #[test]
    fn can_fd_frames_with_flags() {
        let data = "00112233445566778899AABBCCDDEEFF".repeat(4);
        let f = frame(&format!("(1.000000) can0 123##5{data}"));
        assert!(f.fd);
        assert_eq!((f.fd_flags, f.len), (5, 64));
        assert_eq!(f.data[17], 0x11);
        assert!(malformed(&format!("(1.000000) can0 123##1{data}00")).contains("64"));
    }

    #[test]
    fn error_frames_are_flagged() {
        let f = frame("(1.000000) can0 20000080#0000000000000000");
        assert_eq!(f.kind, FrameKind::Error);
    }

    #[test]
    fn comments_and_dropcounts() {
        assert_eq!(parse_log_line(b""), Record::Comment);
        assert_eq!(parse_log_line(b"# a comment"), Record::Comment);
        assert_eq!(
            parse_log_line(b"DROPCOUNT: dropped 3 CAN frames on 'can0' socket (total drops 10)"),
            Record::DropCount(3)
        );
    }

    #[test]
    fn malformed_lines_say_why() {
        assert!(malformed("garbage").contains("timestamp"));
        assert!(malformed("(1.0) can0").contains("frame"));
        assert!(malformed("(1.0) can0 1234#00").contains("3 (standard) or 8"));
        assert!(malformed("(1.0) can0 800#00").contains("above 7FF"));
        assert!(malformed("(1.0) can0 123#0").contains("odd"));
        assert!(malformed("(1.0) can0 123#001122334455667788").contains("more than 8"));
        assert!(malformed("(1.0) can0 123#ZZ").contains("hexadecimal"));
        assert!(malformed("(1.0) can0 123#00 junk").contains("after the frame"));
        assert!(malformed("(1.x) can0 123#00").contains("timestamp"));
        assert!(malformed("(-1.000000) can0 123#00").contains("negative"));
        assert!(malformed("(4294967296.000000) can0 123#00").contains("2^32"));
        let stdout = |line: &str| match parse_stdout_line(line.as_bytes()) {
            StdoutRecord::Other(Record::Malformed(reason)) => reason,
            other => panic!("{line}: {other:?}"),
        };
        assert!(stdout(" (-0.000123)  can0  123   [1]  11").contains("negative"));
        assert!(stdout(" (2200-01-01 00:00:00.000000)  can0  123   [1]  11").contains("date"));
        assert!(stdout(" (1969-12-31 23:59:59.000000)  can0  123   [1]  11").contains("date"));
        assert!(malformed("(1.0) can0 123#R9").contains("0-8"));
    }

    fn stdout_frame(line: &str) -> (Frame, StampKind) {
        match parse_stdout_line(line.as_bytes()) {
            StdoutRecord::Frame { frame, stamp } => (frame, stamp),
            other => panic!("{line}: {other:?}"),
        }
    }

    #[test]
    fn stdout_format_without_and_with_timestamps() {
        let (f, stamp) = stdout_frame("  can0  123   [4]  DE AD BE EF");
        assert_eq!((f.id, f.len, stamp), (0x123, 4, StampKind::None));
        assert_eq!(f.payload(), &[0xDE, 0xAD, 0xBE, 0xEF]);
        let (f, stamp) = stdout_frame(" (1436509053.850870)  can0  1F334455   [2]  11 22");
        assert_eq!(
            (f.timestamp_ns, f.extended, stamp),
            (1_436_509_053_850_870_000, true, StampKind::Absolute)
        );
        let (f, stamp) = stdout_frame(" (2015-07-10 08:30:53.850870)  can0  123   [1]  11");
        assert_eq!(stamp, StampKind::DateTime);
        assert_eq!(
            f.timestamp_ns,
            (16_626 * 86_400 + 8 * 3600 + 30 * 60 + 53) * 1_000_000_000 + 850_870_000
        );
        let (f, _) = stdout_frame(" (000.000123)  can0  123   [1]  11");
        assert_eq!(f.timestamp_ns, 123_000);
    }

    #[test]
    fn stdout_format_remote_fd_and_extra_columns() {
        let (f, _) = stdout_frame("  can0  123   [4]  remote request");
        assert_eq!((f.kind, f.len), (FrameKind::Remote, 4));
        let (f, _) = stdout_frame("  can0  123  [12]  00 11 22 33 44 55 66 77 88 99 AA BB");
        assert!(f.fd);
        assert_eq!(f.len, 12);
        let (f, _) = stdout_frame(" (1.000000)  can0  RX - -  123   [2]  01 02   '..'");
        assert_eq!((f.id, f.payload()), (0x123, &[1u8, 2][..]));
    }

    #[test]
    fn stdout_format_length_mismatch_is_malformed() {
        assert!(matches!(
            parse_stdout_line(b"  can0  123   [4]  DE AD"),
            StdoutRecord::Other(Record::Malformed(_))
        ));
    }
}
