//! One session's summary: histograms and effective damping per condition, roll from
//! motion, verdicts and click suggestions.

use crate::by_condition::effective_by_condition;
use crate::conditions::{self, Condition, ConditionKey, Labels, Segment};
use crate::effective::BELOW_TABLE_WARN_ENERGY_SHARE;
use crate::histogram::{self, Histogram, HistogramSettings};
use crate::identify::{self, FitSettings};
use crate::segments::{label_outside_all, sample_labels};
use crate::settings::Settings;
use crate::signals::Channels;
use crate::suggest;
use crate::summary::*;
use crate::verdicts::{damping_evidenced, roll_split, suspension_roll_target, verdicts};
use crate::{AnalysisError, SessionInfo};
use rayon::prelude::*;
use shocklog_ingest::frame::format_key;
use shocklog_ingest::{IngestStats, MISSING_WARN_SHARE};
use shocklog_vehicle::design::Design;
use shocklog_vehicle::{AxleId, PerAxle, Vehicle};
use std::collections::BTreeMap;

/// Frames missing per decoded message, with a warning for each over
/// [`MISSING_WARN_SHARE`].
fn messages_lost(stats: &IngestStats, warnings: &mut Vec<String>) -> Vec<MessageLoss> {
    let mut out = Vec::new();
    for (&key, id) in stats.per_id.iter().filter(|(_, id)| id.decoded) {
        let loss = MessageLoss {
            id: format_key(key),
            name: id.name.clone(),
            expected_period_ms: id.expected_period_ns.map(|p| p * 1e-6),
            frames_seen: id.count,
            frames_missing: id.missing_frames,
            missing_percent: 100.0 * id.missing_share(),
        };
        if id.missing_share() > MISSING_WARN_SHARE {
            warnings.push(format!(
                "message `{}` ({}): {} frames missing of {} expected ({:.2} %) from its {:.3} ms period; \
                 a signal of it is interpolated across gaps of up to five periods and left out across longer ones",
                loss.name.as_deref().unwrap_or("?"),
                loss.id,
                loss.frames_missing,
                loss.frames_seen + loss.frames_missing,
                loss.missing_percent,
                loss.expected_period_ms.unwrap_or(f64::NAN),
            ));
        }
        out.push(loss);
    }
    out
}

/// One warning naming every damper (corner and heave) whose damping energy in `all` comes
/// mostly from below its dyno table's first velocity, with its shares; `None` when none
/// does.
fn below_table_warning(effective: &[ConditionEffective]) -> Option<String> {
    let all = effective
        .iter()
        .find(|e| e.condition == ConditionKey::All)?;
    let corners = all
        .corners
        .iter()
        .map(|(corner, d)| (corner.as_str().to_owned(), d));
    let heave = all
        .heave_dampers
        .iter()
        .map(|(axle, d)| (format!("heave_{}", axle.as_str()), d));
    let dampers: Vec<String> = corners
        .chain(heave)
        .filter_map(|(name, d)| {
            let share = d.both?.below_table_share?;
            (share.energy > BELOW_TABLE_WARN_ENERGY_SHARE).then(|| {
                format!(
                    "`{name}` {:.0} % of samples, {:.0} % of energy below {:.0} mm/s",
                    100.0 * share.samples,
                    100.0 * share.energy,
                    share.first_velocity_mm_s
                )
            })
        })
        .collect();
    (!dampers.is_empty()).then(|| {
        format!(
            "most of the damping energy (sum F v, condition `all`) comes from below the first dyno \
             velocity, where the force is interpolated linearly to the origin, not measured: {}; \
             hint: have the dampers measured at low velocity (e.g. 5, 10, 15 mm/s), docs/analysis.md",
            dampers.join("; ")
        )
    })
}

/// The summary of one session from its channels and labels.
pub(crate) fn summarise(
    session: &SessionInfo<'_>,
    ch: &Channels,
    labels: &Labels,
    vehicle: &Vehicle,
    settings: &Settings,
    design: &Design,
) -> Result<Summary, AnalysisError> {
    let stats = session.ingest;
    let lateral = ch
        .slow
        .lateral_m_s2
        .as_deref()
        .ok_or(AnalysisError::NoLateral)?;
    // Conditions are labelled on the slow clock; their runs on the analysis clock.
    let slow_segments = conditions::segments(&labels.slow);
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
        .chain(ch.filter.warnings.iter().cloned())
        .collect();
    let conditions_present: Vec<Condition> = Condition::ALL
        .iter()
        .copied()
        .filter(|c| segments.iter().any(|s| s.condition == *c))
        .collect();
    let mut condition_list = vec![ConditionKey::All];
    condition_list.extend(conditions_present.iter().map(|&c| ConditionKey::Only(c)));

    let histogram_settings = |seed: u64, knee_mm_s: f64| HistogramSettings {
        bin_mm_s: settings.bins.bin_mm_s,
        range_mm_s: settings.bins.range_mm_s,
        knee_mm_s,
        rate_hz: ch.rate_hz,
        bootstrap_resamples: settings.bootstrap.resamples,
        block_samples: ((settings.bootstrap.block_s * ch.rate_hz).round() as usize).max(1),
        confidence: settings.bootstrap.confidence,
        seed,
    };
    // Each damper with its velocities and its knee.
    let knees = &settings.bins.knees;
    let mut dampers: Vec<(String, &[f64], f64)> = ch
        .corners
        .iter()
        .map(|(id, c)| {
            let knee = knees[id.axle()].corner_mm_s;
            (c.name.to_owned(), c.damper_velocity_mm_s.as_slice(), knee)
        })
        .collect();
    dampers.extend(ch.heave.iter().map(|h| {
        (
            format!("heave_{}", h.axle.as_str()),
            h.damper_velocity_mm_s.as_slice(),
            knees[h.axle].heave_mm_s,
        )
    }));
    // Each analysis sample's condition as its place in `condition_list` less one (the
    // histograms' label), or `UNLABELLED`.
    let sample_labels = sample_labels(ch, &labels.slow, &condition_list);
    // Standing is left out of `all` (its pot noise is no damper motion).
    let outside_all = label_outside_all(&condition_list);
    // The histograms (one task per damper) and the effective damping with the click
    // tables (one task per axle) read the channels independently, on every core.
    let (by_damper, (effective, tables)) = rayon::join(
        || -> Vec<Vec<Option<Histogram>>> {
            dampers
                .par_iter()
                .enumerate()
                .map(|(d, (_, velocities, knee))| {
                    let per_condition: Vec<HistogramSettings> = (0..condition_list.len())
                        .map(|k| histogram_settings(1 + (k * 16 + d) as u64, *knee))
                        .collect();
                    histogram::histograms_by_label(
                        velocities,
                        &sample_labels,
                        &per_condition,
                        outside_all,
                    )
                })
                .collect()
        },
        || {
            effective_by_condition(
                ch,
                vehicle,
                &settings.bootstrap,
                design,
                &condition_list,
                &segments,
                &sample_labels,
            )
        },
    );
    warnings.extend(below_table_warning(&effective));
    let mut histograms = Vec::new();
    for (k, &condition) in condition_list.iter().enumerate() {
        for ((damper, _, _), per_condition) in dampers.iter().zip(&by_damper) {
            if let Some(Some(histogram)) = per_condition.get(k) {
                histograms.push(DamperHistogram {
                    damper: damper.clone(),
                    condition,
                    histogram: histogram.clone(),
                });
            }
        }
    }
    // Roll from motion (on the slow clock): the whole session but the standstill. The
    // frequency-response estimate averages over every stretch; where a_y is quiet it adds
    // only road roll, which lowers the coherence and does not bias the response. The
    // simulator's truth linearises its dampers over the same samples.
    let fit_runs = moving_runs(&labels.slow);
    let fit_source = "whole session but standing";
    // The roll fit and gradient take a_y as exact: yaw rate times speed where logged (no
    // vibration), else the accelerometer.
    let lateral = ch.slow.lateral_kinematic_m_s2.as_deref().unwrap_or(lateral);
    // Steady cornering of either side.
    let apex: Vec<(usize, usize)> = slow_segments
        .iter()
        .filter(|s| s.condition.is_apex())
        .map(|s| (s.start, s.end))
        .collect();
    let identification = PerAxle::from_fn(|axle| {
        identify::identify_roll(
            ch.slow.roll_deg(axle),
            lateral,
            &fit_runs,
            fit_source,
            &FitSettings::new(ch.slow.rate_hz),
        )
    });
    // The pots see suspension roll only: the target is taken to the same basis.
    let roll_targets = PerAxle::from_fn(|axle| {
        suspension_roll_target(vehicle, &design.axles[axle].roll_stiffness)
    });
    let roll_gradient = PerAxle::from_fn(|axle| {
        let name = axle.as_str();
        let roll_deg = ch.slow.roll_deg(axle);
        let target = roll_targets[axle];
        let gradient = identify::steady_gradient(roll_deg, lateral, &apex, ch.slow.rate_hz).map(
            |(deg_per_g, samples)| RollGradient {
                deg_per_g,
                samples,
                source: "apex (steady cornering)",
                target,
                whole_car_deg_per_g: deg_per_g / target.suspension_share,
            },
        );
        if gradient.is_none() {
            warnings.push(format!(
                "{name}: no steady cornering (apex) above 0.3 g; no measured roll gradient"
            ));
        }
        gradient
    });

    let roll = PerAxle::from_fn(|id| {
        roll_figures(
            effective.iter().find(|e| e.condition == ConditionKey::All),
            id,
            &identification[id],
            design,
            vehicle,
        )
    });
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
                .values()
                .any(|c| !c.damper_velocity_mm_s[i].is_finite())
        })
        .count();
    let unlabelled_samples = (0..ch.slow.len)
        .filter(|&j| labels.slow.get(j).is_none_or(Option::is_none))
        .map(|j| {
            let (a, b) = ch.slow_block(j);
            b - a
        })
        .sum();
    let messages = messages_lost(stats, &mut warnings);
    let targets = Targets {
        damping_ratio_min: vehicle.targets.damping_ratio_min,
        damping_ratio_max: vehicle.targets.damping_ratio_max,
        roll_gradient_deg_per_g: vehicle.targets.roll_gradient_deg_per_g,
        roll_gradient_suspension_deg_per_g: PerAxle::from_fn(|axle| roll_targets[axle].deg_per_g),
    };
    let verdicts = verdicts(
        vehicle,
        &effective,
        &identification,
        &roll_gradient,
        ch.rate_hz,
        ch.slow.rate_hz,
    );
    let clicks = PerAxle::from_fn(|id| {
        let axle = vehicle.axle(id);
        AxleClicks {
            corner: axle.corner.clicks,
            heave: axle.heave_damper.as_ref().map(|h| h.clicks),
        }
    });
    // One setting per axle; figures without the evidence for a verdict are predicted,
    // not aimed at.
    let evidenced = damping_evidenced(vehicle, &effective, ch.rate_hz);
    let all = effective.iter().find(|e| e.condition == ConditionKey::All);
    let axle_setup = |id: AxleId| {
        let table = tables.iter().find(|t| t.axle == id)?;
        let split = all.is_some_and(|all| roll_split(&all.axles[id]));
        suggest::axle_setup(table, vehicle, clicks[id], split, |f| {
            evidenced[id].contains(&f)
        })
    };
    let (front, rear) = (axle_setup(AxleId::Front), axle_setup(AxleId::Rear));
    let setup = Setup {
        clicks: [(AxleId::Front, &front), (AxleId::Rear, &rear)]
            .iter()
            .map(|(id, s)| match s {
                Some(s) => s.clicks.clone(),
                None => suggest::clicks_spec(*id, &clicks[*id]),
            })
            .collect::<Vec<_>>()
            .join(","),
        front,
        rear,
    };
    Ok(Summary {
        schema: SCHEMA,
        session: session.name.to_owned(),
        log: stats.source.clone(),
        log_format: stats.format.map(|f| f.as_str()),
        info: SessionMeta::new(session.log_info, ch.time_s(0), session.clicks_source),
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
            messages,
        },
        conditions: Conditions {
            source: labels.source.clone(),
            segments: segments_out,
            durations_s,
        },
        histograms,
        effective,
        identification,
        roll,
        roll_gradient,
        // Filled by `analyse` from the spectra it hands the report.
        spectra: Vec::new(),
        targets,
        verdicts,
        setup,
        lap_timing: None,
        laps: Vec::new(),
        warnings,
    })
}

/// An axle's three roll figures and what each measures.
fn roll_figures(
    all: Option<&ConditionEffective>,
    id: AxleId,
    identified: &identify::RollIdentification,
    design: &Design,
    vehicle: &Vehicle,
) -> RollFigures {
    let modes = all.map(|all| &all.axles[id]);
    let energy = modes.and_then(|m| m.roll.both).map(|e| e.zeta);
    let energy_interval = modes.and_then(|m| m.intervals.roll.both);
    let is_identified = identified.status == identify::FitStatus::Identified;
    let design_zeta = design.axles[id].current.roll_ratio;
    let design_mr = design.axles[id].roll_motion_ratio;
    let design_mr_source = design.axles[id].roll_motion_ratio_source;
    let physical_mr = modes.map(|m| m.roll_motion_ratio);
    let velocity_mm_s = vehicle.targets.selection_velocity_m_s * 1000.0;
    let mut explained = vec![
        format!(
            "Energy-equivalent{}: what the dampers dissipate in this session's roll motion, \
             sum(F v) / sum(v^2) over every roll sample through the dyno curves at the \
             fitted clicks, over the critical roll damping; the setup aims at it.",
            energy.map_or(String::new(), |z| format!(" {z:.2}"))
        ),
        format!(
            "Design {design_zeta:.2}: the paper's figure, the dyno force over velocity at \
             {velocity_mm_s:.0} mm/s at the fitted clicks, with the roll motion ratio \
             {design_mr:.2} ({design_mr_source}){}; it differs from the energy-equivalent \
             because the session's velocities are not all at {velocity_mm_s:.0} mm/s, \
             the dampers are not linear{}.",
            physical_mr.map_or(String::new(), |mr| format!(
                " where the energy-equivalent uses the physical corner damper ratio {mr:.2}"
            )),
            match physical_mr {
                Some(mr) if (mr - design_mr).abs() > 1e-6 => format!(
                    ", and the motion ratios differ (a factor ({mr:.2} / {design_mr:.2})^2 = {:.2})",
                    (mr / design_mr).powi(2)
                ),
                _ => String::new(),
            }
        ),
    ];
    explained.push(match (is_identified, identified.zeta) {
        (true, Some(z)) => format!(
            "Identified {z:.2}: the damping of a second-order model fitted to the a_y -> \
             roll response (the body mode, tyre compliance and wheel inertia included, \
             the dampers linearised over the slalom band); it differs from the \
             energy-equivalent, which weighs every damper velocity of the session, \
             wheel hop included."
        ),
        _ => format!(
            "Identified: not identifiable ({}); the a_y -> roll response would give the \
             body mode's damping, but this session does not pin it down.",
            identified.reason.as_deref().unwrap_or("no fit")
        ),
    });
    RollFigures {
        energy_equivalent: energy,
        energy_equivalent_interval: energy_interval,
        identified: identified.zeta.filter(|_| is_identified),
        identified_interval: identified.interval.filter(|_| is_identified),
        identified_reason: identified.reason.clone().filter(|_| !is_identified),
        design: design_zeta,
        design_velocity_mm_s: velocity_mm_s,
        explained,
    }
}

/// The maximal runs of slow-clock samples not labelled standing.
fn moving_runs(labels: &[Option<Condition>]) -> Vec<(usize, usize)> {
    let mut runs = Vec::new();
    let mut start = None;
    for (i, label) in labels.iter().enumerate() {
        if *label == Some(Condition::Standing) {
            if let Some(a) = start.take() {
                runs.push((a, i));
            }
        } else {
            start.get_or_insert(i);
        }
    }
    if let Some(a) = start {
        runs.push((a, labels.len()));
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::effective::{BelowTableShare, ByDirection, Equivalent};
    use shocklog_vehicle::{AxleId, CornerId, PerCorner};

    fn damper(samples: f64, energy: f64) -> ByDirection {
        let both = Equivalent {
            samples: 1000,
            coefficient: 1000.0,
            zeta: 0.5,
            outside_table_share: 0.0,
            below_table_share: Some(BelowTableShare {
                first_velocity_mm_s: 25.0,
                samples,
                energy,
            }),
        };
        ByDirection {
            both: Some(both),
            ..ByDirection::default()
        }
    }

    fn effective(corners: PerCorner<ByDirection>, heave: ByDirection) -> ConditionEffective {
        let modes = ModeEffective {
            heave: ByDirection::default(),
            roll: ByDirection::default(),
            heave_critical: 1.0,
            roll_critical: 1.0,
            roll_motion_ratio: 1.0,
            roll_motion_ratio_source: "test",
            intervals: ModeIntervals {
                heave: Default::default(),
                roll: Default::default(),
            },
        };
        ConditionEffective {
            condition: ConditionKey::All,
            duration_s: 60.0,
            corners,
            heave_dampers: BTreeMap::from([(AxleId::Front, heave)]),
            axles: PerAxle {
                front: modes.clone(),
                rear: modes,
            },
        }
    }

    #[test]
    fn dampers_whose_energy_lies_mostly_below_the_table_are_named() {
        // FL and heave_front over half their energy below 25 mm/s; FR at exactly half
        // (not over); RL and RR well under.
        let corners = PerCorner::from_fn(|corner| match corner {
            CornerId::Fl => damper(0.96, 0.62),
            CornerId::Fr => damper(0.95, 0.50),
            _ => damper(0.94, 0.31),
        });
        let warning = below_table_warning(&[effective(corners, damper(0.97, 0.72))]).unwrap();
        assert!(
            warning.contains(
                "`FL` 96 % of samples, 62 % of energy below 25 mm/s; \
                 `heave_front` 97 % of samples, 72 % of energy below 25 mm/s; hint:"
            ),
            "{warning}"
        );
        assert!(
            !warning.contains("`FR`") && !warning.contains("`RL`"),
            "{warning}"
        );
        let quiet = PerCorner::from_fn(|_| damper(0.9, 0.2));
        assert_eq!(
            below_table_warning(&[effective(quiet, damper(0.9, 0.2))]),
            None
        );
    }
}
