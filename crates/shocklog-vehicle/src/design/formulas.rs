//! The closed-form formulas of the procedure (`shared/domain/damping.md`): ride
//! frequency and wheel rate, critical damping, roll stiffness and roll damping.

use std::f64::consts::PI;

/// Ride natural frequency of a corner: `f = sqrt(K_w / (m_s/2)) / (2 pi)`.
pub(crate) fn ride_frequency_hz(wheel_rate_n_per_m: f64, corner_mass_kg: f64) -> f64 {
    (wheel_rate_n_per_m / corner_mass_kg).sqrt() / (2.0 * PI)
}

/// Wheel rate for a ride frequency: `K_w = 4 pi^2 f^2 m_s/2`.
pub(crate) fn wheel_rate_for_frequency(frequency_hz: f64, corner_mass_kg: f64) -> f64 {
    4.0 * PI * PI * frequency_hz * frequency_hz * corner_mass_kg
}

/// Critical damping of a corner: `Cc = 2 sqrt(K_w m_s/2)`.
pub(crate) fn critical_damping(wheel_rate_n_per_m: f64, corner_mass_kg: f64) -> f64 {
    2.0 * (wheel_rate_n_per_m * corner_mass_kg).sqrt()
}

/// Roll stiffness of a pair of vertical rates across a track, N*m/rad:
/// `K_phi = K T^2 / 2`.
pub fn roll_stiffness_nm_per_rad(rate_n_per_m: f64, track_m: f64) -> f64 {
    rate_n_per_m * track_m * track_m / 2.0
}

/// Roll damping of two corner dampers, N*m*s/rad:
/// `C_roll = (C_comp + C_reb) T^2 / (4 MR_roll^2)`.
pub(crate) fn roll_damping(
    compression_coefficient: f64,
    rebound_coefficient: f64,
    track_m: f64,
    roll_motion_ratio: f64,
) -> f64 {
    (compression_coefficient + rebound_coefficient) * track_m * track_m
        / (4.0 * roll_motion_ratio * roll_motion_ratio)
}
