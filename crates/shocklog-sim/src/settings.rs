//! The settings of one simulation besides the vehicle.

use crate::error::SimError;
use crate::road::RoadSettings;
use crate::scenario::ScenarioKind;
use crate::timing::{INTEGRATION_RATE_HZ, MAX_DURATION_S};
use shocklog_vehicle::ClicksOverride;

/// Default white noise on every pot reading, mm rms.
pub const POT_NOISE_MM_RMS: f64 = 0.02;
/// Default probability that a frame is lost.
pub const DROP_RATE: f64 = 0.0005;
/// Most pot noise accepted, mm rms: beyond it the pots read noise, not motion.
const MAX_POT_NOISE_MM_RMS: f64 = 5.0;
/// Most frames lost accepted: beyond half, a log is no longer a log.
const MAX_DROP_RATE: f64 = 0.5;
/// Longest sideslip lag accepted, s: beyond it the yaw rate no longer follows a_y.
const MAX_SIDESLIP_LAG_S: f64 = 0.5;

/// Everything a simulation needs besides the vehicle.
#[derive(Clone, Debug, PartialEq)]
pub struct SimSettings {
    /// What the driver does.
    pub scenario: ScenarioKind,
    /// Length of the session, s (up to an hour).
    pub duration_s: f64,
    /// Seed of every random stream (road, sensor noise, timing, endurance laps): the same
    /// seed gives the same bytes.
    pub seed: u64,
    /// Damper setpoints replacing the vehicle file's.
    pub clicks: ClicksOverride,
    /// Sample rate of the damper pots (`SHOCK_POTS`, `HEAVE_POTS`), Hz.
    pub pot_rate_hz: f64,
    /// Sample rate of the IMU (`IMU_ACCEL`, `IMU_GYRO`), Hz.
    pub imu_rate_hz: f64,
    /// Roughness of the track.
    pub road: RoadSettings,
    /// White noise on every pot reading, mm rms (`--pot-noise`).
    pub pot_noise_mm_rms: f64,
    /// Probability that any one frame is lost on the bus (`--drop-rate`).
    pub drop_rate: f64,
    /// How far the gyro's yaw rate trails `a_y / v`, s: the sideslip rate's share of
    /// a_y (default [`crate::SIDESLIP_LAG_S`]; 0 makes `a_y = r v` exact).
    pub sideslip_lag_s: f64,
}

impl SimSettings {
    /// The defaults: the scenario's duration, seed 1, pots 500 Hz, IMU 200 Hz, the realistic
    /// track ([`RoadSettings::TRACK`]), pot noise 0.02 mm rms, one frame in 2000 lost.
    pub fn new(scenario: ScenarioKind) -> SimSettings {
        SimSettings {
            scenario,
            duration_s: scenario.default_duration_s(),
            seed: 1,
            clicks: ClicksOverride::default(),
            pot_rate_hz: 500.0,
            imu_rate_hz: 200.0,
            road: RoadSettings::TRACK,
            pot_noise_mm_rms: POT_NOISE_MM_RMS,
            drop_rate: DROP_RATE,
            sideslip_lag_s: crate::scenario::SIDESLIP_LAG_S,
        }
    }

    /// Checks durations and rates.
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.duration_s.is_finite()
            && self.duration_s > 0.0
            && self.duration_s <= MAX_DURATION_S)
        {
            return Err(SimError::Duration {
                value: self.duration_s,
            });
        }
        for (flag, value) in [
            ("pot-rate", self.pot_rate_hz),
            ("imu-rate", self.imu_rate_hz),
        ] {
            if !(value.is_finite() && (1.0..=INTEGRATION_RATE_HZ).contains(&value)) {
                return Err(SimError::Rate { flag, value });
            }
        }
        for (flag, value, max) in [
            ("pot-noise", self.pot_noise_mm_rms, MAX_POT_NOISE_MM_RMS),
            ("drop-rate", self.drop_rate, MAX_DROP_RATE),
            ("sideslip-lag", self.sideslip_lag_s, MAX_SIDESLIP_LAG_S),
        ] {
            if !(value.is_finite() && (0.0..=max).contains(&value)) {
                return Err(SimError::Setting { flag, value, max });
            }
        }
        Ok(())
    }
}
