//! The summary of one session, as `summary.json` writes it (schema: `docs/analysis.md`).
//! Keys are types ([`ConditionKey`], [`AxleId`], [`PerAxle`], [`PerCorner`]) serialised
//! to the same JSON as ever.

use crate::conditions::{Condition, ConditionKey};
use crate::effective::{ByDirection, DirectionIntervals};
use crate::histogram::Histogram;
use crate::identify::RollIdentification;
use crate::signals::{ChannelQuality, FilterReport};
use crate::suggest;
use serde::Serialize;
use shocklog_vehicle::damper::Clicks;
use shocklog_vehicle::{AxleId, PerAxle, PerCorner, Verdict};
use std::collections::BTreeMap;

/// The schema name written as `schema` in every summary.json.
pub const SCHEMA: &str = "shocklog.summary/2";

/// Every figure of one session: what was analysed, the damper velocity histograms, the
/// effective and identified damping, the verdicts and the click suggestions.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Always [`SCHEMA`].
    pub schema: &'static str,
    /// The session's name (the log's file stem).
    pub session: String,
    /// The log's path as shown to the user.
    pub log: String,
    /// The log's format as shown to users (`candump log`, `Vector ASC`, `MCAP`, ...).
    pub log_format: Option<&'static str>,
    /// What is known of the session beyond its signals: when, where, who, on what; the
    /// clicks' source and the tool's version.
    pub info: SessionMeta,
    /// The vehicle's name.
    pub vehicle: String,
    /// Log time of the analysis clock's first sample, s.
    pub start_s: f64,
    /// Length of the analysed span (the span every corner pot covers), s.
    pub duration_s: f64,
    /// The analysis clock's rate, Hz.
    pub rate_hz: f64,
    /// Per axle, the clicks fitted in the session (the forces are taken at them).
    pub clicks: PerAxle<AxleClicks>,
    /// The damper velocity filter as applied.
    pub filter: FilterReport,
    /// What the checks found on each mapped channel.
    pub channels: Vec<ChannelQuality>,
    /// What could not be read or used.
    pub data_lost: DataLost,
    /// The driving conditions found and how long each lasted.
    pub conditions: Conditions,
    /// Damper velocity histograms per damper and condition (`all` first).
    pub histograms: Vec<DamperHistogram>,
    /// Effective damping per condition (`all` first).
    pub effective: Vec<ConditionEffective>,
    /// Per axle, the roll damping identified from motion.
    pub identification: PerAxle<RollIdentification>,
    /// Per axle, the three roll damping figures side by side, each with what it
    /// measures.
    pub roll: PerAxle<RollFigures>,
    /// Per axle, the steady-cornering roll gradient; `None` without enough apex.
    pub roll_gradient: PerAxle<Option<RollGradient>>,
    /// Per body and wheel motion, the peak of its power spectral density and its rms over
    /// 0.3-50 Hz (the spectra themselves are in the report's `spectra.png`).
    pub spectra: Vec<crate::spectra::SpectralPeak>,
    /// The vehicle's targets the verdicts compare against.
    pub targets: Targets,
    /// Each headline figure against its target, in words.
    pub verdicts: Vec<VerdictLine>,
    /// One recommended click setting per axle for all its figures (condition `all`).
    pub setup: Setup,
    /// How the laps were timed and which the figures are of; `None` without laps.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lap_timing: Option<crate::laps::LapTiming>,
    /// Every lap with its own figures; empty without laps.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub laps: Vec<crate::laps::LapSummary>,
    /// Everything the checks found, in words.
    pub warnings: Vec<String>,
}

impl Summary {
    /// Whether the log's clock is wall-clock time (epoch s, 2000-2200), so that
    /// `start_s` is a date (shown as `info.start_time`), not seconds into the log.
    pub fn log_clock_is_epoch(&self) -> bool {
        shocklog_ingest::civil::utc_iso8601(self.start_s).is_some()
    }
}

/// The recommended setup: per axle one click setting searched against all the axle's
/// figures at once, and the whole car's as `--clicks` takes it.
#[derive(Clone, Debug, Serialize)]
pub struct Setup {
    /// The front axle's; `None` without its motion or with clicks outside the dyno table.
    pub front: Option<suggest::AxleSetup>,
    /// The rear axle's.
    pub rear: Option<suggest::AxleSetup>,
    /// Both axles' recommended clicks as one `--clicks` spec: a copy-paste reruns it.
    pub clicks: String,
}

impl Setup {
    /// The axles' setups, front first.
    pub fn axles(&self) -> impl Iterator<Item = (AxleId, &suggest::AxleSetup)> {
        [(AxleId::Front, &self.front), (AxleId::Rear, &self.rear)]
            .into_iter()
            .filter_map(|(id, s)| s.as_ref().map(|s| (id, s)))
    }
}

/// The session's description: the log's own (MCAP metadata, a CSV preamble, ...), its
/// start time in ISO 8601, where the clicks came from and the tool that wrote it.
#[derive(Clone, Debug, Serialize)]
pub struct SessionMeta {
    /// What the log says (`start_time`, `venue`, `driver`, `vehicle`, `event`,
    /// `session`, `comment`, `device`, `extra`), written at this level; the start time
    /// taken from the log's epoch timestamps (UTC) where the log names none.
    #[serde(flatten)]
    pub log: shocklog_ingest::SessionInfo,
    /// Where `start_time` comes from: `log` (the log's description), `timestamps` (the
    /// first analysed sample's epoch time, UTC); absent without a start time.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start_time_source: Option<&'static str>,
    /// Where the session's clicks were read (`--clicks`, a `.clicks` file, MCAP
    /// metadata, the vehicle file).
    pub clicks_source: String,
    /// The shocklog version that analysed the session.
    pub tool_version: &'static str,
}

impl SessionMeta {
    /// The description of a session whose analysis clock starts at log time `start_s`:
    /// the log's start time where it gives one, else `start_s` as a UTC date where it
    /// is an epoch time (2000-2200), else none.
    pub fn new(log: &shocklog_ingest::SessionInfo, start_s: f64, clicks_source: &str) -> Self {
        let mut log = log.clone();
        let start_time_source = if log.start_time.is_some() {
            Some("log")
        } else {
            log.start_time = shocklog_ingest::civil::utc_iso8601(start_s);
            log.start_time.is_some().then_some("timestamps")
        };
        SessionMeta {
            log,
            start_time_source,
            clicks_source: clicks_source.to_owned(),
            tool_version: env!("CARGO_PKG_VERSION"),
        }
    }
}

/// An axle's clicker settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct AxleClicks {
    /// The corner dampers' clicks (both sides share them), compression and rebound.
    pub corner: Clicks,
    /// The heave damper's clicks; `None` without a heave damper.
    pub heave: Option<Clicks>,
}

/// What the reader and the analysis could not use.
#[derive(Clone, Debug, Serialize)]
pub struct DataLost {
    /// Log lines that could not be read at all (malformed or over the length limit).
    pub unreadable_lines: u64,
    /// Log lines that could not be parsed.
    pub malformed_lines: u64,
    /// The first malformed lines: (line number, what was wrong).
    pub malformed_examples: Vec<(u64, String)>,
    /// Data frames whose CAN ID the DBC lacks.
    pub unknown_id_frames: u64,
    /// CAN error frames (counted, not decoded).
    pub error_frames: u64,
    /// Frames the capturing kernel dropped (candump `DROPCOUNT`).
    pub dropped_frames: u64,
    /// Signals a frame was too short to hold.
    pub short_frame_signals: u64,
    /// Analysis-clock samples with no valid pot value on some corner.
    pub invalid_corner_samples: usize,
    /// Samples without a condition (a_y invalid).
    pub unlabelled_samples: usize,
    /// Per message the DBC decoded: frames missing from its expected period.
    pub messages: Vec<MessageLoss>,
}

/// Frames of one CAN message missing from its expected period (the median interval;
/// each interval `I` counts `round(I / period) - 1` missing frames).
#[derive(Clone, Debug, Serialize)]
pub struct MessageLoss {
    /// The CAN ID in hex as candump writes it (`100`, extended `18FF0001`).
    pub id: String,
    /// The DBC's message name, where known.
    pub name: Option<String>,
    /// The expected period, ms; `None` with too few frames to tell.
    pub expected_period_ms: Option<f64>,
    /// Frames in the log.
    pub frames_seen: u64,
    /// Frames missing from the period.
    pub frames_missing: u64,
    /// `frames_missing / (frames_seen + frames_missing)`, percent.
    pub missing_percent: f64,
}

/// A run of one condition, in log time.
#[derive(Clone, Debug, Serialize)]
pub struct SegmentOut {
    /// Log time of the run's first sample, s.
    pub start_s: f64,
    /// Log time one sample past the run's last, s.
    pub end_s: f64,
    /// The condition of the run.
    pub condition: Condition,
}

/// The session split into driving conditions.
#[derive(Clone, Debug, Serialize)]
pub struct Conditions {
    /// The channels the conditions were found from.
    pub source: String,
    /// The condition runs in time order (unlabelled stretches left out).
    pub segments: Vec<SegmentOut>,
    /// Total time per condition present, s.
    pub durations_s: BTreeMap<&'static str, f64>,
}

/// One damper's velocity histogram in one condition.
#[derive(Clone, Debug, Serialize)]
pub struct DamperHistogram {
    /// `FL`, `FR`, `RL`, `RR`, `heave_front`, `heave_rear`.
    pub damper: String,
    /// A condition or `all`.
    pub condition: ConditionKey,
    /// Damper velocity distribution (mm/s, compression positive) with its shares.
    pub histogram: Histogram,
}

/// An axle's effective damping in its heave (ride) and roll modes.
#[derive(Clone, Debug, Serialize)]
pub struct ModeEffective {
    /// Heave mode: coefficient N*s/m at the wheel and damping ratio zeta = C_h / (2 Cc),
    /// per direction of the heave velocity.
    pub heave: ByDirection,
    /// Roll mode: coefficient N*m*s/rad and damping ratio zeta = C_r / Cc_roll, per
    /// direction of the roll rate.
    pub roll: ByDirection,
    /// Critical damping of the heave mode: 2 Cc, N*s/m at the wheel (Cc the design's
    /// critical damping per corner).
    pub heave_critical: f64,
    /// Critical roll damping Cc_roll of the design, N*m*s/rad.
    pub roll_critical: f64,
    /// Motion ratio in the roll moment: the physical corner damper ratio (the paper's
    /// roll tables use the vehicle's `roll_motion_ratio`, a design convention).
    pub roll_motion_ratio: f64,
    /// Where `roll_motion_ratio` comes from, in words.
    pub roll_motion_ratio_source: &'static str,
    /// Bootstrap intervals of the mode ratios (blocks of `bootstrap_block_s`).
    pub intervals: ModeIntervals,
}

/// Bootstrap intervals of the heave and roll ratios per direction.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ModeIntervals {
    /// Intervals of the heave-mode zeta.
    pub heave: DirectionIntervals,
    /// Intervals of the roll-mode zeta.
    pub roll: DirectionIntervals,
}

/// Effective damping of one condition: per corner damper, heave damper and axle mode.
#[derive(Clone, Debug, Serialize)]
pub struct ConditionEffective {
    /// A condition or `all`.
    pub condition: ConditionKey,
    /// Time in the condition, s.
    pub duration_s: f64,
    /// Per corner damper: coefficient N*s/m at the damper and zeta against the corner's
    /// critical damping (MR^2 Cc), per direction of the damper velocity.
    pub corners: PerCorner<ByDirection>,
    /// The axles with a heave damper whose pot is mapped.
    pub heave_dampers: BTreeMap<AxleId, ByDirection>,
    /// Per axle, the heave and roll modes.
    pub axles: PerAxle<ModeEffective>,
}

/// An axle's three roll damping figures, which differ by what they measure.
#[derive(Clone, Debug, Serialize)]
pub struct RollFigures {
    /// Energy-equivalent roll damping ratio of `all` (both directions) and its 90 %
    /// interval: what the setup aims at.
    pub energy_equivalent: Option<f64>,
    /// Its 90 % bootstrap interval.
    pub energy_equivalent_interval: Option<[f64; 2]>,
    /// The roll damping ratio identified from the a_y -> roll response, where identified.
    pub identified: Option<f64>,
    /// Its 90 % interval.
    pub identified_interval: Option<[f64; 2]>,
    /// Why it is not identified, where it is not.
    pub identified_reason: Option<String>,
    /// The design's roll damping ratio at the session's clicks, at the design's selection
    /// velocity.
    pub design: f64,
    /// That velocity, mm/s.
    pub design_velocity_mm_s: f64,
    /// One sentence per figure: what it measures and why it differs from the others.
    pub explained: Vec<String>,
}

/// The suspension roll gradient measured in steady cornering.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct RollGradient {
    /// Roll per g of lateral acceleration, deg/g (magnitude).
    pub deg_per_g: f64,
    /// Slow-clock samples the gradient was fitted over.
    pub samples: usize,
    /// The condition it was fitted in, in words.
    pub source: &'static str,
    /// The target it was compared with, on the same (suspension-only) basis.
    pub target: RollGradientTarget,
    /// The whole-car roll gradient (tyres included) estimated from it:
    /// `deg_per_g / target.suspension_share`.
    pub whole_car_deg_per_g: f64,
}

/// What a roll gradient is measured or targeted over.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RollBasis {
    /// Body to wheel (the pots): tyre deflection excluded.
    SuspensionOnly,
    /// Body to road: tyre deflection included.
    WholeCar,
}

/// An axle's roll-gradient target on the pots' (suspension-only) basis, derived from the
/// vehicle's whole-car target: springs and bar in series with the tyres share the roll
/// moment, so the suspension takes `suspension_share` of the whole-car roll and the tyres
/// the rest.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct RollGradientTarget {
    /// Highest suspension roll gradient wanted, deg/g: what the figure is compared with.
    pub deg_per_g: f64,
    /// Always [`RollBasis::SuspensionOnly`]: the basis of `deg_per_g` and the figure.
    pub basis: RollBasis,
    /// The vehicle's target, tyres included (`[targets] roll_gradient_deg_per_g`), deg/g.
    pub whole_car_deg_per_g: f64,
    /// The tyres' deflection at the whole-car target, deg/g.
    pub tyres_deg_per_g: f64,
    /// `K_t / (K_t + K_tyre_free)`: the design's tyre and tyre-free roll stiffness
    /// (the one in use).
    pub suspension_share: f64,
}

/// The vehicle's targets, as the verdicts used them.
#[derive(Clone, Debug, Serialize)]
pub struct Targets {
    /// Lower edge of the target band of the damping ratio zeta.
    pub damping_ratio_min: f64,
    /// Upper edge of the target band of the damping ratio zeta.
    pub damping_ratio_max: f64,
    /// Highest whole-car roll gradient (tyres included) wanted, deg/g.
    pub roll_gradient_deg_per_g: f64,
    /// Per axle the same target on the pots' basis, suspension only (tyres excluded),
    /// deg/g: what the measured roll gradient is compared with.
    pub roll_gradient_suspension_deg_per_g: PerAxle<f64>,
}

/// One figure against its target.
#[derive(Clone, Debug, Serialize)]
pub struct VerdictLine {
    /// What the figure is, e.g. `front roll damping, compression`.
    pub figure: String,
    /// The figure (a damping ratio zeta, or a roll gradient in deg/g).
    pub value: f64,
    /// The target in words, e.g. `0.60-0.80` or `<= 1.50 deg/g`.
    pub target: String,
    /// Below, inside or above the target.
    pub verdict: Verdict,
    /// How far outside the band (0 inside), in the figure's units.
    pub by: f64,
    /// The verdict as a sentence.
    pub text: String,
    /// What the figure rests on; too little gives `insufficient_data`.
    pub evidence: crate::verdicts::Evidence,
}
