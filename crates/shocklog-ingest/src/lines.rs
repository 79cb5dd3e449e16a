//! A line reader over any `BufRead` that never holds more than a bounded line: an
//! overlong line (a 1 GB line of junk) is skipped to its end and reported, not buffered.
//! Every text reader (candump, ASC, CSV) reads through it.

use std::io::{self, BufRead};

/// Lines longer than this are skipped (candump lines are < 300 bytes; 64 KiB is the cap
/// socketcan-rs uses).
pub(crate) const MAX_LINE_BYTES: usize = 64 * 1024;

/// `reader.fill_buf()`, tried again when a signal interrupts it.
pub(crate) fn fill_buf<R: BufRead>(reader: &mut R) -> io::Result<&[u8]> {
    loop {
        match reader.fill_buf() {
            Ok(_) => break,
            Err(error) if error.kind() == io::ErrorKind::Interrupted => {}
            Err(error) => return Err(error),
        }
    }
    // Buffered now (or at the end): this call does not read again.
    reader.fill_buf()
}

/// One line from [`LineReader::next_line`].
pub enum Line<'a> {
    /// The bytes of the line without the line ending (`\n` or `\r\n`).
    Text(&'a [u8]),
    /// A line longer than the limit; its bytes were skipped. Holds its length.
    Overlong(u64),
}

/// How often [`for_each_line`] reports progress, in lines.
const PROGRESS_EVERY_LINES: u64 = 65_536;

/// Calls `each(number, bytes_before, line)` for every line of `reader` (numbers from 1;
/// `bytes_before`: the bytes consumed before the line), and `progress(bytes_read)` every
/// 65,536 lines and once at the end. Returns how many lines there were.
pub(crate) fn for_each_line<R: BufRead, E: From<io::Error>>(
    reader: R,
    progress: &mut dyn FnMut(u64),
    mut each: impl FnMut(u64, u64, Line<'_>) -> Result<(), E>,
) -> Result<u64, E> {
    let mut lines = LineReader::new(reader);
    let mut number = 0u64;
    loop {
        let bytes_before = lines.bytes_read();
        let Some(line) = lines.next_line()? else {
            break;
        };
        number += 1;
        if number % PROGRESS_EVERY_LINES == 0 {
            progress(bytes_before);
        }
        each(number, bytes_before, line)?;
    }
    progress(lines.bytes_read());
    Ok(number)
}

/// Reads bounded lines from a `BufRead`, reusing one buffer.
pub struct LineReader<R> {
    reader: R,
    buffer: Vec<u8>,
    bytes_read: u64,
}

impl<R: BufRead> LineReader<R> {
    /// A line reader over `reader`.
    pub fn new(reader: R) -> LineReader<R> {
        LineReader {
            reader,
            buffer: Vec::with_capacity(512),
            bytes_read: 0,
        }
    }

    /// Bytes consumed so far (for progress).
    pub(crate) fn bytes_read(&self) -> u64 {
        self.bytes_read
    }

    /// The next line, or `None` at the end of input. A last line without a newline is
    /// returned as a line.
    pub fn next_line(&mut self) -> io::Result<Option<Line<'_>>> {
        self.buffer.clear();
        let mut overlong: Option<u64> = None;
        let mut saw_any = false;
        loop {
            let available = fill_buf(&mut self.reader)?;
            if available.is_empty() {
                break;
            }
            saw_any = true;
            let (chunk, done) = match memchr::memchr(b'\n', available) {
                Some(i) => (&available[..i], Some(i + 1)),
                None => (available, None),
            };
            match overlong.as_mut() {
                Some(length) => *length += chunk.len() as u64,
                None if self.buffer.len() + chunk.len() > MAX_LINE_BYTES => {
                    overlong = Some((self.buffer.len() + chunk.len()) as u64);
                    self.buffer.clear();
                }
                None => self.buffer.extend_from_slice(chunk),
            }
            let consumed = done.unwrap_or(available.len());
            self.reader.consume(consumed);
            self.bytes_read += consumed as u64;
            if done.is_some() {
                break;
            }
        }
        if !saw_any {
            return Ok(None);
        }
        if let Some(length) = overlong {
            return Ok(Some(Line::Overlong(length)));
        }
        if self.buffer.last() == Some(&b'\r') {
            self.buffer.pop();
        }
        Ok(Some(Line::Text(&self.buffer)))
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The lines of `input`: text, or an overlong line's length.
    pub(crate) fn collect(input: &[u8]) -> Vec<Result<Vec<u8>, u64>> {
        // A small BufReader capacity exercises lines split across buffer refills.
        let mut reader = LineReader::new(io::BufReader::with_capacity(7, input));
        let mut lines = Vec::new();
        while let Some(line) = reader.next_line().unwrap() {
            lines.push(match line {
                Line::Text(text) => Ok(text.to_vec()),
                Line::Overlong(n) => Err(n),
            });
        }
        lines
    }

    #[test]
    fn splits_lines_across_buffer_refills() {
        let lines = collect(b"first line\r\nsecond\n\nlast without newline");
        assert_eq!(
            lines,
            vec![
                Ok(b"first line".to_vec()),
                Ok(b"second".to_vec()),
                Ok(Vec::new()),
                Ok(b"last without newline".to_vec())
            ]
        );
    }

    #[test]
    fn overlong_lines_are_skipped_not_buffered() {
        let mut input = b"ok\n".to_vec();
        input.extend(std::iter::repeat_n(b'x', MAX_LINE_BYTES + 10));
        input.extend_from_slice(b"\nafter\n");
        let lines = collect(&input);
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0], Ok(b"ok".to_vec()));
        assert_eq!(lines[1], Err((MAX_LINE_BYTES + 10) as u64));
        assert_eq!(lines[2], Ok(b"after".to_vec()));
    }

    #[test]
    fn empty_input_has_no_lines() {
        assert!(collect(b"").is_empty());
    }
}
