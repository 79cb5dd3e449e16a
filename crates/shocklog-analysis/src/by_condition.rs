//! Effective damping of every condition in one pass per axle: each sample adds to its
//! own condition's accumulators (and, unless standing, to the click search's table),
//! `all` is their sum less standing (pot noise at rest is no damper motion: a parked car
//! would otherwise pass the evidence rule on its noise).

use crate::conditions::{Condition, ConditionKey, Segment};
use crate::effective::{
    BlockAccumulators, ByDirection, DamperAt, DirectionAccumulators, TableSpan,
};
use crate::histogram::Bootstrap;
use crate::kinematics::axle_samples;
use crate::segments::{condition_runs, label_outside_all};
use crate::signals::Channels;
use crate::suggest;
use crate::summary::{ConditionEffective, ModeEffective, ModeIntervals};
use rayon::prelude::*;
use shocklog_vehicle::design::Design;
use shocklog_vehicle::{AxleId, CornerId, PerAxle, PerCorner, Vehicle};
use std::collections::BTreeMap;

/// What one axle gives one condition.
struct EffectiveParts {
    /// Left, right.
    corners: [ByDirection; 2],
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
    fn merged(parts: &[&AxleAccumulators]) -> AxleAccumulators {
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
/// unlabelled slot), `all` is their sum less standing taken after the pass, and every
/// sample of `all` adds to the axle's click table, returned beside.
pub(crate) fn effective_by_condition(
    ch: &Channels,
    vehicle: &Vehicle,
    bootstrap: &Bootstrap,
    design: &Design,
    conditions: &[ConditionKey],
    segments: &[Segment],
    labels: &[u8],
) -> (Vec<ConditionEffective>, Vec<suggest::AxleClickTable>) {
    let block_samples = ((bootstrap.block_s * ch.rate_hz).round() as usize).max(1);
    // Slot of each condition in `conditions` (`all` is the slot of `None`); a sample's
    // own is its label plus one.
    let all_slot = conditions.iter().position(|k| *k == ConditionKey::All);
    // Standing's slot, left out of `all` and of the click table.
    let standing_slot = label_outside_all(conditions).map(|l| usize::from(l) + 1);
    let samples_of = |condition: Option<Condition>| {
        condition_runs(segments, condition, ch.len)
            .iter()
            .map(|(a, b)| b - a)
            .sum::<usize>()
    };
    let standing_samples = if standing_slot.is_some() {
        samples_of(Some(Condition::Standing))
    } else {
        0
    };
    let mut durations: Vec<(ConditionKey, f64)> = conditions
        .iter()
        .map(|&key| {
            let mut samples = samples_of(key.condition());
            if key == ConditionKey::All {
                samples = samples.saturating_sub(standing_samples);
            }
            (key, samples as f64 / ch.rate_hz)
        })
        .collect();
    let axles: Vec<_> = design.axles.iter().collect();
    let per_axle: Vec<(Vec<(AxleId, EffectiveParts)>, suggest::AxleClickTable)> = axles
        .par_iter()
        .map(|&(id, axle_design)| {
            let axle = vehicle.axle(id);
            let cc = axle_design.critical_damping_ns_per_m;
            let mr = axle.corner.damper_motion_ratio.static_ratio();
            let track = axle.track_m;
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
                    let at_wheel = f3 / hd.motion_ratio.static_ratio();
                    third = Some((f3, v3, at.span(), outside, at_wheel));
                    at_3 = Some(at);
                }
                // Each sample adds to its own condition only (or the unlabelled slot
                // past the conditions); `all` is their sum less standing, taken after
                // the pass.
                let slot = labels
                    .get(s.index)
                    .map(|&l| usize::from(l) + 1)
                    .filter(|&k| k < conditions.len() && Some(k) != all_slot)
                    .unwrap_or(unlabelled);
                if Some(slot) != standing_slot {
                    let with_third = table.with_heave_damper;
                    table.add(s, &at_l, &at_r, at_3.as_ref().filter(|_| with_third));
                }
                let a = &mut acc[slot];
                a.left.add(fl, vl, at_l.span());
                a.right.add(fr, vr, at_r.span());
                let roll_span = TableSpan::above_if(out_l || out_r);
                a.roll.add(moment, s.roll_rate_rad_s, roll_span);
                a.roll_blocks.add(s.index, moment, s.roll_rate_rad_s);
                if !s.heave_valid {
                    return;
                }
                let (mut f3_wheel, mut out_3) = (0.0, false);
                if let Some((f3, v3, span, outside, at_wheel)) = third {
                    a.heave_damper.add(f3, v3, span);
                    f3_wheel = at_wheel;
                    out_3 = outside;
                }
                let force = fl / mr_l + fr / mr_r + f3_wheel;
                let heave_span = TableSpan::above_if(out_l || out_r || out_3);
                a.heave.add(force, s.heave_velocity_m_s, heave_span);
                a.heave_blocks.add(s.index, force, s.heave_velocity_m_s);
            });
            if let Some(all) = all_slot {
                let moving: Vec<&AxleAccumulators> = acc
                    .iter()
                    .enumerate()
                    .filter(|(k, _)| Some(*k) != standing_slot)
                    .map(|(_, a)| a)
                    .collect();
                let merged = AxleAccumulators::merged(&moving);
                acc[all] = merged;
            }
            acc.truncate(conditions.len());
            let corner_critical = mr * mr * cc;
            let confidence = bootstrap.confidence;
            let resamples = bootstrap.resamples;
            let roll_critical = axle_design.critical_roll_damping_nms_per_rad;
            let parts = acc
                .iter()
                .enumerate()
                .map(|(k, a)| {
                    let axle_seed = (1 + k as u64).wrapping_mul(4) + id as u64 * 2;
                    let heave_damper_ratio = heave_damper.filter(|_| heave.is_some()).map(|hd| {
                        let mr3 = hd.motion_ratio.static_ratio();
                        a.heave_damper.finish_damper(mr3 * mr3 * cc, &hd.damper)
                    });
                    (
                        id,
                        EffectiveParts {
                            corners: [
                                a.left.finish_damper(corner_critical, corner_model),
                                a.right.finish_damper(corner_critical, corner_model),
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
    let mut by_axle = Vec::new();
    for (parts, table) in per_axle {
        tables.push(table);
        by_axle.push(parts);
    }
    // One condition's figures from both axles' parts (front first, as `design.axles`).
    let mut rear_parts = by_axle.pop().unwrap_or_default().into_iter();
    let mut front_parts = by_axle.pop().unwrap_or_default().into_iter();
    let out = durations
        .drain(..)
        .filter_map(|(condition, duration_s)| {
            let (_, front) = front_parts.next()?;
            let (_, rear) = rear_parts.next()?;
            let mut corners = PerCorner::default();
            let mut heave_dampers = BTreeMap::new();
            for (id, part) in [(AxleId::Front, &front), (AxleId::Rear, &rear)] {
                for (corner, ratio) in CornerId::of_axle(id).into_iter().zip(part.corners) {
                    corners[corner] = ratio;
                }
                if let Some(ratio) = part.heave_damper {
                    heave_dampers.insert(id, ratio);
                }
            }
            Some(ConditionEffective {
                condition,
                duration_s,
                corners,
                heave_dampers,
                axles: PerAxle {
                    front: front.modes,
                    rear: rear.modes,
                },
            })
        })
        .collect();
    (out, tables)
}
