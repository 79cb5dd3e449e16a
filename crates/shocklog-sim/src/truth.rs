//! The ground truth of a simulated session (`PREFIX.truth.json`, schema in
//! `docs/simulate.md`): true segments, energy-equivalent damping from the true damper
//! velocities and forces per condition, linearised modes and roll gradients, and the map
//! from DBC signals to corners.
//!
//! Field order is the JSON's: keep it when adding fields.

use crate::modal::AxleModes;
use crate::road::RoadSettings;
use crate::scenario::{Condition, ScenarioKind};
use serde::{Deserialize, Serialize};
use shocklog_vehicle::{Clicks, PerAxle, PerCorner};
use std::collections::BTreeMap;

/// Everything known about a simulated session.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// Name of the vehicle simulated (from its file).
    pub vehicle: String,
    /// The scenario driven.
    pub scenario: ScenarioKind,
    /// Seed of the random streams.
    pub seed: u64,
    /// Length of the session, s.
    pub duration_s: f64,
    /// Log time (epoch seconds, as in the candump file) of the scenario's t = 0.
    pub start_time_s: f64,
    /// The clicks simulated, after `--clicks`; `heave` is null without a heave damper.
    pub clicks: PerAxle<AxleClicks>,
    /// Sample rate of the pots, Hz.
    pub pot_rate_hz: f64,
    /// Sample rate of the IMU, Hz.
    pub imu_rate_hz: f64,
    /// Rate of the `VEHICLE` message, Hz.
    pub vehicle_rate_hz: f64,
    /// Fixed RK4 step rate of the model, Hz.
    pub integration_rate_hz: f64,
    /// Roughness of the track.
    pub road: RoadSettings,
    /// True condition segments, log time.
    pub segments: Vec<TruthSegment>,
    /// Per condition present (and `all`): effective damping from the true motion.
    pub effective: BTreeMap<String, ConditionEffective>,
    /// Per condition present (and `all`): the true damper velocity statistics at the pot
    /// sample instants, what a velocity estimate from the pots is measured against.
    pub damper_velocity: BTreeMap<String, DamperVelocity>,
    /// Linearised modes of each axle.
    pub modal: PerAxle<ModalTruth>,
    /// Roll angle per g of lateral acceleration, each axle.
    pub roll_gradient_deg_per_g: PerAxle<RollGradient>,
    /// Which DBC signal carries what.
    pub channels: Channels,
    /// The sensor models and the frame counts.
    pub sensors: SensorNoise,
    /// The model's parameters, each axle.
    pub model: PerAxle<AxleParameters>,
}

/// The clicks of one axle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxleClicks {
    /// Both corner dampers' setpoints.
    pub corner: Clicks,
    /// The heave damper's setpoints; none without a heave damper.
    pub heave: Option<Clicks>,
}

/// One true condition segment, log time (epoch seconds).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TruthSegment {
    /// Start, epoch seconds.
    pub start_s: f64,
    /// End, epoch seconds.
    pub end_s: f64,
    /// What the car is doing.
    pub condition: Condition,
}

/// Effective damping over the samples of one condition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConditionEffective {
    /// Pot-rate samples in the condition.
    pub samples: u64,
    /// The time those samples cover, s.
    pub duration_s: f64,
    /// Corner dampers: `c_eq = sum(F v)/sum(v^2)` at the damper, `zeta = c_eq/(MR^2 Cc)`.
    pub corners: PerCorner<DamperEffective>,
    /// Heave dampers (null where none): `zeta = c_eq/(MR3^2 Cc)`.
    pub heave_dampers: PerAxle<Option<DamperEffective>>,
    /// Heave and roll modes of each axle (damping.md, "Effective damping measured from a log").
    pub axles: PerAxle<AxleEffective>,
}

/// True damper velocity statistics of one condition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DamperVelocity {
    /// Pot samples in the condition.
    pub samples: u64,
    /// The corner dampers, at the damper.
    pub corners: PerCorner<VelocityStats>,
    /// The heave dampers (null where none).
    pub heave_dampers: PerAxle<Option<VelocityStats>>,
}

/// Statistics of one damper's true velocity, both directions, mm/s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VelocityStats {
    /// RMS damper velocity, mm/s.
    pub rms_mm_s: f64,
    /// 95th percentile of |v|, mm/s (to 0.05 mm/s).
    pub p95_abs_mm_s: f64,
    /// Share of samples with |v| above 50 mm/s (the usual knee), percent.
    pub percent_above_50_mm_s: f64,
    /// Share of samples with |v| above 100 mm/s, percent.
    pub percent_above_100_mm_s: f64,
}

/// One damper, by direction (`both` pools the two).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DamperEffective {
    /// Compression samples (damper velocity >= 0).
    pub compression: DirectionEffective,
    /// Rebound samples (damper velocity < 0).
    pub rebound: DirectionEffective,
    /// All samples.
    pub both: DirectionEffective,
}

/// Energy-equivalent damping of one damper and direction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DirectionEffective {
    /// Pot-rate samples in this direction.
    pub samples: u64,
    /// Energy-equivalent linear coefficient at the damper, N*s/m; null without samples.
    pub c_eq_ns_per_m: Option<f64>,
    /// `c_eq` over the critical damping at the damper (`MR^2 Cc`); null without samples.
    pub zeta_eff: Option<f64>,
    /// RMS damper velocity of these samples, mm/s.
    pub rms_velocity_mm_s: Option<f64>,
}

/// Effective damping of an axle's heave and roll modes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxleEffective {
    /// `C_h = sum(F_h v_h)/sum(v_h^2)` (N*s/m), `zeta = C_h / (2 Cc)`.
    pub heave: ModeEffective,
    /// `C_r = sum(M phi')/sum(phi'^2)` (N*m*s/rad), `zeta = C_r / Cc_roll`.
    pub roll: ModeEffective,
}

/// Energy-equivalent damping of one mode.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModeEffective {
    /// The mode's energy-equivalent coefficient (N*s/m in heave, N*m*s/rad in roll);
    /// null without motion.
    pub coefficient: Option<f64>,
    /// The critical damping it is divided by (`2 Cc` in heave, `Cc_roll` in roll).
    pub critical: f64,
    /// `coefficient / critical`.
    pub zeta: Option<f64>,
}

/// Linearised modes of an axle and the linear dampers they assume. The modes are the
/// [`AxleModes`] fields, flattened into this object in the JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModalTruth {
    /// Damping ratios and natural frequencies.
    #[serde(flatten)]
    pub modes: AxleModes,
    /// The samples whose energy-equivalent coefficients linearise the dampers: `moving`
    /// (the whole session but the standstill, what the roll identification fits), or
    /// `all` when the car never moves.
    pub linearised_over: String,
    /// Corner damper coefficient, both directions pooled, at the damper, N*s/m.
    pub corner_damper_ns_per_m: f64,
    /// Heave damper coefficient, likewise, N*s/m; null without a heave damper.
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
    /// The linear model's static suspension roll.
    pub static_suspension: f64,
    /// The linear model's static body roll to the road.
    pub static_body: f64,
}

/// Which DBC signal carries what.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Channels {
    /// The corner damper pots.
    pub corner_pots: PerCorner<PotChannel>,
    /// The heave damper pots; null where none is fitted.
    pub heave_pots: PerAxle<Option<PotChannel>>,
    /// IMU and vehicle signals: meaning -> `MESSAGE.signal`.
    pub signals: BTreeMap<String, String>,
}

/// A damper potentiometer: reading = damper travel + offset, compression increases it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PotChannel {
    /// The DBC message carrying it.
    pub message: String,
    /// The message's CAN id (standard, 11 bits).
    pub id: u16,
    /// The DBC signal name.
    pub signal: String,
    /// Wheel travel over damper travel.
    pub motion_ratio: f64,
    /// Reading at static ride height, mm.
    pub offset_mm: f64,
    /// Full scale of the pot, mm.
    pub stroke_mm: f64,
    /// One ADC count, mm.
    pub mm_per_count: f64,
}

/// The sensor models, so an analysis can tell noise from damping.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorNoise {
    /// White noise on every pot reading, mm rms.
    pub pot_noise_mm_rms: f64,
    /// Resolution of the pot ADC, bits.
    pub pot_adc_bits: u32,
    /// Accelerometer white noise, m/s^2 rms.
    pub accel_noise_m_s2_rms: f64,
    /// Constant accelerometer bias (ax, ay, az), m/s^2.
    pub accel_bias_m_s2: [f64; 3],
    /// Chassis vibration on each accelerometer axis while driving (reached at 10 m/s,
    /// growing with speed below), broadband, m/s^2 rms.
    pub accel_vibration_m_s2_rms: f64,
    /// Engine vibration on each accelerometer axis at a standstill, m/s^2 rms.
    pub accel_idle_vibration_m_s2_rms: f64,
    /// Static tilt of the IMU (pitch, roll), deg: at rest a_x reads `g sin(pitch)`
    /// (about -0.10 g) and a_y `g sin(roll)`.
    pub imu_tilt_deg: [f64; 2],
    /// Gyro white noise, deg/s rms.
    pub gyro_noise_deg_s_rms: f64,
    /// Constant gyro bias (yaw, roll), deg/s.
    pub gyro_bias_deg_s: [f64; 2],
    /// Frames are late by a uniform 0 .. this many microseconds.
    pub timestamp_jitter_us_max: u32,
    /// Probability that a frame is lost.
    pub drop_probability: f64,
    /// Frames in the log.
    pub frames_written: u64,
    /// Frames lost on the way.
    pub frames_dropped: u64,
    /// Per message: frames written and lost.
    pub messages: Vec<MessageFrames>,
}

/// The frames of one CAN message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MessageFrames {
    /// CAN ID (standard, 11 bits).
    pub id: u16,
    /// The DBC message name.
    pub name: String,
    /// Frames in the log.
    pub written: u64,
    /// Frames lost on the way.
    pub dropped: u64,
}

/// The model's parameters for one axle, SI.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxleParameters {
    /// Sprung mass on the axle, kg.
    pub sprung_mass_kg: f64,
    /// Unsprung mass of one corner, kg.
    pub corner_unsprung_mass_kg: f64,
    /// Roll inertia of the axle's share of the body, kg*m^2.
    pub roll_inertia_kg_m2: f64,
    /// Track, m.
    pub track_m: f64,
    /// Corner spring at the wheel, N/m.
    pub corner_wheel_rate_n_per_m: f64,
    /// Heave spring at the wheels for mean travel, N/m (0 without one).
    pub heave_spring_rate_at_wheels_n_per_m: f64,
    /// Anti-roll bar about the roll axis, N*m/rad.
    pub anti_roll_bar_nm_per_rad: f64,
    /// Tyre vertical rate, N/m.
    pub tyre_rate_n_per_m: f64,
    /// Sprung CG height over the axle's roll centre, m.
    pub roll_arm_m: f64,
    /// Wheel travel over corner damper travel.
    pub corner_damper_motion_ratio: f64,
    /// Mean wheel travel over heave damper travel; null without one.
    pub heave_damper_motion_ratio: Option<f64>,
    /// Critical damping per corner from `design`, N*s/m.
    pub critical_damping_ns_per_m: f64,
    /// Critical roll damping from `design`, N*m*s/rad.
    pub critical_roll_damping_nms_per_rad: f64,
}
