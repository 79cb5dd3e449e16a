//! The summary section, read first from the file's end when it has one: the chunk
//! index (to resume after damage), the attachment and metadata indexes, the message count.

use super::reader::Reader;
use super::records::{split_record, FOOTER_RECORD_BYTES, MAGIC, MAX_RECORD_BYTES};
use super::stats::DamageKind;
use mcap::records::{op, Record};
use std::io::{Read, Seek, SeekFrom};

/// What the summary section said.
#[derive(Default)]
pub(super) struct SummaryIndex {
    /// Per chunk: file offset, length (bytes), first and last message time (ns); sorted.
    pub(super) chunk_offsets: Vec<(u64, u64, u64, u64)>,
    /// Per attachment: file offset and length, bytes.
    pub(super) attachments: Vec<(u64, u64)>,
    /// Per metadata record: file offset and length, bytes.
    pub(super) metadata: Vec<(u64, u64)>,
    /// Messages in the file, from the statistics record.
    pub(super) message_count: Option<u64>,
    /// Log time of the last message, ns.
    pub(super) message_end_ns: Option<u64>,
    /// Where the data section ends (the summary's start, or the footer's).
    pub(super) data_end: u64,
}

impl<R: Read + Seek> Reader<'_, '_, R> {
    /// Reads the footer and the summary section; `None` when the file has none (or it is
    /// unreadable: then noted as damage only if the data section is complete).
    pub(super) fn read_summary(&mut self) -> std::io::Result<Option<SummaryIndex>> {
        if self.size < 8 + FOOTER_RECORD_BYTES + 8 {
            return Ok(None);
        }
        let footer_at = self.size - 8 - FOOTER_RECORD_BYTES;
        let mut tail = [0u8; (FOOTER_RECORD_BYTES + 8) as usize];
        self.input.seek(SeekFrom::Start(footer_at))?;
        self.input.read_exact(&mut tail)?;
        if &tail[tail.len() - 8..] != MAGIC || tail[0] != op::FOOTER {
            return Ok(None);
        }
        let summary_start = u64::from_le_bytes(tail[9..17].try_into().unwrap_or_default());
        let mut index = SummaryIndex {
            data_end: footer_at,
            ..SummaryIndex::default()
        };
        if summary_start == 0 {
            self.stats.summary = "footer only";
            return Ok(Some(index));
        }
        if summary_start < 8
            || summary_start > footer_at
            || footer_at - summary_start > MAX_RECORD_BYTES
        {
            self.stats.summary = "damaged";
            self.damage(
                footer_at,
                DamageKind::Summary,
                "the footer points at no summary section",
                Some(0),
                None,
                None,
            );
            return Ok(Some(index));
        }
        index.data_end = summary_start;
        self.input.seek(SeekFrom::Start(summary_start))?;
        let mut section = vec![0u8; (footer_at - summary_start) as usize];
        self.input.read_exact(&mut section)?;
        let mut broken = false;
        let mut at = 0usize;
        while at < section.len() {
            let Some((opcode, body, next)) = split_record(&section, at) else {
                broken = true;
                break;
            };
            let record_at = summary_start + at as u64;
            at = next;
            if self.map_record_over_limit(record_at, opcode, body.len() as u64, Some(body)) {
                continue;
            }
            match super::records::parse_record(opcode, body) {
                Ok(Record::ChunkIndex(c)) => index.chunk_offsets.push((
                    c.chunk_start_offset,
                    c.chunk_length,
                    c.message_start_time,
                    c.message_end_time,
                )),
                Ok(Record::AttachmentIndex(a)) => index.attachments.push((a.offset, a.length)),
                Ok(Record::MetadataIndex(m)) => index.metadata.push((m.offset, m.length)),
                Ok(Record::Statistics(s)) => {
                    index.message_count = Some(s.message_count);
                    index.message_end_ns = Some(s.message_end_time);
                }
                Ok(Record::Schema { header, data }) => self.schema(record_at, header, &data),
                Ok(Record::Channel(c)) => self.channel(record_at, c),
                Ok(_) => {}
                Err(_) => broken = true,
            }
        }
        index.chunk_offsets.sort_unstable();
        self.stats.summary = if broken { "damaged" } else { "present" };
        if broken {
            self.damage(
                summary_start,
                DamageKind::Summary,
                "the summary section is damaged (its records are ignored past the damage)",
                Some(0),
                None,
                None,
            );
        }
        Ok(Some(index))
    }
}
