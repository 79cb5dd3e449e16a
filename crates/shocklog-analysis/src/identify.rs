//! Roll damping from motion alone: the axle's suspension roll angle fitted as a second-
//! order response to lateral acceleration, `phi'' + 2 zeta w_n phi' + w_n^2 phi = b a_y + c`,
//! by least squares (nalgebra) over transient segments, and the steady roll gradient.
//!
//! Road inputs move the roll angle at wheel-hop frequencies that a_y does not explain, so
//! both signals pass the same zero-phase low-pass first; filtering input and output alike
//! keeps the linear relation. The fit quality is the share of roll variance the fitted
//! model reproduces when driven by a_y.

use crate::dsp::{self, least_squares};
use serde::Serialize;
use shocklog_vehicle::units::G;

/// Whether the roll fit gave a figure to act on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum FitStatus {
    /// The fit passed its checks; `zeta` and `natural_frequency_hz` are set.
    #[serde(rename = "identified")]
    Identified,
    /// Not enough excitation or a failed check; `reason` says which.
    #[serde(rename = "not identifiable")]
    NotIdentifiable,
}

/// An axle's roll damping identified from motion: the fitted second-order roll response
/// to lateral acceleration.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RollIdentification {
    /// Identified, or not identifiable (with the reason).
    pub status: FitStatus,
    /// Why the fit is not identifiable, in words; `None` when identified.
    pub reason: Option<String>,
    /// Damping ratio zeta of the fitted roll mode; `None` when no stable fit was found.
    pub zeta: Option<f64>,
    /// Natural frequency f_n of the fitted roll mode, Hz.
    pub natural_frequency_hz: Option<f64>,
    /// Suspension roll per g of lateral acceleration from the fit (`b / w_n^2`), deg/g,
    /// magnitude.
    pub roll_gradient_deg_per_g: Option<f64>,
    /// Share of the (filtered) roll variance the fitted model reproduces from a_y.
    pub fit_r_squared: Option<f64>,
    /// Usable data fitted over (all of roll, a_y and their derivatives valid), s.
    pub duration_s: f64,
    /// Lateral acceleration rms over that data (after the prefilter), g: the
    /// excitation.
    pub lateral_rms_g: f64,
    /// The conditions fitted over, in words (`slalom`, or the cornering conditions).
    pub segments: &'static str,
    /// The fitted equation and the sample runs it was fitted over, for the report's fit
    /// plot (not in summary.json).
    #[serde(skip)]
    pub(crate) model: Option<FitModel>,
}

/// `phi'' + a1 phi' + a0 phi = b a_y + c` as fitted, with the runs used.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FitModel {
    pub(crate) two_zeta_w: f64,
    pub(crate) w2: f64,
    pub(crate) b: f64,
    pub(crate) c: f64,
    pub(crate) runs: Vec<(usize, usize)>,
}

/// The settings of the fit.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FitSettings {
    pub(crate) rate_hz: f64,
    /// Length of each of the two moving averages of the pre-filter, s.
    pub(crate) prefilter_s: f64,
    /// Savitzky-Golay window for the derivatives, s.
    pub(crate) derivative_window_s: f64,
    pub(crate) min_duration_s: f64,
    pub(crate) min_lateral_rms_g: f64,
    pub(crate) min_r_squared: f64,
}

impl FitSettings {
    pub(crate) fn new(rate_hz: f64) -> FitSettings {
        FitSettings {
            rate_hz,
            prefilter_s: 0.2,
            derivative_window_s: 0.1,
            min_duration_s: 3.0,
            min_lateral_rms_g: 0.15,
            min_r_squared: 0.8,
        }
    }
}

fn not_identifiable(
    reason: String,
    duration_s: f64,
    lateral_rms_g: f64,
    segments: &'static str,
) -> RollIdentification {
    RollIdentification {
        status: FitStatus::NotIdentifiable,
        reason: Some(reason),
        zeta: None,
        natural_frequency_hz: None,
        roll_gradient_deg_per_g: None,
        fit_r_squared: None,
        duration_s,
        lateral_rms_g,
        segments,
        model: None,
    }
}

/// Fits the roll response over the sample `runs` (index ranges). `roll_deg` and
/// `lateral_m_s2` share one clock; NaN samples end the usable stretch around them.
pub(crate) fn identify_roll(
    roll_deg: &[f64],
    lateral_m_s2: &[f64],
    runs: &[(usize, usize)],
    segments: &'static str,
    s: &FitSettings,
) -> RollIdentification {
    let (phi, ay) = prefiltered(roll_deg, lateral_m_s2, s);
    let half = ((s.derivative_window_s * s.rate_hz / 2.0).round() as usize).max(3);
    let (Some(d1), Some(d2)) = (
        dsp::savitzky_golay_coefficients(half, 3, 1),
        dsp::savitzky_golay_coefficients(half, 3, 2),
    ) else {
        return not_identifiable("derivative window too short".into(), 0.0, 0.0, segments);
    };
    let phi_dot = dsp::convolve_centred(&phi, &d1, s.rate_hz);
    let phi_ddot = dsp::convolve_centred(&phi, &d2, s.rate_hz * s.rate_hz);
    let mut columns: [Vec<f64>; 4] = Default::default();
    let mut target = Vec::new();
    let mut used_runs: Vec<(usize, usize)> = Vec::new();
    for &(a, b) in runs {
        let mut run_start: Option<usize> = None;
        for i in a..b {
            let valid = [phi[i], ay[i], phi_dot[i], phi_ddot[i]]
                .iter()
                .all(|v| v.is_finite());
            if valid {
                columns[0].push(-phi_dot[i]);
                columns[1].push(-phi[i]);
                columns[2].push(ay[i]);
                columns[3].push(1.0);
                target.push(phi_ddot[i]);
                run_start.get_or_insert(i);
            } else if let Some(start) = run_start.take() {
                used_runs.push((start, i));
            }
        }
        if let Some(start) = run_start {
            used_runs.push((start, b));
        }
    }
    let duration_s = target.len() as f64 / s.rate_hz;
    let lateral_rms_g = if columns[2].is_empty() {
        0.0
    } else {
        let mean = columns[2].iter().sum::<f64>() / columns[2].len() as f64;
        (columns[2].iter().map(|v| (v - mean).powi(2)).sum::<f64>() / columns[2].len() as f64)
            .sqrt()
            / G
    };
    if duration_s < s.min_duration_s {
        return not_identifiable(
            format!(
                "only {duration_s:.1} s of usable transient data (need {:.0} s)",
                s.min_duration_s
            ),
            duration_s,
            lateral_rms_g,
            segments,
        );
    }
    if lateral_rms_g < s.min_lateral_rms_g {
        return not_identifiable(
            format!(
                "lateral excitation too weak: {lateral_rms_g:.2} g rms (need {:.2} g)",
                s.min_lateral_rms_g
            ),
            duration_s,
            lateral_rms_g,
            segments,
        );
    }
    let refs: Vec<&[f64]> = columns.iter().map(Vec::as_slice).collect();
    let Some((theta, _)) = least_squares(&refs, &target) else {
        return not_identifiable(
            "the regression is singular (no independent excitation)".into(),
            duration_s,
            lateral_rms_g,
            segments,
        );
    };
    let (two_zeta_w, w2, b, c) = (theta[0], theta[1], theta[2], theta[3]);
    if !(w2 > 0.0 && two_zeta_w > 0.0) {
        return not_identifiable(
            format!("the fit is not a stable second-order system (2 zeta w_n = {two_zeta_w:.3}, w_n^2 = {w2:.3})"),
            duration_s,
            lateral_rms_g,
            segments,
        );
    }
    let wn = w2.sqrt();
    let zeta = two_zeta_w / (2.0 * wn);
    let fn_hz = wn / (2.0 * std::f64::consts::PI);
    let r_squared = simulated_r_squared(&phi, &ay, &used_runs, two_zeta_w, w2, b, c, s.rate_hz);
    let mut result = RollIdentification {
        status: FitStatus::Identified,
        reason: None,
        zeta: Some(zeta),
        natural_frequency_hz: Some(fn_hz),
        roll_gradient_deg_per_g: Some((b / w2 * G).abs()),
        fit_r_squared: Some(r_squared),
        duration_s,
        lateral_rms_g,
        segments,
        model: Some(FitModel {
            two_zeta_w,
            w2,
            b,
            c,
            runs: used_runs,
        }),
    };
    if r_squared < s.min_r_squared || !(0.3..=40.0).contains(&fn_hz) {
        result.status = FitStatus::NotIdentifiable;
        result.reason = Some(format!(
            "the fitted model explains {:.0} % of the roll (need {:.0} %), f_n {fn_hz:.1} Hz",
            100.0 * r_squared,
            100.0 * s.min_r_squared
        ));
    }
    result
}

/// Roll and a_y through the fit's zero-phase low-pass (the same for both).
pub(crate) fn prefiltered(
    roll_deg: &[f64],
    lateral_m_s2: &[f64],
    s: &FitSettings,
) -> (Vec<f64>, Vec<f64>) {
    let prefilter = ((s.prefilter_s * s.rate_hz).round() as usize).max(1) | 1;
    let smooth = |x: &[f64]| dsp::moving_average(&dsp::moving_average(x, prefilter), prefilter);
    (smooth(roll_deg), smooth(lateral_m_s2))
}

/// The fitted model's roll over one run `a..e` of the prefiltered signals, driven by a_y
/// from the measured state at `a` (RK4), deg; empty for a run under 3 samples.
pub(crate) fn model_response(
    phi: &[f64],
    ay: &[f64],
    (a, e): (usize, usize),
    m: &FitModel,
    rate_hz: f64,
) -> Vec<f64> {
    let mut out = Vec::with_capacity(e.saturating_sub(a));
    if e < a + 3 || e > phi.len() || e > ay.len() {
        return out;
    }
    let dt = 1.0 / rate_hz;
    let mut x = phi[a];
    let mut v = (phi[a + 1] - phi[a]) * rate_hz;
    for i in a..e {
        out.push(x);
        let next = (i + 1).min(e - 1);
        let force = |k: f64| m.b * (ay[i] + k * (ay[next] - ay[i])) + m.c;
        let accel = |x: f64, v: f64, k: f64| force(k) - m.two_zeta_w * v - m.w2 * x;
        let (k1x, k1v) = (v, accel(x, v, 0.0));
        let (k2x, k2v) = (
            v + 0.5 * dt * k1v,
            accel(x + 0.5 * dt * k1x, v + 0.5 * dt * k1v, 0.5),
        );
        let (k3x, k3v) = (
            v + 0.5 * dt * k2v,
            accel(x + 0.5 * dt * k2x, v + 0.5 * dt * k2v, 0.5),
        );
        let (k4x, k4v) = (v + dt * k3v, accel(x + dt * k3x, v + dt * k3v, 1.0));
        x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    }
    out
}

/// Drives the fitted model with a_y over each run (RK4, starting from the measured
/// state) and returns the share of roll variance it reproduces.
#[allow(clippy::too_many_arguments)]
fn simulated_r_squared(
    phi: &[f64],
    ay: &[f64],
    runs: &[(usize, usize)],
    two_zeta_w: f64,
    w2: f64,
    b: f64,
    c: f64,
    rate_hz: f64,
) -> f64 {
    let (mut residual, mut total, mut count, mut sum) = (0.0, 0.0, 0usize, 0.0);
    for &(a, e) in runs {
        for &p in &phi[a..e] {
            sum += p;
            count += 1;
        }
    }
    if count == 0 {
        return 0.0;
    }
    let mean = sum / count as f64;
    let model = FitModel {
        two_zeta_w,
        w2,
        b,
        c,
        runs: Vec::new(),
    };
    for &(a, e) in runs {
        if e - a < 3 {
            continue;
        }
        let response = model_response(phi, ay, (a, e), &model, rate_hz);
        for (i, x) in (a..e).zip(response) {
            residual += (phi[i] - x).powi(2);
            total += (phi[i] - mean).powi(2);
        }
    }
    if total > 0.0 {
        1.0 - residual / total
    } else {
        0.0
    }
}

/// Steady roll gradient: the slope of roll against a_y over the runs (least squares with
/// an intercept), deg/g magnitude, with the samples used (of the signals' clock at
/// `rate_hz`); `None` under 0.1 s of samples or without 0.3 g of lateral acceleration.
pub(crate) fn steady_gradient(
    roll_deg: &[f64],
    lateral_m_s2: &[f64],
    runs: &[(usize, usize)],
    rate_hz: f64,
) -> Option<(f64, usize)> {
    let mut x = Vec::new();
    let mut y = Vec::new();
    for &(a, b) in runs {
        for i in a..b {
            if roll_deg[i].is_finite() && lateral_m_s2[i].is_finite() {
                x.push(lateral_m_s2[i] / G);
                y.push(roll_deg[i]);
            }
        }
    }
    let ones = vec![1.0; x.len()];
    let spread = x.iter().map(|v| v.abs()).fold(0.0, f64::max);
    if (x.len() as f64) < 0.1 * rate_hz || x.len() < 3 || spread < 0.3 {
        return None;
    }
    let (solution, _) = least_squares(&[&x, &ones], &y)?;
    Some((solution[0].abs(), x.len()))
}

#[cfg(test)]
mod tests {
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
}
