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
/// Longest metadata or channel record parsed, bytes: the mcap crate builds their maps
/// (a metadata record's entries, a channel's metadata) before anything can be
/// counted, at several times the bytes for many tiny entries, so the body is checked
/// first.
pub(super) const MAX_MAP_RECORD_BYTES: usize = MAX_METADATA_BYTES + MAX_TOPIC_BYTES + 1024;
/// Longest schema name or topic kept per channel for display, bytes; longer ones are
/// cut (see [`shown_name`]).
pub(super) const MAX_SHOWN_NAME_BYTES: usize = 256;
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

/// `name` as kept for display: whole when it is at most [`MAX_SHOWN_NAME_BYTES`],
/// else cut at a character boundary and marked with its length (`abc… (15728640
/// bytes)`).
pub(super) fn shown_name(name: &str) -> String {
    if name.len() <= MAX_SHOWN_NAME_BYTES {
        return name.to_owned();
    }
    let mut end = MAX_SHOWN_NAME_BYTES;
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    format!("{}… ({} bytes)", &name[..end], name.len())
}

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

/// `mcap::parse_record`, after checking that every length inside the body (strings,
/// maps, byte fields) fits in what is left of it. The mcap crate reserves a claimed
/// length before reading it, so a 68-byte channel record claiming a 2 GB topic would
/// ask the allocator for 2 GB (an abort where memory is not overcommitted); here it is
/// an error like any other malformed record.
pub(super) fn parse_record(opcode: u8, body: &[u8]) -> Result<mcap::records::Record<'_>, String> {
    if !lengths_fit(opcode, body) {
        return Err(format!(
            "a length inside the {}-byte record runs past its end",
            body.len()
        ));
    }
    mcap::parse_record(opcode, body).map_err(|e| e.to_string())
}

/// The fields of the records with lengths inside (the MCAP specification's layouts):
/// fixed-size fields by their size, then each length-prefixed field checked.
fn lengths_fit(opcode: u8, body: &[u8]) -> bool {
    let mut c = Cursor { bytes: body, at: 0 };
    let fits = |c: &mut Cursor, layout: &[Field]| -> Option<()> {
        for field in layout {
            match field {
                Field::Fixed(n) => {
                    c.take(*n)?;
                }
                Field::Str | Field::Bytes32 => {
                    let n = c.u32()? as usize;
                    c.take(n)?;
                }
                Field::Entries(size) => {
                    // A map or array of fixed-size entries read until its byte length
                    // is used up: a length that is not whole entries would make the
                    // parser read past it, out of step with these checks.
                    let n = c.u32()? as usize;
                    if n % size != 0 {
                        return None;
                    }
                    c.take(n)?;
                }
                Field::Bytes64 => {
                    let n = usize::try_from(c.u64()?).ok()?;
                    c.take(n)?;
                }
                Field::StringMap => {
                    let n = c.u32()? as usize;
                    let mut map = Cursor {
                        bytes: c.take(n)?,
                        at: 0,
                    };
                    while map.at < map.bytes.len() {
                        for _ in 0..2 {
                            let n = map.u32()? as usize;
                            map.take(n)?;
                        }
                    }
                }
            }
        }
        Some(())
    };
    use Field::*;
    let layout: &[Field] = match opcode {
        op::HEADER => &[Str, Str],
        op::SCHEMA => &[Fixed(2), Str, Str, Bytes32],
        op::CHANNEL => &[Fixed(4), Str, Str, StringMap],
        op::CHUNK => &[Fixed(24), Fixed(4), Str, Bytes64],
        op::MESSAGE_INDEX => &[Fixed(2), Entries(16)],
        op::CHUNK_INDEX => &[Fixed(32), Entries(10), Fixed(8), Str, Fixed(16)],
        op::ATTACHMENT => &[Fixed(16), Str, Str, Bytes64, Fixed(4)],
        op::ATTACHMENT_INDEX => &[Fixed(40), Str, Str],
        op::STATISTICS => &[Fixed(26), Fixed(16), Entries(10)],
        op::METADATA => &[Str, StringMap],
        op::METADATA_INDEX => &[Fixed(16), Str],
        _ => &[],
    };
    fits(&mut c, layout).is_some()
}

/// A field of a record body, for [`lengths_fit`].
enum Field {
    /// So many bytes.
    Fixed(usize),
    /// A u32-length-prefixed string.
    Str,
    /// A u32-length-prefixed byte field.
    Bytes32,
    /// A u32-byte-length map or array of entries of this many bytes (`u16 -> u64`:
    /// 10, `(u64, u64)`: 16).
    Entries(usize),
    /// A u64-length-prefixed byte field.
    Bytes64,
    /// A u32-byte-length map of u32-length-prefixed strings to strings.
    StringMap,
}
