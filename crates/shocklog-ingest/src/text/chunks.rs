//! A text log cut into chunks of whole lines, read block by block: never the whole log
//! in memory, and never more of one line than the line limit (a longer line is skipped
//! to its end and handed on as its length, as the line reader does).

use crate::lines::{fill_buf, MAX_LINE_BYTES};
use std::io::{self, BufRead};

/// Whole lines of a log, and the one skipped line that may end them.
pub(crate) struct Chunk {
    /// Whole lines, each ending in `\n`, but for the log's last line.
    pub(crate) text: Vec<u8>,
    /// A line over the limit right after `text`: its length, bytes (without its `\n`).
    pub(crate) overlong: Option<u64>,
    /// Bytes of the log the chunk stands for.
    pub(crate) bytes: u64,
}

/// Cuts a `BufRead` into [`Chunk`]s of about `chunk_bytes` each.
pub(crate) struct Chunks<R> {
    reader: R,
    chunk_bytes: usize,
    /// The start of a line the last chunk cut off, for the next.
    carry: Vec<u8>,
}

impl<R: BufRead> Chunks<R> {
    /// Chunks of `chunk_bytes` (at least one byte), cut at their last newline.
    pub(crate) fn new(reader: R, chunk_bytes: usize) -> Chunks<R> {
        Chunks {
            reader,
            chunk_bytes: chunk_bytes.max(1),
            carry: Vec::new(),
        }
    }

    /// The next chunk, or `None` at the end of the input; in `reuse`'s memory (an
    /// earlier chunk's text, done with) where given.
    pub(crate) fn next_chunk(&mut self, reuse: Option<Vec<u8>>) -> io::Result<Option<Chunk>> {
        let mut text = reuse.unwrap_or_default();
        text.clear();
        text.extend_from_slice(&self.carry);
        self.carry.clear();
        text.reserve(self.chunk_bytes.saturating_sub(text.len()));
        // Where the last newline in `text` is (the carry has none).
        let mut last_newline: Option<usize> = None;
        loop {
            if last_newline.is_some() && text.len() >= self.chunk_bytes {
                break;
            }
            if last_newline.is_none() && text.len() > MAX_LINE_BYTES {
                // One line, already over the limit: skipped to its end.
                let skipped = self.skip_line()?;
                let length = text.len() as u64 + skipped.length;
                return Ok(Some(Chunk {
                    text: Vec::new(),
                    overlong: Some(length),
                    bytes: length + u64::from(skipped.newline),
                }));
            }
            let available = fill_buf(&mut self.reader)?;
            if available.is_empty() {
                // The end: the rest is the last chunk, a last line without `\n` in it.
                if text.is_empty() {
                    return Ok(None);
                }
                let bytes = text.len() as u64;
                return Ok(Some(Chunk {
                    text,
                    overlong: None,
                    bytes,
                }));
            }
            // Up to the chunk size; past it only to the end of the line (no further than
            // the line limit).
            let taken = if text.len() < self.chunk_bytes {
                (self.chunk_bytes - text.len()).min(available.len())
            } else {
                let room = MAX_LINE_BYTES + 1 - text.len().min(MAX_LINE_BYTES);
                memchr::memchr(b'\n', available)
                    .map_or(available.len(), |at| at + 1)
                    .min(room)
            };
            let start = text.len();
            text.extend_from_slice(&available[..taken]);
            self.reader.consume(taken);
            if let Some(at) = memchr::memrchr(b'\n', &text[start..]) {
                last_newline = Some(start + at);
            }
        }
        let cut = last_newline.map_or(text.len(), |at| at + 1);
        self.carry.extend_from_slice(&text[cut..]);
        text.truncate(cut);
        let bytes = text.len() as u64;
        Ok(Some(Chunk {
            text,
            overlong: None,
            bytes,
        }))
    }

    /// Reads past the rest of a line: its bytes, and whether a `\n` ended it.
    fn skip_line(&mut self) -> io::Result<Skipped> {
        let mut length = 0u64;
        loop {
            let available = fill_buf(&mut self.reader)?;
            if available.is_empty() {
                return Ok(Skipped {
                    length,
                    newline: false,
                });
            }
            match memchr::memchr(b'\n', available) {
                Some(at) => {
                    self.reader.consume(at + 1);
                    return Ok(Skipped {
                        length: length + at as u64,
                        newline: true,
                    });
                }
                None => {
                    let all = available.len();
                    self.reader.consume(all);
                    length += all as u64;
                }
            }
        }
    }
}

/// What [`Chunks::skip_line`] passed over.
struct Skipped {
    length: u64,
    newline: bool,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lines::tests::collect as lines_of;

    /// The lines of `input` read chunk by chunk.
    fn chunked(input: &[u8], chunk_bytes: usize) -> (Vec<Result<Vec<u8>, u64>>, u64) {
        // A small buffer: refills fall inside lines and chunks.
        let mut chunks = Chunks::new(io::BufReader::with_capacity(5, input), chunk_bytes);
        let (mut lines, mut bytes) = (Vec::new(), 0);
        while let Some(chunk) = chunks.next_chunk(None).unwrap() {
            assert!(
                chunk.text.is_empty() || chunk.overlong.is_none(),
                "an overlong line comes alone"
            );
            lines.extend(lines_of(&chunk.text));
            lines.extend(chunk.overlong.map(Err));
            bytes += chunk.bytes;
        }
        (lines, bytes)
    }

    #[test]
    fn chunks_hold_whole_lines_at_every_size() {
        let mut input = b"first\r\nsecond\n\n".to_vec();
        input.extend(std::iter::repeat_n(b'x', MAX_LINE_BYTES + 3));
        input.extend_from_slice(b"\nok\r\n");
        input.extend(std::iter::repeat_n(b'y', MAX_LINE_BYTES));
        input.extend_from_slice(b"\nlast without newline");
        let whole = lines_of(&input);
        assert_eq!(whole.len(), 7);
        assert_eq!(whole[3], Err(MAX_LINE_BYTES as u64 + 3));
        assert_eq!(whole[5].as_ref().map(Vec::len), Ok(MAX_LINE_BYTES));
        for chunk_bytes in [1, 2, 3, 7, 64, 1000, MAX_LINE_BYTES, 1 << 20] {
            let (lines, bytes) = chunked(&input, chunk_bytes);
            assert_eq!(lines, whole, "chunks of {chunk_bytes} bytes");
            assert_eq!(bytes, input.len() as u64, "chunks of {chunk_bytes} bytes");
        }
    }

    #[test]
    fn an_overlong_last_line_and_an_empty_input() {
        let mut input = b"a\n".to_vec();
        input.extend(std::iter::repeat_n(b'z', 2 * MAX_LINE_BYTES));
        let (lines, bytes) = chunked(&input, 16);
        assert_eq!(
            lines,
            vec![Ok(b"a".to_vec()), Err(2 * MAX_LINE_BYTES as u64)]
        );
        assert_eq!(bytes, input.len() as u64);
        assert_eq!(chunked(b"", 16), (Vec::new(), 0));
    }
}
