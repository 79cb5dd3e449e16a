//! The vehicle description: masses, geometry, springs, dampers with their dyno data and
//! clicks, design targets. Loaded from TOML (`docs/vehicle.md`), checked once, and held
//! in SI units from then on.

pub mod channels;
pub mod config;
pub mod damper;
pub mod design;
pub mod file;
pub mod units;

use std::sync::Arc;

pub use config::{load_file, parse_str, read_file, VehicleFile};
pub use damper::{Clicks, DamperModel, Direction};
pub use file::VehicleError;

/// The TOML of the default vehicle (the paper's car), built into the binary.
pub const DEFAULT_VEHICLE_TOML: &str = include_str!("../../../vehicles/fs2019.toml");
/// The dyno CSV the default vehicle names.
pub const DEFAULT_DYNO_CSV: &str = include_str!("../../../vehicles/fs2019-dyno.csv");
/// How the default vehicle is named in messages and reports.
pub const DEFAULT_VEHICLE_ORIGIN: &str = "built-in default vehicle (vehicles/fs2019.toml)";

/// The paper's car, as shipped in `vehicles/fs2019.toml`.
pub fn default_vehicle() -> Result<Vehicle, VehicleError> {
    default_file().map(|file| file.vehicle)
}

/// [`default_vehicle`] with its text.
pub fn default_file() -> Result<VehicleFile, VehicleError> {
    let vehicle = parse_str(
        DEFAULT_VEHICLE_TOML,
        DEFAULT_VEHICLE_ORIGIN,
        &|name: &str| {
            if name == "fs2019-dyno.csv" {
                Ok(DEFAULT_DYNO_CSV.to_owned())
            } else {
                Err(std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    "the built-in vehicle only carries `fs2019-dyno.csv`",
                ))
            }
        },
    )?;
    Ok(VehicleFile {
        vehicle,
        text: DEFAULT_VEHICLE_TOML.to_owned(),
        origin: DEFAULT_VEHICLE_ORIGIN.to_owned(),
    })
}

/// A validated vehicle, SI units throughout.
#[derive(Clone, Debug)]
pub struct Vehicle {
    pub name: String,
    pub cg_height_m: f64,
    pub wheelbase_m: Option<f64>,
    pub front: Axle,
    pub rear: Axle,
    pub targets: Targets,
    /// Available spring rates, N/m, increasing.
    pub spring_catalogue_n_per_m: Vec<f64>,
    /// Which logged signal is which pot and IMU channel; `None`: the vehicle file has
    /// no `[channels]` (design-only use).
    pub channels: Option<channels::ChannelMap>,
}

impl Vehicle {
    /// Whole-car mass: both axles' sprung and unsprung masses.
    pub fn total_mass_kg(&self) -> f64 {
        self.front.sprung_mass_kg
            + self.front.unsprung_mass_kg
            + self.rear.sprung_mass_kg
            + self.rear.unsprung_mass_kg
    }

    pub fn axles(&self) -> [(AxleId, &Axle); 2] {
        [(AxleId::Front, &self.front), (AxleId::Rear, &self.rear)]
    }

    pub fn axle(&self, id: AxleId) -> &Axle {
        match id {
            AxleId::Front => &self.front,
            AxleId::Rear => &self.rear,
        }
    }
}

/// An axle of the car.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AxleId {
    /// The front axle.
    Front,
    /// The rear axle.
    Rear,
}

impl AxleId {
    /// Both axles, front first.
    pub const BOTH: [AxleId; 2] = [AxleId::Front, AxleId::Rear];

    /// `front` or `rear`.
    pub fn as_str(self) -> &'static str {
        match self {
            AxleId::Front => "front",
            AxleId::Rear => "rear",
        }
    }
}

impl std::fmt::Display for AxleId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One axle: both corners, the optional heave spring and heave damper.
#[derive(Clone, Debug)]
pub struct Axle {
    /// Sprung mass carried by this axle (both corners), kg.
    pub sprung_mass_kg: f64,
    /// Unsprung mass of this axle (both corners), kg.
    pub unsprung_mass_kg: f64,
    pub track_m: f64,
    /// Vertical rate of one tyre, N/m.
    pub tyre_rate_n_per_m: f64,
    pub tyre_loaded_radius_m: f64,
    pub roll_centre_height_m: f64,
    /// Roll inertia of this axle's share of the sprung mass, kg*m^2.
    pub roll_inertia_kg_m2: f64,
    /// Motion ratio used in roll damping; `None` means the corner damper's (physical).
    pub roll_motion_ratio: Option<f64>,
    pub roll_stiffness: RollStiffnessSpec,
    pub corner: Corner,
    pub heave_spring: Option<HeaveSpring>,
    pub heave_damper: Option<HeaveDamper>,
}

impl Axle {
    /// The roll motion ratio in force and where it came from.
    pub fn roll_motion_ratio(&self) -> (f64, &'static str) {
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
    /// Springs and bar together, N*m/rad.
    TyreFree { nm_per_rad: f64 },
    /// The anti-roll bar alone (the springs are added), N*m/rad.
    AntiRollBar { nm_per_rad: f64 },
    /// Not given: the design calculation's requirement is used.
    FromDesign,
}

/// A corner: coil-over spring and damper (inboard, through a rocker).
#[derive(Clone, Debug)]
pub struct Corner {
    /// Installed spring rate, N/m.
    pub spring_rate_n_per_m: f64,
    pub spring_motion_ratio: MotionRatio,
    pub damper_motion_ratio: MotionRatio,
    pub damper: Arc<DamperModel>,
    pub clicks: Clicks,
}

/// A third (heave) spring, acting in heave and pitch, not in roll.
#[derive(Clone, Debug)]
pub struct HeaveSpring {
    pub spring_rate_n_per_m: f64,
    pub motion_ratio: MotionRatio,
}

/// A third (heave) damper: moves in heave, not in pure roll.
#[derive(Clone, Debug)]
pub struct HeaveDamper {
    pub motion_ratio: MotionRatio,
    pub damper: Arc<DamperModel>,
    pub clicks: Clicks,
}

/// Wheel travel over damper (or spring) travel: a constant or a table against wheel
/// travel (m, bump positive), interpolated linearly and held at the ends.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionRatio {
    travel_m: Vec<f64>,
    ratio: Vec<f64>,
}

impl MotionRatio {
    pub fn constant(ratio: f64) -> MotionRatio {
        MotionRatio {
            travel_m: vec![0.0],
            ratio: vec![ratio],
        }
    }

    /// The caller has checked: same lengths, at least two points, travel strictly
    /// increasing, ratios positive.
    pub fn table(travel_m: Vec<f64>, ratio: Vec<f64>) -> MotionRatio {
        MotionRatio { travel_m, ratio }
    }

    /// The ratio at a wheel travel from static ride height (m); NaN at a NaN travel
    /// (an invalid pot sample) for a table.
    pub fn at(&self, wheel_travel_m: f64) -> f64 {
        let n = self.travel_m.len();
        if n > 1 && wheel_travel_m.is_nan() {
            return f64::NAN;
        }
        if n == 1 || wheel_travel_m <= self.travel_m[0] {
            return self.ratio[0];
        }
        if wheel_travel_m >= self.travel_m[n - 1] {
            return self.ratio[n - 1];
        }
        let i = self.travel_m.partition_point(|&t| t <= wheel_travel_m);
        let (t0, t1) = (self.travel_m[i - 1], self.travel_m[i]);
        let (r0, r1) = (self.ratio[i - 1], self.ratio[i]);
        r0 + (r1 - r0) * (wheel_travel_m - t0) / (t1 - t0)
    }

    /// The ratio at static ride height (zero travel): what the design calculation uses.
    pub fn static_ratio(&self) -> f64 {
        self.at(0.0)
    }

    pub fn is_constant(&self) -> bool {
        self.travel_m.len() == 1
    }
}

/// Per-axle pair of values, as the TOML writes them (`{ front = .., rear = .. }`).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct PerAxle<T> {
    pub front: T,
    pub rear: T,
}

impl<T: Copy> PerAxle<T> {
    /// The value of axle `id`, copied.
    pub fn get(&self, id: AxleId) -> T {
        self[id]
    }
}

impl<T> PerAxle<T> {
    /// A value per axle from `f`, front first.
    pub fn from_fn(mut f: impl FnMut(AxleId) -> T) -> PerAxle<T> {
        PerAxle {
            front: f(AxleId::Front),
            rear: f(AxleId::Rear),
        }
    }

    /// Both axles with their values, front first.
    pub fn iter(&self) -> std::array::IntoIter<(AxleId, &T), 2> {
        [(AxleId::Front, &self.front), (AxleId::Rear, &self.rear)].into_iter()
    }

    /// Each axle's value through `f`.
    pub fn map<U>(&self, mut f: impl FnMut(AxleId, &T) -> U) -> PerAxle<U> {
        PerAxle {
            front: f(AxleId::Front, &self.front),
            rear: f(AxleId::Rear, &self.rear),
        }
    }
}

impl<T> std::ops::Index<AxleId> for PerAxle<T> {
    type Output = T;

    fn index(&self, id: AxleId) -> &T {
        match id {
            AxleId::Front => &self.front,
            AxleId::Rear => &self.rear,
        }
    }
}

impl<T> std::ops::IndexMut<AxleId> for PerAxle<T> {
    fn index_mut(&mut self, id: AxleId) -> &mut T {
        match id {
            AxleId::Front => &mut self.front,
            AxleId::Rear => &mut self.rear,
        }
    }
}

/// A corner of the car.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum CornerId {
    /// Front left.
    Fl,
    /// Front right.
    Fr,
    /// Rear left.
    Rl,
    /// Rear right.
    Rr,
}

impl CornerId {
    /// The four corners in the order logs and reports list them.
    pub const ALL: [CornerId; 4] = [CornerId::Fl, CornerId::Fr, CornerId::Rl, CornerId::Rr];

    /// `FL`, `FR`, `RL`, `RR`.
    pub fn as_str(self) -> &'static str {
        match self {
            CornerId::Fl => "FL",
            CornerId::Fr => "FR",
            CornerId::Rl => "RL",
            CornerId::Rr => "RR",
        }
    }

    /// The axle the corner is on.
    pub fn axle(self) -> AxleId {
        match self {
            CornerId::Fl | CornerId::Fr => AxleId::Front,
            CornerId::Rl | CornerId::Rr => AxleId::Rear,
        }
    }

    /// The left and right corners of an axle.
    pub fn of_axle(axle: AxleId) -> [CornerId; 2] {
        match axle {
            AxleId::Front => [CornerId::Fl, CornerId::Fr],
            AxleId::Rear => [CornerId::Rl, CornerId::Rr],
        }
    }
}

/// A value per corner; serialised as `{ "FL": .., "FR": .., "RL": .., "RR": .. }`.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct PerCorner<T> {
    /// Front left.
    #[serde(rename = "FL")]
    pub fl: T,
    /// Front right.
    #[serde(rename = "FR")]
    pub fr: T,
    /// Rear left.
    #[serde(rename = "RL")]
    pub rl: T,
    /// Rear right.
    #[serde(rename = "RR")]
    pub rr: T,
}

impl<T> PerCorner<T> {
    /// A value per corner from `f`, in [`CornerId::ALL`] order.
    pub fn from_fn(mut f: impl FnMut(CornerId) -> T) -> PerCorner<T> {
        PerCorner {
            fl: f(CornerId::Fl),
            fr: f(CornerId::Fr),
            rl: f(CornerId::Rl),
            rr: f(CornerId::Rr),
        }
    }

    /// The corners with their values, in [`CornerId::ALL`] order.
    pub fn iter(&self) -> std::array::IntoIter<(CornerId, &T), 4> {
        [
            (CornerId::Fl, &self.fl),
            (CornerId::Fr, &self.fr),
            (CornerId::Rl, &self.rl),
            (CornerId::Rr, &self.rr),
        ]
        .into_iter()
    }
}

impl<T> std::ops::Index<CornerId> for PerCorner<T> {
    type Output = T;

    fn index(&self, id: CornerId) -> &T {
        match id {
            CornerId::Fl => &self.fl,
            CornerId::Fr => &self.fr,
            CornerId::Rl => &self.rl,
            CornerId::Rr => &self.rr,
        }
    }
}

impl<T> std::ops::IndexMut<CornerId> for PerCorner<T> {
    fn index_mut(&mut self, id: CornerId) -> &mut T {
        match id {
            CornerId::Fl => &mut self.fl,
            CornerId::Fr => &mut self.fr,
            CornerId::Rl => &mut self.rl,
            CornerId::Rr => &mut self.rr,
        }
    }
}

/// Design targets.
#[derive(Clone, Debug)]
pub struct Targets {
    /// Ride frequency with every spring that acts in heave, Hz.
    pub ride_frequency_hz: PerAxle<f64>,
    /// Ride frequency of the corner springs alone (cars with a heave spring), Hz.
    pub corner_spring_frequency_hz: Option<PerAxle<f64>>,
    pub roll_gradient_deg_per_g: f64,
    pub damping_ratio_min: f64,
    pub damping_ratio_max: f64,
    /// Damper velocity at which clicks are chosen, m/s.
    pub selection_velocity_m_s: f64,
    /// Front share of lateral load transfer above its sprung-mass share.
    pub front_lateral_transfer_extra: f64,
}

impl Targets {
    /// Where a damping ratio lies against the target band.
    pub fn verdict(&self, ratio: f64) -> Verdict {
        if !ratio.is_finite() {
            Verdict::Unknown
        } else if ratio < self.damping_ratio_min {
            Verdict::Below
        } else if ratio > self.damping_ratio_max {
            Verdict::Above
        } else {
            Verdict::Inside
        }
    }

    /// Distance from the band, zero inside it.
    pub fn distance(&self, ratio: f64) -> f64 {
        if ratio < self.damping_ratio_min {
            self.damping_ratio_min - ratio
        } else if ratio > self.damping_ratio_max {
            ratio - self.damping_ratio_max
        } else {
            0.0
        }
    }

    pub fn band_centre(&self) -> f64 {
        0.5 * (self.damping_ratio_min + self.damping_ratio_max)
    }
}

/// A figure against the target band.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    Below,
    Inside,
    Above,
    /// Not a number: the figure could not be computed (say why where it is shown).
    Unknown,
}

impl Verdict {
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Below => "below",
            Verdict::Inside => "inside",
            Verdict::Above => "above",
            Verdict::Unknown => "unknown",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motion_ratio_tables_interpolate_and_hold_at_the_ends() {
        let mr = MotionRatio::table(vec![-0.02, 0.0, 0.02], vec![1.2, 1.1, 1.0]);
        assert!((mr.at(0.01) - 1.05).abs() < 1e-12);
        assert!((mr.at(-0.01) - 1.15).abs() < 1e-12);
        assert_eq!(mr.at(0.05), 1.0);
        assert_eq!(mr.at(-0.05), 1.2);
        assert_eq!(mr.static_ratio(), 1.1);
        assert_eq!(MotionRatio::constant(1.09).at(0.03), 1.09);
    }

    #[test]
    fn the_default_vehicle_loads() {
        let car = default_vehicle().unwrap();
        assert_eq!(car.name, "FS2019 (paper)");
        assert!((car.total_mass_kg() - 305.0).abs() < 1e-9);
        assert!(car.front.heave_damper.is_some());
        assert_eq!(car.front.corner.clicks.compression, 3);
    }
}
