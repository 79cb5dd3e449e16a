//! The damper analysis of one session, as plain functions along the pipeline:
//! [`signals::build`] (channels on the analysis clock, plus the driver channels) ->
//! [`conditions::label`] ([`Labels`] on the slow clock) -> [`analyse`] ([`Analysis`]:
//! the [`Summary`] written as summary.json and the [`traces::Traces`] the report draws);
//! [`analyse_table`] chains the three. The report computes nothing physical: everything it shows is in
//! [`Analysis`]. Schema: `docs/analysis.md`.

#![warn(missing_docs)]
#![warn(unreachable_pub)]

pub mod conditions;
pub mod dsp;
pub mod effective;
pub mod histogram;
pub mod identify;
pub mod settings;
pub mod signals;
pub mod spectra;
pub mod suggest;
pub mod summary;
pub mod traces;

mod by_condition;
mod kinematics;
mod segments;
mod summarise;
pub mod verdicts;

pub use conditions::{Condition, ConditionKey, Labels};
pub use settings::{Settings, Setup};
pub use signals::{Channels, DriverChannels, Signals};
pub use summary::Summary;

use shocklog_ingest::{IngestStats, SignalTable};
use shocklog_vehicle::Vehicle;

/// What the analysis of one session gives: the summary (summary.json) and the traces
/// the report draws.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// Every figure, verdict and suggestion.
    pub summary: Summary,
    /// Decimated traces, roll scatter, the roll fit, the dyno curves and the spectra, for
    /// plots.
    pub traces: traces::Traces,
}

/// The session being analysed, as the summary names it.
#[derive(Clone, Copy, Debug)]
pub struct SessionInfo<'a> {
    /// The session's name (the log's file stem).
    pub name: &'a str,
    /// What the reader said of the log (format, source, what could not be read).
    pub ingest: &'a IngestStats,
    /// What the log says about its session (date, venue, driver, ...).
    pub log_info: &'a shocklog_ingest::SessionInfo,
    /// Where the session's clicks were read (`--clicks`, a `.clicks` file, MCAP
    /// metadata, the vehicle file), in words.
    pub clicks_source: &'a str,
}

/// Why a session cannot be analysed.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// The channels could not be built from the log.
    #[error(transparent)]
    Signals(#[from] signals::SignalError),
    /// No lateral acceleration mapped: no conditions and no roll identification.
    #[error("the vehicle maps no lateral acceleration (`[channels] lateral_acceleration`): conditions and roll identification need it")]
    NoLateral,
    /// The `--window` asked for is not inside the session.
    #[error(transparent)]
    Window(#[from] traces::WindowError),
}

impl AnalysisError {
    /// A setting the user gave does not fit the session (exit 2), rather than a log or
    /// vehicle that cannot be analysed.
    pub fn is_usage(&self) -> bool {
        matches!(self, AnalysisError::Window(_))
    }
}

/// Analyses one session's channels, driver channels (drawn in the traces) and labels for
/// `vehicle` (as fitted in the session).
pub fn analyse(
    channels: &Channels,
    driver: &DriverChannels,
    labels: &Labels,
    vehicle: &Vehicle,
    settings: &Settings,
    session: &SessionInfo<'_>,
) -> Result<Analysis, AnalysisError> {
    let design = shocklog_vehicle::design::design(vehicle);
    let mut summary = summarise::summarise(session, channels, labels, vehicle, settings, &design)?;
    let spectra = spectra::session_spectra(channels, vehicle, &design, &summary.identification);
    summary.spectra = spectra.peaks();
    let mut traces = traces::from_channels(channels, driver, vehicle, &summary, &settings.traces)?;
    traces.spectra = spectra;
    Ok(Analysis { summary, traces })
}

/// The whole analysis of one session from its decoded log, for `vehicle` as fitted in
/// the session: the channels (the table is freed signal by signal as they are built),
/// the conditions, then the summary and the traces (which draw the driver channels).
pub fn analyse_table(
    table: SignalTable,
    vehicle: &Vehicle,
    settings: &Settings,
    session: &SessionInfo<'_>,
) -> Result<Analysis, AnalysisError> {
    let log_start_ns = table.span_ns().map(|s| s.0);
    let Signals { channels, driver } = signals::build(table, vehicle, settings)?;
    let labels = conditions::label(&channels, &driver, &settings.conditions, log_start_ns);
    analyse(&channels, &driver, &labels, vehicle, settings, session)
}
