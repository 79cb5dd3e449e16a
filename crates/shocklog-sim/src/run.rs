//! The run loop: the loads on both axles from the script and the road, and the fixed-step
//! RK4 integration that hands every step's state to the recorder (or to another
//! [`Sampler`], such as the probe of the true damper velocities).

use crate::car::axle_model;
use crate::car::Car;
use crate::error::SimError;
use crate::model::{AxleModel, Loads, State};
use crate::recorder::Recorder;
use crate::rng::{Rng, Stream};
use crate::road::Road;
use crate::scenario::Script;
use crate::settings::SimSettings;
use crate::timing::INTEGRATION_RATE_HZ;
use shocklog_vehicle::design::{self, Design};
use shocklog_vehicle::{AxleId, ClicksOverride, CornerId, PerAxle, PerCorner, Vehicle};

/// The loads on both axles at a time and distance travelled (front axle).
fn loads_at(
    axles: &PerAxle<AxleModel>,
    car: &Car,
    script: &Script,
    road: &Road,
    t_s: f64,
    distance_m: f64,
) -> PerAxle<Loads> {
    let (a_x, a_y) = script.accelerations_m_s2(t_s);
    let pitch = car.pitch_n_per_m_s2 * a_x;
    PerAxle::from_fn(|id| {
        let x = match id {
            AxleId::Front => distance_m,
            AxleId::Rear => distance_m - car.wheelbase_m,
        };
        let (left, right) = road.heights_m(x);
        let geometric = axles[id].geometric_transfer_n_per_m_s2 * a_y;
        Loads {
            road_left_m: left,
            road_right_m: right,
            roll_moment_nm: axles[id].sprung_mass_kg * a_y * axles[id].roll_arm_m,
            // Braking (a_x < 0) pushes the front down and lifts the rear.
            heave_force_n: match id {
                AxleId::Front => pitch,
                AxleId::Rear => -pitch,
            },
            // A left turn (a_y > 0) unloads the left tyre.
            tyre_load_transfer_n: [-geometric, geometric],
        }
    })
}

/// Largest body or wheel displacement from static equilibrium a car can have, m (roll:
/// rad).
const MAX_DISPLACEMENT_M: f64 = 1.0;
/// Largest vertical velocity of the body or a wheel a car can have, m/s.
const MAX_VELOCITY_M_S: f64 = 30.0;

/// Whether a state is one a car can be in. A diverging integration used to run away to
/// infinity; with tyres that cannot pull, an unstable wheel mode instead throws the wheel
/// off the road again and again, so a bound on the state catches it.
fn is_physical(x: &State) -> bool {
    // Positions first (m, and roll in rad: a radian is as impossible as a metre), then
    // velocities.
    x.iter().enumerate().all(|(i, &value)| {
        let limit = if i < 4 {
            MAX_DISPLACEMENT_M
        } else {
            MAX_VELOCITY_M_S
        };
        value.abs() < limit
    })
}

/// What the loop hands every integration step's state to.
pub(crate) trait Sampler {
    /// The states and loads of both axles at integration step `step`.
    fn sample(&mut self, at: &Step<'_>);
}

/// One integration step as a [`Sampler`] sees it.
pub(crate) struct Step<'a> {
    /// Index of the step (time `index / INTEGRATION_RATE_HZ`).
    pub index: u64,
    pub axles: &'a PerAxle<AxleModel>,
    pub states: &'a PerAxle<State>,
    pub loads: &'a PerAxle<Loads>,
    pub car: &'a Car,
    pub script: &'a Script,
}

impl Sampler for Recorder {
    fn sample(&mut self, at: &Step<'_>) {
        let Step {
            index,
            axles,
            states,
            loads,
            car,
            script,
        } = *at;
        Recorder::sample(self, index, axles, states, loads, car, script);
    }
}

/// The fixed-step loop: samples the state at every step the recorder asks for, then
/// advances both axles by one RK4 step.
fn integrate(
    axles: &PerAxle<AxleModel>,
    car: &Car,
    script: &Script,
    road: &Road,
    duration_s: f64,
    recorder: &mut impl Sampler,
) -> Result<(), SimError> {
    let dt = 1.0 / INTEGRATION_RATE_HZ;
    let steps = (duration_s * INTEGRATION_RATE_HZ).round() as u64;
    // Start in static equilibrium on the road under each axle.
    let mut states: PerAxle<State> = PerAxle::from_fn(|id| {
        let x = match id {
            AxleId::Front => 0.0,
            AxleId::Rear => -car.wheelbase_m,
        };
        let (l, r) = road.heights_m(x);
        [
            0.5 * (l + r),
            (l - r) / axles[id].track_m,
            l,
            r,
            0.0,
            0.0,
            0.0,
            0.0,
        ]
    });
    let mut distance_m = 0.0;
    for step in 0..=steps {
        let t = step as f64 * dt;
        let loads = loads_at(axles, car, script, road, t, distance_m);
        recorder.sample(&Step {
            index: step,
            axles,
            states: &states,
            loads: &loads,
            car,
            script,
        });
        if step == steps {
            break;
        }
        // Distance at the middle and end of the step from the speed (Simpson's rule).
        let (v0, v_mid, v1) = (
            script.speed_m_s(t),
            script.speed_m_s(t + 0.5 * dt),
            script.speed_m_s(t + dt),
        );
        let distance_mid = distance_m + dt * (5.0 * v0 + 8.0 * v_mid - v1) / 24.0;
        let distance_end = distance_m + dt * (v0 + 4.0 * v_mid + v1) / 6.0;
        let loads_mid = loads_at(axles, car, script, road, t + 0.5 * dt, distance_mid);
        let loads_end = loads_at(axles, car, script, road, t + dt, distance_end);
        for id in AxleId::BOTH {
            axles[id].rk4_step(
                &mut states[id],
                dt,
                [&loads[id], &loads_mid[id], &loads_end[id]],
            );
        }
        if !states.iter().all(|(_, x)| is_physical(x)) {
            return Err(SimError::Unstable { time_s: t + dt });
        }
        distance_m = distance_end;
    }
    Ok(())
}

/// One session's model, script and road, built from the vehicle and the settings: what
/// [`crate::simulate`] and [`true_damper_velocities`] both run.
pub(crate) struct Setup {
    /// The vehicle as simulated (after the settings' clicks).
    pub vehicle: Vehicle,
    pub design: Design,
    pub axles: PerAxle<AxleModel>,
    pub car: Car,
    pub script: Script,
    pub road: Road,
}

impl Setup {
    /// Checks the settings and builds the session's parts.
    pub(crate) fn new(vehicle: &Vehicle, settings: &SimSettings) -> Result<Setup, SimError> {
        settings.validate()?;
        let vehicle = if settings.clicks == ClicksOverride::default() {
            vehicle.clone()
        } else {
            settings.clicks.apply(vehicle)?
        };
        let design = design::design(&vehicle);
        let axles = PerAxle {
            front: axle_model(&vehicle, AxleId::Front, &design)?,
            rear: axle_model(&vehicle, AxleId::Rear, &design)?,
        };
        let car = Car::new(&vehicle);
        let script = Script::new(
            settings.scenario,
            settings.duration_s,
            settings.seed,
            car.wheelbase_m,
        )
        .with_sideslip_lag_s(settings.sideslip_lag_s);
        let road = Road::generate(
            -car.wheelbase_m - 1.0,
            script.max_speed_m_s() * settings.duration_s + car.wheelbase_m + 2.0,
            settings.road,
            &mut Rng::new(settings.seed, Stream::Road),
        );
        Ok(Setup {
            vehicle,
            design,
            axles,
            car,
            script,
            road,
        })
    }

    /// Integrates `duration_s` from static equilibrium, handing every step to `sampler`.
    pub(crate) fn run(&self, duration_s: f64, sampler: &mut impl Sampler) -> Result<(), SimError> {
        integrate(
            &self.axles,
            &self.car,
            &self.script,
            &self.road,
            duration_s,
            sampler,
        )
    }
}

/// The true damper velocities of a session, sampled at the pot rate from the integrator
/// state (no noise, no quantisation, no lost frames): what an ideal pot and an ideal
/// derivative would give. For measurements of the simulator itself (the `realism`
/// example) and of velocity estimates against the truth.
#[derive(Clone, Debug, PartialEq)]
pub struct TrueDamperVelocities {
    /// Sample rate, Hz: sample `j` is at `j / rate_hz` s from the scenario's start.
    pub rate_hz: f64,
    /// Corner damper velocities, m/s, compression positive.
    pub corners_m_s: PerCorner<Vec<f64>>,
    /// Share of the integration steps each tyre spent off the road (lift-off), 0..1.
    pub airborne_share: PerCorner<f64>,
}

/// Runs the session of `settings` (the same model, road and script as
/// [`crate::simulate`]) and returns its true corner damper velocities at the pot rate.
pub fn true_damper_velocities(
    vehicle: &Vehicle,
    settings: &SimSettings,
) -> Result<TrueDamperVelocities, SimError> {
    let setup = Setup::new(vehicle, settings)?;
    let mut probe = VelocityProbe {
        rate_hz: settings.pot_rate_hz,
        next: 0,
        corners_m_s: PerCorner::default(),
        airborne_steps: [0; 4],
        steps: 0,
    };
    setup.run(settings.duration_s, &mut probe)?;
    let steps = probe.steps.max(1) as f64;
    Ok(TrueDamperVelocities {
        rate_hz: settings.pot_rate_hz,
        corners_m_s: probe.corners_m_s,
        airborne_share: PerCorner::from_array(probe.airborne_steps.map(|n| n as f64 / steps)),
    })
}

/// The [`Sampler`] behind [`true_damper_velocities`]: the pots' schedule (sample `j` at
/// the step nearest `j / rate`), the true velocities.
struct VelocityProbe {
    rate_hz: f64,
    next: u64,
    corners_m_s: PerCorner<Vec<f64>>,
    airborne_steps: [u64; 4],
    steps: u64,
}

impl Sampler for VelocityProbe {
    fn sample(&mut self, at: &Step<'_>) {
        let (axles, states, loads) = (at.axles, at.states, at.loads);
        self.steps += 1;
        let due =
            (self.next as f64 / self.rate_hz * INTEGRATION_RATE_HZ).round() as u64 == at.index;
        for (index, corner) in CornerId::ALL.into_iter().enumerate() {
            let (id, side) = (corner.axle(), corner.side());
            let (axle, state, load) = (&axles[id], &states[id], &loads[id]);
            let road = [load.road_left_m, load.road_right_m][side];
            // Off the road: the tyre force is clamped above what its deflection asks for.
            let deflection_force = axle.tyre_rate_n_per_m * (road - state[2 + side]);
            if axle.tyre_forces_n(state, load)[side] > deflection_force {
                self.airborne_steps[index] += 1;
            }
            if due {
                let v = axle.suspension(state).damper_velocity_m_s[side];
                self.corners_m_s[corner].push(v);
            }
        }
        if due {
            self.next += 1;
        }
    }
}
