//! The roll side: the whole-car roll-stiffness requirement for the roll-gradient target,
//! its front/rear split, the anti-roll bar, and critical roll damping.

use super::axle::AxleCalc;
use super::formulas::roll_stiffness_nm_per_rad;
use crate::units::{self, G};
use crate::{AxleId, RollStiffnessSpec, Vehicle};
use serde::Serialize;
use std::f64::consts::PI;

/// An axle's roll stiffness: requirement, split, tyres, springs and anti-roll bar, all
/// N*m/deg.
#[derive(Clone, Debug, Serialize)]
pub struct RollStiffness {
    /// Whole-car roll stiffness (tyres included) for the roll-gradient target.
    pub car_total_required_nm_per_deg: f64,
    /// Roll gradient target, deg/g.
    pub roll_gradient_target_deg_per_g: f64,
    /// This axle's share of the lateral load transfer.
    pub lateral_transfer_share: f64,
    /// This axle's share of the required roll stiffness (tyres included).
    pub axle_required_nm_per_deg: f64,
    /// The axle's tyres in roll.
    pub tyres_nm_per_deg: f64,
    /// Springs and bar together needed in series with the tyres.
    pub tyre_free_required_nm_per_deg: f64,
    /// Corner springs (at the design wheel rate) in roll.
    pub springs_nm_per_deg: f64,
    /// Bar needed on top of the springs; negative: the springs alone are too stiff.
    pub anti_roll_bar_required_nm_per_deg: f64,
    /// Tyre-free stiffness the roll-damping figures use.
    pub tyre_free_used_nm_per_deg: f64,
    /// Where that stiffness came from: `vehicle file`, `installed springs and anti-roll
    /// bar` or `design requirement`.
    pub tyre_free_used_source: &'static str,
}

/// The whole-car roll-stiffness requirement and its front/rear split.
pub(super) struct RollSplit {
    total_nm_per_deg: f64,
    front_nm_per_deg: f64,
    front_share: f64,
}

impl RollSplit {
    pub(super) fn new(vehicle: &Vehicle) -> RollSplit {
        let (f, r) = (&vehicle.front, &vehicle.rear);
        let m = vehicle.total_mass_kg();
        let m_s = f.sprung_mass_kg + r.sprung_mass_kg;
        let rg = vehicle.targets.roll_gradient_deg_per_g;
        // Sprung CG height and roll arm over the roll axis.
        let h_s = (m * vehicle.cg_height_m
            - f.unsprung_mass_kg * f.tyre_loaded_radius_m
            - r.unsprung_mass_kg * r.tyre_loaded_radius_m)
            / m_s;
        let roll_axis_at_cg = f.roll_centre_height_m
            + (r.roll_centre_height_m - f.roll_centre_height_m) * (1.0 - f.sprung_mass_kg / m_s);
        let h_rm = h_s - roll_axis_at_cg;
        let total_nm_per_deg = m_s * G * h_rm / rg;
        // Lateral load transfer per g (kg), front share = sprung share + extra.
        let track_average = 0.5 * (f.track_m + r.track_m);
        let transfer_per_g = m * vehicle.cg_height_m / track_average;
        let front_share = f.sprung_mass_kg / m_s + vehicle.targets.front_lateral_transfer_extra;
        let front_nm_per_deg = G / rg
            * (front_share * transfer_per_g * f.track_m
                - f.sprung_mass_kg * f.roll_centre_height_m
                - f.unsprung_mass_kg * f.tyre_loaded_radius_m);
        RollSplit {
            total_nm_per_deg,
            front_nm_per_deg,
            front_share,
        }
    }

    /// This axle's required roll stiffness (N*m/deg) and lateral-transfer share.
    fn axle(&self, id: AxleId) -> (f64, f64) {
        match id {
            AxleId::Front => (self.front_nm_per_deg, self.front_share),
            AxleId::Rear => (
                self.total_nm_per_deg - self.front_nm_per_deg,
                1.0 - self.front_share,
            ),
        }
    }
}

impl AxleCalc<'_> {
    /// The axle's roll-stiffness split and bar.
    pub(super) fn roll_stiffness(&self) -> RollStiffness {
        let (axle_required, share) = self.split.axle(self.id);
        let to_deg = |nm_per_rad: f64| nm_per_rad * PI / 180.0;
        let tyres = to_deg(roll_stiffness_nm_per_rad(
            self.axle.tyre_rate_n_per_m,
            self.axle.track_m,
        ));
        let tyre_free_required = 1.0 / (1.0 / axle_required - 1.0 / tyres);
        let springs = to_deg(roll_stiffness_nm_per_rad(
            self.corner_spring_wheel_rate(),
            self.axle.track_m,
        ));
        let (used, source) = match self.axle.roll_stiffness {
            RollStiffnessSpec::TyreFree { nm_per_rad } => (to_deg(nm_per_rad), "vehicle file"),
            RollStiffnessSpec::AntiRollBar { nm_per_rad } => {
                let installed_springs = to_deg(roll_stiffness_nm_per_rad(
                    self.installed_corner_wheel_rate(),
                    self.axle.track_m,
                ));
                (
                    installed_springs + to_deg(nm_per_rad),
                    "installed springs and anti-roll bar",
                )
            }
            RollStiffnessSpec::FromDesign => (tyre_free_required, "design requirement"),
        };
        RollStiffness {
            car_total_required_nm_per_deg: self.split.total_nm_per_deg,
            roll_gradient_target_deg_per_g: self.targets.roll_gradient_deg_per_g,
            lateral_transfer_share: share,
            axle_required_nm_per_deg: axle_required,
            tyres_nm_per_deg: tyres,
            tyre_free_required_nm_per_deg: tyre_free_required,
            springs_nm_per_deg: springs,
            anti_roll_bar_required_nm_per_deg: tyre_free_required - springs,
            tyre_free_used_nm_per_deg: used,
            tyre_free_used_source: source,
        }
    }

    /// Critical roll damping `sqrt(4 I_xx K_roll)` with the tyre-free stiffness in use.
    pub(super) fn compute_critical_roll(&self) -> f64 {
        let used_nm_per_rad =
            units::nm_per_deg_to_nm_per_rad(self.roll_stiffness().tyre_free_used_nm_per_deg);
        (4.0 * self.axle.roll_inertia_kg_m2 * used_nm_per_rad).sqrt()
    }
}

impl RollStiffness {
    /// The suspension's share of this axle's roll (tyres included) in steady cornering:
    /// springs and bar (the tyre-free stiffness in use) in series with the tyres carry
    /// the same moment, so the roll splits inversely to the stiffnesses,
    /// `K_t / (K_t + K_tyre_free)`. The rest is tyre deflection, which the pots miss.
    pub fn suspension_share_of_roll(&self) -> f64 {
        self.tyres_nm_per_deg / (self.tyres_nm_per_deg + self.tyre_free_used_nm_per_deg)
    }
}
