//! The damper analysis of one session: conditions, velocity histograms per damper and
//! condition, effective ride and roll damping against the targets, roll identification
//! from motion, all gathered in a [`Summary`] (schema: `docs/analysis.md`).

pub mod conditions;
pub mod dsp;
pub mod effective;
pub mod histogram;
pub mod identify;
pub mod signals;
pub mod suggest;
pub mod traces;

use crate::conditions::{Condition, Segment};
use crate::signals::{ChannelQuality, Channels, FilterReport};
use effective::{
    BlockAccumulators, ByDirection, DamperAt, DirectionAccumulators, DirectionIntervals,
};
use histogram::{Histogram, HistogramSettings};
use identify::{FitSettings, RollIdentification};
use rayon::prelude::*;
use serde::Serialize;
use shocklog_ingest::IngestStats;
use shocklog_vehicle::damper::Clicks;
use shocklog_vehicle::design::Design;
use shocklog_vehicle::{AxleId, Vehicle, Verdict};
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
    pub clicks: BTreeMap<&'static str, AxleClicks>,
    pub filter: FilterReport,
    pub channels: Vec<ChannelQuality>,
    pub data_lost: DataLost,
    pub conditions: Conditions,
    pub histograms: Vec<DamperHistogram>,
    pub effective: Vec<ConditionEffective>,
    pub identification: BTreeMap<&'static str, RollIdentification>,
    pub roll_gradient: BTreeMap<&'static str, Option<RollGradient>>,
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
    pub condition: String,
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
    pub condition: String,
    pub duration_s: f64,
    pub corners: BTreeMap<&'static str, ByDirection>,
    pub heave_dampers: BTreeMap<&'static str, ByDirection>,
    pub axles: BTreeMap<&'static str, ModeEffective>,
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

#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    #[error(transparent)]
    Signals(#[from] signals::SignalError),
    #[error("the vehicle maps no lateral acceleration (`[channels] lateral_acceleration`): conditions and roll identification need it")]
    NoLateral,
}

/// Every analysis-clock sample's label for [`histogram::histograms_by_label`]: its
/// condition's place in `conditions` less one (`conditions[0]` is `all`), or
/// [`histogram::UNLABELLED`].
fn sample_labels(ch: &Channels, conditions: &[(String, Option<Condition>)]) -> Vec<u8> {
    let mut place = [histogram::UNLABELLED; Condition::ALL.len()];
    for (k, (_, condition)) in conditions.iter().enumerate() {
        if let (Some(c), Some(label)) = (condition, k.checked_sub(1)) {
            place[*c as usize] = u8::try_from(label).unwrap_or(histogram::UNLABELLED);
        }
    }
    let mut labels = Vec::with_capacity(ch.len);
    for j in 0..ch.slow.len {
        let label = ch
            .slow
            .labels
            .get(j)
            .copied()
            .flatten()
            .map_or(histogram::UNLABELLED, |c| place[c as usize]);
        let (a, b) = ch.slow_block(j);
        labels.extend(std::iter::repeat_n(label, b - a));
    }
    labels.resize(ch.len, histogram::UNLABELLED);
    labels
}

fn condition_runs(
    segments: &[Segment],
    condition: Option<Condition>,
    len: usize,
) -> Vec<(usize, usize)> {
    match condition {
        None => vec![(0, len)],
        Some(c) => segments
            .iter()
            .filter(|s| s.condition == c)
            .map(|s| (s.start, s.end))
            .collect(),
    }
}

/// Analyses one session.
pub fn analyse(
    session: &str,
    table: &shocklog_ingest::SignalTable,
    stats: &IngestStats,
    vehicle: &Vehicle,
    design: &Design,
) -> Result<Summary, AnalysisError> {
    analyse_channels(
        session,
        signals::build(table, vehicle)?,
        stats,
        vehicle,
        design,
    )
}

/// [`analyse`] taking the table: it is dropped once the channels are built, so a long
/// session does not hold its decoded log and its analysis channels at once.
pub fn analyse_owned(
    session: &str,
    table: shocklog_ingest::SignalTable,
    stats: &IngestStats,
    vehicle: &Vehicle,
    design: &Design,
) -> Result<Summary, AnalysisError> {
    let ch = signals::build_owned(table, vehicle)?;
    analyse_channels(session, ch, stats, vehicle, design)
}

/// Analyses channels already on the analysis clock.
pub fn analyse_channels(
    session: &str,
    ch: Channels,
    stats: &IngestStats,
    vehicle: &Vehicle,
    design: &Design,
) -> Result<Summary, AnalysisError> {
    summarise(session, &ch, stats, vehicle, design)
}

/// [`analyse_owned`] that also takes what the report draws from the channels
/// (decimated traces, roll scatter, the roll fit) before they are dropped.
pub fn analyse_owned_for_report(
    session: &str,
    table: shocklog_ingest::SignalTable,
    stats: &IngestStats,
    vehicle: &Vehicle,
    design: &Design,
) -> Result<(Summary, crate::traces::ReportSeries), AnalysisError> {
    let ch = signals::build_owned(table, vehicle)?;
    let summary = summarise(session, &ch, stats, vehicle, design)?;
    let series = crate::traces::from_channels(&ch, &summary.identification);
    Ok((summary, series))
}

fn summarise(
    session: &str,
    ch: &Channels,
    stats: &IngestStats,
    vehicle: &Vehicle,
    design: &Design,
) -> Result<Summary, AnalysisError> {
    let lateral = ch
        .slow
        .lateral_m_s2
        .as_deref()
        .ok_or(AnalysisError::NoLateral)?;
    // Conditions are labelled on the slow clock; their runs on the analysis clock.
    let slow_segments = conditions::segments(&ch.slow.labels);
    let segments: Vec<Segment> = slow_segments
        .iter()
        .map(|s| Segment {
            start: ch.slow_block(s.start).0,
            end: ch.slow_block(s.end - 1).1,
            condition: s.condition,
        })
        .collect();
    let mut warnings: Vec<String> = ch
        .quality
        .iter()
        .flat_map(|q| {
            q.warnings
                .iter()
                .map(move |w| format!("{} (`{}`): {w}", q.role, q.signal))
        })
        .collect();
    let conditions_present: Vec<Condition> = Condition::ALL
        .iter()
        .copied()
        .filter(|c| segments.iter().any(|s| s.condition == *c))
        .collect();
    let mut condition_list: Vec<(String, Option<Condition>)> = vec![("all".to_owned(), None)];
    condition_list.extend(
        conditions_present
            .iter()
            .map(|c| (c.as_str().to_owned(), Some(*c))),
    );

    let knee = vehicle.analysis.knee_mm_s.unwrap_or_else(|| {
        vehicle
            .front
            .corner
            .damper
            .velocities_m_s()
            .last()
            .copied()
            .unwrap_or(0.1)
            * 1000.0
    });
    let settings = |seed: u64| HistogramSettings {
        bin_mm_s: vehicle.analysis.bin_mm_s,
        range_mm_s: vehicle.analysis.range_mm_s,
        knee_mm_s: knee,
        rate_hz: ch.rate_hz,
        bootstrap_resamples: vehicle.analysis.bootstrap_resamples,
        block_samples: ((vehicle.analysis.bootstrap_block_s * ch.rate_hz).round() as usize).max(1),
        confidence: vehicle.analysis.confidence,
        seed,
    };
    let mut dampers: Vec<(String, &[f64])> = ch
        .corners
        .iter()
        .map(|c| (c.name.to_owned(), c.damper_velocity_mm_s.as_slice()))
        .collect();
    dampers.extend(ch.heave.iter().map(|h| {
        (
            format!("heave_{}", h.axle.as_str()),
            h.damper_velocity_mm_s.as_slice(),
        )
    }));
    // Each analysis sample's condition as its place in `condition_list` less one (the
    // histograms' label), or `UNLABELLED`.
    let labels = sample_labels(ch, &condition_list);
    // The histograms (one task per damper) and the effective damping with the click
    // tables (one task per axle) read the channels independently, on every core.
    let (by_damper, (effective, tables)) = rayon::join(
        || -> Vec<Vec<Option<Histogram>>> {
            dampers
                .par_iter()
                .enumerate()
                .map(|(d, (_, velocities))| {
                    let per_condition: Vec<HistogramSettings> = (0..condition_list.len())
                        .map(|k| settings(1 + (k * 16 + d) as u64))
                        .collect();
                    histogram::histograms_by_label(velocities, &labels, &per_condition)
                })
                .collect()
        },
        || effective_by_condition(ch, vehicle, design, &condition_list, &segments, &labels),
    );
    let mut histograms = Vec::new();
    for (k, (condition, _)) in condition_list.iter().enumerate() {
        for ((damper, _), per_condition) in dampers.iter().zip(&by_damper) {
            if let Some(Some(histogram)) = per_condition.get(k) {
                histograms.push(DamperHistogram {
                    damper: damper.clone(),
                    condition: condition.clone(),
                    histogram: histogram.clone(),
                });
            }
        }
    }
    // Roll from motion (on the slow clock): slalom when there is enough of it, else
    // every transient.
    let slalom_runs = condition_runs(&slow_segments, Some(Condition::Slalom), ch.slow.len);
    let slalom_s: f64 =
        slalom_runs.iter().map(|(a, b)| (b - a) as f64).sum::<f64>() / ch.slow.rate_hz;
    let (fit_runs, fit_source) = if slalom_s >= 5.0 {
        (slalom_runs, "slalom")
    } else {
        let runs: Vec<(usize, usize)> = slow_segments
            .iter()
            .filter(|s| {
                matches!(
                    s.condition,
                    Condition::CornerEntry
                        | Condition::CornerExit
                        | Condition::Slalom
                        | Condition::Apex
                )
            })
            .map(|s| (s.start, s.end))
            .collect();
        (runs, "corner entry, apex, exit and slalom")
    };
    let mut identification = BTreeMap::new();
    let mut roll_gradient = BTreeMap::new();
    let apex = condition_runs(&slow_segments, Some(Condition::Apex), ch.slow.len);
    for axle in [AxleId::Front, AxleId::Rear] {
        let name = axle.as_str();
        let roll_deg = ch.slow.roll_deg(axle);
        identification.insert(
            name,
            identify::identify_roll(
                roll_deg,
                lateral,
                &fit_runs,
                fit_source,
                &FitSettings::new(ch.slow.rate_hz),
            ),
        );
        let gradient = identify::steady_gradient(roll_deg, lateral, &apex, ch.slow.rate_hz).map(
            |(deg_per_g, samples)| RollGradient {
                deg_per_g,
                samples,
                source: "apex (steady cornering)",
            },
        );
        if gradient.is_none() {
            warnings.push(format!(
                "{name}: no steady cornering (apex) above 0.3 g; no measured roll gradient"
            ));
        }
        roll_gradient.insert(name, gradient);
    }

    let mut durations_s = BTreeMap::new();
    for segment in &segments {
        *durations_s.entry(segment.condition.as_str()).or_insert(0.0) +=
            (segment.end - segment.start) as f64 / ch.rate_hz;
    }
    let segments_out = segments
        .iter()
        .map(|s| SegmentOut {
            start_s: ch.time_s(s.start),
            end_s: ch.time_s(s.end),
            condition: s.condition,
        })
        .collect();
    let invalid_corner_samples = (0..ch.len)
        .filter(|&i| {
            ch.corners
                .iter()
                .any(|c| !c.damper_velocity_mm_s[i].is_finite())
        })
        .count();
    let unlabelled_samples = (0..ch.slow.len)
        .filter(|&j| ch.slow.labels.get(j).is_none_or(Option::is_none))
        .map(|j| {
            let (a, b) = ch.slow_block(j);
            b - a
        })
        .sum();
    let targets = Targets {
        damping_ratio_min: vehicle.targets.damping_ratio_min,
        damping_ratio_max: vehicle.targets.damping_ratio_max,
        roll_gradient_deg_per_g: vehicle.targets.roll_gradient_deg_per_g,
    };
    let verdicts = verdicts(vehicle, &effective, &identification, &roll_gradient);
    let mut clicks = BTreeMap::new();
    for (id, axle) in vehicle.axles() {
        clicks.insert(
            id.as_str(),
            AxleClicks {
                corner: axle.corner.clicks,
                heave: axle.heave_damper.as_ref().map(|h| h.clicks),
            },
        );
    }
    let suggestions: Vec<suggest::Suggestion> = tables
        .iter()
        .filter_map(|table| Some((table, *clicks.get(table.axle.as_str())?)))
        .flat_map(|(table, current)| suggest::suggest(table, vehicle, current))
        .collect();
    Ok(Summary {
        schema: SCHEMA,
        session: session.to_owned(),
        log: stats.source.clone(),
        log_format: stats.format.map(|f| f.as_str()),
        vehicle: vehicle.name.clone(),
        start_s: ch.time_s(0),
        duration_s: ch.len as f64 / ch.rate_hz,
        rate_hz: ch.rate_hz,
        clicks,
        filter: ch.filter.clone(),
        channels: ch.quality.clone(),
        data_lost: DataLost {
            unreadable_lines: stats.unreadable_lines(),
            malformed_lines: stats.malformed_lines,
            malformed_examples: stats.malformed_examples.clone(),
            unknown_id_frames: stats.unknown_id_frames,
            error_frames: stats.error_frames,
            dropped_frames: stats.dropped_frames,
            short_frame_signals: stats.short_frame_signals,
            invalid_corner_samples,
            unlabelled_samples,
        },
        conditions: Conditions {
            source: ch.slow.condition_source.clone(),
            segments: segments_out,
            durations_s,
        },
        histograms,
        effective,
        identification,
        roll_gradient,
        targets,
        verdicts,
        suggestions,
        warnings,
    })
}

/// One analysis-clock sample of an axle as the mode formulas see it (m/s, rad/s).
#[derive(Clone, Copy, Debug)]
pub(crate) struct AxleSample {
    pub index: usize,
    pub damper_left_m_s: f64,
    pub damper_right_m_s: f64,
    /// Wheel over damper velocity at this sample (a motion-ratio table), the static ratio
    /// where the damper stands still.
    pub motion_ratio_left: f64,
    pub motion_ratio_right: f64,
    /// Suspension roll rate `(v_wl - v_wr)/T`.
    pub roll_rate_rad_s: f64,
    /// Heave velocity `(v_wl + v_wr)/2`.
    pub heave_velocity_m_s: f64,
    /// The heave damper's velocity where one is fitted and its pot is valid.
    pub heave_damper_m_s: Option<f64>,
    /// False where the axle has a heave damper without a valid pot value: the heave mode
    /// cannot be computed there (roll still can: the heave damper does not move in roll).
    pub heave_valid: bool,
}

/// Calls `f` for every sample of `runs` where both corner dampers of the axle are valid:
/// the kinematics the effective damping and the click search share.
pub(crate) fn axle_samples(
    ch: &Channels,
    vehicle: &Vehicle,
    id: AxleId,
    runs: &[(usize, usize)],
    mut f: impl FnMut(&AxleSample),
) {
    let axle = vehicle.axle(id);
    let track = axle.track_m;
    let (l, r) = ch.axle_corners(id);
    let heave = ch.heave.iter().find(|h| h.axle == id);
    let has_heave_damper = axle.heave_damper.is_some();
    for &(a, b) in runs {
        for i in a..b {
            let (vl, vr) = (
                l.damper_velocity_mm_s[i] * 1e-3,
                r.damper_velocity_mm_s[i] * 1e-3,
            );
            if !(vl.is_finite() && vr.is_finite()) {
                continue;
            }
            let (mr_l, mr_r) = (l.motion_ratio_at(i), r.motion_ratio_at(i));
            let (vwl, vwr) = (vl * mr_l, vr * mr_r);
            let heave_damper_m_s = if has_heave_damper {
                heave
                    .map(|series| series.damper_velocity_mm_s[i] * 1e-3)
                    .filter(|v| v.is_finite())
            } else {
                None
            };
            f(&AxleSample {
                index: i,
                damper_left_m_s: vl,
                damper_right_m_s: vr,
                motion_ratio_left: mr_l,
                motion_ratio_right: mr_r,
                roll_rate_rad_s: (vwl - vwr) / track,
                heave_velocity_m_s: 0.5 * (vwl + vwr),
                heave_damper_m_s,
                heave_valid: !has_heave_damper || heave_damper_m_s.is_some(),
            });
        }
    }
}

/// What one axle gives one condition.
struct EffectiveParts {
    corners: [(&'static str, ByDirection); 2],
    heave_damper: Option<ByDirection>,
    modes: ModeEffective,
}

/// The accumulators of one axle for one condition.
struct AxleAccumulators {
    left: DirectionAccumulators,
    right: DirectionAccumulators,
    heave_damper: DirectionAccumulators,
    heave: DirectionAccumulators,
    roll: DirectionAccumulators,
    heave_blocks: BlockAccumulators,
    roll_blocks: BlockAccumulators,
}

impl AxleAccumulators {
    /// The sums of all of `parts` (each holding other samples).
    fn merged(parts: &[AxleAccumulators]) -> AxleAccumulators {
        let mut out = AxleAccumulators {
            left: DirectionAccumulators::default(),
            right: DirectionAccumulators::default(),
            heave_damper: DirectionAccumulators::default(),
            heave: DirectionAccumulators::default(),
            roll: DirectionAccumulators::default(),
            heave_blocks: BlockAccumulators::merged(parts.iter().map(|p| &p.heave_blocks)),
            roll_blocks: BlockAccumulators::merged(parts.iter().map(|p| &p.roll_blocks)),
        };
        for p in parts {
            out.left.merge(&p.left);
            out.right.merge(&p.right);
            out.heave_damper.merge(&p.heave_damper);
            out.heave.merge(&p.heave);
            out.roll.merge(&p.roll);
        }
        out
    }
}

/// Effective damping for every condition of `conditions` (`None`: all samples), in one
/// pass over each axle's samples: a sample adds to its own condition (or to an
/// unlabelled slot), `all` is their sum taken after the pass, and every sample adds to
/// the axle's click table (of all samples), returned beside.
fn effective_by_condition(
    ch: &Channels,
    vehicle: &Vehicle,
    design: &Design,
    conditions: &[(String, Option<Condition>)],
    segments: &[Segment],
    labels: &[u8],
) -> (Vec<ConditionEffective>, Vec<suggest::AxleClickTable>) {
    let block_samples = ((vehicle.analysis.bootstrap_block_s * ch.rate_hz).round() as usize).max(1);
    // Slot of each condition in `conditions` (`all` is the slot of `None`); a sample's
    // own is its label plus one.
    let all_slot = conditions.iter().position(|(_, k)| k.is_none());
    let mut out: Vec<ConditionEffective> = conditions
        .iter()
        .map(|(name, condition)| ConditionEffective {
            condition: name.clone(),
            duration_s: condition_runs(segments, *condition, ch.len)
                .iter()
                .map(|(a, b)| b - a)
                .sum::<usize>() as f64
                / ch.rate_hz,
            corners: BTreeMap::new(),
            heave_dampers: BTreeMap::new(),
            axles: BTreeMap::new(),
        })
        .collect();
    let axles = design.axles.iter();
    let per_axle: Vec<(Vec<(AxleId, EffectiveParts)>, suggest::AxleClickTable)> = axles
        .par_iter()
        .map(|&(id, axle_design)| {
            let axle = vehicle.axle(id);
            let cc = axle_design.critical_damping_ns_per_m;
            let mr = axle.corner.damper_motion_ratio.static_ratio();
            let track = axle.track_m;
            let (l, r) = ch.axle_corners(id);
            let heave = ch.heave.iter().find(|h| h.axle == id);
            let heave_damper = axle.heave_damper.as_ref();
            // One per condition, then one for the samples without a condition.
            let unlabelled = conditions.len();
            let mut acc: Vec<AxleAccumulators> = (0..=conditions.len())
                .map(|_| AxleAccumulators {
                    left: DirectionAccumulators::default(),
                    right: DirectionAccumulators::default(),
                    heave_damper: DirectionAccumulators::default(),
                    heave: DirectionAccumulators::default(),
                    roll: DirectionAccumulators::default(),
                    heave_blocks: BlockAccumulators::new(block_samples),
                    roll_blocks: BlockAccumulators::new(block_samples),
                })
                .collect();
            // The click search's table (of all samples) fills in the same pass.
            let mut table = suggest::AxleClickTable::new(ch, vehicle, design, id);
            let corner_model = axle.corner.damper.as_ref();
            axle_samples(ch, vehicle, id, &[(0, ch.len)], |s| {
                let (vl, vr) = (s.damper_left_m_s, s.damper_right_m_s);
                let (at_l, at_r) = (
                    DamperAt::new(corner_model, vl),
                    DamperAt::new(corner_model, vr),
                );
                let (fl, out_l) = at_l.force(corner_model, axle.corner.clicks);
                let (fr, out_r) = at_r.force(corner_model, axle.corner.clicks);
                let (mr_l, mr_r) = (s.motion_ratio_left, s.motion_ratio_right);
                // Roll: the heave damper does not move in pure roll and is not part of it.
                let moment = (fl / mr_l - fr / mr_r) * track / 2.0;
                // Heave: with the heave damper's force at the wheel (F3/MR3) where fitted;
                // a sample without a valid heave pot cannot give the heave mode.
                let (mut third, mut at_3) = (None, None);
                if let (Some(hd), Some(v3)) = (heave_damper, s.heave_damper_m_s) {
                    let at = DamperAt::new(&hd.damper, v3);
                    let (f3, outside) = at.force(&hd.damper, hd.clicks);
                    third = Some((f3, v3, outside, f3 / hd.motion_ratio.static_ratio()));
                    at_3 = Some(at);
                }
                let with_third = table.with_heave_damper;
                table.add(s, &at_l, &at_r, at_3.as_ref().filter(|_| with_third));
                // Each sample adds to its own condition only (or the unlabelled slot
                // past the conditions); `all` is their sum, taken after the pass.
                let slot = labels
                    .get(s.index)
                    .map(|&l| usize::from(l) + 1)
                    .filter(|&k| k < conditions.len() && Some(k) != all_slot)
                    .unwrap_or(unlabelled);
                let a = &mut acc[slot];
                a.left.add(fl, vl, out_l);
                a.right.add(fr, vr, out_r);
                a.roll.add(moment, s.roll_rate_rad_s, out_l || out_r);
                a.roll_blocks.add(s.index, moment, s.roll_rate_rad_s);
                if !s.heave_valid {
                    return;
                }
                let (mut f3_wheel, mut out_3) = (0.0, false);
                if let Some((f3, v3, outside, at_wheel)) = third {
                    a.heave_damper.add(f3, v3, outside);
                    f3_wheel = at_wheel;
                    out_3 = outside;
                }
                let force = fl / mr_l + fr / mr_r + f3_wheel;
                a.heave
                    .add(force, s.heave_velocity_m_s, out_l || out_r || out_3);
                a.heave_blocks.add(s.index, force, s.heave_velocity_m_s);
            });
            if let Some(all) = all_slot {
                let merged = AxleAccumulators::merged(&acc);
                acc[all] = merged;
            }
            acc.truncate(conditions.len());
            let corner_critical = mr * mr * cc;
            let confidence = vehicle.analysis.confidence;
            let resamples = vehicle.analysis.bootstrap_resamples;
            let roll_critical = axle_design.critical_roll_damping_nms_per_rad;
            let parts = acc
                .iter()
                .enumerate()
                .map(|(k, a)| {
                    let axle_seed = (1 + k as u64).wrapping_mul(4) + id as u64 * 2;
                    let heave_damper_ratio = heave_damper.filter(|_| heave.is_some()).map(|hd| {
                        let mr3 = hd.motion_ratio.static_ratio();
                        a.heave_damper.finish(mr3 * mr3 * cc)
                    });
                    (
                        id,
                        EffectiveParts {
                            corners: [
                                (l.name, a.left.finish(corner_critical)),
                                (r.name, a.right.finish(corner_critical)),
                            ],
                            heave_damper: heave_damper_ratio,
                            modes: ModeEffective {
                                heave: a.heave.finish(2.0 * cc),
                                roll: a.roll.finish(roll_critical),
                                heave_critical: 2.0 * cc,
                                roll_critical,
                                roll_motion_ratio: mr,
                                roll_motion_ratio_source: "corner damper motion ratio (physical)",
                                intervals: ModeIntervals {
                                    heave: a.heave_blocks.zeta_intervals(
                                        2.0 * cc,
                                        resamples,
                                        confidence,
                                        axle_seed,
                                    ),
                                    roll: a.roll_blocks.zeta_intervals(
                                        roll_critical,
                                        resamples,
                                        confidence,
                                        axle_seed + 1,
                                    ),
                                },
                            },
                        },
                    )
                })
                .collect();
            (parts, table)
        })
        .collect();
    let mut tables = Vec::new();
    for (parts, table) in per_axle {
        tables.push(table);
        for (effective, (id, part)) in out.iter_mut().zip(parts) {
            for (name, ratio) in part.corners {
                effective.corners.insert(name, ratio);
            }
            if let Some(ratio) = part.heave_damper {
                effective.heave_dampers.insert(id.as_str(), ratio);
            }
            effective.axles.insert(id.as_str(), part.modes);
        }
    }
    (out, tables)
}

fn verdict_line(vehicle: &Vehicle, figure: String, value: f64) -> VerdictLine {
    let t = &vehicle.targets;
    let verdict = t.verdict(value);
    let by = t.distance(value);
    let words = match verdict {
        Verdict::Inside => "on target".to_owned(),
        Verdict::Above => format!("over-damped by {by:.2}"),
        Verdict::Below => format!("under-damped by {by:.2}"),
        Verdict::Unknown => "could not be computed".to_owned(),
    };
    VerdictLine {
        text: format!(
            "{figure} {value:.2}, target {:.2}-{:.2}: {words}",
            t.damping_ratio_min, t.damping_ratio_max
        ),
        figure,
        value,
        target: format!("{:.2}-{:.2}", t.damping_ratio_min, t.damping_ratio_max),
        verdict,
        by,
    }
}

fn verdicts(
    vehicle: &Vehicle,
    effective: &[ConditionEffective],
    identification: &BTreeMap<&'static str, RollIdentification>,
    roll_gradient: &BTreeMap<&'static str, Option<RollGradient>>,
) -> Vec<VerdictLine> {
    let mut lines = Vec::new();
    let Some(all) = effective.iter().find(|e| e.condition == "all") else {
        return lines;
    };
    for (axle, modes) in &all.axles {
        for (mode, by_direction) in [("ride (heave)", &modes.heave), ("roll", &modes.roll)] {
            for (direction, value) in [
                ("compression", by_direction.compression),
                ("rebound", by_direction.rebound),
            ] {
                if let Some(value) = value {
                    lines.push(verdict_line(
                        vehicle,
                        format!("{axle} {mode} damping, {direction}"),
                        value.zeta,
                    ));
                }
            }
        }
    }
    for (axle, fit) in identification {
        if let Some(zeta) = fit.zeta.filter(|_| fit.status == "identified") {
            lines.push(verdict_line(
                vehicle,
                format!("{axle} roll damping identified from motion"),
                zeta,
            ));
        }
    }
    for (axle, gradient) in roll_gradient {
        if let Some(g) = gradient {
            let target = vehicle.targets.roll_gradient_deg_per_g;
            let (verdict, by) = if g.deg_per_g > target {
                (Verdict::Above, g.deg_per_g - target)
            } else {
                (Verdict::Inside, 0.0)
            };
            lines.push(VerdictLine {
                figure: format!("{axle} suspension roll gradient"),
                value: g.deg_per_g,
                target: format!("<= {target:.2} deg/g"),
                verdict,
                by,
                text: format!(
                    "{axle} suspension roll gradient {:.2} deg/g, target {target:.2} deg/g: {}",
                    g.deg_per_g,
                    if by > 0.0 {
                        format!("too soft in roll by {by:.2} deg/g")
                    } else {
                        "within target".to_owned()
                    }
                ),
            });
        }
    }
    lines
}
