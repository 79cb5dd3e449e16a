//! What `inspect`, `export` and `analyse` share: a log path and its DBC, read with
//! progress, and the warning plus exit code 3 when part of it could not be read.

use super::Outcome;
use crate::ingest::{self, dbc::Dbc, Ingest, IngestStats};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, clap::Args)]
pub struct LogArgs {
    /// The log: a candump file (`-l` or stdout format) or a Vector ASC file; the format
    /// is told from the content.
    pub log: PathBuf,
    /// DBC to decode with; default: `LOG-STEM.dbc` beside the log.
    #[arg(long, value_name = "FILE")]
    pub dbc: Option<PathBuf>,
}

/// The DBC named by `--dbc`, else the one beside the log, else none.
pub fn find_dbc(log: &Path, dbc: Option<&Path>) -> anyhow::Result<Option<Dbc>> {
    let path = match dbc {
        Some(path) => Some(path.to_path_buf()),
        None => ingest::dbc_beside(log),
    };
    Ok(match path {
        Some(path) => Some(Dbc::load(&path)?),
        None => None,
    })
}

/// Reads the log, showing progress on a terminal.
pub fn read(log: &Path, dbc: Option<&Dbc>) -> anyhow::Result<Ingest> {
    let total = std::fs::metadata(log).map(|m| m.len()).unwrap_or(0);
    let bar = super::progress::bytes(total, &format!("reading {}", log.display()));
    let result = ingest::read_can_log(log, dbc, &mut |bytes| bar.set_position(bytes));
    bar.finish_and_clear();
    Ok(result?)
}

/// Says on stderr what could not be read; `PartialInput` (exit 3) when lines were lost.
pub fn report_losses(stats: &IngestStats) -> Outcome {
    let lost = stats.unreadable_lines();
    if lost == 0 {
        return Outcome::Ok;
    }
    let examples: Vec<String> = stats
        .malformed_examples
        .iter()
        .take(5)
        .map(|(line, reason)| format!("line {line}: {reason}"))
        .collect();
    eprintln!(
        "warning: {lost} of {} lines of `{}` could not be read ({} malformed, {} over the length limit); first: {}",
        stats.lines,
        stats.source,
        stats.malformed_lines,
        stats.overlong_lines,
        examples.join("; ")
    );
    Outcome::PartialInput
}
