//! Checking the written vehicle into the SI [`Vehicle`]: every value in range, every
//! reference resolved, errors naming the key and saying what was expected.

use super::dyno::parse_dyno_csv;
use super::raw::*;
use crate::damper::{DamperModel, Direction};
use crate::file::{check_size, Checker, VehicleError, DYNO_FILES};
use crate::limits::{
    grid_cells, MAX_DESIGN_GRID_CELLS, MAX_DYNO_CSV_BYTES, MAX_SETPOINTS_PER_DIRECTION,
    MAX_VELOCITY_POINTS,
};
use crate::units;
use crate::{
    Axle, Corner, HeaveDamper, HeaveSpring, MotionRatio, PerAxle, RollStiffnessSpec, Targets,
    Vehicle,
};
use std::collections::BTreeMap;
use std::sync::Arc;

impl Checker<'_> {
    pub(crate) fn rate(&self, key: &str, text: &str) -> Result<f64, VehicleError> {
        let value = units::parse_rate_n_per_m(text)
            .map_err(|message| self.invalid(key, format!("{text:?}"), &message))?;
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(self.invalid(key, format!("{text:?}"), "expected a positive rate"))
        }
    }

    pub(crate) fn motion_ratio(
        &self,
        key: &str,
        raw: RawMotionRatio,
    ) -> Result<MotionRatio, VehicleError> {
        match raw {
            RawMotionRatio::Constant(ratio) => {
                Ok(MotionRatio::constant(self.positive(key, ratio)?))
            }
            RawMotionRatio::Table(table) => {
                if table.wheel_travel_mm.len() != table.ratio.len() {
                    return Err(self.invalid(
                        key,
                        format!(
                            "{} travels, {} ratios",
                            table.wheel_travel_mm.len(),
                            table.ratio.len()
                        ),
                        "expected one ratio per wheel travel",
                    ));
                }
                if table.ratio.len() < 2 {
                    return Err(self.invalid(
                        &format!("{key}.ratio"),
                        format!("{:?}", table.ratio),
                        "a table needs at least two points; write a constant otherwise",
                    ));
                }
                self.increasing(&format!("{key}.wheel_travel_mm"), &table.wheel_travel_mm)?;
                for (i, &ratio) in table.ratio.iter().enumerate() {
                    self.positive(&format!("{key}.ratio[{i}]"), ratio)?;
                }
                // The checks above are the table's own, with the key in the message.
                MotionRatio::table(
                    table
                        .wheel_travel_mm
                        .iter()
                        .map(|&t| units::mm(t))
                        .collect(),
                    table.ratio,
                )
                .map_err(|error| self.invalid(key, "(table)", &error.to_string()))
            }
        }
    }

    /// An optional damper knee (`knee_mm_s`), m/s.
    fn knee(&self, key: &str, knee_mm_s: Option<f64>) -> Result<Option<f64>, VehicleError> {
        knee_mm_s
            .map(|knee| self.knee_mm_s(key, knee).map(units::mm))
            .transpose()
    }

    pub(crate) fn increasing(&self, key: &str, values: &[f64]) -> Result<(), VehicleError> {
        for (i, &value) in values.iter().enumerate() {
            self.finite(&format!("{key}[{i}]"), value)?;
        }
        if let Some(i) = values.windows(2).position(|w| w[1] <= w[0]) {
            return Err(self.invalid(
                key,
                format!("{values:?}"),
                &format!(
                    "expected strictly increasing values; {} follows {}",
                    values[i + 1],
                    values[i]
                ),
            ));
        }
        Ok(())
    }

    pub(crate) fn damper_ref(
        &self,
        key: &str,
        name: &str,
        dampers: &BTreeMap<String, Arc<DamperModel>>,
    ) -> Result<Arc<DamperModel>, VehicleError> {
        dampers.get(name).cloned().ok_or_else(|| {
            let known: Vec<&str> = dampers.keys().map(String::as_str).collect();
            self.invalid(
                key,
                format!("{name:?}"),
                &format!(
                    "no damper of that name in `[dampers]`; known: {}",
                    known.join(", ")
                ),
            )
        })
    }

    pub(crate) fn clicks(
        &self,
        key: &str,
        clicks: crate::Clicks,
        damper: &DamperModel,
    ) -> Result<crate::Clicks, VehicleError> {
        for direction in Direction::BOTH {
            let setpoint = clicks.get(direction);
            if !damper.has_setpoint(direction, setpoint) {
                let known: Vec<String> =
                    damper.setpoints(direction).map(|s| s.to_string()).collect();
                return Err(self.invalid(
                    &format!("{key}.{direction}"),
                    setpoint,
                    &format!(
                        "damper `{}` has no {direction} setpoint {setpoint}; it has {}",
                        damper.name,
                        known.join(", ")
                    ),
                ));
            }
        }
        Ok(clicks)
    }

    pub(crate) fn vehicle(
        &self,
        raw: RawVehicle,
        read_csv: &dyn Fn(&str) -> std::io::Result<String>,
    ) -> Result<Vehicle, VehicleError> {
        if raw.dampers.is_empty() {
            return Err(self.invalid("dampers", "{}", "expected at least one damper model"));
        }
        let mut dampers = BTreeMap::new();
        for (name, damper) in raw.dampers {
            let model = self.damper(&name, damper, read_csv)?;
            dampers.insert(name, Arc::new(model));
        }
        let targets = self.targets(raw.targets)?;
        let spring_catalogue_n_per_m = self.catalogue(raw.spring_catalogue)?;
        let front = self.axle("front", raw.front, &dampers)?;
        let rear = self.axle("rear", raw.rear, &dampers)?;
        if let Some(corner) = targets.corner_spring_frequency_hz {
            for (key, corner_hz, ride_hz) in [
                ("front", corner.front, targets.ride_frequency_hz.front),
                ("rear", corner.rear, targets.ride_frequency_hz.rear),
            ] {
                if corner_hz >= ride_hz {
                    return Err(self.invalid(
                        &format!("targets.corner_spring_frequency_hz.{key}"),
                        corner_hz,
                        &format!("expected below the ride frequency {ride_hz} Hz: the heave spring takes the rest"),
                    ));
                }
            }
        }
        let has_heave_spring = front.heave_spring.is_some() || rear.heave_spring.is_some();
        if has_heave_spring && targets.corner_spring_frequency_hz.is_none() {
            return Err(self.invalid(
                "targets.corner_spring_frequency_hz",
                "(missing)",
                "a car with a heave spring needs the ride frequency of the corner springs \
                 alone, e.g. `{ front = 3.5, rear = 3.2 }`",
            ));
        }
        if let Some(wheelbase) = raw.wheelbase_mm {
            self.positive("wheelbase_mm", wheelbase)?;
        }
        let channels = match raw.channels {
            Some(channels) => Some(self.channels(channels)?),
            None => None,
        };
        Ok(Vehicle {
            channels,
            name: raw.name,
            cg_height_m: units::mm(self.positive("cg_height_mm", raw.cg_height_mm)?),
            wheelbase_m: raw
                .wheelbase_mm
                .map_or(crate::vehicle::DEFAULT_WHEELBASE_M, units::mm),
            front,
            rear,
            targets,
            spring_catalogue_n_per_m,
        })
    }

    pub(crate) fn axle(
        &self,
        name: &str,
        raw: RawAxle,
        dampers: &BTreeMap<String, Arc<DamperModel>>,
    ) -> Result<Axle, VehicleError> {
        let key = |k: &str| format!("{name}.{k}");
        let roll_stiffness = match (
            raw.tyre_free_roll_stiffness_nm_per_deg,
            raw.anti_roll_bar_nm_per_deg,
        ) {
            (Some(_), Some(_)) => {
                return Err(self.invalid(
                    &key("anti_roll_bar_nm_per_deg"),
                    "(given with tyre_free_roll_stiffness_nm_per_deg)",
                    "give either the tyre-free roll stiffness or the anti-roll bar, not both",
                ))
            }
            (Some(stiffness), None) => RollStiffnessSpec::TyreFree {
                nm_per_rad: units::nm_per_deg_to_nm_per_rad(
                    self.positive(&key("tyre_free_roll_stiffness_nm_per_deg"), stiffness)?,
                ),
            },
            (None, Some(bar)) => RollStiffnessSpec::AntiRollBar {
                nm_per_rad: units::nm_per_deg_to_nm_per_rad(
                    self.non_negative(&key("anti_roll_bar_nm_per_deg"), bar)?,
                ),
            },
            (None, None) => RollStiffnessSpec::FromDesign,
        };
        let corner = {
            let damper = self.damper_ref(&key("corner.damper"), &raw.corner.damper, dampers)?;
            Corner {
                spring_rate_n_per_m: self
                    .rate(&key("corner.spring_rate"), &raw.corner.spring_rate)?,
                spring_motion_ratio: self.motion_ratio(
                    &key("corner.spring_motion_ratio"),
                    raw.corner.spring_motion_ratio,
                )?,
                damper_motion_ratio: self.motion_ratio(
                    &key("corner.damper_motion_ratio"),
                    raw.corner.damper_motion_ratio,
                )?,
                clicks: self.clicks(&key("corner.clicks"), raw.corner.clicks, &damper)?,
                knee_m_s: self.knee(&key("corner.knee_mm_s"), raw.corner.knee_mm_s)?,
                damper,
            }
        };
        let heave_spring = match raw.heave_spring {
            Some(spring) => Some(HeaveSpring {
                spring_rate_n_per_m: self
                    .rate(&key("heave_spring.spring_rate"), &spring.spring_rate)?,
                motion_ratio: self
                    .motion_ratio(&key("heave_spring.motion_ratio"), spring.motion_ratio)?,
            }),
            None => None,
        };
        let heave_damper = match raw.heave_damper {
            Some(heave) => {
                let damper =
                    self.damper_ref(&key("heave_damper.damper"), &heave.damper, dampers)?;
                self.total_ride_grid(&key("heave_damper.damper"), &corner.damper, &damper)?;
                Some(HeaveDamper {
                    motion_ratio: self
                        .motion_ratio(&key("heave_damper.motion_ratio"), heave.motion_ratio)?,
                    clicks: self.clicks(&key("heave_damper.clicks"), heave.clicks, &damper)?,
                    knee_m_s: self.knee(&key("heave_damper.knee_mm_s"), heave.knee_mm_s)?,
                    damper,
                })
            }
            None => None,
        };
        Ok(Axle {
            sprung_mass_kg: self.positive(&key("sprung_mass_kg"), raw.sprung_mass_kg)?,
            unsprung_mass_kg: self.non_negative(&key("unsprung_mass_kg"), raw.unsprung_mass_kg)?,
            track_m: units::mm(self.positive(&key("track_mm"), raw.track_mm)?),
            tyre_rate_n_per_m: self.rate(&key("tyre_rate"), &raw.tyre_rate)?,
            tyre_loaded_radius_m: units::mm(
                self.positive(&key("tyre_loaded_radius_mm"), raw.tyre_loaded_radius_mm)?,
            ),
            roll_centre_height_m: units::mm(
                self.finite(&key("roll_centre_height_mm"), raw.roll_centre_height_mm)?,
            ),
            roll_inertia_kg_m2: self
                .positive(&key("roll_inertia_kg_m2"), raw.roll_inertia_kg_m2)?,
            roll_motion_ratio: match raw.roll_motion_ratio {
                Some(ratio) => Some(self.positive(&key("roll_motion_ratio"), ratio)?),
                None => None,
            },
            roll_stiffness,
            corner,
            heave_spring,
            heave_damper,
        })
    }

    pub(crate) fn targets(&self, raw: RawTargets) -> Result<Targets, VehicleError> {
        let per_axle = |key: &str, values: PerAxle<f64>| -> Result<PerAxle<f64>, VehicleError> {
            Ok(PerAxle {
                front: self.positive(&format!("{key}.front"), values.front)?,
                rear: self.positive(&format!("{key}.rear"), values.rear)?,
            })
        };
        let min = self.positive("targets.damping_ratio.min", raw.damping_ratio.min)?;
        let max = self.positive("targets.damping_ratio.max", raw.damping_ratio.max)?;
        if max < min {
            return Err(self.invalid(
                "targets.damping_ratio",
                format!("{{ min = {min}, max = {max} }}"),
                "expected min <= max",
            ));
        }
        let extra = raw.front_lateral_transfer_extra.unwrap_or(0.05);
        if !(-0.5..=0.5).contains(&extra) {
            return Err(self.invalid(
                "targets.front_lateral_transfer_extra",
                extra,
                "expected a fraction between -0.5 and 0.5 (0.05 is 5 %)",
            ));
        }
        Ok(Targets {
            ride_frequency_hz: per_axle("targets.ride_frequency_hz", raw.ride_frequency_hz)?,
            corner_spring_frequency_hz: match raw.corner_spring_frequency_hz {
                Some(values) => Some(per_axle("targets.corner_spring_frequency_hz", values)?),
                None => None,
            },
            roll_gradient_deg_per_g: self.positive(
                "targets.roll_gradient_deg_per_g",
                raw.roll_gradient_deg_per_g,
            )?,
            damping_ratio_min: min,
            damping_ratio_max: max,
            selection_velocity_m_s: units::mm(self.positive(
                "targets.selection_velocity_mm_s",
                raw.selection_velocity_mm_s.unwrap_or(25.0),
            )?),
            front_lateral_transfer_extra: extra,
        })
    }

    pub(crate) fn catalogue(&self, raw: Option<RawCatalogue>) -> Result<Vec<f64>, VehicleError> {
        let Some(raw) = raw else {
            return Ok(Vec::new());
        };
        let mut rates = Vec::new();
        for (key, values, factor) in [
            (
                "spring_catalogue.rates_lb_in",
                raw.rates_lb_in,
                units::LB_PER_IN_IN_N_PER_M,
            ),
            ("spring_catalogue.rates_n_mm", raw.rates_n_mm, 1000.0),
        ] {
            for (i, value) in values.unwrap_or_default().into_iter().enumerate() {
                rates.push(self.positive(&format!("{key}[{i}]"), value)? * factor);
            }
        }
        rates.sort_by(f64::total_cmp);
        Ok(rates)
    }

    /// A dyno table against [`crate::limits`]: velocities, setpoints per direction and
    /// the design grid, checked before the table is built (a CSV was already checked
    /// line by line; inline tables are checked here).
    fn table_size(
        &self,
        key: &str,
        velocities: usize,
        rows: &[(Direction, u32, Vec<f64>)],
    ) -> Result<(), VehicleError> {
        if velocities > MAX_VELOCITY_POINTS {
            return Err(self.invalid(
                &format!("{key}.velocities_mm_s"),
                format!("{velocities} velocity points"),
                &format!("expected at most {MAX_VELOCITY_POINTS} (resample the curves)"),
            ));
        }
        let count = |direction| rows.iter().filter(|(d, _, _)| *d == direction).count();
        let (compression, rebound) = (count(Direction::Compression), count(Direction::Rebound));
        for (direction, found) in [
            (Direction::Compression, compression),
            (Direction::Rebound, rebound),
        ] {
            if found > MAX_SETPOINTS_PER_DIRECTION {
                return Err(self.invalid(
                    &format!("{key}.{direction}"),
                    format!("{found} setpoints"),
                    &format!(
                        "expected at most {MAX_SETPOINTS_PER_DIRECTION} {direction} setpoints"
                    ),
                ));
            }
        }
        self.design_grid(
            key,
            "roll",
            grid_cells(compression, rebound, velocities),
            || format!("{compression} compression x {rebound} rebound setpoints x {velocities} velocities"),
        )
    }

    /// A design grid (`roll`, `total-ride`) of `cells` against the limit; `described`
    /// says what it is made of.
    fn design_grid(
        &self,
        key: &str,
        grid: &str,
        cells: u64,
        described: impl FnOnce() -> String,
    ) -> Result<(), VehicleError> {
        if cells > MAX_DESIGN_GRID_CELLS {
            return Err(self.invalid(
                key,
                described(),
                &format!(
                    "{cells} cells in the design's {grid} grid; expected at most \
                     {MAX_DESIGN_GRID_CELLS} (fewer setpoints or velocities)"
                ),
            ));
        }
        Ok(())
    }

    /// The design's total-ride grid of a heave damper with the axle's corner damper:
    /// corner x heave setpoints x the corner's velocities, per direction.
    fn total_ride_grid(
        &self,
        key: &str,
        corner: &DamperModel,
        heave: &DamperModel,
    ) -> Result<(), VehicleError> {
        for direction in Direction::BOTH {
            let (c, h) = (
                corner.setpoints(direction).count(),
                heave.setpoints(direction).count(),
            );
            let velocities = corner.velocities_m_s().len();
            self.design_grid(key, "total-ride", grid_cells(c, h, velocities), || {
                format!("{c} corner x {h} heave {direction} setpoints x {velocities} velocities")
            })?;
        }
        Ok(())
    }

    pub(crate) fn damper(
        &self,
        name: &str,
        raw: RawDamper,
        read_csv: &dyn Fn(&str) -> std::io::Result<String>,
    ) -> Result<DamperModel, VehicleError> {
        let key = format!("dampers.{name}");
        let inline =
            raw.velocities_mm_s.is_some() || raw.compression.is_some() || raw.rebound.is_some();
        let (velocities_mm_s, rows) = match (raw.csv, inline) {
            (Some(_), true) => {
                return Err(self.invalid(
                    &key,
                    "csv and inline tables",
                    "give the dyno data either as `csv = \"file\"` or inline, not both",
                ))
            }
            (None, false) => {
                return Err(self.invalid(
                    &key,
                    "(no data)",
                    "expected `csv = \"file.csv\"` or `velocities_mm_s` with `compression` and `rebound` tables",
                ))
            }
            (Some(csv), false) => {
                let named = format!("{csv} (named by `{key}.csv` in {})", self.origin);
                let text = read_csv(&csv).map_err(|source| VehicleError::Read {
                    path: named.clone(),
                    source,
                })?;
                check_size(&text, &named, MAX_DYNO_CSV_BYTES, DYNO_FILES)?;
                parse_dyno_csv(&text).map_err(|(line, message)| VehicleError::DynoCsv {
                    origin: self.origin.to_owned(),
                    damper: name.to_owned(),
                    csv,
                    line,
                    message,
                })?
            }
            (None, true) => {
                let velocities = raw.velocities_mm_s.unwrap_or_default();
                let mut rows = Vec::new();
                for (direction, table) in [
                    (Direction::Compression, raw.compression),
                    (Direction::Rebound, raw.rebound),
                ] {
                    for (setpoint, values) in table.unwrap_or_default() {
                        let setpoint: u32 = setpoint.trim().parse().map_err(|_| {
                            self.invalid(
                                &format!("{key}.{direction}.{setpoint}"),
                                format!("{setpoint:?}"),
                                "expected a setpoint number as the key, e.g. `3 = [..]`",
                            )
                        })?;
                        rows.push((direction, setpoint, values));
                    }
                }
                (velocities, rows)
            }
        };
        let velocities_key = format!("{key}.velocities_mm_s");
        self.table_size(&key, velocities_mm_s.len(), &rows)?;
        if velocities_mm_s.len() < 2 {
            return Err(self.invalid(
                &velocities_key,
                format!("{velocities_mm_s:?}"),
                "expected at least two tabulated velocities",
            ));
        }
        self.increasing(&velocities_key, &velocities_mm_s)?;
        if velocities_mm_s[0] <= 0.0 {
            return Err(self.invalid(
                &velocities_key,
                format!("{velocities_mm_s:?}"),
                "expected positive piston velocities (magnitudes; direction is separate)",
            ));
        }
        let velocities_m_s: Vec<f64> = velocities_mm_s.iter().map(|&v| units::mm(v)).collect();
        let mut forces = BTreeMap::new();
        for (direction, setpoint, values) in rows {
            let row_key = format!("{key}.{direction}.{setpoint}");
            if values.len() != velocities_m_s.len() {
                return Err(self.invalid(
                    &row_key,
                    format!("{values:?}"),
                    &format!(
                        "expected {} values, one per tabulated velocity",
                        velocities_m_s.len()
                    ),
                ));
            }
            let mut row = Vec::with_capacity(values.len());
            for (i, (&value, &velocity)) in values.iter().zip(&velocities_m_s).enumerate() {
                let value = self.positive(&format!("{row_key}[{i}]"), value.abs())?;
                row.push(match raw.quantity {
                    DynoQuantity::CoefficientNsPerM => value * velocity,
                    DynoQuantity::ForceN => value,
                });
            }
            if forces.insert((direction, setpoint), row).is_some() {
                return Err(self.invalid(&row_key, setpoint, "setpoint given twice"));
            }
        }
        for direction in Direction::BOTH {
            if !forces.keys().any(|(d, _)| *d == direction) {
                return Err(self.invalid(
                    &key,
                    format!("no {direction} rows"),
                    "expected setpoints for both compression and rebound",
                ));
            }
        }
        // The checks above are the model's own, with the key in the message.
        DamperModel::from_forces(name.to_owned(), velocities_m_s, forces)
            .map_err(|error| self.invalid(&key, "(dyno table)", &error.to_string()))
    }
}
