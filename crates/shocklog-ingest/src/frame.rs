//! A CAN frame as every reader hands it on, and the small byte-level parsers the text
//! formats share (hex digits, timestamps with checked arithmetic).

/// What kind of frame a log line holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameKind {
    /// A data frame: its payload is decoded.
    Data,
    /// Remote transmission request: no data; `len` is the requested length.
    Remote,
    /// An error frame (CAN_ERR_FLAG): counted, not decoded.
    Error,
}

/// One CAN or CAN FD frame with its log timestamp.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frame {
    /// The log's own timestamp in nanoseconds (epoch or since start, as the log has it).
    pub timestamp_ns: i64,
    /// The identifier without flag bits.
    pub id: u32,
    /// A 29-bit (extended) identifier rather than 11-bit.
    pub extended: bool,
    /// Data, remote request or error frame.
    pub kind: FrameKind,
    /// A CAN FD frame (up to 64 data bytes).
    pub fd: bool,
    /// CAN FD flags (BRS = 1, ESI = 2) as candump writes them after `##`.
    pub fd_flags: u8,
    /// Classic CAN data length code 9..15 where the log gives one (`_9`..`_F`), else 0.
    pub len8_dlc: u8,
    /// Number of data bytes (0..=64).
    pub len: u8,
    /// The data bytes; those past `len` are zero.
    pub data: [u8; 64],
    /// The bus (interface) the frame was logged on, where the log names one.
    pub bus: Bus,
}

/// A bus name as candump writes the interface (`can0`, `vcan1`), kept inline so a
/// frame stays `Copy`: at most [`Bus::MAX_BYTES`] bytes, Linux's interface name limit
/// (`IFNAMSIZ` less its NUL). Empty when the log does not say.
#[derive(Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Bus {
    len: u8,
    bytes: [u8; Bus::MAX_BYTES],
}

impl Bus {
    /// The longest bus name, bytes.
    pub const MAX_BYTES: usize = 15;

    /// The bus `name`; `None` when it is longer than [`Bus::MAX_BYTES`].
    pub fn new(name: &[u8]) -> Option<Bus> {
        let mut bus = Bus::default();
        bus.bytes.get_mut(..name.len())?.copy_from_slice(name);
        bus.len = name.len() as u8;
        // A name cut inside a character would not read back as text.
        std::str::from_utf8(name).ok()?;
        Some(bus)
    }

    /// The name (empty when the log named none).
    pub fn as_str(&self) -> &str {
        // `new` only stores UTF-8.
        std::str::from_utf8(&self.bytes[..usize::from(self.len)]).unwrap_or_default()
    }

    /// Whether the log named no bus.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl std::fmt::Debug for Bus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

impl Frame {
    /// A classic data frame with no data bytes, at `timestamp_ns`.
    pub fn new(timestamp_ns: i64, id: u32, extended: bool) -> Frame {
        Frame {
            timestamp_ns,
            id,
            extended,
            kind: FrameKind::Data,
            fd: false,
            fd_flags: 0,
            len8_dlc: 0,
            len: 0,
            data: [0; 64],
            bus: Bus::default(),
        }
    }

    /// The data bytes.
    pub fn payload(&self) -> &[u8] {
        &self.data[..usize::from(self.len)]
    }

    /// Identifier with the extended flag in bit 31, as DBC files and maps key it.
    pub fn key(&self) -> u32 {
        frame_key(self.id, self.extended)
    }
}

/// Bit 31 marks an extended identifier in keys (the DBC convention).
const EXTENDED_FLAG: u32 = 0x8000_0000;
/// SocketCAN's error-frame flag in a 32-bit CAN ID.
pub(crate) const ERROR_FLAG: u32 = 0x2000_0000;

/// The key of an identifier: `id` with [`EXTENDED_FLAG`] for extended IDs.
pub(crate) fn frame_key(id: u32, extended: bool) -> u32 {
    if extended {
        id | EXTENDED_FLAG
    } else {
        id
    }
}

/// Appends a frame as a `candump -l` line (`(1436509053.850870) can0 123#DEADBEEF\n`):
/// FD as `ID##<flags><data>`, remote as `ID#R<len>`, a classic DLC over 8 as `_X`, error
/// frames with the error flag in an 8-digit ID. `parse_log_line` reads it back.
pub fn write_candump_line(frame: &Frame, iface: &str, out: &mut String) {
    use std::fmt::Write as _;
    let us = frame.timestamp_ns.div_euclid(1000);
    let _ = write!(
        out,
        "({}.{:06}) {iface} ",
        us.div_euclid(1_000_000),
        us.rem_euclid(1_000_000)
    );
    match frame.kind {
        FrameKind::Error => {
            let _ = write!(out, "{:08X}#", (frame.id & 0x1FFF_FFFF) | ERROR_FLAG);
        }
        _ if frame.extended => {
            let _ = write!(out, "{:08X}#", frame.id & 0x1FFF_FFFF);
        }
        _ => {
            let _ = write!(out, "{:03X}#", frame.id & 0x7FF);
        }
    }
    if frame.kind == FrameKind::Remote {
        out.push('R');
        if frame.len > 0 && frame.len <= 8 {
            out.push(char::from(b'0' + frame.len));
        }
    } else {
        if frame.fd {
            let _ = write!(out, "#{:X}", frame.fd_flags & 0xF);
        }
        for byte in frame.payload() {
            let _ = write!(out, "{byte:02X}");
        }
        if !frame.fd && frame.len == 8 && frame.len8_dlc > 8 {
            let _ = write!(out, "_{:X}", frame.len8_dlc & 0xF);
        }
    }
    out.push('\n');
}

/// Shows a key as candump writes the ID: 3 hex digits standard, 8 extended.
pub fn format_key(key: u32) -> String {
    if key & EXTENDED_FLAG != 0 {
        format!("{:08X}", key & !EXTENDED_FLAG)
    } else {
        format!("{key:03X}")
    }
}

/// Hex digit values by byte; 0xFF for bytes that are not hex digits.
pub(crate) const HEX: [u8; 256] = {
    let mut table = [0xFF; 256];
    let mut i = 0;
    while i < 10 {
        table[b'0' as usize + i] = i as u8;
        i += 1;
    }
    let mut i = 0;
    while i < 6 {
        table[b'a' as usize + i] = 10 + i as u8;
        table[b'A' as usize + i] = 10 + i as u8;
        i += 1;
    }
    table
};

/// Value of an ASCII hex digit.
#[inline]
pub(crate) fn hex_value(byte: u8) -> Option<u8> {
    let value = HEX[usize::from(byte)];
    (value != 0xFF).then_some(value)
}

/// Decodes pairs of hex digits into `out` (`digits.len()` even, `out` long enough);
/// false when a byte is not a hex digit.
#[inline]
pub(crate) fn decode_hex_pairs(digits: &[u8], out: &mut [u8]) -> bool {
    let mut bad = 0u8;
    for (pair, slot) in digits.chunks_exact(2).zip(out.iter_mut()) {
        let (high, low) = (HEX[usize::from(pair[0])], HEX[usize::from(pair[1])]);
        bad |= (high | low) & 0xF0;
        *slot = high << 4 | (low & 0x0F);
    }
    bad == 0
}

/// Parses 1..=8 hex digits.
pub(crate) fn parse_hex_u32(digits: &[u8]) -> Option<u32> {
    if digits.is_empty() || digits.len() > 8 {
        return None;
    }
    digits
        .iter()
        .try_fold(0u32, |acc, &b| Some(acc << 4 | u32::from(hex_value(b)?)))
}

/// Parses a decimal integer (at most 19 digits, so it cannot overflow).
pub(crate) fn parse_decimal_u64(digits: &[u8]) -> Option<u64> {
    if digits.is_empty() || digits.len() > 19 {
        return None;
    }
    digits.iter().try_fold(0u64, |acc, &b| {
        b.is_ascii_digit().then(|| acc * 10 + u64::from(b - b'0'))
    })
}

/// The largest whole seconds a log's timestamp may have: 2^32 - 1 (the year 2106); CSV
/// times may be as negative.
/// Any two timestamps then differ by less than an i64 of nanoseconds holds, so no later
/// subtraction of two of them can overflow.
pub const MAX_TIMESTAMP_S: u64 = u32::MAX as u64;

/// The latest time a log may hold, ns: [`MAX_TIMESTAMP_S`] and its last nanosecond.
pub(crate) const MAX_TIMESTAMP_NS: i64 = MAX_TIMESTAMP_S as i64 * 1_000_000_000 + 999_999_999;

/// Why a timestamp is not one: each a message for a malformed-line count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SecondsError {
    /// Not digits, a point and 1 to 9 fraction digits.
    NotSeconds,
    /// A minus sign: loggers count time forward from an epoch or the start.
    Negative,
    /// Seconds over [`MAX_TIMESTAMP_S`].
    TooLarge,
}

impl SecondsError {
    /// The reason, for a malformed line.
    pub(crate) fn reason(self) -> &'static str {
        match self {
            SecondsError::NotSeconds => {
                "timestamp is not `seconds.fraction` (1 to 9 fraction digits)"
            }
            SecondsError::Negative => "negative timestamp: expected seconds of 0 or more",
            SecondsError::TooLarge => {
                "timestamp at or beyond 2^32 s (4294967296 s, the year 2106), the most a log may hold"
            }
        }
    }
}

/// `seconds.fraction` (up to 9 fraction digits) as exact nanoseconds, 0 to
/// [`MAX_TIMESTAMP_S`] seconds.
pub(crate) fn parse_seconds_ns(text: &[u8]) -> Result<i64, SecondsError> {
    if let Some(rest) = text.strip_prefix(b"-") {
        // A negative number is refused as such; `-x` is no number at all.
        return Err(match parse_seconds_ns(rest) {
            Ok(_) | Err(SecondsError::TooLarge) => SecondsError::Negative,
            Err(other) => other,
        });
    }
    let (whole, fraction) = match memchr::memchr(b'.', text) {
        Some(dot) => (&text[..dot], &text[dot + 1..]),
        None => (text, &b""[..]),
    };
    let digits = |part: &[u8]| part.iter().all(u8::is_ascii_digit);
    if fraction.len() > 9 || (whole.is_empty() && fraction.is_empty()) {
        return Err(SecondsError::NotSeconds);
    }
    if !digits(whole) || !digits(fraction) {
        return Err(SecondsError::NotSeconds);
    }
    // Leading zeros say nothing; what is left must fit the bound.
    let significant = &whole[whole.iter().take_while(|&&b| b == b'0').count()..];
    if significant.len() > 10 {
        return Err(SecondsError::TooLarge);
    }
    let seconds = parse_decimal_u64(significant).unwrap_or(0);
    if seconds > MAX_TIMESTAMP_S {
        return Err(SecondsError::TooLarge);
    }
    let mut nanos = parse_decimal_u64(fraction).unwrap_or(0);
    for _ in fraction.len()..9 {
        nanos *= 10;
    }
    // Both fit: seconds < 2^32, so seconds * 1e9 + nanos < 2^62.
    Ok(seconds as i64 * 1_000_000_000 + nanos as i64)
}

// The calendar lives in `civil`; the text readers took it from here first.
pub(crate) use crate::civil::{civil_from_days, days_from_civil};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candump_lines_written_read_back_to_the_same_frame() {
        use crate::candump::{parse_log_line, Record};
        let mut classic = Frame::new(1_436_509_053_850_870_000, 0x123, false);
        classic.len = 4;
        classic.data[..4].copy_from_slice(&[0xDE, 0xAD, 0xBE, 0xEF]);
        let mut fd = Frame::new(1_000_000, 0x1ABC_DEF0, true);
        fd.fd = true;
        fd.fd_flags = 1;
        fd.len = 12;
        fd.data[..12].copy_from_slice(&[7; 12]);
        let mut remote = Frame::new(2_000_000, 0x7FF, false);
        remote.kind = FrameKind::Remote;
        remote.len = 5;
        let mut dlc = Frame::new(3_000_000, 0x10, false);
        dlc.len = 8;
        dlc.len8_dlc = 0xC;
        // Error frames read back as standard-ID frames with the error class as ID.
        let mut error = Frame::new(4_000_000, 0x80, false);
        error.kind = FrameKind::Error;
        error.len = 8;
        for mut frame in [classic, fd, remote, dlc, error] {
            frame.bus = Bus::new(b"can0").unwrap();
            let mut line = String::new();
            write_candump_line(&frame, "can0", &mut line);
            assert!(line.ends_with('\n'));
            match parse_log_line(line.trim_end().as_bytes()) {
                Record::Frame(back) => assert_eq!(back, frame, "{line}"),
                _ => panic!("`{line}` does not read back"),
            }
        }
        let mut line = String::new();
        write_candump_line(&classic, "vcan0", &mut line);
        assert_eq!(line, "(1436509053.850870) vcan0 123#DEADBEEF\n");
    }

    #[test]
    fn bus_names_are_bounded_by_the_interface_limit() {
        assert_eq!(Bus::new(b"vcan0").unwrap().as_str(), "vcan0");
        assert_eq!(Bus::new(&[b'x'; 15]).unwrap().as_str().len(), 15);
        assert!(Bus::new(&[b'x'; 16]).is_none());
        assert!(Bus::new(b"\xFF").is_none(), "not UTF-8");
        assert!(Bus::new(b"").unwrap().is_empty());
    }

    #[test]
    fn seconds_parse_to_exact_nanoseconds() {
        assert_eq!(
            parse_seconds_ns(b"1436509053.850870"),
            Ok(1_436_509_053_850_870_000)
        );
        assert_eq!(
            parse_seconds_ns(b"1436509053.850870123"),
            Ok(1_436_509_053_850_870_123)
        );
        assert_eq!(parse_seconds_ns(b"0.5"), Ok(500_000_000));
        assert_eq!(parse_seconds_ns(b"12"), Ok(12_000_000_000));
        assert_eq!(parse_seconds_ns(b"000000000012.5"), Ok(12_500_000_000));
        assert_eq!(
            parse_seconds_ns(b"4294967295.999999999"),
            Ok(4_294_967_295_999_999_999)
        );
    }

    #[test]
    fn timestamps_out_of_bounds_say_which_bound() {
        use SecondsError::*;
        assert_eq!(parse_seconds_ns(b"-0.001"), Err(Negative));
        assert_eq!(parse_seconds_ns(b"-99999999999999999999.0"), Err(Negative));
        assert_eq!(parse_seconds_ns(b"4294967296.0"), Err(TooLarge));
        assert_eq!(
            parse_seconds_ns(b"99999999999999999999999.0"),
            Err(TooLarge)
        );
        assert_eq!(parse_seconds_ns(b"1.1234567890"), Err(NotSeconds));
        assert_eq!(parse_seconds_ns(b"1.2x"), Err(NotSeconds));
        assert_eq!(parse_seconds_ns(b"."), Err(NotSeconds));
        assert_eq!(parse_seconds_ns(b"-"), Err(NotSeconds));
        assert_eq!(parse_seconds_ns(b"-x"), Err(NotSeconds));
        assert!(TooLarge.reason().contains("4294967296"));
    }

    #[test]
    fn hex_pairs_decode_and_reject_junk() {
        let mut out = [0u8; 4];
        assert!(decode_hex_pairs(b"DEadBE0f", &mut out));
        assert_eq!(out, [0xDE, 0xAD, 0xBE, 0x0F]);
        assert!(!decode_hex_pairs(b"DEaG", &mut out));
        assert!(!decode_hex_pairs(b"0x", &mut out));
    }

    #[test]
    fn hex_ids_parse() {
        assert_eq!(parse_hex_u32(b"7FF"), Some(0x7FF));
        assert_eq!(parse_hex_u32(b"1fffffff"), Some(0x1FFF_FFFF));
        assert_eq!(parse_hex_u32(b"123456789"), None);
        assert_eq!(parse_hex_u32(b"12G"), None);
    }

    #[test]
    fn civil_dates_count_days() {
        assert_eq!(days_from_civil(1970, 1, 1), 0);
        assert_eq!(days_from_civil(2000, 3, 1), 11_017);
        assert_eq!(days_from_civil(2015, 7, 10), 16_626);
        for (days, date) in [
            (0, (1970, 1, 1)),
            (11_017, (2000, 3, 1)),
            (16_626, (2015, 7, 10)),
            (-1, (1969, 12, 31)),
        ] {
            assert_eq!(civil_from_days(days), date);
            assert_eq!(days_from_civil(date.0, date.1, date.2), days);
        }
    }
}
