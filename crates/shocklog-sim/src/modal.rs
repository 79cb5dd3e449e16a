//! Linearised modes of one axle: the 4-DOF half-car with each damper replaced by a
//! linear one, split exactly into its symmetric (heave) and antisymmetric (roll) halves,
//! each a 2-DOF system (body and wheels), whose eigenvalues give damping ratio and
//! natural frequency of the body mode and of the wheel-hop mode.

use crate::model::AxleModel;
use nalgebra::{Complex, Matrix2, Matrix4};
use serde::{Deserialize, Serialize};
use shocklog_analysis::identify::fit_second_order_response;
use shocklog_vehicle::units::G;

/// One mode: damping ratio and undamped natural frequency.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mode {
    /// Damping ratio (1 is critical; over-damped modes give more).
    pub zeta: f64,
    /// Undamped natural frequency, Hz.
    pub natural_frequency_hz: f64,
}

/// Body and wheel-hop modes of the heave and roll halves of an axle, and two second-order
/// views of the body modes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxleModes {
    /// Body heave from the eigen-analysis of the 4-DOF model (tyres and unsprung masses
    /// included).
    pub heave: Mode,
    /// Body roll, likewise.
    pub roll: Mode,
    /// The wheels moving together, likewise.
    pub heave_wheel_hop: Mode,
    /// The wheels moving against each other, likewise.
    pub roll_wheel_hop: Mode,
    /// Heave of the half-car of damping.md: rigid tyres, no wheel motion
    /// (`zeta = C/(2 sqrt(K m))` with the tyre-free stiffness).
    pub heave_rigid_tyres: Mode,
    /// Roll of that half-car.
    pub roll_rigid_tyres: Mode,
    /// The second-order system the suspension travel (what the pots see) follows at low
    /// frequency: the transfer function from body load to suspension travel expanded to
    /// `s^2`, giving `w^2 = K / (m (1 + K/K_t))` and `2 zeta w = C / (m (1 + K/K_t))`.
    /// This is what a least-squares fit of `phi'' + 2 zeta w phi' + w^2 phi = b a_y` to the
    /// pots' roll identifies when `a_y` is well below the roll frequency. Heave here.
    pub heave_suspension_low_frequency: Mode,
    /// The same low-frequency view in roll.
    pub roll_suspension_low_frequency: Mode,
    /// The second-order model `b / (s^2 + 2 zeta w_n s + w_n^2)` fitted (relative output
    /// error, the identification's own fit) to the exact frequency response from lateral acceleration to suspension roll (what
    /// the pots show) of the linearised roll half (body roll, both wheels, tyres), over
    /// [`ROLL_FIT_BAND_HZ`], the band a driver's lateral acceleration excites. This is the
    /// figure an identification of roll from motion is measured against (issue 14).
    pub roll_frequency_response_fit: Mode,
}

/// The band the truth's roll second-order model is fitted over, Hz: driver inputs (corners,
/// chicanes, slaloms) put lateral acceleration in it; above it a_y has no content to
/// identify anything with.
pub const ROLL_FIT_BAND_HZ: (f64, f64) = (0.2, 3.0);

/// `m x'' + c x' + k x = 0`.
fn second_order(m: f64, c: f64, k: f64) -> Mode {
    let w = (k / m).sqrt();
    Mode {
        zeta: c / (2.0 * (k * m).sqrt()),
        natural_frequency_hz: w / (2.0 * std::f64::consts::PI),
    }
}

/// Linear damper coefficients at the dampers, N*s/m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LinearDampers {
    /// Each corner damper.
    pub corner_ns_per_m: f64,
    /// The heave damper (ignored without one).
    pub heave_ns_per_m: f64,
}

/// The modes of an axle with linear dampers.
pub(crate) fn axle_modes(axle: &AxleModel, dampers: LinearDampers) -> AxleModes {
    let mr = axle.corner_damper_motion_ratio;
    let c_w = dampers.corner_ns_per_m / (mr * mr);
    let k_w = axle.corner_wheel_rate_n_per_m;
    let k_t = axle.tyre_rate_n_per_m;
    let m_u = axle.corner_unsprung_mass_kg;
    let c3_w = match &axle.heave_damper {
        Some(heave) => dampers.heave_ns_per_m / (heave.motion_ratio * heave.motion_ratio),
        None => 0.0,
    };
    // Heave half: body z and mean wheel u; s_h = u - z.
    let k_h = 2.0 * k_w + axle.heave_spring_rate_n_per_m;
    let c_h = 2.0 * c_w + c3_w;
    let heave = two_dof(
        [axle.sprung_mass_kg, 2.0 * m_u],
        Matrix2::new(k_h, -k_h, -k_h, k_h + 2.0 * k_t),
        Matrix2::new(c_h, -c_h, -c_h, c_h),
    );
    // Roll half: body phi and half wheel difference w; d = w - phi T/2 is half the
    // travel difference, the corner elements and the bar act on it.
    let half_t = 0.5 * axle.track_m;
    let k_d = k_w + 2.0 * axle.anti_roll_bar_nm_per_rad / (axle.track_m * axle.track_m);
    let roll = two_dof(
        [axle.roll_inertia_kg_m2, m_u],
        Matrix2::new(
            2.0 * half_t * half_t * k_d,
            -2.0 * half_t * k_d,
            -half_t * k_d,
            k_d + k_t,
        ),
        Matrix2::new(
            2.0 * half_t * half_t * c_w,
            -2.0 * half_t * c_w,
            -half_t * c_w,
            c_w,
        ),
    );
    // Tyre-free stiffness and damping of each half, and the tyres' stiffness in the
    // same coordinate (two tyres in heave; in roll the tyre pair across the track).
    let (k_roll, c_roll) = (2.0 * half_t * half_t * k_d, 2.0 * half_t * half_t * c_w);
    let k_roll_tyres = 2.0 * half_t * half_t * k_t;
    let m_heave = axle.sprung_mass_kg * (1.0 + k_h / (2.0 * k_t));
    let i_roll = axle.roll_inertia_kg_m2 * (1.0 + k_roll / k_roll_tyres);
    AxleModes {
        heave: heave.0,
        heave_wheel_hop: heave.1,
        roll: roll.0,
        roll_wheel_hop: roll.1,
        heave_rigid_tyres: second_order(axle.sprung_mass_kg, c_h, k_h),
        roll_rigid_tyres: second_order(axle.roll_inertia_kg_m2, c_roll, k_roll),
        heave_suspension_low_frequency: second_order(m_heave, c_h, k_h),
        roll_suspension_low_frequency: second_order(i_roll, c_roll, k_roll),
        roll_frequency_response_fit: fit_second_order(
            |f_hz| roll_frequency_response(axle, c_w, f_hz),
            ROLL_FIT_BAND_HZ,
        ),
    }
}

/// Suspension roll `(s_r - s_l)/T` per unit roll moment on the body at `f_hz`, rad/(N*m),
/// of the roll half with the corner dampers linear at `c_w` (at the wheel): the 2x2
/// system `(K - w^2 M + j w C) [phi; w] = [1; 0]` solved, then `phi - w / (T/2)`.
pub(crate) fn roll_frequency_response(axle: &AxleModel, c_w: f64, f_hz: f64) -> Complex<f64> {
    let half_t = 0.5 * axle.track_m;
    let k_d = axle.corner_wheel_rate_n_per_m
        + 2.0 * axle.anti_roll_bar_nm_per_rad / (axle.track_m * axle.track_m);
    let s = Complex::new(0.0, 2.0 * std::f64::consts::PI * f_hz);
    let d = k_d + s * c_w; // one corner's suspension impedance at the wheel
    let m_u = axle.corner_unsprung_mass_kg;
    // Rows: body roll moment; one wheel's vertical force.
    let a11 = s * s * axle.roll_inertia_kg_m2 + d * (2.0 * half_t * half_t);
    let a12 = -d * (2.0 * half_t);
    let a21 = -d * half_t;
    let a22 = s * s * m_u + d + axle.tyre_rate_n_per_m;
    let det = a11 * a22 - a12 * a21;
    let phi = a22 / det;
    let w = -a21 / det;
    phi - w / half_t
}

/// Fit of `b / (s^2 + a1 s + a0)` to a frequency response over `band` (200 equally
/// spaced frequencies) by the identification's own fit
/// ([`shocklog_analysis::identify::fit_second_order_response`]): the output error
/// relative to `|H|` at each frequency, what the identification's coherence weighting
/// comes to for an exact response of even coherence.
fn fit_second_order(response: impl Fn(f64) -> Complex<f64>, band: (f64, f64)) -> Mode {
    let n = 200;
    let points: Vec<(f64, Complex<f64>, f64)> = (0..n)
        .map(|i| {
            let f = band.0 + (band.1 - band.0) * i as f64 / (n - 1) as f64;
            let h = response(f);
            (2.0 * std::f64::consts::PI * f, h, 1.0 / h.norm_sqr())
        })
        .collect();
    match fit_second_order_response(&points) {
        Some((a0, a1, _)) if a0 > 0.0 => {
            let w = a0.sqrt();
            Mode {
                zeta: a1 / (2.0 * w),
                natural_frequency_hz: w / (2.0 * std::f64::consts::PI),
            }
        }
        _ => Mode {
            zeta: f64::NAN,
            natural_frequency_hz: f64::NAN,
        },
    }
}

/// `diag(m) x'' + C x' + K x = 0`: the body (slower) and wheel (faster) modes.
fn two_dof(m: [f64; 2], k: Matrix2<f64>, c: Matrix2<f64>) -> (Mode, Mode) {
    let mut a = Matrix4::<f64>::zeros();
    a[(0, 2)] = 1.0;
    a[(1, 3)] = 1.0;
    for i in 0..2 {
        for j in 0..2 {
            a[(2 + i, j)] = -k[(i, j)] / m[i];
            a[(2 + i, 2 + j)] = -c[(i, j)] / m[i];
        }
    }
    let eigenvalues: Vec<Complex<f64>> = a.complex_eigenvalues().iter().copied().collect();
    let mut modes = pair_modes(&eigenvalues);
    modes.sort_by(|x, y| x.natural_frequency_hz.total_cmp(&y.natural_frequency_hz));
    let nan = Mode {
        zeta: f64::NAN,
        natural_frequency_hz: f64::NAN,
    };
    (
        modes.first().copied().unwrap_or(nan),
        modes.get(1).copied().unwrap_or(nan),
    )
}

/// Groups eigenvalues into modes: each complex pair is one under-damped mode; real
/// eigenvalues (over-damped modes) are paired in order of magnitude, `w_n^2 = l1 l2`,
/// `2 zeta w_n = -(l1 + l2)`.
fn pair_modes(eigenvalues: &[Complex<f64>]) -> Vec<Mode> {
    let scale = eigenvalues.iter().map(|l| l.norm()).fold(0.0, f64::max);
    let tolerance = 1e-9 * scale.max(1.0);
    let mut modes = Vec::new();
    let mut reals = Vec::new();
    for l in eigenvalues {
        if l.im > tolerance {
            let w = l.norm();
            modes.push(Mode {
                zeta: -l.re / w,
                natural_frequency_hz: w / (2.0 * std::f64::consts::PI),
            });
        } else if l.im.abs() <= tolerance {
            reals.push(l.re);
        }
    }
    reals.sort_by(|a, b| b.total_cmp(a)); // least negative (slowest) first
    for pair in reals.chunks(2) {
        if let [l1, l2] = pair {
            let w = (l1 * l2).max(0.0).sqrt();
            modes.push(Mode {
                zeta: -(l1 + l2) / (2.0 * w),
                natural_frequency_hz: w / (2.0 * std::f64::consts::PI),
            });
        }
    }
    modes
}

/// Static roll per g of the linear axle model, deg/g: (body to road, suspension).
pub(crate) fn static_roll_per_g_deg(axle: &AxleModel) -> (f64, f64) {
    // Roll half at rest: [T^2/2 k_d, -T k_d; -T/2 k_d, k_d + k_t] [phi; w] = [M; 0].
    let t = axle.track_m;
    let k_d = axle.corner_wheel_rate_n_per_m + 2.0 * axle.anti_roll_bar_nm_per_rad / (t * t);
    let k_t = axle.tyre_rate_n_per_m;
    let moment = axle.sprung_mass_kg * G * axle.roll_arm_m;
    let (a, b, c, d) = (0.5 * t * t * k_d, -t * k_d, -0.5 * t * k_d, k_d + k_t);
    let det = a * d - b * c;
    let phi = d * moment / det;
    let w = -c * moment / det;
    // Suspension roll (s_r - s_l)/T = -2 (w - phi T/2) / T.
    let suspension = -2.0 * (w - 0.5 * phi * t) / t;
    (phi.to_degrees(), suspension.to_degrees())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Complex;

    #[test]
    fn a_one_dof_pair_gives_its_zeta_and_frequency() {
        // s^2 + 2*0.3*10 s + 100: roots -3 +- 9.539i.
        let root = Complex::new(-3.0, (100.0_f64 - 9.0).sqrt());
        let modes = pair_modes(&[root, root.conj()]);
        assert_eq!(modes.len(), 1);
        assert!((modes[0].zeta - 0.3).abs() < 1e-12);
        assert!((modes[0].natural_frequency_hz * 2.0 * std::f64::consts::PI - 10.0).abs() < 1e-9);
        // Over-damped: zeta 2, w_n 10: roots -10(2 +- sqrt 3).
        let s3 = 3.0_f64.sqrt();
        let modes = pair_modes(&[
            Complex::new(-10.0 * (2.0 - s3), 0.0),
            Complex::new(-10.0 * (2.0 + s3), 0.0),
        ]);
        assert!((modes[0].zeta - 2.0).abs() < 1e-9, "{modes:?}");
    }

    #[test]
    fn stiff_tyres_give_the_quarter_car_textbook_values() {
        // Body on a spring k and damper c over a rigid wheel: w = sqrt(k/m).
        let (m, k, c) = (100.0, 40_000.0, 1_200.0);
        let (body, _) = two_dof(
            [m, 10.0],
            Matrix2::new(k, -k, -k, k + 1e9),
            Matrix2::new(c, -c, -c, c),
        );
        let w = (k / m).sqrt();
        assert!((body.natural_frequency_hz * 2.0 * std::f64::consts::PI / w - 1.0).abs() < 1e-3);
        assert!((body.zeta / (c / (2.0 * (k * m).sqrt())) - 1.0).abs() < 1e-3);
    }
}
