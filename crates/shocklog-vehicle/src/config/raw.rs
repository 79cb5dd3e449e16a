//! The vehicle TOML as written: every key with its unit, before checking.

use crate::PerAxle;
use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawVehicle {
    pub(crate) name: String,
    pub(crate) cg_height_mm: f64,
    pub(crate) wheelbase_mm: Option<f64>,
    pub(crate) front: RawAxle,
    pub(crate) rear: RawAxle,
    pub(crate) targets: RawTargets,
    pub(crate) spring_catalogue: Option<RawCatalogue>,
    pub(crate) dampers: BTreeMap<String, RawDamper>,
    pub(crate) channels: Option<RawChannels>,
    /// The `[analysis]` table belongs to the analysis settings (shocklog-analysis),
    /// which read it from the same text; the car ignores it.
    #[allow(dead_code)]
    pub(crate) analysis: Option<serde::de::IgnoredAny>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawChannel {
    pub(crate) signal: String,
    pub(crate) gain: Option<f64>,
    pub(crate) offset: Option<f64>,
    pub(crate) polynomial: Option<Vec<f64>>,
    /// Static zero in calibrated units (pots: mm at static ride height).
    pub(crate) zero: Option<f64>,
    /// Zero from the mean over `[start, end]` seconds from the start of the log.
    pub(crate) zero_window_s: Option<[f64; 2]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPots {
    pub(crate) fl: RawChannel,
    pub(crate) fr: RawChannel,
    pub(crate) rl: RawChannel,
    pub(crate) rr: RawChannel,
    pub(crate) heave_front: Option<RawChannel>,
    pub(crate) heave_rear: Option<RawChannel>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawChannels {
    pub(crate) pots: RawPots,
    pub(crate) lateral_acceleration: Option<RawChannel>,
    pub(crate) longitudinal_acceleration: Option<RawChannel>,
    pub(crate) yaw_rate: Option<RawChannel>,
    pub(crate) steering_angle: Option<RawChannel>,
    pub(crate) speed: Option<RawChannel>,
    pub(crate) brake_pressure: Option<RawChannel>,
    pub(crate) throttle: Option<RawChannel>,
    pub(crate) vertical_acceleration: Option<RawChannel>,
    pub(crate) lap_beacon: Option<RawChannel>,
    pub(crate) lap_number: Option<RawChannel>,
    pub(crate) gps_latitude: Option<RawChannel>,
    pub(crate) gps_longitude: Option<RawChannel>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawAxle {
    pub(crate) sprung_mass_kg: f64,
    pub(crate) unsprung_mass_kg: f64,
    pub(crate) track_mm: f64,
    pub(crate) tyre_rate: String,
    pub(crate) tyre_loaded_radius_mm: f64,
    pub(crate) roll_centre_height_mm: f64,
    pub(crate) roll_inertia_kg_m2: f64,
    pub(crate) roll_motion_ratio: Option<f64>,
    pub(crate) tyre_free_roll_stiffness_nm_per_deg: Option<f64>,
    pub(crate) anti_roll_bar_nm_per_deg: Option<f64>,
    pub(crate) corner: RawCorner,
    pub(crate) heave_spring: Option<RawHeaveSpring>,
    pub(crate) heave_damper: Option<RawHeaveDamper>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCorner {
    pub(crate) spring_rate: String,
    pub(crate) spring_motion_ratio: RawMotionRatio,
    pub(crate) damper_motion_ratio: RawMotionRatio,
    pub(crate) damper: String,
    pub(crate) clicks: crate::Clicks,
    /// The damper's low/high-speed knee, mm/s.
    pub(crate) knee_mm_s: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawHeaveSpring {
    pub(crate) spring_rate: String,
    pub(crate) motion_ratio: RawMotionRatio,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawHeaveDamper {
    pub(crate) motion_ratio: RawMotionRatio,
    pub(crate) damper: String,
    pub(crate) clicks: crate::Clicks,
    /// The damper's low/high-speed knee, mm/s.
    pub(crate) knee_mm_s: Option<f64>,
}

#[derive(Deserialize)]
#[serde(untagged)]
pub(crate) enum RawMotionRatio {
    Constant(f64),
    Table(RawMotionRatioTable),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMotionRatioTable {
    pub(crate) wheel_travel_mm: Vec<f64>,
    pub(crate) ratio: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDampingBand {
    pub(crate) min: f64,
    pub(crate) max: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawTargets {
    pub(crate) ride_frequency_hz: PerAxle<f64>,
    pub(crate) corner_spring_frequency_hz: Option<PerAxle<f64>>,
    pub(crate) roll_gradient_deg_per_g: f64,
    pub(crate) damping_ratio: RawDampingBand,
    pub(crate) selection_velocity_mm_s: Option<f64>,
    pub(crate) front_lateral_transfer_extra: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCatalogue {
    pub(crate) rates_lb_in: Option<Vec<f64>>,
    pub(crate) rates_n_mm: Option<Vec<f64>>,
}

#[derive(Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub(crate) enum DynoQuantity {
    CoefficientNsPerM,
    ForceN,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDamper {
    pub(crate) quantity: DynoQuantity,
    /// A CSV file, relative to the TOML: `direction,setpoint,v25,v50,...`.
    pub(crate) csv: Option<String>,
    /// Inline: the tabulated velocities and one row per setpoint and direction.
    pub(crate) velocities_mm_s: Option<Vec<f64>>,
    pub(crate) compression: Option<BTreeMap<String, Vec<f64>>>,
    pub(crate) rebound: Option<BTreeMap<String, Vec<f64>>>,
}
