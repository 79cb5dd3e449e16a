//! DBC decoding at runtime: the file is parsed with `can-dbc`, then every message is
//! compiled once into a decode plan (byte range, shift, mask, sign, float kind, scale,
//! multiplexing condition), so decoding a frame is a table lookup and a few shifts.
//!
//! Covered: Intel and Motorola byte order (Motorola start bits in the DBC's sawtooth
//! numbering), signed values, IEEE float32/float64 (`SIG_VALTYPE_`), factor and offset,
//! value tables (kept as labels), simple and extended multiplexing (`SG_MUL_VAL_`), the
//! extended-ID flag (bit 31) of `BO_` IDs, CAN FD lengths, cp1252 files. A frame shorter
//! than a signal skips that signal (counted by the caller).
//!
//! A signal that is wrong never rejects the file (docs/dbc.md): overlapping signals are
//! each decoded from their own bits, a signal beyond its message's length is decoded
//! from frames long enough to hold it, one that cannot be decoded at all is left out;
//! each gets one warning in [`Dbc::warnings`]. Only the file's own problems (unreadable,
//! too large, not DBC syntax) are errors.
//!
//! `compile` turns the parsed file into plans (and names the line of a bad signal),
//! `decode` holds the compiled [`Dbc`] and runs the plans, `error` says what was wrong.

mod compile;
mod decode;
mod error;

pub use decode::{Dbc, Decoded, SignalInfo};
pub use error::DbcError;

use compile::{compile, pest_line};
use error::MAX_DBC_BYTES;
use std::path::Path;

impl Dbc {
    /// Reads a DBC file (UTF-8 or cp1252).
    pub fn load(path: &Path) -> Result<Dbc, DbcError> {
        Dbc::load_with_bytes(path).map(|(dbc, _)| dbc)
    }

    /// [`load`](Self::load), with the file's bytes (to attach them to an MCAP): the file
    /// is read once, so a pipe or a FIFO (`--dbc <(...)`) gives the same bytes to both,
    /// and at most [`MAX_DBC_BYTES`] + 1 bytes are read from anything (`/dev/zero`
    /// included) before the size is refused.
    pub fn load_with_bytes(path: &Path) -> Result<(Dbc, Vec<u8>), DbcError> {
        use std::io::Read as _;
        let shown = shocklog_output::terminal::shown_path(path);
        let read_error = |source| DbcError::Read {
            path: shown.clone(),
            source,
        };
        let file = std::fs::File::open(path).map_err(read_error)?;
        let mut bytes = Vec::new();
        file.take(MAX_DBC_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(read_error)?;
        if bytes.len() as u64 > MAX_DBC_BYTES {
            let size = std::fs::metadata(path)
                .map(|m| m.len())
                .ok()
                .filter(|&size| size > MAX_DBC_BYTES)
                .unwrap_or(bytes.len() as u64);
            return Err(DbcError::TooLarge { path: shown, size });
        }
        let dbc = Dbc::from_bytes(&bytes, &shown)?;
        Ok((dbc, bytes))
    }

    /// Parses and compiles DBC bytes; `origin` names them in errors.
    pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Dbc, DbcError> {
        if bytes.len() as u64 > MAX_DBC_BYTES {
            return Err(DbcError::TooLarge {
                path: origin.to_owned(),
                size: bytes.len() as u64,
            });
        }
        let text = match std::str::from_utf8(bytes) {
            Ok(text) => std::borrow::Cow::Borrowed(text),
            Err(_) => can_dbc::decode_cp1252(bytes).ok_or_else(|| DbcError::Syntax {
                origin: origin.to_owned(),
                line: None,
                message: "neither UTF-8 nor cp1252 text".into(),
            })?,
        };
        let parsed = parse_in_pieces(&text, origin)?;
        Ok(compile(parsed, origin, &text))
    }
}

/// What shocklog uses of a parsed DBC, gathered over its pieces.
#[derive(Default)]
pub(super) struct Parsed {
    /// `BO_` with their `SG_`.
    pub(super) messages: Vec<can_dbc::Message>,
    /// `VAL_`.
    pub(super) value_descriptions: Vec<can_dbc::ValueDescription>,
    /// `SIG_VALTYPE_`.
    pub(super) value_types: Vec<can_dbc::SignalExtendedValueTypeList>,
    /// `SG_MUL_VAL_`.
    pub(super) extended_multiplex: Vec<can_dbc::ExtendedMultiplex>,
}

/// Text per piece handed to can-dbc, bytes (whole statements, so a little more).
const PIECE_BYTES: usize = 256 * 1024;

/// Parses the text with can-dbc a piece of whole statements at a time, keeping only
/// what shocklog uses. The DBC grammar is a sequence of statements in any order, so
/// each piece parses alone; can-dbc's parse tree of a whole file took about 27 times
/// the file's size (1.6 GB for 59 MB), a piece's is dropped before the next.
fn parse_in_pieces(text: &str, origin: &str) -> Result<Parsed, DbcError> {
    let mut parsed = Parsed::default();
    for (first_line, piece) in pieces(text) {
        let dbc = can_dbc::Dbc::try_from(piece)
            .map_err(|error| syntax_error(&error.to_string(), origin, first_line))?;
        parsed.messages.extend(dbc.messages);
        parsed.value_descriptions.extend(dbc.value_descriptions);
        parsed
            .value_types
            .extend(dbc.signal_extended_value_type_list);
        parsed.extended_multiplex.extend(dbc.extended_multiplex);
    }
    Ok(parsed)
}

/// A syntax error in the piece starting at line `first_line` (1-based) of the file,
/// its line numbers made the file's.
fn syntax_error(message: &str, origin: &str, first_line: usize) -> DbcError {
    let local = pest_line(message);
    let line = local.map(|l| l + first_line - 1);
    let mut message = message
        .replace('\n', " ")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    if let (Some(local), Some(line)) = (local, line) {
        message = message
            .replacen(&format!("--> {local}:"), &format!("--> {line}:"), 1)
            .replace(&format!("| {local} |"), &format!("| {line} |"));
    }
    DbcError::Syntax {
        origin: origin.to_owned(),
        line,
        message,
    }
}

/// Statements that start a new piece when they begin a line (outside a string).
const STATEMENT_STARTS: [&str; 8] = [
    "BO_ ",
    "CM_ ",
    "BA_ ",
    "VAL_ ",
    "SIG_VALTYPE_ ",
    "SG_MUL_VAL_ ",
    "BO_TX_BU_ ",
    "BA_DEF_ ",
];

/// The string quotes in a line: `"` not escaped as `\"`.
fn quotes(line: &str) -> usize {
    let mut escaped = false;
    let mut count = 0;
    for b in line.bytes() {
        count += usize::from(b == b'"' && !escaped);
        escaped = b == b'\\' && !escaped;
    }
    count
}

/// The text cut into pieces of about [`PIECE_BYTES`] at statement starts, each with
/// its first line number (1-based).
fn pieces(text: &str) -> Vec<(usize, &str)> {
    let mut pieces = Vec::new();
    let (mut start, mut start_line) = (0usize, 1usize);
    let (mut at, mut line) = (0usize, 1usize);
    let mut in_string = false;
    for text_line in text.split_inclusive('\n') {
        let starts_statement =
            !in_string && STATEMENT_STARTS.iter().any(|s| text_line.starts_with(s));
        if starts_statement && at - start >= PIECE_BYTES {
            pieces.push((start_line, &text[start..at]));
            (start, start_line) = (at, line);
        }
        in_string ^= quotes(text_line) % 2 == 1;
        at += text_line.len();
        line += 1;
    }
    if start < text.len() || pieces.is_empty() {
        pieces.push((start_line, &text[start..]));
    }
    pieces
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_lenient;
