//! One session's summary: histograms and effective damping per condition, roll from
//! motion, verdicts and click suggestions.

use crate::by_condition::effective_by_condition;
use crate::conditions::{self, Condition, ConditionKey, Labels, Segment};
use crate::histogram::{self, Histogram, HistogramSettings};
use crate::identify::{self, FitSettings};
use crate::segments::{label_outside_all, sample_labels};
use crate::settings::Settings;
use crate::signals::Channels;
use crate::suggest;
use crate::summary::*;
use crate::verdicts::{damping_evidenced, verdicts};
use crate::{AnalysisError, SessionInfo};
use rayon::prelude::*;
use shocklog_ingest::frame::format_key;
use shocklog_ingest::{IngestStats, MISSING_WARN_SHARE};
use shocklog_vehicle::design::Design;
use shocklog_vehicle::{PerAxle, Vehicle};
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
    let roll_gradient = PerAxle::from_fn(|axle| {
        let name = axle.as_str();
        let roll_deg = ch.slow.roll_deg(axle);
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
        gradient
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
    // Only figures with the evidence for a verdict are suggested for.
    let evidenced = damping_evidenced(vehicle, &effective, ch.rate_hz);
    let suggestions: Vec<suggest::Suggestion> = tables
        .iter()
        .flat_map(|table| {
            suggest::suggest(table, vehicle, clicks[table.axle], evidenced[table.axle])
        })
        .collect();
    Ok(Summary {
        schema: SCHEMA,
        session: session.name.to_owned(),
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
        roll_gradient,
        targets,
        verdicts,
        suggestions,
        warnings,
    })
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
