//! What the `accuracy_roll` example and the roll session tests share (`src/tests_roll.rs`
//! includes this file by path): a simulated session's candump text and DBC decoded and
//! analysed as `shocklog analyse` does, in memory, and the car with linear dampers.

use shocklog_analysis::{analyse_table, SessionInfo, Settings, Summary};
use shocklog_ingest::dbc::Dbc;
use shocklog_ingest::{LogFormat, ReadOptions};
use shocklog_vehicle::damper::{DamperModel, Direction};
use shocklog_vehicle::{Clicks, Vehicle};
use std::collections::BTreeMap;
use std::sync::Arc;

/// The summary of the candump text `log`, decoded with `dbc`, for `vehicle` as simulated.
///
/// # Panics
/// If the simulator's own log or DBC does not read, or the analysis fails on it: both
/// are bugs of the simulator or the analysis.
pub fn analysed(log: Vec<u8>, dbc: &str, vehicle: &Vehicle) -> Summary {
    let dbc = Dbc::from_bytes(dbc.as_bytes(), "simulated.dbc").expect("the sim's DBC");
    let options = ReadOptions {
        dbc: Some(&dbc),
        ..ReadOptions::default()
    };
    let ingest = shocklog_ingest::read_from(
        std::io::Cursor::new(log),
        LogFormat::CandumpLog,
        &options,
        None,
    )
    .expect("the sim's log reads");
    let settings = Settings::for_vehicle(vehicle);
    let info = SessionInfo {
        name: "simulated",
        ingest: &ingest.stats,
        log_info: &ingest.info,
        clicks_source: "the vehicle file",
    };
    analyse_table(ingest.table, vehicle, &settings, &info)
        .expect("the sim's log analyses")
        .summary
}

/// The same table with every row made one symmetric linear damper: the mean of the
/// coefficients the table has at 50 mm/s at `clicks` (compression and rebound). A damper
/// with different compression and rebound coefficients is not linear in roll when the
/// body also heaves (both sides then use the same direction), so only a symmetric one is.
fn linearised(model: &DamperModel, clicks: Clicks) -> DamperModel {
    let velocities = model.velocities_m_s().to_vec();
    let at = |direction, setpoint| {
        model
            .coefficient(direction, setpoint, 0.05)
            .expect("a tabulated setpoint")
    };
    let c = 0.5
        * (at(Direction::Compression, clicks.compression) + at(Direction::Rebound, clicks.rebound));
    let mut forces = BTreeMap::new();
    for direction in [Direction::Compression, Direction::Rebound] {
        for setpoint in model.setpoints(direction).collect::<Vec<_>>() {
            forces.insert(
                (direction, setpoint),
                velocities.iter().map(|v| c * v).collect(),
            );
        }
    }
    DamperModel::from_forces(format!("{} (linear)", model.name), velocities, forces)
        .expect("a valid table")
}

/// The vehicle at its clicks with every damper replaced by its symmetric linear one.
pub fn linear_vehicle(vehicle: &Vehicle) -> Vehicle {
    let mut v = vehicle.clone();
    for axle in [&mut v.front, &mut v.rear] {
        axle.corner.damper = Arc::new(linearised(&axle.corner.damper, axle.corner.clicks));
        if let Some(heave) = axle.heave_damper.as_mut() {
            heave.damper = Arc::new(linearised(&heave.damper, heave.clicks));
        }
    }
    v
}
