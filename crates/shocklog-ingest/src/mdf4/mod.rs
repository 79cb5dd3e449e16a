//! ASAM MDF 4 (`.mf4`): bus logging as CSS Electronics CANedge loggers and python-can's
//! `MF4Writer` write it (`CAN_DataFrame`, `CAN_ErrorFrame`, `CAN_RemoteFrame` groups,
//! classic and FD), whose frames go through the [`FrameSink`] like any CAN log's, and
//! value channels as asammdf writes them (each channel group a set of signals with its
//! own time master).
//!
//! The file is read from memory: ID and HD blocks, the DG/CG/CN/CC/TX/MD lists, the
//! data as DT, DL, DZ (deflate, transposed deflate) and HL blocks, sorted and unsorted
//! data groups, VLSD data in SD blocks or VLSD channel groups. Every link and length is
//! checked against the file size, every list against loops; damage (a cut file, a bad
//! block, an unfinalised file whose logger lost power) is noted in [`Mdf4Stats`] and
//! reading goes on with what is left. Format notes: `docs/mdf4.md`.

mod blocks;
mod bus;
mod channels;
mod data;
#[cfg(test)]
mod tests;

use crate::frame::MAX_TIMESTAMP_NS;
use crate::info::SessionInfo;
use crate::sink::FrameSink;
use crate::stats::{Ingest, EXAMPLES};
use crate::table::SignalData;
use blocks::{Block, MdfBytes};
use bus::{BusLayout, DataBytes, Pending};
use channels::{Channel, Conversion, Group, Kind, CN_FIXED, CN_VIRTUAL_MASTER};
use data::{DataBudget, RecordLayout, RecordSize, RecordSplitter};
use std::collections::{HashMap, HashSet};

/// The ID block's file identifier of a finalised file.
pub const MAGIC: &[u8; 8] = b"MDF     ";
/// The ID block's file identifier of a file its writer never finalised.
pub const UNFINISHED_MAGIC: &[u8; 8] = b"UnFinMF ";
/// The ID block's size; the HD block follows it.
const ID_BYTES: usize = 64;
/// Unfinalised flag: the last DT block's length was not written.
const UNFIN_DT_LENGTH: u16 = 4;
/// Most samples reserved per value channel from its group's cycle count.
const MAX_RESERVED_SAMPLES: u64 = 1 << 26;
/// Most samples reserved over all value channels, per byte of the file: a sample is
/// 16 bytes (time and value), so reservations stay within 8x the file's size however
/// many channels claim how many cycles.
const RESERVED_SAMPLES_PER_FILE_BYTE_DIVISOR: u64 = 2;
/// Notes listed per kind (damage, skipped channels); the rest counted.
const NOTES: usize = 2 * EXAMPLES;
/// Frames read before the sink's signal columns are reserved for the whole file (from
/// the share of the file read by then), so they are not grown by doubling and copying.
const RESERVE_AFTER_FRAMES: u64 = 1 << 14;

/// What an MDF4 file held beyond its frames and signals.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Mdf4Stats {
    /// The ID block's version (`4.10`, `4.11`).
    pub version: String,
    /// The ID block's program: what wrote the file.
    pub program: String,
    /// Whether the writer never finalised the file (`UnFinMF`: a logger that lost power).
    pub unfinalised: bool,
    /// The ID block's standard unfinalised flags (what the writer left to update).
    pub unfinalised_flags: u16,
    /// Data groups and channel groups read.
    pub data_groups: u64,
    /// Channel groups, of every kind.
    pub channel_groups: u64,
    /// Channel groups read as CAN frames.
    pub bus_groups: u64,
    /// Channel groups read as value channels.
    pub value_groups: u64,
    /// Records read, of every group.
    pub records: u64,
    /// DZ (compressed) blocks inflated.
    pub compressed_blocks: u64,
    /// Value channels read into signals.
    pub value_channels: u64,
    /// Channels or groups not read, and why (the first [`NOTES`]).
    pub skipped: Vec<String>,
    /// Further skipped channels, counted.
    pub more_skipped: u64,
    /// Damage: what was wrong where, and what it cost (the first [`NOTES`]).
    pub damage: Vec<String>,
    /// Further damage, counted.
    pub more_damage: u64,
    /// Bytes of records cut by the end of the file or of a block list.
    pub lost_bytes: u64,
    /// Frames whose VLSD data was missing, records too short for their frame, and
    /// records whose time is past the bound every reader keeps (±2^32 s).
    pub bad_records: u64,
}

impl Mdf4Stats {
    /// Whether part of the file could not be read (exit code 3): damage, lost bytes or
    /// records, or an unfinalised file (recovered up to its last complete record).
    pub fn is_damaged(&self) -> bool {
        self.unfinalised
            || !self.damage.is_empty()
            || self.more_damage > 0
            || self.lost_bytes > 0
            || self.bad_records > 0
    }

    fn note_damage(&mut self, notes: &mut Vec<String>) {
        for note in notes.drain(..) {
            if self.damage.len() < NOTES {
                self.damage.push(note);
            } else {
                self.more_damage += 1;
            }
        }
    }

    fn skip(&mut self, why: String) {
        if self.skipped.len() < NOTES {
            self.skipped.push(why);
        } else {
            self.more_skipped += 1;
        }
    }
}

/// Whether `head` starts like an MDF 4 file (finalised or not).
pub fn detect(head: &[u8]) -> bool {
    (head.starts_with(MAGIC) || head.starts_with(UNFINISHED_MAGIC)) && head.get(8..9) == Some(b"4")
}

/// A group's time: a master channel's value, or a virtual master's record index, both
/// converted to seconds since the HD start time.
#[derive(Clone, Copy)]
pub(crate) enum Time {
    Field(channels::Field, Conversion),
    Virtual(Conversion),
}

impl Time {
    fn of(master: &Channel) -> Option<Time> {
        if master.cn_type == CN_VIRTUAL_MASTER {
            Some(Time::Virtual(master.conversion))
        } else if master.field.numeric() {
            Some(Time::Field(master.field, master.conversion))
        } else {
            None
        }
    }

    /// The record's time, ns on the log's clock (`start_ns` plus the master's seconds).
    #[inline]
    fn ns(&self, record: &[u8], index: u64, start_ns: i64) -> Option<i64> {
        let seconds = match self {
            Time::Field(field, conversion) => conversion.apply(field.number(record)?),
            Time::Virtual(conversion) => conversion.apply(index as f64),
        };
        let ns = seconds * 1e9;
        // Near the bound (about 2^62 ns) every f64 is a whole number, so bounding before
        // rounding bounds the rounded value alike.
        if !ns.is_finite() || ns.abs() > MAX_TIMESTAMP_NS as f64 {
            return None;
        }
        // Both within the bound: the sum cannot overflow; it must be within it too.
        let t = start_ns + round_ns(ns);
        (t.abs() <= MAX_TIMESTAMP_NS).then_some(t)
    }
}

/// `ns` rounded half away from zero, as `f64::round` does, without the libm call that
/// `round` is on a baseline x86-64 target (2.5 % of reading a CAN frame): `ns - trunc`
/// is exact for every f64, so the comparison with one half is too.
#[inline]
fn round_ns(ns: f64) -> i64 {
    let whole = ns as i64;
    let fraction = ns - whole as f64;
    if fraction >= 0.5 {
        whole + 1
    } else if fraction <= -0.5 {
        whole - 1
    } else {
        whole
    }
}

/// What a channel group's records are turned into.
enum Handler {
    Frames(Box<BusLayout>),
    /// Value channels: the time and (channel, index into the signals) pairs.
    Values {
        time: Time,
        data_bytes: usize,
        channels: Vec<(Channel, usize)>,
    },
    /// VLSD records: appended to this stream.
    Vlsd(usize),
    Skip,
}

/// A value channel's signal and the group that names it on a clash.
struct ValueSignal {
    group: String,
    signal: SignalData,
}

/// Reads an MDF 4 file from memory: frames into `sink`, value channels into signals.
pub(crate) fn read(bytes: &[u8], sink: FrameSink<'_>, progress: &mut dyn FnMut(u64)) -> Ingest {
    let mut reader = Reader {
        mdf: MdfBytes::new(bytes),
        sink,
        stats: Mdf4Stats::default(),
        info: SessionInfo::default(),
        values: Vec::new(),
        start_ns: 0,
        notes: Vec::new(),
        listed: HashSet::new(),
        data: DataBudget::for_file(bytes.len()),
        reserve_left: bytes.len() as u64 / RESERVED_SAMPLES_PER_FILE_BYTE_DIVISOR,
        frames_reserved: false,
    };
    reader.read(progress);
    reader.finish()
}

struct Reader<'a, 's> {
    mdf: MdfBytes<'a>,
    sink: FrameSink<'s>,
    stats: Mdf4Stats,
    info: SessionInfo,
    values: Vec<ValueSignal>,
    start_ns: i64,
    /// Damage notes of the data group being read (moved to the stats after each).
    notes: Vec<String>,
    /// Every CG and CN block read in a list: each read once over the whole file.
    listed: HashSet<u64>,
    /// The data blocks read and what inflating may still cost, over the whole file.
    data: DataBudget,
    /// Samples value channels may still reserve up front, over the whole file.
    reserve_left: u64,
    /// Whether the sink's columns were reserved (once, after [`RESERVE_AFTER_FRAMES`]).
    frames_reserved: bool,
}

/// A data group's metadata, read before any data group's data: so the blocks of every
/// group are known when an unfinalised file's last DT block, whose length was never
/// written, must end before the next of them.
struct Prepared<'a> {
    index: usize,
    offset: u64,
    groups: usize,
    handlers: Vec<Handler>,
    layout: RecordLayout,
    blocks: Vec<Block<'a>>,
    streams: Vec<Vec<u8>>,
    stream_of: HashMap<u64, usize>,
}

impl<'a> Reader<'a, '_> {
    fn read(&mut self, progress: &mut dyn FnMut(u64)) {
        let bytes = self.mdf.bytes;
        if bytes.len() < ID_BYTES {
            self.stats.damage.push(format!(
                "the file ends inside its {ID_BYTES}-byte ID block ({} bytes)",
                bytes.len()
            ));
            return;
        }
        let text = |range: std::ops::Range<usize>| {
            String::from_utf8_lossy(&bytes[range])
                .trim_matches(|c: char| c == '\0' || c.is_whitespace())
                .to_string()
        };
        self.stats.version = text(8..16);
        self.stats.program = text(16..24);
        self.stats.unfinalised = bytes.starts_with(UNFINISHED_MAGIC);
        if self.stats.unfinalised {
            self.stats.unfinalised_flags = u16::from_le_bytes([bytes[60], bytes[61]]);
        }
        let header = match self.mdf.expect(ID_BYTES as u64, b"HD") {
            Ok(header) => header,
            Err(why) => {
                self.stats.damage.push(format!("no header block: {why}"));
                return;
            }
        };
        self.header(&header);
        let mut notes = Vec::new();
        let data_groups = self.mdf.chain(header.link(0), b"DG", 0, &mut notes);
        self.stats.note_damage(&mut notes);
        let mut prepared = Vec::with_capacity(data_groups.len());
        for (index, dg) in data_groups.iter().enumerate() {
            self.stats.data_groups += 1;
            prepared.extend(self.prepare(index, dg));
            let mut notes = std::mem::take(&mut self.notes);
            self.stats.note_damage(&mut notes);
        }
        let last_block = prepared
            .iter()
            .flat_map(|p| p.blocks.last())
            .map(|b| b.offset)
            .max();
        for group in prepared {
            self.data_group(group, last_block, progress);
            let mut notes = std::mem::take(&mut self.notes);
            self.stats.note_damage(&mut notes);
        }
    }

    /// The HD block: start time into `info.start_time`, its comment's fields into `info`.
    fn header(&mut self, header: &Block<'_>) {
        let start_ns = header.u64_at(0);
        let Some(start_ns) = i64::try_from(start_ns)
            .ok()
            .filter(|&t| t <= MAX_TIMESTAMP_NS)
        else {
            self.stats.damage.push(format!(
                "the HD block's start time, {start_ns} ns, is past the latest a log may hold ({MAX_TIMESTAMP_NS} ns): no start time, times count from 0"
            ));
            return self.header_comment(header);
        };
        self.start_ns = start_ns;
        let tz_min = header.i16_at(8);
        let dst_min = header.i16_at(10);
        let flags = header.u8_at(12);
        self.info.start_time = Some(iso8601(self.start_ns, tz_min, dst_min, flags));
        self.header_comment(header);
    }

    /// The HD comment's fields into `info`.
    fn header_comment(&mut self, header: &Block<'_>) {
        if let Some(comment) = self.mdf.text(header.link(5)) {
            if comment.starts_with('<') {
                if let Some(text) = blocks::xml_field(&comment, "TX") {
                    self.info.set("comment", &text);
                }
                for (key, value) in blocks::xml_properties(&comment) {
                    self.info.set(&key, &value);
                }
            } else {
                self.info.set("comment", &comment);
            }
        }
    }

    /// Data group `index`'s channel groups, handlers and data blocks; `None` (noted)
    /// when it cannot be read.
    fn prepare(&mut self, index: usize, dg: &Block<'a>) -> Option<Prepared<'a>> {
        let mdf = self.mdf.clone();
        let id_bytes = usize::from(dg.u8_at(0));
        if !matches!(id_bytes, 0 | 1 | 2 | 4 | 8) {
            self.notes.push(format!(
                "data group {index} (byte {}) has {id_bytes}-byte record ids; expected 0, 1, 2, 4 or 8: skipped",
                dg.offset
            ));
            return None;
        }
        let mut groups = channels::groups(&mdf, dg.link(1), &mut self.listed, &mut self.notes);
        if id_bytes == 0 && groups.len() > 1 {
            self.notes.push(format!(
                "data group {index} (byte {}) is sorted but has {} channel groups: only the first read",
                dg.offset,
                groups.len()
            ));
            groups.truncate(1);
        }
        self.stats.channel_groups += groups.len() as u64;
        // VLSD streams: one per VLSD channel group, one per SD list a channel links.
        let mut streams: Vec<Vec<u8>> = Vec::new();
        let mut stream_of: HashMap<u64, usize> = HashMap::new();
        let mut handlers = Vec::with_capacity(groups.len());
        for (g, group) in groups.iter().enumerate() {
            let handler = self.handler(index, g, group, &groups, &mut streams, &mut stream_of);
            handlers.push(handler);
        }
        let layout = RecordLayout {
            id_bytes,
            groups: groups
                .iter()
                .map(|g| {
                    let size = if g.is_vlsd() {
                        RecordSize::Vlsd
                    } else {
                        RecordSize::Fixed(g.record_bytes())
                    };
                    (g.record_id, size)
                })
                .collect(),
        };
        let blocks = data::data_blocks(&mdf, dg.link(2), &mut self.data.listed, &mut self.notes);
        Some(Prepared {
            index,
            offset: dg.offset,
            groups: groups.len(),
            handlers,
            layout,
            blocks,
            streams,
            stream_of,
        })
    }

    /// A prepared data group's records: frames to the sink, values to their signals.
    /// `last_block`: the file's last data block (of all groups), which an unfinalised
    /// file may not have finished.
    fn data_group(
        &mut self,
        group: Prepared<'a>,
        last_block: Option<u64>,
        progress: &mut dyn FnMut(u64),
    ) {
        let Prepared {
            index,
            offset,
            groups,
            handlers,
            layout,
            blocks,
            mut streams,
            stream_of,
        } = group;
        let mdf = self.mdf.clone();
        let mut splitter = RecordSplitter::new(&layout);
        let mut chunk = Vec::new();
        let mut counts = vec![0u64; groups];
        let mut deferred: Vec<(usize, Vec<u8>, i64)> = Vec::new();
        let start_ns = self.start_ns;
        let unfinalised_dt =
            self.stats.unfinalised && self.stats.unfinalised_flags & UNFIN_DT_LENGTH != 0;
        let last = blocks.len().saturating_sub(1);
        for (b, block) in blocks.iter().enumerate() {
            let to_end = unfinalised_dt
                && b == last
                && Some(block.offset) == last_block
                && &block.id == b"DT";
            let Some(bytes) =
                data::block_bytes(&mdf, block, to_end, &mut self.notes, &mut self.data)
            else {
                continue;
            };
            let sink = &mut self.sink;
            let values = &mut self.values;
            let stats = &mut self.stats;
            let mut on_record = |g: usize, record: &[u8]| {
                let count = &mut counts[g];
                let record_index = *count;
                *count += 1;
                stats.records += 1;
                match &handlers[g] {
                    Handler::Frames(layout) => {
                        let Some(t) = layout.time.ns(record, record_index, start_ns) else {
                            stats.bad_records += 1;
                            return;
                        };
                        let stream = stream_for(layout, &stream_of, &streams);
                        match layout.frame(record, t, stream) {
                            Some(Ok(frame)) => sink.frame(&frame),
                            Some(Err(Pending)) => {
                                deferred.push((g, record.to_vec(), t));
                            }
                            None => stats.bad_records += 1,
                        }
                    }
                    Handler::Values {
                        time,
                        data_bytes,
                        channels,
                    } => {
                        let Some(t) = time.ns(record, record_index, start_ns) else {
                            stats.bad_records += 1;
                            return;
                        };
                        for (channel, signal) in channels {
                            if channel.invalid(record, *data_bytes) {
                                continue;
                            }
                            if let Some(value) = channel.value(record) {
                                values[*signal].signal.push(t, value);
                            }
                        }
                    }
                    Handler::Vlsd(stream) => streams[*stream].extend_from_slice(record),
                    Handler::Skip => {}
                }
            };
            bytes.feed(&mut chunk, &mut |bytes| {
                splitter.feed(bytes, &mut on_record)
            });
            let read_to = block.offset + block.data.len() as u64;
            progress(read_to);
            if !self.frames_reserved && self.sink.stats.frames >= RESERVE_AFTER_FRAMES {
                self.frames_reserved = true;
                let file_bytes = self.mdf.bytes.len() as f64;
                self.sink.reserve_for(file_bytes / read_to.max(1) as f64);
            }
        }
        for (g, record, t) in deferred {
            if let Handler::Frames(layout) = &handlers[g] {
                let stream = stream_for(layout, &stream_of, &streams);
                match layout.frame(&record, t, stream) {
                    Some(Ok(frame)) => self.sink.frame(&frame),
                    _ => self.stats.bad_records += 1,
                }
            }
        }
        if let Some(id) = splitter.lost_at {
            self.notes.push(format!(
                "data group {index} (byte {offset}): a record with id {id}, which no channel group has: the rest of the group is unreadable"
            ));
        }
        let leftover = splitter.leftover_bytes();
        if leftover > 0 {
            self.stats.lost_bytes += leftover as u64;
            self.notes.push(format!(
                "data group {index} (byte {offset}): its data ends inside a record ({leftover} bytes of it lost)"
            ));
        }
    }

    /// What group `g` of data group `index` is read as; VLSD streams it needs are made.
    fn handler(
        &mut self,
        index: usize,
        g: usize,
        group: &Group<'_>,
        groups: &[Group<'_>],
        streams: &mut Vec<Vec<u8>>,
        stream_of: &mut HashMap<u64, usize>,
    ) -> Handler {
        let label = group_label(index, g, group);
        if group.is_vlsd() {
            return Handler::Vlsd(new_stream(streams, stream_of, group.block.offset));
        }
        let Some(time) = group.master().and_then(Time::of) else {
            self.stats.skip(format!(
                "{label}: no time master channel: its channels skipped"
            ));
            return Handler::Skip;
        };
        if let Some(layout) = bus::bus_layout(group, time) {
            if let Some(DataBytes::Vlsd { link, .. }) = &layout.data {
                let link = *link;
                let in_group = groups.iter().any(|other| other.block.offset == link);
                if !stream_of.contains_key(&link) {
                    let stream = new_stream(streams, stream_of, link);
                    if !in_group {
                        streams[stream] = self.signal_data(link);
                    }
                }
            }
            self.stats.bus_groups += 1;
            return Handler::Frames(Box::new(layout));
        }
        if group
            .channels
            .iter()
            .any(|c| c.name.contains("_DataFrame") || c.name.contains("_Frame"))
        {
            self.stats.skip(format!(
                "{label}: bus logging other than CAN (LIN, FlexRay, Ethernet) is not read"
            ));
            return Handler::Skip;
        }
        // Samples reserved up front: the group's cycle count, bounded by what the file
        // could hold at 8:1 compression (a hostile count reserves no more than that).
        // Each channel's reservation comes out of the file's (`reserve_left`).
        let cycles = group.block.u64_at(8);
        let most = (self.mdf.bytes.len() as u64 / group.record_bytes().max(1) as u64)
            .saturating_mul(8)
            .min(MAX_RESERVED_SAMPLES);
        let per_channel = cycles.min(most);
        let mut channels = Vec::new();
        for channel in &group.channels {
            if channel.cn_type != CN_FIXED || channel.sync_type != 0 {
                continue;
            }
            if !channel.field.numeric() {
                let what = match channel.field.kind {
                    Kind::Other(6..=9) => "a string".to_string(),
                    Kind::Bytes => "a byte array".to_string(),
                    _ => format!("{} bits of a type read as no number", channel.field.bits),
                };
                self.stats
                    .skip(format!("{label}: `{}` is {what}: skipped", channel.name));
                continue;
            }
            if let Conversion::Unsupported(_) = channel.conversion {
                self.stats.skip(format!(
                    "{label}: `{}` has a {} conversion, which is not read: skipped",
                    channel.name,
                    channel.conversion.describe()
                ));
                continue;
            }
            let signal = self.values.len();
            let mut data = SignalData::new(channel.name.clone(), channel.unit.clone());
            let reserve = per_channel.min(self.reserve_left);
            self.reserve_left -= reserve;
            data.time_ns.reserve(reserve as usize);
            data.values.reserve(reserve as usize);
            self.values.push(ValueSignal {
                group: label.clone(),
                signal: data,
            });
            channels.push((channel_copy(channel), signal));
        }
        self.stats.value_groups += 1;
        self.stats.value_channels += channels.len() as u64;
        Handler::Values {
            time,
            data_bytes: group.data_bytes as usize,
            channels,
        }
    }

    /// The bytes of an SD list (VLSD data outside the records).
    fn signal_data(&mut self, link: u64) -> Vec<u8> {
        let mdf = self.mdf.clone();
        let mut out = Vec::new();
        let mut chunk = Vec::new();
        for block in data::data_blocks(&mdf, link, &mut self.data.listed, &mut self.notes) {
            if let Some(bytes) =
                data::block_bytes(&mdf, &block, false, &mut self.notes, &mut self.data)
            {
                bytes.feed(&mut chunk, &mut |bytes| out.extend_from_slice(bytes));
            }
        }
        out
    }

    fn finish(self) -> Ingest {
        let Reader {
            sink,
            mut stats,
            info,
            values,
            mut notes,
            data,
            ..
        } = self;
        stats.compressed_blocks = data.compressed_blocks;
        stats.note_damage(&mut notes);
        let mut ingest = sink.finish();
        let mut count: HashMap<String, usize> = HashMap::new();
        for name in ingest
            .table
            .signals
            .iter()
            .map(|s| &s.name)
            .chain(values.iter().map(|v| &v.signal.name))
        {
            *count.entry(name.clone()).or_default() += 1;
        }
        for ValueSignal { group, mut signal } in values {
            if count.get(&signal.name).is_some_and(|&n| n > 1) {
                signal.name = format!("{group}.{}", signal.name);
            }
            ingest.table.signals.push(signal);
        }
        ingest.info = info;
        ingest.stats.mdf4 = Some(stats);
        ingest
    }
}

fn new_stream(streams: &mut Vec<Vec<u8>>, stream_of: &mut HashMap<u64, usize>, key: u64) -> usize {
    *stream_of.entry(key).or_insert_with(|| {
        streams.push(Vec::new());
        streams.len() - 1
    })
}

fn stream_for<'s>(
    layout: &BusLayout,
    stream_of: &HashMap<u64, usize>,
    streams: &'s [Vec<u8>],
) -> Option<&'s [u8]> {
    match &layout.data {
        Some(DataBytes::Vlsd { link, .. }) => stream_of.get(link).map(|&s| streams[s].as_slice()),
        _ => None,
    }
}

/// A channel for a value handler (no members, no links needed).
fn channel_copy(channel: &Channel) -> Channel {
    Channel {
        offset: channel.offset,
        name: String::new(),
        unit: String::new(),
        cn_type: channel.cn_type,
        sync_type: channel.sync_type,
        field: channel.field,
        conversion: channel.conversion,
        invalid_bit: channel.invalid_bit,
        all_invalid: channel.all_invalid,
        members: Vec::new(),
        data_link: 0,
    }
}

/// How a channel group is named in messages and on name clashes: its acquisition name,
/// else `DG<n>.CG<m>`.
fn group_label(dg: usize, cg: usize, group: &Group<'_>) -> String {
    if group.acquisition.is_empty() {
        format!("DG{dg}.CG{cg}")
    } else {
        group.acquisition.clone()
    }
}

/// The HD start time as ISO 8601: local time without offset when the flags say local
/// (bit 0), with the time zone and DST offsets when valid (bit 1), else UTC (`Z`).
fn iso8601(start_ns: i64, tz_min: i16, dst_min: i16, flags: u8) -> String {
    let local = flags & 1 != 0;
    let offsets = !local && flags & 2 != 0;
    let offset_min = if offsets {
        i64::from(tz_min) + i64::from(dst_min)
    } else {
        0
    };
    let ns = start_ns.saturating_add(offset_min.saturating_mul(60_000_000_000));
    let seconds = ns.div_euclid(1_000_000_000);
    let millis = ns.rem_euclid(1_000_000_000) / 1_000_000;
    let (year, month, day) = crate::frame::civil_from_days(seconds.div_euclid(86_400));
    let of_day = seconds.rem_euclid(86_400);
    let mut out = format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}",
        of_day / 3600,
        of_day / 60 % 60,
        of_day % 60
    );
    if millis != 0 {
        out += &format!(".{millis:03}");
    }
    if local {
        return out;
    }
    if !offsets {
        out.push('Z');
        return out;
    }
    let sign = if offset_min < 0 { '-' } else { '+' };
    let abs = offset_min.abs();
    out += &format!("{sign}{:02}:{:02}", abs / 60, abs % 60);
    out
}

/// A frame in `Frame` form for tests that compare with candump output.
#[cfg(test)]
pub(crate) fn frames_of(bytes: &[u8]) -> (Vec<crate::frame::Frame>, Ingest) {
    let mut frames = Vec::new();
    let mut tap = |frame: &crate::frame::Frame| frames.push(*frame);
    let sink = FrameSink::new(None).with_tap(Some(&mut tap));
    let ingest = read(bytes, sink, &mut |_| {});
    (frames, ingest)
}
