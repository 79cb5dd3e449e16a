//! Chunk records: decompressed one at a time into a reused buffer (memory follows the
//! largest chunk, never the file), checked against their size and CRC, split into records.

use super::reader::Reader;
use super::records::{count_messages, split_record, Cursor, MAX_CHUNK_BYTES, MAX_COMPRESSIONS};
use super::stats::DamageKind;
use mcap::records::op;
use std::io::{Read, Seek};

impl<R: Read + Seek> Reader<'_, '_, R> {
    /// A chunk record in `self.record`; `cut` when only its start is there.
    pub(super) fn chunk_record(&mut self, at: u64, cut: bool) {
        let body = std::mem::take(&mut self.record);
        self.chunk_body(at, &body, cut);
        self.record = body;
    }

    /// A chunk record's body at file offset `at`: header, decompression, checks, then
    /// its records one by one.
    fn chunk_body(&mut self, at: u64, body: &[u8], cut: bool) {
        let mut cursor = Cursor { bytes: body, at: 0 };
        let (
            Some(start),
            Some(end),
            Some(claimed),
            Some(crc),
            Some(compression),
            Some(records_len),
        ) = (
            cursor.u64(),
            cursor.u64(),
            cursor.u64(),
            cursor.u32(),
            cursor.string(),
            cursor.u64(),
        )
        else {
            if !cut {
                self.damage(
                    at,
                    DamageKind::Chunk,
                    "unreadable chunk header",
                    None,
                    None,
                    None,
                );
            }
            return;
        };
        self.stats.chunks += 1;
        if self.stats.compressions.len() < MAX_COMPRESSIONS
            && !self.stats.compressions.contains(&compression)
        {
            self.stats.compressions.push(compression.clone());
        }
        let compressed = &body[cursor.at..];
        let compressed = if (records_len as u128) <= compressed.len() as u128 {
            &compressed[..records_len as usize]
        } else if cut {
            compressed
        } else {
            self.damage(
                at,
                DamageKind::Chunk,
                format!("chunk records length {records_len} exceeds its record"),
                None,
                Some(start),
                Some(end),
            );
            return;
        };
        if claimed > MAX_CHUNK_BYTES {
            self.damage(at, DamageKind::Limit, format!("chunk claims {claimed} uncompressed bytes, over the {MAX_CHUNK_BYTES}-byte limit: skipped"), None, Some(start), Some(end));
            return;
        }
        let mut chunk = std::mem::take(&mut self.chunk);
        chunk.clear();
        let decompressed = decompress(&compression, compressed, claimed, &mut chunk);
        let mut complete = true;
        match decompressed {
            Ok(()) => {}
            // A cut chunk's stream ends early by nature; the cut itself is the damage.
            Err(_) if cut => complete = false,
            Err(reason) => {
                if chunk.is_empty() {
                    self.damage(
                        at,
                        DamageKind::Chunk,
                        format!("chunk ({compression}): {reason}"),
                        None,
                        Some(start),
                        Some(end),
                    );
                    self.chunk = chunk;
                    return;
                }
                complete = false;
                self.damage(at, DamageKind::Chunk, format!("chunk ({compression}): {reason}; the complete records before the fault are kept"), None, Some(start), Some(end));
            }
        }
        if complete && chunk.len() as u64 != claimed {
            self.damage(
                at,
                DamageKind::Chunk,
                format!(
                    "chunk decompressed to {} bytes, its header says {claimed}",
                    chunk.len()
                ),
                None,
                Some(start),
                Some(end),
            );
        } else if complete && crc != 0 && crc32fast::hash(&chunk) != crc {
            let lost = count_messages(&chunk);
            self.damage(
                at,
                DamageKind::ChunkCrc,
                format!("chunk CRC mismatch (expected {crc:08X}): its messages are dropped"),
                Some(lost),
                Some(start),
                Some(end),
            );
            self.chunk = chunk;
            return;
        }
        let mut inner = 0usize;
        while inner < chunk.len() {
            let Some((opcode, record, next)) = split_record(&chunk, inner) else {
                if complete {
                    self.damage(
                        at,
                        DamageKind::Chunk,
                        format!("chunk records broken at byte {inner} of {}", chunk.len()),
                        None,
                        self.last_log_time,
                        Some(end),
                    );
                }
                break;
            };
            inner = next;
            match opcode {
                op::MESSAGE => self.message(record),
                op::SCHEMA | op::CHANNEL => self.top_level(at, opcode, record),
                _ => {}
            }
        }
        self.chunk = chunk;
    }
}

/// Decompresses a chunk's records into `out` (cleared), at most `claimed` bytes; on
/// error `out` holds what came out before it.
pub(super) fn decompress(
    compression: &str,
    input: &[u8],
    claimed: u64,
    out: &mut Vec<u8>,
) -> Result<(), String> {
    let limit = claimed.min(MAX_CHUNK_BYTES);
    let result = match compression {
        "" => {
            out.extend_from_slice(&input[..input.len().min(limit as usize)]);
            Ok(())
        }
        "zstd" => zstd::stream::read::Decoder::with_buffer(input)
            .map_err(|e| e.to_string())
            .and_then(|d| read_limited(d, limit, out)),
        "lz4" => lz4::Decoder::new(input)
            .map_err(|e| e.to_string())
            .and_then(|d| read_limited(d, limit, out)),
        other => {
            return Err(format!(
                "unsupported compression `{other}`: the chunk is skipped"
            ))
        }
    };
    result.map_err(|e| format!("decompression failed: {e}"))
}

fn read_limited(decoder: impl Read, limit: u64, out: &mut Vec<u8>) -> Result<(), String> {
    // Grows with the data actually produced, never with the claim.
    decoder
        .take(limit)
        .read_to_end(out)
        .map(|_| ())
        .map_err(|e| e.to_string())
}
