//! The session's clock: the integration step every sample is taken on, the fixed rate of
//! the `VEHICLE` message, the log time of t = 0 and the longest session.

/// Internal integration rate, Hz (fixed-step RK4).
pub(crate) const INTEGRATION_RATE_HZ: f64 = 5000.0;
/// Rate of the `VEHICLE` message, Hz.
pub(crate) const VEHICLE_RATE_HZ: f64 = 50.0;
/// Log time of the scenario's t = 0, s since the Unix epoch.
pub(crate) const START_EPOCH_S: u64 = 1_765_432_100;
/// Longest session accepted, s (bounds memory: about 0.9 M frames, 22 MB, per 10 minutes
/// at the default rates).
pub(crate) const MAX_DURATION_S: f64 = 3600.0;
