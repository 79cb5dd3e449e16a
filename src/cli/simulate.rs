//! `shocklog simulate`: a synthetic session of the car, written as `PREFIX.log` (candump
//! `-l`), `PREFIX.dbc`, `PREFIX.mcap` (the same frames, the DBC and the vehicle file
//! attached, the scenario, seed and clicks in a `shocklog` metadata record) and
//! `PREFIX.truth.json`, each written whole (docs/outputs.md).

use super::{Outcome, ScenarioArg, SimulateArgs};
use anyhow::Context as _;
use shocklog_output::files::{AtomicFile, Inputs};
use shocklog_sim::{self as sim, ClicksOverride, RoadSettings, ScenarioKind, Session, SimSettings};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The tracks, as typed on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RoadArg {
    /// Smooth class-A tarmac, no kerbs: the road of the sample logs before issue 14.
    Smooth,
    /// A Formula Student track as raced: worn, patched tarmac with kerbs and bumps.
    Track,
    /// A rough car park: rougher tarmac, more kerbs.
    Rough,
}

impl RoadArg {
    /// The name on the command line.
    fn name(self) -> &'static str {
        match self {
            RoadArg::Smooth => "smooth",
            RoadArg::Track => "track",
            RoadArg::Rough => "rough",
        }
    }

    fn settings(self) -> RoadSettings {
        match self {
            RoadArg::Smooth => RoadSettings::SMOOTH_TRACK,
            RoadArg::Track => RoadSettings::TRACK,
            RoadArg::Rough => RoadSettings::ROUGH_TRACK,
        }
    }
}

/// Raw arguments to checked settings.
pub fn settings(args: &SimulateArgs) -> anyhow::Result<SimSettings> {
    let scenario = match args.scenario {
        ScenarioArg::Slalom => ScenarioKind::Slalom,
        ScenarioArg::Corner => ScenarioKind::Corner,
        ScenarioArg::Autocross => ScenarioKind::Autocross,
        ScenarioArg::Endurance => ScenarioKind::Endurance,
    };
    let mut settings = SimSettings::new(scenario);
    if let Some(duration) = args.duration {
        settings.duration_s = duration;
    }
    settings.seed = args.seed;
    settings.pot_rate_hz = args.pot_rate;
    settings.imu_rate_hz = args.imu_rate;
    settings.pot_noise_mm_rms = args.pot_noise;
    settings.drop_rate = args.drop_rate;
    settings.road = args.road.settings();
    if let Some(spec) = &args.clicks {
        settings.clicks = ClicksOverride::parse(spec)?;
    }
    settings.validate()?;
    Ok(settings)
}

pub fn run(args: &SimulateArgs, out: &mut dyn Write) -> anyhow::Result<Outcome> {
    let settings = settings(args)?;
    let vehicle = super::load_vehicle(args.vehicle.as_deref())?;
    let session = sim::simulate(&vehicle, &settings)?;
    let files = vehicle_files(args.vehicle.as_deref())?;
    let mut metadata = std::collections::BTreeMap::from([
        (
            "scenario".to_owned(),
            format!("{:?}", settings.scenario).to_lowercase(),
        ),
        ("seed".to_owned(), settings.seed.to_string()),
        ("duration_s".to_owned(), settings.duration_s.to_string()),
        ("road".to_owned(), args.road.name().to_owned()),
    ]);
    if let Some(spec) = &args.clicks {
        // The setup sheet of the run: `analyse` reads it from here for the MCAP.
        metadata.insert("clicks".to_owned(), spec.clone());
    }
    let inputs = vehicle_inputs(args.vehicle.as_deref(), &files);
    let mut written = write_session_files(&session, &args.out, &files, metadata, &inputs)?;
    if let Some(spec) = &args.clicks {
        // The setup sheet of the run: `analyse` reads it beside the log.
        let path = with_suffix(&args.out, ".clicks");
        write_file(&path, &inputs, |w| writeln!(w, "{spec}"))?;
        written.push((path, spec.len() as u64 + 1));
    }
    for (path, bytes) in written {
        writeln!(out, "{}\t{bytes} bytes", super::shown(&path))?;
    }
    Ok(Outcome::Ok)
}

/// `PREFIX` + `suffix` (`logs/slalom` + `.log`), keeping dots already in the prefix.
fn with_suffix(prefix: &Path, suffix: &str) -> PathBuf {
    let mut name = prefix.as_os_str().to_owned();
    name.push(suffix);
    PathBuf::from(name)
}

/// The vehicle file and the dyno CSVs it names, to attach to the MCAP: (name, bytes).
fn vehicle_files(path: Option<&Path>) -> anyhow::Result<Vec<(String, Vec<u8>)>> {
    let Some(path) = path else {
        return Ok(vec![
            (
                "fs2019.toml".into(),
                shocklog_vehicle::DEFAULT_VEHICLE_TOML.as_bytes().to_vec(),
            ),
            (
                "fs2019-dyno.csv".into(),
                shocklog_vehicle::DEFAULT_DYNO_CSV.as_bytes().to_vec(),
            ),
        ]);
    };
    let text = String::from_utf8(super::read_again(path)?)
        .with_context(|| format!("`{}` is not UTF-8 text", super::shown(path)))?;
    let name = |p: &Path| {
        p.file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
    };
    let mut files = vec![(name(path), text.as_bytes().to_vec())];
    // The vehicle loaded, so its TOML parses; collect every `csv = "..."` it names.
    let mut named = Vec::new();
    if let Ok(value) = text.parse::<toml::Table>() {
        collect_csv_names(&toml::Value::Table(value), &mut named);
    }
    let dir = path.parent().unwrap_or(Path::new(""));
    for csv in named {
        let bytes = super::read_again(&dir.join(&csv))
            .with_context(|| format!("`{csv}` named by `{}`", super::shown(path)))?;
        files.push((csv, bytes));
    }
    Ok(files)
}

/// The vehicle file and the dyno CSVs it names, as inputs no output may overwrite.
fn vehicle_inputs(path: Option<&Path>, files: &[(String, Vec<u8>)]) -> Inputs {
    let mut inputs = Inputs::new();
    if let Some(path) = path {
        inputs.add(path);
        let dir = path.parent().unwrap_or(Path::new(""));
        for (csv, _) in files.iter().skip(1) {
            inputs.add(&dir.join(csv));
        }
    }
    inputs
}

fn collect_csv_names(value: &toml::Value, out: &mut Vec<String>) {
    match value {
        toml::Value::Table(table) => {
            for (key, sub) in table {
                match sub {
                    toml::Value::String(name) if key == "csv" && !out.contains(name) => {
                        out.push(name.clone())
                    }
                    _ => collect_csv_names(sub, out),
                }
            }
        }
        toml::Value::Array(items) => items.iter().for_each(|v| collect_csv_names(v, out)),
        _ => {}
    }
}

/// Writes every file of a session; returns the paths and their sizes. Each file is
/// written whole under a temporary name and renamed into place (a symlink there is
/// replaced, never written through); none may be one of `inputs`.
///
/// The frames are `session.frames` (time order) and the DBC `session.dbc`; the MCAP has
/// the same frames with the DBC and `vehicle_files` attached.
pub fn write_session_files(
    session: &Session,
    prefix: &Path,
    vehicle_files: &[(String, Vec<u8>)],
    metadata: std::collections::BTreeMap<String, String>,
    inputs: &Inputs,
) -> anyhow::Result<Vec<(PathBuf, u64)>> {
    if let Some(dir) = prefix.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("creating the output directory `{}`", dir.display()))?;
    }
    let mut written = Vec::new();
    let log = with_suffix(prefix, ".log");
    write_file(&log, inputs, |w| sim::write_candump(&session.frames, w))?;
    written.push(log);
    let dbc = with_suffix(prefix, ".dbc");
    write_file(&dbc, inputs, |w| w.write_all(session.dbc.as_bytes()))?;
    written.push(dbc);
    let mcap = with_suffix(prefix, ".mcap");
    inputs.check_file(&mcap)?;
    write_mcap(session, &mcap, vehicle_files, metadata)
        .with_context(|| format!("writing `{}`", mcap.display()))?;
    written.push(mcap);
    let truth = with_suffix(prefix, ".truth.json");
    write_file(&truth, inputs, |w| {
        serde_json::to_writer_pretty(&mut *w, &session.truth).map_err(std::io::Error::other)?;
        w.write_all(b"\n")
    })?;
    written.push(truth);
    written
        .into_iter()
        .map(|path| {
            let bytes = std::fs::metadata(&path)
                .with_context(|| format!("reading back `{}`", path.display()))?
                .len();
            Ok((path, bytes))
        })
        .collect()
}

fn write_mcap(
    session: &Session,
    path: &Path,
    vehicle_files: &[(String, Vec<u8>)],
    metadata: std::collections::BTreeMap<String, String>,
) -> anyhow::Result<()> {
    use shocklog_ingest::frame::Frame;
    use shocklog_ingest::mcap::writer::{LogWriter, WriterSettings};
    let dbc = shocklog_ingest::dbc::Dbc::from_bytes(session.dbc.as_bytes(), "simulated DBC")?;
    let output = AtomicFile::create(path)?;
    let dbc_name = path.with_extension("dbc").file_name().map_or_else(
        || "session.dbc".to_owned(),
        |n| n.to_string_lossy().into_owned(),
    );
    let mut writer = LogWriter::new(
        std::io::BufWriter::with_capacity(1 << 20, output.handle()?),
        &WriterSettings::default(),
        Some((&dbc, &dbc_name, session.dbc.as_bytes())),
    )?;
    for (name, bytes) in vehicle_files {
        let media = if name.ends_with(".toml") {
            "application/toml"
        } else {
            "text/csv"
        };
        writer.attach(name, media, bytes)?;
    }
    writer.metadata("shocklog", metadata)?;
    for sim_frame in &session.frames {
        let timestamp_ns =
            i64::try_from(sim_frame.timestamp_ns).context("simulated time past 2262")?;
        let mut frame = Frame::new(timestamp_ns, u32::from(sim_frame.id), false);
        frame.len = sim_frame.len;
        frame.data[..8].copy_from_slice(&sim_frame.data);
        writer.frame(&frame)?;
    }
    writer.finish()?.flush()?;
    output.commit()?;
    Ok(())
}

/// One whole file at `path`, refused if it is one of `inputs`.
fn write_file(
    path: &Path,
    inputs: &Inputs,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> anyhow::Result<()> {
    inputs.check_file(path)?;
    Ok(AtomicFile::write_with(path, write)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser as _;

    fn args(extra: &[&str]) -> SimulateArgs {
        let mut argv = vec!["shocklog", "simulate", "--out", "x"];
        argv.extend_from_slice(extra);
        match super::super::Cli::try_parse_from(argv).unwrap().command {
            super::super::Command::Simulate(args) => args,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_values_are_refused_with_their_value_and_the_choices() {
        // Not a positive number: clap refuses it (exit 2); past the bound: settings do.
        let message = settings(&args(&["--scenario", "slalom", "--duration", "99999"]))
            .unwrap_err()
            .to_string();
        assert!(message.contains("--duration 99999"), "{message}");
        let message = settings(&args(&["--scenario", "slalom", "--clicks", "corner=9"]))
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("corner=9") && message.contains("5/6"),
            "{message}"
        );
        let message = settings(&args(&["--scenario", "slalom", "--clicks", "rear=3/4"]))
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("unknown damper `rear`")
                && message.contains("`rear.corner`, `rear.heave`"),
            "{message}"
        );
        let message = settings(&args(&["--scenario", "slalom", "--pot-rate", "90000"]))
            .unwrap_err()
            .to_string();
        assert!(message.contains("--pot-rate 90000"), "{message}");
    }

    #[test]
    fn defaults_follow_the_scenario() {
        let s = settings(&args(&["--scenario", "endurance"])).unwrap();
        assert_eq!(s.duration_s, 22.0 * 60.0);
        let s = settings(&args(&[
            "--scenario",
            "corner",
            "--clicks",
            "corner=5/6,heave=none",
        ]))
        .unwrap();
        assert_eq!(s.duration_s, 35.0);
        assert_eq!(s.clicks.axles.rear.heave, sim::HeaveOverride::Remove);
        assert_eq!(s.road, RoadSettings::TRACK);
        let s = settings(&args(&[
            "--scenario",
            "slalom",
            "--clicks",
            "front.corner=5/6,rear.heave=none",
        ]))
        .unwrap();
        let front = s.clicks.axles.front;
        assert_eq!(
            (front.corner.map(|c| c.rebound), front.heave),
            (Some(6), sim::HeaveOverride::Keep)
        );
        assert_eq!(s.clicks.axles.rear.corner, None);
        assert_eq!(s.clicks.axles.rear.heave, sim::HeaveOverride::Remove);
        let s = settings(&args(&["--scenario", "slalom", "--road", "smooth"])).unwrap();
        assert_eq!(s.road, RoadSettings::SMOOTH_TRACK);
        let s = settings(&args(&["--scenario", "slalom", "--road", "rough"])).unwrap();
        assert_eq!(s.road, RoadSettings::ROUGH_TRACK);
    }

    #[test]
    fn suffixes_are_appended_to_the_prefix() {
        assert_eq!(
            with_suffix(Path::new("logs/slalom"), ".log"),
            PathBuf::from("logs/slalom.log")
        );
        assert_eq!(
            with_suffix(Path::new("logs/run.v2"), ".truth.json"),
            PathBuf::from("logs/run.v2.truth.json")
        );
    }
}
