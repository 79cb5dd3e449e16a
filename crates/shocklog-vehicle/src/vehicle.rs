//! The car's parts as checked from the vehicle file: masses, geometry, springs and
//! dampers per axle, SI units throughout.

use crate::axles::AxleId;
use crate::channels::ChannelMap;
use crate::damper::{Clicks, DamperModel};
use crate::motion_ratio::MotionRatio;
use crate::targets::Targets;
use std::sync::Arc;

/// The wheelbase taken when a vehicle file gives none, m: the paper car's 1575 mm
/// (it only scales pitch, and the simulator's road delay between the axles).
pub const DEFAULT_WHEELBASE_M: f64 = 1.575;

/// A validated vehicle, SI units throughout.
#[derive(Clone, Debug)]
pub struct Vehicle {
    /// The car's name, as reports show it.
    pub name: String,
    /// Height of the whole car's centre of gravity above the ground, m.
    pub cg_height_m: f64,
    /// Wheelbase, m ([`DEFAULT_WHEELBASE_M`] when the vehicle file does not give it).
    pub wheelbase_m: f64,
    /// The front axle.
    pub front: Axle,
    /// The rear axle.
    pub rear: Axle,
    /// Design targets: ride frequencies, roll gradient, damping-ratio band.
    pub targets: Targets,
    /// Available spring rates, N/m, increasing.
    pub spring_catalogue_n_per_m: Vec<f64>,
    /// Which logged signal is which pot and IMU channel; `None`: the vehicle file has
    /// no `[channels]` (design-only use).
    pub channels: Option<ChannelMap>,
}

impl Vehicle {
    /// Whole-car mass: both axles' sprung and unsprung masses, kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.front.sprung_mass_kg
            + self.front.unsprung_mass_kg
            + self.rear.sprung_mass_kg
            + self.rear.unsprung_mass_kg
    }

    /// The axle `id`.
    pub fn axle(&self, id: AxleId) -> &Axle {
        match id {
            AxleId::Front => &self.front,
            AxleId::Rear => &self.rear,
        }
    }

    /// The axle `id`, to change (clicks, a heave damper removed).
    pub fn axle_mut(&mut self, id: AxleId) -> &mut Axle {
        match id {
            AxleId::Front => &mut self.front,
            AxleId::Rear => &mut self.rear,
        }
    }
}

/// One axle: both corners, the optional heave spring and heave damper.
#[derive(Clone, Debug)]
pub struct Axle {
    /// Sprung mass carried by this axle (both corners), kg.
    pub sprung_mass_kg: f64,
    /// Unsprung mass of this axle (both corners), kg.
    pub unsprung_mass_kg: f64,
    /// Track width, m.
    pub track_m: f64,
    /// Vertical rate of one tyre, N/m.
    pub tyre_rate_n_per_m: f64,
    /// Loaded tyre radius (the unsprung mass's CG height), m.
    pub tyre_loaded_radius_m: f64,
    /// Roll-centre height above the ground, m.
    pub roll_centre_height_m: f64,
    /// Roll inertia of this axle's share of the sprung mass, kg*m^2.
    pub roll_inertia_kg_m2: f64,
    /// Motion ratio used in roll damping; `None` means the corner damper's (physical).
    pub roll_motion_ratio: Option<f64>,
    /// How the vehicle file gives the tyre-free roll stiffness.
    pub roll_stiffness: RollStiffnessSpec,
    /// The corner spring and damper (left and right alike).
    pub corner: Corner,
    /// The heave (third) spring; `None` without one.
    pub heave_spring: Option<HeaveSpring>,
    /// The heave (third) damper; `None` without one.
    pub heave_damper: Option<HeaveDamper>,
}

impl Axle {
    /// The roll motion ratio in force and where it came from.
    pub(crate) fn roll_motion_ratio(&self) -> (f64, &'static str) {
        match self.roll_motion_ratio {
            Some(ratio) => (ratio, "vehicle file"),
            None => (
                self.corner.damper_motion_ratio.static_ratio(),
                "corner damper motion ratio",
            ),
        }
    }
}

/// How the vehicle gives this axle's tyre-free roll stiffness.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RollStiffnessSpec {
    /// Springs and bar together.
    TyreFree {
        /// Tyre-free roll stiffness, N*m/rad.
        nm_per_rad: f64,
    },
    /// The anti-roll bar alone (the installed corner springs are added).
    AntiRollBar {
        /// Anti-roll bar roll stiffness, N*m/rad.
        nm_per_rad: f64,
    },
    /// Not given: the design calculation's requirement is used.
    FromDesign,
}

/// A corner: coil-over spring and damper (inboard, through a rocker).
#[derive(Clone, Debug)]
pub struct Corner {
    /// Installed spring rate, N/m.
    pub spring_rate_n_per_m: f64,
    /// Wheel travel over spring travel.
    pub spring_motion_ratio: MotionRatio,
    /// Wheel travel over damper travel.
    pub damper_motion_ratio: MotionRatio,
    /// The damper's dyno model.
    pub damper: Arc<DamperModel>,
    /// The clicks fitted now.
    pub clicks: Clicks,
    /// The damper's low/high-speed knee (`knee_mm_s`), m/s; `None`: the analysis
    /// default.
    pub knee_m_s: Option<f64>,
}

/// A third (heave) spring, acting in heave and pitch, not in roll.
#[derive(Clone, Debug)]
pub struct HeaveSpring {
    /// Installed spring rate, N/m.
    pub spring_rate_n_per_m: f64,
    /// Wheel travel in heave over heave-spring travel.
    pub motion_ratio: MotionRatio,
}

/// A third (heave) damper: moves in heave, not in pure roll.
#[derive(Clone, Debug)]
pub struct HeaveDamper {
    /// Wheel travel in heave over heave-damper travel.
    pub motion_ratio: MotionRatio,
    /// The heave damper's dyno model.
    pub damper: Arc<DamperModel>,
    /// The clicks fitted now.
    pub clicks: Clicks,
    /// The damper's low/high-speed knee (`knee_mm_s`), m/s; `None`: the analysis
    /// default.
    pub knee_m_s: Option<f64>,
}
