//! shocklog: suspension data to damper setup decisions.
//!
//! The data flows forward through the rooms: `vehicle` (description, dyno curves, the
//! design calculation), `sim` (synthetic sessions with known damping) and `cli` (one
//! module per subcommand). Formulas follow
//! `shared/domain/damping.md`.

pub mod cli;
pub mod sim;
pub mod units;
pub mod vehicle;
