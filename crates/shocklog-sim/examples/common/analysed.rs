//! A simulated session's candump text and DBC decoded and analysed as `shocklog analyse`
//! does, in memory: shared by the `accuracy_roll` example and the roll session tests
//! (`src/tests_roll.rs` includes this file by path).

use shocklog_analysis::{analyse_table, SessionInfo, Settings, Summary};
use shocklog_ingest::dbc::Dbc;
use shocklog_ingest::{LogFormat, ReadOptions};
use shocklog_vehicle::Vehicle;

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
    };
    analyse_table(ingest.table, vehicle, &settings, &info)
        .expect("the sim's log analyses")
        .summary
}
