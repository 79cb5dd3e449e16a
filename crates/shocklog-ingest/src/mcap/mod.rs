//! MCAP ingest: shocklog's raw-frame channel and ROS 2 CAN frames decoded through the
//! DBC, JSON channels whose numeric fields become signals, attachments and metadata.
//!
//! The file is read record by record (the `mcap` crate parses the records and writes
//! files, see [`writer`]); chunks are decompressed one at a time into a reused buffer, so
//! memory follows the largest chunk, never the file. The summary, when the file has one,
//! gives the expected message count and the chunk index; damage (a cut, a length past the
//! end, a CRC mismatch, a chunk claiming an absurd size) is recorded with what it cost and
//! reading goes on with the next chunk the index knows, or stops with everything before.

pub mod codec;
pub mod writer;

use super::dbc::Dbc;
use super::table::{format_seconds, SignalData};
use super::{FrameSink, Ingest, LogFormat};
use codec::RosFrame;
use mcap::records::{op, Record};
use serde::Serialize;
use std::collections::{BTreeMap, HashMap};
use std::io::{Read, Seek, SeekFrom};

/// Largest record read into memory (a chunk or an attachment), bytes.
pub const MAX_RECORD_BYTES: u64 = 256 << 20;
/// Largest decompressed chunk, bytes.
pub const MAX_CHUNK_BYTES: u64 = 256 << 20;
/// Largest attachment kept in memory (DBC, vehicle file, dyno CSV), bytes.
pub const MAX_KEPT_ATTACHMENT_BYTES: u64 = 16 << 20;
/// Examples of bad payloads and damage kept.
const EXAMPLES: usize = 10;

const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
/// Footer record: opcode, length, then summary start, summary offset start, CRC.
const FOOTER_RECORD_BYTES: u64 = 1 + 8 + 8 + 8 + 4;

/// What an MCAP file held and what could not be read.
#[derive(Clone, Debug, Default, Serialize)]
pub struct McapStats {
    pub messages: u64,
    /// From the summary's statistics record, when the file has one.
    pub expected_messages: Option<u64>,
    pub chunks: u64,
    pub compressions: Vec<String>,
    pub summary: &'static str,
    pub profile: String,
    pub library: String,
    pub channels: Vec<ChannelStats>,
    pub attachments: Vec<AttachmentInfo>,
    pub metadata: Vec<MetadataInfo>,
    /// Damage to the file: each with what it cost.
    pub damage: Vec<Damage>,
    /// Messages whose payload could not be decoded (each channel also counts its own).
    pub bad_payloads: u64,
    pub bad_payload_examples: Vec<String>,
    /// Messages on skipped channels (unknown schema or encoding).
    pub skipped_messages: u64,
}

impl McapStats {
    /// Messages lost to damage, where known.
    pub fn lost_messages(&self) -> Option<u64> {
        match self.expected_messages {
            Some(expected) => Some(expected.saturating_sub(self.messages)),
            None => self
                .damage
                .iter()
                .map(|d| d.lost_messages)
                .try_fold(0u64, |sum, lost| lost.map(|n| sum + n)),
        }
    }

    /// Whether part of the file could not be read (exit code 3).
    pub fn is_damaged(&self) -> bool {
        !self.damage.is_empty() || self.bad_payloads > 0
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct ChannelStats {
    pub id: u16,
    pub topic: String,
    pub message_encoding: String,
    pub schema: String,
    /// How it is read: `raw frames`, `ROS 2 can_msgs/Frame`, `JSON`, or why it is skipped.
    pub read_as: String,
    pub skipped: bool,
    pub messages: u64,
    pub bad_payloads: u64,
}

#[derive(Clone, Debug, Serialize)]
pub struct AttachmentInfo {
    pub name: String,
    pub media_type: String,
    pub bytes: u64,
    pub log_time_ns: u64,
    /// The content, for small attachments (DBC, vehicle, dyno CSV).
    #[serde(skip)]
    pub data: Option<Vec<u8>>,
}

#[derive(Clone, Debug, Serialize)]
pub struct MetadataInfo {
    pub name: String,
    pub entries: BTreeMap<String, String>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Damage {
    /// File offset of the damaged record.
    pub offset: u64,
    pub what: String,
    /// Messages lost here, where known (a CRC-failed chunk can still be counted).
    pub lost_messages: Option<u64>,
    /// Log time range lost, ns, where known.
    pub lost_from_ns: Option<u64>,
    pub lost_to_ns: Option<u64>,
}

impl Damage {
    /// One line for a warning.
    pub fn describe(&self) -> String {
        let mut s = format!("byte {}: {}", self.offset, self.what);
        if let Some(n) = self.lost_messages {
            s += &format!("; {n} messages lost");
        }
        match (self.lost_from_ns, self.lost_to_ns) {
            (Some(a), Some(b)) => {
                s += &format!(
                    " (log time {} to {} s)",
                    format_seconds(a as i64),
                    format_seconds(b as i64)
                )
            }
            (Some(a), None) => s += &format!(" (log time from {} s on)", format_seconds(a as i64)),
            _ => {}
        }
        s
    }
}

/// How a channel's messages are read.
#[derive(Debug)]
enum ChannelKind {
    Raw,
    Ros(RosFrame),
    Json(JsonChannel),
    Skipped,
}

#[derive(Debug, Default)]
struct JsonChannel {
    /// Signal name prefix: the topic without its leading `/`, `/` turned to `.`.
    prefix: String,
    units: HashMap<String, String>,
    /// Field path -> signal index in the table.
    signals: HashMap<String, usize>,
}

/// What the summary section said.
#[derive(Default)]
struct SummaryIndex {
    chunk_offsets: Vec<(u64, u64, u64, u64)>,
    attachments: Vec<(u64, u64)>,
    metadata: Vec<(u64, u64)>,
    message_count: Option<u64>,
    message_end_ns: Option<u64>,
    /// Where the data section ends (the summary's start, or the footer's).
    data_end: u64,
}

/// The MCAP reader: one pass over the records.
struct Reader<'a, 'p, R> {
    input: R,
    size: u64,
    sink: FrameSink<'a>,
    stats: McapStats,
    schemas: HashMap<u16, (String, String, Vec<u8>)>,
    /// Channel kinds by id.
    kinds: Vec<Option<ChannelKind>>,
    channel_slot: HashMap<u16, usize>,
    signal_names: HashMap<String, usize>,
    record: Vec<u8>,
    chunk: Vec<u8>,
    last_log_time: Option<u64>,
    reserved: bool,
    progress: &'p mut dyn FnMut(u64),
    /// Catalog mode: attachments and metadata only, chunks skipped.
    catalog_only: bool,
    /// A footer or data-end record was reached.
    saw_end: bool,
}

/// Reads a whole MCAP file (any `Read + Seek` of `size` bytes) into signals. Damage is
/// recorded in `stats.mcap`, never an error; `Err` only for I/O failures.
pub fn read_mcap<R: Read + Seek>(
    input: R,
    size: u64,
    dbc: Option<&Dbc>,
    progress: &mut dyn FnMut(u64),
) -> std::io::Result<Ingest> {
    read_mcap_into(input, size, FrameSink::new(dbc), progress)
}

/// [`read_mcap`] into a given sink (one with a tap, say).
pub fn read_mcap_into<R: Read + Seek>(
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

impl<'a, 'p, R: Read + Seek> Reader<'a, 'p, R> {
    fn new(
        input: R,
        size: u64,
        mut sink: FrameSink<'a>,
        progress: &'p mut dyn FnMut(u64),
        catalog_only: bool,
    ) -> Self {
        sink.stats.format = Some(LogFormat::Mcap);
        Reader {
            input,
            size,
            sink,
            stats: McapStats {
                summary: "absent",
                ..McapStats::default()
            },
            schemas: HashMap::new(),
            kinds: Vec::new(),
            channel_slot: HashMap::new(),
            signal_names: HashMap::new(),
            record: Vec::new(),
            chunk: Vec::new(),
            last_log_time: None,
            reserved: false,
            progress,
            catalog_only,
            saw_end: false,
        }
    }

    fn damage(
        &mut self,
        offset: u64,
        what: impl Into<String>,
        lost: Option<u64>,
        from: Option<u64>,
        to: Option<u64>,
    ) {
        self.stats.damage.push(Damage {
            offset,
            what: what.into(),
            lost_messages: lost,
            lost_from_ns: from,
            lost_to_ns: to,
        });
    }

    fn bad_payload(&mut self, slot: Option<usize>, reason: &str) {
        self.stats.bad_payloads += 1;
        if let Some(channel) = slot.and_then(|s| self.stats.channels.get_mut(s)) {
            channel.bad_payloads += 1;
        }
        if self.stats.bad_payload_examples.len() < EXAMPLES {
            let at = self.last_log_time.map_or("start".to_owned(), |t| {
                format!("{} s", format_seconds(t as i64))
            });
            self.stats.bad_payload_examples.push(format!(
                "message {} (near {at}): {reason}",
                self.stats.messages
            ));
        }
    }

    /// Reads `n` bytes at the current position into `self.record`.
    fn read_body(&mut self, n: u64) -> std::io::Result<()> {
        self.record.clear();
        // n was checked against the file size and the record limit.
        self.record.resize(n as usize, 0);
        self.input.read_exact(&mut self.record)
    }

    fn run(&mut self) -> std::io::Result<()> {
        let mut magic = [0u8; 8];
        if self.size < 8 {
            self.damage(0, "file shorter than the MCAP magic", None, None, None);
            return Ok(());
        }
        self.input.seek(SeekFrom::Start(0))?;
        self.input.read_exact(&mut magic)?;
        if &magic != MAGIC {
            self.damage(
                0,
                "bad MCAP magic (not an MCAP file, or another version)",
                None,
                None,
                None,
            );
            return Ok(());
        }
        let summary = self.read_summary()?;
        if self.catalog_only && summary.is_some() {
            let summary = summary.unwrap_or_default();
            for &(offset, length) in summary.attachments.iter().chain(&summary.metadata) {
                self.record_at(offset, length)?;
            }
            return Ok(());
        }
        let has_footer = summary.is_some();
        let summary = summary.unwrap_or_default();
        let data_end = if summary.data_end > 0 {
            summary.data_end
        } else {
            self.size
        };
        let mut at = 8u64;
        loop {
            match self.next_record(at, data_end)? {
                Step::Next(next) => at = next,
                Step::End => break,
                Step::Broken(from) => {
                    // Resynchronise on the next chunk the index knows.
                    match summary.chunk_offsets.iter().find(|c| c.0 > from) {
                        Some(&(offset, ..)) => at = offset,
                        None => break,
                    }
                }
            }
            if !self.catalog_only && !self.reserved && self.stats.messages >= 1 << 14 {
                self.reserved = true;
                if let Some(expected) = summary.message_count {
                    self.sink
                        .reserve_for(expected as f64 / self.stats.messages as f64);
                }
            }
        }
        (self.progress)(self.size);
        if !self.saw_end && self.stats.damage.is_empty() {
            let from = self.last_log_time;
            self.damage(self.size, "the file ends without a footer: it was cut short (or is still being written); everything before was read", None, from, None);
        } else if self.saw_end && !has_footer {
            self.damage(self.size, "the summary and footer are missing (the file was cut after its data section); every message was read", Some(0), None, None);
        }
        if !self.catalog_only {
            self.stats.expected_messages = summary.message_count;
            if let Some(expected) = summary.message_count {
                let read = self.stats.messages;
                let counted: u64 = self
                    .stats
                    .damage
                    .iter()
                    .filter_map(|d| d.lost_messages)
                    .sum();
                if expected > read + counted && self.stats.damage.is_empty() {
                    let from = self.last_log_time;
                    self.damage(
                        data_end,
                        format!("the summary counts {expected} messages, {read} were found"),
                        Some(expected - read),
                        from,
                        summary.message_end_ns,
                    );
                }
            }
        }
        Ok(())
    }

    /// Reads the footer and the summary section; `None` when the file has none (or it is
    /// unreadable: then noted as damage only if the data section is complete).
    fn read_summary(&mut self) -> std::io::Result<Option<SummaryIndex>> {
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
            at = next;
            match mcap::parse_record(opcode, body) {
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
                Ok(Record::Schema { header, data }) => {
                    self.schemas
                        .insert(header.id, (header.name, header.encoding, data.into_owned()));
                }
                Ok(Record::Channel(c)) => self.channel(c),
                Ok(_) => {}
                Err(_) => broken = true,
            }
        }
        index.chunk_offsets.sort_unstable();
        self.stats.summary = if broken { "damaged" } else { "present" };
        if broken {
            self.damage(
                summary_start,
                "the summary section is damaged (its records are ignored past the damage)",
                Some(0),
                None,
                None,
            );
        }
        Ok(Some(index))
    }

    /// Reads the record at `offset` (from an index) into the catalog.
    fn record_at(&mut self, offset: u64, length: u64) -> std::io::Result<()> {
        if offset.checked_add(length).is_none_or(|end| end > self.size) {
            self.damage(
                offset,
                "an index points past the end of the file",
                None,
                None,
                None,
            );
            return Ok(());
        }
        self.next_record(offset, self.size).map(|_| ())
    }

    fn next_record(&mut self, at: u64, data_end: u64) -> std::io::Result<Step> {
        if at >= data_end {
            return Ok(Step::End);
        }
        let remaining = self.size - at;
        if remaining < 9 {
            let from = self.last_log_time;
            self.damage(
                at,
                format!("the file ends inside a record header ({remaining} bytes left)"),
                None,
                from,
                None,
            );
            return Ok(Step::End);
        }
        let mut header = [0u8; 9];
        self.input.seek(SeekFrom::Start(at))?;
        self.input.read_exact(&mut header)?;
        let opcode = header[0];
        let length = u64::from_le_bytes(header[1..9].try_into().unwrap_or_default());
        let available = remaining - 9;
        let next = at + 9 + length.min(available);
        if opcode == op::FOOTER || opcode == op::DATA_END {
            self.saw_end = true;
            return Ok(Step::End);
        }
        if length > available {
            return self.cut_record(at, opcode, length, available);
        }
        if length > MAX_RECORD_BYTES {
            let (from, to) = self.chunk_times_at(at + 9, opcode, length)?;
            self.damage(at, format!("record of {length} bytes (opcode {opcode:#04x}) over the {MAX_RECORD_BYTES}-byte limit: skipped"), None, from, to);
            return Ok(Step::Next(next));
        }
        match opcode {
            op::CHUNK if self.catalog_only => {}
            op::CHUNK => {
                self.read_body(length)?;
                self.chunk_record(at, false);
                (self.progress)(next);
            }
            op::SCHEMA | op::CHANNEL | op::MESSAGE | op::METADATA | op::HEADER => {
                self.read_body(length)?;
                let body = std::mem::take(&mut self.record);
                self.top_level(at, opcode, &body);
                self.record = body;
            }
            op::ATTACHMENT => self.attachment(at, length)?,
            _ => {}
        }
        Ok(Step::Next(next))
    }

    /// A record whose length runs past the end of the file: the file was cut (or the
    /// length is corrupt). What is there of a chunk is recovered.
    fn cut_record(
        &mut self,
        at: u64,
        opcode: u8,
        length: u64,
        available: u64,
    ) -> std::io::Result<Step> {
        if opcode == op::CHUNK && !self.catalog_only && available <= MAX_RECORD_BYTES {
            self.read_body(available)?;
            let before = self.stats.messages;
            self.chunk_record(at, true);
            let recovered = self.stats.messages - before;
            let from = self.last_log_time;
            self.damage(at, format!("chunk of {length} bytes cut off after {available} bytes (file truncated or length corrupt); {recovered} complete messages recovered from it"), None, from, None);
        } else {
            let from = self.last_log_time;
            self.damage(at, format!("record (opcode {opcode:#04x}) of {length} bytes runs past the end of the file ({available} bytes left): file truncated or length corrupt"), None, from, None);
        }
        Ok(Step::Broken(at))
    }

    /// The start and end times of a chunk whose body starts at `body_at`.
    fn chunk_times_at(
        &mut self,
        body_at: u64,
        opcode: u8,
        length: u64,
    ) -> std::io::Result<(Option<u64>, Option<u64>)> {
        if opcode != op::CHUNK || length < 16 {
            return Ok((None, None));
        }
        let mut times = [0u8; 16];
        self.input.seek(SeekFrom::Start(body_at))?;
        self.input.read_exact(&mut times)?;
        Ok((
            Some(u64::from_le_bytes(
                times[..8].try_into().unwrap_or_default(),
            )),
            Some(u64::from_le_bytes(
                times[8..].try_into().unwrap_or_default(),
            )),
        ))
    }

    fn attachment(&mut self, at: u64, length: u64) -> std::io::Result<()> {
        // log_time, create_time, name, media_type, data length, data, crc.
        let prefix = length.min(64 * 1024);
        self.read_body(prefix)?;
        let body = &self.record;
        let mut cursor = Cursor {
            bytes: body,
            at: 16,
        };
        let log_time_ns = u64::from_le_bytes(
            body.get(..8)
                .and_then(|b| b.try_into().ok())
                .unwrap_or_default(),
        );
        let (Some(name), Some(media_type), Some(data_len)) =
            (cursor.string(), cursor.string(), cursor.u64())
        else {
            self.damage(at, "unreadable attachment header", None, None, None);
            return Ok(());
        };
        let data_at = cursor.at as u64;
        if data_at.checked_add(data_len).and_then(|e| e.checked_add(4)) != Some(length) {
            self.damage(
                at,
                format!("attachment `{name}`: its data length disagrees with its record"),
                None,
                None,
                None,
            );
            return Ok(());
        }
        let mut info = AttachmentInfo {
            name,
            media_type,
            bytes: data_len,
            log_time_ns,
            data: None,
        };
        if data_len <= MAX_KEPT_ATTACHMENT_BYTES && is_kept_attachment(&info) {
            if prefix < length {
                self.input.seek(SeekFrom::Start(at + 9))?;
                self.read_body(length)?;
            }
            let body = std::mem::take(&mut self.record);
            match mcap::parse_record(op::ATTACHMENT, &body) {
                Ok(Record::Attachment { data, crc, .. }) => {
                    // The CRC covers every field before it.
                    let covered = &body[..body.len().saturating_sub(4)];
                    if crc != 0 && crc32fast::hash(covered) != crc {
                        self.damage(
                            at,
                            format!("attachment `{}`: CRC mismatch; not used", info.name),
                            Some(0),
                            None,
                            None,
                        );
                    } else {
                        info.data = Some(data.into_owned());
                    }
                }
                _ => self.damage(
                    at,
                    format!("attachment `{}` unreadable", info.name),
                    Some(0),
                    None,
                    None,
                ),
            }
            self.record = body;
        }
        if !self
            .stats
            .attachments
            .iter()
            .any(|a| a.name == info.name && a.log_time_ns == info.log_time_ns)
        {
            self.stats.attachments.push(info);
        }
        Ok(())
    }

    fn top_level(&mut self, at: u64, opcode: u8, body: &[u8]) {
        if opcode == op::MESSAGE {
            self.message(body);
            return;
        }
        match mcap::parse_record(opcode, body) {
            Ok(Record::Header(h)) => {
                self.stats.profile = h.profile;
                self.stats.library = h.library;
            }
            Ok(Record::Metadata(m)) => {
                if !self
                    .stats
                    .metadata
                    .iter()
                    .any(|x| x.name == m.name && x.entries == m.metadata)
                {
                    self.stats.metadata.push(MetadataInfo {
                        name: m.name,
                        entries: m.metadata,
                    });
                }
            }
            Ok(Record::Schema { header, data }) => {
                self.schemas
                    .insert(header.id, (header.name, header.encoding, data.into_owned()));
            }
            Ok(Record::Channel(c)) => self.channel(c),
            Ok(_) => {}
            Err(error) => self.damage(
                at,
                format!("unreadable record (opcode {opcode:#04x}): {error}"),
                None,
                None,
                None,
            ),
        }
    }

    /// A chunk record in `self.record`; `cut` when only its start is there.
    fn chunk_record(&mut self, at: u64, cut: bool) {
        let body = std::mem::take(&mut self.record);
        self.chunk_body(at, &body, cut);
        self.record = body;
    }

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
                self.damage(at, "unreadable chunk header", None, None, None);
            }
            return;
        };
        self.stats.chunks += 1;
        if !self.stats.compressions.contains(&compression) {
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
                format!("chunk records length {records_len} exceeds its record"),
                None,
                Some(start),
                Some(end),
            );
            return;
        };
        if claimed > MAX_CHUNK_BYTES {
            self.damage(at, format!("chunk claims {claimed} uncompressed bytes, over the {MAX_CHUNK_BYTES}-byte limit: skipped"), None, Some(start), Some(end));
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
                        format!("chunk ({compression}): {reason}"),
                        None,
                        Some(start),
                        Some(end),
                    );
                    self.chunk = chunk;
                    return;
                }
                complete = false;
                self.damage(at, format!("chunk ({compression}): {reason}; the complete records before the fault are kept"), None, Some(start), Some(end));
            }
        }
        if complete && chunk.len() as u64 != claimed {
            self.damage(
                at,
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

    fn channel(&mut self, c: mcap::records::Channel) {
        if self.channel_slot.contains_key(&c.id) {
            return;
        }
        let (schema_name, schema_encoding, schema_data) = match self.schemas.get(&c.schema_id) {
            Some((n, e, d)) => (n.clone(), e.clone(), d.as_slice()),
            None => (String::new(), String::new(), &[][..]),
        };
        let derived = c.metadata.contains_key(codec::DECODED_FROM);
        let (kind, read_as) = if c.message_encoding == codec::RAW_ENCODING {
            (ChannelKind::Raw, "raw CAN frames".to_owned())
        } else if c.message_encoding == "cdr" {
            match RosFrame::from_schema(&schema_name) {
                Some(ros) => (ChannelKind::Ros(ros), format!("ROS 2 {schema_name} frames")),
                None => (
                    ChannelKind::Skipped,
                    format!("skipped: CDR schema `{schema_name}` is not a CAN frame"),
                ),
            }
        } else if c.message_encoding == "json" {
            if derived && self.sink.has_dbc() {
                (
                    ChannelKind::Skipped,
                    "skipped: decoded copy of raw frames that are decoded with the DBC".to_owned(),
                )
            } else {
                let units = if schema_encoding == "jsonschema" {
                    schema_units(schema_data)
                } else {
                    HashMap::new()
                };
                let prefix = c.topic.trim_start_matches('/').replace('/', ".");
                (
                    ChannelKind::Json(JsonChannel {
                        prefix,
                        units,
                        signals: HashMap::new(),
                    }),
                    "JSON numeric fields".to_owned(),
                )
            }
        } else {
            (
                ChannelKind::Skipped,
                format!(
                    "skipped: message encoding `{}` is not read",
                    c.message_encoding
                ),
            )
        };
        let skipped = matches!(kind, ChannelKind::Skipped);
        let slot = self.stats.channels.len();
        self.channel_slot.insert(c.id, slot);
        self.stats.channels.push(ChannelStats {
            id: c.id,
            topic: c.topic,
            message_encoding: c.message_encoding,
            schema: schema_name,
            read_as,
            skipped,
            messages: 0,
            bad_payloads: 0,
        });
        self.kinds.push(Some(kind));
    }

    #[inline]
    fn message(&mut self, body: &[u8]) {
        self.stats.messages += 1;
        let Some((header, data)) = body.split_first_chunk::<22>() else {
            self.bad_payload(None, "message record shorter than its header");
            return;
        };
        let channel_id = u16::from_le_bytes([header[0], header[1]]);
        let log_time = u64::from_le_bytes(header[6..14].try_into().unwrap_or_default());
        self.last_log_time = Some(log_time);
        let Some(&slot) = self.channel_slot.get(&channel_id) else {
            self.bad_payload(None, "message on a channel never declared");
            return;
        };
        self.stats.channels[slot].messages += 1;
        let Ok(time_ns) = i64::try_from(log_time) else {
            self.bad_payload(Some(slot), "log time past the year 2262");
            return;
        };
        let mut kind = self.kinds[slot].take();
        match &mut kind {
            Some(ChannelKind::Raw) => match codec::decode_raw(data, time_ns) {
                Ok(frame) => self.sink.frame(&frame),
                Err(reason) => self.bad_payload(Some(slot), reason),
            },
            Some(ChannelKind::Ros(ros)) => match ros.decode(data, time_ns) {
                Ok(frame) => self.sink.frame(&frame),
                Err(reason) => self.bad_payload(Some(slot), reason),
            },
            Some(ChannelKind::Json(json)) => self.json(slot, json, data, time_ns),
            Some(ChannelKind::Skipped) | None => self.stats.skipped_messages += 1,
        }
        self.kinds[slot] = kind;
    }

    fn json(&mut self, slot: usize, channel: &mut JsonChannel, data: &[u8], time_ns: i64) {
        let value: serde_json::Value = match serde_json::from_slice(data) {
            Ok(v) => v,
            Err(_) => {
                self.bad_payload(Some(slot), "JSON payload does not parse");
                return;
            }
        };
        let mut path = String::new();
        let signals = &mut self.sink.table.signals;
        let names = &mut self.signal_names;
        visit_numbers(&value, &mut path, 0, &mut |field, number| {
            let index = match channel.signals.get(field) {
                Some(&i) => i,
                None => {
                    let name = format!("{}.{field}", channel.prefix);
                    let i = *names.entry(name.clone()).or_insert_with(|| {
                        let unit = channel.units.get(field).cloned().unwrap_or_default();
                        signals.push(SignalData::new(name, unit));
                        signals.len() - 1
                    });
                    channel.signals.insert(field.to_owned(), i);
                    i
                }
            };
            signals[index].push(time_ns, number);
        });
    }

    fn finish(mut self) -> Ingest {
        self.sink.stats.lines = 0;
        let mut ingest = self.sink.finish();
        if !self.stats.channels.iter().any(|c| !c.skipped) && self.stats.messages > 0 {
            ingest
                .stats
                .notes
                .push("no channel of this MCAP is read by shocklog (see the channel list)".into());
        }
        ingest.stats.mcap = Some(self.stats);
        ingest
    }
}

enum Step {
    Next(u64),
    End,
    /// The record at this offset broke the framing.
    Broken(u64),
}

/// A little-endian cursor over a record body.
struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn take(&mut self, n: usize) -> Option<&[u8]> {
        let end = self.at.checked_add(n)?;
        let b = self.bytes.get(self.at..end)?;
        self.at = end;
        Some(b)
    }
    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }
    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    fn string(&mut self) -> Option<String> {
        let n = self.u32()? as usize;
        String::from_utf8(self.take(n)?.to_vec()).ok()
    }
}

/// The record at `at` of a buffer: opcode, body, offset of the next; `None` when its
/// length runs past the buffer.
fn split_record(buffer: &[u8], at: usize) -> Option<(u8, &[u8], usize)> {
    let header = buffer.get(at..at.checked_add(9)?)?;
    let length = u64::from_le_bytes(header[1..9].try_into().ok()?);
    let start = at + 9;
    let end = start.checked_add(usize::try_from(length).ok()?)?;
    Some((header[0], buffer.get(start..end)?, end))
}

fn count_messages(records: &[u8]) -> u64 {
    let mut at = 0;
    let mut n = 0;
    while let Some((opcode, _, next)) = split_record(records, at) {
        n += u64::from(opcode == op::MESSAGE);
        at = next;
    }
    n
}

/// Decompresses a chunk's records into `out` (cleared), at most `claimed` bytes; on
/// error `out` holds what came out before it.
fn decompress(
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

/// Attachments shocklog can use: DBC, vehicle TOML, dyno CSV.
fn is_kept_attachment(info: &AttachmentInfo) -> bool {
    let name = info.name.to_ascii_lowercase();
    [".dbc", ".toml", ".csv", ".clicks"]
        .iter()
        .any(|ext| name.ends_with(ext))
}

/// `unit` keywords of a JSON schema's properties, by field path.
fn schema_units(schema: &[u8]) -> HashMap<String, String> {
    let mut units = HashMap::new();
    if let Ok(value) = serde_json::from_slice::<serde_json::Value>(schema) {
        collect_units(&value, "", 0, &mut units);
    }
    units
}

fn collect_units(
    schema: &serde_json::Value,
    path: &str,
    depth: usize,
    units: &mut HashMap<String, String>,
) {
    let Some(properties) = schema.get("properties").and_then(|p| p.as_object()) else {
        return;
    };
    if depth > 16 {
        return;
    }
    for (field, sub) in properties {
        let full = if path.is_empty() {
            field.clone()
        } else {
            format!("{path}.{field}")
        };
        if let Some(unit) = sub.get("unit").and_then(|u| u.as_str()) {
            units.insert(full.clone(), unit.to_owned());
        }
        collect_units(sub, &full, depth + 1, units);
    }
}

/// Calls `emit(path, value)` for every number (and boolean, as 0/1) in a JSON value;
/// object fields join with `.`, array elements by index. Depth is bounded.
fn visit_numbers(
    value: &serde_json::Value,
    path: &mut String,
    depth: usize,
    emit: &mut dyn FnMut(&str, f64),
) {
    use serde_json::Value;
    if depth > 16 {
        return;
    }
    match value {
        Value::Number(n) => {
            if let Some(x) = n.as_f64() {
                emit(path, x);
            }
        }
        Value::Bool(b) => emit(path, f64::from(u8::from(*b))),
        Value::Object(map) => {
            for (key, sub) in map {
                let len = path.len();
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(key);
                visit_numbers(sub, path, depth + 1, emit);
                path.truncate(len);
            }
        }
        Value::Array(items) => {
            for (i, sub) in items.iter().enumerate().take(1024) {
                let len = path.len();
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(&i.to_string());
                visit_numbers(sub, path, depth + 1, emit);
                path.truncate(len);
            }
        }
        _ => {}
    }
}

/// The attached file shocklog should use for `extension` (`.dbc`, `.toml`), if any.
pub fn attached<'s>(stats: &'s McapStats, extension: &str) -> Option<(&'s str, &'s [u8])> {
    stats
        .attachments
        .iter()
        .find(|a| a.name.to_ascii_lowercase().ends_with(extension) && a.data.is_some())
        .and_then(|a| Some((a.name.as_str(), a.data.as_deref()?)))
}

#[cfg(test)]
mod tests;
