//! The simulator behind `shocklog simulate`: synthetic sessions of the car with known
//! damping, as sample logs and as ground truth for the analysis (issue 5).
//!
//! Data flow: a scenario script gives the accelerations and driver channels; per axle a
//! half-car model (body heave and roll, two wheels) runs on a random road with fixed-step
//! RK4 at 5 kHz (`run`); the sensors sample it into CAN frames and the true damper
//! velocities and forces into sums (`recorder`), from which the [`truth`] is built. The
//! whole session is built in memory by [`simulate`]; files are the CLI's business.
//!
//! Pure library code: no I/O except [`write_candump`] into a caller's writer.

#![warn(missing_docs)]

pub mod accuracy;
mod can;
mod car;
mod error;
mod modal;
mod model;
mod recorder;
mod rng;
mod road;
mod run;
mod scenario;
mod session;
mod settings;
mod sums;
#[cfg(test)]
mod tests_conditions;
mod timing;
pub mod truth;
mod velocity;

pub use can::{write_candump, CanFrame};
pub use error::SimError;
pub use modal::{AxleModes, Mode, ROLL_FIT_BAND_HZ};
pub use road::{KerbSettings, RoadSettings};
pub use run::{true_damper_velocities, TrueDamperVelocities};
pub use scenario::{ScenarioKind, SIDESLIP_LAG_S};
pub use session::{simulate, Session};
pub use settings::{SimSettings, DROP_RATE, POT_NOISE_MM_RMS};
pub use shocklog_vehicle::{AxleClicksOverride, ClicksOverride, HeaveOverride};

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_closed_loop;
#[cfg(test)]
mod tests_laps;
#[cfg(test)]
mod tests_realism;
#[cfg(test)]
mod tests_roll;
#[cfg(test)]
mod tests_velocity;
