//! Ingest: log files into one [`SignalTable`] plus [`IngestStats`] saying what was read
//! and what was not. The text parsers (candump, ASC, CSV) and the DBC decoder work on bytes;
//! this module is the edge that opens files, detects the format from content and streams
//! lines through them.

pub mod asc;
pub mod candump;
pub mod csv;
pub mod dbc;
pub mod frame;
pub mod lines;
pub mod mcap;
pub mod names;
pub mod synthetic;
pub mod table;

use candump::{Record, StampKind, StdoutRecord};
use dbc::Dbc;
use frame::{Frame, FrameKind};
use lines::Line;
use std::collections::BTreeMap;
use std::io::BufRead;
use std::path::{Path, PathBuf};
pub use table::{SignalData, SignalTable};

/// How many malformed lines (or gaps) are kept as examples.
const EXAMPLES: usize = 10;

/// A log format, told from the file's content.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LogFormat {
    /// `candump -l` / `-L`.
    CandumpLog,
    /// candump's default stdout format.
    CandumpStdout,
    /// Vector ASC.
    Asc,
    Mcap,
    /// CSV: MoTeC i2 / AiM exports or plain, one column per signal ([`csv`]).
    Csv,
}

impl LogFormat {
    pub fn as_str(self) -> &'static str {
        match self {
            LogFormat::CandumpLog => "candump log",
            LogFormat::CandumpStdout => "candump stdout",
            LogFormat::Asc => "Vector ASC",
            LogFormat::Mcap => "MCAP",
            LogFormat::Csv => "CSV",
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum IngestError {
    #[error("cannot read `{path}`")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("`{path}` is empty")]
    Empty { path: String },
    #[error("cannot tell the format of `{path}`: {reason}; expected a candump log (`(1436509053.850870) can0 123#DEADBEEF`), candump stdout output, a Vector ASC file or a CSV with a header row")]
    UnknownFormat { path: String, reason: String },
    #[error(transparent)]
    Dbc(#[from] dbc::DbcError),
    #[error("cannot read `{path}` as CSV")]
    Csv {
        path: String,
        #[source]
        source: csv::CsvError,
    },
}

/// Per CAN ID: counts, span, gaps.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct IdStats {
    pub count: u64,
    pub first_ns: i64,
    pub last_ns: i64,
    /// Intervals longer than five times the running mean interval (and over 1 ms).
    pub gaps: u64,
    pub longest_gap_ns: i64,
    /// The first gaps: (start ns, length ns).
    pub gap_examples: Vec<(i64, i64)>,
    pub decoded: bool,
    #[serde(skip)]
    mean_interval_ns: f64,
    #[serde(skip)]
    intervals: u64,
}

impl IdStats {
    fn record(&mut self, t: i64) {
        if self.count == 0 {
            self.first_ns = t;
        } else {
            let interval = t - self.last_ns;
            let gap = self.intervals >= 8
                && interval as f64 > 5.0 * self.mean_interval_ns
                && interval > 1_000_000;
            if gap {
                self.gaps += 1;
                self.longest_gap_ns = self.longest_gap_ns.max(interval);
                if self.gap_examples.len() < EXAMPLES {
                    self.gap_examples.push((self.last_ns, interval));
                }
            } else if interval >= 0 {
                self.intervals += 1;
                let weight = if self.intervals >= 64 {
                    1.0 / 64.0
                } else {
                    1.0 / self.intervals as f64
                };
                self.mean_interval_ns += weight * (interval as f64 - self.mean_interval_ns);
            }
        }
        self.count += 1;
        self.last_ns = t;
    }

    /// Mean frame rate over the span, Hz.
    pub fn rate_hz(&self) -> f64 {
        if self.count > 1 && self.last_ns > self.first_ns {
            (self.count - 1) as f64 / ((self.last_ns - self.first_ns) as f64 * 1e-9)
        } else {
            0.0
        }
    }
}

/// What reading a log found, good and bad.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct IngestStats {
    pub source: String,
    pub format: Option<LogFormat>,
    pub lines: u64,
    pub frames: u64,
    pub remote_frames: u64,
    pub error_frames: u64,
    pub comment_lines: u64,
    /// Frames the capturing kernel dropped (candump `DROPCOUNT` lines).
    pub dropped_frames: u64,
    pub malformed_lines: u64,
    /// The first malformed lines: (line number, what was wrong).
    pub malformed_examples: Vec<(u64, String)>,
    /// Lines over the length limit (skipped whole).
    pub overlong_lines: u64,
    /// Data frames whose ID the DBC lacks.
    pub unknown_id_frames: u64,
    /// Signals a frame was too short to hold.
    pub short_frame_signals: u64,
    /// Frames whose timestamp is earlier than the previous frame's.
    pub backwards_timestamps: u64,
    /// Keyed by the ID with bit 31 for extended IDs.
    pub per_id: BTreeMap<u32, IdStats>,
    /// The ASC `date` header, the stdout timestamp reading used, and similar notes.
    pub notes: Vec<String>,
    /// MCAP files: channels, attachments, metadata, damage.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mcap: Option<mcap::McapStats>,
    /// What a CSV log held beyond lines: layout, metadata, ragged rows, bad cells.
    pub csv: Option<csv::CsvStats>,
}

impl IngestStats {
    /// Lines that could not be read at all: the figure behind exit code 3.
    pub fn unreadable_lines(&self) -> u64 {
        self.malformed_lines + self.overlong_lines
    }

    /// CSV rows read only in part (wrong field count) and cells of numeric columns that
    /// were not numbers: with [`Self::unreadable_lines`], the figures behind exit code 3.
    pub fn partly_read(&self) -> (u64, u64) {
        self.csv
            .as_ref()
            .map_or((0, 0), |c| (c.ragged_rows, c.non_numeric_cells))
    }

    fn malformed(&mut self, line: u64, reason: impl Into<String>) {
        self.malformed_lines += 1;
        if self.malformed_examples.len() < EXAMPLES {
            self.malformed_examples.push((line, reason.into()));
        }
    }
}

/// A log read into signals.
#[derive(Debug, Default)]
pub struct Ingest {
    pub table: SignalTable,
    pub stats: IngestStats,
}

/// Sniffs the format from the first bytes.
pub fn detect_format(head: &[u8]) -> Result<LogFormat, String> {
    if head.starts_with(b"\x89MCAP") {
        return Ok(LogFormat::Mcap);
    }
    if head.is_empty() {
        return Err("it is empty".into());
    }
    let mut binary = 0usize;
    for line in head.split(|&b| b == b'\n').take(200) {
        let text = line.trim_ascii();
        if text.is_empty() || text.starts_with(b"#") {
            continue;
        }
        if text
            .iter()
            .any(|&b| b == 0 || (b < 0x20 && b != b'\t' && b != b'\r'))
        {
            binary += 1;
            continue;
        }
        let lower = text.to_ascii_lowercase();
        if [
            "date ",
            "base ",
            "begin triggerblock",
            "// version",
            "internal events",
            "no internal events",
        ]
        .iter()
        .any(|p| lower.starts_with(p.as_bytes()))
        {
            return Ok(LogFormat::Asc);
        }
        if matches!(candump::parse_log_line(text), Record::Frame(_)) {
            return Ok(LogFormat::CandumpLog);
        }
        if matches!(candump::parse_stdout_line(text), StdoutRecord::Frame { .. }) {
            return Ok(LogFormat::CandumpStdout);
        }
        if matches!(asc::AscParser::default().parse_line(text), Record::Frame(_)) {
            return Ok(LogFormat::Asc);
        }
    }
    // No CAN frame anywhere: CSV, when it looks like delimited text.
    if csv::looks_like_csv(head) {
        return Ok(LogFormat::Csv);
    }
    Err(if binary > 0 {
        "it looks binary and has no recognisable line".into()
    } else {
        "no line in its first kilobytes is a CAN frame in a known format".into()
    })
}

/// Where a log's DBC is: `--dbc`, else `STEM.dbc` beside the log.
pub fn dbc_beside(log: &Path) -> Option<PathBuf> {
    let candidate = log.with_extension("dbc");
    candidate.is_file().then_some(candidate)
}

/// The format of a log file, from its first 64 KiB.
pub fn sniff_format(path: &Path) -> Result<LogFormat, IngestError> {
    let shown = path.display().to_string();
    let read_error = |source| IngestError::Read {
        path: shown.clone(),
        source,
    };
    let file = std::fs::File::open(path).map_err(read_error)?;
    let mut reader = std::io::BufReader::with_capacity(64 * 1024, file);
    let head = reader.fill_buf().map_err(read_error)?;
    if head.is_empty() {
        return Err(IngestError::Empty { path: shown });
    }
    detect_format(head).map_err(|reason| IngestError::UnknownFormat {
        path: shown.clone(),
        reason,
    })
}

/// Reads a CAN log file, decoding with `dbc` when given. `progress(bytes_read)` is
/// called now and then.
pub fn read_can_log(
    path: &Path,
    dbc: Option<&Dbc>,
    progress: &mut dyn FnMut(u64),
) -> Result<Ingest, IngestError> {
    read_log(path, dbc, &csv::CsvOptions::default(), progress)
}

/// Reads a log file of any supported format: CAN logs decoded with `dbc`, CSV logs
/// with `csv_options` (they need no DBC; one given is ignored with a note).
pub fn read_log(
    path: &Path,
    dbc: Option<&Dbc>,
    csv_options: &csv::CsvOptions,
    progress: &mut dyn FnMut(u64),
) -> Result<Ingest, IngestError> {
    read_into(path, FrameSink::new(dbc), csv_options, progress)
}

/// Reads a log's frames without decoding, handing each to `on_frame` in file order
/// (export to MCAP, replay); the stats say what was read.
pub fn read_frames(
    path: &Path,
    progress: &mut dyn FnMut(u64),
    on_frame: &mut dyn FnMut(&Frame),
) -> Result<IngestStats, IngestError> {
    let sink = FrameSink::new(None).with_tap(on_frame);
    Ok(read_into(path, sink, &csv::CsvOptions::default(), progress)?.stats)
}

/// Opens a log, tells its format from the content and streams it into `sink` (a CSV
/// into its own reader: it has no frames).
pub fn read_into(
    path: &Path,
    sink: FrameSink<'_>,
    csv_options: &csv::CsvOptions,
    progress: &mut dyn FnMut(u64),
) -> Result<Ingest, IngestError> {
    let shown = path.display().to_string();
    let read_error = |source| IngestError::Read {
        path: shown.clone(),
        source,
    };
    let file = std::fs::File::open(path).map_err(read_error)?;
    let mut reader = std::io::BufReader::with_capacity(1 << 20, file);
    let head = reader.fill_buf().map_err(read_error)?;
    if head.is_empty() {
        return Err(IngestError::Empty { path: shown });
    }
    let format = detect_format(&head[..head.len().min(64 * 1024)]).map_err(|reason| {
        IngestError::UnknownFormat {
            path: shown.clone(),
            reason,
        }
    })?;
    if format == LogFormat::Csv {
        let mut ingest =
            csv::read_csv(reader, csv_options, progress).map_err(|source| IngestError::Csv {
                path: shown.clone(),
                source,
            })?;
        if let Some(dbc) = sink.dbc {
            ingest.stats.notes.push(format!(
                "the DBC `{}` is not used: a CSV's columns are its signals",
                dbc.origin
            ));
        }
        ingest.stats.source = shown;
        return Ok(ingest);
    }
    let size = std::fs::metadata(path).map(|m| m.len()).ok();
    let mut ingest = if format == LogFormat::Mcap {
        let file = reader.into_inner();
        mcap::read_mcap_into(file, size.unwrap_or(0), sink, progress).map_err(read_error)?
    } else {
        ingest_lines_into(reader, format, sink, progress, size).map_err(read_error)?
    };
    ingest.stats.source = shown;
    Ok(ingest)
}

/// Streams lines of a known text format through its parser and the decoder.
pub fn ingest_lines<R: BufRead>(
    reader: R,
    format: LogFormat,
    dbc: Option<&Dbc>,
    progress: &mut dyn FnMut(u64),
) -> std::io::Result<Ingest> {
    ingest_lines_sized(reader, format, dbc, progress, None)
}

/// [`ingest_lines`] knowing the input's size in bytes: the signal columns are reserved
/// once from the first frames' mix instead of growing by doubling (which costs copies and
/// page faults on a large log).
pub fn ingest_lines_sized<R: BufRead>(
    reader: R,
    format: LogFormat,
    dbc: Option<&Dbc>,
    progress: &mut dyn FnMut(u64),
    size_bytes: Option<u64>,
) -> std::io::Result<Ingest> {
    if format == LogFormat::Csv {
        // Not a frame format: the CSV reader with detected settings; a CSV without a
        // usable layout is invalid data here.
        return csv::read_csv(reader, &csv::CsvOptions::default(), progress).map_err(|error| {
            match error {
                csv::CsvError::Io(io) => io,
                other => std::io::Error::new(std::io::ErrorKind::InvalidData, other.to_string()),
            }
        });
    }
    ingest_lines_into(reader, format, FrameSink::new(dbc), progress, size_bytes)
}

/// Streams lines of a known text format into `sink` (one with a tap, say).
pub fn ingest_lines_with<R: BufRead>(
    reader: R,
    format: LogFormat,
    sink: FrameSink<'_>,
) -> std::io::Result<Ingest> {
    ingest_lines_into(reader, format, sink, &mut |_| {}, None)
}

fn ingest_lines_into<R: BufRead>(
    reader: R,
    format: LogFormat,
    mut sink: FrameSink<'_>,
    progress: &mut dyn FnMut(u64),
    size_bytes: Option<u64>,
) -> std::io::Result<Ingest> {
    sink.stats.format = Some(format);
    let mut asc = asc::AscParser::default();
    let mut clock = StdoutClock::default();
    let lines = lines::for_each_line(reader, progress, |number, bytes_before, line| {
        if number == RESERVE_AFTER_LINES {
            if let Some(total) = size_bytes {
                sink.reserve_for(total as f64 / bytes_before.max(1) as f64);
            }
        }
        let text = match line {
            Line::Text(text) => text,
            Line::Overlong(length) => {
                sink.stats.overlong_lines += 1;
                sink.stats.malformed_examples_push(
                    number,
                    format!(
                        "line of {length} bytes skipped (limit {})",
                        lines::MAX_LINE_BYTES
                    ),
                );
                return Ok(());
            }
        };
        let record = match format {
            LogFormat::CandumpLog => candump::parse_log_line(text),
            LogFormat::Asc => asc.parse_line(text),
            LogFormat::CandumpStdout => match candump::parse_stdout_line(text) {
                StdoutRecord::Frame { frame, stamp } => {
                    for frame in clock.push(frame, stamp) {
                        sink.frame(&frame);
                    }
                    return Ok(());
                }
                StdoutRecord::Other(record) => record,
            },
            LogFormat::Mcap => Record::Malformed("MCAP is not a line format"),
            LogFormat::Csv => Record::Malformed("CSV is read by `ingest::csv::read_csv`"),
        };
        match record {
            Record::Frame(frame) => sink.frame(&frame),
            Record::Comment => sink.stats.comment_lines += 1,
            Record::DropCount(n) => {
                sink.stats.dropped_frames = sink.stats.dropped_frames.saturating_add(n)
            }
            Record::Malformed(reason) => sink.stats.malformed(number, reason),
        }
        Ok::<(), std::io::Error>(())
    })?;
    for frame in clock.finish() {
        sink.frame(&frame);
    }
    if let Some(mode) = clock.mode_note() {
        sink.stats.notes.push(mode);
    }
    if let Some(date) = asc.date.take() {
        sink.stats.notes.push(format!("ASC date header: {date}"));
    }
    sink.stats.lines = lines;
    Ok(sink.finish())
}

impl IngestStats {
    fn malformed_examples_push(&mut self, line: u64, reason: String) {
        if self.malformed_examples.len() < EXAMPLES {
            self.malformed_examples.push((line, reason));
        }
    }
}

/// The most memory reserved for signal columns from a size estimate.
const MAX_RESERVE_BYTES: f64 = 1024.0 * 1024.0 * 1024.0;

/// Lines after which the signal columns are sized from the frames so far.
const RESERVE_AFTER_LINES: u64 = 1 << 14;

/// Takes frames from any reader: counts them and decodes them into the table.
pub struct FrameSink<'a> {
    dbc: Option<&'a Dbc>,
    pub table: SignalTable,
    pub stats: IngestStats,
    last_ns: Option<i64>,
    /// Per-ID statistics, found through a direct table for standard IDs and a map for
    /// extended ones; gathered into `stats.per_id` at the end.
    ids: Vec<(u32, IdStats)>,
    standard_slots: Vec<u32>,
    extended_slots: std::collections::HashMap<u32, u32>,
    /// Sees every frame as read (export to MCAP, replay).
    tap: Option<&'a mut dyn FnMut(&Frame)>,
}

impl<'a> FrameSink<'a> {
    pub fn has_dbc(&self) -> bool {
        self.dbc.is_some()
    }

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
        FrameSink {
            dbc,
            table,
            stats: IngestStats::default(),
            last_ns: None,
            ids: Vec::new(),
            standard_slots: vec![u32::MAX; 0x800],
            extended_slots: std::collections::HashMap::new(),
            tap: None,
        }
    }

    /// A sink that also hands every frame to `tap`.
    pub fn with_tap(mut self, tap: &'a mut dyn FnMut(&Frame)) -> FrameSink<'a> {
        self.tap = Some(tap);
        self
    }

    #[inline]
    pub fn frame(&mut self, frame: &Frame) {
        if let Some(tap) = self.tap.as_mut() {
            tap(frame);
        }
        self.stats.frames += 1;
        if self.last_ns.is_some_and(|last| frame.timestamp_ns < last) {
            self.stats.backwards_timestamps += 1;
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
        let slot = if key < 0x800 {
            &mut self.standard_slots[key as usize]
        } else {
            self.extended_slots.entry(key).or_insert(u32::MAX)
        };
        if *slot == u32::MAX {
            *slot = self.ids.len() as u32;
            self.ids.push((key, IdStats::default()));
        }
        let id_stats = &mut self.ids[*slot as usize].1;
        id_stats.record(frame.timestamp_ns);
        let Some(dbc) = self.dbc else {
            return;
        };
        let signals = &mut self.table.signals;
        let t = frame.timestamp_ns;
        match dbc.decode(key, frame.payload(), |index, value| {
            signals[index].push(t, value)
        }) {
            Some(decoded) => {
                id_stats.decoded = true;
                self.stats.short_frame_signals += u64::from(decoded.skipped_short);
            }
            None => self.stats.unknown_id_frames += 1,
        }
    }

    /// Reserves every signal column for `factor` times the samples it has now (plus a
    /// tenth). The estimate comes from the file size, which junk can inflate, so at most
    /// `MAX_RESERVE_BYTES` are reserved up front; real data beyond grows as usual.
    pub fn reserve_for(&mut self, factor: f64) {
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

    pub fn finish(mut self) -> Ingest {
        self.stats.per_id.extend(self.ids);
        Ingest {
            table: self.table,
            stats: self.stats,
        }
    }
}

/// candump stdout timestamps `(000.000123)` are either `-tz` (since start) or `-td`
/// (since the previous frame); they look alike. The first frames are held back until
/// the reading is clear: any decrease among them means deltas.
#[derive(Default)]
struct StdoutClock {
    pending: Vec<Frame>,
    decided: Option<bool>,
    elapsed_ns: i64,
}

const CLOCK_LOOKAHEAD: usize = 32;

impl StdoutClock {
    fn push(&mut self, frame: Frame, stamp: StampKind) -> Vec<Frame> {
        if stamp != StampKind::Absolute {
            // No stamp or a date and time: nothing to decide.
            return vec![frame];
        }
        match self.decided {
            Some(delta) => vec![self.apply(frame, delta)],
            None => {
                self.pending.push(frame);
                let decreasing = self
                    .pending
                    .windows(2)
                    .any(|w| w[1].timestamp_ns <= w[0].timestamp_ns);
                if decreasing || self.pending.len() >= CLOCK_LOOKAHEAD {
                    self.decided = Some(decreasing);
                    self.flush()
                } else {
                    Vec::new()
                }
            }
        }
    }

    fn apply(&mut self, mut frame: Frame, delta: bool) -> Frame {
        if delta {
            self.elapsed_ns = self.elapsed_ns.saturating_add(frame.timestamp_ns);
            frame.timestamp_ns = self.elapsed_ns;
        }
        frame
    }

    fn flush(&mut self) -> Vec<Frame> {
        let delta = self.decided.unwrap_or(false);
        let pending = std::mem::take(&mut self.pending);
        pending.into_iter().map(|f| self.apply(f, delta)).collect()
    }

    fn finish(&mut self) -> Vec<Frame> {
        if self.decided.is_none() && !self.pending.is_empty() {
            let decreasing = self
                .pending
                .windows(2)
                .any(|w| w[1].timestamp_ns <= w[0].timestamp_ns);
            self.decided = Some(decreasing);
        }
        self.flush()
    }

    fn mode_note(&self) -> Option<String> {
        match self.decided {
            Some(true) => Some("timestamps read as -td deltas (they decrease) and summed".into()),
            Some(false) => {
                Some("timestamps read as absolute (-ta epoch or -tz since start)".into())
            }
            None => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str, format: LogFormat, dbc: Option<&Dbc>) -> Ingest {
        ingest_lines(text.as_bytes(), format, dbc, &mut |_| {}).unwrap()
    }

    fn test_dbc() -> Dbc {
        Dbc::from_bytes(
            b"VERSION \"\"\n\nNS_ :\n\nBS_:\n\nBU_: ECU\n\nBO_ 256 POTS: 4 ECU\n SG_ FL : 0|16@1+ (0.01,0) [0|0] \"mm\" ECU\n SG_ FR : 16|16@1+ (0.01,0) [0|0] \"mm\" ECU\n",
            "t.dbc",
        )
        .unwrap()
    }

    #[test]
    fn formats_are_told_from_content() {
        assert_eq!(
            detect_format(b"(1.000000) can0 123#00\n"),
            Ok(LogFormat::CandumpLog)
        );
        assert_eq!(
            detect_format(b"  can0  123   [1]  00\n"),
            Ok(LogFormat::CandumpStdout)
        );
        assert_eq!(
            detect_format(b"date Mon Jul 10 08:30:53 2015\nbase hex\n"),
            Ok(LogFormat::Asc)
        );
        assert_eq!(
            detect_format(b"   0.001 1 123 Rx d 1 00\n"),
            Ok(LogFormat::Asc)
        );
        assert_eq!(detect_format(b"\x89MCAP0\r\n"), Ok(LogFormat::Mcap));
        // No CAN frame, delimited text: CSV.
        assert_eq!(detect_format(b"time,value\n1,2\n"), Ok(LogFormat::Csv));
        assert_eq!(
            detect_format(b"\"Format\",\"MoTeC CSV File\"\n"),
            Ok(LogFormat::Csv)
        );
        assert!(detect_format(b"no frame and no delimiter\n").is_err());
        assert!(detect_format(b"\x00\x01\x02\x03\n")
            .unwrap_err()
            .contains("binary"));
    }

    #[test]
    fn garbage_between_valid_lines_is_counted_and_the_rest_decoded() {
        let text = "(1.000000) can0 100#10270000\n\
                    \x00\x01binary junk\n\
                    (1.001000) can0 100#20270000\n\
                    not a frame\n\
                    (1.002000) can0 555#00\n\
                    (1.003000) can0 100#3027\n\
                    (1.004000) can0 20000080#0000000000000000\n\
                    DROPCOUNT: dropped 2 CAN frames on 'can0' socket (total drops 2)\n";
        let dbc = test_dbc();
        let ingest = read(text, LogFormat::CandumpLog, Some(&dbc));
        let s = &ingest.stats;
        assert_eq!((s.lines, s.frames, s.malformed_lines), (8, 5, 2));
        assert_eq!(
            s.malformed_examples.iter().map(|e| e.0).collect::<Vec<_>>(),
            vec![2, 4]
        );
        assert_eq!(
            (s.unknown_id_frames, s.error_frames, s.dropped_frames),
            (1, 1, 2)
        );
        assert_eq!(s.short_frame_signals, 1, "the 2-byte frame lacks FR");
        let fl = ingest.table.get("POTS.FL").unwrap();
        assert_eq!(
            fl.time_ns,
            vec![1_000_000_000, 1_001_000_000, 1_003_000_000]
        );
        assert!((fl.values[0] - 100.0).abs() < 1e-9);
        assert_eq!(ingest.table.get("POTS.FR").unwrap().len(), 2);
        assert_eq!(s.per_id[&0x100].count, 3);
    }

    #[test]
    fn gaps_are_found_per_id() {
        let mut text = String::new();
        for i in 0..20 {
            let t = if i < 10 { i } else { i + 50 };
            text += &format!("({}.{:06}) can0 100#00000000\n", 1, t * 1000);
        }
        let ingest = read(&text, LogFormat::CandumpLog, None);
        let id = &ingest.stats.per_id[&0x100];
        assert_eq!(id.gaps, 1);
        assert_eq!(id.gap_examples, vec![(1_009_000_000, 51_000_000)]);
    }

    #[test]
    fn stdout_delta_timestamps_are_summed() {
        let text = " (000.000000)  can0  100   [4]  10 27 00 00\n (000.010000)  can0  100   [4]  10 27 00 00\n (000.010000)  can0  100   [4]  10 27 00 00\n (000.009000)  can0  100   [4]  10 27 00 00\n";
        let ingest = read(text, LogFormat::CandumpStdout, None);
        let id = &ingest.stats.per_id[&0x100];
        assert_eq!((id.first_ns, id.last_ns), (0, 29_000_000));
        assert!(ingest.stats.notes[0].contains("-td"));
        let text = " (000.000000)  can0  100   [4]  10 27 00 00\n (000.010000)  can0  100   [4]  10 27 00 00\n (000.020000)  can0  100   [4]  10 27 00 00\n";
        let ingest = read(text, LogFormat::CandumpStdout, None);
        assert_eq!(ingest.stats.per_id[&0x100].last_ns, 20_000_000);
    }

    #[test]
    fn huge_dropcounts_saturate_and_constant_deltas_are_deltas() {
        let text = "DROPCOUNT: dropped 9999999999999999999 CAN frames\nDROPCOUNT: dropped 9999999999999999999 CAN frames\n";
        assert_eq!(
            read(text, LogFormat::CandumpLog, None).stats.dropped_frames,
            u64::MAX
        );
        // Regression: `candump -td` on a periodic bus gives equal deltas, never decreasing.
        let line = " (000.010000)  can0  100   [1]  00\n";
        let ingest = read(&line.repeat(5), LogFormat::CandumpStdout, None);
        assert_eq!(ingest.stats.per_id[&0x100].last_ns, 50_000_000);
        assert_eq!(ingest.stats.backwards_timestamps, 0);
    }

    #[test]
    fn csv_through_ingest_lines_uses_the_csv_reader() {
        let ingest = read("time,a\n0.5,2\n", LogFormat::Csv, None);
        assert_eq!(ingest.table.get("a").unwrap().time_ns, vec![500_000_000]);
        let error = ingest_lines(&b"1,2\n"[..], LogFormat::Csv, None, &mut |_| {}).unwrap_err();
        assert_eq!(error.kind(), std::io::ErrorKind::InvalidData);
        assert!(error.to_string().contains("no header row"), "{error}");
    }

    #[test]
    fn overlong_lines_count_as_unreadable() {
        let mut text = "(1.000000) can0 100#10270000\n".to_string();
        text += &"x".repeat(lines::MAX_LINE_BYTES * 3);
        text += "\n(1.001000) can0 100#10270000\n";
        let ingest = read(&text, LogFormat::CandumpLog, None);
        assert_eq!(
            (
                ingest.stats.frames,
                ingest.stats.overlong_lines,
                ingest.stats.unreadable_lines()
            ),
            (2, 1, 1)
        );
    }
}
