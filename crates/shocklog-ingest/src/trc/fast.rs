//! The fast path for the lines nearly every trace is made of: well-formed data frames.
//! The field positions are worked out once per header ([`Layout`]), the line is read in
//! one pass without collecting its fields, and the data bytes go straight into the
//! frame. Anything else (remote, error and status lines, damage of any kind) yields
//! `None` and goes to the general parser, which reads it and says what is wrong; so
//! every line reads exactly as the general parser alone would read it.

use super::{byte_length, data_byte, dlc_length, frame_for_id, message_type, Column, Version};
use super::{TrcParser, MAX_COLUMNS};
use crate::candump::next_token;
use crate::frame::{Frame, FrameKind, HEX};

/// How a line gives its data length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Length {
    /// In bytes (2.x `l`), at this field.
    Bytes(usize),
    /// As a DLC (1.x, 2.x `L`), at this field.
    Dlc(usize),
}

/// Where a data frame's fields are in a message line of one version and `$COLUMNS`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Layout {
    /// Fields before the data bytes.
    leading: usize,
    /// 1.x: the first field is the message number `N)`.
    numbered: bool,
    offset: usize,
    /// 2.x: the message type; 1.x lines have none (a data line is a classic frame).
    message_type: Option<usize>,
    /// 1.1 to 1.3: the direction, which must be `Rx` or `Tx` for a frame.
    direction: Option<usize>,
    /// 1.3: the reserved column, which must be `-`.
    reserved: Option<usize>,
    id: usize,
    length: Length,
}

impl Layout {
    /// The layout of `version`'s lines (2.x: `columns`, or the version's default when
    /// empty); `None` where the general parser alone should read them.
    pub(super) fn new(version: Version, columns: &[Column]) -> Option<Layout> {
        let v1 = |direction, id: usize, reserved: Option<usize>| Layout {
            leading: id + if reserved.is_some() { 3 } else { 2 },
            numbered: true,
            offset: 1,
            message_type: None,
            direction,
            reserved,
            id,
            length: Length::Dlc(id + if reserved.is_some() { 2 } else { 1 }),
        };
        let columns = match (version, columns.is_empty()) {
            (Version::V1_0, _) => return Some(v1(None, 2, None)),
            (Version::V1_1, _) => return Some(v1(Some(2), 3, None)),
            (Version::V1_2, _) => return Some(v1(Some(3), 4, None)),
            (Version::V1_3, _) => return Some(v1(Some(3), 4, Some(5))),
            (Version::V2_0, true) => &super::V2_0_COLUMNS[..],
            (Version::V2_1, true) => &super::V2_1_COLUMNS[..],
            (_, false) => columns,
        };
        let at = |column: Column| columns.iter().position(|&c| c == column);
        let leading = columns.len().checked_sub(1)?;
        if at(Column::Data) != Some(leading) || leading >= MAX_COLUMNS {
            return None;
        }
        let length = match (at(Column::Length), at(Column::Dlc)) {
            (Some(bytes), _) => Length::Bytes(bytes),
            (None, Some(dlc)) => Length::Dlc(dlc),
            (None, None) => return None,
        };
        Some(Layout {
            leading,
            numbered: false,
            offset: at(Column::Offset)?,
            message_type: Some(at(Column::Type)?),
            direction: None,
            reserved: None,
            id: at(Column::Id)?,
            length,
        })
    }
}

impl TrcParser {
    /// The data frame a well-formed line (trimmed, not a comment) holds; `None` for any
    /// other line.
    #[inline]
    pub(super) fn fast_data_frame(&self, line: &[u8]) -> Option<Frame> {
        let layout = self.layout.as_ref()?;
        let mut fields = [&b""[..]; MAX_COLUMNS];
        let mut rest = line;
        for field in &mut fields[..layout.leading] {
            *field = next_token(&mut rest)?;
        }
        if layout.numbered && !is_message_number(fields[0]) {
            return None;
        }
        if layout
            .direction
            .is_some_and(|d| !matches!(fields[d], b"Rx" | b"Tx"))
        {
            return None;
        }
        if layout.reserved.is_some_and(|r| fields[r] != b"-") {
            return None;
        }
        let (fd, fd_flags, kind) = match layout.message_type {
            Some(at) => message_type(fields[at])?,
            None => (false, 0, FrameKind::Data),
        };
        if kind != FrameKind::Data {
            return None;
        }
        let timestamp_ns = self.time(fields[layout.offset]).ok()?;
        let mut frame = frame_for_id(fields[layout.id], timestamp_ns)?;
        let len = match layout.length {
            Length::Bytes(at) => byte_length(fields[at], fd)?,
            Length::Dlc(at) => dlc_length(fields[at], fd, &mut frame)?,
        };
        if !spaced_hex_bytes(rest, &mut frame.data[..len]) {
            let mut count = 0;
            while let Some(word) = next_token(&mut rest) {
                *frame.data.get_mut(count).filter(|_| count < len)? = data_byte(word)?;
                count += 1;
            }
            if count != len {
                return None;
            }
        }
        frame.fd = fd;
        frame.fd_flags = fd_flags;
        frame.len = len as u8;
        Some(frame)
    }
}

/// Whether `text` is `out.len()` bytes as writers lay them out, two hex digits each
/// and one space between them (` 0A 1B`, any spacing before the first), decoded into
/// `out`. Any other spacing or digits are left to the word-by-word loop (which then
/// overwrites what this wrote).
#[inline]
fn spaced_hex_bytes(text: &[u8], out: &mut [u8]) -> bool {
    let text = text.trim_ascii_start();
    if text.len() + 1 != 3 * out.len() {
        return text.is_empty() && out.is_empty();
    }
    let mut bad = 0u8;
    for (k, slot) in out.iter_mut().enumerate() {
        let at = 3 * k;
        let (high, low) = (HEX[usize::from(text[at])], HEX[usize::from(text[at + 1])]);
        let spaced = k == 0 || text[at - 1] == b' ';
        bad |= (high | low) & 0xF0 | u8::from(!spaced);
        *slot = high << 4 | (low & 0x0F);
    }
    bad == 0
}

/// `N)`: digits and a closing parenthesis.
pub(super) fn is_message_number(word: &[u8]) -> bool {
    word.strip_suffix(b")")
        .is_some_and(|n| !n.is_empty() && n.iter().all(u8::is_ascii_digit))
}

#[cfg(test)]
mod tests {
    use super::spaced_hex_bytes;

    #[test]
    fn only_single_spaced_two_digit_bytes_take_the_shortcut() {
        let mut out = [0u8; 3];
        assert!(spaced_hex_bytes(b"    0A 1b FF", &mut out));
        assert_eq!(out, [0x0A, 0x1B, 0xFF]);
        for other in [
            &b" 0A  1B FF"[..], // two spaces
            b" 0A\t1B FF",      // a tab
            b" A 1B FF0",       // one digit, three digits
            b" 0A 1B",          // too few
            b" 0A 1B FF 00",    // too many
            b" 0A 1G FF",       // not hex
        ] {
            assert!(!spaced_hex_bytes(other, &mut out), "{other:?}");
        }
        assert!(spaced_hex_bytes(b"", &mut []));
        assert!(!spaced_hex_bytes(b" 00", &mut []));
    }
}
