//! The damper analysis of one session: conditions, velocity histograms per damper and
//! condition, effective ride and roll damping against the targets, roll identification
//! from motion, all gathered in a [`Summary`] (schema: `docs/analysis.md`).

pub mod effective;
pub mod histogram;
pub mod identify;
pub mod suggest;

use crate::conditions::{self, Condition, Segment};
use crate::ingest::IngestStats;
use crate::signals::{self, ChannelQuality, Channels, FilterReport};
use crate::vehicle::damper::Clicks;
use crate::vehicle::design::Design;
use crate::vehicle::{AxleId, Vehicle, Verdict};
use effective::{
    damper_force, BlockAccumulators, ByDirection, DirectionAccumulators, DirectionIntervals,
};
use histogram::{Histogram, HistogramSettings};
use identify::{FitSettings, RollIdentification};
use serde::Serialize;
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
    table: &crate::ingest::SignalTable,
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
    table: crate::ingest::SignalTable,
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
    table: crate::ingest::SignalTable,
    stats: &IngestStats,
    vehicle: &Vehicle,
    design: &Design,
) -> Result<(Summary, crate::report::series::ReportSeries), AnalysisError> {
    let ch = signals::build_owned(table, vehicle)?;
    let summary = summarise(session, &ch, stats, vehicle, design)?;
    let series = crate::report::series::from_channels(&ch, &summary.identification);
    Ok((summary, series))
}

fn summarise(
    session: &str,
    ch: &Channels,
    stats: &IngestStats,
    vehicle: &Vehicle,
    design: &Design,
) -> Result<Summary, AnalysisError> {
    let lateral = ch.lateral_m_s2.as_deref().ok_or(AnalysisError::NoLateral)?;
    let driver = conditions::Driver {
        longitudinal_m_s2: ch.longitudinal_m_s2.as_deref(),
        brake_bar: ch.brake_bar.as_deref(),
        speed_kmh: ch.speed_kmh.as_deref(),
        steering_deg: ch.steering_deg.as_deref(),
    };
    let labels = conditions::classify(lateral, driver, ch.rate_hz, &vehicle.analysis.conditions);
    let segments = conditions::segments(&labels);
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
    let mut histograms = Vec::new();
    for (k, (name, condition)) in condition_list.iter().enumerate() {
        let runs = condition_runs(&segments, *condition, ch.len);
        for (d, (damper, velocities)) in dampers.iter().enumerate() {
            if let Some(histogram) =
                histogram::histogram(velocities, &runs, &settings(1 + (k * 16 + d) as u64))
            {
                histograms.push(DamperHistogram {
                    damper: damper.clone(),
                    condition: name.clone(),
                    histogram,
                });
            }
        }
    }
    let effective: Vec<ConditionEffective> = condition_list
        .iter()
        .enumerate()
        .map(|(k, (name, condition))| {
            effective_for(
                ch,
                vehicle,
                design,
                name,
                &condition_runs(&segments, *condition, ch.len),
                1 + k as u64,
            )
        })
        .collect();

    // Roll from motion: slalom when there is enough of it, else every transient.
    let slalom_runs = condition_runs(&segments, Some(Condition::Slalom), ch.len);
    let slalom_s: f64 = slalom_runs.iter().map(|(a, b)| (b - a) as f64).sum::<f64>() / ch.rate_hz;
    let (fit_runs, fit_source) = if slalom_s >= 5.0 {
        (slalom_runs, "slalom")
    } else {
        let runs: Vec<(usize, usize)> = segments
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
    for modes in &ch.modes {
        let name = modes.axle.as_str();
        identification.insert(
            name,
            identify::identify_roll(
                &modes.roll_deg,
                lateral,
                &fit_runs,
                fit_source,
                &FitSettings::new(ch.rate_hz),
            ),
        );
        let apex = condition_runs(&segments, Some(Condition::Apex), ch.len);
        let gradient = identify::steady_gradient(&modes.roll_deg, lateral, &apex).map(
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
    let unlabelled_samples = labels.iter().filter(|l| l.is_none()).count();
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
    let all_runs = [(0, ch.len)];
    let suggestions: Vec<suggest::Suggestion> = [AxleId::Front, AxleId::Rear]
        .into_iter()
        .filter_map(|id| Some((id, *clicks.get(id.as_str())?)))
        .flat_map(|(id, current)| {
            let table = suggest::AxleClickTable::build(ch, vehicle, design, id, &all_runs);
            suggest::suggest(&table, vehicle, current)
        })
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
            source: condition_source(ch),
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

fn condition_source(ch: &Channels) -> String {
    let mut used = vec!["lateral acceleration"];
    for (present, name) in [
        (ch.longitudinal_m_s2.is_some(), "longitudinal acceleration"),
        (ch.brake_bar.is_some(), "brake pressure"),
        (ch.speed_kmh.is_some(), "speed"),
        (ch.steering_deg.is_some(), "steering"),
    ] {
        if present {
            used.push(name);
        }
    }
    used.join(", ")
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
    let mr = axle.corner.damper_motion_ratio.static_ratio();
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
            let (vwl, vwr) = (
                l.wheel_velocity_mm_s[i] * 1e-3,
                r.wheel_velocity_mm_s[i] * 1e-3,
            );
            let ratio = |vw: f64, vd: f64| if vd != 0.0 { vw / vd } else { mr };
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
                motion_ratio_left: ratio(vwl, vl),
                motion_ratio_right: ratio(vwr, vr),
                roll_rate_rad_s: (vwl - vwr) / track,
                heave_velocity_m_s: 0.5 * (vwl + vwr),
                heave_damper_m_s,
                heave_valid: !has_heave_damper || heave_damper_m_s.is_some(),
            });
        }
    }
}

fn effective_for(
    ch: &Channels,
    vehicle: &Vehicle,
    design: &Design,
    name: &str,
    runs: &[(usize, usize)],
    seed: u64,
) -> ConditionEffective {
    let samples: usize = runs.iter().map(|(a, b)| b - a).sum();
    let block_samples = ((vehicle.analysis.bootstrap_block_s * ch.rate_hz).round() as usize).max(1);
    let mut corners = BTreeMap::new();
    let mut heave_dampers = BTreeMap::new();
    let mut axles = BTreeMap::new();
    for (id, axle_design) in design.axles.iter() {
        let axle = vehicle.axle(id);
        let cc = axle_design.critical_damping_ns_per_m;
        let mr = axle.corner.damper_motion_ratio.static_ratio();
        let track = axle.track_m;
        let (l, r) = ch.axle_corners(id);
        let heave = ch.heave.iter().find(|h| h.axle == id);
        let heave_damper = axle.heave_damper.as_ref();
        let mut acc_l = DirectionAccumulators::default();
        let mut acc_r = DirectionAccumulators::default();
        let mut acc_3 = DirectionAccumulators::default();
        let mut acc_heave = DirectionAccumulators::default();
        let mut acc_roll = DirectionAccumulators::default();
        let mut blocks_heave = BlockAccumulators::new(block_samples);
        let mut blocks_roll = BlockAccumulators::new(block_samples);
        axle_samples(ch, vehicle, id, runs, |s| {
            let (vl, vr) = (s.damper_left_m_s, s.damper_right_m_s);
            let (fl, out_l) = damper_force(&axle.corner.damper, axle.corner.clicks, vl);
            let (fr, out_r) = damper_force(&axle.corner.damper, axle.corner.clicks, vr);
            acc_l.add(fl, vl, out_l);
            acc_r.add(fr, vr, out_r);
            let (mr_l, mr_r) = (s.motion_ratio_left, s.motion_ratio_right);
            // Roll: the heave damper does not move in pure roll and is not part of it.
            let moment = (fl / mr_l - fr / mr_r) * track / 2.0;
            acc_roll.add(moment, s.roll_rate_rad_s, out_l || out_r);
            blocks_roll.add(s.index, moment, s.roll_rate_rad_s);
            // Heave: with the heave damper's force at the wheel (F3/MR3) where fitted;
            // a sample without a valid heave pot cannot give the heave mode.
            if !s.heave_valid {
                return;
            }
            let (mut f3_wheel, mut out_3) = (0.0, false);
            if let (Some(hd), Some(v3)) = (heave_damper, s.heave_damper_m_s) {
                let (f3, outside) = damper_force(&hd.damper, hd.clicks, v3);
                acc_3.add(f3, v3, outside);
                f3_wheel = f3 / hd.motion_ratio.static_ratio();
                out_3 = outside;
            }
            let force = fl / mr_l + fr / mr_r + f3_wheel;
            acc_heave.add(force, s.heave_velocity_m_s, out_l || out_r || out_3);
            blocks_heave.add(s.index, force, s.heave_velocity_m_s);
        });
        let corner_critical = mr * mr * cc;
        corners.insert(l.name, acc_l.finish(corner_critical));
        corners.insert(r.name, acc_r.finish(corner_critical));
        if let Some(hd) = heave_damper.filter(|_| heave.is_some()) {
            let mr3 = hd.motion_ratio.static_ratio();
            heave_dampers.insert(id.as_str(), acc_3.finish(mr3 * mr3 * cc));
        }
        let confidence = vehicle.analysis.confidence;
        let resamples = vehicle.analysis.bootstrap_resamples;
        let roll_critical = axle_design.critical_roll_damping_nms_per_rad;
        let axle_seed = seed.wrapping_mul(4) + id as u64 * 2;
        axles.insert(
            id.as_str(),
            ModeEffective {
                heave: acc_heave.finish(2.0 * cc),
                roll: acc_roll.finish(roll_critical),
                heave_critical: 2.0 * cc,
                roll_critical,
                roll_motion_ratio: mr,
                roll_motion_ratio_source: "corner damper motion ratio (physical)",
                intervals: ModeIntervals {
                    heave: blocks_heave.zeta_intervals(2.0 * cc, resamples, confidence, axle_seed),
                    roll: blocks_roll.zeta_intervals(
                        roll_critical,
                        resamples,
                        confidence,
                        axle_seed + 1,
                    ),
                },
            },
        );
    }
    ConditionEffective {
        condition: name.to_owned(),
        duration_s: samples as f64 / ch.rate_hz,
        corners,
        heave_dampers,
        axles,
    }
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
