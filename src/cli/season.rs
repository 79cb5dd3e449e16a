//! `shocklog season LOG_OR_DIR...`: every log found analysed (on all cores, one progress
//! bar across them), one row per session x axle x mode x direction x condition (and
//! lap) into `DIR/season.parquet`, and `DIR/season.html`. A log analysed before with the
//! same content, vehicle, DBC and tool version is not analysed again: its rows are kept
//! in `DIR/.cache/` under that key. See docs/season.md.

use super::log_input;
use super::session::{self, Common};
use super::{shown, Outcome};
use anyhow::Context as _;
use polars::prelude::*;
use serde::{Deserialize, Serialize};
use shocklog_analysis::conditions::ConditionKey;
use shocklog_analysis::Summary;
use shocklog_output::files::AtomicFile;
use shocklog_report::season::{SeasonAxle, SeasonFigure, SeasonPage, SeasonSession};
use shocklog_vehicle::{AxleId, PerAxle};
use std::io::{Read as _, Write};
use std::path::{Path, PathBuf};

/// The version the cache keys and the rows carry.
const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The rows' layout; a change makes every cached session stale.
const ROWS_LAYOUT: &str = "season-rows/1";

/// Directory walks descend at most this deep (a link loop or a runaway tree stops).
const MAX_DEPTH: usize = 32;

/// Files a directory walk never takes for logs, by extension: the inputs beside the
/// logs and what shocklog writes.
const NOT_LOGS: [&str; 16] = [
    "dbc", "toml", "clicks", "json", "html", "htm", "png", "jpg", "svg", "parquet", "md", "txt",
    "pdf", "ldx", "zip", "gz",
];

#[derive(clap::Args, Debug)]
pub struct SeasonArgs {
    /// Logs, or folders searched recursively for logs (told by content, as `analyse`
    /// does; `.dbc`, `.toml`, `.clicks`, `.json`, `.html`, `.png`, `.parquet` and other
    /// non-log files beside them are passed over).
    #[arg(required = true, value_name = "LOG_OR_DIR")]
    pub paths: Vec<PathBuf>,
    /// Vehicle description (TOML) for every log; default: as `analyse` (attached to an
    /// MCAP log, else the built-in car).
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
    /// DBC for every CAN log; default: as `analyse` (attached, else `LOG-STEM.dbc`).
    #[arg(long, value_name = "FILE")]
    pub dbc: Option<PathBuf>,
    #[command(flatten)]
    pub csv: log_input::CsvArgs,
    /// Output folder: `season.parquet`, `season.html` and its plots, `.cache/`.
    #[arg(long, value_name = "DIR", default_value = "reports/season")]
    pub out: PathBuf,
    /// Logs analysed at a time; default: the available cores.
    #[arg(
        long,
        short = 'j',
        value_name = "N",
        value_parser = clap::value_parser!(u16).range(1..),
        allow_hyphen_values = true
    )]
    pub jobs: Option<u16>,
}

/// One row of the season dataset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub session: String,
    pub log: String,
    /// Start of the session, microseconds since 1970-01-01 UTC.
    pub start_time_us: Option<i64>,
    pub venue: Option<String>,
    pub driver: Option<String>,
    pub vehicle: String,
    pub axle: String,
    /// `ride` or `roll`.
    pub mode: String,
    /// `compression`, `rebound` or `both`.
    pub direction: String,
    pub condition: String,
    pub lap: Option<u32>,
    pub zeta: Option<f64>,
    pub low: Option<f64>,
    pub high: Option<f64>,
    pub duration_s: f64,
    pub corner_compression: u32,
    pub corner_rebound: u32,
    pub heave_compression: Option<u32>,
    pub heave_rebound: Option<u32>,
    /// The axle's corner dampers, mean of left and right, percent.
    pub low_speed_bump_pct: Option<f64>,
    pub high_speed_bump_pct: Option<f64>,
    pub low_speed_rebound_pct: Option<f64>,
    pub high_speed_rebound_pct: Option<f64>,
    pub target_min: f64,
    pub target_max: f64,
    pub tool_version: String,
}

/// What one log gave: rows, or why not.
enum Outcome1 {
    Unchanged(Vec<Row>),
    Analysed(Vec<Row>, Outcome),
}

pub fn run(args: &SeasonArgs, out: &mut dyn Write) -> anyhow::Result<Outcome> {
    let logs = find_logs(&args.paths, &args.out)?;
    if logs.is_empty() {
        anyhow::bail!(
            "no logs found in {}",
            args.paths
                .iter()
                .map(|p| format!("`{}`", shown(p)))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let common = Common::resolve(args.vehicle.as_deref(), args.dbc.as_deref(), &args.csv)?;
    std::fs::create_dir_all(args.out.join(".cache"))
        .with_context(|| format!("creating `{}`", shown(&args.out.join(".cache"))))?;
    let inputs = session::inputs(&logs, &[args.vehicle.as_deref(), args.dbc.as_deref()]);
    let flags_key = flags_key(args)?;
    let jobs = args.jobs.map_or_else(session::default_jobs, usize::from);
    let bar = super::progress::stages(logs.len() as u64, "season", true);
    let results = session::run_jobs(logs.clone(), jobs, |log| {
        let result = season_log(&log, &common, &flags_key, &args.out);
        bar.inc(1);
        result
    });
    bar.finish_and_clear();
    let (mut rows, mut unchanged, mut analysed) = (Vec::new(), 0usize, 0usize);
    let mut failed: Vec<(String, String)> = Vec::new();
    let mut outcome = Outcome::Ok;
    for (log, result) in logs.iter().zip(results) {
        match result.unwrap_or_else(|| Err(anyhow::anyhow!("the analysis thread panicked"))) {
            Ok(Outcome1::Unchanged(r)) => {
                unchanged += 1;
                rows.extend(r);
            }
            Ok(Outcome1::Analysed(r, o)) => {
                analysed += 1;
                if o == Outcome::PartialInput {
                    outcome = Outcome::PartialInput;
                }
                rows.extend(r);
            }
            Err(error) => {
                diag!("error: {}: {error:#}", shown(log));
                failed.push((shown(log).to_string(), format!("{error:#}")));
            }
        }
    }
    let sessions = unchanged + analysed;
    diag!(
        "{} unchanged, {analysed} analysed{}",
        plural(unchanged, "session"),
        if failed.is_empty() {
            String::new()
        } else {
            format!(", {} could not be analysed", plural(failed.len(), "log"))
        }
    );
    let parquet = args.out.join("season.parquet");
    inputs.check_file(&parquet)?;
    write_parquet(&parquet, &rows)?;
    let page_sessions = page_sessions(&rows);
    let band = rows
        .first()
        .map_or([0.0, 0.0], |r| [r.target_min, r.target_max]);
    let html = args.out.join("season.html");
    inputs.check_file(&html)?;
    let page = shocklog_report::season::write_season(
        &args.out,
        &SeasonPage {
            sessions: &page_sessions,
            band,
            failed: &failed,
            version: VERSION,
        },
    )?;
    writeln!(
        out,
        "season: {} ({} rows): {}, {}",
        plural(sessions, "session"),
        rows.len(),
        shown(&parquet),
        shown(&page)
    )?;
    if !failed.is_empty() {
        return Ok(Outcome::PartialInput);
    }
    Ok(outcome)
}

fn plural(n: usize, what: &str) -> String {
    if n == 1 {
        format!("1 {what}")
    } else {
        format!("{n} {what}s")
    }
}

/// The logs named, and those found in the folders named (recursively, sorted, the
/// output folder and hidden folders left out), each once.
fn find_logs(paths: &[PathBuf], out: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let out = std::fs::canonicalize(out).ok();
    let mut logs = Vec::new();
    for path in paths {
        let metadata =
            std::fs::metadata(path).with_context(|| format!("reading `{}`", shown(path)))?;
        if metadata.is_dir() {
            walk(path, out.as_deref(), 0, &mut logs)?;
        } else {
            logs.push(path.clone());
        }
    }
    let mut seen = std::collections::BTreeSet::new();
    logs.retain(|p| seen.insert(std::fs::canonicalize(p).unwrap_or_else(|_| p.clone())));
    Ok(logs)
}

fn walk(
    dir: &Path,
    out: Option<&Path>,
    depth: usize,
    logs: &mut Vec<PathBuf>,
) -> anyhow::Result<()> {
    if depth > MAX_DEPTH
        || out.is_some_and(|o| std::fs::canonicalize(dir).ok().as_deref() == Some(o))
    {
        return Ok(());
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading `{}`", shown(dir)))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for path in entries {
        let hidden = path
            .file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with('.'));
        // Links to folders are not followed (a loop); links to files are logs like any.
        let Ok(link) = std::fs::symlink_metadata(&path) else {
            continue;
        };
        if hidden {
            continue;
        }
        if link.is_dir() {
            walk(&path, out, depth + 1, logs)?;
        } else if std::fs::metadata(&path).is_ok_and(|m| m.is_file()) && looks_like_log(&path) {
            logs.push(path);
        }
    }
    Ok(())
}

/// Not a known non-log extension, and its first bytes are a log format's.
fn looks_like_log(path: &Path) -> bool {
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if NOT_LOGS.contains(&extension.as_str()) {
        return false;
    }
    let mut head = Vec::new();
    let read = std::fs::File::open(path).and_then(|f| f.take(64 * 1024).read_to_end(&mut head));
    read.is_ok() && shocklog_ingest::LogFormat::detect(&head).is_ok()
}

/// The flags' part of every cache key: the `--vehicle` and `--dbc` files' bytes and the
/// CSV options.
fn flags_key(args: &SeasonArgs) -> anyhow::Result<String> {
    let mut hasher = xxhash_rust::xxh3::Xxh3::new();
    for path in [args.vehicle.as_deref(), args.dbc.as_deref()]
        .into_iter()
        .flatten()
    {
        hash_file(&mut hasher, path)?;
    }
    hasher.update(format!("{:?}", args.csv).as_bytes());
    Ok(format!("{:032x}", hasher.digest128()))
}

fn hash_file(hasher: &mut xxhash_rust::xxh3::Xxh3, path: &Path) -> anyhow::Result<()> {
    let mut file =
        std::fs::File::open(path).with_context(|| format!("reading `{}`", shown(path)))?;
    let mut buffer = vec![0u8; 1 << 20];
    loop {
        let n = file
            .read(&mut buffer)
            .with_context(|| format!("reading `{}`", shown(path)))?;
        if n == 0 {
            break;
        }
        hasher.update(&buffer[..n]);
    }
    Ok(())
}

/// The cache key of one log: its bytes, what sits beside it (`LOG-STEM.dbc`,
/// `LOG-STEM.clicks`), the car and settings as resolved for it, the flags, the tool
/// version and the rows' layout.
fn log_key(log: &Path, plan: &session::Plan, flags_key: &str) -> anyhow::Result<String> {
    let mut hasher = xxhash_rust::xxh3::Xxh3::new();
    hash_file(&mut hasher, log)?;
    for beside in [log.with_extension("dbc"), log.with_extension("clicks")] {
        if beside.is_file() {
            hash_file(&mut hasher, &beside)?;
        }
    }
    hasher.update(format!("{:?}{:?}", plan.setup.vehicle, plan.setup.settings).as_bytes());
    hasher.update(flags_key.as_bytes());
    hasher.update(VERSION.as_bytes());
    hasher.update(ROWS_LAYOUT.as_bytes());
    Ok(format!("{:032x}", hasher.digest128()))
}

/// One log: its cached rows when its key is cached, else analysed (and cached).
fn season_log(
    log: &Path,
    common: &Common,
    flags_key: &str,
    out: &Path,
) -> anyhow::Result<Outcome1> {
    let plan = session::plan(log, common, None)?;
    let key = log_key(log, &plan, flags_key)?;
    let cached = out.join(".cache").join(format!("{key}.json"));
    if let Some(rows) = std::fs::read(&cached)
        .ok()
        .and_then(|bytes| serde_json::from_slice::<Vec<Row>>(&bytes).ok())
    {
        return Ok(Outcome1::Unchanged(rows));
    }
    let session = session::analyse(plan)?;
    let rows = rows_of(&session.analysis.summary, log);
    AtomicFile::write_with(&cached, |w| {
        serde_json::to_writer(w, &rows).map_err(std::io::Error::other)
    })?;
    Ok(Outcome1::Analysed(rows, session.outcome))
}

/// The session's start, µs since 1970 UTC, from the summary's ISO 8601 start time
/// (`2026-06-14T10:32:05+02:00`, `...Z`, or local without an offset, taken as UTC).
fn start_time_us(summary: &Summary) -> Option<i64> {
    iso_to_epoch_us(summary.info.log.start_time.as_deref()?)
}

/// µs since 1970 UTC of `YYYY-MM-DD[THH:MM[:SS[.fff]]][Z|±HH:MM]`.
fn iso_to_epoch_us(text: &str) -> Option<i64> {
    use shocklog_ingest::civil::{days_from_civil, parse_date, parse_time_of_day};
    let (date, rest) = text.split_at(text.find('T').unwrap_or(text.len()));
    let (y, m, d) = parse_date(date)?;
    let rest = rest.strip_prefix('T').unwrap_or(rest);
    let (clock, offset_s) = if let Some(clock) = rest.strip_suffix('Z') {
        (clock, 0)
    } else if let Some(at) = rest.rfind(['+', '-']).filter(|&at| at > 0) {
        let (clock, offset) = rest.split_at(at);
        let sign = if offset.starts_with('-') { -1 } else { 1 };
        let (h, mi) = offset[1..].split_once(':')?;
        (
            clock,
            sign * (h.parse::<i64>().ok()? * 3600 + mi.parse::<i64>().ok()? * 60),
        )
    } else {
        (rest, 0)
    };
    let (fraction_us, clock) = match clock.split_once('.') {
        Some((whole, fraction)) => {
            let digits: String = fraction.chars().take(6).collect();
            let scale = 10i64.pow(6 - digits.len() as u32);
            (digits.parse::<i64>().ok()? * scale, whole)
        }
        None => (0, clock),
    };
    let (h, mi, sec) = if clock.is_empty() {
        (0, 0, 0)
    } else {
        parse_time_of_day(clock)?
    };
    let seconds = days_from_civil(y, m, d) * 86_400
        + i64::from(h) * 3600
        + i64::from(mi) * 60
        + i64::from(sec)
        - offset_s;
    Some(seconds * 1_000_000 + fraction_us)
}

/// The rows of one session's summary.
pub fn rows_of(summary: &Summary, log: &Path) -> Vec<Row> {
    let start_time_us = start_time_us(summary);
    let base = |axle: AxleId| {
        let clicks = &summary.clicks[axle];
        Row {
            session: summary.session.clone(),
            log: shown(log).to_string(),
            start_time_us,
            venue: summary.info.log.venue.clone(),
            driver: summary.info.log.driver.clone(),
            vehicle: summary.vehicle.clone(),
            axle: axle.to_string(),
            mode: String::new(),
            direction: String::new(),
            condition: String::new(),
            lap: None,
            zeta: None,
            low: None,
            high: None,
            duration_s: 0.0,
            corner_compression: clicks.corner.compression,
            corner_rebound: clicks.corner.rebound,
            heave_compression: clicks.heave.map(|h| h.compression),
            heave_rebound: clicks.heave.map(|h| h.rebound),
            low_speed_bump_pct: None,
            high_speed_bump_pct: None,
            low_speed_rebound_pct: None,
            high_speed_rebound_pct: None,
            target_min: summary.targets.damping_ratio_min,
            target_max: summary.targets.damping_ratio_max,
            tool_version: VERSION.to_owned(),
        }
    };
    let mut rows = Vec::new();
    for e in &summary.effective {
        for axle in AxleId::BOTH {
            let shares = corner_shares(summary, axle, e.condition);
            let m = &e.axles[axle];
            for (mode, by, intervals) in [
                ("ride", &m.heave, &m.intervals.heave),
                ("roll", &m.roll, &m.intervals.roll),
            ] {
                for (direction, value, interval) in [
                    ("compression", by.compression, intervals.compression),
                    ("rebound", by.rebound, intervals.rebound),
                    ("both", by.both, intervals.both),
                ] {
                    let mut row = base(axle);
                    row.mode = mode.into();
                    row.direction = direction.into();
                    row.condition = e.condition.to_string();
                    row.zeta = value.map(|v| v.zeta);
                    row.low = interval.map(|i| i[0]);
                    row.high = interval.map(|i| i[1]);
                    row.duration_s = e.duration_s;
                    set_shares(&mut row, shares);
                    rows.push(row);
                }
            }
        }
    }
    for lap in &summary.laps {
        let Some(axles) = lap.axles else { continue };
        for axle in AxleId::BOTH {
            let names = corner_names(axle);
            let own: Vec<[f64; 4]> = lap
                .shares
                .iter()
                .filter(|s| names.contains(&s.damper.as_str()))
                .map(|s| {
                    [
                        s.low_speed_bump,
                        s.high_speed_bump,
                        s.low_speed_rebound,
                        s.high_speed_rebound,
                    ]
                })
                .collect();
            let figures = axles[axle];
            for (mode, direction, zeta) in [
                ("ride", "compression", figures.ride_compression),
                ("ride", "rebound", figures.ride_rebound),
                ("roll", "both", figures.roll),
            ] {
                let mut row = base(axle);
                row.mode = mode.into();
                row.direction = direction.into();
                row.condition = "all".into();
                row.lap = Some(lap.lap.number);
                row.zeta = zeta;
                row.duration_s = lap.lap.time_s;
                set_shares(&mut row, mean(&own));
                rows.push(row);
            }
        }
    }
    rows
}

fn corner_names(axle: AxleId) -> [&'static str; 2] {
    match axle {
        AxleId::Front => ["FL", "FR"],
        AxleId::Rear => ["RL", "RR"],
    }
}

/// The four-way shares of the axle's corner dampers in `condition`, left and right
/// averaged: low bump, high bump, low rebound, high rebound.
fn corner_shares(summary: &Summary, axle: AxleId, condition: ConditionKey) -> Option<[f64; 4]> {
    let names = corner_names(axle);
    let each: Vec<[f64; 4]> = summary
        .histograms
        .iter()
        .filter(|h| h.condition == condition && names.contains(&h.damper.as_str()))
        .map(|h| {
            let s = &h.histogram.shares;
            [
                s.low_speed_bump.percent,
                s.high_speed_bump.percent,
                s.low_speed_rebound.percent,
                s.high_speed_rebound.percent,
            ]
        })
        .collect();
    mean(&each)
}

fn mean(each: &[[f64; 4]]) -> Option<[f64; 4]> {
    if each.is_empty() {
        return None;
    }
    let n = each.len() as f64;
    Some(std::array::from_fn(|k| {
        each.iter().map(|s| s[k]).sum::<f64>() / n
    }))
}

fn set_shares(row: &mut Row, shares: Option<[f64; 4]>) {
    row.low_speed_bump_pct = shares.map(|s| s[0]);
    row.high_speed_bump_pct = shares.map(|s| s[1]);
    row.low_speed_rebound_pct = shares.map(|s| s[2]);
    row.high_speed_rebound_pct = shares.map(|s| s[3]);
}

/// The rows as a polars table.
pub fn frame(rows: &[Row]) -> PolarsResult<DataFrame> {
    fn text(name: &str, rows: &[Row], get: impl Fn(&Row) -> &str) -> Column {
        Column::new(name.into(), rows.iter().map(get).collect::<Vec<_>>())
    }
    fn optional_text(name: &str, rows: &[Row], get: impl Fn(&Row) -> Option<&str>) -> Column {
        Column::new(name.into(), rows.iter().map(get).collect::<Vec<_>>())
    }
    fn float(name: &str, rows: &[Row], get: impl Fn(&Row) -> Option<f64>) -> Column {
        Column::new(name.into(), rows.iter().map(get).collect::<Vec<_>>())
    }
    fn whole(name: &str, rows: &[Row], get: impl Fn(&Row) -> Option<u32>) -> Column {
        Column::new(name.into(), rows.iter().map(get).collect::<Vec<_>>())
    }
    let start: Int64Chunked = rows.iter().map(|r| r.start_time_us).collect();
    let start = start
        .with_name("start_time".into())
        .into_datetime(TimeUnit::Microseconds, Some(TimeZone::UTC))
        .into_column();
    let columns = vec![
        text("session", rows, |r| &r.session),
        text("log", rows, |r| &r.log),
        start,
        optional_text("venue", rows, |r| r.venue.as_deref()),
        optional_text("driver", rows, |r| r.driver.as_deref()),
        text("vehicle", rows, |r| &r.vehicle),
        text("axle", rows, |r| &r.axle),
        text("mode", rows, |r| &r.mode),
        text("direction", rows, |r| &r.direction),
        text("condition", rows, |r| &r.condition),
        whole("lap", rows, |r| r.lap),
        float("zeta", rows, |r| r.zeta),
        float("low", rows, |r| r.low),
        float("high", rows, |r| r.high),
        float("duration_s", rows, |r| Some(r.duration_s)),
        whole("corner_compression", rows, |r| Some(r.corner_compression)),
        whole("corner_rebound", rows, |r| Some(r.corner_rebound)),
        whole("heave_compression", rows, |r| r.heave_compression),
        whole("heave_rebound", rows, |r| r.heave_rebound),
        float("low_speed_bump_pct", rows, |r| r.low_speed_bump_pct),
        float("high_speed_bump_pct", rows, |r| r.high_speed_bump_pct),
        float("low_speed_rebound_pct", rows, |r| r.low_speed_rebound_pct),
        float("high_speed_rebound_pct", rows, |r| r.high_speed_rebound_pct),
        float("target_min", rows, |r| Some(r.target_min)),
        float("target_max", rows, |r| Some(r.target_max)),
        text("tool_version", rows, |r| &r.tool_version),
    ];
    DataFrame::new(rows.len(), columns)
}

fn write_parquet(path: &Path, rows: &[Row]) -> anyhow::Result<()> {
    let mut frame = frame(rows).map_err(|e| anyhow::anyhow!("building the season table: {e}"))?;
    let file = AtomicFile::create(path)?;
    ParquetWriter::new(file.handle()?)
        .finish(&mut frame)
        .map_err(|e| anyhow::anyhow!("writing `{}`: {e}", shown(path)))?;
    file.commit()?;
    Ok(())
}

/// The page's sessions from the rows (`all`, no lap), in date order (undated last, in
/// the order found).
fn page_sessions(rows: &[Row]) -> Vec<SeasonSession> {
    let mut sessions: Vec<SeasonSession> = Vec::new();
    let mut keys: Vec<&str> = Vec::new();
    for row in rows
        .iter()
        .filter(|r| r.condition == "all" && r.lap.is_none())
    {
        let at = match keys.iter().position(|k| *k == row.log) {
            Some(at) => at,
            None => {
                keys.push(&row.log);
                sessions.push(SeasonSession {
                    session: row.session.clone(),
                    start_time: row
                        .start_time_us
                        .and_then(|us| shocklog_ingest::civil::utc_iso8601(us as f64 * 1e-6)),
                    day: row.start_time_us.map(|us| us as f64 / 86_400e6),
                    venue: row.venue.clone(),
                    axles: PerAxle::default(),
                });
                sessions.len() - 1
            }
        };
        let id = if row.axle == "front" {
            AxleId::Front
        } else {
            AxleId::Rear
        };
        let axle: &mut SeasonAxle = &mut sessions[at].axles[id];
        axle.clicks = clicks_text(row);
        if let (Some(hb), Some(hr)) = (row.high_speed_bump_pct, row.high_speed_rebound_pct) {
            axle.high_speed_percent = Some([hb, hr]);
        }
        let figure = row.zeta.map(|zeta| SeasonFigure {
            zeta,
            interval: row.low.zip(row.high).map(|(l, h)| [l, h]),
        });
        match (row.mode.as_str(), row.direction.as_str()) {
            ("ride", "compression") => axle.ride_compression = figure,
            ("ride", "rebound") => axle.ride_rebound = figure,
            ("roll", "both") => axle.roll = figure,
            _ => {}
        }
    }
    sessions.sort_by(|a, b| match (a.day, b.day) {
        (Some(x), Some(y)) => x.total_cmp(&y),
        (Some(_), None) => std::cmp::Ordering::Less,
        (None, Some(_)) => std::cmp::Ordering::Greater,
        (None, None) => std::cmp::Ordering::Equal,
    });
    sessions
}

fn clicks_text(row: &Row) -> String {
    let heave = match (row.heave_compression, row.heave_rebound) {
        (Some(c), Some(r)) => format!(" H{c}/{r}"),
        _ => String::new(),
    };
    format!("C{}/R{}{heave}", row.corner_compression, row.corner_rebound)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_times_read_as_utc_microseconds() {
        // 2025-12-11T05:48:20Z is 1765432100 s.
        let utc = 1_765_432_100_000_000;
        assert_eq!(iso_to_epoch_us("2025-12-11T05:48:20Z"), Some(utc));
        assert_eq!(iso_to_epoch_us("2025-12-11T07:48:20+02:00"), Some(utc));
        assert_eq!(iso_to_epoch_us("2025-12-11T00:18:20-05:30"), Some(utc));
        assert_eq!(
            iso_to_epoch_us("2025-12-11T05:48:20.25"),
            Some(utc + 250_000)
        );
        assert_eq!(iso_to_epoch_us("2025-12-11"), Some(utc - 20_900_000_000));
        assert_eq!(iso_to_epoch_us("not a date"), None);
        assert_eq!(iso_to_epoch_us("2025-12-11T25:00:00"), None);
    }
}
