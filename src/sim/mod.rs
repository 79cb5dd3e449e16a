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
pub mod truth;

pub use can::{write_candump, CanFrame};
pub use modal::{AxleModes, Mode};
pub use road::RoadSettings;
pub use scenario::{Condition, ScenarioKind, Segment};
pub use truth::Truth;

use crate::units::G;
use crate::vehicle::design::{self, Design};
use crate::vehicle::{AxleId, Clicks, PerAxle, Vehicle};
use model::{AxleModel, DamperLaw, HeaveDamperModel, Loads, State, TableCurve};
use rng::{Rng, Stream};
use truth::{ConditionSums, Normalisation};

/// Internal integration rate, Hz (fixed-step RK4).
pub const INTEGRATION_RATE_HZ: f64 = 5000.0;
/// Rate of the `VEHICLE` message, Hz.
pub const VEHICLE_RATE_HZ: f64 = 50.0;
/// Log time of the scenario's t = 0, s since the Unix epoch.
pub const START_EPOCH_S: u64 = 1_765_432_100;
/// Longest session accepted, s (bounds memory: about 1.5 M frames per 10 minutes).
pub const MAX_DURATION_S: f64 = 4.0 * 3600.0;
/// Wheelbase used when the vehicle file gives none, m.
pub const DEFAULT_WHEELBASE_M: f64 = 1.575;

/// Pot reading at static ride height, corner dampers, mm.
pub const CORNER_POT_OFFSET_MM: f64 = 25.0;
/// Pot reading at static ride height, heave dampers, mm.
pub const HEAVE_POT_OFFSET_MM: f64 = 30.0;
pub const POT_NOISE_MM_RMS: f64 = 0.02;
pub const ACCEL_NOISE_M_S2_RMS: f64 = 0.05;
pub const GYRO_NOISE_DEG_S_RMS: f64 = 0.1;
pub const ACCEL_BIAS_M_S2: [f64; 3] = [0.03, -0.04, 0.05];
pub const GYRO_BIAS_DEG_S: [f64; 2] = [0.2, -0.15];
pub const JITTER_US_MAX: u32 = 100;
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
}

/// Heave damper setting from `--clicks`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum HeaveOverride {
    /// As in the vehicle file.
    #[default]
    Keep,
    /// Remove the heave dampers (the heave springs stay): the paper's no-heave layout.
    Remove,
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
    damper: &crate::vehicle::DamperModel,
) -> Result<(), SimError> {
    for direction in crate::vehicle::Direction::BOTH {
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
    let table = |model: &crate::vehicle::DamperModel, clicks: Clicks, what: &str| {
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
    let tyre_free = crate::units::nm_per_deg_to_nm_per_rad(
        axle_design.roll_stiffness.tyre_free_used_nm_per_deg,
    );
    let springs = design::roll_stiffness_nm_per_rad(corner_wheel_rate, axle.track_m);
    Ok(AxleModel {
        sprung_mass_kg: axle.sprung_mass_kg,
        corner_unsprung_mass_kg: 0.5 * axle.unsprung_mass_kg.max(0.5),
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

/// A sampling schedule: sample `j` at nominal time `j / rate`, taken at the nearest step.
struct Schedule {
    rate_hz: f64,
    next: u64,
}

impl Schedule {
    fn new(rate_hz: f64) -> Schedule {
        Schedule { rate_hz, next: 0 }
    }

    fn step_of(&self, j: u64) -> u64 {
        (j as f64 / self.rate_hz * INTEGRATION_RATE_HZ).round() as u64
    }

    /// The nominal times (µs from t = 0) of the samples due at `step`.
    fn due(&mut self, step: u64) -> Option<u64> {
        if self.step_of(self.next) == step {
            let us = (self.next as f64 * 1e6 / self.rate_hz).round() as u64;
            self.next += 1;
            Some(us)
        } else {
            None
        }
    }
}

/// Puts frames on the bus: jitter, drops, counts.
struct Bus {
    rng: Rng,
    frames: Vec<CanFrame>,
    dropped: u64,
}

impl Bus {
    fn send(&mut self, nominal_us: u64, id: u16, data: [u8; 8], len: u8) {
        let jitter_us = (self.rng.uniform() * f64::from(JITTER_US_MAX)) as u64;
        if self.rng.uniform() < DROP_PROBABILITY {
            self.dropped += 1;
            return;
        }
        self.frames.push(CanFrame {
            timestamp_ns: (START_EPOCH_S * 1_000_000 + nominal_us + jitter_us) * 1000,
            id,
            len,
            data,
        });
    }
}

/// Corner names in `[axle][side]` order.
const CORNER_SIGNALS: [[&str; 2]; 2] = [["pot_fl", "pot_fr"], ["pot_rl", "pot_rr"]];

fn pot_counts(displacement_mm: f64) -> u16 {
    (displacement_mm / can::POT_MM_PER_COUNT)
        .round()
        .clamp(0.0, f64::from(can::POT_ADC_COUNTS - 1)) as u16
}

/// Simulates a session of the vehicle (with `settings.clicks` applied).
pub fn simulate(vehicle: &Vehicle, settings: &SimSettings) -> Result<Session, SimError> {
    settings.validate()?;
    let vehicle = if settings.clicks == ClicksOverride::default() {
        vehicle.clone()
    } else {
        settings.clicks.apply(vehicle)?
    };
    let design = design::design(&vehicle);
    let axles = [
        axle_model(&vehicle, AxleId::Front, &design)?,
        axle_model(&vehicle, AxleId::Rear, &design)?,
    ];
    let wheelbase_m = vehicle.wheelbase_m.unwrap_or(DEFAULT_WHEELBASE_M);
    let total_mass = vehicle.total_mass_kg();
    // CG to front axle from the static axle loads.
    let rear_share = (vehicle.rear.sprung_mass_kg + vehicle.rear.unsprung_mass_kg) / total_mass;
    let cg_to_front_m = wheelbase_m * rear_share;
    let front_weight = 1.0 - rear_share; // interpolation weight of the front axle at the CG
    let pitch_n_per_m_s2 = total_mass * vehicle.cg_height_m / wheelbase_m;

    let script = scenario::Script::new(
        settings.scenario,
        settings.duration_s,
        settings.seed,
        wheelbase_m,
    );
    let dt = 1.0 / INTEGRATION_RATE_HZ;
    let steps = (settings.duration_s * INTEGRATION_RATE_HZ).round() as u64;
    let mut road_rng = Rng::new(settings.seed, Stream::Road);
    let road = road::Road::generate(
        -wheelbase_m - 1.0,
        script.max_speed_m_s() * settings.duration_s + wheelbase_m + 2.0,
        settings.road,
        &mut road_rng,
    );

    // Start in static equilibrium on the road.
    let mut states: [State; 2] = [[0.0; 8]; 2];
    for (i, state) in states.iter_mut().enumerate() {
        let x = if i == 0 { 0.0 } else { -wheelbase_m };
        let (l, r) = road.heights_m(x);
        let track = axles[i].track_m;
        *state = [0.5 * (l + r), (l - r) / track, l, r, 0.0, 0.0, 0.0, 0.0];
    }

    let layout = can::Layout {
        heave_front: axles[0].heave_damper.is_some(),
        heave_rear: axles[1].heave_damper.is_some(),
    };
    let mut bus = Bus {
        rng: Rng::new(settings.seed, Stream::Timing),
        frames: Vec::with_capacity(
            (settings.duration_s
                * (2.0 * settings.pot_rate_hz + 2.0 * settings.imu_rate_hz + VEHICLE_RATE_HZ))
                as usize
                + 16,
        ),
        dropped: 0,
    };
    let mut pot_rng = Rng::new(settings.seed, Stream::PotNoise);
    let mut imu_rng = Rng::new(settings.seed, Stream::ImuNoise);
    let mut pots = Schedule::new(settings.pot_rate_hz);
    let mut imu = Schedule::new(settings.imu_rate_hz);
    let mut car = Schedule::new(VEHICLE_RATE_HZ);

    let segments = script.segments().to_vec();
    let mut segment_cursor = 0usize;
    let mut sums = [ConditionSums::default(); Condition::ALL.len() + 1];
    let all = Condition::ALL.len();
    // Roll gradient over steady apexes: sum(phi a), sum(a^2), [axle][body, suspension].
    let mut gradient = [[(0.0_f64, 0.0_f64); 2]; 2];

    let mut distance_m = 0.0;
    let loads_at = |t: f64, distance: f64| -> [Loads; 2] {
        let (a_x, a_y) = script.accelerations_m_s2(t);
        let pitch = pitch_n_per_m_s2 * a_x;
        let mut loads = [Loads::default(); 2];
        for (i, load) in loads.iter_mut().enumerate() {
            let x = if i == 0 {
                distance
            } else {
                distance - wheelbase_m
            };
            let (l, r) = road.heights_m(x);
            *load = Loads {
                road_left_m: l,
                road_right_m: r,
                roll_moment_nm: axles[i].sprung_mass_kg * a_y * axles[i].roll_arm_m,
                // Braking (a_x < 0) pushes the front down and lifts the rear.
                heave_force_n: if i == 0 { pitch } else { -pitch },
            };
        }
        loads
    };

    for step in 0..=steps {
        let t = step as f64 * dt;
        let v0 = script.speed_m_s(t);
        let loads0 = loads_at(t, distance_m);

        // Samples of the state at t.
        while let Some(nominal_us) = pots.due(step) {
            let t_sample = nominal_us as f64 * 1e-6;
            while segment_cursor + 1 < segments.len() && segments[segment_cursor].end_s <= t_sample
            {
                segment_cursor += 1;
            }
            let segment = segments.get(segment_cursor).copied();
            let condition = segment.map(|s| s.condition);
            let mut corner_words = [0u16; 4];
            let mut heave_words = Vec::with_capacity(2);
            for (i, axle) in axles.iter().enumerate() {
                let s = axle.suspension(&states[i]);
                let mr = axle.corner_damper_motion_ratio;
                for side in 0..2 {
                    let mm = s.travel_m[side] / mr * 1000.0
                        + CORNER_POT_OFFSET_MM
                        + POT_NOISE_MM_RMS * pot_rng.normal();
                    corner_words[2 * i + side] = pot_counts(mm);
                }
                if let Some(heave) = &axle.heave_damper {
                    let s_h = 0.5 * (s.travel_m[0] + s.travel_m[1]);
                    let mm = s_h / heave.motion_ratio * 1000.0
                        + HEAVE_POT_OFFSET_MM
                        + POT_NOISE_MM_RMS * pot_rng.normal();
                    heave_words.push(pot_counts(mm));
                }
                // Truth: true velocities and forces.
                let heave_mr = axle.heave_damper.as_ref().map(|h| h.motion_ratio);
                let v_w = s.travel_velocity_m_s;
                let f_w = [s.damper_force_n[0] / mr, s.damper_force_n[1] / mr];
                let f3_w = heave_mr.map_or(0.0, |m| s.heave_damper_force_n / m);
                let v_h = 0.5 * (v_w[0] + v_w[1]);
                let roll_rate = (v_w[0] - v_w[1]) / axle.track_m;
                let moment = (f_w[0] - f_w[1]) * 0.5 * axle.track_m;
                let targets: &mut [ConditionSums] = &mut sums;
                for index in [condition.map(|c| c as usize), Some(all)]
                    .into_iter()
                    .flatten()
                {
                    let c = &mut targets[index];
                    if i == 0 {
                        c.samples += 1;
                    }
                    for side in 0..2 {
                        truth::add_damper(
                            &mut c.corners[i][side],
                            s.damper_force_n[side],
                            s.damper_velocity_m_s[side],
                        );
                    }
                    if heave_mr.is_some() {
                        truth::add_damper(
                            &mut c.heave_dampers[i],
                            s.heave_damper_force_n,
                            s.heave_damper_velocity_m_s,
                        );
                    }
                    c.heave_mode[i].add(f_w[0] + f_w[1] + f3_w, v_h);
                    c.roll_mode[i].add(moment, roll_rate);
                }
                if let Some(seg) = segment {
                    if seg.condition == Condition::Apex && t_sample >= seg.start_s + 1.0 {
                        let a_g = script.accelerations_m_s2(t_sample).1 / G;
                        let body = states[i][1].to_degrees();
                        let suspension =
                            ((s.travel_m[1] - s.travel_m[0]) / axle.track_m).to_degrees();
                        for (k, angle) in [body, suspension].into_iter().enumerate() {
                            gradient[i][k].0 += angle * a_g;
                            gradient[i][k].1 += a_g * a_g;
                        }
                    }
                }
            }
            let (data, len) = can::le_words(&corner_words);
            bus.send(nominal_us, can::SHOCK_POTS_ID, data, len);
            if !heave_words.is_empty() {
                let (data, len) = can::le_words(&heave_words);
                bus.send(nominal_us, can::HEAVE_POTS_ID, data, len);
            }
        }
        while let Some(nominal_us) = imu.due(step) {
            let t_sample = nominal_us as f64 * 1e-6;
            let drive = script.drive(t_sample);
            let acc = [
                axles[0].accelerations(&states[0], &loads0[0]),
                axles[1].accelerations(&states[1], &loads0[1]),
            ];
            let heave_accel = front_weight * acc[0][0] + (1.0 - front_weight) * acc[1][0];
            let roll_rate = front_weight * states[0][5] + (1.0 - front_weight) * states[1][5];
            let mut noisy = |value: f64, bias: f64, sd: f64| value + bias + sd * imu_rng.normal();
            let ax = noisy(drive.a_x_m_s2, ACCEL_BIAS_M_S2[0], ACCEL_NOISE_M_S2_RMS);
            let ay = noisy(drive.a_y_m_s2, ACCEL_BIAS_M_S2[1], ACCEL_NOISE_M_S2_RMS);
            let az = noisy(G + heave_accel, ACCEL_BIAS_M_S2[2], ACCEL_NOISE_M_S2_RMS);
            let yaw = noisy(
                drive.yaw_rate_rad_s.to_degrees(),
                GYRO_BIAS_DEG_S[0],
                GYRO_NOISE_DEG_S_RMS,
            );
            let roll = noisy(
                roll_rate.to_degrees(),
                GYRO_BIAS_DEG_S[1],
                GYRO_NOISE_DEG_S_RMS,
            );
            let words = [
                can::raw_i16(ax, can::ACCEL_FACTOR) as u16,
                can::raw_i16(ay, can::ACCEL_FACTOR) as u16,
                can::raw_i16(az, can::ACCEL_FACTOR) as u16,
            ];
            let (data, len) = can::le_words(&words);
            bus.send(nominal_us, can::IMU_ACCEL_ID, data, len);
            let mut gyro = [0u8; 8];
            gyro[0..2].copy_from_slice(&can::raw_i16(yaw, can::GYRO_FACTOR).to_be_bytes());
            gyro[2..4].copy_from_slice(&can::raw_i16(roll, can::GYRO_FACTOR).to_le_bytes());
            bus.send(nominal_us, can::IMU_GYRO_ID, gyro, 4);
        }
        while let Some(nominal_us) = car.due(step) {
            let drive = script.drive(nominal_us as f64 * 1e-6);
            let words = [
                can::raw_u16(drive.speed_m_s * 3.6, can::SPEED_FACTOR_KMH),
                can::raw_i16(drive.steering_deg, can::STEERING_FACTOR_DEG) as u16,
                can::raw_u16(drive.brake_pressure_bar, can::BRAKE_FACTOR_BAR),
                can::raw_u16(drive.throttle_pct, can::THROTTLE_FACTOR_PCT),
            ];
            let (data, len) = can::le_words(&words);
            bus.send(nominal_us, can::VEHICLE_ID, data, len);
        }
        if step == steps {
            break;
        }

        // Advance: speed and distance by Simpson's rule over the step.
        let v_mid = script.speed_m_s(t + 0.5 * dt);
        let v1 = script.speed_m_s(t + dt);
        let distance_mid = distance_m + 0.125 * dt * (3.0 * v0 + 6.0 * v_mid - v1) / 1.5;
        let distance_end = distance_m + dt * (v0 + 4.0 * v_mid + v1) / 6.0;
        let loads_mid = loads_at(t + 0.5 * dt, distance_mid);
        let loads_end = loads_at(t + dt, distance_end);
        for i in 0..2 {
            axles[i].rk4_step(
                &mut states[i],
                dt,
                [&loads0[i], &loads_mid[i], &loads_end[i]],
            );
        }
        distance_m = distance_end;
    }

    let mut frames = bus.frames;
    frames.sort_by_key(|f| (f.timestamp_ns, f.id));

    let norms = [0, 1].map(|i| {
        let axle_design = if i == 0 {
            &design.axles.front
        } else {
            &design.axles.rear
        };
        Normalisation {
            corner_motion_ratio: axles[i].corner_damper_motion_ratio,
            heave_motion_ratio: axles[i].heave_damper.as_ref().map(|h| h.motion_ratio),
            critical_ns_per_m: axle_design.critical_damping_ns_per_m,
            critical_roll_nms_per_rad: axle_design.critical_roll_damping_nms_per_rad,
        }
    });
    let mut effective = std::collections::BTreeMap::new();
    for condition in Condition::ALL {
        let s = &sums[condition as usize];
        if s.samples > 0 {
            effective.insert(
                condition.as_str().to_owned(),
                s.effective(&norms, settings.pot_rate_hz),
            );
        }
    }
    effective.insert(
        "all".to_owned(),
        sums[all].effective(&norms, settings.pot_rate_hz),
    );

    let linearised = if sums[Condition::Slalom as usize].samples > 0 {
        Condition::Slalom as usize
    } else {
        all
    };
    let modal = [0, 1].map(|i| {
        let pooled = |d: &truth::DamperSums| {
            let both = truth::Sums {
                fv: d[0].fv + d[1].fv,
                v2: d[0].v2 + d[1].v2,
                n: d[0].n + d[1].n,
            };
            both.coefficient()
        };
        let s = &sums[linearised];
        let corner = {
            let pooled_axle = truth::Sums {
                fv: s.corners[i][0][0].fv
                    + s.corners[i][0][1].fv
                    + s.corners[i][1][0].fv
                    + s.corners[i][1][1].fv,
                v2: s.corners[i][0][0].v2
                    + s.corners[i][0][1].v2
                    + s.corners[i][1][0].v2
                    + s.corners[i][1][1].v2,
                n: 1,
            };
            pooled_axle.coefficient().unwrap_or(0.0)
        };
        let heave = axles[i]
            .heave_damper
            .as_ref()
            .map(|_| pooled(&s.heave_dampers[i]).unwrap_or(0.0));
        let modes = modal::axle_modes(
            &axles[i],
            modal::LinearDampers {
                corner_ns_per_m: corner,
                heave_ns_per_m: heave.unwrap_or(0.0),
            },
        );
        truth::ModalTruth {
            heave: modes.heave,
            roll: modes.roll,
            heave_wheel_hop: modes.heave_wheel_hop,
            roll_wheel_hop: modes.roll_wheel_hop,
            heave_rigid_tyres: modes.heave_rigid_tyres,
            roll_rigid_tyres: modes.roll_rigid_tyres,
            heave_suspension_low_frequency: modes.heave_suspension_low_frequency,
            roll_suspension_low_frequency: modes.roll_suspension_low_frequency,
            linearised_over: if linearised == all { "all" } else { "slalom" }.to_owned(),
            corner_damper_ns_per_m: corner,
            heave_damper_ns_per_m: heave,
        }
    });

    let roll_gradients = [0, 1].map(|i| {
        let (body_static, suspension_static) = static_roll_per_g_deg(&axles[i]);
        let slope = |(xy, xx): (f64, f64)| (xx > 0.0).then(|| xy / xx);
        truth::RollGradient {
            apex_body: slope(gradient[i][0]),
            apex_suspension: slope(gradient[i][1]),
            static_body: body_static,
            static_suspension: suspension_static,
        }
    });

    let pot_channel = |i: usize, side: Option<usize>| -> truth::PotChannel {
        let (message, id, signal, mr, offset) = match side {
            Some(side) => (
                "SHOCK_POTS",
                can::SHOCK_POTS_ID,
                CORNER_SIGNALS[i][side],
                axles[i].corner_damper_motion_ratio,
                CORNER_POT_OFFSET_MM,
            ),
            None => (
                "HEAVE_POTS",
                can::HEAVE_POTS_ID,
                if i == 0 {
                    "pot_heave_front"
                } else {
                    "pot_heave_rear"
                },
                axles[i]
                    .heave_damper
                    .as_ref()
                    .map_or(f64::NAN, |h| h.motion_ratio),
                HEAVE_POT_OFFSET_MM,
            ),
        };
        truth::PotChannel {
            message: message.to_owned(),
            id,
            signal: signal.to_owned(),
            motion_ratio: mr,
            offset_mm: offset,
            stroke_mm: can::POT_STROKE_MM,
            mm_per_count: can::POT_MM_PER_COUNT,
        }
    };
    let corner_pots = truth::Corners::from_fn(|a, s| pot_channel(a, Some(s)));
    let heave_pots = PerAxle {
        front: layout.heave_front.then(|| pot_channel(0, None)),
        rear: layout.heave_rear.then(|| pot_channel(1, None)),
    };
    let mut notes = Vec::new();
    for (name, channel) in corner_pots.iter() {
        notes.push(can::PotNote {
            signal: CORNER_SIGNALS[usize::from(name.starts_with('R'))][usize::from(name.ends_with('R'))],
            text: format!(
                "{name} corner damper travel + {} mm (compression increases); damper motion ratio {}",
                channel.offset_mm, channel.motion_ratio
            ),
        });
    }
    for (axle, channel) in [("front", &heave_pots.front), ("rear", &heave_pots.rear)] {
        if let Some(channel) = channel {
            notes.push(can::PotNote {
                signal: if axle == "front" {
                    "pot_heave_front"
                } else {
                    "pot_heave_rear"
                },
                text: format!(
                    "{axle} heave damper travel + {} mm (compression increases); motion ratio {}",
                    channel.offset_mm, channel.motion_ratio
                ),
            });
        }
    }
    let dbc = can::dbc_text(
        layout,
        settings.pot_rate_hz,
        settings.imu_rate_hz,
        VEHICLE_RATE_HZ,
        &notes,
    );
    let signals = [
        ("accel_longitudinal", "IMU_ACCEL.imu_ax"),
        ("accel_lateral", "IMU_ACCEL.imu_ay"),
        ("accel_vertical", "IMU_ACCEL.imu_az"),
        ("yaw_rate", "IMU_GYRO.imu_yaw_rate"),
        ("roll_rate", "IMU_GYRO.imu_roll_rate"),
        ("speed", "VEHICLE.speed"),
        ("steering_angle", "VEHICLE.steering_angle"),
        ("brake_pressure", "VEHICLE.brake_pressure"),
        ("throttle", "VEHICLE.throttle"),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_owned(), v.to_owned()))
    .collect();

    let start = START_EPOCH_S as f64;
    let clicks_of = |id: AxleId| truth::AxleClicks {
        corner: vehicle.axle(id).corner.clicks,
        heave: vehicle.axle(id).heave_damper.as_ref().map(|h| h.clicks),
    };
    let parameters = [0, 1].map(|i| {
        let a = &axles[i];
        let axle_design = if i == 0 {
            &design.axles.front
        } else {
            &design.axles.rear
        };
        truth::AxleParameters {
            sprung_mass_kg: a.sprung_mass_kg,
            corner_unsprung_mass_kg: a.corner_unsprung_mass_kg,
            roll_inertia_kg_m2: a.roll_inertia_kg_m2,
            track_m: a.track_m,
            corner_wheel_rate_n_per_m: a.corner_wheel_rate_n_per_m,
            heave_spring_rate_at_wheels_n_per_m: a.heave_spring_rate_n_per_m,
            anti_roll_bar_nm_per_rad: a.anti_roll_bar_nm_per_rad,
            tyre_rate_n_per_m: a.tyre_rate_n_per_m,
            roll_arm_m: a.roll_arm_m,
            corner_damper_motion_ratio: a.corner_damper_motion_ratio,
            heave_damper_motion_ratio: a.heave_damper.as_ref().map(|h| h.motion_ratio),
            critical_damping_ns_per_m: axle_design.critical_damping_ns_per_m,
            critical_roll_damping_nms_per_rad: axle_design.critical_roll_damping_nms_per_rad,
        }
    });
    let [modal_front, modal_rear] = modal;
    let [gradient_front, gradient_rear] = roll_gradients;
    let [parameters_front, parameters_rear] = parameters;
    let truth = Truth {
        vehicle: vehicle.name.clone(),
        scenario: settings.scenario,
        seed: settings.seed,
        duration_s: settings.duration_s,
        start_time_s: start,
        clicks: PerAxle {
            front: clicks_of(AxleId::Front),
            rear: clicks_of(AxleId::Rear),
        },
        pot_rate_hz: settings.pot_rate_hz,
        imu_rate_hz: settings.imu_rate_hz,
        vehicle_rate_hz: VEHICLE_RATE_HZ,
        integration_rate_hz: INTEGRATION_RATE_HZ,
        road: settings.road,
        segments: segments
            .iter()
            .map(|s| truth::TruthSegment {
                start_s: start + s.start_s,
                end_s: start + s.end_s,
                condition: s.condition,
            })
            .collect(),
        effective,
        modal: PerAxle {
            front: modal_front,
            rear: modal_rear,
        },
        roll_gradient_deg_per_g: PerAxle {
            front: gradient_front,
            rear: gradient_rear,
        },
        channels: truth::Channels {
            corner_pots,
            heave_pots,
            signals,
        },
        sensors: truth::SensorNoise {
            pot_noise_mm_rms: POT_NOISE_MM_RMS,
            pot_adc_bits: 12,
            accel_noise_m_s2_rms: ACCEL_NOISE_M_S2_RMS,
            accel_bias_m_s2: ACCEL_BIAS_M_S2,
            gyro_noise_deg_s_rms: GYRO_NOISE_DEG_S_RMS,
            gyro_bias_deg_s: GYRO_BIAS_DEG_S,
            timestamp_jitter_us_max: JITTER_US_MAX,
            drop_probability: DROP_PROBABILITY,
            frames_written: frames.len() as u64,
            frames_dropped: bus.dropped,
        },
        model: PerAxle {
            front: parameters_front,
            rear: parameters_rear,
        },
    };
    let _ = cg_to_front_m;
    Ok(Session {
        frames,
        dbc,
        truth,
        vehicle,
    })
}

/// Static roll per g of the linear axle model, deg/g: (body to road, suspension).
fn static_roll_per_g_deg(axle: &AxleModel) -> (f64, f64) {
    // Roll half at rest: [T^2/2 k_d, -T k_d; -T/2 k_d, k_d + k_t] [phi; w] = [M; 0].
    let t = axle.track_m;
    let k_d = axle.corner_wheel_rate_n_per_m + 2.0 * axle.anti_roll_bar_nm_per_rad / (t * t);
    let k_t = axle.tyre_rate_n_per_m;
    let moment = axle.sprung_mass_kg * G * axle.roll_arm_m;
    let (a, b, c, d) = (0.5 * t * t * k_d, -t * k_d, -0.5 * t * k_d, k_d + k_t);
    let det = a * d - b * c;
    let phi = d * moment / det;
    let w = -c * moment / det;
    // Suspension roll (s_r - s_l)/T = -2 (w - phi T/2) / T.
    let suspension = -2.0 * (w - 0.5 * phi * t) / t;
    (phi.to_degrees(), suspension.to_degrees())
}

#[cfg(test)]
mod tests;
