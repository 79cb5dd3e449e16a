//! The car as the model sees it: the per-axle half-car parameters from the vehicle file
//! and the design, and the whole-car quantities the two axles share.

use crate::error::SimError;
use crate::model::{AxleModel, DamperLaw, HeaveDamperModel, TableCurve};
use shocklog_vehicle::design::{self, Design};
use shocklog_vehicle::units::G;
use shocklog_vehicle::{AxleId, Clicks, DamperModel, Vehicle};

/// Smallest unsprung mass per corner simulated, kg.
pub(crate) const MIN_CORNER_UNSPRUNG_KG: f64 = 3.0;

/// The per-axle model of a vehicle (clicks as in the vehicle).
pub(crate) fn axle_model(
    vehicle: &Vehicle,
    id: AxleId,
    design: &Design,
) -> Result<AxleModel, SimError> {
    let axle = vehicle.axle(id);
    let spring_mr = axle.corner.spring_motion_ratio.static_ratio();
    let corner_wheel_rate = axle.corner.spring_rate_n_per_m / (spring_mr * spring_mr);
    let table = |model: &DamperModel, clicks: Clicks, what: &str| {
        TableCurve::new(model, clicks.compression, clicks.rebound)
            .map(DamperLaw::Table)
            .ok_or_else(|| {
                SimError::Vehicle(format!(
                    "{} {what} damper: clicks {}/{} are not in the dyno table `{}`",
                    id.as_str(),
                    clicks.compression,
                    clicks.rebound,
                    model.name
                ))
            })
    };
    let heave_damper = match &axle.heave_damper {
        Some(heave) => Some(HeaveDamperModel {
            motion_ratio: heave.motion_ratio.static_ratio(),
            law: table(&heave.damper, heave.clicks, "heave")?,
        }),
        None => None,
    };
    let heave_spring_rate = axle.heave_spring.as_ref().map_or(0.0, |spring| {
        let mr = spring.motion_ratio.static_ratio();
        spring.spring_rate_n_per_m / (mr * mr)
    });
    // Tyre-free roll stiffness as the design uses it, less the installed corner springs.
    let tyre_free = shocklog_vehicle::units::nm_per_deg_to_nm_per_rad(
        design.axles[id].roll_stiffness.tyre_free_used_nm_per_deg,
    );
    let springs = design::roll_stiffness_nm_per_rad(corner_wheel_rate, axle.track_m);
    let corner_unsprung_mass_kg = (0.5 * axle.unsprung_mass_kg).max(MIN_CORNER_UNSPRUNG_KG);
    Ok(AxleModel {
        sprung_mass_kg: axle.sprung_mass_kg,
        // A vehicle file may give no unsprung mass; a few kg keep the wheel modes
        // within what the fixed step integrates.
        corner_unsprung_mass_kg,
        roll_inertia_kg_m2: axle.roll_inertia_kg_m2,
        track_m: axle.track_m,
        corner_wheel_rate_n_per_m: corner_wheel_rate,
        corner_damper_motion_ratio: axle.corner.damper_motion_ratio.static_ratio(),
        corner_damper: table(&axle.corner.damper, axle.corner.clicks, "corner")?,
        heave_spring_rate_n_per_m: heave_spring_rate,
        heave_damper,
        anti_roll_bar_nm_per_rad: (tyre_free - springs).max(0.0),
        tyre_rate_n_per_m: axle.tyre_rate_n_per_m,
        static_tyre_load_n: (0.5 * axle.sprung_mass_kg + corner_unsprung_mass_kg) * G,
        geometric_transfer_n_per_m_s2: (axle.sprung_mass_kg * axle.roll_centre_height_m
            + 2.0 * corner_unsprung_mass_kg * axle.tyre_loaded_radius_m)
            / axle.track_m,
        roll_arm_m: roll_arm_m(vehicle, id),
    })
}

/// Sprung CG height over this axle's roll centre (h_s as in design's roll split), m.
fn roll_arm_m(vehicle: &Vehicle, id: AxleId) -> f64 {
    let (f, r) = (&vehicle.front, &vehicle.rear);
    let m_s = f.sprung_mass_kg + r.sprung_mass_kg;
    let h_s = (vehicle.total_mass_kg() * vehicle.cg_height_m
        - f.unsprung_mass_kg * f.tyre_loaded_radius_m
        - r.unsprung_mass_kg * r.tyre_loaded_radius_m)
        / m_s;
    h_s - vehicle.axle(id).roll_centre_height_m
}

/// Whole-car quantities the two axles share.
pub(crate) struct Car {
    /// Front to rear axle, m (the file's, or the default).
    pub(crate) wheelbase_m: f64,
    /// Vertical force on each axle's body per m/s^2 of longitudinal acceleration:
    /// `m h_CG / L`, N*s^2/m.
    pub(crate) pitch_n_per_m_s2: f64,
    /// Weight of the front axle when interpolating to the CG (its static load share).
    pub(crate) front_weight: f64,
}

impl Car {
    /// The shared quantities of a vehicle.
    pub(crate) fn new(vehicle: &Vehicle) -> Car {
        let wheelbase_m = vehicle.wheelbase_m;
        let mass = vehicle.total_mass_kg();
        Car {
            wheelbase_m,
            pitch_n_per_m_s2: mass * vehicle.cg_height_m / wheelbase_m,
            front_weight: (vehicle.front.sprung_mass_kg + vehicle.front.unsprung_mass_kg) / mass,
        }
    }
}
