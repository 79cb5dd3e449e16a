//! `shocklog analyse LOG... [--vehicle V] [--dbc D] [--clicks SPEC] [--out DIR]`: each log
//! to `DIR/<session>/summary.json`, its report `DIR/<session>/index.html` with the plots,
//! and a short table on stdout. Logs are analysed in
//! parallel, one summary each.

use super::design::fmt_num;
use super::log_input;
use super::Outcome;
use anyhow::Context as _;
use shocklog_analysis::{self as analysis, Summary};
use shocklog_report::table::Table;
use shocklog_sim::ClicksOverride;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct AnalyseArgs {
    /// Logs to analyse (candump, Vector ASC, MCAP or CSV); each gives one session.
    #[arg(required = true, value_name = "LOG")]
    pub logs: Vec<PathBuf>,
    /// Vehicle description (TOML, docs/vehicle.md) with its `[channels]` map; default:
    /// the vehicle attached to an MCAP log, else the built-in paper car.
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
    /// DBC for every CAN log; default: the DBC attached to an MCAP log, else `LOG-STEM.dbc`
    /// beside it. CSV logs need none.
    #[arg(long, value_name = "FILE")]
    pub dbc: Option<PathBuf>,
    #[command(flatten)]
    pub csv: log_input::CsvArgs,
    /// Clicks fitted in the session(s), e.g. `corner=5/6,heave=none`; default: a
    /// `LOG-STEM.clicks` file beside the log, else an MCAP log's `shocklog` metadata
    /// `clicks`, else the vehicle file's clicks.
    #[arg(long, value_name = "SPEC")]
    pub clicks: Option<String>,
    /// Output folder; one subfolder per session.
    #[arg(long, value_name = "DIR", default_value = "reports")]
    pub out: PathBuf,
}

/// The session name of a log: its file stem.
pub fn session_name(log: &Path) -> String {
    log.file_stem().map_or_else(
        || "session".to_owned(),
        |s| s.to_string_lossy().into_owned(),
    )
}

/// Clicks for a log: the flag, else `LOG-STEM.clicks` beside it.
fn clicks_for(
    log: &Path,
    flag: Option<&str>,
    catalog: Option<&shocklog_ingest::mcap::McapStats>,
) -> anyhow::Result<Option<(ClicksOverride, String)>> {
    let (spec, origin) = match flag {
        Some(spec) => (spec.to_owned(), "--clicks".to_owned()),
        None => {
            let sidecar = log.with_extension("clicks");
            match std::fs::read_to_string(&sidecar) {
                Ok(text) => (text.trim().to_owned(), sidecar.display().to_string()),
                Err(_) => {
                    match catalog.and_then(|c| log_input::mcap_metadata(c, "shocklog", "clicks")) {
                        Some(spec) if !spec.trim().is_empty() => (
                            spec,
                            format!("{} (metadata `shocklog.clicks`)", log.display()),
                        ),
                        _ => return Ok(None),
                    }
                }
            }
        }
    };
    let parsed = ClicksOverride::parse(&spec).with_context(|| format!("clicks from {origin}"))?;
    Ok(Some((parsed, origin)))
}

/// One analysed session: its summary, where it was written, its report page.
pub struct Analysed {
    pub summary: Summary,
    pub summary_path: PathBuf,
    pub page: PathBuf,
    pub outcome: Outcome,
}

/// A log read and analysed, with what the report draws and the car as fitted.
pub struct Session {
    pub summary: Summary,
    pub series: shocklog_analysis::traces::ReportSeries,
    pub vehicle: shocklog_vehicle::Vehicle,
    pub design: shocklog_vehicle::design::Design,
    pub vehicle_origin: String,
    pub outcome: Outcome,
}

/// Files over this size get progress bars on a terminal.
const LONG_LOG_BYTES: u64 = 8 * 1024 * 1024;

/// Reads, decodes and analyses one log: the vehicle from `vehicle_path`, else one
/// attached to an MCAP log, else the built-in car; the clicks from `clicks`, else the
/// sidecar or MCAP metadata.
pub fn analyse_session(
    log: &Path,
    vehicle_path: Option<&Path>,
    dbc_path: Option<&Path>,
    clicks: Option<&str>,
    csv: &log_input::CsvArgs,
) -> anyhow::Result<Session> {
    // Attachments and metadata of an MCAP log, read once for the vehicle, clicks and DBC.
    let catalog = log_input::mcap_catalog(log)?;
    let (base, vehicle_origin) = match vehicle_path {
        Some(path) => (super::load_vehicle(Some(path))?, path.display().to_string()),
        None => match catalog
            .as_ref()
            .map(|c| log_input::attached_vehicle(log, c))
            .transpose()?
            .flatten()
        {
            Some(vehicle) => (vehicle, format!("{} (attached vehicle)", log.display())),
            None => (
                super::load_vehicle(None)?,
                shocklog_vehicle::DEFAULT_VEHICLE_ORIGIN.to_owned(),
            ),
        },
    };
    let vehicle = match clicks_for(log, clicks, catalog.as_ref())? {
        Some((clicks, _)) => clicks.apply(&base)?,
        None => base,
    };
    let dbc = match log_input::dbc_for_log(log, dbc_path, catalog.as_ref())? {
        log_input::LogDbc::Csv => None,
        log_input::LogDbc::Can(dbc) => Some(*dbc.with_context(|| {
            format!(
                "`{}` needs a DBC\nhint: give `--dbc FILE` or put `{}` beside the log",
                log.display(),
                log.with_extension("dbc").display()
            )
        })?),
    };
    let started = std::time::Instant::now();
    let ingest = log_input::read(log, dbc.as_ref(), csv)?;
    let read_s = started.elapsed().as_secs_f64();
    let outcome = log_input::report_losses(&ingest.stats);
    let design = shocklog_vehicle::design::design(&vehicle);
    let session = session_name(log);
    let read_what = match &ingest.stats.csv {
        Some(csv) => format!("{} CSV rows", csv.data_rows),
        None => format!("{} frames", ingest.stats.frames),
    };
    let long = std::fs::metadata(log).is_ok_and(|m| m.len() >= LONG_LOG_BYTES);
    let bar = super::progress::spinner(&format!("analysing {session}"), long);
    let (summary, series) = analysis::analyse_owned_for_report(
        &session,
        ingest.table,
        &ingest.stats,
        &vehicle,
        &design,
    )
    .with_context(|| format!("analysing `{}`", log.display()))?;
    bar.finish_and_clear();
    let analysis_s = started.elapsed().as_secs_f64() - read_s;
    eprintln!(
        "{}: read and decoded {read_what} in {read_s:.2} s, analysed in {analysis_s:.2} s",
        log.display()
    );
    Ok(Session {
        summary,
        series,
        vehicle,
        design,
        vehicle_origin,
        outcome,
    })
}

/// Writes a session's `summary.json` and its report (`index.html` and the plots) into
/// `out/<session>/`; returns the two paths.
pub fn write_session(out: &Path, session: &Session) -> anyhow::Result<(PathBuf, PathBuf)> {
    let summary = &session.summary;
    let dir = out.join(&summary.session);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating `{}`", dir.display()))?;
    let path = dir.join("summary.json");
    let file =
        std::fs::File::create(&path).with_context(|| format!("writing `{}`", path.display()))?;
    serde_json::to_writer_pretty(std::io::BufWriter::new(file), summary)
        .with_context(|| format!("writing `{}`", path.display()))?;
    let started = std::time::Instant::now();
    let long = summary.duration_s > 300.0;
    let bar = super::progress::stages(6, &format!("report {}", summary.session), long);
    let design_text = super::design::render(&session.design, &session.vehicle_origin, None);
    let report = shocklog_report::SessionReport {
        summary,
        series: &session.series,
        vehicle: &session.vehicle,
        vehicle_origin: &session.vehicle_origin,
        design_text: &design_text,
    };
    let page = shocklog_report::write_session(&dir, &report, &mut |stage| {
        bar.set_message(stage.to_owned());
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    eprintln!(
        "{}: report written in {:.2} s",
        summary.session,
        started.elapsed().as_secs_f64()
    );
    Ok((path, page))
}

/// Analyses one log completely: read, decode, analyse, write the summary and report.
pub fn analyse_log(log: &Path, args: &AnalyseArgs) -> anyhow::Result<Analysed> {
    let session = analyse_session(
        log,
        args.vehicle.as_deref(),
        args.dbc.as_deref(),
        args.clicks.as_deref(),
        &args.csv,
    )?;
    let (summary_path, page) = write_session(&args.out, &session)?;
    Ok(Analysed {
        summary: session.summary,
        summary_path,
        page,
        outcome: session.outcome,
    })
}

pub fn run(args: &AnalyseArgs, out: &mut dyn Write) -> anyhow::Result<Outcome> {
    let mut seen = std::collections::BTreeMap::new();
    for log in &args.logs {
        if let Some(other) = seen.insert(session_name(log), log) {
            anyhow::bail!(
                "`{}` and `{}` are both session `{}`: their summaries would overwrite each other in `{}`\nhint: rename one, or analyse them with different `--out` folders",
                other.display(),
                log.display(),
                session_name(log),
                args.out.display()
            );
        }
    }
    // At most two logs at a time: the machines this runs on have two cores, and each
    // analysis holds a session in memory.
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 2);
    let mut results: Vec<Option<anyhow::Result<Analysed>>> =
        (0..args.logs.len()).map(|_| None).collect();
    for (chunk_index, chunk) in args.logs.chunks(workers).enumerate() {
        let chunk_results: Vec<anyhow::Result<Analysed>> = std::thread::scope(|scope| {
            let handles: Vec<_> = chunk
                .iter()
                .map(|log| scope.spawn(move || analyse_log(log, args)))
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join()
                        .unwrap_or_else(|_| Err(anyhow::anyhow!("the analysis thread panicked")))
                })
                .collect()
        });
        for (i, result) in chunk_results.into_iter().enumerate() {
            results[chunk_index * workers + i] = Some(result);
        }
    }
    let mut outcome = Outcome::Ok;
    let mut failures = 0;
    for (log, result) in args.logs.iter().zip(results.into_iter().flatten()) {
        match result {
            Ok(done) => {
                out.write_all(render(&done.summary, &done.summary_path, &done.page).as_bytes())?;
                if done.outcome == Outcome::PartialInput {
                    outcome = Outcome::PartialInput;
                }
            }
            Err(error) => {
                failures += 1;
                eprintln!("error: {}: {error:#}", log.display());
            }
        }
    }
    if failures > 0 {
        anyhow::bail!(
            "{failures} of {} logs could not be analysed",
            args.logs.len()
        );
    }
    Ok(outcome)
}

/// The short table of one session.
pub fn render(summary: &Summary, path: &Path, page: &Path) -> String {
    let mut s = format!(
        "session {}: {} s at {} Hz, vehicle {}, filter {} (order {}, {} ms, -3 dB at {} Hz)\n",
        summary.session,
        fmt_num(summary.duration_s, 1),
        fmt_num(summary.rate_hz, 0),
        summary.vehicle,
        summary.filter.kind,
        summary.filter.order,
        fmt_num(summary.filter.window_ms, 0),
        fmt_num(summary.filter.cutoff_hz, 0)
    );
    let durations: Vec<String> = summary
        .conditions
        .durations_s
        .iter()
        .map(|(c, d)| format!("{c} {d:.1} s"))
        .collect();
    s += &format!("  conditions: {}\n", durations.join(", "));
    let mut t = Table::new(
        ["condition", "axle", "ride C", "ride R", "roll C", "roll R"],
        2,
    );
    for e in &summary.effective {
        for (axle, m) in &e.axles {
            let z = |x: Option<analysis::effective::Equivalent>| {
                x.map_or("-".to_owned(), |e| fmt_num(e.zeta, 2))
            };
            t.row([
                e.condition.clone(),
                axle.to_string(),
                z(m.heave.compression),
                z(m.heave.rebound),
                z(m.roll.compression),
                z(m.roll.rebound),
            ]);
        }
    }
    s += "  effective damping ratio (energy-equivalent, dyno curves at the session's clicks)\n";
    s += &t.render(4);
    for (axle, fit) in &summary.identification {
        s += &match (fit.status, fit.zeta, fit.natural_frequency_hz) {
            ("identified", Some(z), Some(f)) => format!(
                "  {axle} roll from motion ({}): zeta {}, f_n {} Hz, {} deg/g, fit R^2 {}\n",
                fit.segments,
                fmt_num(z, 2),
                fmt_num(f, 1),
                fmt_num(fit.roll_gradient_deg_per_g.unwrap_or(f64::NAN), 2),
                fmt_num(fit.fit_r_squared.unwrap_or(f64::NAN), 2)
            ),
            _ => format!(
                "  {axle} roll from motion: not identifiable: {}\n",
                fit.reason.clone().unwrap_or_default()
            ),
        };
    }
    for line in &summary.verdicts {
        s += &format!("  - {}\n", line.text);
    }
    for suggestion in &summary.suggestions {
        s += &format!("  suggestion: {}\n", suggestion.text);
    }
    for warning in &summary.warnings {
        s += &format!("  warning: {warning}\n");
    }
    s += &format!("  summary: {}\n", path.display());
    s += &format!("  report: {}\n\n", page.display());
    s
}
