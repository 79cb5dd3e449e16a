//! The vehicle file: its TOML as written (`raw`), the checks that turn it into the SI
//! [`Vehicle`] (`check`, `channels`) and the dyno CSV it may name (`dyno`). Errors name
//! the file, the line and column, the key path and the value, and say what was expected.
//!
//! Callers use the re-exports at the crate root:
//! `shocklog_vehicle::{load_file, parse_str, read_file, VehicleFile}`.

mod channels;
mod check;
mod dyno;
mod raw;

use crate::file::{deserialize, read_bounded, Checker, VehicleError, DYNO_FILES, TOML_FILES};
use crate::limits::{MAX_DYNO_CSV_BYTES, MAX_TOML_BYTES};
use crate::Vehicle;
use raw::RawVehicle;
use std::path::Path;

/// A vehicle file as read: the checked car and the text it came from (other rooms read
/// their own tables of it, such as `[analysis]`).
#[derive(Clone, Debug)]
pub struct VehicleFile {
    /// The checked car.
    pub vehicle: Vehicle,
    /// The file's TOML.
    pub text: String,
    /// The file as named in messages.
    pub origin: String,
}

/// Reads and checks a vehicle file; a dyno CSV it names is read relative to it.
pub fn load_file(path: &Path) -> Result<Vehicle, VehicleError> {
    read_file(path).map(|file| file.vehicle)
}

/// [`load_file`] keeping the text, read once.
pub fn read_file(path: &Path) -> Result<VehicleFile, VehicleError> {
    let text = read_bounded(path, MAX_TOML_BYTES, TOML_FILES)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let origin = shocklog_output::terminal::shown_path(path);
    let vehicle = parse_str(&text, &origin, &|name: &str| {
        let csv_path = dir.join(name);
        read_bounded(&csv_path, MAX_DYNO_CSV_BYTES, DYNO_FILES).map_err(|error| match error {
            VehicleError::Read { source, .. } => source,
            other => std::io::Error::other(other.to_string()),
        })
    })?;
    Ok(VehicleFile {
        vehicle,
        text,
        origin,
    })
}

/// Parses and checks vehicle TOML: the sans-I/O core of [`read_file`]. `origin` names it
/// in errors; `read_csv` fetches a dyno CSV that the TOML names (from a directory, MCAP
/// attachments or memory). The TOML and each CSV are refused over their size limits
/// ([`crate::limits`]).
pub fn parse_str(
    text: &str,
    origin: &str,
    read_csv: &dyn Fn(&str) -> std::io::Result<String>,
) -> Result<Vehicle, VehicleError> {
    let raw: RawVehicle = deserialize(text, origin)?;
    Checker { origin }.vehicle(raw, read_csv)
}

#[cfg(test)]
mod tests {
    use super::dyno::parse_dyno_csv;
    use super::*;

    fn no_csv(_: &str) -> std::io::Result<String> {
        Err(std::io::Error::new(std::io::ErrorKind::NotFound, "none"))
    }

    fn with_default_csv(name: &str) -> std::io::Result<String> {
        if name == "fs2019-dyno.csv" {
            Ok(super::super::DEFAULT_DYNO_CSV.to_owned())
        } else {
            no_csv(name)
        }
    }

    fn parse(text: &str) -> Result<Vehicle, VehicleError> {
        parse_str(text, "car.toml", &with_default_csv)
    }

    fn default_text() -> &'static str {
        super::super::DEFAULT_VEHICLE_TOML
    }

    #[test]
    fn unknown_keys_name_line_column_and_path() {
        let text = default_text().replace("track_mm = 1250", "track_mm = 1250\ntrack_width = 3");
        let message = parse(&text).unwrap_err().to_string();
        let line = text
            .lines()
            .position(|l| l.starts_with("track_width"))
            .unwrap()
            + 1;
        assert!(
            message.starts_with(&format!("car.toml:{line}:1: unknown field `track_width`")),
            "{message}"
        );
        assert!(message.contains("front"), "{message}");
    }

    #[test]
    fn wrong_types_name_the_key() {
        let text = default_text().replace("sprung_mass_kg = 144.8", "sprung_mass_kg = \"heavy\"");
        let message = parse(&text).unwrap_err().to_string();
        assert!(message.contains("rear.sprung_mass_kg"), "{message}");
        assert!(message.contains("car.toml:"), "{message}");
    }

    #[test]
    fn missing_keys_are_named() {
        let text = default_text().replace("roll_inertia_kg_m2 = 9.94       # derived\n", "");
        let message = parse(&text).unwrap_err().to_string();
        assert!(
            message.contains("missing field `roll_inertia_kg_m2`"),
            "{message}"
        );
        assert!(message.contains("rear"), "{message}");
    }

    #[test]
    fn syntax_errors_give_the_line() {
        let message = parse("name = \"x\"\ncg_height_mm = = 3\n")
            .unwrap_err()
            .to_string();
        assert!(message.starts_with("car.toml:2:"), "{message}");
    }

    #[test]
    fn non_positive_masses_and_motion_ratios_are_refused() {
        let text = default_text().replace("sprung_mass_kg = 116.2", "sprung_mass_kg = -1");
        let message = parse(&text).unwrap_err().to_string();
        assert!(message.contains("`front.sprung_mass_kg` = -1"), "{message}");

        let text = default_text().replace("damper_motion_ratio = 1.09", "damper_motion_ratio = 0");
        let message = parse(&text).unwrap_err().to_string();
        assert!(
            message.contains("`rear.corner.damper_motion_ratio` = 0"),
            "{message}"
        );
    }

    #[test]
    fn a_click_missing_from_the_table_is_refused() {
        let text = default_text().replace(
            "clicks = { compression = 3, rebound = 4 }\n\n[front.heave_spring]",
            "clicks = { compression = 3, rebound = 9 }\n\n[front.heave_spring]",
        );
        let message = parse(&text).unwrap_err().to_string();
        assert!(
            message.contains("`front.corner.clicks.rebound` = 9"),
            "{message}"
        );
        assert!(message.contains("1, 2, 3, 4, 5, 6, 7"), "{message}");
    }

    #[test]
    fn a_damper_knee_is_optional_in_m_s_and_bounded() {
        let vehicle = parse(default_text()).unwrap();
        assert_eq!(vehicle.front.corner.knee_m_s, None);
        let text = default_text()
            .replace(
                "clicks = { compression = 3, rebound = 4 }\n\n[front.heave_spring]",
                "clicks = { compression = 3, rebound = 4 }\nknee_mm_s = 40\n\n[front.heave_spring]",
            )
            .replace(
                "clicks = { compression = 5, rebound = 6 }\n\n[rear]",
                "clicks = { compression = 5, rebound = 6 }\nknee_mm_s = 25\n\n[rear]",
            );
        let vehicle = parse(&text).unwrap();
        assert_eq!(vehicle.front.corner.knee_m_s, Some(0.04));
        assert_eq!(
            vehicle.front.heave_damper.as_ref().unwrap().knee_m_s,
            Some(0.025)
        );
        assert_eq!(vehicle.rear.corner.knee_m_s, None);
        for bad in ["0", "-5", "1500", "nan"] {
            let message = parse(&text.replace("knee_mm_s = 40", &format!("knee_mm_s = {bad}")))
                .unwrap_err()
                .to_string();
            assert!(message.contains("`front.corner.knee_mm_s`"), "{message}");
            assert!(message.contains("at most 1000 mm/s"), "{message}");
        }
    }

    #[test]
    fn bad_spring_units_are_refused() {
        let text = default_text().replace("spring_rate = \"450 lb/in\"", "spring_rate = \"450\"");
        let message = parse(&text).unwrap_err().to_string();
        assert!(
            message.contains("front.heave_spring.spring_rate"),
            "{message}"
        );
        assert!(message.contains("no unit"), "{message}");
    }

    #[test]
    fn dyno_velocities_must_increase_and_have_two_points() {
        let inline = |velocities: &str| {
            default_text().replace(
                "csv = \"fs2019-dyno.csv\"",
                &format!(
                    "velocities_mm_s = {velocities}\ncompression = {{ 3 = [1, 2], 5 = [1, 2] }}\nrebound = {{ 4 = [1, 2], 6 = [1, 2] }}"
                ),
            )
        };
        assert!(parse(&inline("[25, 50]")).is_ok());
        let message = parse(&inline("[50, 25]")).unwrap_err().to_string();
        assert!(message.contains("strictly increasing"), "{message}");
        let message = parse(&inline("[25]")).unwrap_err().to_string();
        assert!(message.contains("at least two"), "{message}");
    }

    #[test]
    fn dyno_csv_errors_carry_the_line() {
        let error = parse_dyno_csv("direction,setpoint,v25,v50\ncompression,1,680\n").unwrap_err();
        assert_eq!(error.0, 2);
        assert!(
            error.1.contains("expected 4 fields, found 3"),
            "{}",
            error.1
        );
        let error =
            parse_dyno_csv("direction,setpoint,v25,v50\ncompression,1,680,x\n").unwrap_err();
        assert_eq!(error.0, 2);
        assert!(error.1.contains("`x` is not a number"));
        let error = parse_dyno_csv("# c\nsideways,1,2,3\n").unwrap_err();
        assert_eq!(error.0, 2);
        let error = parse_dyno_csv("direction,setpoint,v25,v50\nsideways,1,2,3\n").unwrap_err();
        assert!(error.1.contains("sideways"));
    }

    #[test]
    fn the_corner_spring_frequency_must_stay_below_the_ride_frequency() {
        let text = default_text().replace(
            "corner_spring_frequency_hz = { front = 3.5,",
            "corner_spring_frequency_hz = { front = 5.5,",
        );
        let message = parse(&text).unwrap_err().to_string();
        assert!(
            message.contains("targets.corner_spring_frequency_hz.front"),
            "{message}"
        );
    }

    #[test]
    fn a_missing_dyno_file_names_it() {
        let message = parse_str(default_text(), "car.toml", &no_csv)
            .unwrap_err()
            .to_string();
        assert!(message.contains("fs2019-dyno.csv"), "{message}");
        assert!(message.contains("dampers.fs2019.csv"), "{message}");
    }

    #[test]
    fn dyno_csv_limits_are_refused_at_the_line_that_crosses_them() {
        let header = |n: usize| {
            let columns: Vec<String> = (1..=n).map(|v| format!("v{v}")).collect();
            format!("direction,setpoint,{}\n", columns.join(","))
        };
        let error = parse_dyno_csv(&header(1_001)).unwrap_err();
        assert_eq!(error.0, 1);
        assert!(error.1.contains("1001 velocity points"), "{}", error.1);
        assert!(parse_dyno_csv(&header(1_000)).is_ok());

        let mut text = header(2);
        for setpoint in 1..=257 {
            text += &format!("rebound,{setpoint},1,2\n");
        }
        let error = parse_dyno_csv(&text).unwrap_err();
        assert_eq!(error.0, 258);
        assert!(
            error.1.contains("at most 256 rebound setpoints"),
            "{}",
            error.1
        );

        // 100 rows of 1,000 velocities: past the design grid at row 66 (line 67).
        let mut text = header(1_000);
        let row = vec!["1"; 1_000].join(",");
        for setpoint in 1..=100 {
            text += &format!("compression,{setpoint},{row}\n");
        }
        let error = parse_dyno_csv(&text).unwrap_err();
        assert_eq!(error.0, 67);
        assert!(error.1.contains("at most 65536 cells"), "{}", error.1);

        // A long bad field is quoted shortened.
        let error = parse_dyno_csv(&format!(
            "{}compression,1,{}\n",
            header(1),
            "x".repeat(5000)
        ))
        .unwrap_err();
        assert!(error.1.len() < 100, "{}", error.1);
    }

    #[test]
    fn text_over_the_toml_limit_is_refused_before_parsing() {
        let text = format!("{}\n# {}\n", default_text(), "x".repeat(600 * 1024));
        let message = parse(&text).unwrap_err().to_string();
        assert!(message.starts_with("`car.toml` is "), "{message}");
        assert!(message.contains("limited to 524288 bytes"), "{message}");
    }

    #[test]
    fn a_heave_damper_past_the_total_ride_grid_is_refused_naming_it() {
        // Corner: 60 x 60 setpoints x 18 velocities = 64800 cells, within the grid;
        // heave: 100 x 100 x 2 = 20000, within. Together, per direction: 60 corner x
        // 100 heave setpoints x the corner's 18 velocities = 108000: refused.
        let table = |setpoints: u32, velocities: u32| {
            let v: Vec<String> = (1..=velocities).map(|v| (v * 10).to_string()).collect();
            let row = format!("[{}]", vec!["100"; velocities as usize].join(", "));
            let rows: Vec<String> = (1..=setpoints).map(|s| format!("{s} = {row}")).collect();
            format!(
                "quantity = \"coefficient_ns_per_m\"\nvelocities_mm_s = [{}]\n\
                 compression = {{ {rows} }}\nrebound = {{ {rows} }}\n",
                v.join(", "),
                rows = rows.join(", ")
            )
        };
        let text = default_text()
            .replace(
                "[dampers.fs2019]",
                &format!("[dampers.big]\n{}\n[dampers.fs2019]", table(100, 2)),
            )
            .replace(
                "csv = \"fs2019-dyno.csv\"\nquantity = \"coefficient_ns_per_m\"",
                &table(60, 18),
            )
            .replace(
                "damper = \"fs2019\"\nclicks = { compression = 5",
                "damper = \"big\"\nclicks = { compression = 5",
            );
        let message = parse(&text).unwrap_err().to_string();
        assert!(message.contains("`front.heave_damper.damper`"), "{message}");
        assert!(
            message.contains("60 corner x 100 heave compression setpoints x 18 velocities"),
            "{message}"
        );
        assert!(message.contains("at most 65536"), "{message}");
    }
}
