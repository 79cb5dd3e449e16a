//! The paper's design procedure for a car with roll-independent (heave) damping:
//! ride rates and critical damping, springs from a catalogue, the roll-stiffness split and
//! anti-roll bar, damping-ratio tables for every setpoint, and the click choice for both
//! layouts (formulas: `shared/domain/damping.md`).
//!
//! The result serialises to the stable `design --json` shape:
//! `{"vehicle": str, "axles": {"front": AXLE, "rear": AXLE}}`.
//!
//! Files by what they compute: `formulas` (ride frequency, wheel rate, critical damping,
//! roll stiffness and damping), `axle` (one axle's calculation and [`AxleDesign`]),
//! `springs`, `roll` (stiffness split, bar, critical roll damping), `damping` (ratio
//! tables) and `clicks` (the recommended setpoints, one joint search per layout).

mod axle;
mod clicks;
mod damping;
mod formulas;
mod roll;
mod springs;
#[cfg(test)]
mod tests;

pub use axle::AxleDesign;
pub use clicks::{CurrentSetup, Layout, Recommended};
pub use damping::{DamperKind, RideRatio, RollRatio, TotalRideRatio};
pub use formulas::roll_stiffness_nm_per_rad;
pub use roll::RollStiffness;
pub use springs::{SpringChoice, Springs};

use crate::{AxleId, PerAxle, Vehicle};
use axle::AxleCalc;
use roll::RollSplit;
use serde::Serialize;

/// The design of the whole car.
#[derive(Clone, Debug, Serialize)]
pub struct Design {
    /// The vehicle's name.
    pub vehicle: String,
    /// Each axle's design.
    pub axles: PerAxle<AxleDesign>,
}

/// Runs the whole procedure for `vehicle`.
pub fn design(vehicle: &Vehicle) -> Design {
    let split = RollSplit::new(vehicle);
    let front = AxleCalc::new(vehicle, AxleId::Front, &split).design();
    let rear = AxleCalc::new(vehicle, AxleId::Rear, &split).design();
    Design {
        vehicle: vehicle.name.clone(),
        axles: PerAxle { front, rear },
    }
}
