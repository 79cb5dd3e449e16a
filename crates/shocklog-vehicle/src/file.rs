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
    #[error("cannot read `{path}`")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("`{path}` is {size} bytes; vehicle and dyno files are limited to {limit} bytes")]
    TooLarge { path: String, size: u64, limit: u64 },
    #[error("{origin}:{line}:{column}: {message}{}", key_suffix(key))]
    Schema {
        origin: String,
        line: usize,
        column: usize,
        key: String,
        message: String,
    },
    #[error("{origin}: `{key}` = {value}: {expected}")]
    Invalid {
        origin: String,
        key: String,
        value: String,
        expected: String,
    },
    #[error("{origin}: damper `{damper}`, dyno file `{csv}` line {line}: {message}")]
    DynoCsv {
        origin: String,
        damper: String,
        csv: String,
        line: usize,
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
pub fn read_bounded(path: &Path) -> Result<String, VehicleError> {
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
    pub fn positive(&self, key: &str, value: f64) -> Result<f64, VehicleError> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(self.invalid(key, value, "expected a positive, finite number"))
        }
    }
    pub fn non_negative(&self, key: &str, value: f64) -> Result<f64, VehicleError> {
        if value.is_finite() && value >= 0.0 {
            Ok(value)
        } else {
            Err(self.invalid(key, value, "expected a finite number >= 0"))
        }
    }
    pub fn finite(&self, key: &str, value: f64) -> Result<f64, VehicleError> {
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
