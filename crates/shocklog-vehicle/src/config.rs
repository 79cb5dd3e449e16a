//! The vehicle TOML as written (`Raw*`, every key with its unit) and its checking into
//! the SI `Vehicle`. Errors name the file, the line and column, the key path and the
//! value, and say what was expected.

use super::channels::{AnalysisSettings, Calibration, Channel, ChannelMap, PotChannels, Zero};
use super::damper::{DamperModel, Direction};
use super::{
    Axle, Corner, HeaveDamper, HeaveSpring, MotionRatio, PerAxle, RollStiffnessSpec, Targets,
    Vehicle,
};
use crate::units;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// Vehicle and dyno files larger than this are refused: they are hand-written text.
const MAX_FILE_BYTES: u64 = 16 * 1024 * 1024;

#[derive(Debug, thiserror::Error)]
pub enum VehicleError {
    #[error("cannot read `{path}`")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("`{path}` is {size} bytes; vehicle and dyno files are limited to {limit} bytes")]
    TooLarge { path: String, size: u64, limit: u64 },
    #[error("{origin}:{line}:{column}: {message}{}", key_suffix(key))]
    Schema {
        origin: String,
        line: usize,
        column: usize,
        key: String,
        message: String,
    },
    #[error("{origin}: `{key}` = {value}: {expected}")]
    Invalid {
        origin: String,
        key: String,
        value: String,
        expected: String,
    },
    #[error("{origin}: damper `{damper}`, dyno file `{csv}` line {line}: {message}")]
    DynoCsv {
        origin: String,
        damper: String,
        csv: String,
        line: usize,
        message: String,
    },
}

fn key_suffix(key: &str) -> String {
    if key.is_empty() || key == "." {
        String::new()
    } else {
        format!(" (at key `{key}`)")
    }
}

// ---------------------------------------------------------------------------------------
// The TOML as written.

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVehicle {
    name: String,
    cg_height_mm: f64,
    wheelbase_mm: Option<f64>,
    front: RawAxle,
    rear: RawAxle,
    targets: RawTargets,
    spring_catalogue: Option<RawCatalogue>,
    dampers: BTreeMap<String, RawDamper>,
    channels: Option<RawChannels>,
    analysis: Option<RawAnalysis>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawChannel {
    signal: String,
    gain: Option<f64>,
    offset: Option<f64>,
    polynomial: Option<Vec<f64>>,
    /// Static zero in calibrated units (pots: mm at static ride height).
    zero: Option<f64>,
    /// Zero from the mean over `[start, end]` seconds from the start of the log.
    zero_window_s: Option<[f64; 2]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPots {
    fl: RawChannel,
    fr: RawChannel,
    rl: RawChannel,
    rr: RawChannel,
    heave_front: Option<RawChannel>,
    heave_rear: Option<RawChannel>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawChannels {
    pots: RawPots,
    lateral_acceleration: Option<RawChannel>,
    longitudinal_acceleration: Option<RawChannel>,
    yaw_rate: Option<RawChannel>,
    steering_angle: Option<RawChannel>,
    speed: Option<RawChannel>,
    brake_pressure: Option<RawChannel>,
    throttle: Option<RawChannel>,
    lap_beacon: Option<RawChannel>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVelocityFilter {
    kind: String,
    window_ms: Option<f64>,
    order: Option<usize>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConditions {
    smoothing_s: Option<f64>,
    cornering_g: Option<f64>,
    apex_g: Option<f64>,
    transient_g_per_s: Option<f64>,
    braking_g: Option<f64>,
    brake_pressure_bar: Option<f64>,
    standstill_kmh: Option<f64>,
    turn_in_deg_per_s: Option<f64>,
    slalom_min_peaks: Option<usize>,
    slalom_peak_g: Option<f64>,
    slalom_max_half_period_s: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAnalysis {
    rate_hz: Option<f64>,
    velocity_filter: Option<RawVelocityFilter>,
    bin_mm_s: Option<f64>,
    range_mm_s: Option<f64>,
    knee_mm_s: Option<f64>,
    bootstrap_resamples: Option<usize>,
    bootstrap_block_s: Option<f64>,
    confidence: Option<f64>,
    conditions: Option<RawConditions>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxle {
    sprung_mass_kg: f64,
    unsprung_mass_kg: f64,
    track_mm: f64,
    tyre_rate: String,
    tyre_loaded_radius_mm: f64,
    roll_centre_height_mm: f64,
    roll_inertia_kg_m2: f64,
    roll_motion_ratio: Option<f64>,
    tyre_free_roll_stiffness_nm_per_deg: Option<f64>,
    anti_roll_bar_nm_per_deg: Option<f64>,
    corner: RawCorner,
    heave_spring: Option<RawHeaveSpring>,
    heave_damper: Option<RawHeaveDamper>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCorner {
    spring_rate: String,
    spring_motion_ratio: RawMotionRatio,
    damper_motion_ratio: RawMotionRatio,
    damper: String,
    clicks: super::Clicks,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHeaveSpring {
    spring_rate: String,
    motion_ratio: RawMotionRatio,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHeaveDamper {
    motion_ratio: RawMotionRatio,
    damper: String,
    clicks: super::Clicks,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum RawMotionRatio {
    Constant(f64),
    Table(RawMotionRatioTable),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMotionRatioTable {
    wheel_travel_mm: Vec<f64>,
    ratio: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDampingBand {
    min: f64,
    max: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTargets {
    ride_frequency_hz: PerAxle<f64>,
    corner_spring_frequency_hz: Option<PerAxle<f64>>,
    roll_gradient_deg_per_g: f64,
    damping_ratio: RawDampingBand,
    selection_velocity_mm_s: Option<f64>,
    front_lateral_transfer_extra: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCatalogue {
    rates_lb_in: Option<Vec<f64>>,
    rates_n_mm: Option<Vec<f64>>,
}

#[derive(Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
enum DynoQuantity {
    CoefficientNsPerM,
    ForceN,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDamper {
    quantity: DynoQuantity,
    /// A CSV file, relative to the TOML: `direction,setpoint,v25,v50,...`.
    csv: Option<String>,
    /// Inline: the tabulated velocities and one row per setpoint and direction.
    velocities_mm_s: Option<Vec<f64>>,
    compression: Option<BTreeMap<String, Vec<f64>>>,
    rebound: Option<BTreeMap<String, Vec<f64>>>,
}

// ---------------------------------------------------------------------------------------
// Loading.

/// Reads and checks a vehicle file; a dyno CSV it names is read relative to it.
pub fn load_file(path: &Path) -> Result<Vehicle, VehicleError> {
    let text = read_bounded(path)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let origin = path.display().to_string();
    parse_str(&text, &origin, &|name: &str| {
        let csv_path = dir.join(name);
        read_bounded(&csv_path).map_err(|error| match error {
            VehicleError::Read { source, .. } => source,
            other => std::io::Error::other(other.to_string()),
        })
    })
}

fn read_bounded(path: &Path) -> Result<String, VehicleError> {
    let shown = path.display().to_string();
    let metadata = std::fs::metadata(path).map_err(|source| VehicleError::Read {
        path: shown.clone(),
        source,
    })?;
    if metadata.len() > MAX_FILE_BYTES {
        return Err(VehicleError::TooLarge {
            path: shown,
            size: metadata.len(),
            limit: MAX_FILE_BYTES,
        });
    }
    std::fs::read_to_string(path).map_err(|source| VehicleError::Read {
        path: shown,
        source,
    })
}

/// Parses and checks vehicle TOML. `origin` names it in errors; `read_csv` fetches a
/// dyno CSV that the TOML names.
pub fn parse_str(
    text: &str,
    origin: &str,
    read_csv: &dyn Fn(&str) -> std::io::Result<String>,
) -> Result<Vehicle, VehicleError> {
    let raw = deserialize(text, origin)?;
    Checker { origin }.vehicle(raw, read_csv)
}

fn deserialize(text: &str, origin: &str) -> Result<RawVehicle, VehicleError> {
    let schema_error = |error: &toml::de::Error, key: String| {
        let (line, column) = error
            .span()
            .map(|span| line_column(text, span.start))
            .unwrap_or((1, 1));
        VehicleError::Schema {
            origin: origin.to_owned(),
            line,
            column,
            key,
            message: error.message().trim().to_owned(),
        }
    };
    let deserializer =
        toml::Deserializer::parse(text).map_err(|error| schema_error(&error, String::new()))?;
    serde_path_to_error::deserialize(deserializer).map_err(|error| {
        let key = error.path().to_string();
        schema_error(error.inner(), key)
    })
}

/// 1-based line and column of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text.as_bytes()[..offset];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let column = String::from_utf8_lossy(&before[line_start..])
        .chars()
        .count()
        + 1;
    (line, column)
}

// ---------------------------------------------------------------------------------------
// Checking.

struct Checker<'a> {
    origin: &'a str,
}

impl Checker<'_> {
    fn invalid(&self, key: &str, value: impl std::fmt::Display, expected: &str) -> VehicleError {
        VehicleError::Invalid {
            origin: self.origin.to_owned(),
            key: key.to_owned(),
            value: value.to_string(),
            expected: expected.to_owned(),
        }
    }

    fn positive(&self, key: &str, value: f64) -> Result<f64, VehicleError> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(self.invalid(key, value, "expected a positive, finite number"))
        }
    }

    fn non_negative(&self, key: &str, value: f64) -> Result<f64, VehicleError> {
        if value.is_finite() && value >= 0.0 {
            Ok(value)
        } else {
            Err(self.invalid(key, value, "expected a finite number >= 0"))
        }
    }

    fn finite(&self, key: &str, value: f64) -> Result<f64, VehicleError> {
        if value.is_finite() {
            Ok(value)
        } else {
            Err(self.invalid(key, value, "expected a finite number"))
        }
    }

    fn rate(&self, key: &str, text: &str) -> Result<f64, VehicleError> {
        let value = units::parse_rate_n_per_m(text)
            .map_err(|message| self.invalid(key, format!("{text:?}"), &message))?;
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(self.invalid(key, format!("{text:?}"), "expected a positive rate"))
        }
    }

    fn motion_ratio(&self, key: &str, raw: RawMotionRatio) -> Result<MotionRatio, VehicleError> {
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
                Ok(MotionRatio::table(
                    table
                        .wheel_travel_mm
                        .iter()
                        .map(|&t| units::mm(t))
                        .collect(),
                    table.ratio,
                ))
            }
        }
    }

    fn increasing(&self, key: &str, values: &[f64]) -> Result<(), VehicleError> {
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

    fn damper_ref(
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

    fn clicks(
        &self,
        key: &str,
        clicks: super::Clicks,
        damper: &DamperModel,
    ) -> Result<super::Clicks, VehicleError> {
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

    fn vehicle(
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
        let analysis = self.analysis(raw.analysis)?;
        Ok(Vehicle {
            channels,
            analysis,
            name: raw.name,
            cg_height_m: units::mm(self.positive("cg_height_mm", raw.cg_height_mm)?),
            wheelbase_m: raw.wheelbase_mm.map(units::mm),
            front,
            rear,
            targets,
            spring_catalogue_n_per_m,
        })
    }

    fn axle(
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
                Some(HeaveDamper {
                    motion_ratio: self
                        .motion_ratio(&key("heave_damper.motion_ratio"), heave.motion_ratio)?,
                    clicks: self.clicks(&key("heave_damper.clicks"), heave.clicks, &damper)?,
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

    fn channel(&self, key: &str, raw: RawChannel) -> Result<Channel, VehicleError> {
        if raw.signal.trim().is_empty() {
            return Err(self.invalid(&format!("{key}.signal"), "\"\"", "expected a signal name"));
        }
        let calibration = match (raw.polynomial, raw.gain, raw.offset) {
            (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
                return Err(self.invalid(
                    &format!("{key}.polynomial"),
                    "(given with gain/offset)",
                    "give either `gain`/`offset` or `polynomial`, not both",
                ))
            }
            (Some(coefficients), None, None) => {
                if coefficients.is_empty() {
                    return Err(self.invalid(
                        &format!("{key}.polynomial"),
                        "[]",
                        "expected coefficients c0, c1, ...",
                    ));
                }
                for (i, &c) in coefficients.iter().enumerate() {
                    self.finite(&format!("{key}.polynomial[{i}]"), c)?;
                }
                Calibration::Polynomial(coefficients)
            }
            (None, gain, offset) => {
                let gain = self.finite(&format!("{key}.gain"), gain.unwrap_or(1.0))?;
                if gain == 0.0 {
                    return Err(self.invalid(
                        &format!("{key}.gain"),
                        0,
                        "expected a non-zero gain",
                    ));
                }
                Calibration::Linear {
                    gain,
                    offset: self.finite(&format!("{key}.offset"), offset.unwrap_or(0.0))?,
                }
            }
        };
        let zero = match (raw.zero, raw.zero_window_s) {
            (Some(_), Some(_)) => {
                return Err(self.invalid(
                    &format!("{key}.zero_window_s"),
                    "(given with zero)",
                    "give either a static `zero` or a `zero_window_s`, not both",
                ))
            }
            (Some(value), None) => Zero::Static(self.finite(&format!("{key}.zero"), value)?),
            (None, Some([start, end])) => {
                if !(start.is_finite() && end.is_finite() && start >= 0.0 && end > start) {
                    return Err(self.invalid(
                        &format!("{key}.zero_window_s"),
                        format!("[{start}, {end}]"),
                        "expected [start, end] seconds from the start of the log, 0 <= start < end",
                    ));
                }
                Zero::Window {
                    start_s: start,
                    end_s: end,
                }
            }
            (None, None) => Zero::None,
        };
        Ok(Channel {
            signal: raw.signal,
            calibration,
            zero,
        })
    }

    fn channels(&self, raw: RawChannels) -> Result<ChannelMap, VehicleError> {
        let optional =
            |key: &str, raw: Option<RawChannel>| -> Result<Option<Channel>, VehicleError> {
                raw.map(|r| self.channel(&format!("channels.{key}"), r))
                    .transpose()
            };
        // Pots without an explicit zero are zeroed on the first second of the log.
        let pot = |key: &str, raw: RawChannel| -> Result<Channel, VehicleError> {
            let mut channel = self.channel(&format!("channels.pots.{key}"), raw)?;
            if channel.zero == Zero::None {
                channel.zero = Zero::Window {
                    start_s: 0.0,
                    end_s: 1.0,
                };
            }
            Ok(channel)
        };
        let p = raw.pots;
        Ok(ChannelMap {
            pots: PotChannels {
                fl: pot("fl", p.fl)?,
                fr: pot("fr", p.fr)?,
                rl: pot("rl", p.rl)?,
                rr: pot("rr", p.rr)?,
                heave_front: p.heave_front.map(|r| pot("heave_front", r)).transpose()?,
                heave_rear: p.heave_rear.map(|r| pot("heave_rear", r)).transpose()?,
            },
            lateral_acceleration: optional("lateral_acceleration", raw.lateral_acceleration)?,
            longitudinal_acceleration: optional(
                "longitudinal_acceleration",
                raw.longitudinal_acceleration,
            )?,
            yaw_rate: optional("yaw_rate", raw.yaw_rate)?,
            steering_angle: optional("steering_angle", raw.steering_angle)?,
            speed: optional("speed", raw.speed)?,
            brake_pressure: optional("brake_pressure", raw.brake_pressure)?,
            throttle: optional("throttle", raw.throttle)?,
            lap_beacon: optional("lap_beacon", raw.lap_beacon)?,
        })
    }

    fn analysis(&self, raw: Option<RawAnalysis>) -> Result<AnalysisSettings, VehicleError> {
        let mut settings = AnalysisSettings::default();
        let Some(raw) = raw else {
            return Ok(settings);
        };
        if let Some(rate) = raw.rate_hz {
            let rate = self.positive("analysis.rate_hz", rate)?;
            if rate > 100_000.0 {
                return Err(self.invalid("analysis.rate_hz", rate, "expected at most 100000 Hz"));
            }
            settings.rate_hz = Some(rate);
        }
        if let Some(filter) = raw.velocity_filter {
            if filter.kind != "savitzky_golay" {
                return Err(self.invalid(
                    "analysis.velocity_filter.kind",
                    format!("{:?}", filter.kind),
                    "expected \"savitzky_golay\"",
                ));
            }
            if let Some(window) = filter.window_ms {
                settings.velocity_filter.window_ms =
                    self.positive("analysis.velocity_filter.window_ms", window)?;
                if settings.velocity_filter.window_ms > 1000.0 {
                    return Err(self.invalid(
                        "analysis.velocity_filter.window_ms",
                        window,
                        "expected at most 1000 ms",
                    ));
                }
            }
            if let Some(order) = filter.order {
                if !(1..=5).contains(&order) {
                    return Err(self.invalid(
                        "analysis.velocity_filter.order",
                        order,
                        "expected 1 to 5",
                    ));
                }
                settings.velocity_filter.order = order;
            }
        }
        let positive =
            |key: &str, value: Option<f64>, target: &mut f64| -> Result<(), VehicleError> {
                if let Some(value) = value {
                    *target = self.positive(key, value)?;
                }
                Ok(())
            };
        positive("analysis.bin_mm_s", raw.bin_mm_s, &mut settings.bin_mm_s)?;
        positive(
            "analysis.range_mm_s",
            raw.range_mm_s,
            &mut settings.range_mm_s,
        )?;
        if settings.range_mm_s / settings.bin_mm_s > 10_000.0 {
            return Err(self.invalid(
                "analysis.bin_mm_s",
                settings.bin_mm_s,
                "more than 20000 bins; use wider bins",
            ));
        }
        if let Some(knee) = raw.knee_mm_s {
            settings.knee_mm_s = Some(self.positive("analysis.knee_mm_s", knee)?);
        }
        if let Some(n) = raw.bootstrap_resamples {
            if !(10..=2000).contains(&n) {
                return Err(self.invalid("analysis.bootstrap_resamples", n, "expected 10 to 2000"));
            }
            settings.bootstrap_resamples = n;
        }
        positive(
            "analysis.bootstrap_block_s",
            raw.bootstrap_block_s,
            &mut settings.bootstrap_block_s,
        )?;
        if settings.bootstrap_block_s < 0.1 {
            return Err(self.invalid(
                "analysis.bootstrap_block_s",
                settings.bootstrap_block_s,
                "expected at least 0.1 s (a block must span the damper's correlation time)",
            ));
        }
        if let Some(confidence) = raw.confidence {
            if !(confidence > 0.0 && confidence < 1.0) {
                return Err(self.invalid(
                    "analysis.confidence",
                    confidence,
                    "expected a fraction between 0 and 1, e.g. 0.9",
                ));
            }
            settings.confidence = confidence;
        }
        if let Some(c) = raw.conditions {
            let t = &mut settings.conditions;
            positive(
                "analysis.conditions.smoothing_s",
                c.smoothing_s,
                &mut t.smoothing_s,
            )?;
            positive(
                "analysis.conditions.cornering_g",
                c.cornering_g,
                &mut t.cornering_g,
            )?;
            positive("analysis.conditions.apex_g", c.apex_g, &mut t.apex_g)?;
            positive(
                "analysis.conditions.transient_g_per_s",
                c.transient_g_per_s,
                &mut t.transient_g_per_s,
            )?;
            positive(
                "analysis.conditions.braking_g",
                c.braking_g,
                &mut t.braking_g,
            )?;
            positive(
                "analysis.conditions.brake_pressure_bar",
                c.brake_pressure_bar,
                &mut t.brake_pressure_bar,
            )?;
            positive(
                "analysis.conditions.standstill_kmh",
                c.standstill_kmh,
                &mut t.standstill_kmh,
            )?;
            positive(
                "analysis.conditions.turn_in_deg_per_s",
                c.turn_in_deg_per_s,
                &mut t.turn_in_deg_per_s,
            )?;
            positive(
                "analysis.conditions.slalom_peak_g",
                c.slalom_peak_g,
                &mut t.slalom_peak_g,
            )?;
            positive(
                "analysis.conditions.slalom_max_half_period_s",
                c.slalom_max_half_period_s,
                &mut t.slalom_max_half_period_s,
            )?;
            if let Some(n) = c.slalom_min_peaks {
                if !(2..=100).contains(&n) {
                    return Err(self.invalid(
                        "analysis.conditions.slalom_min_peaks",
                        n,
                        "expected 2 to 100",
                    ));
                }
                t.slalom_min_peaks = n;
            }
        }
        Ok(settings)
    }

    fn targets(&self, raw: RawTargets) -> Result<Targets, VehicleError> {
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

    fn catalogue(&self, raw: Option<RawCatalogue>) -> Result<Vec<f64>, VehicleError> {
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

    fn damper(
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
                let text = read_csv(&csv).map_err(|source| VehicleError::Read {
                    path: format!("{csv} (named by `{key}.csv` in {})", self.origin),
                    source,
                })?;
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
        Ok(DamperModel::from_forces(
            name.to_owned(),
            velocities_m_s,
            forces,
        ))
    }
}

type DynoRows = (Vec<f64>, Vec<(Direction, u32, Vec<f64>)>);

/// Parses the dyno CSV layout `direction,setpoint,v25,v50,...` (velocity in mm/s in the
/// header); `#` lines and blank lines are skipped. Errors carry the 1-based line.
fn parse_dyno_csv(text: &str) -> Result<DynoRows, (usize, String)> {
    let mut velocities: Option<Vec<f64>> = None;
    let mut rows = Vec::new();
    for (index, line) in text.lines().enumerate() {
        let number = index + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let Some(velocities) = &velocities else {
            if fields.len() < 4
                || !fields[0].eq_ignore_ascii_case("direction")
                || !fields[1].eq_ignore_ascii_case("setpoint")
            {
                return Err((
                    number,
                    format!("expected the header `direction,setpoint,v25,v50,...`, found `{line}`"),
                ));
            }
            let parsed: Result<Vec<f64>, _> = fields[2..]
                .iter()
                .map(|f| {
                    f.strip_prefix(['v', 'V'])
                        .and_then(|v| v.parse::<f64>().ok())
                        .ok_or_else(|| {
                            (
                                number,
                                format!("header column `{f}`: expected `v<mm/s>`, e.g. `v25`"),
                            )
                        })
                })
                .collect();
            velocities = Some(parsed?);
            continue;
        };
        if fields.len() != velocities.len() + 2 {
            return Err((
                number,
                format!(
                    "expected {} fields, found {}",
                    velocities.len() + 2,
                    fields.len()
                ),
            ));
        }
        let direction = match fields[0].to_ascii_lowercase().as_str() {
            "compression" | "bump" => Direction::Compression,
            "rebound" => Direction::Rebound,
            other => {
                return Err((
                    number,
                    format!("direction `{other}`: expected `compression` or `rebound`"),
                ))
            }
        };
        let setpoint: u32 = fields[1].parse().map_err(|_| {
            (
                number,
                format!("setpoint `{}`: expected a whole number", fields[1]),
            )
        })?;
        let values: Result<Vec<f64>, _> = fields[2..]
            .iter()
            .map(|f| {
                f.parse::<f64>()
                    .map_err(|_| (number, format!("`{f}` is not a number")))
            })
            .collect();
        rows.push((direction, setpoint, values?));
    }
    let velocities =
        velocities.ok_or((1, "no header line `direction,setpoint,v25,...`".to_owned()))?;
    Ok((velocities, rows))
}

#[cfg(test)]
mod tests {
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
    fn line_columns_count_characters() {
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
        assert_eq!(line_column("ab", 0), (1, 1));
        assert_eq!(line_column("ab", 99), (1, 3));
    }
}
