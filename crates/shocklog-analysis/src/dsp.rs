//! Filters on uniformly sampled data: Savitzky-Golay smoothing and derivatives, a
//! zero-phase moving average. Samples marked invalid (NaN) poison only the windows they
//! fall in, so a gap never leaks into neighbouring estimates.

use nalgebra::{DMatrix, DVector};

/// Savitzky-Golay convolution coefficients for derivative `derivative` (0 = smoothing)
/// of a centred window of `half_width * 2 + 1` samples with a polynomial of `order`,
/// for unit sample spacing. `None` when the window is too short for the order.
pub fn savitzky_golay_coefficients(
    half_width: usize,
    order: usize,
    derivative: usize,
) -> Option<Vec<f64>> {
    let n = 2 * half_width + 1;
    if order >= n || derivative > order {
        return None;
    }
    // Least squares of a polynomial over offsets -m..=m, scaled to u = k/m in -1..=1 so
    // the normal equations stay well conditioned at high orders and long windows; the
    // coefficients of the derivative at 0 are row `derivative` of (A^T A)^-1 A^T times
    // derivative! / m^derivative.
    let m = half_width.max(1) as f64;
    let a = DMatrix::from_fn(n, order + 1, |row, power| {
        ((row as f64 - half_width as f64) / m).powi(power as i32)
    });
    let normal = a.transpose() * &a;
    let inverse = normal.try_inverse()?;
    let projection = inverse * a.transpose();
    let factorial: f64 = (1..=derivative).map(|k| k as f64).product();
    let scale = factorial / m.powi(derivative as i32);
    Some(
        (0..n)
            .map(|column| projection[(derivative, column)] * scale)
            .collect(),
    )
}

/// Applies centred coefficients; output is NaN where the window reaches past the ends or
/// covers a NaN.
#[cfg(test)]
pub(crate) fn convolve_centred(values: &[f64], coefficients: &[f64], scale: f64) -> Vec<f64> {
    let mut out = Vec::new();
    convolve_centred_into(values, coefficients, scale, &mut out);
    out
}

/// [`convolve_centred`] into `out` (cleared first), so a caller can give it a buffer it
/// has done with: a session-length vector is cheaper reused than freshly paged in.
pub(crate) fn convolve_centred_into(
    values: &[f64],
    coefficients: &[f64],
    scale: f64,
    out: &mut Vec<f64>,
) {
    let half = coefficients.len() / 2;
    out.clear();
    out.resize(values.len(), f64::NAN);
    if values.len() < coefficients.len() {
        return;
    }
    if let Some(slope) = linear_ramp(coefficients) {
        ramp_convolve(values, half, slope * scale, out);
        return;
    }
    for (i, slot) in out
        .iter_mut()
        .enumerate()
        .take(values.len() - half)
        .skip(half)
    {
        let window = &values[i - half..=i + half];
        let sum: f64 = window.iter().zip(coefficients).map(|(v, c)| v * c).sum();
        *slot = sum * scale;
    }
}

/// `c` when the coefficients are `c * k` for `k = -half..=half` (the Savitzky-Golay first
/// derivative of order 1 or 2 is), so the convolution can run on sums in O(n).
fn linear_ramp(coefficients: &[f64]) -> Option<f64> {
    let half = coefficients.len() / 2;
    if coefficients.len() % 2 == 0 || half == 0 {
        return None;
    }
    let c = coefficients[half + 1];
    let fits = coefficients
        .iter()
        .enumerate()
        .all(|(i, &v)| (v - c * (i as f64 - half as f64)).abs() <= 1e-12 * c.abs().max(1e-300));
    (fits && c != 0.0).then_some(c)
}

/// `out[i] = c * sum_k k * x[i+k]` over finite windows, NaN where the window holds a NaN,
/// by running sums `S0 = sum x`, `S1 = sum k x`: `S1' = S1 - S0 + (h+1) x[i-h] + h x[i+h+1]`.
/// The sums restart at every NaN and every 4096 samples, so rounding cannot build up.
fn ramp_convolve(values: &[f64], half: usize, c: f64, out: &mut [f64]) {
    let n = values.len();
    let h = half as f64;
    let mut i = half;
    while i + half < n {
        // Start a run at centre i: the window must be all finite.
        let window = &values[i - half..=i + half];
        if let Some(bad) = window.iter().rposition(|v| !v.is_finite()) {
            // Skip past the NaN: the first centre whose window excludes it.
            i = i - half + bad + 1 + half;
            continue;
        }
        let mut s0: f64 = window.iter().sum();
        let mut s1: f64 = window
            .iter()
            .enumerate()
            .map(|(k, &v)| (k as f64 - h) * v)
            .sum();
        let run_end = (i + 4096).min(n - half);
        loop {
            out[i] = c * s1;
            if i + 1 >= run_end {
                i += 1;
                break;
            }
            let leaving = values[i - half];
            let entering = values[i + half + 1];
            if !entering.is_finite() {
                i += 1;
                break;
            }
            s1 = s1 - s0 + (h + 1.0) * leaving + h * entering;
            s0 = s0 - leaving + entering;
            i += 1;
        }
    }
}

/// The Savitzky-Golay first derivative of `values` sampled at `rate_hz`, window
/// `window_samples` (odd), polynomial `order`.
#[cfg(test)]
pub(crate) fn savitzky_golay_derivative(
    values: &[f64],
    rate_hz: f64,
    window_samples: usize,
    order: usize,
) -> Option<Vec<f64>> {
    let coefficients = savitzky_golay_coefficients(window_samples / 2, order, 1)?;
    Some(convolve_centred(values, &coefficients, rate_hz))
}

/// The gain of a centred, antisymmetric derivative filter at `f_hz` relative to an
/// ideal differentiator's (1 passes the velocity whole).
pub(crate) fn derivative_gain(coefficients: &[f64], rate_hz: f64, f_hz: f64) -> f64 {
    let half = (coefficients.len() / 2) as f64;
    // H(w) = sum c_k e^{-j w k}; for antisymmetric c this is -j sum c_k sin(w k).
    let w = 2.0 * std::f64::consts::PI * f_hz / rate_hz;
    let sum: f64 = coefficients
        .iter()
        .enumerate()
        .map(|(i, c)| c * (w * (i as f64 - half)).sin())
        .sum();
    sum.abs() * rate_hz / (2.0 * std::f64::consts::PI * f_hz)
}

/// Frequency where the derivative filter's gain has fallen 3 dB below an ideal
/// differentiator's, Hz (found numerically on the coefficients).
pub(crate) fn derivative_cutoff_hz(coefficients: &[f64], rate_hz: f64) -> f64 {
    let mut f = rate_hz / 2000.0;
    while f < rate_hz / 2.0 {
        if derivative_gain(coefficients, rate_hz, f) < std::f64::consts::FRAC_1_SQRT_2 {
            return f;
        }
        f += rate_hz / 2000.0;
    }
    rate_hz / 2.0
}

/// Zero-phase moving average of `window` samples (odd); NaN poisons its windows.
/// A running sum, so the cost does not grow with the window.
pub(crate) fn moving_average(values: &[f64], window: usize) -> Vec<f64> {
    let window = window.max(1) | 1;
    let half = window / 2;
    let mut out = vec![f64::NAN; values.len()];
    if values.len() < window {
        return out;
    }
    let (mut sum, mut nans) = (0.0, 0usize);
    let add = |v: f64, sum: &mut f64, nans: &mut usize, sign: f64| {
        if v.is_finite() {
            *sum += sign * v;
        } else if sign > 0.0 {
            *nans += 1;
        } else {
            *nans -= 1;
        }
    };
    for &v in &values[..window] {
        add(v, &mut sum, &mut nans, 1.0);
    }
    for i in half..values.len() - half {
        if i > half {
            add(values[i + half], &mut sum, &mut nans, 1.0);
            add(values[i - half - 1], &mut sum, &mut nans, -1.0);
        }
        if nans == 0 {
            out[i] = sum / window as f64;
        }
    }
    out
}

/// Least squares `y = X b` (columns of X given), via the normal equations. `None` when
/// the system is singular.
pub(crate) fn least_squares(columns: &[&[f64]], y: &[f64]) -> Option<(Vec<f64>, f64)> {
    let n = y.len();
    let k = columns.len();
    if n <= k {
        return None;
    }
    let x = DMatrix::from_fn(n, k, |row, column| columns[column][row]);
    let y = DVector::from_column_slice(y);
    let normal = x.transpose() * &x;
    let rhs = x.transpose() * &y;
    let solution = normal.clone().cholesky()?.solve(&rhs);
    let residual = &y - &x * &solution;
    let mean = y.mean();
    let total: f64 = y.iter().map(|v| (v - mean).powi(2)).sum();
    let r_squared = if total > 0.0 {
        1.0 - residual.norm_squared() / total
    } else {
        0.0
    };
    Some((solution.iter().copied().collect(), r_squared))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The direct convolution, for comparison with the running-sum path.
    fn direct(values: &[f64], coefficients: &[f64], scale: f64) -> Vec<f64> {
        let half = coefficients.len() / 2;
        (0..values.len())
            .map(|i| {
                if i < half || i + half >= values.len() {
                    return f64::NAN;
                }
                let window = &values[i - half..=i + half];
                window
                    .iter()
                    .zip(coefficients)
                    .map(|(v, c)| v * c)
                    .sum::<f64>()
                    * scale
            })
            .collect()
    }

    #[test]
    fn running_sums_match_the_direct_convolution_across_nans_and_restarts() {
        let mut values: Vec<f64> = (0..10_000)
            .map(|i| 20.0 + 5.0 * (i as f64 * 0.013).sin() + 0.01 * ((i * 7919) % 13) as f64)
            .collect();
        for i in [3, 500, 501, 4100, 9990] {
            values[i] = f64::NAN;
        }
        for order in [1, 2] {
            let coefficients = savitzky_golay_coefficients(6, order, 1).unwrap();
            assert!(
                linear_ramp(&coefficients).is_some(),
                "order {order} is a ramp"
            );
            let fast = convolve_centred(&values, &coefficients, 500.0);
            let slow = direct(&values, &coefficients, 500.0);
            for (i, (a, b)) in fast.iter().zip(&slow).enumerate() {
                assert_eq!(a.is_nan(), b.is_nan(), "sample {i}");
                if a.is_finite() {
                    // Rounding of the running sums: far below a micrometre per second.
                    assert!((a - b).abs() < 1e-6, "sample {i}: {a} vs {b}");
                }
            }
        }
        // Order 3 and 4 are not ramps: the direct path.
        assert!(linear_ramp(&savitzky_golay_coefficients(6, 3, 1).unwrap()).is_none());
    }

    #[test]
    fn quadratic_derivative_coefficients_are_the_classic_ones() {
        // Order 2, 5 points: (-2, -1, 0, 1, 2) / 10.
        let c = savitzky_golay_coefficients(2, 2, 1).unwrap();
        for (got, want) in c.iter().zip([-0.2, -0.1, 0.0, 0.1, 0.2]) {
            assert!((got - want).abs() < 1e-12, "{c:?}");
        }
        // Smoothing, order 2, 5 points: (-3, 12, 17, 12, -3) / 35.
        let c = savitzky_golay_coefficients(2, 2, 0).unwrap();
        for (got, want) in c.iter().zip([-3.0, 12.0, 17.0, 12.0, -3.0]) {
            assert!((got - want / 35.0).abs() < 1e-12);
        }
        assert!(
            savitzky_golay_coefficients(1, 3, 1).is_none(),
            "3 points cannot fit a cubic"
        );
    }

    #[test]
    fn the_derivative_of_a_sine_is_its_cosine() {
        let rate = 500.0;
        let f = 2.0;
        let x: Vec<f64> = (0..1000)
            .map(|i| (2.0 * std::f64::consts::PI * f * i as f64 / rate).sin())
            .collect();
        let v = savitzky_golay_derivative(&x, rate, 13, 2).unwrap();
        for (i, got) in v.iter().enumerate().take(980).skip(20) {
            let want = 2.0
                * std::f64::consts::PI
                * f
                * (2.0 * std::f64::consts::PI * f * i as f64 / rate).cos();
            assert!(
                (got - want).abs() < 0.01 * 2.0 * std::f64::consts::PI * f,
                "{i}: {got} vs {want}"
            );
        }
        assert!(v[0].is_nan() && v[999].is_nan());
    }

    #[test]
    fn nan_poisons_only_its_windows() {
        let mut x = vec![1.0; 50];
        x[25] = f64::NAN;
        let v = savitzky_golay_derivative(&x, 100.0, 5, 2).unwrap();
        assert!(v[23].is_nan() && v[27].is_nan());
        assert!(v[22].abs() < 1e-9 && v[28].abs() < 1e-9);
    }

    #[test]
    fn cutoff_shrinks_with_the_window() {
        let rate = 500.0;
        let short = derivative_cutoff_hz(&savitzky_golay_coefficients(3, 2, 1).unwrap(), rate);
        let long = derivative_cutoff_hz(&savitzky_golay_coefficients(12, 2, 1).unwrap(), rate);
        assert!(long < short, "{long} < {short}");
        // A 25-point linear-fit slope at 500 Hz passes about 0.443 * 500 / 25 ~ 9-10 Hz.
        assert!((5.0..15.0).contains(&long), "{long}");
    }

    #[test]
    fn the_running_moving_average_equals_the_convolution() {
        let mut x: Vec<f64> = (0..200)
            .map(|i| (i as f64 * 0.37).sin() * 10.0 + i as f64)
            .collect();
        x[120] = f64::NAN;
        let fast = moving_average(&x, 9);
        let slow = convolve_centred(&x, &[1.0 / 9.0; 9], 1.0);
        for (a, b) in fast.iter().zip(&slow) {
            assert!(
                (a.is_nan() && b.is_nan()) || (a - b).abs() < 1e-9,
                "{a} {b}"
            );
        }
        assert!(fast[118].is_nan() && fast[124].is_nan() && fast[125].is_finite());
    }

    #[test]
    fn least_squares_recovers_a_line() {
        let x: Vec<f64> = (0..10).map(f64::from).collect();
        let ones = vec![1.0; 10];
        let y: Vec<f64> = x.iter().map(|v| 3.0 * v - 2.0).collect();
        let (b, r2) = least_squares(&[&x, &ones], &y).unwrap();
        assert!((b[0] - 3.0).abs() < 1e-9 && (b[1] + 2.0).abs() < 1e-9);
        assert!((r2 - 1.0).abs() < 1e-12);
    }
}
