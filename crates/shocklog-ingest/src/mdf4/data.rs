//! A data group's bytes: its DT, DZ and SD blocks found through DL lists and HL headers,
//! inflated where compressed (deflate and transposed deflate), and cut into records
//! (sorted: one record size; unsorted: a record id before each record, VLSD records with
//! their length), records spanning block boundaries joined.

use super::blocks::{Block, MdfBytes, HEADER_BYTES};
use std::collections::HashSet;

/// Most bytes one DZ block may inflate to: asammdf writes 4 MiB blocks, loggers less.
const MAX_DZ_BYTES: u64 = 256 << 20;
/// Deflate expands at most about 1032:1; a DZ block claiming more is lying.
const MAX_DEFLATE_RATIO: u64 = 1100;
/// Most bytes all DZ blocks of a file inflate to, per byte of the file (never less than
/// [`MIN_INFLATE_BUDGET`]): real logs compress 3 to 20:1.
pub(crate) const MAX_INFLATED_PER_FILE_BYTE: u64 = 64;
/// The inflate budget of a small file.
const MIN_INFLATE_BUDGET: u64 = 16 << 20;

/// What the data blocks of one file may still cost, and which were read.
pub(crate) struct DataBudget {
    /// Bytes the DZ blocks not yet inflated may inflate to, over the whole file.
    pub(crate) inflate_left: u64,
    /// DZ blocks inflated (the stats' count).
    pub(crate) compressed_blocks: u64,
    /// Every data block (and DL list block) reached from a data link so far: each is
    /// read once over all data groups, however many link it.
    pub(crate) listed: HashSet<u64>,
    /// A DZ block's inflated bytes, kept from block to block, so each block is not
    /// inflated into fresh (zeroed, page-faulted) memory.
    inflated: Vec<u8>,
}

impl DataBudget {
    pub(crate) fn for_file(file_bytes: usize) -> DataBudget {
        DataBudget {
            inflate_left: (file_bytes as u64)
                .saturating_mul(MAX_INFLATED_PER_FILE_BYTE)
                .max(MIN_INFLATE_BUDGET),
            compressed_blocks: 0,
            listed: HashSet::new(),
            inflated: Vec::new(),
        }
    }
}

/// The data blocks (DT, DZ, SD, RD) reached from a data link, in order: a DL list's
/// blocks, an HL header's DL list, or the one block linked. Damage is noted and ends
/// the list there. A block already in `listed` (linked by another data group before)
/// is noted and not read again.
pub(crate) fn data_blocks<'a>(
    mdf: &MdfBytes<'a>,
    link: u64,
    listed: &mut HashSet<u64>,
    damage: &mut Vec<String>,
) -> Vec<Block<'a>> {
    if link == 0 {
        return Vec::new();
    }
    let block = match mdf.block(link) {
        Ok(block) => block,
        Err(why) => {
            damage.push(why);
            return Vec::new();
        }
    };
    match &block.id {
        b"DT" | b"DZ" | b"SD" | b"RD" => {
            if !listed.insert(link) {
                damage.push(already_read(&block));
                return Vec::new();
            }
            vec![block]
        }
        b"HL" => {
            let first = block.link(0);
            match mdf.block(first) {
                Ok(dl) if &dl.id == b"DL" => list_blocks(mdf, first, listed, damage),
                Ok(other) => {
                    damage.push(format!(
                        "the HL block at byte {} links a {} block, not a DL list",
                        block.offset,
                        other.name()
                    ));
                    Vec::new()
                }
                Err(why) => {
                    damage.push(why);
                    Vec::new()
                }
            }
        }
        b"DL" => list_blocks(mdf, link, listed, damage),
        _ => {
            damage.push(format!(
                "byte {link}: a {} block where data (DT, DZ, DL, HL, SD) was expected",
                block.name()
            ));
            Vec::new()
        }
    }
}

/// A note for a data block linked again.
fn already_read(block: &Block<'_>) -> String {
    format!(
        "the {} block at byte {} is linked again (already read for another data group or list): read once",
        block.name(),
        block.offset
    )
}

/// The blocks of a DL list (each DL's links after the first), loops stopped, blocks in
/// `listed` (read already) skipped.
fn list_blocks<'a>(
    mdf: &MdfBytes<'a>,
    first: u64,
    listed: &mut HashSet<u64>,
    damage: &mut Vec<String>,
) -> Vec<Block<'a>> {
    let mut blocks = Vec::new();
    for dl in mdf.chain_once(first, b"DL", 0, listed, damage) {
        for index in 1..dl.link_count() {
            let at = dl.link(index);
            if at == 0 {
                continue;
            }
            match mdf.block(at) {
                Ok(block) if matches!(&block.id, b"DT" | b"DZ" | b"SD" | b"RD") => {
                    if listed.insert(at) {
                        blocks.push(block)
                    } else {
                        damage.push(already_read(&block));
                    }
                }
                Ok(block) => damage.push(format!(
                    "the DL block at byte {} lists a {} block at byte {at}, not data",
                    dl.offset,
                    block.name()
                )),
                Err(why) => damage.push(why),
            }
        }
    }
    blocks
}

/// The bytes of one data block: a DT/SD as it is (to the end of the file when its length
/// runs past it), a DZ inflated (within the file's `budget`). When `to_end` (the last
/// block of an unfinalised file, whose length the logger never wrote) up to the next
/// block known after it (noted), else to the end of the file. `None` (and a note) when
/// unreadable. A DZ block's bytes live in `budget`'s buffer until the next block.
pub(crate) fn block_bytes<'x, 'a: 'x>(
    mdf: &MdfBytes<'a>,
    block: &Block<'a>,
    to_end: bool,
    damage: &mut Vec<String>,
    budget: &'x mut DataBudget,
) -> Option<BlockBytes<'x>> {
    if &block.id == b"DZ" {
        budget.compressed_blocks += 1;
        return match inflate(block, budget) {
            Ok(bytes) => Some(bytes),
            Err(why) => {
                damage.push(why);
                None
            }
        };
    }
    if to_end && block.link_count() == 0 {
        let start = (block.offset as usize).saturating_add(HEADER_BYTES);
        let end = match mdf.next_known_after(block.offset) {
            Some(next) => {
                damage.push(format!(
                    "the last DT block (byte {}) of the unfinalised file has no length: read up to the next block, at byte {next}",
                    block.offset
                ));
                usize::try_from(next).unwrap_or(usize::MAX)
            }
            None => mdf.bytes.len(),
        };
        return mdf.bytes.get(start..end.max(start)).map(BlockBytes::Plain);
    }
    if block.cut {
        damage.push(format!(
            "the {} block at byte {} runs past the end of the file: read up to the end",
            block.name(),
            block.offset
        ));
    }
    Some(BlockBytes::Plain(block.data))
}

/// Records put back from transposed storage per chunk: a few hundred CAN records, so
/// they are still in cache when read (putting a whole 4 MiB block back first cost 17 %
/// of reading a CANedge-style file, most of it memory traffic).
const CHUNK_BYTES: usize = 256 << 10;

/// A data block's bytes, as stored or transposed.
pub(crate) enum BlockBytes<'x> {
    Plain(&'x [u8]),
    /// Transposed deflate's inflated bytes: `columns`-byte records stored column by
    /// column (byte 0 of every record, then byte 1, ...), then the rest as is.
    Transposed {
        stored: &'x [u8],
        columns: usize,
    },
}

impl BlockBytes<'_> {
    /// Hands the block's bytes to `bytes` in order, transposed records put back into
    /// `chunk` (reused) a chunk at a time.
    pub(crate) fn feed(&self, chunk: &mut Vec<u8>, bytes: &mut dyn FnMut(&[u8])) {
        self.feed_in(CHUNK_BYTES, chunk, bytes)
    }

    fn feed_in(&self, chunk_bytes: usize, chunk: &mut Vec<u8>, bytes: &mut dyn FnMut(&[u8])) {
        let (stored, columns) = match *self {
            BlockBytes::Plain(plain) => return bytes(plain),
            BlockBytes::Transposed { stored, columns } => (stored, columns.max(1)),
        };
        let rows = stored.len() / columns;
        if rows < 2 {
            // No record or one: stored as it was (a hostile column count can be 2^32).
            return bytes(stored);
        }
        // Whole 8-row tiles per chunk; records wider than a chunk put back all at once
        // (no more bytes than the block's).
        let per_chunk = match chunk_bytes / columns / 8 * 8 {
            0 => rows,
            n => n,
        };
        let mut first = 0;
        while first < rows {
            let count = per_chunk.min(rows - first);
            let length = count * columns;
            if chunk.len() < length {
                chunk.resize(length, 0);
            }
            untranspose_rows(stored, columns, first, &mut chunk[..length]);
            bytes(&chunk[..length]);
            first += count;
        }
        let rest = &stored[rows * columns..];
        if !rest.is_empty() {
            bytes(rest);
        }
    }
}

/// A DZ block's original bytes: deflate (zlib stream) or transposed deflate, checked
/// against the original length it declares and taken from `budget.inflate_left`;
/// inflated into `budget`'s buffers.
fn inflate<'x>(block: &Block<'_>, budget: &'x mut DataBudget) -> Result<BlockBytes<'x>, String> {
    let inflate_left = &mut budget.inflate_left;
    let at = block.offset;
    let zip_type = block.u8_at(2);
    let columns = u64::from(block.u32_at(4));
    let original = block.u64_at(8);
    let compressed = block.u64_at(16);
    let payload = block
        .data
        .get(24..)
        .and_then(|rest| rest.get(..usize::try_from(compressed).ok()?));
    let Some(payload) = payload else {
        return Err(format!(
            "the DZ block at byte {at} declares {compressed} compressed bytes; the file holds fewer"
        ));
    };
    let bound = (compressed.saturating_mul(MAX_DEFLATE_RATIO) + 1024).min(MAX_DZ_BYTES);
    if original > bound {
        return Err(format!(
            "the DZ block at byte {at} declares {original} bytes inflated from {compressed} (at most {bound} read)"
        ));
    }
    if original > *inflate_left {
        return Err(format!(
            "the DZ block at byte {at} declares {original} bytes inflated, more than the {inflate_left} left of the file's budget ({MAX_INFLATED_PER_FILE_BYTE}x its size, at least {MIN_INFLATE_BUDGET}): skipped"
        ));
    }
    *inflate_left -= original;
    if zip_type > 1 {
        return Err(format!(
            "the DZ block at byte {at} has compression {zip_type}; expected 0 (deflate) or 1 (transposed deflate)"
        ));
    }
    let original = original as usize;
    // Only growth is zeroed: a buffer as long as the last block's is written over as is.
    let out = &mut budget.inflated;
    if out.len() < original {
        out.resize(original, 0);
    }
    let out = &mut out[..original];
    let mut inflater = flate2::Decompress::new(true);
    let status = inflater.decompress(payload, out, flate2::FlushDecompress::Finish);
    let inflated = inflater.total_out();
    match status {
        Ok(flate2::Status::StreamEnd) if inflated == original as u64 => {}
        Ok(_) | Err(_) => {
            return Err(format!(
                "the DZ block at byte {at} does not inflate to the {original} bytes it declares ({inflated} inflated{})",
                status.err().map(|e| format!(": {e}")).unwrap_or_default()
            ))
        }
    }
    let stored = &budget.inflated[..original];
    if zip_type == 1 && columns > 1 {
        let columns = usize::try_from(columns).unwrap_or(usize::MAX);
        return Ok(BlockBytes::Transposed { stored, columns });
    }
    Ok(BlockBytes::Plain(stored))
}

/// Puts records `first..` of transposed storage (`rows` records of `columns` bytes, see
/// [`BlockBytes::Transposed`]) back into `out`, as many as it holds.
fn untranspose_rows(stored: &[u8], columns: usize, first: usize, out: &mut [u8]) {
    let rows = stored.len() / columns;
    let count = out.len() / columns;
    // In tiles of 8 records by 8 columns: eight 8-byte words read (8 records' bytes of
    // one column each), transposed in registers and written as 8 bytes into each of 8
    // records (byte by byte in tiles of 256 records it was 11 % of reading a file).
    let whole_rows = count - count % 8;
    let whole_columns = columns - columns % 8;
    for column in (0..whole_columns).step_by(8) {
        for row in (0..whole_rows).step_by(8) {
            let mut words = [0u64; 8];
            for (k, word) in words.iter_mut().enumerate() {
                let at = (column + k) * rows + first + row;
                let mut bytes = [0u8; 8];
                bytes.copy_from_slice(&stored[at..at + 8]);
                *word = u64::from_le_bytes(bytes);
            }
            for (k, word) in transpose8x8(words).iter().enumerate() {
                let at = (row + k) * columns + column;
                out[at..at + 8].copy_from_slice(&word.to_le_bytes());
            }
        }
    }
    // The columns and records outside whole tiles, a column at a time.
    let mut bytewise = |records: std::ops::Range<usize>, columns_from: usize| {
        for column in columns_from..columns {
            let at = column * rows + first;
            let bytes = &stored[at + records.start..at + records.end];
            let written =
                out[records.start * columns..records.end * columns].chunks_exact_mut(columns);
            for (record, &byte) in written.zip(bytes) {
                record[column] = byte;
            }
        }
    };
    bytewise(0..whole_rows, whole_columns);
    bytewise(whole_rows..count, 0);
}

/// An 8x8 byte matrix transposed: byte `j` of word `i` becomes byte `i` of word `j`
/// (three rounds of swapping 4x4, 2x2 and 1x1 blocks of bytes).
fn transpose8x8(mut m: [u64; 8]) -> [u64; 8] {
    // Swap the 4-byte halves between words i and i+4: the low half of word i+4 goes to
    // the high half of word i.
    for i in 0..4 {
        let (a, b) = (m[i], m[i + 4]);
        m[i] = (a & 0x0000_0000_FFFF_FFFF) | (b << 32);
        m[i + 4] = (a >> 32) | (b & 0xFFFF_FFFF_0000_0000);
    }
    for i in [0, 1, 4, 5] {
        let (a, b) = (m[i], m[i + 2]);
        m[i] = (a & 0x0000_FFFF_0000_FFFF) | ((b & 0x0000_FFFF_0000_FFFF) << 16);
        m[i + 2] = ((a >> 16) & 0x0000_FFFF_0000_FFFF) | (b & 0xFFFF_0000_FFFF_0000);
    }
    for i in [0, 2, 4, 6] {
        let (a, b) = (m[i], m[i + 1]);
        m[i] = (a & 0x00FF_00FF_00FF_00FF) | ((b & 0x00FF_00FF_00FF_00FF) << 8);
        m[i + 1] = ((a >> 8) & 0x00FF_00FF_00FF_00FF) | (b & 0xFF00_FF00_FF00_FF00);
    }
    m
}

/// How the records of a data group are laid out.
pub(crate) struct RecordLayout {
    /// Bytes of the record id before each record: 0 (sorted), 1, 2, 4 or 8.
    pub(crate) id_bytes: usize,
    /// Per channel group: its record id and what follows it.
    pub(crate) groups: Vec<(u64, RecordSize)>,
}

/// What a record of a channel group holds after its id.
#[derive(Clone, Copy)]
pub(crate) enum RecordSize {
    /// Data and invalidation bytes, fixed.
    Fixed(usize),
    /// A VLSD record: a 4-byte length, then that many bytes.
    Vlsd,
}

/// Where a record starting at a buffer ends.
enum Need {
    /// The record is this many bytes; it belongs to this channel group, its content
    /// starts after `skip` bytes (the record id).
    Whole {
        bytes: usize,
        group: usize,
        skip: usize,
    },
    /// At least this many bytes are needed to tell.
    AtLeast(usize),
}

impl RecordLayout {
    fn need(&self, buffer: &[u8]) -> Result<Need, u64> {
        if self.id_bytes == 0 {
            return Ok(match self.groups.first() {
                Some((_, RecordSize::Fixed(n))) => Need::Whole {
                    bytes: *n,
                    group: 0,
                    skip: 0,
                },
                _ if buffer.len() < 4 => Need::AtLeast(4),
                _ => Need::Whole {
                    bytes: 4 + u32::from_le_bytes([buffer[0], buffer[1], buffer[2], buffer[3]])
                        as usize,
                    group: 0,
                    skip: 0,
                },
            });
        }
        let id_bytes = self.id_bytes;
        if buffer.len() < id_bytes {
            return Ok(Need::AtLeast(id_bytes));
        }
        let mut id = [0u8; 8];
        id[..id_bytes].copy_from_slice(&buffer[..id_bytes]);
        let id = u64::from_le_bytes(id);
        let group = self
            .groups
            .iter()
            .position(|(record_id, _)| *record_id == id)
            .ok_or(id)?;
        Ok(match self.groups[group].1 {
            RecordSize::Fixed(n) => Need::Whole {
                bytes: id_bytes + n,
                group,
                skip: id_bytes,
            },
            RecordSize::Vlsd if buffer.len() < id_bytes + 4 => Need::AtLeast(id_bytes + 4),
            RecordSize::Vlsd => {
                let length = &buffer[id_bytes..id_bytes + 4];
                Need::Whole {
                    bytes: id_bytes
                        + 4
                        + u32::from_le_bytes([length[0], length[1], length[2], length[3]]) as usize,
                    group,
                    skip: id_bytes,
                }
            }
        })
    }
}

/// Cuts a stream of data-block bytes into records, joining records that span blocks.
pub(crate) struct RecordSplitter<'l> {
    layout: &'l RecordLayout,
    carry: Vec<u8>,
    /// Set when a record id unknown to the group was met: the rest is unreadable.
    pub(crate) lost_at: Option<u64>,
}

impl<'l> RecordSplitter<'l> {
    pub(crate) fn new(layout: &'l RecordLayout) -> RecordSplitter<'l> {
        RecordSplitter {
            layout,
            carry: Vec::new(),
            lost_at: None,
        }
    }

    /// Hands every whole record in `bytes` (with any carried over) to `record` as
    /// (channel group index, content without the record id); keeps a cut one.
    pub(crate) fn feed(&mut self, bytes: &[u8], record: &mut dyn FnMut(usize, &[u8])) {
        if self.lost_at.is_some() {
            return;
        }
        let mut at = 0;
        while !self.carry.is_empty() {
            match self.layout.need(&self.carry) {
                Err(id) => {
                    self.lost_at = Some(id);
                    return;
                }
                Ok(Need::Whole {
                    bytes: n,
                    group,
                    skip,
                }) if self.carry.len() >= n => {
                    record(group, &self.carry[skip..n]);
                    self.carry.clear();
                }
                Ok(Need::Whole { bytes: n, .. }) | Ok(Need::AtLeast(n)) => {
                    let take = (n - self.carry.len()).min(bytes.len() - at);
                    if take == 0 {
                        return;
                    }
                    self.carry.extend_from_slice(&bytes[at..at + take]);
                    at += take;
                }
            }
        }
        while at < bytes.len() {
            let rest = &bytes[at..];
            match self.layout.need(rest) {
                Err(id) => {
                    self.lost_at = Some(id);
                    return;
                }
                Ok(Need::Whole {
                    bytes: n,
                    group,
                    skip,
                }) if n <= rest.len() && n > 0 => {
                    record(group, &rest[skip..n]);
                    at += n;
                }
                Ok(Need::Whole { bytes: 0, .. }) => return,
                Ok(_) => {
                    self.carry.extend_from_slice(rest);
                    return;
                }
            }
        }
    }

    /// Bytes of a record cut by the end of the data.
    pub(crate) fn leftover_bytes(&self) -> usize {
        self.carry.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every byte `feed_in` hands over, in order.
    fn fed(bytes: &BlockBytes<'_>, chunk_bytes: usize, chunk: &mut Vec<u8>) -> Vec<u8> {
        let mut out = Vec::new();
        bytes.feed_in(chunk_bytes, chunk, &mut |b| out.extend_from_slice(b));
        out
    }

    #[test]
    fn transposed_bytes_are_put_back_record_by_record() {
        // Three 2-byte records [1 2] [3 4] [5 6] stored column-wise, plus 1 trailing byte.
        let stored = [1, 3, 5, 2, 4, 6, 9];
        let mut chunk = Vec::new();
        let two = BlockBytes::Transposed {
            stored: &stored,
            columns: 2,
        };
        assert_eq!(fed(&two, CHUNK_BYTES, &mut chunk), [1, 2, 3, 4, 5, 6, 9]);
        // More columns than bytes: nothing was transposed (and no 2^32-column loop).
        let wide = BlockBytes::Transposed {
            stored: &stored,
            columns: u32::MAX as usize,
        };
        assert_eq!(fed(&wide, CHUNK_BYTES, &mut chunk), stored);
    }

    #[test]
    fn whole_tiles_and_the_rows_and_columns_past_them_are_put_back_in_chunks() {
        // 21 records of 19 bytes (tiles of 8x8, 5 records and 3 columns past them) and
        // 4 trailing bytes; in one chunk, in chunks of 8 records (8, 8, 5), and with a
        // chunk smaller than 8 records (all at once), into a buffer left longer.
        let (rows, columns) = (21, 19);
        let records: Vec<u8> = (0..rows * columns).map(|i| (i * 7 % 251) as u8).collect();
        let mut stored = vec![0; rows * columns];
        for r in 0..rows {
            for c in 0..columns {
                stored[c * rows + r] = records[r * columns + c];
            }
        }
        stored.extend_from_slice(&[1, 2, 3, 4]);
        let mut expected = records.clone();
        expected.extend_from_slice(&[1, 2, 3, 4]);
        let block = BlockBytes::Transposed {
            stored: &stored,
            columns,
        };
        for chunk_bytes in [CHUNK_BYTES, 8 * columns, 8 * columns + 5, 7 * columns] {
            let mut chunk = vec![0xAA; 1000];
            assert_eq!(
                fed(&block, chunk_bytes, &mut chunk),
                expected,
                "{chunk_bytes}"
            );
        }
    }

    #[test]
    fn an_8x8_byte_matrix_is_transposed() {
        let m: [u64; 8] =
            std::array::from_fn(|i| u64::from_le_bytes(std::array::from_fn(|j| (i * 8 + j) as u8)));
        let t = transpose8x8(m);
        for (j, word) in t.iter().enumerate() {
            assert_eq!(
                word.to_le_bytes(),
                std::array::from_fn(|i| (i * 8 + j) as u8)
            );
        }
    }

    #[test]
    fn records_spanning_blocks_are_joined_and_a_cut_one_is_left_over() {
        let layout = RecordLayout {
            id_bytes: 1,
            groups: vec![(1, RecordSize::Fixed(3)), (2, RecordSize::Vlsd)],
        };
        let mut splitter = RecordSplitter::new(&layout);
        let mut seen = Vec::new();
        let mut record = |group: usize, bytes: &[u8]| seen.push((group, bytes.to_vec()));
        // id 1 + 3 bytes, id 2 + len 2 + 2 bytes (split across feeds), id 1 cut.
        splitter.feed(&[1, 10, 11, 12, 2, 2, 0], &mut record);
        splitter.feed(&[0, 0, 7], &mut record);
        splitter.feed(&[8, 1, 5], &mut record);
        assert_eq!(
            seen,
            vec![(0, vec![10, 11, 12]), (1, vec![2, 0, 0, 0, 7, 8])]
        );
        assert_eq!(splitter.leftover_bytes(), 2);
        // An unknown record id ends the group.
        splitter.feed(&[6, 9, 3], &mut |_, _| {});
        assert_eq!(splitter.lost_at, Some(3));
    }
}
