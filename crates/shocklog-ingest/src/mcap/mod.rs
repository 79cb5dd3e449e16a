//! MCAP ingest: shocklog's raw-frame channel and ROS 2 CAN frames decoded through the
//! DBC, JSON channels whose numeric fields become signals, attachments and metadata.
//!
//! The file is read record by record (the `mcap` crate parses the records and writes
//! files, see [`writer`]); chunks are decompressed one at a time into a reused buffer, so
//! memory follows the largest chunk, never the file. The summary, when the file has one,
//! gives the expected message count and the chunk index; damage (a cut, a length past the
//! end, a CRC mismatch, a chunk claiming an absurd size) is recorded with what it cost and
//! reading goes on with the next chunk the index knows, or stops with everything before.
//!
//! One job per module: `reader` walks the records, `summary` reads the index at the
//! end, `chunk` decompresses and checks chunks, `channels` and `json` turn messages into
//! frames and signals, `attachments` keeps the useful files, `records` frames bytes,
//! `stats` says what was found ([`McapStats`]); `codec` holds the CAN payload layouts,
//! shared with the [`writer`].

mod attachments;
mod channels;
mod chunk;
pub(crate) mod codec;
mod json;
mod reader;
mod records;
mod stats;
mod summary;
pub mod writer;

pub use stats::{
    attached, AttachmentInfo, ChannelStats, Damage, DamageKind, McapStats, MetadataInfo,
    MoreDamage, DAMAGE_PER_KIND,
};

use crate::sink::FrameSink;
use crate::stats::Ingest;
use reader::Reader;
use std::io::{Read, Seek};

/// Reads a whole MCAP file (any `Read + Seek` of `size` bytes) into `sink`. Damage is
/// recorded in `stats.mcap`, never an error; `Err` only for I/O failures.
pub(crate) fn read<R: Read + Seek>(
    input: R,
    size: u64,
    sink: FrameSink<'_>,
    progress: &mut dyn FnMut(u64),
) -> std::io::Result<Ingest> {
    let mut reader = Reader::new(input, size, sink, progress, false);
    reader.run()?;
    Ok(reader.finish())
}

/// The attachments and metadata of an MCAP file, from its summary when it has one, else
/// from a pass that skips the chunks.
pub fn catalog<R: Read + Seek>(input: R, size: u64) -> std::io::Result<McapStats> {
    let mut progress = |_| {};
    let mut reader = Reader::new(input, size, FrameSink::new(None), &mut progress, true);
    reader.run()?;
    Ok(reader.stats)
}

#[cfg(test)]
mod tests;
