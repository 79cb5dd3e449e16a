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
pub mod laps;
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
    /// The laps asked for are not in the session.
    #[error("{0}")]
    Laps(String),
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
    let summary = summarise::summarise(session, channels, labels, vehicle, settings, &design)?;
    with_plots(channels, driver, vehicle, settings, &design, summary)
}

/// The analysis of `summary`: its spectra and traces, of the whole session's channels
/// (laps marked where the summary has them).
fn with_plots(
    channels: &Channels,
    driver: &DriverChannels,
    vehicle: &Vehicle,
    settings: &Settings,
    design: &shocklog_vehicle::design::Design,
    mut summary: Summary,
) -> Result<Analysis, AnalysisError> {
    let spectra = spectra::session_spectra(channels, vehicle, design, &summary.identification);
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
    // The lap sources are read before the table is freed into the channels.
    let (crossings, lap_notes) = laps::crossings(
        &table,
        vehicle.channels.as_ref(),
        &session.log_info.beacons_ns,
        &settings.laps,
    );
    let Signals { channels, driver } = signals::build(table, vehicle, settings)?;
    let labels = conditions::label(&channels, &driver, &settings.conditions, log_start_ns);
    let mut analysis = match crossings {
        Some(crossings) => analyse_laps(
            &channels,
            &driver,
            &labels,
            vehicle,
            settings,
            session,
            &crossings,
        )?,
        None if settings.laps.selection.is_some() => {
            return Err(AnalysisError::Laps(
                "--laps: the session has no laps: no `.ldx` beside the log, and the vehicle maps no `lap_number`, `lap_beacon` or `gps_latitude`/`gps_longitude` channel the log has".into(),
            ))
        }
        None => analyse(&channels, &driver, &labels, vehicle, settings, session)?,
    };
    analysis.summary.warnings.extend(lap_notes);
    Ok(analysis)
}

/// [`analyse`] of the laps the settings select (the figures of `all` and every
/// condition), each lap's own figures beside, and the traces of the whole session.
pub fn analyse_laps(
    channels: &Channels,
    driver: &DriverChannels,
    labels: &Labels,
    vehicle: &Vehicle,
    settings: &Settings,
    session: &SessionInfo<'_>,
    crossings: &laps::Crossings,
) -> Result<Analysis, AnalysisError> {
    let to_s = |ns: i64| (ns - channels.start_ns) as f64 * 1e-9;
    let crossing_s: Vec<f64> = crossings.times_ns.iter().map(|&t| to_s(t)).collect();
    let session_s = [0.0, channels.len as f64 / channels.rate_hz];
    let all_laps = laps::from_crossings(&crossing_s, session_s, settings.laps.min_lap_s);
    if all_laps.is_empty() {
        if settings.laps.selection.is_some() {
            return Err(AnalysisError::Laps(format!(
                "--laps: the session has no laps (the {} gives no crossing)",
                crossings.source.as_str()
            )));
        }
        let mut analysis = analyse(channels, driver, labels, vehicle, settings, session)?;
        analysis.summary.warnings.push(format!(
            "laps: the {} gives no start/finish crossing inside the analysed span; no laps",
            crossings.source.as_str()
        ));
        return Ok(analysis);
    }
    let (analysed, selection) =
        laps::analysed(&all_laps, &settings.laps).map_err(AnalysisError::Laps)?;
    let slow = &channels.slow;
    let range = |lap: &laps::Lap| laps::slow_range(lap, slow.rate_hz, slow.len);
    let ranges: Vec<(usize, usize)> = laps::joined(
        &all_laps
            .iter()
            .filter(|l| analysed.contains(&l.number))
            .map(range)
            .collect::<Vec<_>>(),
    );
    let design = shocklog_vehicle::design::design(vehicle);
    let mut summary = if ranges == [(0, slow.len)] {
        summarise::summarise(session, channels, labels, vehicle, settings, &design)?
    } else {
        summarise::summarise(
            session,
            &channels.select(&ranges),
            &labels.select(&ranges),
            vehicle,
            settings,
            &design,
        )?
    };
    summary.laps = all_laps
        .iter()
        .map(|lap| {
            let r = [range(lap)];
            let figures = summarise::summarise(
                session,
                &channels.select(&r),
                &labels.select(&r),
                vehicle,
                settings,
                &design,
            )
            .ok();
            laps::LapSummary {
                lap: *lap,
                analysed: analysed.contains(&lap.number),
                axles: figures.as_ref().map(lap_axles),
                shares: figures.as_ref().map(lap_shares).unwrap_or_default(),
            }
        })
        .collect();
    summary.lap_timing = Some(laps::LapTiming {
        source: crossings.source.as_str(),
        signal: crossings.signal.clone(),
        start_finish: crossings.line.map(|l| [l.a_deg, l.b_deg]),
        // Laps are the crossings less one, plus the out- and in-lap where there are.
        crossings: all_laps.len() + 1
            - usize::from(all_laps[0].out_lap)
            - usize::from(all_laps[all_laps.len() - 1].in_lap),
        fastest: laps::fastest(&all_laps),
        analysed,
        out_in_included: settings.laps.include_out_in,
        selection,
    });
    with_plots(channels, driver, vehicle, settings, &design, summary)
}

/// A lap's effective damping ratios per axle, from its own summary (`all`).
fn lap_axles(summary: &Summary) -> shocklog_vehicle::PerAxle<laps::LapAxleFigures> {
    let all = summary
        .effective
        .iter()
        .find(|e| e.condition == ConditionKey::All);
    shocklog_vehicle::PerAxle::from_fn(|id| match all {
        Some(e) => {
            let axle = &e.axles[id];
            laps::LapAxleFigures {
                ride_compression: axle.heave.compression.as_ref().map(|q| q.zeta),
                ride_rebound: axle.heave.rebound.as_ref().map(|q| q.zeta),
                roll: axle.roll.both.as_ref().map(|q| q.zeta),
            }
        }
        None => laps::LapAxleFigures::default(),
    })
}

/// A lap's four-way shares per damper, from its own summary (`all`).
fn lap_shares(summary: &Summary) -> Vec<laps::LapShares> {
    summary
        .histograms
        .iter()
        .filter(|h| h.condition == ConditionKey::All)
        .map(|h| {
            let s = &h.histogram.shares;
            laps::LapShares {
                damper: h.damper.clone(),
                low_speed_bump: s.low_speed_bump.percent,
                high_speed_bump: s.high_speed_bump.percent,
                low_speed_rebound: s.low_speed_rebound.percent,
                high_speed_rebound: s.high_speed_rebound.percent,
            }
        })
        .collect()
}
