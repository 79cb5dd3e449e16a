//! The MCAP reader: one pass over the records, with damage recorded as it is met and
//! reading resumed at the next chunk the index knows.

use super::channels::ChannelKind;
use super::json::Units;
use super::records::{
    shown_name, MAGIC, MAX_MAP_RECORD_BYTES, MAX_METADATA, MAX_RECORD_BYTES, MAX_SCHEMAS,
    MAX_SCHEMA_BYTES,
};
use super::stats::{Damage, DamageKind, McapStats, MetadataInfo};
use crate::sink::FrameSink;
use crate::stats::Ingest;
use mcap::records::{op, Record};
use std::collections::{HashMap, HashSet};
use std::io::{Read, Seek, SeekFrom};
use std::sync::Arc;

/// A schema as the reader keeps it, once per id: its channels share it.
#[derive(Debug)]
pub(super) struct Schema {
    /// Its name, whole (a CDR schema's name says whether it is a CAN frame).
    pub(super) name: Arc<str>,
    /// Its name as shown, cut to [`super::records::MAX_SHOWN_NAME_BYTES`].
    pub(super) shown: Arc<str>,
    pub(super) encoding: String,
    /// A `jsonschema`'s data until a channel needs its units; then empty.
    pub(super) data: Vec<u8>,
    /// The units of a `jsonschema`, parsed once, when a JSON channel first uses it.
    pub(super) units: Option<Arc<Units>>,
}

/// Who made a JSON signal name: a channel, or the DBC (`None`).
#[derive(Clone, Copy, Debug)]
pub(super) struct NameOwner {
    /// The signal's index in the table.
    pub(super) index: usize,
    /// The channel id whose JSON field made it; `None` for a DBC signal.
    pub(super) channel: Option<u16>,
}

/// The MCAP reader: one pass over the records.
pub(super) struct Reader<'a, 'p, R> {
    pub(super) input: R,
    /// The file's size, bytes.
    pub(super) size: u64,
    /// Where frames and signals go.
    pub(super) sink: FrameSink<'a>,
    pub(super) stats: McapStats,
    /// Schemas by id (data kept for `jsonschema` only).
    pub(super) schemas: HashMap<u16, Schema>,
    /// Bytes held in `schemas`.
    pub(super) schema_bytes: usize,
    /// Channels past a limit (count or topic length): their messages are skipped.
    pub(super) unread_channels: HashSet<u16>,
    /// Channel kinds by slot (taken out while a message of the channel is read).
    pub(super) kinds: Vec<Option<ChannelKind>>,
    /// Channel slot (index into `kinds` and `stats.channels`) by channel id.
    pub(super) channel_slot: HashMap<u16, usize>,
    /// Every signal name JSON fields are checked against, with who made it: the DBC's
    /// (added when the first JSON signal is made) and the JSON signals'.
    pub(super) signal_names: HashMap<String, NameOwner>,
    /// The DBC's names are in `signal_names`.
    pub(super) dbc_names_known: bool,
    /// JSON signals made, within [`super::records::MAX_JSON_SIGNALS`].
    pub(super) json_signals: usize,
    /// The record being read, reused.
    pub(super) record: Vec<u8>,
    /// The decompressed chunk, reused.
    pub(super) chunk: Vec<u8>,
    /// Log time of the last message, ns: where damage starts.
    pub(super) last_log_time: Option<u64>,
    /// The signal columns were sized from the summary's message count.
    pub(super) reserved: bool,
    pub(super) progress: &'p mut dyn FnMut(u64),
    /// Catalog mode: attachments and metadata only, chunks skipped.
    pub(super) catalog_only: bool,
    /// A footer or data-end record was reached.
    pub(super) saw_end: bool,
    /// File offset of the record being read (a chunk's, for the records inside it).
    pub(super) record_at: u64,
}

/// Where reading goes after a record.
enum Step {
    /// On to the record at this offset.
    Next(u64),
    /// The data section (or the file) ended.
    End,
    /// The record at this offset broke the framing.
    Broken(u64),
}

impl<'a, 'p, R: Read + Seek> Reader<'a, 'p, R> {
    /// A reader of `size` bytes of `input`; `catalog_only` skips the chunks.
    pub(super) fn new(
        input: R,
        size: u64,
        sink: FrameSink<'a>,
        progress: &'p mut dyn FnMut(u64),
        catalog_only: bool,
    ) -> Self {
        Reader {
            input,
            size,
            sink,
            stats: McapStats {
                summary: "absent",
                ..McapStats::default()
            },
            schemas: HashMap::new(),
            schema_bytes: 0,
            unread_channels: HashSet::new(),
            kinds: Vec::new(),
            channel_slot: HashMap::new(),
            signal_names: HashMap::new(),
            dbc_names_known: false,
            json_signals: 0,
            record: Vec::new(),
            chunk: Vec::new(),
            last_log_time: None,
            reserved: false,
            progress,
            catalog_only,
            saw_end: false,
            record_at: 0,
        }
    }

    /// Records damage at file offset `offset`: what, messages lost and the log time
    /// range lost (ns), where known.
    pub(super) fn damage(
        &mut self,
        offset: u64,
        kind: DamageKind,
        what: impl Into<String>,
        lost: Option<u64>,
        from: Option<u64>,
        to: Option<u64>,
    ) {
        self.stats.add_damage(Damage {
            kind,
            offset,
            what: what.into(),
            lost_messages: lost,
            lost_from_ns: from,
            lost_to_ns: to,
        });
    }

    /// Reads `n` bytes at the current position into `self.record`.
    pub(super) fn read_body(&mut self, n: u64) -> std::io::Result<()> {
        self.record.clear();
        // n was checked against the file size and the record limit.
        self.record.resize(n as usize, 0);
        self.input.read_exact(&mut self.record)
    }

    /// The one pass: magic, summary, then the data section record by record.
    pub(super) fn run(&mut self) -> std::io::Result<()> {
        let mut magic = [0u8; 8];
        if self.size < 8 {
            self.damage(
                0,
                DamageKind::Cut,
                "file shorter than the MCAP magic",
                None,
                None,
                None,
            );
            return Ok(());
        }
        self.input.seek(SeekFrom::Start(0))?;
        self.input.read_exact(&mut magic)?;
        if &magic != MAGIC {
            self.damage(
                0,
                DamageKind::Cut,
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
                    // The index is sorted: a search, not a scan per break.
                    let next = summary.chunk_offsets.partition_point(|c| c.0 <= from);
                    match summary.chunk_offsets.get(next) {
                        Some(&(offset, ..)) => at = offset,
                        None => break,
                    }
                }
            }
            if !self.catalog_only && !self.reserved && self.stats.messages >= 1 << 14 {
                self.reserved = true;
                if let Some(expected) = summary.message_count {
                    // The count is the file's word: at most as many messages as the
                    // bytes read so far promise for the whole file.
                    let promised = self.stats.messages as f64 * self.size as f64 / at.max(1) as f64;
                    let expected = (expected as f64).min(promised);
                    self.sink.reserve_for(expected / self.stats.messages as f64);
                }
            }
        }
        (self.progress)(self.size);
        if !self.saw_end && self.stats.damage.is_empty() {
            let from = self.last_log_time;
            self.damage(self.size, DamageKind::Cut, "the file ends without a footer: it was cut short (or is still being written); everything before was read", None, from, None);
        } else if self.saw_end && !has_footer {
            self.damage(self.size, DamageKind::Summary, "the summary and footer are missing (the file was cut after its data section); every message was read", Some(0), None, None);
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
                        DamageKind::Summary,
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

    /// Reads the record at `offset` (from an index) into the catalog.
    fn record_at(&mut self, offset: u64, length: u64) -> std::io::Result<()> {
        if offset.checked_add(length).is_none_or(|end| end > self.size) {
            self.damage(
                offset,
                DamageKind::Framing,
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
                DamageKind::Cut,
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
        self.record_at = at;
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
            self.damage(at, DamageKind::Limit, format!("record of {length} bytes (opcode {opcode:#04x}) over the {MAX_RECORD_BYTES}-byte limit: skipped"), None, from, to);
            return Ok(Step::Next(next));
        }
        // A channel record is read for its id first (see `top_level`).
        if opcode == op::METADATA && self.map_record_over_limit(at, opcode, length, None) {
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
            self.damage(at, DamageKind::Cut, format!("chunk of {length} bytes cut off after {available} bytes (file truncated or length corrupt); {recovered} complete messages recovered from it"), None, from, None);
        } else {
            let from = self.last_log_time;
            self.damage(at, DamageKind::Framing, format!("record (opcode {opcode:#04x}) of {length} bytes runs past the end of the file ({available} bytes left): file truncated or length corrupt"), None, from, None);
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

    /// A record outside chunks (or a schema, channel or message inside one).
    pub(super) fn top_level(&mut self, at: u64, opcode: u8, body: &[u8]) {
        if opcode == op::MESSAGE {
            self.message(body);
            return;
        }
        if self.map_record_over_limit(at, opcode, body.len() as u64, Some(body)) {
            return;
        }
        match super::records::parse_record(opcode, body) {
            Ok(Record::Header(h)) => {
                self.stats.profile = h.profile;
                self.stats.library = h.library;
            }
            Ok(Record::Metadata(m)) => self.metadata(at, m),
            Ok(Record::Schema { header, data }) => self.schema(at, header, &data),
            Ok(Record::Channel(c)) => self.channel(at, c),
            Ok(_) => {}
            Err(error) => self.damage(
                at,
                DamageKind::Record,
                format!("unreadable record (opcode {opcode:#04x}): {error}"),
                None,
                None,
                None,
            ),
        }
    }

    /// Whether a metadata or channel record of `length` bytes at `at` is over
    /// [`MAX_MAP_RECORD_BYTES`]: then it is damage of kind `Limit`, refused before the
    /// mcap crate builds its map. A channel refused is remembered by its id (from
    /// `body`, when read) so that its messages are counted as skipped.
    pub(super) fn map_record_over_limit(
        &mut self,
        at: u64,
        opcode: u8,
        length: u64,
        body: Option<&[u8]>,
    ) -> bool {
        if length <= MAX_MAP_RECORD_BYTES as u64 {
            return false;
        }
        let what = match opcode {
            op::METADATA => format!("metadata record of {length} bytes, over the {MAX_MAP_RECORD_BYTES}-byte limit: not read"),
            op::CHANNEL => {
                let id = body.and_then(|b| b.first_chunk::<2>()).map(|id| u16::from_le_bytes(*id));
                match id {
                    Some(id) if !self.unread_channels.insert(id) => return true,
                    Some(id) => format!("channel {id}: its record of {length} bytes is over the {MAX_MAP_RECORD_BYTES}-byte limit; its messages are skipped"),
                    None => format!("channel record of {length} bytes, over the {MAX_MAP_RECORD_BYTES}-byte limit: not read"),
                }
            }
            _ => return false,
        };
        self.damage(at, DamageKind::Limit, what, Some(0), None, None);
        true
    }

    /// A metadata record, listed once, within [`MAX_METADATA`] records of
    /// [`MAX_MAP_RECORD_BYTES`] each (checked before it was parsed).
    fn metadata(&mut self, at: u64, m: mcap::records::Metadata) {
        let known = |x: &MetadataInfo| x.name == m.name && x.entries == m.metadata;
        if self.stats.metadata.iter().any(known) {
            return;
        }
        if self.stats.metadata.len() >= MAX_METADATA {
            let what = format!(
                "more than {MAX_METADATA} metadata records: `{}` not read",
                m.name
            );
            self.damage(at, DamageKind::Limit, what, Some(0), None, None);
            return;
        }
        self.stats.metadata.push(MetadataInfo {
            name: m.name,
            entries: m.metadata,
        });
    }

    /// A schema, kept once per id within [`MAX_SCHEMAS`] and [`MAX_SCHEMA_BYTES`]; its
    /// data only for `jsonschema` (the units of JSON channels).
    pub(super) fn schema(&mut self, at: u64, header: mcap::records::SchemaHeader, data: &[u8]) {
        if self.schemas.contains_key(&header.id) {
            return;
        }
        let data = if header.encoding == "jsonschema" {
            data
        } else {
            &[]
        };
        let bytes = header.name.len() + header.encoding.len() + data.len();
        if self.schemas.len() >= MAX_SCHEMAS || self.schema_bytes + bytes > MAX_SCHEMA_BYTES {
            let what = format!(
                "schema {} `{}` over the limit of {MAX_SCHEMAS} schemas or {MAX_SCHEMA_BYTES} bytes of them: its channels are read without it",
                header.id,
                shown_name(&header.name)
            );
            self.damage(at, DamageKind::Limit, what, Some(0), None, None);
            return;
        }
        self.schema_bytes += bytes;
        let shown = Arc::from(shown_name(&header.name));
        let schema = Schema {
            name: Arc::from(header.name),
            shown,
            encoding: header.encoding,
            data: data.to_vec(),
            units: None,
        };
        self.schemas.insert(header.id, schema);
    }

    /// The table and the stats, the MCAP part in `stats.mcap`.
    pub(super) fn finish(mut self) -> Ingest {
        self.sink.stats.lines = 0;
        let mut ingest = self.sink.finish();
        if !self.stats.channels.iter().any(|c| !c.skipped) && self.stats.messages > 0 {
            ingest
                .stats
                .notes
                .push("no channel of this MCAP is read by shocklog (see the channel list)".into());
        }
        // Every metadata record's entries, in file order (each record's keys sorted):
        // the session's description as the log gives it.
        for record in &self.stats.metadata {
            for (key, value) in &record.entries {
                ingest.info.set(key, value);
            }
        }
        ingest.stats.mcap = Some(self.stats);
        ingest
    }
}
