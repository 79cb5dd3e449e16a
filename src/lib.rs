//! shocklog: suspension data to damper setup decisions.
//!
//! The data flows forward through the rooms: `ingest` (CAN logs, MCAP, CSV, DBC decoding)
//! -> `signals` -> `conditions` -> `analysis` -> `report` (plots and HTML pages);
//! `capture` (SocketCAN at the bench); `vehicle` (description, dyno curves, the
//! design calculation), `sim` (synthetic sessions with known damping) and `cli` (one
//! module per subcommand). Formulas follow
//! `shared/domain/damping.md`.

pub mod analysis;
pub mod capture;
pub mod cli;
pub mod conditions;
pub mod ingest;
pub mod names;
pub mod report;
pub mod signals;
pub mod sim;
pub mod units;
pub mod vehicle;
