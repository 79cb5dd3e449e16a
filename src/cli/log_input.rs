//! What `inspect`, `export` and `analyse` share: a log path and its DBC, read with
//! progress, and the warning plus exit code 3 when part of it could not be read.

use super::Outcome;
use crate::ingest::mcap::{self as mcap_in, McapStats};
use crate::ingest::{self, dbc::Dbc, Ingest, IngestStats};
use crate::vehicle::Vehicle;
use anyhow::Context as _;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, clap::Args)]
pub struct LogArgs {
    /// The log: a candump file (`-l` or stdout format), a Vector ASC file or an MCAP
    /// file; the format is told from the content.
    pub log: PathBuf,
    /// DBC to decode with; default: the DBC attached to an MCAP log, else `LOG-STEM.dbc`
    /// beside the log.
    #[arg(long, value_name = "FILE")]
    pub dbc: Option<PathBuf>,
}

/// The DBC named by `--dbc`, else the one attached to an MCAP log, else the one beside
/// the log, else none.
pub fn find_dbc(log: &Path, dbc: Option<&Path>) -> anyhow::Result<Option<Dbc>> {
    Ok(find_dbc_source(log, dbc)?.map(|(dbc, _, _)| dbc))
}

/// [`find_dbc`] with the DBC's file name and bytes (to attach to an MCAP written from
/// the log).
pub fn find_dbc_source(
    log: &Path,
    dbc: Option<&Path>,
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
    if let Some(catalog) = mcap_catalog(log)? {
        if let Some((name, bytes)) = mcap_in::attached(&catalog, ".dbc") {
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
pub fn mcap_catalog(log: &Path) -> anyhow::Result<Option<McapStats>> {
    use std::io::Read as _;
    let Ok(mut file) = std::fs::File::open(log) else {
        // The read that follows names the problem.
        return Ok(None);
    };
    let mut magic = [0u8; 8];
    if file.read_exact(&mut magic).is_err() || !magic.starts_with(b"\x89MCAP") {
        return Ok(None);
    }
    let size = file.metadata().map(|m| m.len()).unwrap_or(0);
    let catalog = mcap_in::catalog(std::io::BufReader::new(file), size)
        .with_context(|| format!("reading `{}`", log.display()))?;
    Ok(Some(catalog))
}

/// The vehicle file attached to an MCAP log (a dyno CSV it names is taken from the
/// attachments too), when the log has one.
pub fn attached_vehicle(log: &Path) -> anyhow::Result<Option<Vehicle>> {
    let Some(catalog) = mcap_catalog(log)? else {
        return Ok(None);
    };
    let Some((name, bytes)) = mcap_in::attached(&catalog, ".toml") else {
        return Ok(None);
    };
    let origin = format!("{} (attached {name})", log.display());
    let text = String::from_utf8_lossy(bytes);
    let read_csv = |wanted: &str| {
        catalog
            .attachments
            .iter()
            .find(|a| a.name == wanted || a.name.rsplit('/').next() == Some(wanted))
            .and_then(|a| a.data.as_ref())
            .map(|d| String::from_utf8_lossy(d).into_owned())
            .ok_or_else(|| {
                std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    format!("`{wanted}` is not attached"),
                )
            })
    };
    Ok(Some(crate::vehicle::config::parse_str(
        &text, &origin, &read_csv,
    )?))
}

/// A metadata value of an MCAP log (`shocklog` record, key `clicks`, say).
pub fn mcap_metadata(log: &Path, record: &str, key: &str) -> anyhow::Result<Option<String>> {
    Ok(mcap_catalog(log)?.and_then(|c| {
        c.metadata
            .iter()
            .find(|m| m.name == record)
            .and_then(|m| m.entries.get(key).cloned())
    }))
}

/// Reads the log, showing progress on a terminal.
pub fn read(log: &Path, dbc: Option<&Dbc>) -> anyhow::Result<Ingest> {
    let total = std::fs::metadata(log).map(|m| m.len()).unwrap_or(0);
    let bar = super::progress::bytes(total, &format!("reading {}", log.display()));
    let result = ingest::read_can_log(log, dbc, &mut |bytes| bar.set_position(bytes));
    bar.finish_and_clear();
    Ok(result?)
}

/// Says on stderr what could not be read; `PartialInput` (exit 3) when lines, messages
/// or part of an MCAP file were lost.
pub fn report_losses(stats: &IngestStats) -> Outcome {
    let mut outcome = Outcome::Ok;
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
