//! Live capture at the bench: frames from a [`FrameSource`] (a SocketCAN socket, or a
//! scripted source in tests) into a crash-safe MCAP (chunks closed at least every second
//! of log time, and every second of wall time while the bus is idle), an optional
//! line-buffered candump file, and live statistics.
//!
//! The pipeline knows nothing of sockets: [`run`] pulls frames with a timeout on a
//! receiving thread, so a stop request (Ctrl-C, SIGTERM) is seen within the timeout and
//! the file is finished cleanly, and a chunk being compressed and synced never keeps
//! the socket from being drained.

#![warn(missing_docs)]

mod handoff;
pub mod live;
// SocketCAN, and every use of the Linux-only dependencies (socketcan, nix, libc), is in
// here: the pipeline below runs on any `FrameSource`.
#[cfg(target_os = "linux")]
pub mod socket;

use crate::handoff::Handoff;
use shocklog_ingest::frame::{self, Frame, FrameKind};
use shocklog_ingest::mcap::writer::{LogWriter, WriteError};
use std::io::{Seek, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// What a source gives on one call.
#[derive(Debug)]
pub enum Received {
    /// A frame, stamped with its receive time (ns since the Unix epoch).
    Frame(Frame),
    /// Nothing within the timeout.
    Idle,
    /// The source ended (the interface went away, a scripted source ran out), and why.
    Closed(String),
}

/// A source of CAN frames with receive timestamps.
pub trait FrameSource {
    /// Waits up to `timeout` for the next frame.
    fn receive(&mut self, timeout: Duration) -> std::io::Result<Received>;
    /// Frames the kernel dropped for this socket so far (SO_RXQ_OVFL), when known.
    fn kernel_drops(&self) -> Option<u64>;
}

/// Why a capture stopped early; what was written before stays readable.
#[derive(Debug, thiserror::Error)]
pub enum CaptureError {
    /// The source failed (not merely closed).
    #[error("receiving from `{iface}`")]
    Receive {
        /// The interface received from.
        iface: String,
        /// What the source reported.
        #[source]
        source: std::io::Error,
    },
    /// Writing the MCAP failed (a full disk, a closed file).
    #[error("writing the MCAP")]
    Mcap(#[from] WriteError),
    /// Writing the candump text failed.
    #[error("writing the candump file")]
    Candump(#[source] std::io::Error),
}

/// When to stop and how often to close a chunk.
#[derive(Clone, Debug)]
pub struct CaptureSettings {
    /// The interface, as the candump lines and the errors name it.
    pub(crate) iface: String,
    /// Stop after this many frames; no limit when `None`.
    pub max_frames: Option<u64>,
    /// Stop after this long (wall time); no limit when `None`.
    pub duration: Option<Duration>,
    /// Longest a chunk stays open, in log time and in wall time.
    pub(crate) chunk_interval: Duration,
    /// How long one receive call waits (the stop flag is checked between calls).
    pub(crate) poll: Duration,
}

impl CaptureSettings {
    /// No frame or time limit, chunks closed every second, the stop flag checked every
    /// 100 ms.
    pub fn new(iface: &str) -> CaptureSettings {
        CaptureSettings {
            iface: iface.to_owned(),
            max_frames: None,
            duration: None,
            chunk_interval: Duration::from_secs(1),
            poll: Duration::from_millis(100),
        }
    }
}

/// Why the capture ended.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// `max_frames` reached.
    FrameCount,
    /// `duration` reached.
    Duration,
    /// Ctrl-C or SIGTERM.
    Stopped,
    /// The source closed (the bus went away): the reason.
    SourceClosed(String),
}

/// What a capture did.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CaptureReport {
    /// Frames written, of every kind.
    pub frames: u64,
    /// Error frames among them (bus errors the controller reported).
    pub error_frames: u64,
    /// Remote (RTR) frames among them.
    pub(crate) remote_frames: u64,
    /// CAN FD frames among them.
    pub(crate) fd_frames: u64,
    /// Frames the kernel dropped (SO_RXQ_OVFL), when the source reports it.
    pub kernel_drops: Option<u64>,
    /// Chunks closed while capturing (each a point a crash cannot lose data before).
    pub(crate) chunks_closed: u64,
    /// Receive time of the first frame, ns since the Unix epoch.
    pub(crate) first_ns: Option<i64>,
    /// Receive time of the last frame, ns since the Unix epoch.
    pub(crate) last_ns: Option<i64>,
    /// Wall time since the capture started, s.
    pub wall_s: f64,
    /// Why the capture ended.
    pub ended: EndReason,
}

/// Where the frames go.
pub struct Outputs<'d, W: Write + Seek> {
    /// The MCAP, chunks closed by the capture's clock.
    pub mcap: LogWriter<'d, W>,
    /// `candump -l` lines, written through (line-buffered by the caller's writer).
    pub candump: Option<Box<dyn Write>>,
}

/// Called after every frame written: the frame, the signals the MCAP writer decoded from
/// it (DBC signal index, value), the statistics so far.
pub type LiveHook<'a> = dyn FnMut(&Frame, &[(usize, f64)], &CaptureReport) + 'a;

/// What the receiving thread hands the writing one.
enum Event {
    /// Frames in arrival order, and the kernel's drop count after the last.
    Frames(Vec<Frame>, Option<u64>),
    Idle(Option<u64>),
    End(EndReason),
    Failed(std::io::Error),
}

/// Batches queued between the receiving and the writing thread (up to about 24 MB): a
/// chunk close (compression, fdatasync) stalls the writer, never the socket reads.
const QUEUE_BATCHES: usize = 1 << 10;
/// Frames per batch: handing over one frame at a time costs a thread wake-up per frame,
/// which on a small machine is most of the work.
const BATCH_FRAMES: usize = 256;
/// The longest a frame waits in a batch, so the live view and the chunks keep up with a
/// slow bus.
const BATCH_AGE: Duration = Duration::from_millis(20);

/// Captures until a stop condition; `live` is called after every frame with the frame,
/// the signals the MCAP writer decoded from it, and the statistics (it decides itself
/// how often to draw).
///
/// One thread only receives (so the kernel's buffer is drained while a chunk is
/// compressed and synced to disk), the calling one writes.
pub fn run<W: Write + Seek>(
    source: &mut (dyn FrameSource + Send),
    outputs: &mut Outputs<'_, W>,
    settings: &CaptureSettings,
    stop: &AtomicBool,
    live: &mut LiveHook<'_>,
) -> Result<CaptureReport, CaptureError> {
    let abort = AtomicBool::new(false);
    let handoff = Handoff::new(QUEUE_BATCHES);
    std::thread::scope(|scope| {
        let (abort, handoff) = (&abort, &handoff);
        scope.spawn(move || {
            receive(source, settings, stop, abort, handoff);
            handoff.close();
        });
        let result = write(handoff, outputs, settings, live);
        // A write error: stop the receiver (it may be waiting for room in the queue).
        abort.store(true, Ordering::Relaxed);
        handoff.close();
        result
    })
}

/// The receiving thread: pulls frames until a stop condition, the source closes or the
/// writer goes away, and hands them over in batches.
fn receive(
    source: &mut (dyn FrameSource + Send),
    settings: &CaptureSettings,
    stop: &AtomicBool,
    abort: &AtomicBool,
    events: &Handoff<Event>,
) {
    let started = Instant::now();
    let mut frames = 0u64;
    let mut batch: Vec<Frame> = Vec::with_capacity(BATCH_FRAMES);
    let mut batch_started = Instant::now();
    // Hands the batch over; false when the writer is gone.
    let flush = |batch: &mut Vec<Frame>, drops: Option<u64>| -> bool {
        if batch.is_empty() {
            return true;
        }
        let full = std::mem::replace(batch, Vec::with_capacity(BATCH_FRAMES));
        events.send(Event::Frames(full, drops))
    };
    let end = loop {
        if stop.load(Ordering::Relaxed) {
            break EndReason::Stopped;
        }
        if abort.load(Ordering::Relaxed) {
            return;
        }
        if settings.duration.is_some_and(|d| started.elapsed() >= d) {
            break EndReason::Duration;
        }
        if settings.max_frames.is_some_and(|n| frames >= n) {
            break EndReason::FrameCount;
        }
        match source.receive(settings.poll) {
            Ok(Received::Frame(frame)) => {
                frames += 1;
                if batch.is_empty() {
                    batch_started = Instant::now();
                }
                batch.push(frame);
                if (batch.len() >= BATCH_FRAMES || batch_started.elapsed() >= BATCH_AGE)
                    && !flush(&mut batch, source.kernel_drops())
                {
                    return;
                }
            }
            Ok(Received::Idle) => {
                let drops = source.kernel_drops();
                if !flush(&mut batch, drops) || !events.send(Event::Idle(drops)) {
                    return;
                }
            }
            Ok(Received::Closed(reason)) => break EndReason::SourceClosed(reason),
            Err(error) => {
                flush(&mut batch, source.kernel_drops());
                events.send(Event::Failed(error));
                return;
            }
        }
    };
    if !flush(&mut batch, source.kernel_drops()) {
        return;
    }
    events.send(Event::End(end));
}

/// The writing thread: frames into the MCAP (closing chunks on time) and the candump
/// file, the report kept up to date and shown to the live hook.
fn write<W: Write + Seek>(
    queue: &Handoff<Event>,
    outputs: &mut Outputs<'_, W>,
    settings: &CaptureSettings,
    live: &mut LiveHook<'_>,
) -> Result<CaptureReport, CaptureError> {
    let started = Instant::now();
    let mut report = CaptureReport {
        frames: 0,
        error_frames: 0,
        remote_frames: 0,
        fd_frames: 0,
        kernel_drops: None,
        chunks_closed: 0,
        first_ns: None,
        last_ns: None,
        wall_s: 0.0,
        ended: EndReason::Stopped,
    };
    let interval_ns = i64::try_from(settings.chunk_interval.as_nanos()).unwrap_or(i64::MAX);
    let mut chunk_start_ns: Option<i64> = None;
    let mut chunk_opened_wall = Instant::now();
    let mut chunk_has_data = false;
    let mut line = String::with_capacity(64);
    // A receiver that vanished without an End has nothing more to give.
    while let Some(event) = queue.recv() {
        let batch = match event {
            Event::Frames(batch, drops) => {
                report.kernel_drops = drops;
                batch
            }
            Event::Idle(drops) => {
                report.kernel_drops = drops;
                // An idle bus still gets its open chunk closed within the interval.
                if chunk_has_data && chunk_opened_wall.elapsed() >= settings.chunk_interval {
                    outputs.mcap.end_chunk()?;
                    report.chunks_closed += 1;
                    chunk_has_data = false;
                    chunk_start_ns = None;
                }
                continue;
            }
            Event::End(reason) => {
                report.ended = reason;
                break;
            }
            Event::Failed(source) => {
                return Err(CaptureError::Receive {
                    iface: settings.iface.clone(),
                    source,
                })
            }
        };
        for frame in &batch {
            // Close the chunk before a frame that would make it span more than the
            // interval.
            if let Some(start) = chunk_start_ns {
                let spans = frame.timestamp_ns.saturating_sub(start) >= interval_ns;
                if spans || chunk_opened_wall.elapsed() >= settings.chunk_interval {
                    outputs.mcap.end_chunk()?;
                    report.chunks_closed += 1;
                    chunk_start_ns = None;
                }
            }
            if chunk_start_ns.is_none() {
                chunk_start_ns = Some(frame.timestamp_ns);
                chunk_opened_wall = Instant::now();
            }
            outputs.mcap.frame(frame)?;
            chunk_has_data = true;
            if let Some(candump) = outputs.candump.as_mut() {
                line.clear();
                frame::write_candump_line(frame, &settings.iface, &mut line);
                candump
                    .write_all(line.as_bytes())
                    .map_err(CaptureError::Candump)?;
            }
            report.frames += 1;
            match frame.kind {
                FrameKind::Error => report.error_frames += 1,
                FrameKind::Remote => report.remote_frames += 1,
                FrameKind::Data => {}
            }
            report.fd_frames += u64::from(frame.fd);
            report.first_ns.get_or_insert(frame.timestamp_ns);
            report.last_ns = Some(frame.timestamp_ns);
            report.wall_s = started.elapsed().as_secs_f64();
            live(frame, outputs.mcap.decoded_values(), &report);
        }
    }
    report.wall_s = started.elapsed().as_secs_f64();
    if let Some(candump) = outputs.candump.as_mut() {
        candump.flush().map_err(CaptureError::Candump)?;
    }
    Ok(report)
}

/// A file that syncs its data to the disk on every flush: the MCAP writer flushes when
/// it closes a chunk, so a power loss loses at most the open chunk.
pub struct SyncedFile(pub std::fs::File);

impl Write for SyncedFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush()?;
        self.0.sync_data()
    }
}

impl Seek for SyncedFile {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.0.seek(pos)
    }
}

#[cfg(test)]
mod tests;
