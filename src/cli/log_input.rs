//! What `inspect`, `export` and `analyse` share: a log path and its DBC, read with
//! progress, and the warning plus exit code 3 when part of it could not be read.

use super::Outcome;
use anyhow::Context as _;
use shocklog_ingest::mcap::{self as mcap_in, McapStats};
use shocklog_ingest::{
    self as ingest, csv::CsvOptions, dbc::Dbc, Ingest, IngestStats, LogFormat, OpenLog, ReadOptions,
};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, clap::Args)]
pub struct LogArgs {
    /// The log: a candump file (`-l` or stdout format), a Vector ASC file, an MCAP file
    /// or a CSV (MoTeC i2 / AiM export or plain); the format is told from the content.
    pub log: PathBuf,
    /// DBC to decode with; default: the DBC attached to an MCAP log, else `LOG-STEM.dbc`
    /// beside the log. Not used for CSV.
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
/// note on stderr). `catalog` is the log's [`mcap_catalog`], read once by the caller.
pub fn dbc_for_log(
    log: &OpenLog,
    dbc: Option<&Path>,
    catalog: Option<&McapStats>,
) -> anyhow::Result<LogDbc> {
    let (format, log) = (log.format(), log.path());
    if format == LogFormat::Csv {
        if let Some(dbc) = dbc {
            eprintln!(
                "note: `--dbc {}` is not used: `{}` is a CSV, its columns are the signals",
                dbc.display(),
                log.display()
            );
        }
        return Ok(LogDbc::Csv);
    }
    Ok(LogDbc::Can(find_dbc(log, dbc, catalog)?.map(Box::new)))
}

/// The DBC named by `--dbc`, else the one attached to an MCAP log (`catalog`), else the
/// one beside the log, else none.
pub fn find_dbc(
    log: &Path,
    dbc: Option<&Path>,
    catalog: Option<&McapStats>,
) -> anyhow::Result<Option<Dbc>> {
    Ok(find_dbc_source(log, dbc, catalog)?.map(|(dbc, _, _)| dbc))
}

/// [`find_dbc`] with the DBC's file name and bytes (to attach to an MCAP written from
/// the log).
pub fn find_dbc_source(
    log: &Path,
    dbc: Option<&Path>,
    catalog: Option<&McapStats>,
) -> anyhow::Result<Option<(Dbc, String, Vec<u8>)>> {
    let from_file = |path: &Path| -> anyhow::Result<(Dbc, String, Vec<u8>)> {
        let dbc = Dbc::load(path)?;
        // Dbc::load bounded the size; read again for the bytes.
        let bytes = std::fs::read(path).with_context(|| format!("reading `{}`", path.display()))?;
        let name = path.file_name().map_or_else(
            || "log.dbc".to_owned(),
            |n| n.to_string_lossy().into_owned(),
        );
        Ok((dbc, name, bytes))
    };
    if let Some(path) = dbc {
        return from_file(path).map(Some);
    }
    if let Some(catalog) = catalog {
        if let Some((name, bytes)) = mcap_in::attached(catalog, ".dbc") {
            let origin = format!("{} (attached {name})", log.display());
            let dbc = Dbc::from_bytes(bytes, &origin)?;
            return Ok(Some((dbc, name.to_owned(), bytes.to_vec())));
        }
    }
    ingest::dbc_beside(log)
        .map(|path| from_file(&path))
        .transpose()
}

/// The attachments and metadata of an MCAP log; `None` for other formats.
pub fn mcap_catalog(log: &OpenLog) -> anyhow::Result<Option<McapStats>> {
    Ok(log.mcap_catalog().transpose()?)
}

/// A metadata value of an MCAP log (`shocklog` record, key `clicks`, say).
pub fn mcap_metadata(catalog: &McapStats, record: &str, key: &str) -> Option<String> {
    catalog
        .metadata
        .iter()
        .find(|m| m.name == record)
        .and_then(|m| m.entries.get(key).cloned())
}

/// Reads the log, showing progress on a terminal.
pub fn read(log: OpenLog, dbc: Option<&Dbc>, csv: &CsvArgs) -> anyhow::Result<Ingest> {
    let total = log.size_bytes().unwrap_or(0);
    let bar = super::progress::bytes(total, &format!("reading {}", log.path().display()));
    let progress = |bytes| bar.set_position(bytes);
    let options = ReadOptions {
        dbc,
        csv: csv.options(),
        progress: Some(&progress),
        ..ReadOptions::default()
    };
    let result = log.read(&options);
    bar.finish_and_clear();
    Ok(result?)
}

/// Says on stderr what could not be read; `PartialInput` (exit 3) when lines, messages
/// or part of an MCAP file were lost (or, for CSV, rows read in part or cells that were
/// not numbers).
pub fn report_losses(stats: &IngestStats) -> Outcome {
    let mut outcome = report_csv(stats);
    let lost = stats.unreadable_lines();
    if lost > 0 {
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
        outcome = Outcome::PartialInput;
    }
    if let Some(mcap) = &stats.mcap {
        // Decoded copies of raw frames are skipped by design; say nothing of them.
        for channel in mcap
            .channels
            .iter()
            .filter(|c| c.skipped && c.messages > 0 && !c.read_as.contains("decoded copy"))
        {
            eprintln!(
                "note: `{}`: channel `{}` ({} messages, encoding `{}`, schema `{}`) {}",
                stats.source,
                channel.topic,
                channel.messages,
                channel.message_encoding,
                channel.schema,
                channel.read_as
            );
        }
        if mcap.is_damaged() {
            let lost = mcap
                .lost_messages()
                .map_or("an unknown number of".to_owned(), |n| n.to_string());
            eprintln!(
                "warning: `{}` is damaged: {} messages read, {lost} lost; {} payloads could not be decoded",
                stats.source, mcap.messages, mcap.bad_payloads
            );
            for damage in &mcap.damage {
                eprintln!("  {}", damage.describe());
            }
            for example in mcap.bad_payload_examples.iter().take(5) {
                eprintln!("  {example}");
            }
            outcome = Outcome::PartialInput;
        }
    }
    outcome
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
