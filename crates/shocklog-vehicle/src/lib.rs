//! The vehicle description: masses, geometry, springs, dampers with their dyno data and
//! clicks, design targets. Loaded from TOML (`docs/vehicle.md`), checked once, and held
//! in SI units from then on.
//!
//! The crate root is the table of contents: the car's parts ([`Vehicle`], [`Axle`],
//! [`Corner`]), axles and corners by name ([`AxleId`], [`PerAxle`], [`CornerId`],
//! [`PerCorner`]), [`MotionRatio`], the design [`Targets`], and the built-in default
//! vehicle; the damper model, the design calculation, the channel map, file reading, the
//! limits of what a file may hold and units have their own modules.

#![warn(missing_docs)]

pub mod channels;
pub mod click_search;
mod clicks_override;
mod config;
pub mod damper;
pub mod design;
pub mod file;
pub mod limits;
pub mod units;

mod axles;
mod defaults;
mod motion_ratio;
mod targets;
mod vehicle;

pub use axles::{AxleId, CornerId, PerAxle, PerCorner};
pub use clicks_override::{AxleClicksOverride, ClicksError, ClicksOverride, HeaveOverride};
pub use config::{load_file, parse_str, read_file, VehicleFile};
pub use damper::{Clicks, DamperModel, DamperModelError, Direction};
pub use defaults::{
    default_file, default_vehicle, DEFAULT_DYNO_CSV, DEFAULT_VEHICLE_ORIGIN, DEFAULT_VEHICLE_TOML,
};
pub use file::VehicleError;
pub use motion_ratio::{MotionRatio, MotionRatioError};
pub use targets::{Targets, Verdict};
pub use vehicle::{
    Axle, Corner, HeaveDamper, HeaveSpring, RollStiffnessSpec, Vehicle, DEFAULT_WHEELBASE_M,
};
