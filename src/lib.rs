//! shocklog: suspension data to damper setup decisions.
//!
//! The data flows forward through the rooms: `vehicle` (description, dyno curves, the
//! design calculation), `ingest` (CAN logs, MCAP, DBC decoding), `signals`, `conditions`,
//! `analysis`, `capture` (SocketCAN), `sim` (synthetic sessions with known damping) and `cli` (one
//! module per subcommand). Formulas follow
//! `shared/domain/damping.md`.

pub mod analysis;
pub mod capture;
pub mod cli;
pub mod conditions;
pub mod ingest;
pub mod names;
pub mod signals;
pub mod sim;
pub mod units;
pub mod vehicle;
