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

pub const SCHEMA: &str = "shocklog.summary/1";

#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub schema: &'static str,
    pub session: String,
    pub log: String,
    pub log_format: Option<&'static str>,
    pub vehicle: String,
    pub start_s: f64,
    pub duration_s: f64,
    pub rate_hz: f64,
    pub clicks: PerAxle<AxleClicks>,
    pub filter: FilterReport,
    pub channels: Vec<ChannelQuality>,
    pub data_lost: DataLost,
    pub conditions: Conditions,
    pub histograms: Vec<DamperHistogram>,
    pub effective: Vec<ConditionEffective>,
    pub identification: PerAxle<RollIdentification>,
    pub roll_gradient: PerAxle<Option<RollGradient>>,
    pub targets: Targets,
    pub verdicts: Vec<VerdictLine>,
    /// Click changes for the figures off target (condition `all`).
    pub suggestions: Vec<suggest::Suggestion>,
    pub warnings: Vec<String>,
}

#[derive(Clone, Copy, Debug, Serialize)]
pub struct AxleClicks {
    pub corner: Clicks,
    pub heave: Option<Clicks>,
}

#[derive(Clone, Debug, Serialize)]
pub struct DataLost {
    pub unreadable_lines: u64,
    pub malformed_lines: u64,
    pub malformed_examples: Vec<(u64, String)>,
    pub unknown_id_frames: u64,
    pub error_frames: u64,
    pub dropped_frames: u64,
    pub short_frame_signals: u64,
    /// Analysis-clock samples with no valid pot value on some corner.
    pub invalid_corner_samples: usize,
    /// Samples without a condition (a_y invalid).
    pub unlabelled_samples: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct SegmentOut {
    pub start_s: f64,
    pub end_s: f64,
    pub condition: Condition,
}

#[derive(Clone, Debug, Serialize)]
pub struct Conditions {
    /// The channels the conditions were found from.
    pub source: String,
    pub segments: Vec<SegmentOut>,
    pub durations_s: BTreeMap<&'static str, f64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct DamperHistogram {
    /// `FL`, `FR`, `RL`, `RR`, `heave_front`, `heave_rear`.
    pub damper: String,
    /// A condition or `all`.
    pub condition: ConditionKey,
    pub histogram: Histogram,
}

#[derive(Clone, Debug, Serialize)]
pub struct ModeEffective {
    pub heave: ByDirection,
    pub roll: ByDirection,
    /// Critical damping used: heave 2 Cc (N*s/m at the wheel), roll Cc_roll (N*m*s/rad).
    pub heave_critical: f64,
    pub roll_critical: f64,
    /// Motion ratio in the roll moment: the physical corner damper ratio (the paper's
    /// roll tables use the vehicle's `roll_motion_ratio`, a design convention).
    pub roll_motion_ratio: f64,
    pub roll_motion_ratio_source: &'static str,
    /// Bootstrap intervals of the mode ratios (blocks of `bootstrap_block_s`).
    pub intervals: ModeIntervals,
}

/// Bootstrap intervals of the heave and roll ratios per direction.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ModeIntervals {
    pub heave: DirectionIntervals,
    pub roll: DirectionIntervals,
}

#[derive(Clone, Debug, Serialize)]
pub struct ConditionEffective {
    pub condition: ConditionKey,
    pub duration_s: f64,
    pub corners: PerCorner<ByDirection>,
    /// The axles with a heave damper whose pot is mapped.
    pub heave_dampers: BTreeMap<AxleId, ByDirection>,
    pub axles: PerAxle<ModeEffective>,
}

#[derive(Clone, Copy, Debug, Serialize)]
pub struct RollGradient {
    pub deg_per_g: f64,
    pub samples: usize,
    pub source: &'static str,
}

#[derive(Clone, Debug, Serialize)]
pub struct Targets {
    pub damping_ratio_min: f64,
    pub damping_ratio_max: f64,
    pub roll_gradient_deg_per_g: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct VerdictLine {
    pub figure: String,
    pub value: f64,
    pub target: String,
    pub verdict: Verdict,
    /// How far outside the band (0 inside), in the figure's units.
    pub by: f64,
    pub text: String,
}

