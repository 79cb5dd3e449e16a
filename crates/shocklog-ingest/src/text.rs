//! The one loop every text CAN log (candump log, candump stdout, Vector ASC, PEAK TRC)
//! goes through: bounded lines in, each format's [`LineParser`] on each, frames into the
//! sink, and what was not a frame counted. On several threads ([`parallel`]) the log is
//! cut at line boundaries into chunks, each read by the same loop on its own, and the
//! chunks merged in order into what one thread gives.

mod chunks;
pub(crate) mod parallel;

use crate::candump::Record;
use crate::lines::{for_each_line, Line};
use crate::sink::FrameSink;
use crate::stats::Ingest;
use std::io::BufRead;

/// Lines after which the signal columns are sized from the frames so far.
const RESERVE_AFTER_LINES: u64 = 1 << 14;

/// A text log format's parser: one line of bytes in, no I/O. A new line format is a
/// module implementing this and an arm in the crate's format dispatch.
pub(crate) trait LineParser: Sized {
    /// Reads one line (without its line ending). A parser that must look ahead hands
    /// frames to `sink` itself, when it can, and returns `None`; others return the record.
    fn parse(&mut self, text: &[u8], sink: &mut FrameSink<'_>) -> Option<Record>;

    /// At the end of the input: frames still held back go to `sink`, notes to its stats.
    fn finish(self, _sink: &mut FrameSink<'_>) {}

    /// For a chunk read on its own thread: the parser it starts with, from this one's
    /// state after the lines read so far (the header's, in practice). `None` where the
    /// state runs on from line to line (ASC relative times, candump `-td` deltas): the
    /// rest is then read in order.
    fn fork(&self) -> Option<Self> {
        None
    }

    /// Whether a chunk parsed from `start` (a [`LineParser::fork`], possibly of an
    /// earlier state) read as it would have from this state; if so this parser takes
    /// the state the chunk ended in, `end`. If not the chunk is read again from here.
    fn join(&mut self, _start: &Self, _end: Self) -> bool {
        false
    }
}

/// Reads `chunk` (whole lines, numbered from `first_number`) through `parser` into
/// `sink`; how many lines it held.
pub(crate) fn read_lines<P: LineParser>(
    chunk: &[u8],
    parser: &mut P,
    sink: &mut FrameSink<'_>,
    first_number: u64,
) -> u64 {
    // The lines as the line reader cuts them, straight from memory (no copy of each):
    // `\r\n` or `\n` ends one, a last line without either counts, one over the limit is
    // its length.
    let mut number = first_number;
    let mut rest = chunk;
    while !rest.is_empty() {
        let (line, after) = match memchr::memchr(b'\n', rest) {
            Some(at) => (&rest[..at], &rest[at + 1..]),
            None => (rest, &rest[rest.len()..]),
        };
        rest = after;
        let line = if line.len() > crate::lines::MAX_LINE_BYTES {
            Line::Overlong(line.len() as u64)
        } else {
            Line::Text(line.strip_suffix(b"\r").unwrap_or(line))
        };
        take_line(parser, sink, number, line);
        number += 1;
    }
    number - first_number
}

/// What the loop does with line `number`.
#[inline]
fn take_line<P: LineParser>(parser: &mut P, sink: &mut FrameSink<'_>, number: u64, line: Line<'_>) {
    let text = match line {
        Line::Text(text) => text,
        Line::Overlong(length) => {
            sink.stats.overlong(number, length);
            return;
        }
    };
    match parser.parse(text, sink) {
        Some(Record::Frame(frame)) => sink.frame(&frame),
        Some(Record::Comment) => sink.stats.comment_lines += 1,
        Some(Record::DropCount(n)) => {
            sink.stats.dropped_frames = sink.stats.dropped_frames.saturating_add(n)
        }
        Some(Record::Malformed(reason)) => sink.stats.malformed(number, reason),
        None => {}
    }
}

/// Streams the lines of `reader` through `parser` into `sink`. `size_bytes`, when
/// known, sizes the signal columns once from the first frames' mix instead of growing
/// them by doubling (which costs copies and page faults on a large log).
pub(crate) fn read<R: BufRead, P: LineParser>(
    reader: R,
    mut parser: P,
    mut sink: FrameSink<'_>,
    progress: &mut dyn FnMut(u64),
    size_bytes: Option<u64>,
) -> std::io::Result<Ingest> {
    let lines = for_each_line(reader, progress, |number, bytes_before, line| {
        if number == RESERVE_AFTER_LINES {
            if let Some(total) = size_bytes {
                sink.reserve_for(total as f64 / bytes_before.max(1) as f64);
            }
        }
        take_line(&mut parser, &mut sink, number, line);
        Ok::<(), std::io::Error>(())
    })?;
    parser.finish(&mut sink);
    sink.stats.lines = lines;
    Ok(sink.finish())
}

#[cfg(test)]
mod tests;
