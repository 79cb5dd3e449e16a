//! Reading hand-written settings files (the vehicle TOML, dyno CSVs) and the checks their
//! values share, so every room that reads a part of the vehicle file (the car here, the
//! analysis settings in shocklog-analysis) reports errors the same way: the file, the
//! line and column or the key, the value, and what was expected.

use std::path::Path;

/// Vehicle and dyno files larger than this are refused: they are hand-written text.
const MAX_FILE_BYTES: u64 = 16 * 1024 * 1024;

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
    /// A file over the size limit.
    #[error("`{path}` is {size} bytes; vehicle and dyno files are limited to {limit} bytes")]
    TooLarge {
        /// The file, as shown in messages.
        path: String,
        /// Its size, bytes.
        size: u64,
        /// The limit, bytes.
        limit: u64,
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

fn key_suffix(key: &str) -> String {
    if key.is_empty() || key == "." {
        String::new()
    } else {
        format!(" (at key `{key}`)")
    }
}

/// Reads a hand-written text file, refusing one over 16 MiB.
pub(crate) fn read_bounded(path: &Path) -> Result<String, VehicleError> {
    let shown = path.display().to_string();
    let metadata = std::fs::metadata(path).map_err(|source| VehicleError::Read {
        path: shown.clone(),
        source,
    })?;
    if metadata.len() > MAX_FILE_BYTES {
        return Err(VehicleError::TooLarge {
            path: shown,
            size: metadata.len(),
            limit: MAX_FILE_BYTES,
        });
    }
    std::fs::read_to_string(path).map_err(|source| VehicleError::Read {
        path: shown,
        source,
    })
}

/// Deserializes TOML `text` into `T`; errors carry the line, column and key path.
pub fn deserialize<T: serde::de::DeserializeOwned>(
    text: &str,
    origin: &str,
) -> Result<T, VehicleError> {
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
