//! `shocklog analyse LOG... [--vehicle V] [--dbc D] [--clicks SPEC] [--out DIR]`: each log
//! to `DIR/<session>/summary.json`, its report `DIR/<session>/index.html` with the plots,
//! and a short table on stdout. Logs are analysed in
//! parallel, one summary each. A session folder is named after the log's stem made a
//! plain name (suffixed when two logs share it) and written whole (docs/outputs.md).

use super::design::fmt_num;
use super::log_input;
use super::session::{self, Session};
use super::{shown, Outcome};
use anyhow::Context as _;
use shocklog_analysis::identify::FitStatus;
use shocklog_analysis::laps::LapSelection;
use shocklog_analysis::traces::TimeWindow;
use shocklog_analysis::{self as analysis, Summary};
use shocklog_output::files::{AtomicFile, OutputFolder, StagedFolder};
use shocklog_output::terminal::{escape_message, Escaped};
use shocklog_report::table::Table;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct AnalyseArgs {
    /// Logs to analyse (candump, Vector ASC, PEAK TRC, MCAP or CSV); each gives one session.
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
    /// Clicks fitted in the session(s), per axle, e.g.
    /// `front.corner=3/4,front.heave=5/6,rear.corner=4/3,rear.heave=none`, or both axles at
    /// once, `corner=5/6,heave=none` (docs/analysis.md); default: a
    /// `LOG-STEM.clicks` file beside the log, else an MCAP log's `shocklog` metadata
    /// `clicks`, else the vehicle file's clicks.
    #[arg(long, value_name = "SPEC")]
    pub clicks: Option<String>,
    /// Also write the summary's tables beside each `summary.json`: `csv` gives
    /// `histograms.csv` (per velocity bin, the percent of time of every damper and
    /// condition), `shares.csv` (per damper and condition, the low-/high-speed bump and
    /// rebound shares with their intervals) and `damping.csv` (per axle, mode, direction
    /// and condition, the effective damping ratio, interval, band and verdict);
    /// columns in docs/analysis.md.
    #[arg(long, value_name = "FORMAT")]
    pub tables: Option<TablesFormat>,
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
    /// Also draw the traces from START to END at full detail (`traces-window.png`),
    /// seconds from the session start, e.g. `12.5:30`; it must lie inside every session.
    #[arg(long, value_name = "START:END", value_parser = TimeWindow::parse, allow_hyphen_values = true)]
    pub window: Option<TimeWindow>,
    /// Analyse these laps only, e.g. `2-5` or `2-5,7` (numbered as MoTeC i2 does: lap 1
    /// is the out-lap); default: every timed lap, out- and in-laps left out. Laps come
    /// from a MoTeC `.ldx`, or the vehicle's `lap_number`, `lap_beacon` or GPS channels
    /// (docs/analysis.md, "Laps").
    #[arg(long, value_name = "LAPS", value_parser = parse_laps)]
    pub laps: Option<LapSelection>,
    /// Count out- and in-laps in the figures (`all` and every condition).
    #[arg(long)]
    pub include_out_in_laps: bool,
}

fn parse_laps(text: &str) -> Result<LapSelection, String> {
    text.parse()
}

/// How `--tables` writes the summary's tables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TablesFormat {
    /// Comma-separated, one file per table, for spreadsheets.
    Csv,
}

/// One analysed session: its summary, where it was written, its report page.
pub struct Analysed {
    pub summary: Summary,
    pub summary_path: PathBuf,
    pub page: PathBuf,
    pub outcome: Outcome,
}

/// Writes a session's `summary.json` and its report (`index.html` and the plots) into a
/// staging folder in `--out`, swapped into `out/<folder>/` as one (two runs into one
/// folder never mix their files; nothing is written through a symlink); returns the
/// two paths as placed.
pub fn write_session(
    out: &OutputFolder,
    folder: &str,
    session: &Session,
    tables: Option<TablesFormat>,
) -> anyhow::Result<(PathBuf, PathBuf)> {
    let summary = &session.analysis.summary;
    let staged = out.stage(folder)?;
    AtomicFile::write_with(&staged.file("summary.json")?, |w| {
        serde_json::to_writer_pretty(w, summary).map_err(std::io::Error::other)
    })?;
    if tables == Some(TablesFormat::Csv) {
        for (name, text) in shocklog_report::csv_tables::tables(summary) {
            AtomicFile::write_with(&staged.file(name)?, |w| w.write_all(text.as_bytes()))?;
        }
    }
    let started = std::time::Instant::now();
    let long = summary.duration_s > 300.0;
    let bar = super::progress::stages(8, &format!("report {}", summary.session), long);
    let setup = &session.plan.setup;
    let design = shocklog_vehicle::design::design(&setup.vehicle);
    let report = shocklog_report::SessionReport {
        analysis: &session.analysis,
        vehicle_origin: &setup.origin,
        design: &design,
    };
    shocklog_report::write_session(staged.path(), &report, &mut |stage| {
        bar.set_message(stage.to_owned());
        bar.inc(1);
    })
    .with_context(|| staging_context(&staged))?;
    bar.finish_and_clear();
    let paths = (
        staged.final_file("summary.json")?,
        staged.final_file("index.html")?,
    );
    staged.commit_keeping(shocklog_report::is_report_file)?;
    diag!(
        "{}: report written in {:.2} s",
        Escaped(&summary.session),
        started.elapsed().as_secs_f64()
    );
    Ok(paths)
}

/// Where a report's files really go, for an error that names the staging folder.
pub(crate) fn staging_context(staged: &StagedFolder) -> String {
    format!(
        "writing the report into `{}` (staged in `{}`)",
        staged.destination().display(),
        staged.path().display()
    )
}

/// Analyses one planned log completely: read, decode, analyse, write the summary and
/// report into its session folder.
fn analyse_log(
    plan: session::Plan,
    out: &OutputFolder,
    folder: &str,
    tables: Option<TablesFormat>,
) -> anyhow::Result<Analysed> {
    let session = session::analyse(plan)?;
    let (summary_path, page) = write_session(out, folder, &session, tables)?;
    Ok(Analysed {
        summary: session.analysis.summary,
        summary_path,
        page,
        outcome: session.outcome,
    })
}

/// The session folder of each log inside `--out`: its session name made a plain folder
/// name, `-2`, `-3`, ... for a name another log has taken (each said on stderr). No
/// folder may hold one of the run's inputs, as it is replaced whole.
fn session_folders(args: &AnalyseArgs, out: &mut OutputFolder) -> anyhow::Result<Vec<String>> {
    let inputs = session::inputs(&args.logs, &[args.vehicle.as_deref(), args.dbc.as_deref()]);
    let mut first_of: std::collections::BTreeMap<String, &Path> = Default::default();
    let mut folders = Vec::new();
    for log in &args.logs {
        let name = session::session_name(log);
        let claim = out.claim(&name);
        let path = out.path_of(&claim.folder)?;
        inputs.check_folder(&path)?;
        if claim.changed {
            let why = match first_of.get(&name) {
                Some(first) => format!(
                    "`{}` is session `{}` too",
                    Escaped(&first.to_string_lossy()),
                    Escaped(&name)
                ),
                None => format!("`{}` is not a plain folder name", Escaped(&name)),
            };
            diag!(
                "note: `{}` is written to `{}`: {why}",
                Escaped(&log.to_string_lossy()),
                Escaped(&path.to_string_lossy())
            );
        }
        first_of.entry(name).or_insert(log);
        folders.push(claim.folder);
    }
    Ok(folders)
}

pub fn run(args: &AnalyseArgs, out: &mut dyn Write) -> anyhow::Result<Outcome> {
    let mut folder = OutputFolder::new(&args.out);
    let folders = session_folders(args, &mut folder)?;
    // The flags once, then every log resolved, before any worker starts: a bad vehicle
    // file or clicks spec is one error, not one per log.
    let common = session::Common::resolve(args.vehicle.as_deref(), args.dbc.as_deref(), &args.csv)?;
    let clicks = session::parse_clicks(args.clicks.as_deref(), "--clicks")?;
    common.check_clicks(clicks.as_ref())?;
    let plans: Vec<(anyhow::Result<session::Plan>, &str)> = args
        .logs
        .iter()
        .zip(&folders)
        .map(|(log, name)| {
            let plan = session::plan(log, &common, clicks.as_ref()).map(|mut plan| {
                plan.setup.settings.traces.window = args.window;
                let laps = &mut plan.setup.settings.laps;
                if args.laps.is_some() {
                    laps.selection.clone_from(&args.laps);
                }
                laps.include_out_in |= args.include_out_in_laps;
                plan
            });
            (plan, name.as_str())
        })
        .collect();
    let jobs = args.jobs.map_or_else(session::default_jobs, usize::from);
    let results = session::run_jobs(plans, jobs, |(plan, name)| {
        analyse_log(plan?, &folder, name, args.tables)
    });
    let mut outcome = Outcome::Ok;
    let mut failures = 0;
    let mut usage = false;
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
                usage |= super::is_usage(&error);
                diag!("error: {}: {error:#}", shown(log));
            }
        }
    }
    if failures > 0 {
        let message = format!(
            "{failures} of {} logs could not be analysed",
            args.logs.len()
        );
        // A `--window` outside a session is the user's to fix: exit 2, as clap's are.
        return Err(if usage {
            anyhow::Error::new(super::UsageError(message))
        } else {
            anyhow::anyhow!(message)
        });
    }
    Ok(outcome)
}

/// The setup lines: one per axle, the `--clicks` that reruns them, the before/after
/// table of every figure and why a figure stays out of the band.
fn render_setup(summary: &Summary) -> String {
    let setup = &summary.setup;
    let mut s = String::new();
    for (_, axle) in setup.axles() {
        s += &format!("  {}\n", axle.text);
    }
    if setup.axles().next().is_none() {
        return s;
    }
    s += &format!("  rerun with: --clicks {}\n", setup.clicks);
    let band = format!(
        "{}-{}",
        fmt_num(summary.targets.damping_ratio_min, 2),
        fmt_num(summary.targets.damping_ratio_max, 2)
    );
    let mut t = Table::new(["axle", "figure", "now", "recommended", "band"], 2);
    for (id, axle) in setup.axles() {
        for f in &axle.figures {
            let name = f.id().name();
            let place = if !f.evidenced {
                "too little data".to_owned()
            } else if f.in_band {
                "in".to_owned()
            } else {
                "out".to_owned()
            };
            t.row([
                id.to_string(),
                name,
                fmt_num(f.current, 2),
                fmt_num(f.predicted, 2),
                format!("{place} ({band})"),
            ]);
        }
    }
    s += &t.render(4);
    for (_, axle) in setup.axles() {
        for why in &axle.out_of_band {
            s += &format!("    {why}\n");
        }
    }
    s
}

/// The lap times and each lap's ride and roll damping, where the session has laps.
fn render_laps(summary: &Summary) -> String {
    let Some(timing) = &summary.lap_timing else {
        return String::new();
    };
    let analysed: Vec<String> = timing.analysed.iter().map(u32::to_string).collect();
    let mut s = format!(
        "  laps from the {}{}: figures of laps {} ({})\n",
        timing.source,
        timing
            .signal
            .as_deref()
            .map_or(String::new(), |signal| format!(" `{}`", Escaped(signal))),
        analysed.join(", "),
        timing.selection
    );
    let mut t = Table::new(
        [
            "lap", "time s", "", "F ride C", "F ride R", "F roll", "R ride C", "R ride R", "R roll",
        ],
        1,
    );
    let z = |x: Option<f64>| x.map_or("-".to_owned(), |z| fmt_num(z, 2));
    for lap in &summary.laps {
        let kind = if lap.lap.out_lap {
            "out"
        } else if lap.lap.in_lap {
            "in"
        } else if timing.fastest == Some(lap.lap.number) {
            "fastest"
        } else {
            ""
        };
        let axles = lap.axles.unwrap_or_default();
        t.row([
            lap.lap.number.to_string(),
            fmt_num(lap.lap.time_s, 2),
            kind.to_owned(),
            z(axles.front.ride_compression),
            z(axles.front.ride_rebound),
            z(axles.front.roll),
            z(axles.rear.ride_compression),
            z(axles.rear.ride_rebound),
            z(axles.rear.roll),
        ]);
    }
    s += &t.render(4);
    s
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
    s += &render_setup(summary);
    let described: Vec<String> = shocklog_report::described(summary)
        .into_iter()
        .map(|row| format!("{} {}", row[0], Escaped(&row[1])))
        .collect();
    if !described.is_empty() {
        s += &format!("  {}\n", described.join("; "));
    }
    s += &format!(
        "  clicks {} (from {}); shocklog {}\n",
        shocklog_report::clicks_text(summary).join("; "),
        Escaped(&summary.info.clicks_source),
        summary.info.tool_version
    );
    let durations: Vec<String> = summary
        .conditions
        .durations_s
        .iter()
        .map(|(c, d)| format!("{c} {d:.1} s"))
        .collect();
    s += &format!("  conditions: {}\n", durations.join(", "));
    s += &render_laps(summary);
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
        let interval = fit.interval.map_or(String::new(), |[lo, hi]| {
            format!(" (90 % {}-{})", fmt_num(lo, 2), fmt_num(hi, 2))
        });
        s += &match (fit.status, fit.zeta, fit.natural_frequency_hz) {
            (FitStatus::Identified, Some(z), Some(f)) => format!(
                "  {axle} roll from motion ({}): zeta {}{interval}, f_n {} Hz, {} deg/g\n",
                fit.segments,
                fmt_num(z, 2),
                fmt_num(f, 1),
                fmt_num(fit.roll_gradient_deg_per_g.unwrap_or(f64::NAN), 2),
            ),
            (_, Some(z), _) => format!(
                "  {axle} roll from motion: not identifiable: {}; zeta {}{interval}\n",
                Escaped(fit.reason.as_deref().unwrap_or_default()),
                fmt_num(z, 2),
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
    for warning in &summary.warnings {
        s += &format!("  warning: {}\n", Escaped(warning));
    }
    s += &format!("  summary: {}\n", shown(path));
    s += &format!("  report: {}\n\n", shown(page));
    s
}
