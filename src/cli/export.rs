//! `shocklog export LOG [--dbc D] -o OUT.csv|OUT.parquet|OUT.mcap [--wide --rate HZ]
//! [--signals ..]`: the decoded signals as a long table `time_s, signal, value` (time in
//! the log's own clock, values at full precision; Parquet also has the exact integer
//! `time_ns` first) or a resampled wide table; or the frames as MCAP (raw-frame
//! channel, decoded JSON channels, the DBC attached). The output is never one of the
//! inputs (exit 2) and is written whole or not at all (docs/outputs.md).

use super::frames;
use super::log_input::{self, LogArgs};
use super::Outcome;
use anyhow::Context as _;
use polars::prelude::*;
use shocklog_ingest::{OpenLog, SignalTable};
use shocklog_output::files::{AtomicFile, Inputs};
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
    Csv,
    Parquet,
    Mcap,
}

#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    #[command(flatten)]
    pub input: LogArgs,
    /// Output file; `.csv`, `.parquet` or `.mcap`.
    #[arg(short, long, value_name = "OUT", value_parser = output_path)]
    pub out: PathBuf,
    /// A wide table resampled on a uniform clock instead of the long form.
    #[arg(long, requires = "rate")]
    pub wide: bool,
    /// Resampling rate of `--wide`, Hz.
    #[arg(
        long,
        value_name = "HZ",
        value_parser = positive_rate,
        requires = "wide",
        allow_hyphen_values = true
    )]
    pub rate: Option<f64>,
    /// Only these signals (`MESSAGE.SIGNAL`, comma separated); the rest are not decoded.
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    pub signals: Vec<String>,
}

fn output_path(text: &str) -> Result<PathBuf, String> {
    let path = PathBuf::from(text);
    match format_of(&path) {
        Some(_) => Ok(path),
        None => Err(format!(
            "`{text}`: the output must end in `.csv`, `.parquet` or `.mcap`"
        )),
    }
}

fn positive_rate(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(rate) if rate.is_finite() && rate > 0.0 && rate <= 1e6 => Ok(rate),
        _ => Err(format!(
            "`{text}`: expected a rate in Hz, above 0 and at most 1000000"
        )),
    }
}

pub fn format_of(path: &Path) -> Option<ExportFormat> {
    match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
        "csv" => Some(ExportFormat::Csv),
        "parquet" => Some(ExportFormat::Parquet),
        "mcap" => Some(ExportFormat::Mcap),
        _ => None,
    }
}

pub fn run(args: &ExportArgs, _out: &mut dyn Write) -> anyhow::Result<Outcome> {
    // Before anything is read or created: the output must not be the log or the DBC
    // (through links too), or writing it would destroy what is being read.
    Inputs::new()
        .with(std::iter::once(&args.input.log).chain(args.input.dbc.as_ref()))
        .check_file(&args.out)?;
    if format_of(&args.out) == Some(ExportFormat::Mcap) {
        return export_mcap(args);
    }
    let log = OpenLog::open(&args.input.log)?;
    let found = log_input::dbc_for_log(
        &log,
        args.input.dbc.as_deref(),
        log_input::mcap_catalog(&log)?.as_ref(),
    )?;
    let mut dbc = match found {
        log_input::LogDbc::Csv => return export_decoded_log(args, log),
        // An MCAP's JSON channels are signals without a DBC.
        log_input::LogDbc::Mcap(None) => return export_decoded_log(args, log),
        log_input::LogDbc::Mcap(Some(dbc)) | log_input::LogDbc::Can(Some(dbc)) => *dbc,
        log_input::LogDbc::Can(None) => return Err(log_input::dbc_needed(&args.input.log)),
    };
    if !args.signals.is_empty() {
        let unknown = dbc.select(&args.signals);
        let known: Vec<&str> = dbc.signals.iter().map(|s| s.name.as_str()).collect();
        check_signals(&unknown, &known, &format!("the DBC `{}`", dbc.origin))?;
    }
    let ingest = log_input::read(log, Some(&dbc), &args.input.csv)?;
    write_export(args, ingest)
}

/// A log read without a DBC: a CSV's columns or an MCAP's JSON channels are its
/// signals, and `--signals` is checked against them once read.
fn export_decoded_log(args: &ExportArgs, log: OpenLog) -> anyhow::Result<Outcome> {
    let what = match log.format() {
        shocklog_ingest::LogFormat::Csv => "CSV",
        shocklog_ingest::LogFormat::Mdf4 => "MDF4",
        _ => "MCAP",
    };
    let ingest = log_input::read(log, None, &args.input.csv)?;
    log_input::check_decoded(&args.input.log, &ingest, false)?;
    let known: Vec<&str> = ingest
        .table
        .signals
        .iter()
        .map(|s| s.name.as_str())
        .collect();
    let unknown: Vec<String> = args
        .signals
        .iter()
        .filter(|name| !known.contains(&name.as_str()))
        .cloned()
        .collect();
    check_signals(
        &unknown,
        &known,
        &format!("the {what} `{}`", args.input.log.display()),
    )?;
    write_export(args, ingest)
}

/// An error naming the unknown `--signals`, the closest known names and all of them.
fn check_signals(unknown: &[String], known: &[&str], source: &str) -> anyhow::Result<()> {
    if unknown.is_empty() {
        return Ok(());
    }
    anyhow::bail!(
        "unknown signal{} {}; {source} has: {}",
        if unknown.len() > 1 { "s" } else { "" },
        unknown
            .iter()
            .map(|u| format!("`{u}`{}", super::closest_hint(u, known)))
            .collect::<Vec<_>>()
            .join(", "),
        known.join(", ")
    )
}

fn write_export(args: &ExportArgs, ingest: shocklog_ingest::Ingest) -> anyhow::Result<Outcome> {
    let mut table = ingest.table;
    if !args.signals.is_empty() {
        table.signals.retain(|s| args.signals.contains(&s.name));
    }
    let format = format_of(&args.out).context("output format")?;
    write_table(
        &table,
        &args.out,
        format,
        args.wide.then_some(args.rate).flatten(),
    )
    .with_context(|| format!("writing `{}`", args.out.display()))?;
    diag!(
        "wrote {} ({} signals, {} samples)",
        super::shown(&args.out),
        table.non_empty().count(),
        table.sample_count()
    );
    Ok(log_input::report_losses(&ingest.stats))
}

/// The log's frames to MCAP, streamed: the raw-frame channel, and with a DBC (flag,
/// attached or beside the log) the decoded JSON channels and the DBC attached.
fn export_mcap(args: &ExportArgs) -> anyhow::Result<Outcome> {
    use shocklog_ingest::mcap::writer::{LogWriter, WriterSettings};
    let log = &args.input.log;
    let input = OpenLog::open(log)?;
    if input.format() == shocklog_ingest::LogFormat::Csv {
        anyhow::bail!(
            "`{}` is a CSV: MCAP export writes CAN frames, and a CSV has none\nhint: export it to `.csv` or `.parquet`",
            log.display()
        );
    }
    let catalog = log_input::mcap_catalog(&input)?;
    let mut source = log_input::find_dbc_source(log, args.input.dbc.as_deref(), catalog.as_ref())?;
    if let Some((dbc, ..)) = source.as_mut() {
        if !args.signals.is_empty() {
            let unknown = dbc.select(&args.signals);
            let known: Vec<&str> = dbc.signals.iter().map(|s| s.name.as_str()).collect();
            check_signals(&unknown, &known, &format!("the DBC `{}`", dbc.origin))?;
        }
    }
    if args.wide {
        anyhow::bail!(
            "`--wide` applies to CSV and Parquet; MCAP keeps every frame at its own time"
        );
    }
    let shown = super::shown(&args.out).to_string();
    // Written under a temporary name and renamed into place only when complete: a
    // failed export leaves an earlier file as it was.
    let output = AtomicFile::create(&args.out)?;
    let mut writer = LogWriter::new(
        std::io::BufWriter::with_capacity(1 << 20, output.handle()?),
        // Each bus of the log gets its own channel, declared with its first frame.
        &WriterSettings {
            bus: String::new(),
            ..WriterSettings::default()
        },
        source
            .as_ref()
            .map(|(dbc, name, bytes)| (dbc, name.as_str(), bytes.as_slice())),
    )?;
    let mut failure = None;
    let total = input.size_bytes().unwrap_or(0);
    let bar = super::progress::bytes(total, &format!("exporting {}", log.display()));
    let progress = |bytes| bar.set_position(bytes);
    let options = shocklog_ingest::ReadOptions {
        progress: Some(&progress),
        ..shocklog_ingest::ReadOptions::default()
    };
    let stats = input.read_frames(&options, &mut |frame| {
        if failure.is_none() {
            failure = writer.frame(frame).err();
        }
    });
    bar.finish_and_clear();
    let stats = stats?;
    if let Some(error) = failure {
        return Err(error).with_context(|| format!("writing `{shown}`"));
    }
    if let Some(mcap) = &stats.mcap {
        // Before the output is committed: a refusal leaves an earlier file as it was.
        refuse_dropping_json(log, mcap, source.is_some())?;
    }
    let frames = writer.frames;
    use std::io::Write as _;
    writer
        .finish()
        .with_context(|| format!("writing `{shown}`"))?
        .flush()
        .with_context(|| format!("writing `{shown}`"))?;
    output.commit()?;
    diag!(
        "wrote {shown} ({frames} frames{})",
        source.map_or(", no DBC: raw frames only".to_owned(), |(dbc, ..)| format!(
            ", decoded with {}",
            shocklog_output::terminal::Escaped(&dbc.origin)
        ))
    );
    Ok(log_input::report_losses(&stats))
}

/// An MCAP's decoded (JSON) channels are not frames: MCAP export, which writes the
/// frames (and their decoding through a DBC), would drop them unless the frames are
/// there and a DBC gives the signals back. Refused then, from what the read met.
fn refuse_dropping_json(
    log: &Path,
    catalog: &shocklog_ingest::mcap::McapStats,
    has_dbc: bool,
) -> anyhow::Result<()> {
    let is_json = |c: &&shocklog_ingest::mcap::ChannelStats| c.message_encoding == "json";
    let json: Vec<_> = catalog.channels.iter().filter(is_json).collect();
    let json_messages: u64 = json.iter().map(|c| c.messages).sum();
    let frames: u64 = catalog
        .channels
        .iter()
        .filter(|c| !c.skipped && !is_json(c))
        .map(|c| c.messages)
        .sum();
    if json_messages == 0 || (frames > 0 && has_dbc) {
        return Ok(());
    }
    let why = if frames == 0 {
        "and no CAN frames".to_owned()
    } else {
        format!("besides {frames} CAN frames, and no DBC to decode them again")
    };
    anyhow::bail!(
        "`{}` holds {json_messages} decoded (JSON) messages on {} channel(s) {why}: MCAP export writes CAN frames and would drop them\nhint: export the signals to `.csv` or `.parquet`",
        super::shown(log),
        json.len()
    )
}

/// Writes the long form (or the wide form at `wide_rate_hz`) in `format`, whole or not
/// at all (a temporary file renamed over `path` when complete).
pub fn write_table(
    table: &SignalTable,
    path: &Path,
    format: ExportFormat,
    wide_rate_hz: Option<f64>,
) -> anyhow::Result<()> {
    let time: frames::TimeColumns = match format {
        ExportFormat::Csv => frames::time_columns_text,
        ExportFormat::Parquet => frames::time_columns_parquet,
        ExportFormat::Mcap => anyhow::bail!("MCAP is written from frames, not from a signal table"),
    };
    let output = AtomicFile::create(path)?;
    let mut writer = BatchWriter {
        format,
        file: Some(output.handle()?),
        csv: None,
        parquet: None,
    };
    match wide_rate_hz {
        Some(rate) => writer.write(frames::wide_frame(table, rate, time)?)?,
        None => table.long_batches(1 << 20, |times, names, values| {
            writer.write(frames::long_frame(time(times), names, values)?)
        })?,
    }
    writer.finish()?;
    output.commit()?;
    Ok(())
}

/// Opens the polars batched writer on the first batch (it needs the schema).
struct BatchWriter {
    format: ExportFormat,
    file: Option<std::fs::File>,
    csv: Option<polars::io::csv::write::BatchedWriter<std::fs::File>>,
    parquet: Option<polars::io::parquet::write::BatchedWriter<std::fs::File>>,
}

impl BatchWriter {
    fn write(&mut self, batch: DataFrame) -> PolarsResult<()> {
        if let Some(file) = self.file.take() {
            match self.format {
                ExportFormat::Csv => {
                    self.csv = Some(
                        CsvWriter::new(file)
                            .include_header(true)
                            .batched(batch.schema())?,
                    )
                }
                ExportFormat::Parquet => {
                    self.parquet = Some(
                        ParquetWriter::new(file)
                            .with_compression(ParquetCompression::Zstd(None))
                            .batched(batch.schema())?,
                    )
                }
                // write_table refuses MCAP before any batch.
                ExportFormat::Mcap => {}
            }
        }
        if let Some(csv) = &mut self.csv {
            csv.write_batch(&batch)?;
        }
        if let Some(parquet) = &mut self.parquet {
            parquet.write_batch(&batch)?;
        }
        Ok(())
    }

    fn finish(self) -> PolarsResult<()> {
        if let Some(mut csv) = self.csv {
            csv.finish()?;
        }
        if let Some(parquet) = self.parquet {
            parquet.finish()?;
        }
        Ok(())
    }
}
