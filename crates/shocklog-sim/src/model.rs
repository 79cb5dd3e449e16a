//! The physical model: one half-car per axle (body heave `z`, body roll `phi`, left and
//! right wheel heights), 4 degrees of freedom, integrated with fixed-step RK4.
//!
//! Signs and coordinates (all from static equilibrium, so gravity cancels):
//! - vertical positions up positive; `phi` positive raises the left side (the body rolls
//!   to the right, as in a left turn with `a_y > 0` to the left);
//! - body at a corner: `z_bl = z + phi*T/2`, `z_br = z - phi*T/2`;
//! - wheel travel (suspension, compression positive): `s = z_wheel - z_body_corner`;
//! - a suspension force `Q` (compression positive) pushes the body up and the wheel down;
//! - tyres are linear springs on the road height under them that cannot pull: the tyre's
//!   load is its static load, plus the geometric lateral load transfer, plus the rate times
//!   its deflection from static, and never below zero (a wheel leaves the road over a kerb
//!   or a crest and lands again). While every tyre is loaded the model is linear in its
//!   springs, and the truth's modes are that small-motion linearisation.

use shocklog_vehicle::damper::{DamperModel, Direction};

/// State of one axle: `[z, phi, z_wl, z_wr, dz, dphi, dz_wl, dz_wr]` (m, rad, m/s, rad/s).
pub(crate) type State = [f64; 8];

/// A damper force law at the damper: force (N, compression positive) of a damper velocity
/// (m/s, compression positive); the force always opposes the motion.
#[derive(Clone, Debug)]
pub(crate) enum DamperLaw {
    /// Dyno table at fixed clicks: force piecewise-linear through the origin, the last
    /// segment extended beyond the table, exactly as `DamperModel::force`.
    Table(TableCurve),
    /// A linear damper (the physics tests).
    #[cfg_attr(not(test), allow(dead_code))]
    Linear {
        compression_ns_per_m: f64,
        rebound_ns_per_m: f64,
    },
}

impl DamperLaw {
    #[inline]
    pub(crate) fn force_n(&self, velocity_m_s: f64) -> f64 {
        match self {
            DamperLaw::Table(curve) => curve.force_n(velocity_m_s),
            DamperLaw::Linear {
                compression_ns_per_m,
                rebound_ns_per_m,
            } => {
                if velocity_m_s >= 0.0 {
                    compression_ns_per_m * velocity_m_s
                } else {
                    rebound_ns_per_m * velocity_m_s
                }
            }
        }
    }
}

/// One damper's force curves at its clicks, copied out of the dyno model so the
/// integrator's inner loop does no map look-ups.
#[derive(Clone, Debug)]
pub(crate) struct TableCurve {
    velocities_m_s: Vec<f64>,
    compression_n: Vec<f64>,
    rebound_n: Vec<f64>,
}

impl TableCurve {
    /// `None` when a setpoint is not in the model.
    pub(crate) fn new(model: &DamperModel, compression: u32, rebound: u32) -> Option<TableCurve> {
        let velocities_m_s = model.velocities_m_s().to_vec();
        let row = |direction: Direction, setpoint: u32| -> Option<Vec<f64>> {
            velocities_m_s
                .iter()
                .map(|&v| model.force(direction, setpoint, v).map(|f| f.force_n))
                .collect()
        };
        Some(TableCurve {
            compression_n: row(Direction::Compression, compression)?,
            rebound_n: row(Direction::Rebound, rebound)?,
            velocities_m_s,
        })
    }

    #[inline]
    fn force_n(&self, velocity_m_s: f64) -> f64 {
        let speed = velocity_m_s.abs();
        let forces = if velocity_m_s >= 0.0 {
            &self.compression_n
        } else {
            &self.rebound_n
        };
        let magnitude = interpolate(&self.velocities_m_s, forces, speed);
        if velocity_m_s >= 0.0 {
            magnitude
        } else {
            -magnitude
        }
    }
}

/// Same rule as `vehicle::damper`: through the origin, last segment extended, >= 0.
#[inline]
fn interpolate(velocities: &[f64], forces: &[f64], speed: f64) -> f64 {
    let (mut v0, mut f0) = (0.0, 0.0);
    for (&v1, &f1) in velocities.iter().zip(forces) {
        if speed <= v1 {
            return f0 + (speed - v0) * (f1 - f0) / (v1 - v0);
        }
        (v0, f0) = (v1, f1);
    }
    let n = velocities.len();
    let (va, fa) = if n >= 2 {
        (velocities[n - 2], forces[n - 2])
    } else {
        (0.0, 0.0)
    };
    (f0 + (f0 - fa) / (v0 - va) * (speed - v0)).max(0.0)
}

/// The heave (third) damper of an axle.
#[derive(Clone, Debug)]
pub(crate) struct HeaveDamperModel {
    pub motion_ratio: f64,
    pub law: DamperLaw,
}

/// Everything the equations of one axle need, SI.
#[derive(Clone, Debug)]
pub(crate) struct AxleModel {
    pub sprung_mass_kg: f64,
    /// Unsprung mass of one corner (half the axle's).
    pub corner_unsprung_mass_kg: f64,
    pub roll_inertia_kg_m2: f64,
    pub track_m: f64,
    /// Corner spring at the wheel, `K_s / MR_s^2`.
    pub corner_wheel_rate_n_per_m: f64,
    pub corner_damper_motion_ratio: f64,
    pub corner_damper: DamperLaw,
    /// Heave spring, total at the wheels for mean travel: `K_s3 / MR3^2` (0 without one).
    pub heave_spring_rate_n_per_m: f64,
    pub heave_damper: Option<HeaveDamperModel>,
    /// Anti-roll bar about the roll axis, N*m/rad.
    pub anti_roll_bar_nm_per_rad: f64,
    pub tyre_rate_n_per_m: f64,
    /// Static load of one tyre, N: half the axle's sprung and unsprung weight.
    pub static_tyre_load_n: f64,
    /// Geometric lateral load transfer per tyre per m/s^2 of lateral acceleration,
    /// `(m_s h_RC + m_u R_t) / T`, N*s^2/m: taken off the left tyre in a left turn.
    pub geometric_transfer_n_per_m_s2: f64,
    /// Sprung CG height over this axle's roll centre, m.
    pub roll_arm_m: f64,
}

/// External loads on one axle's body.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Loads {
    /// Road heights under the left and right tyres, m.
    pub road_left_m: f64,
    pub road_right_m: f64,
    /// Roll moment on the body (`m_s a_y h_RM`), N*m, positive raises the left side.
    pub roll_moment_nm: f64,
    /// Vertical force on the body (longitudinal load transfer), N, up positive.
    pub heave_force_n: f64,
    /// Load on the left and right tyres besides the static load and the suspension's,
    /// N: the geometric lateral load transfer through the roll centre and the unsprung
    /// masses, which the links carry straight to the tyres. It moves no body coordinate
    /// and only decides when a tyre lifts off.
    pub tyre_load_transfer_n: [f64; 2],
}

/// The suspension at one instant: travels, velocities and forces, as the sensors and the
/// truth see them.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Suspension {
    /// Wheel travel, left and right, compression positive, m.
    pub travel_m: [f64; 2],
    /// Wheel travel velocity, m/s.
    pub travel_velocity_m_s: [f64; 2],
    /// Corner damper velocity `ds/dt / MR`, m/s.
    pub damper_velocity_m_s: [f64; 2],
    /// Corner damper force at the damper, N (compression positive).
    pub damper_force_n: [f64; 2],
    /// Heave damper velocity `ds_h/dt / MR3` and force at the damper, when fitted.
    pub heave_damper_velocity_m_s: f64,
    pub heave_damper_force_n: f64,
    /// Total suspension force at each wheel, compression positive, N.
    pub wheel_force_n: [f64; 2],
}

impl AxleModel {
    /// Travels, damper velocities and forces of a state.
    #[inline]
    pub(crate) fn suspension(&self, x: &State) -> Suspension {
        let half_track = 0.5 * self.track_m;
        let s_l = x[2] - (x[0] + x[1] * half_track);
        let s_r = x[3] - (x[0] - x[1] * half_track);
        let sd_l = x[6] - (x[4] + x[5] * half_track);
        let sd_r = x[7] - (x[4] - x[5] * half_track);
        let mr = self.corner_damper_motion_ratio;
        let (vd_l, vd_r) = (sd_l / mr, sd_r / mr);
        let (fd_l, fd_r) = (
            self.corner_damper.force_n(vd_l),
            self.corner_damper.force_n(vd_r),
        );
        let s_h = 0.5 * (s_l + s_r);
        let sd_h = 0.5 * (sd_l + sd_r);
        let (v3, f3, heave_damper_at_wheels) = match &self.heave_damper {
            Some(heave) => {
                let v3 = sd_h / heave.motion_ratio;
                let f3 = heave.law.force_n(v3);
                (v3, f3, f3 / heave.motion_ratio)
            }
            None => (0.0, 0.0, 0.0),
        };
        // Third element: total force on the mean travel, split equally to the two sides.
        let heave_each = 0.5 * (self.heave_spring_rate_n_per_m * s_h + heave_damper_at_wheels);
        let bar = self.anti_roll_bar_nm_per_rad * (s_l - s_r) / (self.track_m * self.track_m);
        let k = self.corner_wheel_rate_n_per_m;
        Suspension {
            travel_m: [s_l, s_r],
            travel_velocity_m_s: [sd_l, sd_r],
            damper_velocity_m_s: [vd_l, vd_r],
            damper_force_n: [fd_l, fd_r],
            heave_damper_velocity_m_s: v3,
            heave_damper_force_n: f3,
            wheel_force_n: [
                k * s_l + fd_l / mr + bar + heave_each,
                k * s_r + fd_r / mr - bar + heave_each,
            ],
        }
    }

    /// Accelerations `[ddz, ddphi, ddz_wl, ddz_wr]` of a state under loads.
    #[inline]
    pub(crate) fn accelerations(&self, x: &State, loads: &Loads) -> [f64; 4] {
        let q = self.suspension(x).wheel_force_n;
        let m_u = self.corner_unsprung_mass_kg;
        let tyre = self.tyre_forces_n(x, loads);
        [
            (q[0] + q[1] + loads.heave_force_n) / self.sprung_mass_kg,
            ((q[0] - q[1]) * 0.5 * self.track_m + loads.roll_moment_nm) / self.roll_inertia_kg_m2,
            (-q[0] + tyre[0]) / m_u,
            (-q[1] + tyre[1]) / m_u,
        ]
    }

    /// Tyre forces on the wheels from static equilibrium (up positive), left and right,
    /// N: the rate times the deflection, but never less than minus the tyre's load without
    /// it (a tyre cannot pull the wheel down to the road).
    #[inline]
    pub(crate) fn tyre_forces_n(&self, x: &State, loads: &Loads) -> [f64; 2] {
        let k_t = self.tyre_rate_n_per_m;
        let road = [loads.road_left_m, loads.road_right_m];
        std::array::from_fn(|side| {
            let preload = (self.static_tyre_load_n + loads.tyre_load_transfer_n[side]).max(0.0);
            (k_t * (road[side] - x[2 + side])).max(-preload)
        })
    }

    #[inline]
    fn derivative(&self, x: &State, loads: &Loads) -> State {
        let a = self.accelerations(x, loads);
        [x[4], x[5], x[6], x[7], a[0], a[1], a[2], a[3]]
    }

    /// One RK4 step of `dt_s` with the loads at the start, middle and end of the step.
    #[inline]
    pub(crate) fn rk4_step(&self, x: &mut State, dt_s: f64, loads: [&Loads; 3]) {
        let add = |x: &State, k: &State, h: f64| -> State {
            let mut out = *x;
            for (o, d) in out.iter_mut().zip(k) {
                *o += h * d;
            }
            out
        };
        let k1 = self.derivative(x, loads[0]);
        let k2 = self.derivative(&add(x, &k1, 0.5 * dt_s), loads[1]);
        let k3 = self.derivative(&add(x, &k2, 0.5 * dt_s), loads[1]);
        let k4 = self.derivative(&add(x, &k3, dt_s), loads[2]);
        for i in 0..8 {
            x[i] += dt_s / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use shocklog_vehicle::default_vehicle;

    #[test]
    fn the_table_curve_is_the_dyno_model() {
        let car = default_vehicle().unwrap();
        let model = &car.front.corner.damper;
        for (c, r) in [(3, 4), (5, 6), (7, 1)] {
            let curve = TableCurve::new(model, c, r).unwrap();
            for i in 0..300 {
                let v = i as f64 * 0.001; // 0 .. 0.3 m/s, beyond the table too
                let want_c = model.force(Direction::Compression, c, v).unwrap().force_n;
                let want_r = model.force(Direction::Rebound, r, v).unwrap().force_n;
                assert!((curve.force_n(v) - want_c).abs() < 1e-9, "{c} {v}");
                assert!((curve.force_n(-v) + want_r).abs() < 1e-9, "{r} {v}");
            }
        }
        assert!(TableCurve::new(model, 9, 4).is_none());
    }
}
