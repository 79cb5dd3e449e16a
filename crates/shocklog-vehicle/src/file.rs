//! Reading hand-written settings files (the vehicle TOML, dyno CSVs) and the checks their
//! values share, so every room that reads a part of the vehicle file (the car here, the
//! analysis settings in shocklog-analysis) reports errors the same way: the file, the
//! line and column or the key, the value, and what was expected.

use crate::limits::MAX_TOML_BYTES;
use std::io::Read as _;
use std::path::Path;

/// What is wrong with a vehicle file or a dyno CSV it names.
#[derive(Debug, thiserror::Error)]
pub enum VehicleError {
    /// A file could not be read.
    #[error("cannot read `{path}`")]
    Read {
        /// The file, as shown in messages.
        path: String,
        /// Why it could not be read.
        #[source]
        source: std::io::Error,
    },
    /// A file over its size limit.
    #[error("`{path}` is {}; {kind} are limited to {limit} bytes", size_words(*size, *limit))]
    TooLarge {
        /// The file, as shown in messages.
        path: String,
        /// Its size, bytes; `None` when it does not say (a device, a pipe) and more than
        /// `limit` bytes came.
        size: Option<u64>,
        /// The limit, bytes.
        limit: u64,
        /// What kind of file, plural: `vehicle TOML files`, `dyno CSV files`.
        kind: &'static str,
    },
    /// TOML that does not parse or does not fit the schema (unknown, missing or mistyped
    /// keys).
    #[error("{origin}:{line}:{column}: {message}{}", key_suffix(key))]
    Schema {
        /// The file, as shown in messages.
        origin: String,
        /// 1-based line.
        line: usize,
        /// 1-based column, in characters.
        column: usize,
        /// Key path, such as `front.corner.clicks`; empty when unknown.
        key: String,
        /// The TOML parser's message.
        message: String,
    },
    /// A value out of range or a reference that does not resolve.
    #[error("{origin}: `{key}` = {value}: {expected}")]
    Invalid {
        /// The file, as shown in messages.
        origin: String,
        /// Key path of the value.
        key: String,
        /// The value, as written.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// A dyno CSV that does not parse.
    #[error("{origin}: damper `{damper}`, dyno file `{csv}` line {line}: {message}")]
    DynoCsv {
        /// The vehicle file, as shown in messages.
        origin: String,
        /// The damper whose CSV it is.
        damper: String,
        /// The CSV, as the vehicle file names it.
        csv: String,
        /// 1-based line in the CSV.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// The kinds of file in [`VehicleError::TooLarge`].
pub(crate) const TOML_FILES: &str = "vehicle TOML files";
pub(crate) const DYNO_FILES: &str = "dyno CSV files";

fn size_words(size: Option<u64>, limit: u64) -> String {
    match size {
        Some(size) => format!("{size} bytes"),
        None => format!("over {limit} bytes"),
    }
}

fn key_suffix(key: &str) -> String {
    if key.is_empty() || key == "." {
        String::new()
    } else {
        format!(" (at key `{key}`)")
    }
}

/// Reads a hand-written text file, refusing one over `limit` bytes (a `kind`, plural, in
/// the message). The size the file system gives is checked first; the read itself stops
/// past the limit, so a device or pipe that never ends is refused too.
pub(crate) fn read_bounded(
    path: &Path,
    limit: u64,
    kind: &'static str,
) -> Result<String, VehicleError> {
    let shown = shocklog_output::terminal::shown_path(path);
    let read_error = |source| VehicleError::Read {
        path: shown.clone(),
        source,
    };
    let too_large = |size| VehicleError::TooLarge {
        path: shown.clone(),
        size,
        limit,
        kind,
    };
    let file = std::fs::File::open(path).map_err(read_error)?;
    let size = file.metadata().map_err(read_error)?.len();
    if size > limit {
        return Err(too_large(Some(size)));
    }
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(read_error)?;
    if bytes.len() as u64 > limit {
        return Err(too_large(None));
    }
    String::from_utf8(bytes).map_err(|error| {
        read_error(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("not UTF-8 text (byte {})", error.utf8_error().valid_up_to()),
        ))
    })
}

/// `text` from `origin` if it is within `limit` bytes (for text that did not come from
/// a file read with [`read_bounded`]: MCAP attachments, memory).
pub(crate) fn check_size(
    text: &str,
    origin: &str,
    limit: u64,
    kind: &'static str,
) -> Result<(), VehicleError> {
    let size = text.len() as u64;
    if size > limit {
        return Err(VehicleError::TooLarge {
            path: origin.to_owned(),
            size: Some(size),
            limit,
            kind,
        });
    }
    Ok(())
}

/// Text from a file as quoted in a message: at most 40 characters.
pub(crate) fn shown(text: &str) -> String {
    match text.char_indices().nth(40) {
        Some((end, _)) => format!("{}...", &text[..end]),
        None => text.to_owned(),
    }
}

/// Deserializes TOML `text` into `T`; errors carry the line, column and key path. Text
/// over [`MAX_TOML_BYTES`] is refused before it is parsed.
pub fn deserialize<T: serde::de::DeserializeOwned>(
    text: &str,
    origin: &str,
) -> Result<T, VehicleError> {
    check_size(text, origin, MAX_TOML_BYTES, TOML_FILES)?;
    let schema_error = |error: &toml::de::Error, key: String| {
        let (line, column) = error
            .span()
            .map(|span| line_column(text, span.start))
            .unwrap_or((1, 1));
        VehicleError::Schema {
            origin: origin.to_owned(),
            line,
            column,
            key,
            message: error.message().trim().to_owned(),
        }
    };
    let deserializer =
        toml::Deserializer::parse(text).map_err(|error| schema_error(&error, String::new()))?;
    serde_path_to_error::deserialize(deserializer).map_err(|error| {
        let key = error.path().to_string();
        schema_error(error.inner(), key)
    })
}

/// 1-based line and column of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text.as_bytes()[..offset];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let column = String::from_utf8_lossy(&before[line_start..])
        .chars()
        .count()
        + 1;
    (line, column)
}

/// The checks of values read from a file; errors name `origin` and the key.
pub struct Checker<'a> {
    /// The file (or attachment) the values come from, as shown in errors.
    pub origin: &'a str,
}

impl Checker<'_> {
    /// A [`VehicleError::Invalid`] for `key` = `value`, saying what was `expected`.
    pub fn invalid(
        &self,
        key: &str,
        value: impl std::fmt::Display,
        expected: &str,
    ) -> VehicleError {
        VehicleError::Invalid {
            origin: self.origin.to_owned(),
            key: key.to_owned(),
            value: value.to_string(),
            expected: expected.to_owned(),
        }
    }

    /// `value` if positive and finite, else an error naming `key`.
    pub fn positive(&self, key: &str, value: f64) -> Result<f64, VehicleError> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(self.invalid(key, value, "expected a positive, finite number"))
        }
    }

    /// A damper's low/high-speed knee `key` = `knee_mm_s`, mm/s, if positive and at most
    /// [`crate::limits::MAX_KNEE_MM_S`].
    pub fn knee_mm_s(&self, key: &str, knee_mm_s: f64) -> Result<f64, VehicleError> {
        let max = crate::limits::MAX_KNEE_MM_S;
        if knee_mm_s.is_finite() && knee_mm_s > 0.0 && knee_mm_s <= max {
            Ok(knee_mm_s)
        } else {
            Err(self.invalid(
                key,
                knee_mm_s,
                &format!("expected a damper velocity above 0 and at most {max} mm/s, e.g. 50"),
            ))
        }
    }

    /// `value` if finite and >= 0, else an error naming `key`.
    pub(crate) fn non_negative(&self, key: &str, value: f64) -> Result<f64, VehicleError> {
        if value.is_finite() && value >= 0.0 {
            Ok(value)
        } else {
            Err(self.invalid(key, value, "expected a finite number >= 0"))
        }
    }

    /// `value` if finite, else an error naming `key`.
    pub(crate) fn finite(&self, key: &str, value: f64) -> Result<f64, VehicleError> {
        if value.is_finite() {
            Ok(value)
        } else {
            Err(self.invalid(key, value, "expected a finite number"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_columns_count_characters() {
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
        assert_eq!(line_column("ab", 0), (1, 1));
        assert_eq!(line_column("ab", 99), (1, 3));
    }
}
