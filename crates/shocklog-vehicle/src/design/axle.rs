//! One axle's calculation: the ride rate and critical damping it starts from, and the
//! [`AxleDesign`] assembled from the springs, roll, damping and click parts.

use super::clicks::{CurrentSetup, Recommended};
use super::damping::{RideRatio, RollRatio, TotalRideRatio};
use super::formulas::{critical_damping, wheel_rate_for_frequency};
use super::roll::{RollSplit, RollStiffness};
use super::springs::Springs;
use crate::damper::DamperModel;
use crate::units;
use crate::{Axle, AxleId, Targets, Vehicle};
use serde::Serialize;

/// One axle's design: rates, critical damping, the ratio tables, springs, roll stiffness
/// and the recommended clicks.
#[derive(Clone, Debug, Serialize)]
pub struct AxleDesign {
    /// Sprung mass on this axle (both corners), kg.
    pub sprung_mass_kg: f64,
    /// Ride frequency target, Hz.
    pub ride_frequency_target_hz: f64,
    /// Wheel rate per corner for the ride-frequency target (all springs acting in heave).
    pub wheel_rate_n_per_mm: f64,
    /// Critical damping of a corner at the wheel, N*s/m.
    pub critical_damping_ns_per_m: f64,
    /// Critical roll damping of the axle, N*m*s/rad.
    pub critical_roll_damping_nms_per_rad: f64,
    /// Motion ratio used in roll damping.
    pub roll_motion_ratio: f64,
    /// Where the roll motion ratio came from: `vehicle file` or `corner damper motion
    /// ratio`.
    pub roll_motion_ratio_source: &'static str,
    /// Corner damper motion ratio at static ride height.
    pub corner_damper_motion_ratio: f64,
    /// Heave damper motion ratio at static ride height; `None` without a heave damper.
    pub heave_damper_motion_ratio: Option<f64>,
    /// The tabulated piston velocities of the corner damper model.
    pub velocities_mm_s: Vec<f64>,
    /// Damper velocity at which clicks are chosen, mm/s.
    pub selection_velocity_mm_s: f64,
    /// Ride damping ratio of each damper, direction, setpoint and tabulated velocity.
    pub ride_ratio: Vec<RideRatio>,
    /// Total ride ratio of each corner x heave setpoint pair per direction and velocity;
    /// empty without a heave damper.
    pub total_ride_ratio: Vec<TotalRideRatio>,
    /// Roll damping ratio of each compression x rebound corner setpoint pair per velocity.
    pub roll_ratio: Vec<RollRatio>,
    /// Corner and heave springs.
    pub springs: Springs,
    /// Roll-stiffness split and anti-roll bar.
    pub roll_stiffness: RollStiffness,
    /// Recommended clicks, without and with the heave damper.
    pub recommended: Recommended,
    /// The clicks fitted now and what they give.
    pub current: CurrentSetup,
}

/// Everything one axle's tables need, computed once.
pub(super) struct AxleCalc<'a> {
    pub(super) axle: &'a Axle,
    pub(super) id: AxleId,
    pub(super) targets: &'a Targets,
    /// Available spring rates, N/m, increasing.
    pub(super) catalogue: &'a [f64],
    pub(super) split: &'a RollSplit,
    /// Sprung mass of one corner, kg.
    pub(super) corner_mass_kg: f64,
    /// Wheel rate per corner for the ride-frequency target, N/m.
    pub(super) wheel_rate: f64,
    /// Critical damping of a corner, N*s/m.
    pub(super) critical: f64,
    /// Static corner damper motion ratio.
    pub(super) corner_mr: f64,
    /// Static heave damper motion ratio.
    pub(super) heave_mr: Option<f64>,
    /// Roll motion ratio and where it came from.
    pub(super) roll_mr: f64,
    pub(super) roll_mr_source: &'static str,
    /// The corner damper's tabulated velocities, m/s.
    pub(super) velocities: Vec<f64>,
    /// Critical roll damping, N*m*s/rad.
    pub(super) critical_roll: f64,
}

impl<'a> AxleCalc<'a> {
    pub(super) fn new(vehicle: &'a Vehicle, id: AxleId, split: &'a RollSplit) -> AxleCalc<'a> {
        let axle = vehicle.axle(id);
        let corner_mass_kg = axle.sprung_mass_kg / 2.0;
        let wheel_rate =
            wheel_rate_for_frequency(vehicle.targets.ride_frequency_hz.get(id), corner_mass_kg);
        let (roll_mr, roll_mr_source) = axle.roll_motion_ratio();
        let mut calc = AxleCalc {
            axle,
            id,
            targets: &vehicle.targets,
            catalogue: &vehicle.spring_catalogue_n_per_m,
            split,
            corner_mass_kg,
            wheel_rate,
            critical: critical_damping(wheel_rate, corner_mass_kg),
            corner_mr: axle.corner.damper_motion_ratio.static_ratio(),
            heave_mr: axle
                .heave_damper
                .as_ref()
                .map(|h| h.motion_ratio.static_ratio()),
            roll_mr,
            roll_mr_source,
            velocities: axle.corner.damper.velocities_m_s().to_vec(),
            critical_roll: f64::NAN,
        };
        calc.critical_roll = calc.compute_critical_roll();
        calc
    }

    pub(super) fn corner_model(&self) -> &DamperModel {
        &self.axle.corner.damper
    }

    pub(super) fn design(&self) -> AxleDesign {
        let (ride_ratio, total_ride_ratio, roll_ratio) = self.tables();
        AxleDesign {
            sprung_mass_kg: self.axle.sprung_mass_kg,
            ride_frequency_target_hz: self.targets.ride_frequency_hz.get(self.id),
            wheel_rate_n_per_mm: units::n_per_m_to_n_per_mm(self.wheel_rate),
            critical_damping_ns_per_m: self.critical,
            critical_roll_damping_nms_per_rad: self.critical_roll,
            roll_motion_ratio: self.roll_mr,
            roll_motion_ratio_source: self.roll_mr_source,
            corner_damper_motion_ratio: self.corner_mr,
            heave_damper_motion_ratio: self.heave_mr,
            velocities_mm_s: self.velocities.iter().map(|v| v * 1000.0).collect(),
            selection_velocity_mm_s: self.targets.selection_velocity_m_s * 1000.0,
            ride_ratio,
            total_ride_ratio,
            roll_ratio,
            springs: self.springs(),
            roll_stiffness: self.roll_stiffness(),
            recommended: self.recommended(),
            current: self.current(),
        }
    }
}
