//! The conditions on driving a simple rule gets wrong: alternating corners that are not a
//! slalom, a standstill without a speed channel, a tilted and vibrating IMU, left and
//! right, and the turn signal from the steering or the yaw rate.

use super::*;

const RATE: f64 = 200.0;

fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)
}

/// A corner lobe of `peak_g` from `start` (s): rise over `rise`, hold `hold`, fall `fall`.
fn lobe(t: f64, start: f64, rise: f64, hold: f64, fall: f64, peak_g: f64) -> f64 {
    peak_g * (smoothstep((t - start) / rise) - smoothstep((t - start - rise - hold) / fall))
}

fn series(f: impl Fn(f64) -> f64, seconds: f64) -> Vec<f64> {
    (0..(seconds * RATE) as usize)
        .map(|i| f(i as f64 / RATE))
        .collect()
}

/// Deterministic noise: a fixed pseudo-random sequence (xorshift), uniform in
/// [-amplitude, amplitude].
fn noise(n: usize, amplitude: f64, seed: u64) -> Vec<f64> {
    let mut x = seed.max(1);
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            amplitude * (2.0 * (x >> 11) as f64 / (1u64 << 53) as f64 - 1.0)
        })
        .collect()
}

fn share(labels: &[Option<Condition>], from_s: f64, to_s: f64, want: Condition) -> f64 {
    let (a, b) = ((from_s * RATE) as usize, (to_s * RATE) as usize);
    labels[a..b].iter().filter(|l| **l == Some(want)).count() as f64 / (b - a) as f64
}

fn run(ay_g: &[f64], driver: Driver<'_>) -> Classified {
    let ay: Vec<f64> = ay_g.iter().map(|g| g * G).collect();
    classify(&ay, driver, RATE, &Thresholds::default())
}

#[test]
fn a_chicane_and_esses_are_corners_with_their_sides_not_a_slalom() {
    // Chicane: left 0.6+0.6+0.6 s then right at once; esses: left, right, left of
    // unequal lengths (2.8, 1.9, 3.6 s), one into the next.
    let ay = series(
        |t| {
            lobe(t, 2.0, 0.6, 0.6, 0.6, 1.2) - lobe(t, 3.8, 0.6, 0.7, 0.7, 1.2)
                + lobe(t, 9.0, 0.7, 1.4, 0.7, 1.3)
                - lobe(t, 11.8, 0.7, 0.5, 0.7, 1.25)
                + lobe(t, 13.7, 0.8, 1.8, 1.0, 1.35)
        },
        20.0,
    );
    let labels = run(&ay, Driver::default()).labels;
    assert!(!labels.contains(&Some(Condition::Slalom)));
    assert!(share(&labels, 2.7, 3.1, Condition::ApexLeft) > 0.9);
    assert!(share(&labels, 4.5, 4.9, Condition::ApexRight) > 0.9);
    assert!(share(&labels, 9.8, 10.9, Condition::ApexLeft) > 0.9);
    assert!(share(&labels, 12.6, 12.9, Condition::ApexRight) > 0.9);
    assert!(share(&labels, 14.6, 16.2, Condition::ApexLeft) > 0.9);
    assert!(share(&labels, 2.1, 2.4, Condition::CornerEntryLeft) > 0.9);
    assert!(share(&labels, 5.25, 5.6, Condition::CornerExitRight) > 0.9);
}

#[test]
fn a_rhythmic_slalom_is_a_slalom_and_an_irregular_one_is_not() {
    // Six lobes of 1.1 s, then the same with every other lobe 2.2 s long.
    let regular = series(
        |t| {
            if (1.0..7.6).contains(&t) {
                1.1 * (std::f64::consts::PI * (t - 1.0) / 1.1).sin()
            } else {
                0.0
            }
        },
        10.0,
    );
    let labels = run(&regular, Driver::default()).labels;
    assert!(share(&labels, 1.5, 7.2, Condition::Slalom) > 0.95);
    let irregular = series(
        |t| {
            let mut start = 1.0;
            for k in 0..6 {
                let len = if k % 2 == 0 { 1.1 } else { 2.2 };
                if (start..start + len).contains(&t) {
                    let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                    return sign * 1.1 * (std::f64::consts::PI * (t - start) / len).sin();
                }
                start += len;
            }
            0.0
        },
        12.0,
    );
    let labels = run(&irregular, Driver::default()).labels;
    assert!(!labels.contains(&Some(Condition::Slalom)));
}

#[test]
fn quiet_pots_and_imu_are_standing_and_zero_a_tilted_imu() {
    // 10 s standing with the IMU pitched (a_x -0.10 g) and rolled (a_y +0.02 g), then
    // 5 s of straight with the pots busy, then a 1 g stop-free braking of 1.5 s.
    let n = (20.0 * RATE) as usize;
    let driving = |i: usize| i as f64 / RATE >= 10.0;
    let pots: Vec<f64> = (0..n)
        .map(|i| if driving(i) { 30.0 } else { 1.5 })
        .collect();
    let vibration = noise(n, 0.15, 7);
    let ay: Vec<f64> = (0..n).map(|i| 0.02 + vibration[i]).collect();
    let ax_noise = noise(n, 0.15, 11);
    let ax: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / RATE;
            let braking = if (16.0..17.5).contains(&t) { -1.0 } else { 0.0 };
            (-0.10 + braking + ax_noise[i]) * G
        })
        .collect();
    let c = run(
        &ay,
        Driver {
            longitudinal_m_s2: Some(&ax),
            pot_rms_mm_s: Some(&pots),
            ..Driver::default()
        },
    );
    assert!(share(&c.labels, 0.0, 9.9, Condition::Standing) > 0.99);
    assert!(share(&c.labels, 10.5, 15.5, Condition::Straight) > 0.95);
    assert!(share(&c.labels, 16.3, 17.2, Condition::Braking) > 0.95);
    let (zero_ax, zero_ay) = c.zero_m_s2.unwrap();
    assert!((zero_ax / G + 0.10).abs() < 0.01, "{zero_ax}");
    assert!((zero_ay / G - 0.02).abs() < 0.01, "{zero_ay}");
    // Without the zero, the pitched IMU's -0.10 g would read as braking at 0.09 g.
    let strict = Thresholds {
        braking_g: 0.09,
        ..Thresholds::default()
    };
    let ay_m_s2: Vec<f64> = ay.iter().map(|g| g * G).collect();
    let zeroed = classify(
        &ay_m_s2,
        Driver {
            longitudinal_m_s2: Some(&ax),
            pot_rms_mm_s: Some(&pots),
            ..Driver::default()
        },
        RATE,
        &strict,
    );
    assert!(share(&zeroed.labels, 10.5, 15.5, Condition::Straight) > 0.95);
}

#[test]
fn a_zero_window_replaces_the_standstill() {
    let n = (6.0 * RATE) as usize;
    let ay = vec![0.05; n];
    let pots = vec![30.0; n];
    let c = run(
        &ay,
        Driver {
            pot_rms_mm_s: Some(&pots),
            zero_window: Some((0, (2.0 * RATE) as usize)),
            ..Driver::default()
        },
    );
    assert!(!c.labels.contains(&Some(Condition::Standing)));
    assert!((c.zero_m_s2.unwrap().1 / G - 0.05).abs() < 1e-9);
}

#[test]
fn the_yaw_rate_gives_the_corner_when_the_accelerometer_is_swamped() {
    // A right-hand corner under +-0.6 g of vibration on a_y; the yaw rate is clean.
    let ay_true = series(|t| -lobe(t, 3.0, 0.8, 2.5, 1.0, 1.3), 10.0);
    let vibration = noise(ay_true.len(), 0.6, 3);
    let ay: Vec<f64> = ay_true.iter().zip(&vibration).map(|(a, v)| a + v).collect();
    let yaw: Vec<f64> = ay_true
        .iter()
        .map(|a| (a * G / 13.0).to_degrees() + 0.2)
        .collect();
    let labels = run(
        &ay,
        Driver {
            yaw_rate_deg_s: Some(&yaw),
            ..Driver::default()
        },
    )
    .labels;
    assert!(share(&labels, 3.95, 6.2, Condition::ApexRight) > 0.95);
    assert!(share(&labels, 3.15, 3.6, Condition::CornerEntryRight) > 0.95);
    assert!(share(&labels, 6.5, 7.0, Condition::CornerExitRight) > 0.95);
    assert!(share(&labels, 0.5, 2.5, Condition::Straight) > 0.95);
    assert!(share(&labels, 8.0, 9.5, Condition::Straight) > 0.95);
}

#[test]
fn a_bias_that_never_returns_to_zero_is_not_a_corner_forever() {
    // a_y stuck at 0.2 g (under `cornering_g`) with a corner in it.
    let ay = series(|t| 0.2 + lobe(t, 3.0, 0.8, 2.0, 0.8, 1.2), 10.0);
    let labels = run(&ay, Driver::default()).labels;
    assert!(share(&labels, 4.0, 5.5, Condition::ApexLeft) > 0.95);
    assert!(labels.iter().all(Option::is_some));
}

#[test]
fn every_threshold_is_set_from_analysis_conditions_and_checked() {
    use crate::settings::Settings;
    let vehicle = shocklog_vehicle::default_vehicle().unwrap();
    let text = r#"
[analysis.conditions]
smoothing_s = 0.3
cornering_g = 0.4
corner_quiet_g = 0.12
steering_quiet_deg = 1.5
yaw_quiet_deg_s = 2.0
apex_g = 0.6
apex_share = 0.95
apex_top_quantile = 0.85
apex_top_share = 0.7
lobe_bridge_s = 0.3
turn_floor_share = 0.2
braking_g = 0.2
braking_smoothing_s = 0.6
brake_pressure_bar = 4.0
standstill_kmh = 3.0
standing_damper_mm_s = 6.0
standing_accel_g = 0.05
standing_accel_window_s = 1.5
standing_window_s = 0.4
standing_min_s = 3.0
imu_zero_window_s = [1.0, 9.0]
slalom_min_peaks = 4
slalom_peak_g = 0.7
slalom_max_half_period_s = 1.5
slalom_period_tolerance = 0.2
slalom_max_gap_share = 0.4
flicker_s = 0.2
"#;
    let t = Settings::parse_str(text, "test.toml", &vehicle)
        .unwrap()
        .conditions;
    assert_eq!(
        t,
        Thresholds {
            smoothing_s: 0.3,
            cornering_g: 0.4,
            corner_quiet_g: 0.12,
            steering_quiet_deg: 1.5,
            yaw_quiet_deg_s: 2.0,
            apex_g: 0.6,
            apex_share: 0.95,
            apex_top_quantile: 0.85,
            apex_top_share: 0.7,
            lobe_bridge_s: 0.3,
            turn_floor_share: 0.2,
            braking_g: 0.2,
            braking_smoothing_s: 0.6,
            brake_pressure_bar: 4.0,
            standstill_kmh: 3.0,
            standing_damper_mm_s: 6.0,
            standing_accel_g: 0.05,
            standing_accel_window_s: 1.5,
            standing_window_s: 0.4,
            standing_min_s: 3.0,
            imu_zero_window_s: Some([1.0, 9.0]),
            slalom_min_peaks: 4,
            slalom_peak_g: 0.7,
            slalom_max_half_period_s: 1.5,
            slalom_period_tolerance: 0.2,
            slalom_max_gap_share: 0.4,
            flicker_s: 0.2,
        }
    );
    for (bad, key) in [
        ("apex_share = 1.5", "apex_share"),
        ("turn_floor_share = 0.0", "turn_floor_share"),
        ("lobe_bridge_s = -0.2", "lobe_bridge_s"),
        ("imu_zero_window_s = [5.0, 2.0]", "imu_zero_window_s"),
        ("standing_min_s = -1.0", "standing_min_s"),
        ("transient_g_per_s = 0.25", "transient_g_per_s"),
    ] {
        let text = format!("[analysis.conditions]\n{bad}\n");
        let error = Settings::parse_str(&text, "test.toml", &vehicle)
            .unwrap_err()
            .to_string();
        assert!(error.contains(key), "{bad}: {error}");
    }
}

#[test]
fn hostile_inputs_give_labels_not_panics() {
    let t = Thresholds::default();
    for (ay, rate) in [
        (vec![], RATE),
        (vec![f64::NAN; 50], RATE),
        (vec![f64::INFINITY, -1e300, 3.0, f64::NAN, 0.0], RATE),
        (vec![20.0; 7], 0.5),
        (
            (0..4000)
                .map(|i| if i % 2 == 0 { 30.0 } else { -30.0 })
                .collect(),
            1e6,
        ),
    ] {
        let pots = vec![f64::NAN; ay.len()];
        let steering = vec![f64::INFINITY; ay.len()];
        let c = classify(
            &ay,
            Driver {
                pot_rms_mm_s: Some(&pots),
                steering_deg: Some(&steering),
                zero_window: Some((3, 1_000_000)),
                ..Driver::default()
            },
            rate,
            &t,
        );
        assert_eq!(c.labels.len(), ay.len());
        for (label, a) in c.labels.iter().zip(&ay) {
            assert_eq!(label.is_some(), a.is_finite(), "{a}");
        }
    }
}

#[test]
fn the_imu_zero_window_counts_from_the_log_start_not_the_channels_start() {
    // The channels start 2 s into the log (a signal that is not mapped began first);
    // a_y reads 0.3 + 0.1 t m/s^2 on the channels' clock t. The window [2, 3] s of the
    // log is the channels' first second: the zero is a_y's mean there, 0.35 m/s^2
    // (counted from the channels' start it would be [2, 3] s of theirs, 0.55).
    use crate::signals::{Channels, CornerSeries, DriverChannels};
    use shocklog_vehicle::MotionRatio;
    let n = (6.0 * RATE) as usize;
    let still =
        |name| CornerSeries::new(name, vec![0.0; n], vec![0.0; n], MotionRatio::constant(1.0));
    let mut ch = Channels::for_tests(
        RATE,
        [still("FL"), still("FR"), still("RL"), still("RR")],
        [1200.0, 1200.0],
    );
    ch.start_ns = 2_000_000_000;
    ch.slow.lateral_m_s2 = Some(series(|t| 0.3 + 0.1 * t, 6.0));
    let thresholds = Thresholds {
        imu_zero_window_s: Some([2.0, 3.0]),
        ..Thresholds::default()
    };
    let labels = label(&ch, &DriverChannels::default(), &thresholds, Some(0));
    let (_, ay) = labels.imu_zero_m_s2.unwrap();
    assert!((ay - 0.35).abs() < 0.001, "{ay}");
    // Without the log's start the window counts from the channels'.
    let labels = label(&ch, &DriverChannels::default(), &thresholds, None);
    let (_, ay) = labels.imu_zero_m_s2.unwrap();
    assert!((ay - 0.55).abs() < 0.001, "{ay}");
}

#[test]
fn a_steering_lobe_starts_and_ends_where_the_turn_does_not_at_its_quiet_level() {
    // Braking 1-2.5 s (the pressure held into the turn-in, as a driver trails the
    // brakes); a smoothstep turn-in over 1 s from 2 s to 25 deg of steering and 1.2 g,
    // held, out over 1 s from 5 s. The smoothed steering crosses its 0.5 deg quiet
    // level 0.105 s into the turn-in (where the corner began before the carry); carried
    // down to a tenth of it, the corner starts within 0.03 s of 2 s and ends within
    // 0.03 s of 6 s.
    let shape = |t: f64| lobe(t, 2.0, 1.0, 2.0, 1.0, 1.0);
    let ay = series(|t| 1.2 * shape(t), 8.0);
    let steering = series(|t| 25.0 * shape(t), 8.0);
    let brake = series(|t| if (1.0..2.5).contains(&t) { 30.0 } else { 0.0 }, 8.0);
    let labels = run(
        &ay,
        Driver {
            steering_deg: Some(&steering),
            brake_bar: Some(&brake),
            ..Driver::default()
        },
    )
    .labels;
    let time = |i: usize| i as f64 / RATE;
    let start = labels
        .iter()
        .position(|l| *l == Some(Condition::CornerEntryLeft))
        .unwrap();
    assert_eq!(labels[start - 1], Some(Condition::Braking));
    assert!(
        (time(start) - 2.0).abs() < 0.03,
        "turn-in found at {} s",
        time(start)
    );
    let end = labels
        .iter()
        .rposition(|l| *l == Some(Condition::CornerExitLeft))
        .unwrap()
        + 1;
    assert_eq!(labels[end], Some(Condition::Straight));
    assert!(
        (time(end) - 6.0).abs() < 0.03,
        "corner left at {} s",
        time(end)
    );
}
