//! The vehicle file: the input split at its first NUL byte into a vehicle TOML and the
//! dyno CSV it names (any name), read through `parse_str` (what `read_file`, and so
//! `analyse --vehicle` and `design --vehicle`, use) with the CSV from memory. A car that
//! is accepted is evaluated: forces and coefficients at a few velocities for every
//! setpoint of every damper, and the whole design procedure. Errors are fine; panics,
//! negative forces and tables past the limits are findings.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shocklog_vehicle::limits::{MAX_SETPOINTS_PER_DIRECTION, MAX_VELOCITY_POINTS};
use shocklog_vehicle::{design, parse_str, DamperModel, Direction};

const SPEEDS_M_S: [f64; 9] = [0.0, 1e-6, 0.001, 0.025, 0.1, 0.5, 100.0, -0.05, f64::NAN];

fn evaluate(model: &DamperModel) {
    assert!(model.velocities_m_s().len() <= MAX_VELOCITY_POINTS);
    for direction in Direction::BOTH {
        assert!(model.setpoints(direction).count() <= MAX_SETPOINTS_PER_DIRECTION);
        for setpoint in model.setpoints(direction) {
            assert!(model.has_setpoint(direction, setpoint));
            for speed in SPEEDS_M_S {
                let force = model.force(direction, setpoint, speed).expect("a tabulated setpoint");
                assert!(!(force.force_n < 0.0), "{force:?} at {speed}");
                let _ = model.coefficient(direction, setpoint, speed);
                if let Some((j, _)) = model.segment(speed.abs()) {
                    assert!(j < model.velocities_m_s().len());
                }
            }
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let (toml, csv) = match data.iter().position(|&b| b == 0) {
        Some(nul) => (&data[..nul], &data[nul + 1..]),
        None => (data, &[][..]),
    };
    let Ok(toml) = std::str::from_utf8(toml) else {
        return;
    };
    let csv = String::from_utf8_lossy(csv).into_owned();
    let read_csv = |_: &str| Ok(csv.clone());
    let Ok(vehicle) = parse_str(toml, "fuzz.toml", &read_csv) else {
        return;
    };
    for axle in [&vehicle.front, &vehicle.rear] {
        evaluate(&axle.corner.damper);
        if let Some(heave) = &axle.heave_damper {
            evaluate(&heave.damper);
        }
    }
    let _ = design::design(&vehicle);
});
