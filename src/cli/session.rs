//! The session layer of `analyse` and `compare` (ripgrep's low-level -> high-level
//! arguments): the flags are checked once, the vehicle file, the DBC and the clicks read
//! and parsed once, and every log resolved to a [`Plan`] before any worker starts. A
//! worker gets a plan and looks nothing up; `--jobs` workers run at a time.

use super::log_input::{self, CsvArgs};
use super::{shown, Outcome};
use anyhow::Context as _;
use shocklog_analysis::{Analysis, SessionInfo, Setup};
use shocklog_ingest::dbc::Dbc;
use shocklog_ingest::mcap::{self as mcap_in, McapStats};
use shocklog_ingest::{LogFormat, OpenLog};
use shocklog_output::files::Inputs;
use shocklog_vehicle::ClicksOverride;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

/// What every log of one command shares, read and checked once.
pub(crate) struct Common {
    /// `--vehicle`, read once; `None`: per log, an attached vehicle or the built-in car.
    setup: Option<Setup>,
    /// The built-in car, parsed once, for logs without `--vehicle` or an attached one.
    built_in: Setup,
    /// `--dbc`, parsed once.
    dbc: Option<(Arc<Dbc>, PathBuf)>,
    /// How to read CSV logs.
    csv: CsvArgs,
}

impl Common {
    /// Reads `--vehicle` and `--dbc` once; an error names the file.
    pub(crate) fn resolve(
        vehicle: Option<&Path>,
        dbc: Option<&Path>,
        csv: &CsvArgs,
    ) -> anyhow::Result<Common> {
        let setup = vehicle
            .map(|path| Setup::load(path).with_context(|| "reading `--vehicle`".to_owned()))
            .transpose()?;
        let dbc = dbc
            .map(|path| -> anyhow::Result<(Arc<Dbc>, PathBuf)> {
                let dbc = Dbc::load(path)?;
                super::log_input::warn_dbc(&dbc);
                Ok((Arc::new(dbc), path.to_path_buf()))
            })
            .transpose()?;
        Ok(Common {
            setup,
            built_in: Setup::built_in()?,
            dbc,
            csv: csv.clone(),
        })
    }

    /// Checks `--clicks` against `--vehicle` once, before any log: a setpoint the dyno
    /// tables lack is one error, not one per log. (Against a vehicle attached to a log
    /// the clicks are checked when that log is planned.)
    pub(crate) fn check_clicks(&self, clicks: Option<&Clicks>) -> anyhow::Result<()> {
        if let (Some(setup), Some(clicks)) = (&self.setup, clicks) {
            clicks.spec.apply(&setup.vehicle)?;
        }
        Ok(())
    }
}

/// `--clicks` (or `--clicks-a`/`--clicks-b`), parsed once.
pub(crate) fn parse_clicks(flag: Option<&str>, name: &str) -> anyhow::Result<Option<Clicks>> {
    flag.map(|spec| {
        Ok(Clicks {
            spec: ClicksOverride::parse(spec).with_context(|| format!("`{name}`"))?,
            origin: name.to_owned(),
        })
    })
    .transpose()
}

/// Clicks fitted in a session and where they were read.
#[derive(Clone)]
pub(crate) struct Clicks {
    spec: ClicksOverride,
    origin: String,
}

/// One log with everything resolved: a worker needs nothing else.
pub(crate) struct Plan {
    pub(crate) log: PathBuf,
    /// The log, opened when planned (a stream keeps what was read of it); taken by the
    /// worker that reads it.
    input: Option<OpenLog>,
    /// The session's name: the log's file stem.
    pub(crate) name: String,
    /// The car as fitted in the session (clicks applied) and the analysis settings.
    pub(crate) setup: Setup,
    /// Where the session's clicks were read: `--clicks`, a `.clicks` file, MCAP
    /// metadata or the vehicle file, in words.
    pub(crate) clicks_source: String,
    /// The DBC of a CAN log; `None` for a CSV, and for an MCAP log none was found for
    /// (its JSON channels are signals without one).
    dbc: Option<Arc<Dbc>>,
    csv: CsvArgs,
}

/// The session name of a log: its file stem.
pub(crate) fn session_name(log: &Path) -> String {
    log.file_stem().map_or_else(
        || "session".to_owned(),
        |s| s.to_string_lossy().into_owned(),
    )
}

/// The files a run reads, so that no output replaces one: the logs, the files of the
/// flags, and what sits beside each log (`LOG-STEM.dbc`, `LOG-STEM.clicks`).
pub(crate) fn inputs(logs: &[PathBuf], flags: &[Option<&Path>]) -> Inputs {
    let mut inputs = Inputs::new();
    for log in logs {
        inputs.add(log);
        inputs.add(&log.with_extension("dbc"));
        inputs.add(&log.with_extension("clicks"));
    }
    for path in flags.iter().flatten() {
        inputs.add(path);
    }
    inputs
}

/// Resolves one log: the vehicle (`--vehicle`, else one attached to an MCAP log, else
/// the built-in car), the clicks (`clicks`, else `LOG-STEM.clicks` beside it, else an
/// MCAP log's `shocklog.clicks` metadata, else the vehicle file's) and the DBC (`--dbc`,
/// else attached, else beside it; required for a candump or ASC log, optional for an
/// MCAP log, whose JSON channels need none).
pub(crate) fn plan(log: &Path, common: &Common, clicks: Option<&Clicks>) -> anyhow::Result<Plan> {
    // Attachments and metadata of an MCAP log, read once for the vehicle, clicks and DBC.
    let input = OpenLog::open(log)?;
    let catalog = log_input::mcap_catalog(&input)?;
    let base = match &common.setup {
        Some(setup) => setup.clone(),
        None => match catalog
            .as_ref()
            .map(|c| attached_setup(log, c))
            .transpose()?
            .flatten()
        {
            Some(setup) => setup,
            None => common.built_in.clone(),
        },
    };
    let (setup, clicks_source) = match clicks_for(log, clicks, catalog.as_ref())? {
        Some(clicks) => (
            Setup {
                vehicle: clicks
                    .spec
                    .apply(&base.vehicle)
                    .with_context(|| format!("clicks from {}", clicks.origin))?,
                ..base
            },
            clicks.origin,
        ),
        None => {
            let source = format!("the vehicle file, {}", base.origin);
            (base, source)
        }
    };
    // The format was told when the log was opened (a log that cannot be read is named
    // there, before anything is said of DBCs).
    let format = input.format();
    let dbc = match (format, &common.dbc) {
        (format, flag) if !format.carries_frames() => {
            if let Some((_, path)) = flag {
                log_input::note_dbc_unused(path, log, format);
            }
            None
        }
        (_, Some((dbc, _))) => Some(Arc::clone(dbc)),
        (format, None) => match log_input::find_dbc(log, None, catalog.as_ref())? {
            Some(dbc) => Some(Arc::new(dbc)),
            // Whether its raw frames needed one is known once it is read.
            None if matches!(format, LogFormat::Mcap | LogFormat::Mdf4) => None,
            None => return Err(log_input::dbc_needed(log)),
        },
    };
    Ok(Plan {
        log: log.to_path_buf(),
        input: Some(input),
        name: session_name(log),
        setup,
        clicks_source,
        dbc,
        csv: common.csv.clone(),
    })
}

/// The vehicle file attached to an MCAP log, with its dyno CSVs from the attachments.
fn attached_setup(log: &Path, catalog: &McapStats) -> anyhow::Result<Option<Setup>> {
    let Some((name, bytes)) = mcap_in::attached(catalog, ".toml") else {
        return Ok(None);
    };
    let origin = format!("{} (attached {name})", log.display());
    let text = String::from_utf8_lossy(bytes).into_owned();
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
    let vehicle = shocklog_vehicle::parse_str(&text, &origin, &read_csv)?;
    Ok(Some(Setup::from_file(shocklog_vehicle::VehicleFile {
        vehicle,
        text,
        origin,
    })?))
}

/// Clicks for a log: the flag's, else `LOG-STEM.clicks` beside it, else MCAP metadata.
fn clicks_for(
    log: &Path,
    flag: Option<&Clicks>,
    catalog: Option<&McapStats>,
) -> anyhow::Result<Option<Clicks>> {
    if let Some(clicks) = flag {
        return Ok(Some(clicks.clone()));
    }
    let sidecar = log.with_extension("clicks");
    let (spec, origin) = match read_sidecar(&sidecar) {
        Ok(text) => (text.trim().to_owned(), shown(&sidecar).to_string()),
        // A sidecar that is there but unreadable is an error, not "no sidecar".
        Err(error) if error.kind() != std::io::ErrorKind::NotFound => {
            return Err(error).with_context(|| format!("reading `{}`", shown(&sidecar)));
        }
        Err(_) => match catalog.and_then(|c| log_input::mcap_metadata(c, "shocklog", "clicks")) {
            Some(spec) if !spec.trim().is_empty() => {
                (spec, format!("{} (metadata `shocklog.clicks`)", shown(log)))
            }
            _ => return Ok(None),
        },
    };
    let spec = ClicksOverride::parse(&spec).with_context(|| format!("clicks from {origin}"))?;
    Ok(Some(Clicks { spec, origin }))
}

/// A `.clicks` sidecar, read only up to one byte past the spec limit (which `parse`
/// then refuses): a sidecar that never ends is not read to the end.
fn read_sidecar(path: &Path) -> std::io::Result<String> {
    use std::io::Read as _;
    let limit = shocklog_vehicle::limits::MAX_CLICKS_SPEC_BYTES as u64 + 1;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(limit)
        .read_to_end(&mut bytes)?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// A log read and analysed, with the car as fitted.
pub(crate) struct Session {
    pub(crate) analysis: Analysis,
    pub(crate) plan: Plan,
    pub(crate) outcome: Outcome,
}

/// Files over this size get progress bars on a terminal.
const LONG_LOG_BYTES: u64 = 8 * 1024 * 1024;

/// Reads, decodes and analyses one planned log.
pub(crate) fn analyse(mut plan: Plan) -> anyhow::Result<Session> {
    let input = match plan.input.take() {
        Some(input) => input,
        None => OpenLog::open(&plan.log)?,
    };
    let long = input
        .size_bytes()
        .is_some_and(|size| size >= LONG_LOG_BYTES);
    let log = &plan.log;
    let started = std::time::Instant::now();
    let ingest = log_input::read(input, plan.dbc.as_deref(), &plan.csv)?;
    log_input::check_decoded(log, &ingest, plan.dbc.is_some())?;
    let read_s = started.elapsed().as_secs_f64();
    let outcome = log_input::report_losses(&ingest.stats);
    let read_what = match (&ingest.stats.csv, &ingest.stats.motec) {
        (Some(csv), _) => format!("{} CSV rows", csv.data_rows),
        (_, Some(ld)) => format!("{} MoTeC channels", ld.channels_read),
        _ => format!("{} frames", ingest.stats.frames),
    };
    let bar = super::progress::spinner(&format!("analysing {}", plan.name), long);
    let session = SessionInfo {
        name: &plan.name,
        ingest: &ingest.stats,
        log_info: &ingest.info,
        clicks_source: &plan.clicks_source,
    };
    let analysis = shocklog_analysis::analyse_table(
        ingest.table,
        &plan.setup.vehicle,
        &plan.setup.settings,
        &session,
    );
    bar.finish_and_clear();
    let analysis = analysis.with_context(|| format!("analysing `{}`", shown(log)))?;
    let analysis_s = started.elapsed().as_secs_f64() - read_s;
    diag!(
        "{}: read and decoded {read_what} in {read_s:.2} s, analysed in {analysis_s:.2} s",
        shown(log)
    );
    Ok(Session {
        analysis,
        plan,
        outcome,
    })
}

/// The default `--jobs`: the cores available.
pub(crate) fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

thread_local! {
    /// Threads a text log's ingest may take on this worker: the cores shared out among
    /// the logs read at once (`None`: every core, one log at a time).
    static INGEST_THREADS: std::cell::Cell<Option<usize>> = const { std::cell::Cell::new(None) };
}

/// The threads one log's ingest takes here (see [`run_jobs`]); `None` leaves it to the
/// reader (every core, or `RAYON_NUM_THREADS`).
pub(crate) fn ingest_threads() -> Option<usize> {
    INGEST_THREADS.with(|t| t.get())
}

/// Runs `work` on every item, at most `jobs` at a time, results in the items' order;
/// `None` for an item whose worker panicked. With several workers each log's ingest
/// gets its share of the cores ([`ingest_threads`]), so `--jobs` logs at a time do not
/// each spread over every core.
pub(crate) fn run_jobs<T: Send, R: Send>(
    items: Vec<T>,
    jobs: usize,
    work: impl Fn(T) -> R + Sync,
) -> Vec<Option<R>> {
    let count = items.len();
    let jobs = jobs.clamp(1, count.max(1));
    let queue: Vec<std::sync::Mutex<Option<T>>> = items
        .into_iter()
        .map(|item| std::sync::Mutex::new(Some(item)))
        .collect();
    let next = AtomicUsize::new(0);
    let share = (jobs > 1).then(|| (default_jobs() / jobs).max(1));
    let finished: Vec<(usize, Option<R>)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..jobs)
            .map(|_| {
                scope.spawn(|| {
                    INGEST_THREADS.with(|t| t.set(share));
                    let mut done = Vec::new();
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        let Some(slot) = queue.get(k) else { break };
                        // Each slot is taken exactly once (by the worker that drew `k`).
                        let item = slot.lock().ok().and_then(|mut s| s.take());
                        if let Some(item) = item {
                            // A panic is that item's failure, not the others'.
                            let result =
                                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                                    work(item)
                                }));
                            done.push((k, result.ok()));
                        }
                    }
                    done
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap_or_default())
            .collect()
    });
    let mut results: Vec<Option<R>> = (0..count).map(|_| None).collect();
    for (k, r) in finished {
        results[k] = r;
    }
    results
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jobs_keep_the_order_and_run_each_item_once() {
        let items: Vec<usize> = (0..37).collect();
        for jobs in [1, 2, 5, 100] {
            let out = run_jobs(items.clone(), jobs, |k| k * 10);
            assert_eq!(out, items.iter().map(|k| Some(k * 10)).collect::<Vec<_>>());
        }
        assert!(run_jobs(Vec::<u8>::new(), 4, |k| k).is_empty());
        // One log at a time keeps every core for its ingest; several share them.
        assert_eq!(run_jobs(vec![1], 4, |_| ingest_threads()), vec![Some(None)]);
        let cores = default_jobs();
        let shared = run_jobs(vec![1, 2], 2, |_| ingest_threads());
        assert_eq!(shared, vec![Some(Some((cores / 2).max(1))); 2]);
    }

    #[test]
    fn a_bad_vehicle_file_fails_once_before_any_log() {
        let error = Common::resolve(
            Some(Path::new("/nonexistent/car.toml")),
            None,
            &CsvArgs::default(),
        )
        .err()
        .unwrap();
        assert!(format!("{error:#}").contains("/nonexistent/car.toml"));
    }
}
