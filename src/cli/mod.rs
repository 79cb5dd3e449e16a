//! The command line: raw arguments (clap), their checking into settings, and dispatch to
//! one module per subcommand. `main` only maps the outcome to an exit code.

mod analyse;
#[cfg(target_os = "linux")]
mod capture;
mod compare;
mod design;
mod export;
mod frames;
mod inspect;
mod log_input;
mod progress;
#[cfg(target_os = "linux")]
mod replay;
mod season;
mod session;
mod simulate;

use clap::{Parser, Subcommand};
use shocklog_output::terminal::Escaped;
use std::path::{Path, PathBuf};

/// Exit codes: 0 ok, 1 error, 2 usage, 3 finished but some input could not be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    Ok,
    PartialInput,
}

impl Outcome {
    pub fn exit_code(self) -> u8 {
        match self {
            Outcome::Ok => 0,
            Outcome::PartialInput => 3,
        }
    }
}

pub const EXIT_ERROR: u8 = 1;
pub const EXIT_USAGE: u8 = 2;

/// An error that is the user's to fix (exit 2), found past clap: a `--window` outside a
/// session, which only the log's span tells.
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// Whether `error` is a usage error (exit 2): an output pointed at an input or a file
/// that must be new, a setting that does not fit the session, or a [`UsageError`].
pub fn is_usage(error: &anyhow::Error) -> bool {
    error.chain().any(|cause| {
        cause
            .downcast_ref::<shocklog_output::files::Error>()
            .is_some_and(shocklog_output::files::Error::is_usage)
            || cause
                .downcast_ref::<shocklog_analysis::AnalysisError>()
                .is_some_and(shocklog_analysis::AnalysisError::is_usage)
            || cause.is::<UsageError>()
    })
}

#[derive(Debug, Parser)]
#[command(
    name = "shocklog",
    version,
    about = "Suspension data to damper setup decisions",
    long_about = "Turns shock-potentiometer and IMU logs into damper velocity histograms, \
                  effective ride and roll damping ratios and click recommendations, and runs \
                  the heave-damper design procedure for a car."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// The design procedure: ride rates, springs, roll stiffness, damping-ratio tables and
    /// recommended clicks, with and without heave dampers.
    Design(DesignArgs),
    /// What a log holds: messages and signals with counts, rates, spans, gaps, ranges,
    /// units, and what could not be read.
    Inspect(inspect::InspectArgs),
    /// Decoded signals to CSV or Parquet: long form `time_s, signal, value`, or a wide
    /// table resampled at `--rate`.
    Export(export::ExportArgs),
    /// Analyse session logs: conditions, damper velocity histograms, effective ride and
    /// roll damping against the targets, roll identified from motion.
    Analyse(analyse::AnalyseArgs),
    /// A season of sessions: every log found analysed (cached by content), one Parquet
    /// dataset of the figures and a page of them over the season.
    Season(season::SeasonArgs),
    /// Two sessions side by side (before and after a click change): histograms, shares,
    /// effective damping, and which differences are inside the noise.
    Compare(compare::CompareArgs),
    /// Simulate a session of the car (candump log, DBC, MCAP, truth JSON) with known
    /// damping.
    Simulate(SimulateArgs),
    /// Capture a SocketCAN interface into a crash-safe MCAP (and a candump log), with a
    /// live view of the pots and damper velocities.
    #[cfg(target_os = "linux")]
    Capture(capture::CaptureArgs),
    /// Play a log onto a SocketCAN interface with its original timing (or faster).
    #[cfg(target_os = "linux")]
    Replay(replay::ReplayArgs),
}

/// The scenarios, as typed on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ScenarioArg {
    /// Pylon slalom at about 13 m/s (default 45 s).
    Slalom,
    /// Straight, braking, corner entry, apex, exit (default 35 s).
    Corner,
    /// Laps mixing straights, braking, corners, a chicane, esses and a slalom (default 75 s).
    Autocross,
    /// Many autocross-like laps (default 22 min).
    Endurance,
}

#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Vehicle description (TOML, see docs/vehicle.md); default: the built-in paper car.
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
    #[arg(long, value_enum, value_name = "NAME")]
    pub scenario: ScenarioArg,
    /// Session length in seconds; default: the scenario's.
    #[arg(long, value_name = "S", value_parser = positive_number, allow_hyphen_values = true)]
    pub duration: Option<f64>,
    /// Seed of every random part (road, noise, timing, lap variation).
    #[arg(
        long,
        value_name = "N",
        default_value_t = 1,
        allow_hyphen_values = true
    )]
    pub seed: u64,
    /// Clicks replacing the vehicle's, per axle:
    /// `front.corner=3/4,front.heave=5/6,rear.corner=4/3,rear.heave=none` (`none`: no
    /// heave damper, the heave spring stays); `corner=`/`heave=` set both axles
    /// (`corner=5/6,heave=none`), an axle key wins over them for its axle.
    #[arg(long, value_name = "SPEC")]
    pub clicks: Option<String>,
    /// Pot sample rate, Hz.
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 500.0,
        value_parser = positive_number,
        allow_hyphen_values = true
    )]
    pub pot_rate: f64,
    /// IMU sample rate, Hz.
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 200.0,
        value_parser = positive_number,
        allow_hyphen_values = true
    )]
    pub imu_rate: f64,
    /// White noise on every pot reading, mm rms (0 to 5).
    #[arg(
        long,
        value_name = "MM",
        default_value_t = shocklog_sim::POT_NOISE_MM_RMS,
        value_parser = non_negative_number,
        allow_hyphen_values = true
    )]
    pub pot_noise: f64,
    /// Share of frames lost at random on the bus, a fraction (0 to 0.5).
    #[arg(
        long,
        value_name = "FRACTION",
        default_value_t = shocklog_sim::DROP_RATE,
        value_parser = non_negative_number,
        allow_hyphen_values = true
    )]
    pub drop_rate: f64,
    /// The track: `track` (worn tarmac with kerbs, as raced), `smooth` (the simulator's
    /// road before issue 14) or `rough` (a bumpy car park).
    #[arg(long, value_enum, value_name = "NAME", default_value = "track")]
    pub road: simulate::RoadArg,
    /// Output prefix: writes PREFIX.log, PREFIX.dbc and PREFIX.truth.json.
    #[arg(long, value_name = "PREFIX")]
    pub out: PathBuf,
}

#[derive(Debug, clap::Args)]
pub struct DesignArgs {
    /// Vehicle description (TOML, see docs/vehicle.md); default: the built-in paper car.
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
    /// Print one JSON object on stdout instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Show the setpoint-grid tables at this tabulated velocity only (mm/s).
    #[arg(long, value_name = "MM_S", value_parser = positive_number, allow_hyphen_values = true)]
    pub velocity: Option<f64>,
}

/// The value parser of a number that must be finite and above 0 (durations, rates,
/// velocities): NaN, infinities, zero and negatives are usage errors (exit 2), and clap
/// names the flag and the value. Numeric flags take `allow_hyphen_values` so that `-5`
/// reaches the parser instead of being taken for a flag.
pub(crate) fn positive_number(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(value) if value.is_finite() && value > 0.0 => Ok(value),
        _ => Err("expected a finite number above 0".to_owned()),
    }
}

/// A finite number, zero or above (a noise level, a share).
pub(crate) fn non_negative_number(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(value) if value.is_finite() && value >= 0.0 => Ok(value),
        _ => Err("expected a finite number, 0 or above".to_owned()),
    }
}

/// The bytes of a file that was read and checked once already (a vehicle file, a dyno
/// CSV) and is now read again to be attached to an MCAP. A pipe or FIFO would give
/// nothing the second time, so only a regular file is read, at most `MAX_REREAD_BYTES`
/// (more than any vehicle file's own limit).
pub(crate) fn read_again(path: &Path) -> anyhow::Result<Vec<u8>> {
    use anyhow::Context as _;
    use std::io::Read as _;
    const MAX_REREAD_BYTES: u64 = 64 << 20;
    let file = std::fs::File::open(path).with_context(|| format!("reading `{}`", shown(path)))?;
    let meta = file
        .metadata()
        .with_context(|| format!("reading `{}`", shown(path)))?;
    if !meta.is_file() {
        anyhow::bail!(
            "`{}` is not a regular file: it is read twice (checked, then attached to the MCAP), which a pipe cannot be\nhint: save it to a file first",
            shown(path)
        );
    }
    let mut bytes = Vec::new();
    file.take(MAX_REREAD_BYTES)
        .read_to_end(&mut bytes)
        .with_context(|| format!("reading `{}`", shown(path)))?;
    Ok(bytes)
}

/// A path for a message or a table: its display form with control characters escaped
/// (a file name may hold ESC sequences or line breaks).
pub(crate) fn shown(path: &Path) -> Shown<'_> {
    Shown(path)
}

/// See [`shown`].
pub(crate) struct Shown<'a>(&'a Path);

impl std::fmt::Display for Shown<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        Escaped(&self.0.to_string_lossy()).fmt(f)
    }
}

/// Loads the vehicle a command names, or the built-in default, with the whole file
/// checked (its `[analysis]` table too, though `design`, `simulate` and `capture` do not
/// use it: a wrong value is an error wherever the file is read).
pub fn load_vehicle(path: Option<&std::path::Path>) -> anyhow::Result<shocklog_vehicle::Vehicle> {
    Ok(match path {
        Some(path) => shocklog_analysis::Setup::load(path)?.vehicle,
        None => shocklog_vehicle::default_vehicle()?,
    })
}

/// Runs a parsed command, writing data to `out`.
pub fn run(cli: Cli, out: &mut dyn std::io::Write) -> anyhow::Result<Outcome> {
    match cli.command {
        Command::Design(args) => design::run(&args, out),
        Command::Inspect(args) => inspect::run(&args, out),
        Command::Export(args) => export::run(&args, out),
        Command::Simulate(args) => simulate::run(&args, out),
        Command::Analyse(args) => analyse::run(&args, out),
        Command::Season(args) => season::run(&args, out),
        Command::Compare(args) => compare::run(&args, out),
        #[cfg(target_os = "linux")]
        Command::Capture(args) => capture::run(&args, out),
        #[cfg(target_os = "linux")]
        Command::Replay(args) => replay::run(&args, out),
    }
}

/// ` (did you mean `X`?)` for the known name closest to `name` (every qualified name
/// it could mean, when DBC messages share it), or nothing.
pub fn closest_hint(name: &str, known: &[&str]) -> String {
    shocklog_ingest::names::did_you_mean(name, known.iter().copied())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn design_arguments_parse() {
        let cli =
            Cli::try_parse_from(["shocklog", "design", "--json", "--vehicle", "car.toml"]).unwrap();
        let Command::Design(args) = cli.command else {
            panic!("parsed as design");
        };
        assert!(args.json);
        assert_eq!(args.vehicle.unwrap(), PathBuf::from("car.toml"));
    }

    #[test]
    fn analyse_jobs_are_a_positive_count() {
        let cli =
            Cli::try_parse_from(["shocklog", "analyse", "a.log", "b.log", "-j", "3"]).unwrap();
        let Command::Analyse(args) = cli.command else {
            panic!("parsed as analyse");
        };
        assert_eq!((args.jobs, args.logs.len()), (Some(3), 2));
        let error =
            Cli::try_parse_from(["shocklog", "analyse", "a.log", "--jobs", "0"]).unwrap_err();
        assert_eq!(error.exit_code(), 2);
    }

    #[test]
    fn export_needs_a_known_extension_and_wide_needs_a_rate() {
        assert!(Cli::try_parse_from(["shocklog", "export", "a.log", "-o", "out.csv"]).is_ok());
        let error =
            Cli::try_parse_from(["shocklog", "export", "a.log", "-o", "out.xlsx"]).unwrap_err();
        assert_eq!(error.exit_code(), 2);
        assert!(error.to_string().contains(".parquet"), "{error}");
        let error = Cli::try_parse_from(["shocklog", "export", "a.log", "-o", "o.csv", "--wide"])
            .unwrap_err();
        assert_eq!(error.exit_code(), 2);
        assert!(Cli::try_parse_from([
            "shocklog", "export", "a.log", "-o", "o.csv", "--wide", "--rate", "-5"
        ])
        .is_err());
    }

    #[test]
    fn simulate_arguments_parse_with_defaults() {
        let cli = Cli::try_parse_from([
            "shocklog",
            "simulate",
            "--scenario",
            "slalom",
            "--out",
            "logs/slalom",
        ])
        .unwrap();
        let Command::Simulate(args) = cli.command else {
            panic!("parsed as simulate");
        };
        assert_eq!(args.scenario, ScenarioArg::Slalom);
        assert_eq!(args.seed, 1);
        assert_eq!(args.pot_rate, 500.0);
        assert_eq!(args.imu_rate, 200.0);
        assert_eq!(args.duration, None);
        for bad in ["-5", "0", "NaN", "inf"] {
            let error = Cli::try_parse_from([
                "shocklog",
                "simulate",
                "--scenario",
                "corner",
                "--duration",
                bad,
                "--out",
                "x",
            ])
            .unwrap_err();
            assert_eq!(error.exit_code(), 2);
            let message = error.to_string();
            assert!(
                message.contains("--duration") && message.contains(bad),
                "{message}"
            );
        }
    }

    #[test]
    fn paths_are_shown_with_control_characters_escaped() {
        let path = Path::new("dir/lap\x1b[2J\nx.log");
        assert_eq!(shown(path).to_string(), "dir/lap\\u{1b}[2J\\nx.log");
        assert_eq!(shown(Path::new("Zürich.log")).to_string(), "Zürich.log");
    }

    #[test]
    fn unknown_scenarios_are_usage_errors_listing_the_choices() {
        let error =
            Cli::try_parse_from(["shocklog", "simulate", "--scenario", "drag", "--out", "x"])
                .unwrap_err();
        assert_eq!(error.exit_code(), 2);
        let message = error.to_string();
        assert!(message.contains("drag"), "{message}");
        assert!(
            message.contains("slalom") && message.contains("endurance"),
            "{message}"
        );
    }

    #[test]
    fn compare_takes_two_logs_and_per_session_clicks() {
        let cli = Cli::try_parse_from([
            "shocklog",
            "compare",
            "a.log",
            "b.log",
            "--clicks-b",
            "corner=5/6,heave=none",
            "--out",
            "cmp",
        ])
        .unwrap();
        let Command::Compare(args) = cli.command else {
            panic!("parsed as compare");
        };
        assert_eq!(
            (args.a, args.b),
            (PathBuf::from("a.log"), PathBuf::from("b.log"))
        );
        assert_eq!(args.clicks_a, None);
        assert_eq!(args.clicks_b.as_deref(), Some("corner=5/6,heave=none"));
        assert_eq!(args.out, PathBuf::from("cmp"));
        let error = Cli::try_parse_from(["shocklog", "compare", "a.log"]).unwrap_err();
        assert_eq!(error.exit_code(), 2, "B is required");
    }

    #[test]
    fn unknown_flags_are_usage_errors() {
        let error = Cli::try_parse_from(["shocklog", "design", "--jsn"]).unwrap_err();
        assert_eq!(error.exit_code(), 2);
        assert!(
            error.to_string().contains("--json"),
            "suggests the near flag: {error}"
        );
    }
}
