//! MCAP record framing on bytes: the magic, the footer's size, record splitting and a
//! little-endian cursor over a record body.

use mcap::records::op;

/// Largest record read into memory (a chunk or an attachment), bytes.
pub(super) const MAX_RECORD_BYTES: u64 = 256 << 20;
/// Largest decompressed chunk, bytes: with the chunk's record, the most one chunk
/// holds in memory (the rule: 4x the file plus 100 MB).
pub(super) const MAX_CHUNK_BYTES: u64 = 64 << 20;
/// Most schemas, channels, metadata records and attachments listed; past them the
/// records are counted as damage of kind `Limit` and not read.
pub(super) const MAX_SCHEMAS: usize = 4096;
/// See [`MAX_SCHEMAS`].
pub(super) const MAX_CHANNELS: usize = 4096;
/// See [`MAX_SCHEMAS`].
pub(super) const MAX_METADATA: usize = 1024;
/// See [`MAX_SCHEMAS`].
pub(super) const MAX_ATTACHMENTS: usize = 1024;
/// Most bytes held for all schemas (names, encodings, JSON schemas), and for one
/// metadata record's entries, bytes.
pub(super) const MAX_SCHEMA_BYTES: usize = 16 << 20;
/// See [`MAX_SCHEMA_BYTES`].
pub(super) const MAX_METADATA_BYTES: usize = 1 << 20;
/// Longest channel topic read, bytes (it prefixes the JSON signal names).
pub(super) const MAX_TOPIC_BYTES: usize = 4096;
/// Largest JSON message payload parsed, bytes (a parsed value takes several times its
/// text; an array element of `0,` takes 2 bytes of text).
pub(super) const MAX_JSON_BYTES: usize = 1 << 20;
/// Most signals made from JSON fields, over all channels.
pub(super) const MAX_JSON_SIGNALS: usize = 4096;
/// Most distinct chunk compressions listed.
pub(super) const MAX_COMPRESSIONS: usize = 8;
/// The MCAP magic at both ends of a file.
pub(super) const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
/// Footer record: opcode, length, then summary start, summary offset start, CRC.
pub(super) const FOOTER_RECORD_BYTES: u64 = 1 + 8 + 8 + 8 + 4;

/// A little-endian cursor over a record body.
pub(super) struct Cursor<'a> {
    /// The record body.
    pub(super) bytes: &'a [u8],
    /// The next byte to read.
    pub(super) at: usize,
}

impl Cursor<'_> {
    /// The next `n` bytes, if the body has them.
    pub(super) fn take(&mut self, n: usize) -> Option<&[u8]> {
        let end = self.at.checked_add(n)?;
        let b = self.bytes.get(self.at..end)?;
        self.at = end;
        Some(b)
    }
    /// A little-endian u32.
    pub(super) fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }
    /// A little-endian u64.
    pub(super) fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    /// A u32-length-prefixed UTF-8 string.
    pub(super) fn string(&mut self) -> Option<String> {
        let n = self.u32()? as usize;
        String::from_utf8(self.take(n)?.to_vec()).ok()
    }
}

/// The record at `at` of a buffer: opcode, body, offset of the next; `None` when its
/// length runs past the buffer.
pub(super) fn split_record(buffer: &[u8], at: usize) -> Option<(u8, &[u8], usize)> {
    let header = buffer.get(at..at.checked_add(9)?)?;
    let length = u64::from_le_bytes(header[1..9].try_into().ok()?);
    let start = at + 9;
    let end = start.checked_add(usize::try_from(length).ok()?)?;
    Some((header[0], buffer.get(start..end)?, end))
}

/// How many message records a chunk's records hold.
pub(super) fn count_messages(records: &[u8]) -> u64 {
    let mut at = 0;
    let mut n = 0;
    while let Some((opcode, _, next)) = split_record(records, at) {
        n += u64::from(opcode == op::MESSAGE);
        at = next;
    }
    n
}
