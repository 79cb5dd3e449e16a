//! A data group's bytes: its DT, DZ and SD blocks found through DL lists and HL headers,
//! inflated where compressed (deflate and transposed deflate), and cut into records
//! (sorted: one record size; unsorted: a record id before each record, VLSD records with
//! their length), records spanning block boundaries joined.

use super::blocks::{Block, MdfBytes, HEADER_BYTES};
use std::borrow::Cow;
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
}

impl DataBudget {
    pub(crate) fn for_file(file_bytes: usize) -> DataBudget {
        DataBudget {
            inflate_left: (file_bytes as u64)
                .saturating_mul(MAX_INFLATED_PER_FILE_BYTE)
                .max(MIN_INFLATE_BUDGET),
            compressed_blocks: 0,
            listed: HashSet::new(),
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
/// unreadable.
pub(crate) fn block_bytes<'a>(
    mdf: &MdfBytes<'a>,
    block: &Block<'a>,
    to_end: bool,
    damage: &mut Vec<String>,
    budget: &mut DataBudget,
) -> Option<Cow<'a, [u8]>> {
    if &block.id == b"DZ" {
        budget.compressed_blocks += 1;
        return match inflate(block, &mut budget.inflate_left) {
            Ok(bytes) => Some(Cow::Owned(bytes)),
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
        return mdf.bytes.get(start..end.max(start)).map(Cow::Borrowed);
    }
    if block.cut {
        damage.push(format!(
            "the {} block at byte {} runs past the end of the file: read up to the end",
            block.name(),
            block.offset
        ));
    }
    Some(Cow::Borrowed(block.data))
}

/// A DZ block's original bytes: deflate (zlib stream) or transposed deflate, checked
/// against the original length it declares and taken from `inflate_left`.
fn inflate(block: &Block<'_>, inflate_left: &mut u64) -> Result<Vec<u8>, String> {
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
    let mut out = Vec::with_capacity(original as usize);
    let mut inflater = flate2::Decompress::new(true);
    let status = inflater.decompress_vec(payload, &mut out, flate2::FlushDecompress::Finish);
    match status {
        Ok(flate2::Status::StreamEnd) if out.len() as u64 == original => {}
        Ok(_) | Err(_) => {
            return Err(format!(
                "the DZ block at byte {at} does not inflate to the {original} bytes it declares ({} inflated{})",
                out.len(),
                status.err().map(|e| format!(": {e}")).unwrap_or_default()
            ))
        }
    }
    if zip_type == 1 && columns > 1 {
        out = untranspose(&out, columns as usize);
    }
    Ok(out)
}

/// Undoes the transposition of transposed deflate: the first `rows * columns` bytes were
/// stored column by column (byte 0 of every record, then byte 1, ...), the rest as is.
fn untranspose(stored: &[u8], columns: usize) -> Vec<u8> {
    let rows = stored.len() / columns;
    if rows < 2 {
        // No record or one: stored as it was (a hostile column count can be 2^32).
        return stored.to_vec();
    }
    let mut out = vec![0; stored.len()];
    // In tiles of rows, so the records written stay in cache while every column's
    // bytes are scattered into them (column by column over the whole block was 60 % of
    // reading a transposed CANedge-style file).
    const TILE_ROWS: usize = 256;
    for (tile, records) in out[..rows * columns]
        .chunks_mut(TILE_ROWS * columns)
        .enumerate()
    {
        let first = tile * TILE_ROWS;
        let count = records.len() / columns;
        for column in 0..columns {
            let from = &stored[column * rows + first..column * rows + first + count];
            for (record, &byte) in records.chunks_exact_mut(columns).zip(from) {
                record[column] = byte;
            }
        }
    }
    out[rows * columns..].copy_from_slice(&stored[rows * columns..]);
    out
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

    #[test]
    fn transposed_bytes_are_put_back_record_by_record() {
        // Three 2-byte records [1 2] [3 4] [5 6] stored column-wise, plus 1 trailing byte.
        let stored = [1, 3, 5, 2, 4, 6, 9];
        assert_eq!(untranspose(&stored, 2), vec![1, 2, 3, 4, 5, 6, 9]);
        // More columns than bytes: nothing was transposed (and no 2^32-column loop).
        assert_eq!(untranspose(&stored, u32::MAX as usize), stored.to_vec());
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
