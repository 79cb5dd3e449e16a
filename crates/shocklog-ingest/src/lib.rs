//! Ingest: log files into one [`SignalTable`] plus [`IngestStats`] saying what was read
//! and what was not.
//!
//! One way in. [`read`] opens a log, tells its [`LogFormat`] from the content and hands
//! it to that format's reader; [`read_frames`] does the same for export and replay, handing every CAN frame on as it is read; both go through
//! [`OpenLog`], which callers that look at a log before reading it (its format, an MCAP
//! catalog) use themselves, so a pipe, a FIFO or `/dev/stdin` is read once, like a file;
//! [`read_from`] reads bytes already open (tests, benches, fuzz targets) in a format
//! given. Every
//! option is in [`ReadOptions`]. The parsers (candump, ASC, CSV, MCAP records) and the
//! DBC decoder work on bytes and do no I/O; only this module opens files.
//!
//! A new format is its module and an arm in the dispatch here (and its detection in
//! [`LogFormat::detect`]); a new text CAN format implements the line parser trait of
//! the text loop, which counts, decodes and reports for it.

#![warn(missing_docs)]

pub mod asc;
pub mod blf;
pub mod candump;
pub mod civil;
pub mod csv;
pub mod dbc;
mod error;
mod format;
pub mod frame;
pub mod info;
pub mod lines;
pub mod mcap;
pub mod mdf4;
pub mod motec;
pub mod names;
mod sink;
mod stats;
pub mod synthetic;
pub mod table;
mod text;
pub mod trc;

pub use error::IngestError;
pub use format::LogFormat;
pub use info::SessionInfo;
pub use sink::FrameSink;
pub use stats::{IdStats, Ingest, IngestStats, MISSING_WARN_SHARE};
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
    /// Threads that parse and decode a text log (candump, ASC, TRC) in chunks: `None`
    /// takes `RAYON_NUM_THREADS`, else the cores available. One reads line by line on
    /// the calling thread; the result is the same either way (`docs/ingest.md`).
    pub threads: Option<usize>,
    /// Bytes per chunk on several threads (default 256 KiB); tests set a few hundred, so
    /// chunk boundaries fall everywhere.
    pub chunk_bytes: Option<usize>,
}

/// Most threads one log's text ingest takes, whatever it is told.
const MAX_THREADS: usize = 64;

impl ReadOptions<'_> {
    /// The threads [`ReadOptions::threads`] resolves to: at least one.
    pub fn resolved_threads(&self) -> usize {
        self.threads
            .or_else(|| {
                std::env::var("RAYON_NUM_THREADS")
                    .ok()
                    .and_then(|v| v.trim().parse().ok())
            })
            .filter(|&n| n > 0)
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
            // A mistyped `RAYON_NUM_THREADS=100000` must not spawn that many threads.
            .min(MAX_THREADS)
    }
}

impl std::fmt::Debug for ReadOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReadOptions")
            .field("dbc", &self.dbc.map(|d| &d.origin))
            .field("csv", &self.csv)
            .field("size_bytes", &self.size_bytes)
            .field("progress", &self.progress.is_some())
            .field("threads", &self.threads)
            .field("chunk_bytes", &self.chunk_bytes)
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
            let mut bytes = Vec::with_capacity(reserve_bytes(options.size_bytes));
            reader.read_to_end(&mut bytes)?;
            let size = bytes.len() as u64;
            Ok((std::io::Cursor::new(bytes), size))
        },
    )
}

/// Where a log's DBC is when `--dbc` is not given: `STEM.dbc` beside the log.
pub fn dbc_beside(log: &Path) -> Option<PathBuf> {
    let candidate = log.with_extension("dbc");
    candidate.is_file().then_some(candidate)
}

/// A log opened once, its format told from its first bytes. A regular file is opened
/// again by the reader; a stream (a pipe, a FIFO, `/dev/stdin`, a character device),
/// which can be read only once, keeps the bytes detection read and hands them to the
/// reader ahead of the rest, so it reads like a file. [`read`] and [`read_frames`] go
/// through it; callers that look at a log before reading it (its format, an MCAP
/// catalog) open it with [`OpenLog::open`] and read it with [`OpenLog::read`].
pub struct OpenLog {
    path: PathBuf,
    shown: String,
    format: LogFormat,
    source: Source,
}

/// Where an [`OpenLog`]'s bytes come from.
enum Source {
    /// A regular file of this many bytes: opened again to read (and seekable).
    File(u64),
    /// A stream: the bytes read so far (the first 64 KiB; a whole MCAP stream, since
    /// its reader seeks) and the stream at the byte after them.
    Stream { head: Vec<u8>, rest: std::fs::File },
}

impl OpenLog {
    /// Opens `path` and tells its format from the first 64 KiB.
    pub fn open(path: &Path) -> Result<OpenLog, IngestError> {
        let shown = shocklog_output::terminal::shown_path(path);
        let read_error = |source| IngestError::Read {
            path: shown.clone(),
            source,
        };
        let mut file = std::fs::File::open(path).map_err(read_error)?;
        let metadata = file.metadata().map_err(read_error)?;
        let mut head = read_head(&mut file, &shown)?;
        let format = detect(&head, &shown)?;
        let source = if metadata.is_file() {
            Source::File(metadata.len())
        } else {
            if format == LogFormat::Mcap {
                file.read_to_end(&mut head).map_err(read_error)?;
            }
            Source::Stream { head, rest: file }
        };
        Ok(OpenLog {
            path: path.to_path_buf(),
            shown,
            format,
            source,
        })
    }

    /// The log's format.
    pub fn format(&self) -> LogFormat {
        self.format
    }

    /// The path it was opened by.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Its size in bytes where known: a regular file's, or a whole MCAP stream's.
    pub fn size_bytes(&self) -> Option<u64> {
        match &self.source {
            Source::File(size) => Some(*size),
            Source::Stream { head, .. } if self.format == LogFormat::Mcap => {
                Some(head.len() as u64)
            }
            Source::Stream { .. } => None,
        }
    }

    /// The attachments and metadata of an MCAP log; `None` for other formats.
    pub fn mcap_catalog(&self) -> Option<Result<mcap::McapStats, IngestError>> {
        if self.format != LogFormat::Mcap {
            return None;
        }
        let read_error = |source| IngestError::Read {
            path: self.shown.clone(),
            source,
        };
        Some(match &self.source {
            Source::File(size) => std::fs::File::open(&self.path)
                .and_then(|file| mcap::catalog(std::io::BufReader::new(file), *size))
                .map_err(read_error),
            Source::Stream { head, .. } => {
                mcap::catalog(std::io::Cursor::new(head.as_slice()), head.len() as u64)
                    .map_err(read_error)
            }
        })
    }

    /// Reads the log into signals, as [`read`] does.
    pub fn read(self, options: &ReadOptions<'_>) -> Result<Ingest, IngestError> {
        self.read_with(options, None)
    }

    /// Reads the log handing every CAN frame to `on_frame`, as [`read_frames`] does.
    pub fn read_frames(
        self,
        options: &ReadOptions<'_>,
        on_frame: &mut dyn FnMut(&Frame),
    ) -> Result<IngestStats, IngestError> {
        Ok(self.read_with(options, Some(on_frame))?.stats)
    }

    fn read_with(
        self,
        options: &ReadOptions<'_>,
        on_frame: Option<&mut dyn FnMut(&Frame)>,
    ) -> Result<Ingest, IngestError> {
        let size_bytes = options.size_bytes.or(self.size_bytes());
        let OpenLog {
            path,
            shown,
            format,
            source,
        } = self;
        let (head, rest) = match source {
            Source::File(_) => {
                let file = std::fs::File::open(&path).map_err(|source| IngestError::Read {
                    path: shown.clone(),
                    source,
                })?;
                (Vec::new(), file)
            }
            Source::Stream { head, rest } => (head, rest),
        };
        let stream = std::io::Cursor::new(head).chain(rest);
        let reader = std::io::BufReader::with_capacity(FILE_BUFFER_BYTES, stream);
        let mut ingest = read_format(
            reader,
            format,
            options,
            size_bytes,
            on_frame,
            &shown,
            // A file itself, unbuffered: the MCAP reader seeks from record to record and
            // reads each whole, where a buffer would refill at every seek. A stream is
            // whole in memory already.
            |reader| {
                let (head, rest) = reader.into_inner().into_inner();
                // A file is read from its start, with no head; a stream has one.
                Ok(if head.get_ref().is_empty() {
                    (Seekable::File(rest), size_bytes.unwrap_or(0))
                } else {
                    let bytes = head.into_inner();
                    let size = bytes.len() as u64;
                    (Seekable::Memory(std::io::Cursor::new(bytes)), size)
                })
            },
        )?;
        if format == LogFormat::MotecLd {
            read_ldx_beside(&path, &mut ingest);
        }
        ingest.stats.source = shown;
        Ok(ingest)
    }
}

/// Reads the `.ldx` beside a MoTeC log (same stem) into its ingest, if there is one.
fn read_ldx_beside(ld: &Path, ingest: &mut Ingest) {
    let path = ld.with_extension("ldx");
    let shown = shocklog_output::terminal::shown_path(&path);
    let bytes = match std::fs::File::open(&path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => Some(Err(e.to_string())),
        Ok(file) => {
            let mut bytes = Vec::new();
            Some(
                match file
                    .take(motec::ldx::MAX_LDX_BYTES + 1)
                    .read_to_end(&mut bytes)
                {
                    Err(e) => Err(e.to_string()),
                    Ok(_) if bytes.len() as u64 > motec::ldx::MAX_LDX_BYTES => Err(format!(
                        "it is over {} MiB (expected a few kilobytes)",
                        motec::ldx::MAX_LDX_BYTES >> 20
                    )),
                    Ok(_) => Ok(bytes),
                },
            )
        }
    };
    motec::apply_ldx(ingest, &shown, bytes);
}

/// Bytes to reserve for a log read whole, from its size where known.
fn reserve_bytes(size_bytes: Option<u64>) -> usize {
    usize::try_from(size_bytes.unwrap_or(0).min(MAX_STREAM_RESERVE_BYTES)).unwrap_or(0)
}

/// What the MCAP reader seeks in: a file, or a stream held in memory.
enum Seekable {
    File(std::fs::File),
    Memory(std::io::Cursor<Vec<u8>>),
}

impl Read for Seekable {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        match self {
            Seekable::File(file) => file.read(buf),
            Seekable::Memory(bytes) => bytes.read(buf),
        }
    }
}

impl Seek for Seekable {
    fn seek(&mut self, to: std::io::SeekFrom) -> std::io::Result<u64> {
        match self {
            Seekable::File(file) => file.seek(to),
            Seekable::Memory(bytes) => bytes.seek(to),
        }
    }
}

/// The first [`DETECT_BYTES`] of a log (fewer only at its end: a pipe gives what its
/// writer has written so far, so reads go on until there are enough).
fn read_head(file: &mut std::fs::File, shown: &str) -> Result<Vec<u8>, IngestError> {
    let mut head = Vec::with_capacity(DETECT_BYTES);
    file.take(DETECT_BYTES as u64)
        .read_to_end(&mut head)
        .map_err(|source| IngestError::Read {
            path: shown.to_owned(),
            source,
        })?;
    if head.is_empty() {
        return Err(IngestError::Empty {
            path: shown.to_owned(),
        });
    }
    Ok(head)
}

fn detect(head: &[u8], shown: &str) -> Result<LogFormat, IngestError> {
    LogFormat::detect(head).map_err(|reason| IngestError::UnknownFormat {
        path: shown.to_owned(),
        reason,
    })
}

/// Opens a log, tells its format from the content and reads it.
fn read_path(
    path: &Path,
    options: &ReadOptions<'_>,
    on_frame: Option<&mut dyn FnMut(&Frame)>,
) -> Result<Ingest, IngestError> {
    OpenLog::open(path)?.read_with(options, on_frame)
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
    let mut ingest =
        match format {
            LogFormat::CandumpLog => read_text(
                reader,
                candump::LogLines,
                options,
                on_frame,
                &mut progress,
                size_bytes,
            )
            .map_err(read_error)?,
            LogFormat::CandumpStdout => read_text(
                reader,
                candump::StdoutLines::default(),
                options,
                on_frame,
                &mut progress,
                size_bytes,
            )
            .map_err(read_error)?,
            LogFormat::Asc => read_text(
                reader,
                asc::AscParser::default(),
                options,
                on_frame,
                &mut progress,
                size_bytes,
            )
            .map_err(read_error)?,
            LogFormat::Trc => read_text(
                reader,
                trc::TrcParser::default(),
                options,
                on_frame,
                &mut progress,
                size_bytes,
            )
            .map_err(read_error)?,
            LogFormat::Blf => blf::read(
                reader,
                FrameSink::new(options.dbc).with_tap(on_frame),
                &mut progress,
                size_bytes,
            )
            .map_err(read_error)?,
            LogFormat::Mcap => {
                let (input, size) = seekable(reader).map_err(read_error)?;
                mcap::read(
                    input,
                    size,
                    FrameSink::new(options.dbc).with_tap(on_frame),
                    &mut progress,
                )
                .map_err(read_error)?
            }
            LogFormat::Mdf4 => {
                let mut bytes = Vec::with_capacity(reserve_bytes(size_bytes));
                let mut reader = reader;
                reader.read_to_end(&mut bytes).map_err(read_error)?;
                mdf4::read(
                    &bytes,
                    FrameSink::new(options.dbc).with_tap(on_frame),
                    &mut progress,
                )
            }
            LogFormat::MotecLd => {
                let mut reader = reader;
                let mut bytes = Vec::with_capacity(reserve_bytes(size_bytes));
                reader.read_to_end(&mut bytes).map_err(read_error)?;
                let mut ingest = motec::read(&bytes, &mut progress);
                if let Some(dbc) = options.dbc {
                    ingest.stats.notes.push(format!(
                        "the DBC `{}` is not used: a MoTeC log's channels are its signals",
                        dbc.origin
                    ));
                }
                ingest
            }
            LogFormat::Csv => {
                let mut ingest = csv::read(reader, &options.csv, size_bytes, &mut progress)
                    .map_err(|source| IngestError::Csv {
                        path: name.to_owned(),
                        source,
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

/// A text log through its line parser: in chunks on several threads, or line by line
/// on this one (one thread, or a tap, which sees frames as they are read).
fn read_text<'s, R: BufRead, P: text::LineParser + Clone + Send>(
    reader: R,
    parser: P,
    options: &ReadOptions<'s>,
    on_frame: Option<&'s mut (dyn FnMut(&Frame) + 's)>,
    progress: &mut dyn FnMut(u64),
    size_bytes: Option<u64>,
) -> std::io::Result<Ingest> {
    let threads = options.resolved_threads();
    if threads > 1 && on_frame.is_none() {
        let plan = text::parallel::Plan {
            threads,
            chunk_bytes: options
                .chunk_bytes
                .unwrap_or(text::parallel::DEFAULT_CHUNK_BYTES),
        };
        return text::parallel::read(reader, parser, options.dbc, progress, size_bytes, plan)
            .map(|(ingest, _)| ingest);
    }
    let sink = FrameSink::new(options.dbc).with_tap(on_frame);
    text::read(reader, parser, sink, progress, size_bytes)
}

#[cfg(test)]
mod tests;
