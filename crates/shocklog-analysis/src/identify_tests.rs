//! Roll identification tests: linear second-order systems with known answers, weak and
//! short excitation, road-like disturbance.

use super::*;

/// Simulates phi'' + 2 zeta w phi' + w^2 phi = b a_y at 500 Hz with a sinusoid sweep.
fn second_order(
    zeta: f64,
    fn_hz: f64,
    gain_deg_per_g: f64,
    seconds: f64,
) -> (Vec<f64>, Vec<f64>) {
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
    let result = identify_roll(
        &phi,
        &ay,
        &[(0, phi.len())],
        "test",
        &FitSettings::new(500.0),
    );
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
    let result = identify_roll(
        &phi_weak,
        &weak,
        &[(0, phi.len())],
        "test",
        &FitSettings::new(500.0),
    );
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
