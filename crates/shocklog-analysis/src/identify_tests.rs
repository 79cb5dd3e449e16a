//! Roll identification tests: linear second-order systems with known answers, weak and
//! short excitation, road-like disturbance.

use super::*;

/// Identifies over the whole record, as the summary does.
fn identify_whole(roll_deg: &[f64], lateral_m_s2: &[f64], rate_hz: f64) -> RollIdentification {
    identify_roll(
        roll_deg,
        lateral_m_s2,
        &[(0, roll_deg.len())],
        "test",
        &FitSettings::new(rate_hz),
    )
}

/// Simulates phi'' + 2 zeta w phi' + w^2 phi = b a_y at 500 Hz with a sinusoid sweep.
fn second_order(zeta: f64, fn_hz: f64, gain_deg_per_g: f64, seconds: f64) -> (Vec<f64>, Vec<f64>) {
    let rate = 500.0;
    let sub = 20;
    let dt = 1.0 / (rate * sub as f64);
    let w = 2.0 * std::f64::consts::PI * fn_hz;
    let b = gain_deg_per_g / G * w * w;
    let (mut x, mut v) = (0.0, 0.0);
    let mut phi = Vec::new();
    let mut ay = Vec::new();
    let n = (seconds * rate) as usize;
    for i in 0..n {
        let t = i as f64 / rate;
        // A slalom-like input with harmonics (0.4-3 Hz).
        let a = |t: f64| {
            G * (1.1 * (2.0 * std::f64::consts::PI * 0.45 * t).sin()
                + 0.3 * (2.0 * std::f64::consts::PI * 1.35 * t).sin()
                + 0.1 * (2.0 * std::f64::consts::PI * 2.9 * t).sin())
        };
        phi.push(x);
        ay.push(a(t));
        for k in 0..sub {
            let tk = t + k as f64 * dt;
            let acc = b * a(tk) - 2.0 * zeta * w * v - w * w * x;
            v += acc * dt;
            x += v * dt;
        }
    }
    (phi, ay)
}

#[test]
fn a_known_second_order_roll_is_recovered() {
    let (phi, ay) = second_order(0.45, 9.0, -1.2, 30.0);
    let result = identify_whole(&phi, &ay, 500.0);
    assert_eq!(result.status, FitStatus::Identified, "{result:?}");
    assert!(
        (result.zeta.unwrap() - 0.45).abs() / 0.45 < 0.1,
        "{result:?}"
    );
    assert!(
        (result.natural_frequency_hz.unwrap() - 9.0).abs() / 9.0 < 0.05,
        "{result:?}"
    );
    assert!(
        (result.roll_gradient_deg_per_g.unwrap() - 1.2).abs() < 0.02,
        "{result:?}"
    );
    assert!(result.fit_r_squared.unwrap() > 0.99);
}

#[test]
fn weak_or_short_excitation_is_not_identifiable() {
    let (phi, ay) = second_order(0.45, 9.0, -1.2, 30.0);
    let weak: Vec<f64> = ay.iter().map(|a| a * 0.05).collect();
    let phi_weak: Vec<f64> = phi.iter().map(|p| p * 0.05).collect();
    let result = identify_whole(&phi_weak, &weak, 500.0);
    assert_eq!(result.status, FitStatus::NotIdentifiable);
    assert!(result.reason.unwrap().contains("too weak"));
    let result = identify_roll(&phi, &ay, &[(0, 500)], "test", &FitSettings::new(500.0));
    assert!(result.reason.unwrap().contains("usable"));
}

#[test]
fn the_steady_gradient_is_the_slope() {
    let ay: Vec<f64> = (0..1000).map(|i| (i as f64 / 1000.0) * 1.4 * G).collect();
    let roll: Vec<f64> = ay.iter().map(|a| -0.8 * a / G + 0.1).collect();
    let (gradient, n) = steady_gradient(&roll, &ay, &[(0, 1000)], 500.0).unwrap();
    assert!((gradient - 0.8).abs() < 1e-9);
    assert_eq!(n, 1000);
    // Under 0.1 s of samples: no gradient.
    assert!(steady_gradient(&roll, &ay, &[(900, 949)], 500.0).is_none());
    assert!(steady_gradient(&roll, &ay, &[(900, 950)], 500.0).is_some());
}

/// `phi'' + 2 zeta w phi' + w^2 phi = b a_y(t)` at 200 Hz (RK4 at 2 kHz) for an input of
/// many sines over 0.3-2.9 Hz, plus `disturbance_deg` rms of roll a_y does not explain
/// (three sines off the input's frequencies, as a road would add).
fn broadband(zeta: f64, fn_hz: f64, seconds: f64, disturbance_deg: f64) -> (Vec<f64>, Vec<f64>) {
    let rate = 200.0;
    let sub = 10;
    let dt = 1.0 / (rate * sub as f64);
    let w = 2.0 * PI * fn_hz;
    let b = -1.2 / G * w * w;
    let tones: Vec<(f64, f64)> = (0..27)
        .map(|k| (0.3 + 0.1 * k as f64, (k * k) as f64 * 0.7))
        .collect();
    let a = |t: f64| {
        tones
            .iter()
            .map(|(f, p)| 0.25 * G * (2.0 * PI * f * t + p).sin())
            .sum::<f64>()
    };
    let noise = |t: f64| {
        disturbance_deg
            * ((2.0 * PI * 0.77 * t).sin()
                + (2.0 * PI * 1.93 * t + 1.0).sin()
                + (2.0 * PI * 4.1 * t).sin())
            / 1.5_f64.sqrt()
    };
    let (mut x, mut v) = (0.0, 0.0);
    let (mut phi, mut ay) = (Vec::new(), Vec::new());
    let accel = |t: f64, x: f64, v: f64| b * a(t) - 2.0 * zeta * w * v - w * w * x;
    for i in 0..(seconds * rate) as usize {
        let t = i as f64 / rate;
        phi.push(x + noise(t));
        ay.push(a(t));
        for k in 0..sub {
            let tk = t + k as f64 * dt;
            let (k1x, k1v) = (v, accel(tk, x, v));
            let (k2x, k2v) = (
                v + 0.5 * dt * k1v,
                accel(tk + 0.5 * dt, x + 0.5 * dt * k1x, v + 0.5 * dt * k1v),
            );
            let (k3x, k3v) = (
                v + 0.5 * dt * k2v,
                accel(tk + 0.5 * dt, x + 0.5 * dt * k2x, v + 0.5 * dt * k2v),
            );
            let (k4x, k4v) = (v + dt * k3v, accel(tk + dt, x + dt * k3x, v + dt * k3v));
            x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        }
    }
    (phi, ay)
}

#[test]
fn a_linear_second_order_is_recovered_exactly_from_broadband_a_y() {
    for (zeta, fn_hz) in [(0.3, 8.0), (0.45, 9.0), (0.55, 7.0)] {
        let (phi, ay) = broadband(zeta, fn_hz, 60.0, 0.0);
        let r = identify_whole(&phi, &ay, 200.0);
        assert_eq!(r.status, FitStatus::Identified, "{r:?}");
        assert!((r.zeta.unwrap() / zeta - 1.0).abs() < 0.02, "{zeta}: {r:?}");
        assert!(
            (r.natural_frequency_hz.unwrap() / fn_hz - 1.0).abs() < 0.02,
            "{fn_hz}: {r:?}"
        );
        let [lo, hi] = r.interval.unwrap();
        assert!(lo <= r.zeta.unwrap() && r.zeta.unwrap() <= hi);
    }
}

#[test]
fn roll_a_y_does_not_explain_leaves_zeta_right_and_the_r_squared_low() {
    // Disturbance as large as the a_y-driven roll: the time-domain share explained drops,
    // the frequency response (H1) stays unbiased, and the status follows the interval.
    let (phi, ay) = broadband(0.45, 9.0, 120.0, 1.5);
    let r = identify_whole(&phi, &ay, 200.0);
    assert!(r.fit_r_squared.unwrap() < 0.9, "{r:?}");
    assert!((r.zeta.unwrap() / 0.45 - 1.0).abs() < 0.1, "{r:?}");
    let [lo, hi] = r.interval.unwrap();
    assert!(lo <= 0.45 && 0.45 <= hi, "{r:?}");
}

#[test]
fn an_over_damped_roll_is_not_identifiable() {
    let (phi, ay) = broadband(1.4, 9.0, 60.0, 0.0);
    let r = identify_whole(&phi, &ay, 200.0);
    assert_eq!(r.status, FitStatus::NotIdentifiable, "{r:?}");
    assert!(r.reason.unwrap().contains("heavily damped"));
}
