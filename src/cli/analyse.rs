//! `shocklog analyse LOG... [--vehicle V] [--dbc D] [--clicks SPEC] [--out DIR]`: each log
//! to `DIR/<session>/summary.json`, its report `DIR/<session>/index.html` with the plots,
//! and a short table on stdout. Logs are analysed in
//! parallel, one summary each.

use super::design::fmt_num;
use super::log_input;
use super::session::{self, Session};
use super::{shown, Outcome};
use anyhow::Context as _;
use shocklog_analysis::identify::FitStatus;
use shocklog_analysis::{self as analysis, Summary};
use shocklog_output::terminal::{escape_message, Escaped};
use shocklog_report::table::Table;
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
    /// beside it. CSV logs need none, nor do an MCAP's JSON channels.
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
    /// Logs analysed at a time; default: the available cores. Each holds its session in
    /// memory while it runs.
    #[arg(
        long,
        short = 'j',
        value_name = "N",
        value_parser = clap::value_parser!(u16).range(1..),
        allow_hyphen_values = true
    )]
    pub jobs: Option<u16>,
}

/// One analysed session: its summary, where it was written, its report page.
pub struct Analysed {
    pub summary: Summary,
    pub summary_path: PathBuf,
    pub page: PathBuf,
    pub outcome: Outcome,
}

/// Writes a session's `summary.json` and its report (`index.html` and the plots) into
/// `out/<session>/`; returns the two paths.
pub fn write_session(out: &Path, session: &Session) -> anyhow::Result<(PathBuf, PathBuf)> {
    let summary = &session.analysis.summary;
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
    let setup = &session.plan.setup;
    let design = shocklog_vehicle::design::design(&setup.vehicle);
    let design_text = super::design::render(&design, &setup.origin, None);
    let report = shocklog_report::SessionReport {
        analysis: &session.analysis,
        vehicle_origin: &setup.origin,
        design_text: &design_text,
    };
    let page = shocklog_report::write_session(&dir, &report, &mut |stage| {
        bar.set_message(stage.to_owned());
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    diag!(
        "{}: report written in {:.2} s",
        Escaped(&summary.session),
        started.elapsed().as_secs_f64()
    );
    Ok((path, page))
}

/// Analyses one planned log completely: read, decode, analyse, write the summary and
/// report.
fn analyse_log(plan: session::Plan, out: &Path) -> anyhow::Result<Analysed> {
    let session = session::analyse(plan)?;
    let (summary_path, page) = write_session(out, &session)?;
    Ok(Analysed {
        summary: session.analysis.summary,
        summary_path,
        page,
        outcome: session.outcome,
    })
}

pub fn run(args: &AnalyseArgs, out: &mut dyn Write) -> anyhow::Result<Outcome> {
    let mut seen = std::collections::BTreeMap::new();
    for log in &args.logs {
        if let Some(other) = seen.insert(session::session_name(log), log) {
            anyhow::bail!(
                "`{}` and `{}` are both session `{}`: their summaries would overwrite each other in `{}`\nhint: rename one, or analyse them with different `--out` folders",
                shown(other),
                shown(log),
                Escaped(&session::session_name(log)),
                shown(&args.out)
            );
        }
    }
    // The flags once, then every log resolved, before any worker starts: a bad vehicle
    // file or clicks spec is one error, not one per log.
    let common = session::Common::resolve(args.vehicle.as_deref(), args.dbc.as_deref(), &args.csv)?;
    let clicks = session::parse_clicks(args.clicks.as_deref(), "--clicks")?;
    common.check_clicks(clicks.as_ref())?;
    let plans: Vec<anyhow::Result<session::Plan>> = args
        .logs
        .iter()
        .map(|log| session::plan(log, &common, clicks.as_ref()))
        .collect();
    let jobs = args.jobs.map_or_else(session::default_jobs, usize::from);
    let results = session::run_jobs(plans, jobs, |plan| analyse_log(plan?, &args.out));
    let mut outcome = Outcome::Ok;
    let mut failures = 0;
    for (log, result) in args.logs.iter().zip(results) {
        match result.unwrap_or_else(|| Err(anyhow::anyhow!("the analysis thread panicked"))) {
            Ok(done) => {
                let text = render(&done.summary, &done.summary_path, &done.page);
                // Names were escaped as they were put in; this catches any missed.
                out.write_all(escape_message(&text).as_bytes())?;
                if done.outcome == Outcome::PartialInput {
                    outcome = Outcome::PartialInput;
                }
            }
            Err(error) => {
                failures += 1;
                diag!("error: {}: {error:#}", shown(log));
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

/// The short table of one session; the names in it (session, vehicle, paths, the
/// signals warnings quote) escaped for the terminal.
pub fn render(summary: &Summary, path: &Path, page: &Path) -> String {
    let mut s = format!(
        "session {}: {} s at {} Hz, vehicle {}, filter {} (order {}, {} ms, -3 dB at {} Hz)\n",
        Escaped(&summary.session),
        fmt_num(summary.duration_s, 1),
        fmt_num(summary.rate_hz, 0),
        Escaped(&summary.vehicle),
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
        for (axle, m) in e.axles.iter() {
            let z = |x: Option<analysis::effective::Equivalent>| {
                x.map_or("-".to_owned(), |e| fmt_num(e.zeta, 2))
            };
            t.row([
                e.condition.to_string(),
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
    for (axle, fit) in summary.identification.iter() {
        s += &match (fit.status, fit.zeta, fit.natural_frequency_hz) {
            (FitStatus::Identified, Some(z), Some(f)) => format!(
                "  {axle} roll from motion ({}): zeta {}, f_n {} Hz, {} deg/g, fit R^2 {}\n",
                fit.segments,
                fmt_num(z, 2),
                fmt_num(f, 1),
                fmt_num(fit.roll_gradient_deg_per_g.unwrap_or(f64::NAN), 2),
                fmt_num(fit.fit_r_squared.unwrap_or(f64::NAN), 2)
            ),
            _ => format!(
                "  {axle} roll from motion: not identifiable: {}\n",
                Escaped(fit.reason.as_deref().unwrap_or_default())
            ),
        };
    }
    for line in &summary.verdicts {
        s += &format!("  - {}\n", Escaped(&line.text));
    }
    for suggestion in &summary.suggestions {
        s += &format!("  suggestion: {}\n", Escaped(&suggestion.text));
    }
    for warning in &summary.warnings {
        s += &format!("  warning: {}\n", Escaped(warning));
    }
    s += &format!("  summary: {}\n", shown(path));
    s += &format!("  report: {}\n\n", shown(page));
    s
}
