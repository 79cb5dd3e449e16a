//! Ground truth for the analysis: simulated sessions with known damping (the simulator's
//! truth), decoded in memory through the DBC the simulator writes, analysed, compared.

use shocklog_analysis::conditions::{Condition, ConditionKey};
use shocklog_analysis::identify::FitStatus;
use shocklog_analysis::{self as analysis, Summary};
use shocklog_sim::truth::Truth;
use shocklog_sim::{self as sim, ClicksOverride, ScenarioKind, SimSettings};
use shocklog_vehicle::{self as vehicle, AxleId, Vehicle};

struct Run {
    summary: Summary,
    truth: Truth,
}

fn run(scenario: ScenarioKind, clicks: Option<&str>) -> Run {
    let mut settings = SimSettings::new(scenario);
    if let Some(spec) = clicks {
        settings.clicks = ClicksOverride::parse(spec).unwrap();
    }
    run_with(&settings)
}

/// [`run`] with any simulation settings.
fn run_with(settings: &SimSettings) -> Run {
    let base = vehicle::default_vehicle().unwrap();
    let session = sim::simulate(&base, settings).unwrap();
    // The analysis sees the car as fitted in the session, like `--clicks` does.
    let car: Vehicle = settings.clicks.apply(&base).unwrap();
    let ingest = sim::accuracy::decode(&session).unwrap();
    assert_eq!(ingest.stats.unknown_id_frames, 0);
    let info = analysis::SessionInfo {
        name: "sim",
        ingest: &ingest.stats,
        log_info: &ingest.info,
        clicks_source: "the vehicle file",
    };
    let settings = analysis::Settings::for_vehicle(&car);
    let summary = analysis::analyse_table(ingest.table, &car, &settings, &info)
        .unwrap()
        .summary;
    Run {
        summary,
        truth: session.truth,
    }
}

fn relative_error(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs()
}

/// Heave- and roll-mode ratios per axle of a condition, against the truth, within `tol`.
fn check_modes(run: &Run, condition: ConditionKey, tol: f64) {
    let truth = &run.truth.effective[condition.as_str()];
    let got = run
        .summary
        .effective
        .iter()
        .find(|e| e.condition == condition)
        .unwrap_or_else(|| panic!("no {condition} in the summary"));
    for axle in AxleId::BOTH {
        let t = if axle == AxleId::Front {
            &truth.axles.front
        } else {
            &truth.axles.rear
        };
        let g = &got.axles[axle];
        for (mode, want, have) in [
            ("heave", t.heave.zeta.unwrap(), g.heave.both.unwrap().zeta),
            ("roll", t.roll.zeta.unwrap(), g.roll.both.unwrap().zeta),
        ] {
            let error = relative_error(have, want);
            assert!(
                error < tol,
                "{condition} {axle} {mode}: shocklog {have:.4}, truth {want:.4} ({:.1} %)",
                100.0 * error
            );
        }
    }
}

/// Share of the session where the detected condition equals the true one.
fn segment_agreement(run: &Run) -> f64 {
    fn at(t: f64, segments: &[(f64, f64, &'static str)]) -> Option<&'static str> {
        segments
            .iter()
            .find(|(a, b, _)| *a <= t && t < *b)
            .map(|s| s.2)
    }
    let truth: Vec<(f64, f64, &'static str)> = run
        .truth
        .segments
        .iter()
        .map(|s| (s.start_s, s.end_s, s.condition.as_str()))
        .collect();
    let found: Vec<(f64, f64, &'static str)> = run
        .summary
        .conditions
        .segments
        .iter()
        .map(|s| (s.start_s, s.end_s, s.condition.as_str()))
        .collect();
    let (mut same, mut total) = (0usize, 0usize);
    let mut t = run.summary.start_s;
    while t < run.summary.start_s + run.summary.duration_s {
        if let (Some(a), Some(b)) = (at(t, &truth), at(t, &found)) {
            total += 1;
            same += usize::from(a == b);
        }
        t += 0.01;
    }
    same as f64 / total as f64
}

#[test]
fn slalom_effective_ratios_identification_and_segments_match_the_truth() {
    let run = run(ScenarioKind::Slalom, None);
    check_modes(&run, ConditionKey::All, 0.05);
    check_modes(&run, ConditionKey::Only(Condition::Slalom), 0.05);
    // Roll from motion on a session it can be read from: the smooth track, a yaw rate of
    // exactly a_y / v (the default sideslip lag and the kerbed track make it refuse:
    // crates/shocklog-sim/src/tests_roll.rs, docs/analysis.md). At least one axle is
    // identified, and every identified one within 15 % of the truth's band-fitted mode.
    let mut smooth = SimSettings::new(ScenarioKind::Slalom);
    smooth.road = sim::RoadSettings::SMOOTH_TRACK;
    smooth.sideslip_lag_s = 0.0;
    let readable = run_with(&smooth);
    let mut identified = 0;
    for axle in AxleId::BOTH {
        let fit = &readable.summary.identification[axle];
        let truth = if axle == AxleId::Front {
            &readable.truth.modal.front
        } else {
            &readable.truth.modal.rear
        };
        let want = truth.modes.roll_frequency_response_fit.zeta;
        match fit.status {
            FitStatus::Identified => {
                identified += 1;
                let error = relative_error(fit.zeta.unwrap(), want);
                assert!(
                    error < 0.15,
                    "{axle} identified roll zeta {:.3}, truth {want:.3} ({:.1} %)",
                    fit.zeta.unwrap(),
                    100.0 * error
                );
            }
            FitStatus::NotIdentifiable => assert!(fit.reason.is_some(), "{fit:?}"),
        }
    }
    assert!(
        identified >= 1,
        "no axle identified: {:?}",
        readable.summary.identification
    );
    let agreement = segment_agreement(&run);
    assert!(
        agreement >= 0.9,
        "segments agree {:.1} % of the time",
        100.0 * agreement
    );
    // Corner ratios per direction too (one corner, both directions).
    let truth = &run.truth.effective["all"].corners.fl;
    let got = &run.summary.effective[0].corners.fl;
    assert!(
        relative_error(
            got.compression.unwrap().zeta,
            truth.compression.zeta_eff.unwrap()
        ) < 0.05
    );
    assert!(relative_error(got.rebound.unwrap().zeta, truth.rebound.zeta_eff.unwrap()) < 0.05);
}

#[test]
fn autocross_conditions_and_ratios_match_the_truth() {
    let run = run(ScenarioKind::Autocross, None);
    for condition in [
        ConditionKey::All,
        ConditionKey::Only(Condition::Straight),
        ConditionKey::Only(Condition::ApexLeft),
        ConditionKey::Only(Condition::ApexRight),
        ConditionKey::Only(Condition::Slalom),
        ConditionKey::Only(Condition::Braking),
    ] {
        check_modes(&run, condition, 0.05);
    }
    let agreement = segment_agreement(&run);
    assert!(
        agreement >= 0.9,
        "segments agree {:.1} % of the time",
        100.0 * agreement
    );
    let present: Vec<Condition> = run
        .summary
        .conditions
        .segments
        .iter()
        .map(|s| s.condition)
        .collect();
    for condition in Condition::ALL {
        assert!(present.contains(&condition), "{condition:?} found");
    }
    // Steady cornering gives the suspension roll gradient.
    let measured = run.summary.roll_gradient.front.unwrap().deg_per_g;
    let truth = run
        .truth
        .roll_gradient_deg_per_g
        .front
        .apex_suspension
        .unwrap();
    assert!(
        relative_error(measured, truth) < 0.05,
        "{measured} vs {truth}"
    );
    // Its whole-car estimate (tyres added by the series split) against the simulator's
    // body roll to the road over the same apexes.
    let gradient = run.summary.roll_gradient.front.unwrap();
    let body = run.truth.roll_gradient_deg_per_g.front.apex_body.unwrap();
    assert!(
        relative_error(gradient.whole_car_deg_per_g, body) < 0.05,
        "{} vs {body}",
        gradient.whole_car_deg_per_g
    );
}

#[test]
fn without_heave_dampers_roll_is_over_damped_as_the_paper_finds() {
    let run = run(ScenarioKind::Slalom, Some("corner=5/6,heave=none"));
    check_modes(&run, ConditionKey::All, 0.05);
    let roll = run.summary.effective[0].axles.front.roll.both.unwrap().zeta;
    assert!(
        roll > 1.2,
        "front roll zeta {roll}: far above the 0.65-0.70 band"
    );
    assert!(run
        .summary
        .verdicts
        .iter()
        .any(|v| v.figure.contains("front roll damping") && v.text.contains("over-damped")));
    assert!(!run
        .summary
        .histograms
        .iter()
        .any(|h| h.damper.starts_with("heave")));
}

#[test]
fn the_sample_histograms_are_consistent() {
    let run = run(ScenarioKind::Slalom, None);
    for h in &run.summary.histograms {
        // Samples beyond the range are in the end bins (MoTeC i2), so the bins sum to
        // 100 and the end bins hold at least the share beyond.
        let hist = &h.histogram;
        let total: f64 = hist.percent.iter().sum::<f64>();
        assert!(
            (total - 100.0).abs() < 1e-6,
            "{} {}: {total}",
            h.damper,
            h.condition
        );
        assert!(hist.percent[0] >= hist.below_range_percent - 1e-9);
        assert!(hist.percent[hist.percent.len() - 1] >= hist.above_range_percent - 1e-9);
        assert_eq!((hist.first_centre_mm_s, hist.knee_mm_s), (-250.0, 50.0));
        let s = &h.histogram.shares;
        assert!(
            (s.low_speed_bump.percent + s.high_speed_bump.percent - s.compression.percent).abs()
                < 1e-6
                && (s.low_speed_rebound.percent + s.high_speed_rebound.percent - s.rebound.percent)
                    .abs()
                    < 1e-6
        );
        assert!(
            s.compression.low <= s.compression.percent
                && s.compression.percent <= s.compression.high
        );
        assert!((s.low_speed.percent + s.high_speed.percent - 100.0).abs() < 1e-6);
    }
    // Six dampers (four corners, two heave) in `all` and each condition present.
    let dampers: std::collections::BTreeSet<&str> = run
        .summary
        .histograms
        .iter()
        .map(|h| h.damper.as_str())
        .collect();
    assert_eq!(dampers.len(), 6);
}

/// A synthetic session: pots and IMU as the default vehicle's channel map names them.
fn synthetic(
    pot_mm: [&dyn Fn(f64) -> f64; 6],
    lateral_m_s2: &dyn Fn(f64) -> f64,
    seconds: f64,
) -> shocklog_ingest::SignalTable {
    use shocklog_ingest::SignalData;
    let names = [
        "SHOCK_POTS.pot_fl",
        "SHOCK_POTS.pot_fr",
        "SHOCK_POTS.pot_rl",
        "SHOCK_POTS.pot_rr",
        "HEAVE_POTS.pot_heave_front",
        "HEAVE_POTS.pot_heave_rear",
    ];
    let mut signals: Vec<SignalData> = names.iter().map(|n| SignalData::new(*n, "mm")).collect();
    let mut ay = SignalData::new("IMU_ACCEL.imu_ay", "m/s^2");
    let rate = 500.0;
    for i in 0..(seconds * rate) as i64 {
        let t = i as f64 / rate;
        let time_ns = 1_765_432_100_000_000_000 + i * 2_000_000;
        for (signal, f) in signals.iter_mut().zip(pot_mm) {
            signal.push(time_ns, 25.0 + f(t));
        }
        ay.push(time_ns, lateral_m_s2(t));
    }
    signals.push(ay);
    shocklog_ingest::SignalTable { signals }
}

fn analyse_table(table: shocklog_ingest::SignalTable) -> Summary {
    let car = vehicle::default_vehicle().unwrap();
    let stats = shocklog_ingest::IngestStats::default();
    let session = analysis::SessionInfo {
        name: "synthetic",
        ingest: &stats,
        log_info: &Default::default(),
        clicks_source: "the vehicle file",
    };
    analysis::analyse_table(
        table,
        &car,
        &analysis::Settings::for_vehicle(&car),
        &session,
    )
    .unwrap()
    .summary
}

#[test]
fn pure_roll_gives_no_heave_damper_contribution_and_the_hand_computed_roll_damping() {
    // Left compresses as right extends, 2 mm at 2 Hz at the damper; the heave dampers do
    // not move (a fixed reading, which the checks report as a flat pot).
    let roll = |t: f64| 2.0 * (2.0 * std::f64::consts::PI * 2.0 * t).sin();
    let minus = |t: f64| -roll(t);
    let still = |_: f64| 0.0;
    let table = synthetic(
        [&roll, &minus, &roll, &minus, &still, &still],
        &|_| 0.0,
        20.0,
    );
    let summary = analyse_table(table);
    let all = &summary.effective[0];
    let front = &all.axles.front;
    // No heave motion: no heave-mode samples; no heave damper data.
    assert!(
        front.heave.both.is_none_or(|e| e.coefficient.abs() < 1e-6),
        "{:?}",
        front.heave
    );
    assert!(all
        .heave_dampers
        .get(&AxleId::Front)
        .is_none_or(|d| d.both.is_none()));
    // Roll from the corner dampers alone, by hand: with F(v) = c_eq v per corner and
    // v_w = MR v_d, M = (F_l - F_r)/MR * T/2 and phi' = (v_wl - v_wr)/T, so
    // C_r = c_eq T^2 / (2 MR^2) with the corner's own energy-equivalent c_eq.
    let car = vehicle::default_vehicle().unwrap();
    let fl = all.corners.fl.both.unwrap().coefficient;
    let fr = all.corners.fr.both.unwrap().coefficient;
    let (track, mr) = (
        car.front.track_m,
        car.front.corner.damper_motion_ratio.static_ratio(),
    );
    let want = 0.5 * (fl + fr) * track * track / (2.0 * mr * mr);
    let got = front.roll.both.unwrap().coefficient;
    assert!((got - want).abs() / want < 1e-6, "{got} vs {want}");
    assert!(summary
        .channels
        .iter()
        .any(|q| q.role == "pots.heave_front" && q.flat));
}

#[test]
fn a_sine_pot_gives_the_known_velocity_histogram_through_the_whole_chain() {
    // 3 mm at 5 Hz: velocity amplitude 2 pi 5 3 = 94.25 mm/s at the damper. The share of
    // time above 50 mm/s is 1 - (2/pi) asin(50/94.25) = 0.644.
    let sine = |t: f64| 3.0 * (2.0 * std::f64::consts::PI * 5.0 * t).sin();
    let still = |_: f64| 0.0;
    let table = synthetic([&sine, &sine, &sine, &sine, &still, &still], &|_| 0.0, 20.0);
    let summary = analyse_table(table);
    let fl = summary
        .histograms
        .iter()
        .find(|h| h.damper == "FL" && h.condition == ConditionKey::All)
        .unwrap();
    // The Savitzky-Golay derivative chosen from the rate (order 6, 19 samples at 500 Hz)
    // passes 5 Hz with the gain of its coefficients, sum c_k sin(w k) / w: 1.000 to
    // 1e-4, computed here by hand from the filter the summary reports.
    let f = &summary.filter;
    assert_eq!((f.order, f.window_samples), (6, 19), "{f:?}");
    let half = f.window_samples / 2;
    let c = shocklog_analysis::dsp::savitzky_golay_coefficients(half, f.order, 1).unwrap();
    let w = 2.0 * std::f64::consts::PI * 5.0 / 500.0;
    let gain: f64 = c
        .iter()
        .enumerate()
        .map(|(i, ck)| ck * (w * (i as f64 - half as f64)).sin())
        .sum::<f64>()
        / w;
    assert!((gain - 1.0).abs() < 1e-4, "{gain}");
    let amplitude = 2.0 * std::f64::consts::PI * 5.0 * 3.0 * gain;
    let rms = fl.histogram.moments.rms_mm_s;
    assert!(
        (rms - amplitude / 2f64.sqrt()).abs() / rms < 0.002,
        "rms {rms}"
    );
    // Bins centred above 50 mm/s start at 52.5 mm/s.
    let above_50: f64 = fl
        .histogram
        .centres()
        .zip(&fl.histogram.percent)
        .filter(|(c, _)| c.abs() > 50.0)
        .map(|(_, p)| p)
        .sum();
    let want = 100.0 * (1.0 - 2.0 / std::f64::consts::PI * (52.5 / amplitude).asin());
    assert!((above_50 - want).abs() < 1.5, "{above_50} vs {want}");
    assert!((fl.histogram.shares.compression.percent - 50.0).abs() < 1.0);
}
