//! What every page of the report shares: the error type, file-name-safe stems, drawing
//! one plot and writing one page, each naming its file in any error. Every file is
//! written whole under a temporary name and renamed into place (never through a
//! symlink: `shocklog_output::files`).

use shocklog_output::files::AtomicFile;
use std::path::{Path, PathBuf};

/// Why a report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A plot could not be drawn or saved.
    #[error("drawing `{file}`: {message}")]
    Plot {
        /// The PNG being drawn.
        file: PathBuf,
        /// What plotters said.
        message: String,
    },
    /// A page or a plot's file could not be written.
    #[error(transparent)]
    Write(#[from] shocklog_output::files::Error),
}

/// A file-name-safe form of a condition or session name.
pub(crate) fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Draws one plot into `dir`, naming the file in any error. plotters opens a path
/// itself, so it draws into the temporary file, which is then renamed into place.
pub(crate) fn draw(
    dir: &Path,
    file: &str,
    plot: impl FnOnce(&Path) -> Result<(), Box<dyn std::error::Error>>,
) -> Result<String, ReportError> {
    let path = dir.join(file);
    let output = AtomicFile::create(&path)?;
    plot(output.temporary_path()).map_err(|e| ReportError::Plot {
        file: path.clone(),
        message: e.to_string(),
    })?;
    output.commit()?;
    Ok(file.to_owned())
}

/// Writes a page to `path`, naming the file in any error.
pub(crate) fn write_page(path: &Path, page: &str) -> Result<(), ReportError> {
    Ok(AtomicFile::write_with(path, |w| {
        w.write_all(page.as_bytes())
    })?)
}
