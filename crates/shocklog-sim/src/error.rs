//! What can go wrong in a simulation.

use crate::timing::{INTEGRATION_RATE_HZ, MAX_DURATION_S};

/// Errors in the settings of a simulation; messages name the value and the choices.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A `--clicks` spec that does not parse or names setpoints the dampers lack.
    #[error(transparent)]
    Clicks(#[from] shocklog_vehicle::ClicksError),
    /// A session length that is not positive or longer than the limit.
    #[error("--duration {value}: expected a positive number of seconds up to {MAX_DURATION_S}")]
    Duration {
        /// The length asked for, s.
        value: f64,
    },
    /// A sensor rate outside 1 Hz to the integration rate.
    #[error("--{flag} {value}: expected a rate in Hz from 1 to {INTEGRATION_RATE_HZ} (the integration rate)")]
    Rate {
        /// The command-line flag the rate came from (`pot-rate`, `imu-rate`).
        flag: &'static str,
        /// The rate asked for, Hz.
        value: f64,
    },
    /// A sensor setting (pot noise, drop rate) outside its range.
    #[error("--{flag} {value}: expected a number from 0 to {max}")]
    Setting {
        /// The command-line flag the value came from (`pot-noise`, `drop-rate`).
        flag: &'static str,
        /// The value asked for.
        value: f64,
        /// The largest value accepted.
        max: f64,
    },
    /// A vehicle the model cannot be built from (clicks missing from a dyno table).
    #[error("{0}")]
    Vehicle(String),
    /// The fixed-step integration blew up: the vehicle is too stiff for the step.
    #[error(
        "the integration diverged at t = {time_s:.4} s: the vehicle's damping or stiffness \
         is too high for the {INTEGRATION_RATE_HZ} Hz step (check the unsprung masses, tyre \
         rates and dyno data)"
    )]
    Unstable {
        /// Script time of the first non-finite state, s.
        time_s: f64,
    },
}
