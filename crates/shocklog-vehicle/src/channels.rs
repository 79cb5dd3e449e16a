//! The channel map and analysis settings of a vehicle: which logged signal is which pot
//! or IMU channel, how it is calibrated and zeroed, and the analysis defaults (velocity
//! filter, histogram bins, condition thresholds, bootstrap).

/// `raw -> physical`: linear `gain * raw + offset` or a polynomial `c0 + c1 raw + ...`.
#[derive(Clone, Debug, PartialEq)]
pub enum Calibration {
    Linear { gain: f64, offset: f64 },
    Polynomial(Vec<f64>),
}

impl Calibration {
    pub const IDENTITY: Calibration = Calibration::Linear {
        gain: 1.0,
        offset: 0.0,
    };

    #[inline]
    pub fn apply(&self, raw: f64) -> f64 {
        match self {
            Calibration::Linear { gain, offset } => gain * raw + offset,
            Calibration::Polynomial(coefficients) => {
                coefficients.iter().rev().fold(0.0, |acc, c| acc * raw + c)
            }
        }
    }
}

/// Where a channel's zero comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum Zero {
    /// No zeroing (accelerations, rates, speed).
    None,
    /// An explicit static value, in calibrated units.
    Static(f64),
    /// The mean over a quiet window, seconds from the start of the log.
    Window { start_s: f64, end_s: f64 },
}

/// One mapped channel.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// The signal's name in the log (`MESSAGE.SIGNAL`, `topic.field`, a CSV column).
    pub signal: String,
    pub calibration: Calibration,
    pub zero: Zero,
}

/// Damper pots, at the damper, in mm after calibration, compression increasing.
#[derive(Clone, Debug, PartialEq)]
pub struct PotChannels {
    pub fl: Channel,
    pub fr: Channel,
    pub rl: Channel,
    pub rr: Channel,
    pub heave_front: Option<Channel>,
    pub heave_rear: Option<Channel>,
}

/// The channel map: pots required, the rest optional. Units after calibration:
/// accelerations m/s^2 (ISO 8855: a_x forward, a_y left), yaw rate deg/s, steering deg,
/// speed km/h, brake pressure bar, throttle %.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelMap {
    pub pots: PotChannels,
    pub lateral_acceleration: Option<Channel>,
    pub longitudinal_acceleration: Option<Channel>,
    pub yaw_rate: Option<Channel>,
    pub steering_angle: Option<Channel>,
    pub speed: Option<Channel>,
    pub brake_pressure: Option<Channel>,
    pub throttle: Option<Channel>,
    pub lap_beacon: Option<Channel>,
}

/// Velocity from position: a Savitzky-Golay derivative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityFilter {
    /// Window length in ms (rounded to an odd number of samples at the analysis rate).
    pub window_ms: f64,
    /// Polynomial order (2 or 3 recommended; the derivative of orders 1 and 2 is the same).
    pub order: usize,
}

/// Condition thresholds (g and g/s), see `docs/analysis.md`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConditionThresholds {
    /// Low-pass of a_x and a_y before classification: moving-average length, s.
    pub smoothing_s: f64,
    /// |a_y| above this is cornering.
    pub cornering_g: f64,
    /// |a_y| above this with a small rate is a steady apex.
    pub apex_g: f64,
    /// d|a_y|/dt beyond this is entry (rising) or exit (falling).
    pub transient_g_per_s: f64,
    /// a_x below minus this is braking.
    pub braking_g: f64,
    /// Brake pressure above this is braking (when logged), bar.
    pub brake_pressure_bar: f64,
    /// Below this speed (when logged) the car is standing: no condition, km/h.
    pub standstill_kmh: f64,
    /// Steering-wheel angle growing faster than this (when logged) is turn-in, a corner
    /// entry even before a_y builds up, deg/s.
    pub turn_in_deg_per_s: f64,
    /// Slalom: at least this many alternating-sign lateral peaks...
    pub slalom_min_peaks: usize,
    /// ...each above this |a_y|...
    pub slalom_peak_g: f64,
    /// ...at most this far apart, s.
    pub slalom_max_half_period_s: f64,
}

impl Default for ConditionThresholds {
    fn default() -> Self {
        ConditionThresholds {
            smoothing_s: 0.1,
            cornering_g: 0.1,
            apex_g: 0.5,
            transient_g_per_s: 0.25,
            braking_g: 0.1,
            brake_pressure_bar: 5.0,
            standstill_kmh: 5.0,
            turn_in_deg_per_s: 60.0,
            slalom_min_peaks: 3,
            slalom_peak_g: 0.5,
            slalom_max_half_period_s: 2.0,
        }
    }
}

/// Analysis settings with their defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct AnalysisSettings {
    /// Uniform analysis clock; `None`: the corner pots' median rate.
    pub rate_hz: Option<f64>,
    pub velocity_filter: VelocityFilter,
    pub bin_mm_s: f64,
    pub range_mm_s: f64,
    /// Low/high-speed knee; `None`: the corner damper's highest tabulated velocity.
    pub knee_mm_s: Option<f64>,
    pub bootstrap_resamples: usize,
    pub bootstrap_block_s: f64,
    pub confidence: f64,
    pub conditions: ConditionThresholds,
}

impl Default for AnalysisSettings {
    fn default() -> Self {
        AnalysisSettings {
            rate_hz: None,
            velocity_filter: VelocityFilter {
                window_ms: 25.0,
                order: 2,
            },
            bin_mm_s: 5.0,
            range_mm_s: 250.0,
            knee_mm_s: None,
            bootstrap_resamples: 200,
            bootstrap_block_s: 0.5,
            confidence: 0.9,
            conditions: ConditionThresholds::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calibrations_apply() {
        assert_eq!(
            Calibration::Linear {
                gain: 2.0,
                offset: -1.0
            }
            .apply(3.0),
            5.0
        );
        // 1 + 2x + 3x^2 at 2 = 17.
        assert_eq!(
            Calibration::Polynomial(vec![1.0, 2.0, 3.0]).apply(2.0),
            17.0
        );
        assert_eq!(Calibration::IDENTITY.apply(4.5), 4.5);
    }
}
