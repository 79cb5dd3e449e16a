//! The channel map and analysis settings of a vehicle: which logged signal is which pot
//! or IMU channel, how it is calibrated and zeroed, and the analysis defaults (velocity
//! filter, histogram bins, condition thresholds, bootstrap).

/// `raw -> physical`: linear `gain * raw + offset` or a polynomial `c0 + c1 raw + ...`.
#[derive(Clone, Debug, PartialEq)]
pub enum Calibration {
    /// `gain * raw + offset`.
    Linear {
        /// Physical units per raw unit.
        gain: f64,
        /// Physical value at raw zero.
        offset: f64,
    },
    /// `c0 + c1 raw + c2 raw^2 + ...`, coefficients from `c0`.
    Polynomial(Vec<f64>),
}

impl Calibration {
    /// The physical value of a raw sample.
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
    Window {
        /// Window start, s from the start of the log.
        start_s: f64,
        /// Window end, s from the start of the log.
        end_s: f64,
    },
}

/// One mapped channel.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// The signal's name in the log (`MESSAGE.SIGNAL`, `topic.field`, a CSV column).
    pub signal: String,
    /// Raw to physical units.
    pub calibration: Calibration,
    /// Where the channel's zero comes from.
    pub zero: Zero,
}

/// Damper pots, at the damper, in mm after calibration, compression increasing.
#[derive(Clone, Debug, PartialEq)]
pub struct PotChannels {
    /// Front-left corner damper pot.
    pub fl: Channel,
    /// Front-right corner damper pot.
    pub fr: Channel,
    /// Rear-left corner damper pot.
    pub rl: Channel,
    /// Rear-right corner damper pot.
    pub rr: Channel,
    /// Front heave damper pot, if logged.
    pub heave_front: Option<Channel>,
    /// Rear heave damper pot, if logged.
    pub heave_rear: Option<Channel>,
}

/// The channel map: pots required, the rest optional. Units after calibration:
/// accelerations m/s^2 (ISO 8855: a_x forward, a_y left), yaw rate deg/s, steering deg,
/// speed km/h, brake pressure bar, throttle %.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelMap {
    /// The damper pots.
    pub pots: PotChannels,
    /// Lateral acceleration a_y, m/s^2, left positive.
    pub lateral_acceleration: Option<Channel>,
    /// Longitudinal acceleration a_x, m/s^2, forward positive.
    pub longitudinal_acceleration: Option<Channel>,
    /// Yaw rate, deg/s.
    pub yaw_rate: Option<Channel>,
    /// Steering angle, deg.
    pub steering_angle: Option<Channel>,
    /// Vehicle speed, km/h.
    pub speed: Option<Channel>,
    /// Brake pressure, bar.
    pub brake_pressure: Option<Channel>,
    /// Throttle position, %.
    pub throttle: Option<Channel>,
    /// Vertical acceleration of the body at the IMU, m/s^2, up positive (gravity
    /// included or not: the spectra take each segment's mean off).
    pub vertical_acceleration: Option<Channel>,
    /// Lap beacon: a pulse, or a counter step, at each start/finish crossing.
    pub lap_beacon: Option<Channel>,
    /// Lap number: each step up starts a lap.
    pub lap_number: Option<Channel>,
    /// GPS latitude, degrees north (WGS-84).
    pub gps_latitude: Option<Channel>,
    /// GPS longitude, degrees east.
    pub gps_longitude: Option<Channel>,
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
    }
}
