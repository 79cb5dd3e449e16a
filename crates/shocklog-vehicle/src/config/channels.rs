//! Checking the `[channels]` map: which logged signal is which sensor, with its
//! calibration and zero.

use super::raw::{RawChannel, RawChannels};
use crate::channels::{Calibration, Channel, ChannelMap, PotChannels, Zero};
use crate::file::{Checker, VehicleError};
use crate::limits::MAX_POLYNOMIAL_COEFFICIENTS;

impl Checker<'_> {
    pub(crate) fn channel(&self, key: &str, raw: RawChannel) -> Result<Channel, VehicleError> {
        if raw.signal.trim().is_empty() {
            return Err(self.invalid(&format!("{key}.signal"), "\"\"", "expected a signal name"));
        }
        let calibration = match (raw.polynomial, raw.gain, raw.offset) {
            (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
                return Err(self.invalid(
                    &format!("{key}.polynomial"),
                    "(given with gain/offset)",
                    "give either `gain`/`offset` or `polynomial`, not both",
                ))
            }
            (Some(coefficients), None, None) => {
                if coefficients.is_empty() {
                    return Err(self.invalid(
                        &format!("{key}.polynomial"),
                        "[]",
                        "expected coefficients c0, c1, ...",
                    ));
                }
                if coefficients.len() > MAX_POLYNOMIAL_COEFFICIENTS {
                    return Err(self.invalid(
                        &format!("{key}.polynomial"),
                        format!("{} coefficients", coefficients.len()),
                        &format!(
                            "expected at most {MAX_POLYNOMIAL_COEFFICIENTS} coefficients \
                             (degree {})",
                            MAX_POLYNOMIAL_COEFFICIENTS - 1
                        ),
                    ));
                }
                for (i, &c) in coefficients.iter().enumerate() {
                    self.finite(&format!("{key}.polynomial[{i}]"), c)?;
                }
                Calibration::Polynomial(coefficients)
            }
            (None, gain, offset) => {
                let gain = self.finite(&format!("{key}.gain"), gain.unwrap_or(1.0))?;
                if gain == 0.0 {
                    return Err(self.invalid(
                        &format!("{key}.gain"),
                        0,
                        "expected a non-zero gain",
                    ));
                }
                Calibration::Linear {
                    gain,
                    offset: self.finite(&format!("{key}.offset"), offset.unwrap_or(0.0))?,
                }
            }
        };
        let zero = match (raw.zero, raw.zero_window_s) {
            (Some(_), Some(_)) => {
                return Err(self.invalid(
                    &format!("{key}.zero_window_s"),
                    "(given with zero)",
                    "give either a static `zero` or a `zero_window_s`, not both",
                ))
            }
            (Some(value), None) => Zero::Static(self.finite(&format!("{key}.zero"), value)?),
            (None, Some([start, end])) => {
                if !(start.is_finite() && end.is_finite() && start >= 0.0 && end > start) {
                    return Err(self.invalid(
                        &format!("{key}.zero_window_s"),
                        format!("[{start}, {end}]"),
                        "expected [start, end] seconds from the start of the log, 0 <= start < end",
                    ));
                }
                Zero::Window {
                    start_s: start,
                    end_s: end,
                }
            }
            (None, None) => Zero::None,
        };
        Ok(Channel {
            signal: raw.signal,
            calibration,
            zero,
        })
    }

    pub(crate) fn channels(&self, raw: RawChannels) -> Result<ChannelMap, VehicleError> {
        let optional =
            |key: &str, raw: Option<RawChannel>| -> Result<Option<Channel>, VehicleError> {
                raw.map(|r| self.channel(&format!("channels.{key}"), r))
                    .transpose()
            };
        // Pots without an explicit zero are zeroed on the first second of the log.
        let pot = |key: &str, raw: RawChannel| -> Result<Channel, VehicleError> {
            let mut channel = self.channel(&format!("channels.pots.{key}"), raw)?;
            if channel.zero == Zero::None {
                channel.zero = Zero::Window {
                    start_s: 0.0,
                    end_s: 1.0,
                };
            }
            Ok(channel)
        };
        let p = raw.pots;
        Ok(ChannelMap {
            pots: PotChannels {
                fl: pot("fl", p.fl)?,
                fr: pot("fr", p.fr)?,
                rl: pot("rl", p.rl)?,
                rr: pot("rr", p.rr)?,
                heave_front: p.heave_front.map(|r| pot("heave_front", r)).transpose()?,
                heave_rear: p.heave_rear.map(|r| pot("heave_rear", r)).transpose()?,
            },
            lateral_acceleration: optional("lateral_acceleration", raw.lateral_acceleration)?,
            longitudinal_acceleration: optional(
                "longitudinal_acceleration",
                raw.longitudinal_acceleration,
            )?,
            yaw_rate: optional("yaw_rate", raw.yaw_rate)?,
            steering_angle: optional("steering_angle", raw.steering_angle)?,
            speed: optional("speed", raw.speed)?,
            brake_pressure: optional("brake_pressure", raw.brake_pressure)?,
            throttle: optional("throttle", raw.throttle)?,
            vertical_acceleration: optional("vertical_acceleration", raw.vertical_acceleration)?,
            lap_beacon: optional("lap_beacon", raw.lap_beacon)?,
            lap_number: optional("lap_number", raw.lap_number)?,
            gps_latitude: optional("gps_latitude", raw.gps_latitude)?,
            gps_longitude: optional("gps_longitude", raw.gps_longitude)?,
        })
    }
}
