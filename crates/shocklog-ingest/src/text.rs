//! The one loop every text CAN log (candump log, candump stdout, Vector ASC) goes
//! through: bounded lines in, each format's [`LineParser`] on each, frames into the
//! sink, and what was not a frame counted.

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
        let text = match line {
            Line::Text(text) => text,
            Line::Overlong(length) => {
                sink.stats.overlong(number, length);
                return Ok(());
            }
        };
        match parser.parse(text, &mut sink) {
            Some(Record::Frame(frame)) => sink.frame(&frame),
            Some(Record::Comment) => sink.stats.comment_lines += 1,
            Some(Record::DropCount(n)) => {
                sink.stats.dropped_frames = sink.stats.dropped_frames.saturating_add(n)
            }
            Some(Record::Malformed(reason)) => sink.stats.malformed(number, reason),
            None => {}
        }
        Ok::<(), std::io::Error>(())
    })?;
    parser.finish(&mut sink);
    sink.stats.lines = lines;
    Ok(sink.finish())
}
