//! The simulator behind `shocklog simulate`: synthetic sessions of the car with known
//! damping, as sample logs and as ground truth for the analysis (issue 5).
//!
//! Data flow: a [`scenario::Script`] gives the accelerations and driver channels; per
//! axle a half-car [`model`] (body heave and roll, two wheels) runs on a random road
//! ([`road`]) with fixed-step RK4 at [`INTEGRATION_RATE_HZ`]; sensors sample it into CAN
//! frames ([`can`]) and the true damper velocities and forces into the [`truth`]. The
//! whole session is built in memory by [`simulate`]; files are the CLI's business.
//!
//! Pure library code: no I/O except [`write_candump`] into a caller's writer.

pub mod can;
mod modal;
mod model;
mod rng;
pub mod road;
pub mod scenario;
mod session;
pub mod truth;

pub use can::{write_candump, CanFrame};
pub use modal::{AxleModes, Mode};
pub use road::RoadSettings;
pub use scenario::{Condition, ScenarioKind, Segment};
pub use session::simulate;
pub use truth::Truth;

use model::{AxleModel, DamperLaw, HeaveDamperModel, TableCurve};
use shocklog_vehicle::design::{self, Design};
use shocklog_vehicle::{AxleId, Clicks, Vehicle};

/// Internal integration rate, Hz (fixed-step RK4).
pub const INTEGRATION_RATE_HZ: f64 = 5000.0;
/// Rate of the `VEHICLE` message, Hz.
pub const VEHICLE_RATE_HZ: f64 = 50.0;
/// Log time of the scenario's t = 0, s since the Unix epoch.
pub const START_EPOCH_S: u64 = 1_765_432_100;
/// Longest session accepted, s (bounds memory: about 0.9 M frames, 22 MB, per 10 minutes
/// at the default rates).
pub const MAX_DURATION_S: f64 = 3600.0;
/// Smallest unsprung mass per corner simulated, kg.
pub const MIN_CORNER_UNSPRUNG_KG: f64 = 3.0;
/// Wheelbase used when the vehicle file gives none, m.
pub const DEFAULT_WHEELBASE_M: f64 = 1.575;

/// Pot reading at static ride height, corner dampers, mm.
pub const CORNER_POT_OFFSET_MM: f64 = 25.0;
/// Pot reading at static ride height, heave dampers, mm.
pub const HEAVE_POT_OFFSET_MM: f64 = 30.0;
/// White noise on every pot reading, mm rms.
pub const POT_NOISE_MM_RMS: f64 = 0.02;
/// Accelerometer white noise, m/s^2 rms.
pub const ACCEL_NOISE_M_S2_RMS: f64 = 0.05;
/// Gyro white noise, deg/s rms.
pub const GYRO_NOISE_DEG_S_RMS: f64 = 0.1;
/// Constant accelerometer bias (ax, ay, az), m/s^2.
pub const ACCEL_BIAS_M_S2: [f64; 3] = [0.03, -0.04, 0.05];
/// Constant gyro bias (yaw, roll), deg/s.
pub const GYRO_BIAS_DEG_S: [f64; 2] = [0.2, -0.15];
/// Frames are late by a uniform 0 .. this many microseconds.
pub const JITTER_US_MAX: u32 = 100;
/// Probability that a frame is lost.
pub const DROP_PROBABILITY: f64 = 0.0005;

/// Errors in the settings of a simulation; messages name the value and the choices.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("--clicks `{spec}`: {message}")]
    Clicks { spec: String, message: String },
    #[error("--duration {value}: expected a positive number of seconds up to {MAX_DURATION_S}")]
    Duration { value: f64 },
    #[error("--{flag} {value}: expected a rate in Hz from 1 to {INTEGRATION_RATE_HZ} (the integration rate)")]
    Rate { flag: &'static str, value: f64 },
    #[error("{0}")]
    Vehicle(String),
    #[error(
        "the integration diverged at t = {time_s:.4} s: the vehicle's damping or stiffness \
         is too high for the {INTEGRATION_RATE_HZ} Hz step (check the unsprung masses, tyre \
         rates and dyno data)"
    )]
    Unstable { time_s: f64 },
}

/// Heave damper setting from `--clicks`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum HeaveOverride {
    /// As in the vehicle file.
    #[default]
    Keep,
    /// Remove the heave dampers (the heave springs stay): the paper's no-heave layout.
    Remove,
    /// These clicks on both heave dampers.
    Set(Clicks),
}

/// Clicks that replace the vehicle's on both axles: `corner=5/6,heave=none`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ClicksOverride {
    pub corner: Option<Clicks>,
    pub heave: HeaveOverride,
}

impl ClicksOverride {
    /// Parses `corner=C/R` and `heave=C/R` or `heave=none`, comma separated.
    pub fn parse(spec: &str) -> Result<ClicksOverride, SimError> {
        let fail = |message: String| SimError::Clicks {
            spec: spec.to_owned(),
            message,
        };
        let mut result = ClicksOverride::default();
        for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let Some((key, value)) = part.split_once('=') else {
                return Err(fail(format!(
                    "`{part}` is not `key=value`; expected e.g. `corner=5/6,heave=none`"
                )));
            };
            let value = value.trim();
            match key.trim() {
                "corner" => result.corner = Some(parse_pair(value).map_err(fail)?),
                "heave" if value.eq_ignore_ascii_case("none") => {
                    result.heave = HeaveOverride::Remove
                }
                "heave" => result.heave = HeaveOverride::Set(parse_pair(value).map_err(fail)?),
                other => {
                    return Err(fail(format!(
                        "unknown damper `{other}`; expected `corner` or `heave`"
                    )))
                }
            }
        }
        if result == ClicksOverride::default() {
            return Err(fail(
                "nothing to set; expected e.g. `corner=5/6,heave=none` or `corner=3/4,heave=5/6`"
                    .to_owned(),
            ));
        }
        Ok(result)
    }

    /// The vehicle with these clicks; setpoints are checked against the dyno tables.
    pub fn apply(&self, vehicle: &Vehicle) -> Result<Vehicle, SimError> {
        let mut car = vehicle.clone();
        for id in [AxleId::Front, AxleId::Rear] {
            let axle = match id {
                AxleId::Front => &mut car.front,
                AxleId::Rear => &mut car.rear,
            };
            if let Some(clicks) = self.corner {
                check_setpoints("corner", id, clicks, &axle.corner.damper)?;
                axle.corner.clicks = clicks;
            }
            match self.heave {
                HeaveOverride::Keep => {}
                HeaveOverride::Remove => axle.heave_damper = None,
                HeaveOverride::Set(clicks) => {
                    let Some(heave) = axle.heave_damper.as_mut() else {
                        return Err(SimError::Clicks {
                            spec: format!("heave={}/{}", clicks.compression, clicks.rebound),
                            message: format!(
                                "the vehicle has no {} heave damper to set",
                                id.as_str()
                            ),
                        });
                    };
                    check_setpoints("heave", id, clicks, &heave.damper)?;
                    heave.clicks = clicks;
                }
            }
        }
        Ok(car)
    }
}

fn parse_pair(value: &str) -> Result<Clicks, String> {
    let bad = || {
        format!(
            "`{value}` is not `compression/rebound` setpoints, e.g. `5/6` (or `none` for heave)"
        )
    };
    let (c, r) = value.split_once('/').ok_or_else(bad)?;
    Ok(Clicks {
        compression: c.trim().parse().map_err(|_| bad())?,
        rebound: r.trim().parse().map_err(|_| bad())?,
    })
}

fn check_setpoints(
    kind: &str,
    axle: AxleId,
    clicks: Clicks,
    damper: &shocklog_vehicle::DamperModel,
) -> Result<(), SimError> {
    for direction in shocklog_vehicle::Direction::BOTH {
        let setpoint = clicks.get(direction);
        if !damper.has_setpoint(direction, setpoint) {
            let known: Vec<String> = damper.setpoints(direction).map(|s| s.to_string()).collect();
            return Err(SimError::Clicks {
                spec: format!("{kind}={}/{}", clicks.compression, clicks.rebound),
                message: format!(
                    "the {} {kind} damper `{}` has no {direction} setpoint {setpoint}; it has {}",
                    axle.as_str(),
                    damper.name,
                    known.join(", ")
                ),
            });
        }
    }
    Ok(())
}

/// Everything a simulation needs besides the vehicle.
#[derive(Clone, Debug, PartialEq)]
pub struct SimSettings {
    pub scenario: ScenarioKind,
    pub duration_s: f64,
    pub seed: u64,
    pub clicks: ClicksOverride,
    pub pot_rate_hz: f64,
    pub imu_rate_hz: f64,
    pub road: RoadSettings,
}

impl SimSettings {
    /// The defaults: the scenario's duration, seed 1, pots 500 Hz, IMU 200 Hz, smooth track.
    pub fn new(scenario: ScenarioKind) -> SimSettings {
        SimSettings {
            scenario,
            duration_s: scenario.default_duration_s(),
            seed: 1,
            clicks: ClicksOverride::default(),
            pot_rate_hz: 500.0,
            imu_rate_hz: 200.0,
            road: RoadSettings::SMOOTH_TRACK,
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
        Ok(())
    }
}

/// A simulated session in memory.
#[derive(Clone, Debug)]
pub struct Session {
    /// Every frame, in time order: what `PREFIX.log` holds (and a later MCAP writer).
    pub frames: Vec<CanFrame>,
    /// The DBC describing the frames.
    pub dbc: String,
    pub truth: Truth,
    /// The vehicle as simulated (after `--clicks`).
    pub vehicle: Vehicle,
}

/// The per-axle model of a vehicle (clicks as in the vehicle).
fn axle_model(vehicle: &Vehicle, id: AxleId, design: &Design) -> Result<AxleModel, SimError> {
    let axle = vehicle.axle(id);
    let axle_design = match id {
        AxleId::Front => &design.axles.front,
        AxleId::Rear => &design.axles.rear,
    };
    let spring_mr = axle.corner.spring_motion_ratio.static_ratio();
    let corner_wheel_rate = axle.corner.spring_rate_n_per_m / (spring_mr * spring_mr);
    let table = |model: &shocklog_vehicle::DamperModel, clicks: Clicks, what: &str| {
        TableCurve::new(model, clicks.compression, clicks.rebound)
            .map(DamperLaw::Table)
            .ok_or_else(|| {
                SimError::Vehicle(format!(
                    "{} {what} damper: clicks {}/{} are not in the dyno table `{}`",
                    id.as_str(),
                    clicks.compression,
                    clicks.rebound,
                    model.name
                ))
            })
    };
    let heave_damper = match &axle.heave_damper {
        Some(heave) => Some(HeaveDamperModel {
            motion_ratio: heave.motion_ratio.static_ratio(),
            law: table(&heave.damper, heave.clicks, "heave")?,
        }),
        None => None,
    };
    let heave_spring_rate = axle.heave_spring.as_ref().map_or(0.0, |spring| {
        let mr = spring.motion_ratio.static_ratio();
        spring.spring_rate_n_per_m / (mr * mr)
    });
    // Tyre-free roll stiffness as the design uses it, less the installed corner springs.
    let tyre_free = shocklog_vehicle::units::nm_per_deg_to_nm_per_rad(
        axle_design.roll_stiffness.tyre_free_used_nm_per_deg,
    );
    let springs = design::roll_stiffness_nm_per_rad(corner_wheel_rate, axle.track_m);
    Ok(AxleModel {
        sprung_mass_kg: axle.sprung_mass_kg,
        // A vehicle file may give no unsprung mass; a few kg keep the wheel modes
        // within what the fixed step integrates.
        corner_unsprung_mass_kg: (0.5 * axle.unsprung_mass_kg).max(MIN_CORNER_UNSPRUNG_KG),
        roll_inertia_kg_m2: axle.roll_inertia_kg_m2,
        track_m: axle.track_m,
        corner_wheel_rate_n_per_m: corner_wheel_rate,
        corner_damper_motion_ratio: axle.corner.damper_motion_ratio.static_ratio(),
        corner_damper: table(&axle.corner.damper, axle.corner.clicks, "corner")?,
        heave_spring_rate_n_per_m: heave_spring_rate,
        heave_damper,
        anti_roll_bar_nm_per_rad: (tyre_free - springs).max(0.0),
        tyre_rate_n_per_m: axle.tyre_rate_n_per_m,
        roll_arm_m: roll_arm_m(vehicle, id),
    })
}

/// Sprung CG height over this axle's roll centre (h_s as in design's roll split).
fn roll_arm_m(vehicle: &Vehicle, id: AxleId) -> f64 {
    let (f, r) = (&vehicle.front, &vehicle.rear);
    let m_s = f.sprung_mass_kg + r.sprung_mass_kg;
    let h_s = (vehicle.total_mass_kg() * vehicle.cg_height_m
        - f.unsprung_mass_kg * f.tyre_loaded_radius_m
        - r.unsprung_mass_kg * r.tyre_loaded_radius_m)
        / m_s;
    h_s - vehicle.axle(id).roll_centre_height_m
}

#[cfg(test)]
mod tests;
