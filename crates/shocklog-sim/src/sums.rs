//! The truth's sums, fed from the true damper velocities and forces during the run, and
//! the effective damping, linearised modes and roll gradients made from them
//! (damping.md, "Effective damping measured from a log").

use crate::modal::{self, static_roll_per_g_deg};
use crate::model::{AxleModel, Suspension};
use crate::scenario::Condition;
use crate::truth::{
    AxleEffective, ConditionEffective, DamperEffective, DamperVelocity, DirectionEffective,
    ModalTruth, ModeEffective, RollGradient,
};
use crate::velocity::DamperCounts;
use shocklog_vehicle::design::Design;
use shocklog_vehicle::{AxleId, PerAxle, PerCorner};
use std::collections::BTreeMap;

/// Conditions, and the index of the sums over all samples after them.
const ALL: usize = Condition::ALL.len();
/// The index of the sums over every sample but the standstill, after `ALL`: what the
/// roll identification is fitted over, and so what the modes are linearised over.
const MOVING: usize = ALL + 1;

/// Energy sums of one force against one velocity: `sum(F v)`, `sum(v^2)` and the count,
/// SI.
#[derive(Clone, Copy, Debug, Default)]
struct Sums {
    fv: f64,
    v2: f64,
    n: u64,
}

impl Sums {
    #[inline]
    fn add(&mut self, force: f64, velocity: f64) {
        self.fv += force * velocity;
        self.v2 += velocity * velocity;
        self.n += 1;
    }

    fn merged(a: Sums, b: Sums) -> Sums {
        Sums {
            fv: a.fv + b.fv,
            v2: a.v2 + b.v2,
            n: a.n + b.n,
        }
    }

    /// The energy-equivalent linear coefficient `sum(F v)/sum(v^2)`; none without motion.
    fn coefficient(&self) -> Option<f64> {
        (self.n > 0 && self.v2 > 0.0).then(|| self.fv / self.v2)
    }
}

/// Sums of one damper, [compression, rebound].
type DamperSums = [Sums; 2];

/// A damper sample into the sums of its direction (compression is `v >= 0`).
#[inline]
fn add_damper(sums: &mut DamperSums, force: f64, velocity: f64) {
    let i = usize::from(velocity < 0.0);
    sums[i].add(force, velocity);
}

/// Sums of one condition.
#[derive(Clone, Copy, Debug, Default)]
struct ConditionSums {
    /// Pot-rate samples (of the front axle; the rear has as many).
    samples: u64,
    /// Corner dampers at the damper, `[axle][side]`.
    corners: PerAxle<[DamperSums; 2]>,
    /// Heave dampers at the damper, per axle.
    heave_dampers: PerAxle<DamperSums>,
    /// Heave mode per axle: total wheel force against mean wheel travel velocity.
    heave_mode: PerAxle<Sums>,
    /// Roll mode per axle: roll moment against suspension roll rate.
    roll_mode: PerAxle<Sums>,
}

/// What the effective figures are divided by, per axle.
#[derive(Clone, Copy, Debug)]
struct Normalisation {
    corner_motion_ratio: f64,
    heave_motion_ratio: Option<f64>,
    /// Critical damping per corner, N*s/m.
    critical_ns_per_m: f64,
    /// Critical roll damping, N*m*s/rad.
    critical_roll_nms_per_rad: f64,
}

/// The figures of one damper direction; `scale` turns a coefficient into a ratio.
fn direction(sums: Sums, scale: f64) -> DirectionEffective {
    let c = sums.coefficient();
    DirectionEffective {
        samples: sums.n,
        c_eq_ns_per_m: c,
        zeta_eff: c.map(|c| c / scale),
        rms_velocity_mm_s: (sums.n > 0).then(|| (sums.v2 / sums.n as f64).sqrt() * 1000.0),
    }
}

/// One damper's figures; `zeta = c_eq / (MR^2 Cc)`.
fn damper_effective(sums: &DamperSums, motion_ratio: f64, critical: f64) -> DamperEffective {
    let scale = motion_ratio * motion_ratio * critical;
    DamperEffective {
        compression: direction(sums[0], scale),
        rebound: direction(sums[1], scale),
        both: direction(Sums::merged(sums[0], sums[1]), scale),
    }
}

impl ConditionSums {
    /// The effective figures of this condition's samples.
    fn effective(&self, norm: &PerAxle<Normalisation>, pot_rate_hz: f64) -> ConditionEffective {
        let mode = |sums: Sums, critical: f64| {
            let c = sums.coefficient();
            ModeEffective {
                coefficient: c,
                critical,
                zeta: c.map(|c| c / critical),
            }
        };
        let axle = |id: AxleId| AxleEffective {
            heave: mode(self.heave_mode[id], 2.0 * norm[id].critical_ns_per_m),
            roll: mode(self.roll_mode[id], norm[id].critical_roll_nms_per_rad),
        };
        let heave = |id: AxleId| {
            norm[id]
                .heave_motion_ratio
                .map(|mr| damper_effective(&self.heave_dampers[id], mr, norm[id].critical_ns_per_m))
        };
        ConditionEffective {
            samples: self.samples,
            duration_s: self.samples as f64 / pot_rate_hz,
            corners: PerCorner::from_fn(|c| {
                let a = c.axle();
                damper_effective(
                    &self.corners[a][c.side()],
                    norm[a].corner_motion_ratio,
                    norm[a].critical_ns_per_m,
                )
            }),
            heave_dampers: PerAxle::from_fn(heave),
            axles: PerAxle::from_fn(axle),
        }
    }
}

/// Everything the truth accumulates over a session.
#[derive(Clone, Debug)]
pub(crate) struct TruthSums {
    /// Per condition (`Condition as usize`), then all samples, then all but standing.
    sums: [ConditionSums; MOVING + 1],
    /// Roll over steady apexes: `(sum(angle a), sum(a^2))`, `[axle][body, suspension]`,
    /// angle in deg, a in g.
    gradient: PerAxle<[(f64, f64); 2]>,
    /// True damper velocity counts, indexed as `sums`.
    velocity: Vec<DamperCounts>,
}

impl TruthSums {
    /// No samples yet.
    pub(crate) fn new() -> TruthSums {
        TruthSums {
            sums: [ConditionSums::default(); MOVING + 1],
            gradient: PerAxle::default(),
            velocity: vec![DamperCounts::default(); MOVING + 1],
        }
    }

    /// One pot-rate sample of axle `id`: the true damper velocities and forces, into its
    /// condition's sums (when the script is in one) and, unless standing, into all (as
    /// the analysis leaves standing out of `all`).
    pub(crate) fn add(
        &mut self,
        id: AxleId,
        axle: &AxleModel,
        s: &Suspension,
        condition: Option<Condition>,
    ) {
        let mr = axle.corner_damper_motion_ratio;
        let heave_mr = axle.heave_damper.as_ref().map(|h| h.motion_ratio);
        let v_w = s.travel_velocity_m_s;
        let f_w = [s.damper_force_n[0] / mr, s.damper_force_n[1] / mr];
        let f3_w = heave_mr.map_or(0.0, |m| s.heave_damper_force_n / m);
        let v_h = 0.5 * (v_w[0] + v_w[1]);
        let roll_rate = (v_w[0] - v_w[1]) / axle.track_m;
        let moment = (f_w[0] - f_w[1]) * 0.5 * axle.track_m;
        // `all` leaves the standstill out, as the analysis's does; `moving` (the span the
        // roll truth is linearised over) is the same samples, kept apart so the roll
        // truth does not depend on how `all` is defined.
        let moving = condition != Some(Condition::Standing);
        for index in [
            condition.map(|c| c as usize),
            moving.then_some(ALL),
            moving.then_some(MOVING),
        ]
        .into_iter()
        .flatten()
        {
            let c = &mut self.sums[index];
            if id == AxleId::Front {
                c.samples += 1;
            }
            for side in 0..2 {
                add_damper(
                    &mut c.corners[id][side],
                    s.damper_force_n[side],
                    s.damper_velocity_m_s[side],
                );
            }
            if heave_mr.is_some() {
                add_damper(
                    &mut c.heave_dampers[id],
                    s.heave_damper_force_n,
                    s.heave_damper_velocity_m_s,
                );
            }
            c.heave_mode[id].add(f_w[0] + f_w[1] + f3_w, v_h);
            c.roll_mode[id].add(moment, roll_rate);
            self.velocity[index].add(
                id,
                s.damper_velocity_m_s,
                heave_mr.map(|_| s.heave_damper_velocity_m_s),
            );
        }
    }

    /// One steady-apex sample of an axle's roll angles (body to road, suspension), deg,
    /// at a lateral acceleration, g.
    pub(crate) fn add_steady_roll(&mut self, id: AxleId, angles_deg: [f64; 2], a_g: f64) {
        for (k, angle) in angles_deg.into_iter().enumerate() {
            self.gradient[id][k].0 += angle * a_g;
            self.gradient[id][k].1 += a_g * a_g;
        }
    }

    /// Effective damping per condition present, and over `all` samples.
    pub(crate) fn effective(
        &self,
        axles: &PerAxle<AxleModel>,
        design: &Design,
        pot_rate_hz: f64,
    ) -> BTreeMap<String, ConditionEffective> {
        let sums = &self.sums;
        let norms = PerAxle::from_fn(|id| {
            let axle = &axles[id];
            Normalisation {
                corner_motion_ratio: axle.corner_damper_motion_ratio,
                heave_motion_ratio: axle.heave_damper.as_ref().map(|h| h.motion_ratio),
                critical_ns_per_m: design.axles[id].critical_damping_ns_per_m,
                critical_roll_nms_per_rad: design.axles[id].critical_roll_damping_nms_per_rad,
            }
        });
        let mut out = BTreeMap::new();
        for condition in Condition::ALL {
            let s = &sums[condition as usize];
            if s.samples > 0 {
                out.insert(
                    condition.as_str().to_owned(),
                    s.effective(&norms, pot_rate_hz),
                );
            }
        }
        out.insert("all".to_owned(), sums[ALL].effective(&norms, pot_rate_hz));
        out
    }

    /// True damper velocity statistics per condition present, and over `all` samples.
    pub(crate) fn damper_velocity(&self) -> BTreeMap<String, DamperVelocity> {
        let mut out = BTreeMap::new();
        for condition in Condition::ALL {
            if let Some(v) = self.velocity[condition as usize].truth() {
                out.insert(condition.as_str().to_owned(), v);
            }
        }
        if let Some(v) = self.velocity[ALL].truth() {
            out.insert("all".to_owned(), v);
        }
        out
    }

    /// Modes with the dampers linearised at their energy-equivalent coefficients (both
    /// directions pooled) over the samples the roll identification fits: the whole
    /// session but the standstill (whose pot noise would count as damper motion), or
    /// everything when the car never moves.
    pub(crate) fn modal(&self, axles: &PerAxle<AxleModel>) -> PerAxle<ModalTruth> {
        let sums = &self.sums;
        let (index, over) = if sums[MOVING].samples > 0 {
            (MOVING, "moving")
        } else {
            (ALL, "all")
        };
        let s = &sums[index];
        PerAxle::from_fn(|id| {
            let pooled = |dampers: &[&DamperSums]| {
                let (fv, v2) = dampers
                    .iter()
                    .flat_map(|d| d.iter())
                    .fold((0.0, 0.0), |(fv, v2), x| (fv + x.fv, v2 + x.v2));
                if v2 > 0.0 {
                    fv / v2
                } else {
                    0.0
                }
            };
            let corner = pooled(&[&s.corners[id][0], &s.corners[id][1]]);
            let heave = axles[id]
                .heave_damper
                .as_ref()
                .map(|_| pooled(&[&s.heave_dampers[id]]));
            let modes = modal::axle_modes(
                &axles[id],
                modal::LinearDampers {
                    corner_ns_per_m: corner,
                    heave_ns_per_m: heave.unwrap_or(0.0),
                },
            );
            ModalTruth {
                modes,
                linearised_over: over.to_owned(),
                corner_damper_ns_per_m: corner,
                heave_damper_ns_per_m: heave,
            }
        })
    }

    /// Roll per g over the steady apexes, beside the linear model's static values.
    pub(crate) fn roll_gradients(&self, axles: &PerAxle<AxleModel>) -> PerAxle<RollGradient> {
        PerAxle::from_fn(|id| {
            let (static_body, static_suspension) = static_roll_per_g_deg(&axles[id]);
            let slope = |(xy, xx): (f64, f64)| (xx > 0.0).then(|| xy / xx);
            RollGradient {
                apex_body: slope(self.gradient[id][0]),
                apex_suspension: slope(self.gradient[id][1]),
                static_body,
                static_suspension,
            }
        })
    }
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn energy_equivalent_coefficients_of_a_linear_damper_are_its_coefficient() {
        let mut sums: DamperSums = Default::default();
        for i in -50..=50 {
            let v = i as f64 * 0.002;
            let c = if v >= 0.0 { 1500.0 } else { 2500.0 };
            add_damper(&mut sums, c * v, v);
        }
        let e = damper_effective(&sums, 1.1, 3000.0);
        assert!((e.compression.c_eq_ns_per_m.unwrap() - 1500.0).abs() < 1e-9);
        assert!((e.rebound.c_eq_ns_per_m.unwrap() - 2500.0).abs() < 1e-9);
        assert!((e.both.c_eq_ns_per_m.unwrap() - 2000.0).abs() < 20.0);
        assert!((e.compression.zeta_eff.unwrap() - 1500.0 / (1.21 * 3000.0)).abs() < 1e-12);
        assert_eq!(e.compression.samples, 51);
        let empty = damper_effective(&Default::default(), 1.1, 3000.0);
        assert_eq!(empty.rebound.c_eq_ns_per_m, None);
    }
}
