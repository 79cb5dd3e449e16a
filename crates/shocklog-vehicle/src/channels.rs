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
