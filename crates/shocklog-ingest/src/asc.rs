//! Vector ASC text logs: header lines (`date ...`, `base hex  timestamps absolute`,
//! `Begin Triggerblock`), classic frames
//! (`0.001234 1  123x  Rx   d 8 11 22 33 44 55 66 77 88`), remote frames (`r`), CAN FD
//! frames (`0.002 CANFD 1 Rx 123 [name] brs esi dlc len data...`) and error frames.
//! The state (number base, relative times) lives in [`AscParser`]; it does no I/O.
//!
//! Times are the log's own: seconds since the start of measurement.

use crate::candump::Record;
use crate::frame::{
    hex_value, parse_decimal_u64, parse_hex_u32, parse_seconds_ns, Frame, FrameKind,
    MAX_TIMESTAMP_NS,
};
use crate::sink::FrameSink;
use crate::text::LineParser;

/// A Vector ASC parser: one line at a time, keeping the header state (number base,
/// absolute or relative times) from line to line.
#[derive(Debug, Clone, Default)]
pub struct AscParser {
    decimal: bool,
    relative: bool,
    last_ns: i64,
    /// The `date` header, as written.
    date: Option<String>,
    /// Whether a `timestamps relative` header came (in a chunk read on its own, the
    /// times after it build on the time before it).
    went_relative: bool,
    /// Whether `last_ns` was set since the parser was forked for a chunk (a chunk
    /// without frames leaves the time it was forked with, which is stale at the merge).
    timed: bool,
}

fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
}

impl AscParser {
    /// Parses one line; header lines update the parser's state and count as comments.
    pub fn parse_line(&mut self, line: &[u8]) -> Record {
        let trimmed = line.trim_ascii();
        if trimmed.is_empty() || trimmed.starts_with(b"//") {
            return Record::Comment;
        }
        let mut words = tokens(trimmed);
        let Some(first) = words.next() else {
            return Record::Comment;
        };
        // A number, or a minus sign before one: a time (a negative one is refused).
        let timed = match first {
            [b'-', next, ..] => next.is_ascii_digit() || *next == b'.',
            [digit, ..] => digit.is_ascii_digit(),
            [] => false,
        };
        if !timed {
            return self.header(first, trimmed);
        }
        let time_ns = match parse_seconds_ns(first) {
            Ok(t) => t,
            Err(error) => return Record::Malformed(error.reason()),
        };
        let timestamp_ns = if self.relative {
            match self.last_ns.checked_add(time_ns) {
                Some(t) if t <= MAX_TIMESTAMP_NS => t,
                _ => {
                    return Record::Malformed("relative times add up beyond 4294967295 s (2^32 s)")
                }
            }
        } else {
            time_ns
        };
        let words: Vec<&[u8]> = words.take(80).collect();
        let record = match words.first().copied() {
            Some(b"CANFD") => self.fd_frame(&words[1..], timestamp_ns),
            Some(channel) if channel.iter().all(u8::is_ascii_digit) => {
                self.classic_frame(&words[1..], timestamp_ns)
            }
            // A frame but for its channel: unreadable, not an event.
            Some(_) if self.frame_after_channel(&words[1..]) => Record::Malformed(
                "the channel is not a number (expected `1`, `2`, ... before the ID)",
            ),
            // Events such as `Start of measurement`, `Statistic:`, `SV:`, `J1939TP`.
            _ => Record::Comment,
        };
        if matches!(record, Record::Frame(_)) || self.relative {
            self.last_ns = timestamp_ns;
            self.timed = true;
        }
        record
    }

    /// Whether `words` (after the channel) start as a classic frame does: an ID, then
    /// `Rx` or `Tx`.
    fn frame_after_channel(&self, words: &[&[u8]]) -> bool {
        let direction = |w: &[u8]| w.eq_ignore_ascii_case(b"Rx") || w.eq_ignore_ascii_case(b"Tx");
        match words {
            [id, dir, ..] => direction(dir) && self.id(id, 0).is_some(),
            _ => false,
        }
    }

    fn header(&mut self, first: &[u8], line: &[u8]) -> Record {
        let words: Vec<&[u8]> = tokens(line).take(8).collect();
        match first.to_ascii_lowercase().as_slice() {
            b"date" => {
                self.date = Some(String::from_utf8_lossy(&line[4..]).trim().to_owned());
            }
            b"base" => {
                for pair in words.windows(2) {
                    match (pair[0], pair[1]) {
                        (b"base", b"dec") => self.decimal = true,
                        (b"base", b"hex") => self.decimal = false,
                        (b"timestamps", b"relative") => {
                            self.relative = true;
                            self.went_relative = true;
                        }
                        (b"timestamps", b"absolute") => self.relative = false,
                        _ => {}
                    }
                }
            }
            _ => {} // Begin/End Triggerblock, internal events logged, no internal events ...
        }
        Record::Comment
    }

    fn number(&self, text: &[u8]) -> Option<u32> {
        if self.decimal {
            parse_decimal_u64(text).and_then(|n| u32::try_from(n).ok())
        } else {
            parse_hex_u32(text)
        }
    }

    fn byte(&self, text: &[u8]) -> Option<u8> {
        if self.decimal {
            parse_decimal_u64(text).and_then(|n| u8::try_from(n).ok())
        } else {
            match text {
                [h, l] => Some(hex_value(*h)? << 4 | hex_value(*l)?),
                [l] => hex_value(*l),
                _ => None,
            }
        }
    }

    fn id(&self, text: &[u8], timestamp_ns: i64) -> Option<Frame> {
        let (digits, extended) = match text.strip_suffix(b"x").or_else(|| text.strip_suffix(b"X")) {
            Some(digits) => (digits, true),
            None => (text, false),
        };
        let id = self.number(digits)?;
        let limit = if extended { 0x1FFF_FFFF } else { 0x7FF };
        (id <= limit).then(|| Frame::new(timestamp_ns, id, extended))
    }

    /// `<channel> <id>[x] <Rx|Tx> d <dlc> <data...>` | `... r [dlc]` | `<channel> ErrorFrame`.
    fn classic_frame(&self, words: &[&[u8]], timestamp_ns: i64) -> Record {
        let Some(&id_text) = words.first() else {
            return Record::Malformed("expected an ID after the channel");
        };
        if id_text.eq_ignore_ascii_case(b"ErrorFrame") {
            let mut frame = Frame::new(timestamp_ns, 0, false);
            frame.kind = FrameKind::Error;
            return Record::Frame(frame);
        }
        let Some(mut frame) = self.id(id_text, timestamp_ns) else {
            // `1 Statistic:` and other channel events.
            return if id_text.ends_with(b":") {
                Record::Comment
            } else {
                Record::Malformed("the CAN ID is not a valid standard or extended ID")
            };
        };
        match (words.get(2).copied(), words.get(3).copied()) {
            (Some(b"r" | b"R"), dlc) => {
                frame.kind = FrameKind::Remote;
                frame.len = dlc
                    .and_then(|d| self.number(d))
                    .map_or(0, |n| n.min(8) as u8);
                Record::Frame(frame)
            }
            (Some(b"d" | b"D"), Some(dlc_text)) => {
                let Some(dlc) = self.number(dlc_text).filter(|&n| n <= 15) else {
                    return Record::Malformed("the DLC is not 0-15");
                };
                let len = dlc.min(8) as usize;
                if dlc > 8 {
                    frame.len8_dlc = dlc as u8;
                }
                self.data(&mut frame, &words[4..], len)
            }
            _ => Record::Malformed("expected `Rx d <dlc> <data>` or `Rx r` after the ID"),
        }
    }

    /// `<channel> <dir> <id>[x] [name] <brs> <esi> <dlc> <data length> <data...>`.
    fn fd_frame(&self, words: &[&[u8]], timestamp_ns: i64) -> Record {
        if words
            .get(2)
            .is_some_and(|w| w.eq_ignore_ascii_case(b"ErrorFrame"))
        {
            let mut frame = Frame::new(timestamp_ns, 0, false);
            frame.kind = FrameKind::Error;
            frame.fd = true;
            return Record::Frame(frame);
        }
        let Some(mut frame) = words.get(2).and_then(|id| self.id(id, timestamp_ns)) else {
            return Record::Malformed("CANFD line: expected `channel dir id` first");
        };
        frame.fd = true;
        // An optional symbolic name stands before the BRS flag (a lone 0/1).
        let is_flag = |w: &[u8]| w == b"0" || w == b"1";
        let at = if words.get(3).is_some_and(|w| is_flag(w)) {
            3
        } else {
            4
        };
        let fields = (
            words.get(at),
            words.get(at + 1),
            words.get(at + 2),
            words.get(at + 3),
        );
        let (Some(brs), Some(esi), Some(_dlc), Some(length)) = fields else {
            return Record::Malformed("CANFD line: expected `brs esi dlc length data`");
        };
        if !is_flag(brs) || !is_flag(esi) {
            return Record::Malformed("CANFD line: BRS and ESI must be 0 or 1");
        }
        frame.fd_flags = u8::from(*brs == b"1") | u8::from(*esi == b"1") << 1;
        let Some(len) = parse_decimal_u64(length).filter(|&n| n <= 64) else {
            return Record::Malformed("CANFD line: the data length is not 0-64");
        };
        self.data(
            &mut frame,
            &words[(at + 4).min(words.len())..],
            len as usize,
        )
    }

    fn data(&self, frame: &mut Frame, words: &[&[u8]], len: usize) -> Record {
        if words.len() < len {
            return Record::Malformed("fewer data bytes than the length says");
        }
        for (i, word) in words[..len].iter().enumerate() {
            let Some(byte) = self.byte(word) else {
                return Record::Malformed("a data byte is not a number in the file's base");
            };
            frame.data[i] = byte;
        }
        frame.len = len as u8;
        Record::Frame(*frame)
    }
}

impl LineParser for AscParser {
    #[inline]
    fn parse(&mut self, text: &[u8], _sink: &mut FrameSink<'_>) -> Option<Record> {
        Some(self.parse_line(text))
    }

    /// Chunks read apart while times are absolute; relative times build on the one
    /// before, so the rest of such a log is read in order.
    fn fork(&self) -> Option<Self> {
        (!self.relative).then(|| AscParser {
            went_relative: false,
            timed: false,
            ..self.clone()
        })
    }

    /// The chunk read right if it started with this header state; the time it started
    /// from matters only if it switched to relative times.
    fn join(&mut self, start: &Self, end: Self) -> bool {
        let same = (self.decimal, self.relative, &self.date)
            == (start.decimal, start.relative, &start.date)
            && (!end.went_relative || self.last_ns == start.last_ns);
        if same {
            let last_ns = self.last_ns;
            *self = end;
            if !self.timed {
                // No time in the chunk: the log's last time is still the one merged.
                self.last_ns = last_ns;
            }
        }
        same
    }

    fn finish(self, sink: &mut FrameSink<'_>) {
        if let Some(date) = self.date {
            sink.stats.notes.push(format!("ASC date header: {date}"));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(text: &str) -> Vec<Record> {
        let mut parser = AscParser::default();
        text.lines()
            .map(|l| parser.parse_line(l.as_bytes()))
            .collect()
    }

    fn frame(record: &Record) -> Frame {
        match record {
            Record::Frame(f) => *f,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn classic_extended_remote_and_error_frames() {
        let records = frames(
            "date Mon Jul 10 08:30:53.850 am 2015\n\
             base hex  timestamps absolute\n\
             internal events logged\n\
             // version 9.0.0\n\
             Begin Triggerblock Mon Jul 10 08:30:53.850 am 2015\n\
             \x20  0.000000 Start of measurement\n\
             \x20  0.001234 1  123             Rx   d 8 11 22 33 44 55 66 77 88  Length = 0 BitCount = 0 ID = 291\n\
             \x20  0.002000 2  1ABCDEFx        Tx   d 2 0A B\n\
             \x20  0.003000 1  7FF             Rx   r 4\n\
             \x20  0.004000 1  ErrorFrame\n\
             \x20  0.005000 1  Statistic: D 0 R 0 XD 0 XR 0 E 0 O 0 B 0.00%\n\
             End TriggerBlock\n",
        );
        assert!(records[..6].iter().all(|r| *r == Record::Comment));
        let f = frame(&records[6]);
        assert_eq!(
            (f.timestamp_ns, f.id, f.extended, f.len),
            (1_234_000, 0x123, false, 8)
        );
        assert_eq!(f.data[7], 0x88);
        let f = frame(&records[7]);
        assert_eq!(
            (f.id, f.extended, f.payload()),
            (0x1AB_CDEF, true, &[0x0A, 0x0B][..])
        );
        let f = frame(&records[8]);
        assert_eq!((f.kind, f.len), (FrameKind::Remote, 4));
        assert_eq!(frame(&records[9]).kind, FrameKind::Error);
        assert_eq!(records[10], Record::Comment);
    }

    #[test]
    fn canfd_lines_with_and_without_a_name() {
        let records = frames(
            "   0.100000 CANFD   1 Rx        123  Pots  1 0 d 12 00 01 02 03 04 05 06 07 08 09 0A 0B  0 0 1000 0 0 0 0 0\n\
             \x20  0.200000 CANFD   1 Rx        456x 0 1 3 3 AA BB CC\n",
        );
        let f = frame(&records[0]);
        assert!(f.fd);
        assert_eq!((f.id, f.len, f.fd_flags, f.data[11]), (0x123, 12, 1, 0x0B));
        let f = frame(&records[1]);
        assert_eq!(
            (f.id, f.extended, f.fd_flags, f.payload()),
            (0x456, true, 2, &[0xAA, 0xBB, 0xCC][..])
        );
    }

    #[test]
    fn decimal_base_and_relative_times() {
        let records = frames(
            "base dec  timestamps relative\n\
             0.5 1 291 Rx d 2 255 16\n\
             0.25 1 291 Rx d 1 1\n",
        );
        let f = frame(&records[1]);
        assert_eq!(
            (f.timestamp_ns, f.id, f.payload()),
            (500_000_000, 291, &[255, 16][..])
        );
        assert_eq!(frame(&records[2]).timestamp_ns, 750_000_000);
    }

    #[test]
    fn negative_times_and_channels_that_are_not_numbers_are_malformed() {
        let records = frames(
            "   -0.002000 1  123  Rx   d 1 22\n\
             \x20  0.003000 X  123  Rx   d 1 33\n\
             \x20  0.003000 1a 7FFx Tx   d 1 33\n\
             \x20  4294967296.0 1  123  Rx   d 1 22\n\
             \x20  0.004000 CAN 1 Status:chip status error active\n\
             \x20  0.005000 SV: 1 0 1 ::Var 1\n\
             --- not a time\n",
        );
        let reasons: Vec<&str> = records
            .iter()
            .map(|r| match r {
                Record::Malformed(reason) => reason,
                _ => "-",
            })
            .collect();
        assert!(reasons[0].contains("negative"), "{reasons:?}");
        assert!(reasons[1].contains("channel"), "{reasons:?}");
        assert!(reasons[2].contains("channel"), "{reasons:?}");
        assert!(reasons[3].contains("2^32"), "{reasons:?}");
        assert_eq!(&records[4..], &[Record::Comment; 3]);
    }

    #[test]
    fn relative_times_stay_within_the_bound() {
        let records = frames(
            "base hex  timestamps relative\n\
             4294967295.0 1 123 Rx d 1 11\n\
             1.0 1 123 Rx d 1 11\n",
        );
        assert!(matches!(records[1], Record::Frame(_)));
        assert!(matches!(records[2], Record::Malformed(r) if r.contains("2^32")));
    }

    #[test]
    fn malformed_frames_say_why() {
        let records = frames(
            "0.1 1 123 Rx d 8 11 22\n0.1 1 ZZZ Rx d 1 00\n0.1 1 123 Rx d 1 GG\n0.1 1 800 Rx d 0\n",
        );
        for record in records {
            assert!(matches!(record, Record::Malformed(_)), "{record:?}");
        }
    }
}
