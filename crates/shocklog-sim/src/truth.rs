//! The ground truth of a simulated session (`PREFIX.truth.json`, schema in
//! `docs/simulate.md`): true segments, energy-equivalent damping from the true damper
//! velocities and forces per condition, linearised modes and roll gradients, and the map
//! from DBC signals to corners.

use super::modal::AxleModes;
use super::road::RoadSettings;
use super::scenario::{Condition, ScenarioKind};
use serde::{Deserialize, Serialize};
use shocklog_vehicle::{Clicks, PerAxle};
use std::collections::BTreeMap;

/// Everything known about a simulated session.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    pub vehicle: String,
    pub scenario: ScenarioKind,
    pub seed: u64,
    pub duration_s: f64,
    /// Log time (epoch seconds, as in the candump file) of the scenario's t = 0.
    pub start_time_s: f64,
    /// The clicks simulated, after `--clicks`; `heave` is null without a heave damper.
    pub clicks: PerAxle<AxleClicks>,
    pub pot_rate_hz: f64,
    pub imu_rate_hz: f64,
    pub vehicle_rate_hz: f64,
    pub integration_rate_hz: f64,
    pub road: RoadSettings,
    /// True condition segments, log time.
    pub segments: Vec<TruthSegment>,
    /// Per condition present (and `all`): effective damping from the true motion.
    pub effective: BTreeMap<String, ConditionEffective>,
    pub modal: PerAxle<ModalTruth>,
    pub roll_gradient_deg_per_g: PerAxle<RollGradient>,
    pub channels: Channels,
    pub sensors: SensorNoise,
    pub model: PerAxle<AxleParameters>,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
/// The clicks of one axle.
pub struct AxleClicks {
    pub corner: Clicks,
    pub heave: Option<Clicks>,
}

/// One true condition segment, log time (epoch seconds).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TruthSegment {
    pub start_s: f64,
    pub end_s: f64,
    pub condition: Condition,
}

/// The four corners, keyed `FL`, `FR`, `RL`, `RR` in JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Corners<T> {
    #[serde(rename = "FL")]
    pub fl: T,
    #[serde(rename = "FR")]
    pub fr: T,
    #[serde(rename = "RL")]
    pub rl: T,
    #[serde(rename = "RR")]
    pub rr: T,
}

impl<T> Corners<T> {
    /// Builds from a function of (axle index 0 front / 1 rear, side 0 left / 1 right).
    pub fn from_fn(mut f: impl FnMut(usize, usize) -> T) -> Corners<T> {
        Corners {
            fl: f(0, 0),
            fr: f(0, 1),
            rl: f(1, 0),
            rr: f(1, 1),
        }
    }

    /// `(name, value)` in the order FL, FR, RL, RR.
    pub fn iter(&self) -> [(&'static str, &T); 4] {
        [
            ("FL", &self.fl),
            ("FR", &self.fr),
            ("RL", &self.rl),
            ("RR", &self.rr),
        ]
    }
}

/// Effective damping over the samples of one condition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConditionEffective {
    /// Pot-rate samples in the condition, and the time they cover, s.
    pub samples: u64,
    pub duration_s: f64,
    /// Corner dampers: `c_eq = sum(F v)/sum(v^2)` at the damper, `zeta = c_eq/(MR^2 Cc)`.
    pub corners: Corners<DamperEffective>,
    /// Heave dampers (null where none): `zeta = c_eq/(MR3^2 Cc)`.
    pub heave_dampers: PerAxle<Option<DamperEffective>>,
    /// Heave and roll modes of each axle (damping.md, "Effective damping measured from a log").
    pub axles: PerAxle<AxleEffective>,
}

/// One damper, by direction (`both` pools the two).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DamperEffective {
    pub compression: DirectionEffective,
    pub rebound: DirectionEffective,
    pub both: DirectionEffective,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
/// Energy-equivalent damping of one damper and direction.
pub struct DirectionEffective {
    pub samples: u64,
    /// Energy-equivalent linear coefficient at the damper, N*s/m; null without samples.
    pub c_eq_ns_per_m: Option<f64>,
    pub zeta_eff: Option<f64>,
    /// RMS damper velocity of these samples, mm/s.
    pub rms_velocity_mm_s: Option<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
/// Effective damping of an axle's heave and roll modes.
pub struct AxleEffective {
    /// `C_h = sum(F_h v_h)/sum(v_h^2)` (N*s/m), `zeta = C_h / (2 Cc)`.
    pub heave: ModeEffective,
    /// `C_r = sum(M phi')/sum(phi'^2)` (N*m*s/rad), `zeta = C_r / Cc_roll`.
    pub roll: ModeEffective,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
/// Energy-equivalent damping of one mode.
pub struct ModeEffective {
    pub coefficient: Option<f64>,
    /// The critical damping it is divided by (`2 Cc` in heave, `Cc_roll` in roll).
    pub critical: f64,
    pub zeta: Option<f64>,
}

/// Linearised modes of an axle and the linear dampers they assume. The modes are the
/// [`AxleModes`] fields, flattened into this object in the JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModalTruth {
    #[serde(flatten)]
    pub modes: AxleModes,
    /// The condition whose energy-equivalent coefficients linearise the dampers
    /// (`slalom`, or `all` when the session has no slalom).
    pub linearised_over: String,
    /// Both directions pooled, at the damper, N*s/m.
    pub corner_damper_ns_per_m: f64,
    pub heave_damper_ns_per_m: Option<f64>,
}

/// Roll angle per g of lateral acceleration, deg/g.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RollGradient {
    /// Suspension roll `(s_r - s_l)/T` (what the pots show) over the steady apexes
    /// (each apex less its first second); null without an apex.
    pub apex_suspension: Option<f64>,
    /// Body roll angle to the road (tyres included) over the same samples.
    pub apex_body: Option<f64>,
    /// The linear model's static values.
    pub static_suspension: f64,
    pub static_body: f64,
}

/// Which DBC signal carries what.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Channels {
    pub corner_pots: Corners<PotChannel>,
    pub heave_pots: PerAxle<Option<PotChannel>>,
    /// IMU and vehicle signals: meaning -> `MESSAGE.signal`.
    pub signals: BTreeMap<String, String>,
}

/// A damper potentiometer: reading = damper travel + offset, compression increases it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PotChannel {
    pub message: String,
    pub id: u16,
    pub signal: String,
    /// Wheel travel over damper travel.
    pub motion_ratio: f64,
    /// Reading at static ride height, mm.
    pub offset_mm: f64,
    pub stroke_mm: f64,
    pub mm_per_count: f64,
}

/// The sensor models, so an analysis can tell noise from damping.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorNoise {
    pub pot_noise_mm_rms: f64,
    pub pot_adc_bits: u32,
    pub accel_noise_m_s2_rms: f64,
    /// Constant accelerometer bias (ax, ay, az), m/s^2.
    pub accel_bias_m_s2: [f64; 3],
    pub gyro_noise_deg_s_rms: f64,
    /// Constant gyro bias (yaw, roll), deg/s.
    pub gyro_bias_deg_s: [f64; 2],
    pub timestamp_jitter_us_max: u32,
    pub drop_probability: f64,
    pub frames_written: u64,
    pub frames_dropped: u64,
}

/// The model's parameters for one axle, SI.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxleParameters {
    pub sprung_mass_kg: f64,
    pub corner_unsprung_mass_kg: f64,
    pub roll_inertia_kg_m2: f64,
    pub track_m: f64,
    pub corner_wheel_rate_n_per_m: f64,
    pub heave_spring_rate_at_wheels_n_per_m: f64,
    pub anti_roll_bar_nm_per_rad: f64,
    pub tyre_rate_n_per_m: f64,
    pub roll_arm_m: f64,
    pub corner_damper_motion_ratio: f64,
    pub heave_damper_motion_ratio: Option<f64>,
    /// Critical damping per corner and critical roll damping from `design`.
    pub critical_damping_ns_per_m: f64,
    pub critical_roll_damping_nms_per_rad: f64,
}

// ---------------------------------------------------------------------------------------
// Accumulation during the run.

#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Sums {
    pub fv: f64,
    pub v2: f64,
    pub n: u64,
}

impl Sums {
    #[inline]
    pub(crate) fn add(&mut self, force: f64, velocity: f64) {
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

    pub(crate) fn coefficient(&self) -> Option<f64> {
        (self.n > 0 && self.v2 > 0.0).then(|| self.fv / self.v2)
    }
}

/// Sums of one damper, [compression, rebound].
pub(crate) type DamperSums = [Sums; 2];

#[inline]
pub(crate) fn add_damper(sums: &mut DamperSums, force: f64, velocity: f64) {
    let i = usize::from(velocity < 0.0);
    sums[i].add(force, velocity);
}

/// Sums of one condition.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct ConditionSums {
    pub samples: u64,
    /// [axle][side]
    pub corners: [[DamperSums; 2]; 2],
    pub heave_dampers: [DamperSums; 2],
    pub heave_mode: [Sums; 2],
    pub roll_mode: [Sums; 2],
}

/// What the effective figures are divided by, per axle.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Normalisation {
    pub corner_motion_ratio: f64,
    pub heave_motion_ratio: Option<f64>,
    pub critical_ns_per_m: f64,
    pub critical_roll_nms_per_rad: f64,
}

fn direction(sums: Sums, scale: f64) -> DirectionEffective {
    let c = sums.coefficient();
    DirectionEffective {
        samples: sums.n,
        c_eq_ns_per_m: c,
        zeta_eff: c.map(|c| c / scale),
        rms_velocity_mm_s: (sums.n > 0).then(|| (sums.v2 / sums.n as f64).sqrt() * 1000.0),
    }
}

pub(crate) fn damper_effective(
    sums: &DamperSums,
    motion_ratio: f64,
    critical: f64,
) -> DamperEffective {
    let scale = motion_ratio * motion_ratio * critical;
    DamperEffective {
        compression: direction(sums[0], scale),
        rebound: direction(sums[1], scale),
        both: direction(Sums::merged(sums[0], sums[1]), scale),
    }
}

impl ConditionSums {
    pub(crate) fn effective(
        &self,
        norm: &[Normalisation; 2],
        pot_rate_hz: f64,
    ) -> ConditionEffective {
        let mode = |sums: Sums, critical: f64| {
            let c = sums.coefficient();
            ModeEffective {
                coefficient: c,
                critical,
                zeta: c.map(|c| c / critical),
            }
        };
        let axle = |i: usize| AxleEffective {
            heave: mode(self.heave_mode[i], 2.0 * norm[i].critical_ns_per_m),
            roll: mode(self.roll_mode[i], norm[i].critical_roll_nms_per_rad),
        };
        let heave = |i: usize| {
            norm[i]
                .heave_motion_ratio
                .map(|mr| damper_effective(&self.heave_dampers[i], mr, norm[i].critical_ns_per_m))
        };
        ConditionEffective {
            samples: self.samples,
            duration_s: self.samples as f64 / pot_rate_hz,
            corners: Corners::from_fn(|a, s| {
                damper_effective(
                    &self.corners[a][s],
                    norm[a].corner_motion_ratio,
                    norm[a].critical_ns_per_m,
                )
            }),
            heave_dampers: PerAxle {
                front: heave(0),
                rear: heave(1),
            },
            axles: PerAxle {
                front: axle(0),
                rear: axle(1),
            },
        }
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
