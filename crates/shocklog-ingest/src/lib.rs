//! Ingest: log files into one [`SignalTable`] plus [`IngestStats`] saying what was read
//! and what was not.
//!
//! One way in. [`read`] opens a log, tells its [`LogFormat`] from the content and hands
//! it to that format's reader ([`sniff_format`] only tells); [`read_frames`] does the
//! same for export and replay, handing every CAN frame on as it is read; [`read_from`]
//! reads bytes already open (tests, benches, fuzz targets) in a format given. Every
//! option is in [`ReadOptions`]. The parsers (candump, ASC, CSV, MCAP records) and the
//! DBC decoder work on bytes and do no I/O; only this module opens files.
//!
//! A new format is its module and an arm in the dispatch here (and its detection in
//! [`LogFormat::detect`]); a new text CAN format implements the line parser trait of
//! the text loop, which counts, decodes and reports for it.

#![warn(missing_docs)]

pub mod asc;
pub mod candump;
pub mod csv;
pub mod dbc;
mod error;
mod format;
pub mod frame;
pub mod lines;
pub mod mcap;
pub mod names;
mod sink;
mod stats;
pub mod synthetic;
pub mod table;
mod text;

pub use error::IngestError;
pub use format::LogFormat;
pub use sink::FrameSink;
pub use stats::{IdStats, Ingest, IngestStats};
pub use table::{SignalData, SignalTable};

use csv::CsvOptions;
use dbc::Dbc;
use format::DETECT_BYTES;
use frame::Frame;
use std::io::{BufRead, Read, Seek};
use std::path::{Path, PathBuf};

/// How logs read from memory are named in errors.
const UNNAMED: &str = "<input>";

/// The read buffer for log files, bytes: large enough that detection sees its 64 KiB
/// and the line loop rarely refills.
const FILE_BUFFER_BYTES: usize = 1 << 20;

/// Most bytes reserved up front for an MCAP read from a stream, from its size hint.
const MAX_STREAM_RESERVE_BYTES: u64 = 1 << 30;

/// How to read a log: every option any reader takes. `ReadOptions::default()` decodes
/// nothing, detects the CSV layout and reports no progress.
#[derive(Clone, Default)]
pub struct ReadOptions<'a> {
    /// The DBC to decode CAN frames with; without one frames are counted, not decoded.
    /// A CSV needs none (its columns are its signals): one given is noted as unused.
    pub dbc: Option<&'a Dbc>,
    /// How to read a CSV log (delimiter, time column); detected where unset.
    pub csv: CsvOptions,
    /// The input's size in bytes, where known: the signal columns are then reserved
    /// once from the first frames' mix instead of growing by doubling. [`read`] and
    /// [`read_frames`] take it from the file when unset.
    pub size_bytes: Option<u64>,
    /// Called now and then with the bytes read so far.
    pub progress: Option<&'a dyn Fn(u64)>,
}

impl std::fmt::Debug for ReadOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReadOptions")
            .field("dbc", &self.dbc.map(|d| &d.origin))
            .field("csv", &self.csv)
            .field("size_bytes", &self.size_bytes)
            .field("progress", &self.progress.is_some())
            .finish()
    }
}

/// Reads a log file of any supported format into signals: CAN logs decoded with
/// `options.dbc`, CSV logs with `options.csv`. Damage short of an unreadable file is
/// counted in the stats, never an error.
pub fn read(path: &Path, options: &ReadOptions<'_>) -> Result<Ingest, IngestError> {
    read_path(path, options, None)
}

/// Reads a log file, handing every CAN frame to `on_frame` in file order (export to
/// MCAP, replay); the stats say what was read. With no DBC in `options` nothing is
/// decoded.
pub fn read_frames(
    path: &Path,
    options: &ReadOptions<'_>,
    on_frame: &mut dyn FnMut(&Frame),
) -> Result<IngestStats, IngestError> {
    Ok(read_path(path, options, Some(on_frame))?.stats)
}

/// Reads a log already open, in a known `format`, handing every CAN frame to
/// `on_frame` when given. Nothing is opened or detected: the sans-I/O way in, for
/// tests, benches and fuzz targets. An MCAP stream is held in memory whole (its reader
/// seeks, to the summary at the end first); [`read`] seeks in the file instead.
pub fn read_from<R: BufRead>(
    reader: R,
    format: LogFormat,
    options: &ReadOptions<'_>,
    on_frame: Option<&mut dyn FnMut(&Frame)>,
) -> Result<Ingest, IngestError> {
    read_format(
        reader,
        format,
        options,
        options.size_bytes,
        on_frame,
        UNNAMED,
        |mut reader| {
            let reserve = options
                .size_bytes
                .unwrap_or(0)
                .min(MAX_STREAM_RESERVE_BYTES);
            let mut bytes = Vec::with_capacity(usize::try_from(reserve).unwrap_or(0));
            reader.read_to_end(&mut bytes)?;
            let size = bytes.len() as u64;
            Ok((std::io::Cursor::new(bytes), size))
        },
    )
}

/// The format of a log file, from its first 64 KiB.
pub fn sniff_format(path: &Path) -> Result<LogFormat, IngestError> {
    let shown = path.display().to_string();
    let read_error = |source| IngestError::Read {
        path: shown.clone(),
        source,
    };
    let file = std::fs::File::open(path).map_err(read_error)?;
    let mut reader = std::io::BufReader::with_capacity(DETECT_BYTES, file);
    let head = reader.fill_buf().map_err(read_error)?;
    if head.is_empty() {
        return Err(IngestError::Empty { path: shown });
    }
    LogFormat::detect(head).map_err(|reason| IngestError::UnknownFormat {
        path: shown.clone(),
        reason,
    })
}

/// Where a log's DBC is when `--dbc` is not given: `STEM.dbc` beside the log.
pub fn dbc_beside(log: &Path) -> Option<PathBuf> {
    let candidate = log.with_extension("dbc");
    candidate.is_file().then_some(candidate)
}

/// Opens a log, tells its format from the content and reads it.
fn read_path(
    path: &Path,
    options: &ReadOptions<'_>,
    on_frame: Option<&mut dyn FnMut(&Frame)>,
) -> Result<Ingest, IngestError> {
    let shown = path.display().to_string();
    let read_error = |source| IngestError::Read {
        path: shown.clone(),
        source,
    };
    let file = std::fs::File::open(path).map_err(read_error)?;
    let mut reader = std::io::BufReader::with_capacity(FILE_BUFFER_BYTES, file);
    let head = reader.fill_buf().map_err(read_error)?;
    if head.is_empty() {
        return Err(IngestError::Empty { path: shown });
    }
    let format = LogFormat::detect(&head[..head.len().min(DETECT_BYTES)]).map_err(|reason| {
        IngestError::UnknownFormat {
            path: shown.clone(),
            reason,
        }
    })?;
    let size_bytes = options
        .size_bytes
        .or_else(|| std::fs::metadata(path).map(|m| m.len()).ok());
    let mut ingest = read_format(
        reader,
        format,
        options,
        size_bytes,
        on_frame,
        &shown,
        // The file itself, unbuffered: the MCAP reader seeks from record to record and
        // reads each whole, where a buffer would refill at every seek.
        |reader| Ok((reader.into_inner(), size_bytes.unwrap_or(0))),
    )?;
    ingest.stats.source = shown;
    Ok(ingest)
}

/// The dispatch: each format to its reader. `seekable` turns the input into what MCAP
/// needs (a seekable reader and its size); `name` names the input in errors.
fn read_format<R: BufRead, S: Read + Seek>(
    reader: R,
    format: LogFormat,
    options: &ReadOptions<'_>,
    size_bytes: Option<u64>,
    on_frame: Option<&mut dyn FnMut(&Frame)>,
    name: &str,
    seekable: impl FnOnce(R) -> std::io::Result<(S, u64)>,
) -> Result<Ingest, IngestError> {
    let read_error = |source| IngestError::Read {
        path: name.to_owned(),
        source,
    };
    let mut progress = |bytes: u64| {
        if let Some(report) = options.progress {
            report(bytes);
        }
    };
    // The tap's trait-object lifetime shortened to the DBC's, so one sink holds both.
    let on_frame = on_frame.map(|tap| tap as &mut dyn FnMut(&Frame));
    let sink = || FrameSink::new(options.dbc).with_tap(on_frame);
    let mut ingest = match format {
        LogFormat::CandumpLog => {
            text::read(reader, candump::LogLines, sink(), &mut progress, size_bytes)
                .map_err(read_error)?
        }
        LogFormat::CandumpStdout => text::read(
            reader,
            candump::StdoutLines::default(),
            sink(),
            &mut progress,
            size_bytes,
        )
        .map_err(read_error)?,
        LogFormat::Asc => text::read(
            reader,
            asc::AscParser::default(),
            sink(),
            &mut progress,
            size_bytes,
        )
        .map_err(read_error)?,
        LogFormat::Mcap => {
            let (input, size) = seekable(reader).map_err(read_error)?;
            mcap::read(input, size, sink(), &mut progress).map_err(read_error)?
        }
        LogFormat::Csv => {
            let mut ingest = csv::read(reader, &options.csv, &mut progress).map_err(|source| {
                IngestError::Csv {
                    path: name.to_owned(),
                    source,
                }
            })?;
            if let Some(dbc) = options.dbc {
                ingest.stats.notes.push(format!(
                    "the DBC `{}` is not used: a CSV's columns are its signals",
                    dbc.origin
                ));
            }
            ingest
        }
    };
    ingest.stats.format = Some(format);
    Ok(ingest)
}

#[cfg(test)]
mod tests;
