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
        let shown = path.display().to_string();
        let read_error = |source| DbcError::Read {
            path: shown.clone(),
            source,
        };
        let size = std::fs::metadata(path).map_err(read_error)?.len();
        if size > MAX_DBC_BYTES {
            return Err(DbcError::TooLarge { path: shown, size });
        }
        let bytes = std::fs::read(path).map_err(read_error)?;
        Dbc::from_bytes(&bytes, &shown)
    }

    /// Parses and compiles DBC bytes; `origin` names them in errors.
    pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Dbc, DbcError> {
        let text = match std::str::from_utf8(bytes) {
            Ok(text) => std::borrow::Cow::Borrowed(text),
            Err(_) => can_dbc::decode_cp1252(bytes).ok_or_else(|| DbcError::Syntax {
                origin: origin.to_owned(),
                line: None,
                message: "neither UTF-8 nor cp1252 text".into(),
            })?,
        };
        let parsed = can_dbc::Dbc::try_from(text.as_ref()).map_err(|error| {
            let message = error.to_string();
            DbcError::Syntax {
                origin: origin.to_owned(),
                line: pest_line(&message),
                message: message
                    .replace('\n', " ")
                    .split_whitespace()
                    .collect::<Vec<_>>()
                    .join(" "),
            }
        })?;
        compile(&parsed, origin, &text)
    }
}

#[cfg(test)]
mod tests;
