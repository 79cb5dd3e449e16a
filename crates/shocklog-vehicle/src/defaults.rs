//! The built-in default vehicle (the paper's car): its TOML and dyno CSV carried in the
//! binary, and loading it.

use crate::config::{parse_str, VehicleFile};
use crate::file::VehicleError;
use crate::vehicle::Vehicle;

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_vehicle_loads() {
        let car = default_vehicle().unwrap();
        assert_eq!(car.name, "FS2019 (paper)");
        assert!((car.total_mass_kg() - 305.0).abs() < 1e-9);
        assert!(car.front.heave_damper.is_some());
        assert_eq!(car.front.corner.clicks.compression, 3);
    }
}
