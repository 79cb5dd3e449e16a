//! Tests of the signals room.

use super::prepare::{calibrate, check_samples, mask_clipping};
use super::source::mapped;
use super::*;
use crate::settings::Settings;
use shocklog_ingest::{SignalData, SignalTable};
use shocklog_vehicle::channels::{Channel, Zero};
use shocklog_vehicle::{PerAxle, PerCorner};
use std::borrow::Cow;

// Channels of four corners for unit tests, without a log.

impl Channels {
    /// Channels of four corners for unit tests: no heave dampers, no slow channels.
    pub(crate) fn for_tests(
        rate_hz: f64,
        corners: [CornerSeries; 4],
        track_mm: [f64; 2],
    ) -> Channels {
        let len = corners[0].damper_mm.len();
        Channels {
            rate_hz,
            start_ns: 0,
            len,
            corners: PerCorner::from_array(corners),
            heave: Vec::new(),
            track_mm: PerAxle {
                front: track_mm[0],
                rear: track_mm[1],
            },
            wheelbase_mm: 1575.0,
            slow: SlowChannels {
                factor: 1,
                rate_hz,
                len,
                lateral_m_s2: None,
                lateral_kinematic_m_s2: None,
                vertical_m_s2: None,
                roll_deg: PerAxle::default(),
            },
            quality: Vec::new(),
            filter: FilterReport {
                kind: "test",
                order: 2,
                window_samples: 3,
                window_ms: 3.0 / rate_hz * 1000.0,
                cutoff_hz: 0.0,
                effect: String::new(),
                source: FilterSource::Configured,
                configured_window_ms: None,
                gain_at_20_hz: 0.0,
                noise_gain_mm_s_per_mm: 0.0,
                warnings: Vec::new(),
            },
        }
    }
}

#[test]
fn modes_follow_the_hand_formulas() {
    // Damper travel 10, 6, 4, 2 mm at a constant motion ratio of 1.25 (wheel 12.5,
    // 7.5, 5, 2.5 mm), velocities 100, -100, 40, 0 mm/s; track 1250/1200 mm.
    let corner = |name, _axle: AxleId, x: f64, v: f64| {
        CornerSeries::new(name, vec![x; 3], vec![v; 3], MotionRatio::constant(1.25))
    };
    let ch = Channels::for_tests(
        500.0,
        [
            corner("FL", AxleId::Front, 10.0, 100.0),
            corner("FR", AxleId::Front, 6.0, -100.0),
            corner("RL", AxleId::Rear, 4.0, 40.0),
            corner("RR", AxleId::Rear, 2.0, 0.0),
        ],
        [1250.0, 1200.0],
    );
    let deg = 180.0 / std::f64::consts::PI;
    assert_eq!(ch.heave_mm(AxleId::Front)[0], 10.0);
    assert_eq!(ch.heave_mm(AxleId::Rear)[0], 3.75);
    assert_eq!(ch.heave_velocity_mm_s(AxleId::Rear)[0], 25.0);
    assert!((ch.roll_deg_at(AxleId::Front, 0) - 5.0 / 1250.0 * deg).abs() < 1e-12);
    assert!((ch.roll_rate_deg_s(AxleId::Front)[0] - 250.0 / 1250.0 * deg).abs() < 1e-12);
    assert!((ch.pitch_deg()[0] - (10.0 - 3.75) / 1575.0 * deg).abs() < 1e-12);
    assert_eq!(ch.warp_mm()[0], (12.5 - 7.5) - (5.0 - 2.5));
}

#[test]
fn a_flat_pot_and_a_nan_run_with_a_motion_ratio_table_are_left_out_not_a_panic() {
    // Front corners on a travel-dependent motion ratio; FL flat (disconnected), FR
    // with a NaN run. A NaN travel used to index the table before its first point.
    let mut car = shocklog_vehicle::default_vehicle().unwrap();
    car.front.corner.damper_motion_ratio =
        MotionRatio::table(vec![-0.025, 0.0, 0.025], vec![1.12, 1.10, 1.07]).unwrap();
    let pot = |k: usize, i: i64, rate: f64| match k {
        0 => 25.0,
        1 if (1000..1200).contains(&i) => f64::NAN,
        _ => wave(k, i, rate),
    };
    let table = pots_table(500.0, 10.0, pot, |t| 4.0 * (2.0 * t).sin(), Vec::new());
    let ch = build(table.clone(), &car, &Settings::for_vehicle(&car))
        .unwrap()
        .channels;
    assert!(ch.quality[0].flat, "FL is flat");
    assert!(ch.corners.fl.wheel_mm(100).is_nan());
    assert!(ch.corners.fr.wheel_mm(1100).is_nan(), "inside the NaN run");
    assert!(ch.corners.fr.wheel_mm(3000).is_finite());
    assert!(ch.slow.roll_deg(AxleId::Front).iter().all(|v| v.is_nan()));
    assert!(ch.slow.roll_deg(AxleId::Rear).iter().any(|v| v.is_finite()));
    let stats = shocklog_ingest::IngestStats::default();
    let session = crate::SessionInfo {
        name: "t",
        ingest: &stats,
        log_info: &Default::default(),
        clicks_source: "the vehicle file",
    };
    let summary = crate::analyse_table(table, &car, &Settings::for_vehicle(&car), &session)
        .unwrap()
        .summary;
    assert!(
        summary.histograms.iter().all(|h| h.damper != "FL"),
        "FL left out"
    );
    assert!(summary.histograms.iter().any(|h| h.damper == "FR"));
}

/// Pot `k`'s sample `i`, mm: 25 mm plus a 2 Hz wave.
fn wave(_: usize, i: i64, rate: f64) -> f64 {
    25.0 + 3.0 * (2.0 * std::f64::consts::TAU * i as f64 / rate).sin()
}

/// Six pots (`pot(k, i, rate)`) and a_y (`ay(t)`) at `rate` Hz for `seconds`, plus
/// `extra` signals.
fn pots_table(
    rate: f64,
    seconds: f64,
    pot: impl Fn(usize, i64, f64) -> f64,
    ay: impl Fn(f64) -> f64,
    extra: Vec<SignalData>,
) -> SignalTable {
    // The default car's channel map names the signals: the four corner pots, the
    // two heave pots, then a_y.
    let car = shocklog_vehicle::default_vehicle().unwrap();
    let map = car.channels.unwrap();
    let mut signals: Vec<SignalData> = mapped(&map)
        .take(6)
        .map(|c| SignalData::new(c.signal.clone(), ""))
        .collect();
    let lateral_name = map.lateral_acceleration.map(|c| c.signal).unwrap();
    let mut lateral = SignalData::new(lateral_name, "");
    let step = (1e9 / rate) as i64;
    for i in 0..(seconds * rate) as i64 {
        let t = i as f64 / rate;
        for (k, signal) in signals.iter_mut().enumerate() {
            signal.push(i * step, pot(k, i, rate));
        }
        lateral.push(i * step, ay(t));
    }
    signals.push(lateral);
    signals.extend(extra);
    SignalTable { signals }
}

#[test]
fn a_fast_imu_is_averaged_onto_the_slow_clock_not_aliased() {
    // a_y at 1 kHz: 1 m/s^2 plus 5 m/s^2 at 199 Hz. Point samples at 200 Hz would show
    // a 1 Hz, 5 m/s^2 wave; block means of 5 leave about 0.03 m/s^2 of it.
    let car = shocklog_vehicle::default_vehicle().unwrap();
    let table = pots_table(
        1000.0,
        10.0,
        wave,
        |t| 1.0 + 5.0 * (std::f64::consts::TAU * 199.0 * t).sin(),
        Vec::new(),
    );
    let ch = build(table.clone(), &car, &Settings::for_vehicle(&car))
        .unwrap()
        .channels;
    assert_eq!((ch.slow.factor, ch.slow.rate_hz), (5, 200.0));
    let lateral = ch.slow.lateral_m_s2.as_deref().unwrap();
    let worst = lateral
        .iter()
        .filter(|v| v.is_finite())
        .map(|v| (v - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.1, "{worst}");
}

#[test]
fn the_zero_window_counts_from_the_log_start_whichever_signals_are_mapped() {
    // An unmapped signal starts 2 s before the pots: the default pot zero window, the
    // first second of the log, holds no pot samples, on both paths alike.
    let car = shocklog_vehicle::default_vehicle().unwrap();
    let mut early = SignalData::new("ECU.status", "");
    for i in 0..100i64 {
        early.push(-2_000_000_000 + i * 10_000_000, 1.0);
    }
    let settings = Settings::for_vehicle(&car);
    let zero = |extra: Vec<SignalData>| {
        let table = pots_table(500.0, 10.0, wave, |_| 0.0, extra);
        build(table, &car, &settings).unwrap().channels.quality[0].zero
    };
    // Without the early signal the window holds the pots' first second (mean 25 mm).
    assert!(
        (zero(Vec::new()) - 25.0).abs() < 0.5,
        "{}",
        zero(Vec::new())
    );
    assert_eq!(
        zero(vec![early]),
        0.0,
        "the window counts from the log's start"
    );
}

#[test]
fn clipping_runs_are_masked_but_passing_extremes_are_not() {
    let mut values = vec![1.0, 2.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 2.0, 0.0, 1.0];
    let (masked, [n, sum, _]) = mask_clipping(&mut values, (0.0, 5.0), 5);
    assert_eq!(masked, 6);
    assert_eq!((n, sum), (5.0, 6.0), "the five samples left, 1+2+2+0+1");
    assert!(values[2..8].iter().all(|v| v.is_nan()));
    assert_eq!(values[9], 0.0, "a single sample at the minimum stays");
}

#[test]
fn backwards_times_nan_runs_and_gaps_are_counted() {
    let mut signal = SignalData::new("S", "mm");
    let mut t = 0;
    for i in 0..100 {
        t += if i == 50 { 100_000_000 } else { 2_000_000 };
        signal.push(t, if (20..23).contains(&i) { f64::NAN } else { 1.0 });
    }
    signal.push(t - 1, 1.0);
    let mut times = Cow::Borrowed(&signal.time_ns[..]);
    let mut values = signal.values.clone();
    let (mut q, median) = check_samples("pots.fl", "S", &mut times, &mut values);
    let channel = Channel {
        signal: "S".into(),
        calibration: shocklog_vehicle::channels::Calibration::Linear {
            gain: 1.0,
            offset: 0.0,
        },
        zero: Zero::None,
    };
    calibrate(&mut values, &channel, &mut q);
    assert_eq!(median, 2_000_000);
    assert_eq!(values.len(), 100);
    assert_eq!(times.len(), 100);
    assert_eq!(
        (q.backwards_dropped, q.nan_samples, q.nan_runs, q.gaps),
        (1, 3, 1, 1)
    );
    assert!((q.longest_gap_s - 0.1).abs() < 1e-9);
    assert_eq!(q.warnings.len(), 3);
}
