//! A text log read on several threads: cut into chunks of whole lines (read block by
//! block, a bounded number in flight), each parsed and decoded on a worker into its own
//! columns and counts, merged in order on the calling thread into exactly what one
//! thread reading line by line gives.
//!
//! Exactness: the first chunk is read here, so the header (ASC's `base`, TRC's
//! `$COLUMNS`) sets the state every later chunk starts from ([`LineParser::fork`]). A
//! chunk whose start state turns out wrong ([`LineParser::join`]: a header line further
//! on), or that met more IDs than are tracked, is read again here, in order. Line
//! numbers are counted per chunk and offset at the merge; what each ID's statistics draw
//! from consecutive frames (gaps, the period, the frame across every chunk boundary) is
//! replayed over the chunk's frame times at the merge ([`crate::IdStats`]).

use super::chunks::{Chunk, Chunks};
use super::{read_lines, LineParser};
use crate::dbc::Dbc;
use crate::sink::{ChunkFrames, FrameSink};
use crate::stats::Ingest;
use std::collections::BTreeMap;
use std::io::{self, BufRead};
use std::sync::{mpsc, Mutex};

/// Bytes per chunk unless told otherwise: large enough that a chunk's fixed costs
/// (a sink, the merge per ID) vanish, small enough that a chunk's text and columns stay
/// in a core's cache until merged (1 MiB chunks cost a quarter more CPU here).
pub(crate) const DEFAULT_CHUNK_BYTES: usize = 256 << 10;

/// How a text log is read in chunks.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Plan {
    /// Worker threads (2 or more; one thread reads without chunks).
    pub(crate) threads: usize,
    /// Bytes per chunk.
    pub(crate) chunk_bytes: usize,
}

/// A chunk for a worker, with an absorbed chunk's memory to reuse.
struct Job<P> {
    index: usize,
    chunk: Chunk,
    start: P,
    reuse: Option<ChunkFrames>,
}

/// A chunk back from a worker, or one to be read here.
enum Done<P> {
    Parsed {
        chunk: Chunk,
        start: P,
        end: P,
        /// Boxed: the columns' headers are large beside a chunk handed back whole.
        frames: Box<ChunkFrames>,
        lines: u64,
    },
    InOrder(Chunk),
    /// The worker parsing it panicked: re-raised here when its turn comes (a worker
    /// that died silently would leave the merge waiting for it forever).
    Panicked(Box<dyn std::any::Any + Send>),
}

/// What the merge keeps: the whole log's parser state, sink and lines so far, and the
/// memory of absorbed chunks for the next ones.
struct Merge<'a, P> {
    parser: P,
    sink: FrameSink<'a>,
    lines: u64,
    bytes: u64,
    merged: Merged,
    spare_frames: Vec<ChunkFrames>,
    spare_text: Vec<Vec<u8>>,
}

impl<P: LineParser> Merge<'_, P> {
    /// Reads a chunk here, in order, from the log's own state.
    fn read_in_order(&mut self, chunk: &Chunk) {
        self.merged.in_order += 1;
        self.lines += read_lines(
            &chunk.text,
            &mut self.parser,
            &mut self.sink,
            self.lines + 1,
        );
        if let Some(length) = chunk.overlong {
            self.lines += 1;
            self.sink.stats.overlong(self.lines, length);
        }
        self.bytes += chunk.bytes;
    }

    /// Takes in the next chunk in order.
    fn take(&mut self, done: Done<P>) {
        let chunk = match done {
            Done::Parsed {
                chunk,
                start,
                end,
                mut frames,
                lines,
            } => {
                if FrameSink::can_absorb(&frames) && self.parser.join(&start, end) {
                    self.merged.apart += 1;
                    self.sink.absorb(&mut frames, self.lines);
                    self.lines += lines;
                    self.bytes += chunk.bytes;
                    self.spare_frames.push(*frames);
                } else {
                    self.read_in_order(&chunk);
                }
                chunk
            }
            Done::InOrder(chunk) => {
                self.read_in_order(&chunk);
                chunk
            }
            Done::Panicked(payload) => std::panic::resume_unwind(payload),
        };
        self.spare_text.push(chunk.text);
    }
}

/// Parses a chunk on its own, from `start`.
fn parse_apart<P: LineParser + Clone>(job: Job<P>, dbc: Option<&Dbc>) -> (usize, Done<P>) {
    let Job {
        index,
        chunk,
        start,
        reuse,
    } = job;
    let mut end = start.clone();
    let mut sink = FrameSink::for_chunk(dbc, reuse);
    let mut lines = read_lines(&chunk.text, &mut end, &mut sink, 1);
    if let Some(length) = chunk.overlong {
        lines += 1;
        sink.stats.overlong(lines, length);
    }
    sink.stats.lines = lines;
    let frames = Box::new(sink.into_chunk());
    (
        index,
        Done::Parsed {
            chunk,
            start,
            end,
            frames,
            lines,
        },
    )
}

/// How the chunks after the first were merged (for tests: that chunks were read apart
/// at all, and that the ones read again in order were).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Merged {
    /// Chunks parsed on a worker and absorbed.
    pub(crate) apart: usize,
    /// Chunks read here, in order (the first, a wrong start state, a sequential mode).
    pub(crate) in_order: usize,
}

/// Reads `reader` through `parser` on `plan.threads` workers, decoding with `dbc`;
/// `progress` hears the bytes merged after every chunk. The result equals
/// [`super::read`]'s on the same input, field for field; with it, how the chunks were
/// merged.
pub(crate) fn read<R: BufRead, P: LineParser + Clone + Send>(
    reader: R,
    parser: P,
    dbc: Option<&Dbc>,
    progress: &mut dyn FnMut(u64),
    size_bytes: Option<u64>,
    plan: Plan,
) -> io::Result<(Ingest, Merged)> {
    let mut chunks = Chunks::new(reader, plan.chunk_bytes);
    let mut merge = Merge {
        parser,
        sink: FrameSink::new(dbc),
        lines: 0,
        bytes: 0,
        merged: Merged::default(),
        spare_frames: Vec::new(),
        spare_text: Vec::new(),
    };
    if let Some(first) = chunks.next_chunk(None)? {
        merge.read_in_order(&first);
        progress(merge.bytes);
        // A log of one chunk starts no threads.
        if let Some(second) = chunks.next_chunk(None)? {
            if let Some(total) = size_bytes {
                // The columns sized once from the first chunk's mix, as the line loop does.
                merge
                    .sink
                    .reserve_for(total as f64 / merge.bytes.max(1) as f64);
            }
            read_rest(second, &mut chunks, &mut merge, dbc, progress, plan)?;
        }
    }
    let Merge {
        parser,
        mut sink,
        lines,
        bytes,
        merged,
        ..
    } = merge;
    progress(bytes);
    parser.finish(&mut sink);
    sink.stats.lines = lines;
    Ok((sink.finish(), merged))
}

/// The chunks after the first: handed to the workers (a bounded number in flight),
/// merged in order as they come back.
fn read_rest<R: BufRead, P: LineParser + Clone + Send>(
    second: Chunk,
    chunks: &mut Chunks<R>,
    merge: &mut Merge<'_, P>,
    dbc: Option<&Dbc>,
    progress: &mut dyn FnMut(u64),
    plan: Plan,
) -> io::Result<()> {
    let most_in_flight = 2 * plan.threads + 1;
    let (job_sender, jobs) = mpsc::sync_channel::<Job<P>>(plan.threads);
    let jobs = Mutex::new(jobs);
    std::thread::scope(|scope| {
        // Dropped as the scope's work ends, so the workers' `recv` ends too.
        let job_sender = job_sender;
        let (done_sender, done) = mpsc::channel::<(usize, Done<P>)>();
        // The calling thread is a worker too (between merges), so `threads` threads
        // run, not one more merging beside them.
        for _ in 1..plan.threads {
            let (jobs, done_sender) = (&jobs, done_sender.clone());
            scope.spawn(move || loop {
                // A poisoned lock: another worker panicked, and the scope re-raises it.
                let job = match jobs.lock() {
                    Ok(jobs) => jobs.recv(),
                    Err(_) => return,
                };
                let Ok(job) = job else { return };
                let index = job.index;
                let parsed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    parse_apart(job, dbc)
                }))
                .unwrap_or_else(|payload| (index, Done::Panicked(payload)));
                if done_sender.send(parsed).is_err() {
                    return;
                }
            });
        }
        drop(done_sender);
        let mut waiting: BTreeMap<usize, Done<P>> = BTreeMap::new();
        let (mut dispatched, mut merged, mut at_end) = (0usize, 0usize, false);
        let mut second = Some(second);
        loop {
            while !at_end && dispatched - merged < most_in_flight {
                let next = match second.take() {
                    Some(chunk) => Some(chunk),
                    None => chunks.next_chunk(merge.spare_text.pop())?,
                };
                let Some(chunk) = next else {
                    at_end = true;
                    break;
                };
                // Forked from the state merged so far: right unless a chunk still in
                // flight changes it (then the merge reads the later ones again).
                match merge.parser.fork() {
                    Some(start) => {
                        let job = Job {
                            index: dispatched,
                            chunk,
                            start,
                            reuse: merge.spare_frames.pop(),
                        };
                        match job_sender.try_send(job) {
                            Ok(()) => {}
                            // The workers are all busy: this thread parses it.
                            Err(mpsc::TrySendError::Full(job)) => {
                                let (index, result) = parse_apart(job, dbc);
                                waiting.insert(index, result);
                            }
                            // Every worker is gone: one panicked, and the scope re-raises it.
                            Err(mpsc::TrySendError::Disconnected(_)) => return Ok(()),
                        }
                    }
                    None => {
                        waiting.insert(dispatched, Done::InOrder(chunk));
                    }
                }
                dispatched += 1;
            }
            if let Some(next) = waiting.remove(&merged) {
                merge.take(next);
                merged += 1;
                progress(merge.bytes);
                continue;
            }
            if merged == dispatched {
                return Ok(());
            }
            // A chunk back from a worker, else the oldest job no worker has taken yet
            // parsed here, else wait for a worker.
            match done.try_recv() {
                Ok((index, result)) => {
                    waiting.insert(index, result);
                    continue;
                }
                Err(mpsc::TryRecvError::Disconnected) if plan.threads > 1 => return Ok(()),
                Err(_) => {}
            }
            // `try_lock`: a worker waiting for a job holds the lock (the queue is empty).
            let queued = jobs.try_lock().ok().and_then(|jobs| jobs.try_recv().ok());
            if let Some(job) = queued {
                let (index, result) = parse_apart(job, dbc);
                waiting.insert(index, result);
                continue;
            }
            match done.recv() {
                Ok((index, result)) => {
                    waiting.insert(index, result);
                }
                Err(_) => return Ok(()),
            }
        }
    })
}
