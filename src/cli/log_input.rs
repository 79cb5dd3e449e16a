//! What `inspect`, `export` and `analyse` share: a log path and its DBC, read with
//! progress, and the warning plus exit code 3 when part of it could not be read.
//!
//! A DBC is needed only where raw CAN frames must be decoded: a CSV's columns and an
//! MCAP's JSON channels are signals as they are.

use super::{shown, Outcome};
use anyhow::Context as _;
use shocklog_ingest::mcap::{self as mcap_in, McapStats};
use shocklog_ingest::{
    self as ingest, csv::CsvOptions, dbc::Dbc, Ingest, IngestStats, LogFormat, OpenLog, ReadOptions,
};
use shocklog_output::terminal::Escaped;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, clap::Args)]
pub struct LogArgs {
    /// The log: a candump file (`-l` or stdout format), a Vector ASC file, a PEAK TRC
    /// file, an MCAP file or a CSV (MoTeC i2 / AiM export or plain); the format is told from the content.
    pub log: PathBuf,
    /// DBC to decode with; default: the DBC attached to an MCAP log, else `LOG-STEM.dbc`
    /// beside the log. Not used for CSV, nor needed for an MCAP's JSON channels.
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
    /// An MCAP or MDF4 log: its JSON or value channels are signals; the DBC, if one
    /// was found, decodes its raw frames (boxed: a DBC is large, `Csv` empty).
    Mcap(Option<Box<Dbc>>),
    /// A candump or ASC log: frames only, signals only through a DBC.
    Can(Option<Box<Dbc>>),
}

impl LogDbc {
    /// The DBC found, if any.
    pub fn into_dbc(self) -> Option<Dbc> {
        match self {
            LogDbc::Csv => None,
            LogDbc::Mcap(dbc) | LogDbc::Can(dbc) => dbc.map(|d| *d),
        }
    }
}

/// [`find_dbc`] for a CAN or MCAP log; nothing for a CSV (a `--dbc` given is ignored,
/// with a note on stderr). The log was opened (and its format told) by
/// [`OpenLog::open`], which names a log that cannot be read before anything is said of
/// DBCs. `catalog` is the log's [`mcap_catalog`], read once by the caller.
pub fn dbc_for_log(
    log: &OpenLog,
    dbc: Option<&Path>,
    catalog: Option<&McapStats>,
) -> anyhow::Result<LogDbc> {
    let (format, log) = (log.format(), log.path());
    if !format.carries_frames() {
        if let Some(dbc) = dbc {
            note_dbc_unused(dbc, log, format);
        }
        return Ok(LogDbc::Csv);
    }
    let found = find_dbc(log, dbc, catalog)?.map(Box::new);
    Ok(match format {
        LogFormat::Mcap | LogFormat::Mdf4 => LogDbc::Mcap(found),
        _ => LogDbc::Can(found),
    })
}

/// The note that `--dbc` is not used for a log of signals (CSV, MoTeC).
pub fn note_dbc_unused(dbc: &Path, log: &Path, format: LogFormat) {
    diag!(
        "note: `--dbc {}` is not used: `{}` is a {}, its {} are the signals",
        shown(dbc),
        shown(log),
        format.as_str(),
        format.signals_are()
    );
}

/// The error of a candump or ASC log with no DBC: its frames cannot become signals.
pub fn dbc_needed(log: &Path) -> anyhow::Error {
    anyhow::anyhow!(
        "`{}` needs a DBC to decode its frames into signals\nhint: give `--dbc FILE` or put `{}` beside the log",
        shown(log),
        shown(&log.with_extension("dbc"))
    )
}

/// After reading a log without a DBC: raw CAN frames no DBC decoded are an error when
/// they were all the log held (nothing to analyse or export), else a note (the signals
/// came from an MCAP's JSON channels). Nothing for a log read with a DBC, or a CSV.
pub fn check_decoded(log: &Path, read: &Ingest, with_dbc: bool) -> anyhow::Result<()> {
    let stats = &read.stats;
    if with_dbc || stats.csv.is_some() || stats.frames == 0 {
        return Ok(());
    }
    let on_channels: Vec<String> = stats
        .mcap
        .iter()
        .flat_map(|mcap| &mcap.channels)
        .filter(|c| !c.skipped && c.message_encoding != "json")
        .map(|c| (c, c.messages.saturating_sub(c.bad_payloads)))
        .filter(|&(_, frames)| frames > 0)
        .map(|(c, frames)| format!("{frames} raw CAN frames on `{}`", Escaped(&c.topic)))
        .collect();
    let undecoded = if on_channels.is_empty() {
        format!("{} raw CAN frames", stats.frames)
    } else {
        on_channels.join(", ")
    };
    let hint = format!(
        "hint: without the flag, a DBC attached to the log or `{}` beside it is used",
        shown(&log.with_extension("dbc"))
    );
    if read.table.sample_count() == 0 {
        anyhow::bail!(
            "`{}`: {undecoded} need a DBC: --dbc FILE\n{hint}",
            shown(log)
        );
    }
    diag!(
        "note: `{}`: {undecoded} are not decoded, they need a DBC: --dbc FILE; the signals come from its JSON or value channels\n{hint}",
        shown(log)
    );
    Ok(())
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
        warn_dbc(&dbc);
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
            warn_dbc(&dbc);
            return Ok(Some((dbc, name.to_owned(), bytes.to_vec())));
        }
    }
    ingest::dbc_beside(log)
        .map(|path| from_file(&path))
        .transpose()
}

/// Warnings of one DBC shown on stderr, at most; `inspect` lists them all.
const MAX_DBC_WARNINGS_SHOWN: usize = 20;

/// The DBC's warnings on stderr (signals decoded otherwise than written or left out,
/// messages sharing a name), each once per run however often the DBC is loaded (a DBC
/// beside each of several logs, attached to each of several MCAPs).
pub fn warn_dbc(dbc: &Dbc) {
    use std::collections::HashSet;
    use std::sync::{Mutex, OnceLock};
    static SHOWN: OnceLock<Mutex<HashSet<String>>> = OnceLock::new();
    let mut shown = SHOWN
        .get_or_init(Mutex::default)
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let new: Vec<&String> = dbc
        .warnings
        .iter()
        .filter(|w| shown.insert((*w).clone()))
        .collect();
    for warning in new.iter().take(MAX_DBC_WARNINGS_SHOWN) {
        diag!("warning: {warning}");
    }
    if new.len() > MAX_DBC_WARNINGS_SHOWN {
        diag!(
            "warning: DBC `{}`: {} more warnings\nhint: `shocklog inspect LOG --dbc {}` lists them all",
            dbc.origin,
            new.len() - MAX_DBC_WARNINGS_SHOWN,
            dbc.origin
        );
    }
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
    let bar = super::progress::bytes(total, &format!("reading {}", shown(log.path())));
    let progress = |bytes| bar.set_position(bytes);
    let options = ReadOptions {
        dbc,
        csv: csv.options(),
        progress: Some(&progress),
        threads: super::session::ingest_threads(),
        ..ReadOptions::default()
    };
    let result = log.read(&options);
    bar.finish_and_clear();
    Ok(result?)
}

/// Says on stderr what could not be read; `PartialInput` (exit 3) when lines, messages
/// or part of an MCAP or BLF file were lost (or, for CSV, rows read in part or cells that
/// were not numbers; for MoTeC, channels not read).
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
        diag!(
            "warning: {lost} of {} lines of `{}` could not be read ({} malformed, {} over the length limit); first: {}",
            stats.lines,
            Escaped(&stats.source),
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
            diag!(
                "note: `{}`: channel `{}` ({} messages, encoding `{}`, schema `{}`) {}",
                Escaped(&stats.source),
                Escaped(&channel.topic),
                channel.messages,
                Escaped(&channel.message_encoding),
                Escaped(&channel.schema),
                Escaped(&channel.read_as)
            );
        }
        for renamed in &mcap.renamed_signals {
            diag!(
                "warning: `{}`: {}",
                Escaped(&stats.source),
                Escaped(renamed)
            );
        }
        if mcap.more_renamed_signals > 0 {
            diag!(
                "warning: `{}`: and {} more JSON signals renamed `TOPIC[ch ID].FIELD`",
                Escaped(&stats.source),
                mcap.more_renamed_signals
            );
        }
        if mcap.is_damaged() {
            let lost = mcap
                .lost_messages()
                .map_or("an unknown number of".to_owned(), |n| n.to_string());
            diag!(
                "warning: `{}` is damaged: {} messages read, {lost} lost; {} payloads could not be decoded",
                Escaped(&stats.source), mcap.messages, mcap.bad_payloads
            );
            for line in mcap.damage_lines() {
                diag!("  {line}");
            }
            for example in mcap.bad_payload_examples.iter().take(5) {
                diag!("  {example}");
            }
            outcome = Outcome::PartialInput;
        }
    }
    if let Some(ld) = &stats.motec {
        if let Some(warning) = &ld.ldx_warning {
            diag!("warning: {} (laps from it are not known)", Escaped(warning));
        }
        if ld.is_damaged() {
            diag!(
                "warning: `{}` is damaged: {} of {} channels read, {} not{}",
                Escaped(&stats.source),
                ld.channels_read,
                ld.channels_read + ld.unread_channels,
                ld.unread_channels,
                if ld.list_broken {
                    " (the channel list ends early)"
                } else {
                    ""
                }
            );
            for problem in &ld.problems {
                diag!("  {}", Escaped(problem));
            }
            if ld.more_problems > 0 {
                diag!("  and {} more", ld.more_problems);
            }
            outcome = Outcome::PartialInput;
        }
    }
    if let Some(blf) = stats.blf.as_ref().filter(|b| b.is_damaged()) {
        diag!(
            "warning: `{}` is damaged: {} frames read; what could not be read:",
            Escaped(&stats.source),
            stats.frames
        );
        for line in blf.damage_lines() {
            diag!("  {}", Escaped(&line));
        }
        outcome = Outcome::PartialInput;
    }
    if let Some(mdf) = &stats.mdf4 {
        if report_mdf4(&stats.source, mdf) == Outcome::PartialInput {
            outcome = Outcome::PartialInput;
        }
    }
    outcome
}

/// The MDF4 part of [`report_losses`]: skipped channels (a note), damage and an
/// unfinalised file (exit 3).
fn report_mdf4(source: &str, mdf: &shocklog_ingest::mdf4::Mdf4Stats) -> Outcome {
    for skipped in &mdf.skipped {
        diag!("note: `{}`: {}", Escaped(source), Escaped(skipped));
    }
    if mdf.more_skipped > 0 {
        diag!(
            "note: `{}`: and {} more channels skipped",
            Escaped(source),
            mdf.more_skipped
        );
    }
    if !mdf.is_damaged() {
        return Outcome::Ok;
    }
    let unfinalised = if mdf.unfinalised {
        format!(
            "unfinalised (the logger did not close it: flags {:#06x}), recovered up to its last complete record; ",
            mdf.unfinalised_flags
        )
    } else {
        String::new()
    };
    diag!(
        "warning: `{}` is {unfinalised}{} records read, {} bytes of cut records lost, {} records unreadable",
        Escaped(source),
        mdf.records,
        mdf.lost_bytes,
        mdf.bad_records
    );
    for damage in &mdf.damage {
        diag!("  {}", Escaped(damage));
    }
    if mdf.more_damage > 0 {
        diag!("  and {} more", mdf.more_damage);
    }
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
        diag!(
            "warning: `{}`: {} rows repeat the previous row's time and {} go back in time (kept; the analysis drops backwards samples); first: {}",
            Escaped(&stats.source),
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
    diag!(
        "warning: `{}` was read in part: {}",
        Escaped(&stats.source),
        parts.join("; ")
    );
    Outcome::PartialInput
}
