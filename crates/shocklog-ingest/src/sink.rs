//! Where every CAN reader's frames go: counted per ID, decoded through the DBC into the
//! signal table, and handed to a tap (export, replay) when one is given.

use crate::dbc::Dbc;
use crate::frame::{Frame, FrameKind};
use crate::stats::{IdStats, Ingest, IngestStats};
use crate::table::{SignalData, SignalTable};
use std::collections::HashMap;

/// The most memory reserved for signal columns from a size estimate, bytes.
const MAX_RESERVE_BYTES: f64 = 1024.0 * 1024.0 * 1024.0;

/// Most CAN IDs given statistics of their own: a bus has a few hundred; a log of millions
/// of distinct IDs (junk, or a hostile file) would otherwise hold a gigabyte of them.
/// Frames of further IDs are counted (and decoded) all the same.
pub const MAX_TRACKED_IDS: usize = 1 << 16;

/// What a chunk's sink ends with ([`FrameSink::into_chunk`]).
pub(crate) struct ChunkFrames {
    table: SignalTable,
    stats: IngestStats,
    /// Per tracked ID, in the order the chunk met them: counts and bins of the chunk.
    ids: Vec<(u32, IdStats)>,
    /// The frame times of each of `ids`.
    times: Vec<Vec<i64>>,
    first_ns: Option<i64>,
    last_ns: Option<i64>,
}

/// Takes frames from any source (a log reader, a simulation, a capture): counts them
/// and decodes them into a [`SignalTable`].
pub struct FrameSink<'a> {
    dbc: Option<&'a Dbc>,
    pub(crate) table: SignalTable,
    pub(crate) stats: IngestStats,
    /// The first frame's timestamp and the last one's (of every kind).
    first_ns: Option<i64>,
    last_ns: Option<i64>,
    /// Per-ID statistics, found through a direct table for standard IDs and a map for
    /// extended ones; gathered into `stats.per_id` at the end.
    ids: Vec<(u32, IdStats)>,
    standard_slots: Vec<u32>,
    extended_slots: HashMap<u32, u32>,
    /// For a chunk of a log read in chunks: every tracked ID's frame times, by slot, for
    /// the merge to replay what depends on the frames before the chunk.
    chunk_times: Option<Vec<Vec<i64>>>,
    /// Sees every frame as read (export to MCAP, replay).
    tap: Option<&'a mut dyn FnMut(&Frame)>,
}

impl<'a> FrameSink<'a> {
    /// A sink decoding with `dbc` (every frame only counted without one).
    pub fn new(dbc: Option<&'a Dbc>) -> FrameSink<'a> {
        let table = SignalTable {
            signals: dbc
                .map(|d| {
                    d.signals
                        .iter()
                        .map(|info| SignalData {
                            labels: info.labels.clone(),
                            ..SignalData::new(info.name.clone(), info.unit.clone())
                        })
                        .collect()
                })
                .unwrap_or_default(),
        };
        FrameSink::with_table(dbc, table)
    }

    /// A sink decoding with `dbc` into `table` (`dbc`'s signals, in order).
    fn with_table(dbc: Option<&'a Dbc>, table: SignalTable) -> FrameSink<'a> {
        FrameSink {
            dbc,
            table,
            stats: IngestStats::default(),
            first_ns: None,
            last_ns: None,
            ids: Vec::new(),
            standard_slots: vec![u32::MAX; 0x800],
            extended_slots: HashMap::new(),
            chunk_times: None,
            tap: None,
        }
    }

    /// A sink for one chunk of a log read in chunks (no tap): its end goes to
    /// [`FrameSink::into_chunk`], then to the whole log's sink by [`FrameSink::absorb`].
    /// `reuse`, an earlier chunk's end already absorbed, lends its columns' memory (a
    /// chunk's columns then neither grow nor fault in pages again).
    pub(crate) fn for_chunk(dbc: Option<&'a Dbc>, reuse: Option<ChunkFrames>) -> FrameSink<'a> {
        let signals = dbc.map_or(0, |d| d.signals.len());
        match reuse {
            Some(used) if used.table.signals.len() == signals => FrameSink {
                chunk_times: Some(used.times),
                ids: used.ids,
                ..FrameSink::with_table(dbc, used.table)
            },
            _ => FrameSink {
                chunk_times: Some(Vec::new()),
                ..FrameSink::new(dbc)
            },
        }
    }

    /// The sink also hands every frame to `tap`, before decoding it.
    pub(crate) fn with_tap(mut self, tap: Option<&'a mut dyn FnMut(&Frame)>) -> FrameSink<'a> {
        self.tap = tap;
        self
    }

    /// Whether frames are decoded (MCAP then skips JSON copies of decoded frames).
    pub(crate) fn has_dbc(&self) -> bool {
        self.dbc.is_some()
    }

    /// Counts one frame and decodes its signals.
    #[inline]
    pub fn frame(&mut self, frame: &Frame) {
        if let Some(tap) = self.tap.as_mut() {
            tap(frame);
        }
        self.stats.frames += 1;
        match self.last_ns {
            Some(last) if frame.timestamp_ns < last => self.stats.backwards_timestamps += 1,
            Some(_) => {}
            None => self.first_ns = Some(frame.timestamp_ns),
        }
        self.last_ns = Some(frame.timestamp_ns);
        match frame.kind {
            FrameKind::Error => {
                self.stats.error_frames += 1;
                return;
            }
            FrameKind::Remote => {
                self.stats.remote_frames += 1;
                return;
            }
            FrameKind::Data => {}
        }
        let key = frame.key();
        let index = self.id_slot(key);
        match index.and_then(|i| self.ids.get_mut(i)) {
            Some((_, id_stats)) => match self.chunk_times.as_mut().zip(index) {
                None => id_stats.record(frame.timestamp_ns),
                Some((times, i)) => {
                    id_stats.record_in_chunk(frame.timestamp_ns);
                    if let Some(times) = times.get_mut(i) {
                        times.push(frame.timestamp_ns);
                    }
                }
            },
            None => self.stats.untracked_id_frames += 1,
        }
        if self.decode(frame, key) {
            if let Some((_, id_stats)) = index.and_then(|i| self.ids.get_mut(i)) {
                id_stats.decoded = true;
            }
        }
    }

    /// The index of `key`'s statistics in `ids`, made for a new ID while fewer than
    /// [`MAX_TRACKED_IDS`] are kept; `None` past that (the map stays bounded too).
    fn id_slot(&mut self, key: u32) -> Option<usize> {
        let full = self.ids.len() >= MAX_TRACKED_IDS;
        let slot = if key < 0x800 {
            &mut self.standard_slots[key as usize]
        } else if full && !self.extended_slots.contains_key(&key) {
            return None;
        } else {
            self.extended_slots.entry(key).or_insert(u32::MAX)
        };
        if *slot == u32::MAX {
            if full {
                return None;
            }
            *slot = self.ids.len() as u32;
            self.ids.push((key, IdStats::default()));
            // A reused chunk sink has spare (empty) time columns past its IDs.
            if let Some(times) = self
                .chunk_times
                .as_mut()
                .filter(|t| t.len() < self.ids.len())
            {
                times.push(Vec::new());
            }
        }
        Some(*slot as usize)
    }

    /// Decodes a data frame's signals into the table; whether the DBC knows its ID.
    fn decode(&mut self, frame: &Frame, key: u32) -> bool {
        let Some(dbc) = self.dbc else {
            return false;
        };
        let signals = &mut self.table.signals;
        let t = frame.timestamp_ns;
        match dbc.decode(key, frame.payload(), |index, value| {
            signals[index].push(t, value)
        }) {
            Some(decoded) => {
                self.stats.short_frame_signals += u64::from(decoded.skipped_short);
                true
            }
            None => {
                self.stats.unknown_id_frames += 1;
                false
            }
        }
    }

    /// Reserves every signal column for `factor` times the samples it has now (plus a
    /// tenth). The estimate comes from the file size, which junk can inflate, so at most
    /// `MAX_RESERVE_BYTES` are reserved up front; real data beyond grows as usual.
    pub(crate) fn reserve_for(&mut self, factor: f64) {
        let factor = factor.clamp(1.0, 1e6) * 1.1;
        let samples: f64 = self.table.signals.iter().map(|s| s.len() as f64).sum();
        let wanted_bytes = samples * factor * 16.0;
        let factor = if wanted_bytes > MAX_RESERVE_BYTES {
            factor * MAX_RESERVE_BYTES / wanted_bytes
        } else {
            factor
        };
        for signal in &mut self.table.signals {
            let want = (signal.len() as f64 * factor) as usize;
            signal.time_ns.reserve(want.saturating_sub(signal.len()));
            signal.values.reserve(want.saturating_sub(signal.len()));
        }
    }

    /// The end of a chunk's sink (made by [`FrameSink::for_chunk`]), for
    /// [`FrameSink::absorb`].
    pub(crate) fn into_chunk(self) -> ChunkFrames {
        ChunkFrames {
            table: self.table,
            stats: self.stats,
            times: self.chunk_times.unwrap_or_default(),
            ids: self.ids,
            first_ns: self.first_ns,
            last_ns: self.last_ns,
        }
    }

    /// Whether [`FrameSink::absorb`] can take `chunk` in: not when the chunk met more
    /// distinct IDs than are tracked (their frames' times are gone; the chunk is then
    /// read again in order).
    pub(crate) fn can_absorb(chunk: &ChunkFrames) -> bool {
        chunk.stats.untracked_id_frames == 0
    }

    /// Takes in the next chunk of the log (its lines numbered after `lines_before`): the
    /// sink ends as if the chunk's frames had come to it one by one. The columns are
    /// appended; counts add; each ID's statistics replay the chunk's times
    /// ([`IdStats::absorb`]); IDs new to the log are tracked in the order the chunk met
    /// them while there is room, as frame by frame.
    /// `chunk` is left empty (its memory kept) for [`FrameSink::for_chunk`] to reuse.
    pub(crate) fn absorb(&mut self, chunk: &mut ChunkFrames, lines_before: u64) {
        debug_assert!(FrameSink::can_absorb(chunk));
        if let (Some(last), Some(first)) = (self.last_ns, chunk.first_ns) {
            if first < last {
                self.stats.backwards_timestamps += 1;
            }
        }
        if self.first_ns.is_none() {
            self.first_ns = chunk.first_ns;
        }
        self.last_ns = chunk.last_ns.or(self.last_ns);
        for (signal, part) in self.table.signals.iter_mut().zip(&mut chunk.table.signals) {
            signal.time_ns.extend_from_slice(&part.time_ns);
            signal.values.extend_from_slice(&part.values);
            part.time_ns.clear();
            part.values.clear();
        }
        self.stats
            .absorb(std::mem::take(&mut chunk.stats), lines_before);
        for ((key, id_stats), times) in chunk.ids.drain(..).zip(&mut chunk.times) {
            match self.id_slot(key).and_then(|i| self.ids.get_mut(i)) {
                Some((_, tracked)) => tracked.absorb(id_stats, times),
                None => self.stats.untracked_id_frames += id_stats.count,
            }
            times.clear();
        }
    }

    /// The table and the counts.
    pub fn finish(mut self) -> Ingest {
        if self.stats.untracked_id_frames > 0 {
            self.stats.notes.push(format!(
                "more than {MAX_TRACKED_IDS} distinct CAN IDs: statistics kept for the first {MAX_TRACKED_IDS}; {} frames of further IDs counted (and decoded) without them",
                self.stats.untracked_id_frames
            ));
        }
        for (key, id) in &mut self.ids {
            id.finish();
            id.name = self.dbc.and_then(|d| d.message_names.get(key).cloned());
        }
        self.stats.per_id.extend(self.ids);
        Ingest {
            table: self.table,
            stats: self.stats,
            info: crate::SessionInfo::default(),
        }
    }
}
