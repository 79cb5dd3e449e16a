//! The run loop: the loads on both axles from the script and the road, and the fixed-step
//! RK4 integration that hands every step's state to the recorder.

use crate::car::Car;
use crate::error::SimError;
use crate::model::{AxleModel, Loads, State};
use crate::recorder::Recorder;
use crate::road::Road;
use crate::scenario::Script;
use crate::timing::INTEGRATION_RATE_HZ;
use shocklog_vehicle::{AxleId, PerAxle};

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
        Loads {
            road_left_m: left,
            road_right_m: right,
            roll_moment_nm: axles[id].sprung_mass_kg * a_y * axles[id].roll_arm_m,
            // Braking (a_x < 0) pushes the front down and lifts the rear.
            heave_force_n: match id {
                AxleId::Front => pitch,
                AxleId::Rear => -pitch,
            },
        }
    })
}

/// The fixed-step loop: samples the state at every step the recorder asks for, then
/// advances both axles by one RK4 step.
pub(crate) fn integrate(
    axles: &PerAxle<AxleModel>,
    car: &Car,
    script: &Script,
    road: &Road,
    duration_s: f64,
    recorder: &mut Recorder,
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
        recorder.sample(step, axles, &states, &loads, car, script);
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
        if !states.iter().flat_map(|(_, x)| x).all(|x| x.is_finite()) {
            return Err(SimError::Unstable { time_s: t + dt });
        }
        distance_m = distance_end;
    }
    Ok(())
}
