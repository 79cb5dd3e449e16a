//! Damping ratios: ride (corner and heave dampers), total ride with a heave damper, and
//! roll, for every setpoint and tabulated velocity.

use super::axle::AxleCalc;
use super::formulas::roll_damping;
use crate::damper::{DamperModel, Direction};
use serde::Serialize;

/// Which damper a ride ratio is of.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DamperKind {
    /// A corner damper.
    Corner,
    /// The heave (third) damper.
    Heave,
}

/// Ride damping ratio of one damper at a setpoint and velocity: `C / (MR^2 Cc)`.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct RideRatio {
    /// Corner or heave damper.
    pub damper: DamperKind,
    /// Compression or rebound.
    pub direction: Direction,
    /// Clicker setpoint.
    pub setpoint: u32,
    /// Damper velocity, mm/s.
    pub velocity_mm_s: f64,
    /// Damping ratio.
    pub ratio: f64,
}

/// Total ride damping ratio with a heave damper, `zeta + zeta3 / 2`, at a pair of
/// setpoints and a velocity.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct TotalRideRatio {
    /// Compression or rebound.
    pub direction: Direction,
    /// Corner damper setpoint.
    pub corner_setpoint: u32,
    /// Heave damper setpoint.
    pub heave_setpoint: u32,
    /// Damper velocity, mm/s.
    pub velocity_mm_s: f64,
    /// Damping ratio.
    pub ratio: f64,
}

/// Roll damping ratio of the corner dampers at a compression and rebound setpoint and a
/// velocity.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct RollRatio {
    /// Corner damper compression setpoint.
    pub compression_setpoint: u32,
    /// Corner damper rebound setpoint.
    pub rebound_setpoint: u32,
    /// Damper velocity, mm/s.
    pub velocity_mm_s: f64,
    /// Damping ratio.
    pub ratio: f64,
}

impl AxleCalc<'_> {
    /// Damping coefficient `F(v)/v` of a setpoint, N*s/m; NaN when it is not tabulated.
    pub(super) fn coefficient(
        model: &DamperModel,
        direction: Direction,
        setpoint: u32,
        v: f64,
    ) -> f64 {
        // Setpoints come from the model's own list or were checked at load time.
        model
            .coefficient(direction, setpoint, v)
            .unwrap_or(f64::NAN)
    }

    /// Corner ride ratio `zeta = C / (MR^2 Cc)`.
    pub(super) fn corner_ratio(&self, direction: Direction, setpoint: u32, v: f64) -> f64 {
        Self::coefficient(self.corner_model(), direction, setpoint, v)
            / (self.corner_mr * self.corner_mr * self.critical)
    }

    /// Heave damper ratio `zeta3 = C3 / (MR3^2 Cc)`.
    fn heave_ratio(&self, direction: Direction, setpoint: u32, v: f64) -> Option<f64> {
        let heave = self.axle.heave_damper.as_ref()?;
        let mr = heave.motion_ratio.static_ratio();
        Some(Self::coefficient(&heave.damper, direction, setpoint, v) / (mr * mr * self.critical))
    }

    /// The heave damper's part of the total ride ratio, `zeta3 / 2` (one heave damper
    /// serves both corners); `None` without a heave damper.
    pub(super) fn heave_share(&self, direction: Direction, setpoint: u32, v: f64) -> Option<f64> {
        Some(self.heave_ratio(direction, setpoint, v)? / 2.0)
    }

    /// Total ride ratio `zeta + zeta3 / 2`; `None` without a heave damper.
    pub(super) fn total_ratio(
        &self,
        direction: Direction,
        corner: u32,
        heave: u32,
        v: f64,
    ) -> Option<f64> {
        Some(self.corner_ratio(direction, corner, v) + self.heave_share(direction, heave, v)?)
    }

    /// One corner clicker's part of the roll ratio: roll damping is linear in the two
    /// coefficients, so the ratio is the compression part plus the rebound part.
    pub(super) fn roll_part(&self, direction: Direction, setpoint: u32, v: f64) -> f64 {
        let coefficient = Self::coefficient(self.corner_model(), direction, setpoint, v);
        roll_damping(coefficient, 0.0, self.axle.track_m, self.roll_mr) / self.critical_roll
    }

    /// Roll ratio `C_roll / Cc_roll` of the corner dampers.
    pub(super) fn roll_ratio(&self, compression: u32, rebound: u32, v: f64) -> f64 {
        self.roll_part(Direction::Compression, compression, v)
            + self.roll_part(Direction::Rebound, rebound, v)
    }

    /// The ride, total ride and roll tables over every setpoint and tabulated velocity.
    pub(super) fn tables(&self) -> (Vec<RideRatio>, Vec<TotalRideRatio>, Vec<RollRatio>) {
        let corner_model = self.corner_model();
        let mut ride = Vec::new();
        let mut total = Vec::new();
        let mut roll = Vec::new();
        for direction in Direction::BOTH {
            for setpoint in corner_model.setpoints(direction) {
                for &v in &self.velocities {
                    ride.push(RideRatio {
                        damper: DamperKind::Corner,
                        direction,
                        setpoint,
                        velocity_mm_s: v * 1000.0,
                        ratio: self.corner_ratio(direction, setpoint, v),
                    });
                }
            }
        }
        if let Some(heave) = &self.axle.heave_damper {
            for direction in Direction::BOTH {
                for setpoint in heave.damper.setpoints(direction) {
                    for &v in &self.velocities {
                        ride.push(RideRatio {
                            damper: DamperKind::Heave,
                            direction,
                            setpoint,
                            velocity_mm_s: v * 1000.0,
                            ratio: self.heave_ratio(direction, setpoint, v).unwrap_or(f64::NAN),
                        });
                    }
                }
                for corner in corner_model.setpoints(direction) {
                    for heave_setpoint in heave.damper.setpoints(direction) {
                        for &v in &self.velocities {
                            total.push(TotalRideRatio {
                                direction,
                                corner_setpoint: corner,
                                heave_setpoint,
                                velocity_mm_s: v * 1000.0,
                                ratio: self
                                    .total_ratio(direction, corner, heave_setpoint, v)
                                    .unwrap_or(f64::NAN),
                            });
                        }
                    }
                }
            }
        }
        for compression in corner_model.setpoints(Direction::Compression) {
            for rebound in corner_model.setpoints(Direction::Rebound) {
                for &v in &self.velocities {
                    roll.push(RollRatio {
                        compression_setpoint: compression,
                        rebound_setpoint: rebound,
                        velocity_mm_s: v * 1000.0,
                        ratio: self.roll_ratio(compression, rebound, v),
                    });
                }
            }
        }
        (ride, total, roll)
    }
}
