//! What `inspect`, `export` and `analyse` share: a log path and its DBC, read with
//! progress, and the warning plus exit code 3 when part of it could not be read.

use super::Outcome;
use crate::ingest::{self, csv::CsvOptions, dbc::Dbc, Ingest, IngestStats, LogFormat};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, clap::Args)]
pub struct LogArgs {
    /// The log: a candump file (`-l` or stdout format), a Vector ASC file or a CSV
    /// (MoTeC i2 / AiM export or plain); the format is told from the content.
    pub log: PathBuf,
    /// DBC to decode with; default: `LOG-STEM.dbc` beside the log. Not used for CSV.
    #[arg(long, value_name = "FILE")]
    pub dbc: Option<PathBuf>,
    #[command(flatten)]
    pub csv: CsvArgs,
}

/// How to read a CSV log, where detection is not enough.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct CsvArgs {
    /// CSV field delimiter: `,` `;` `tab` (or any one ASCII character); default: detected.
    #[arg(long, value_name = "CHAR", value_parser = delimiter)]
    pub delimiter: Option<u8>,
    /// CSV time column, by header name; default: `Time`, `time_s`, `timestamp`, ... or a
    /// first column of increasing numbers.
    #[arg(long, value_name = "NAME")]
    pub time_column: Option<String>,
}

impl CsvArgs {
    pub fn options(&self) -> CsvOptions {
        CsvOptions {
            delimiter: self.delimiter,
            time_column: self.time_column.clone(),
        }
    }
}

fn delimiter(text: &str) -> Result<u8, String> {
    match text {
        "tab" | "\\t" | "\t" => Ok(b'\t'),
        _ if text.len() == 1 && text.is_ascii() && !matches!(text, "\"" | "\n" | "\r") => {
            Ok(text.as_bytes()[0])
        }
        _ => Err(format!(
            "`{text}`: expected one ASCII character such as `,` `;` or `tab` (not a quote)"
        )),
    }
}

/// What a log needs decoding with.
pub enum LogDbc {
    /// A CSV: its columns are the signals.
    Csv,
    /// A CAN log and its DBC, if one was found (boxed: a DBC is large, `Csv` empty).
    Can(Option<Box<Dbc>>),
}

/// [`find_dbc`] for a CAN log; nothing for a CSV (a `--dbc` given is ignored, with a
/// note on stderr). Errors reading the log are left to the reader, which names them.
pub fn dbc_for_log(log: &Path, dbc: Option<&Path>) -> anyhow::Result<LogDbc> {
    if matches!(ingest::sniff_format(log), Ok(LogFormat::Csv)) {
        if let Some(dbc) = dbc {
            eprintln!(
                "note: `--dbc {}` is not used: `{}` is a CSV, its columns are the signals",
                dbc.display(),
                log.display()
            );
        }
        return Ok(LogDbc::Csv);
    }
    Ok(LogDbc::Can(find_dbc(log, dbc)?.map(Box::new)))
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
pub fn read(log: &Path, dbc: Option<&Dbc>, csv: &CsvArgs) -> anyhow::Result<Ingest> {
    let total = std::fs::metadata(log).map(|m| m.len()).unwrap_or(0);
    let bar = super::progress::bytes(total, &format!("reading {}", log.display()));
    let result = ingest::read_log(log, dbc, &csv.options(), &mut |bytes| {
        bar.set_position(bytes)
    });
    bar.finish_and_clear();
    Ok(result?)
}

/// Says on stderr what could not be read; `PartialInput` (exit 3) when lines were lost
/// (or, for CSV, rows read in part or cells that were not numbers).
pub fn report_losses(stats: &IngestStats) -> Outcome {
    let csv_outcome = report_csv(stats);
    let lost = stats.unreadable_lines();
    if lost == 0 {
        return csv_outcome;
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

/// The CSV part of [`report_losses`]: ragged rows and bad cells (exit 3), duplicate and
/// backwards times (a warning only: the data is kept).
fn report_csv(stats: &IngestStats) -> Outcome {
    let Some(csv) = &stats.csv else {
        return Outcome::Ok;
    };
    let lines = |examples: &[(u64, String)]| -> String {
        examples
            .iter()
            .take(5)
            .map(|(line, what)| format!("line {line}: {what}"))
            .collect::<Vec<_>>()
            .join("; ")
    };
    if csv.duplicate_times + csv.backwards_times > 0 {
        let mut examples = csv.duplicate_time_examples.clone();
        examples.extend(csv.backwards_time_examples.iter().cloned());
        examples.sort_by_key(|e| e.0);
        eprintln!(
            "warning: `{}`: {} rows repeat the previous row's time and {} go back in time (kept; the analysis drops backwards samples); first: {}",
            stats.source,
            csv.duplicate_times,
            csv.backwards_times,
            lines(&examples)
        );
    }
    let (ragged, cells) = stats.partly_read();
    if ragged + cells == 0 {
        return Outcome::Ok;
    }
    let mut parts = Vec::new();
    if ragged > 0 {
        parts.push(format!(
            "{ragged} of {} rows have the wrong number of fields ({})",
            csv.data_rows,
            lines(&csv.ragged_examples)
        ));
    }
    if cells > 0 {
        parts.push(format!(
            "{cells} cells are not numbers and were skipped ({})",
            lines(&csv.non_numeric_examples)
        ));
    }
    eprintln!(
        "warning: `{}` was read in part: {}",
        stats.source,
        parts.join("; ")
    );
    Outcome::PartialInput
}
