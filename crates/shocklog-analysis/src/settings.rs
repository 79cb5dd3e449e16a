//! The analysis settings: the `[analysis]` table of the vehicle file, checked, with every
//! default resolved once (each damper's knee from the vehicle file, else `[analysis]`,
//! else 50 mm/s). Each room owns its
//! part: the velocity filter (`signals::VelocityFilter`), the histogram bins and the
//! bootstrap (`histogram::Bins`, `histogram::Bootstrap`) and the condition thresholds
//! (`conditions::Thresholds`); this module only reads them from the file.

use crate::conditions::Thresholds;
use crate::histogram::{
    AxleKnees, Bins, Bootstrap, DEFAULT_KNEE_MM_S, DEFAULT_RANGE_MM_S, MAX_RANGE_MM_S,
};
use crate::signals::VelocityFilter;
use crate::traces::TraceOptions;
use serde::Deserialize;
use shocklog_vehicle::file::{deserialize, Checker, VehicleError};
use shocklog_vehicle::{AxleId, PerAxle, Vehicle, VehicleFile};
use std::path::Path;

/// Everything the analysis is told by the vehicle file's `[analysis]`, defaults resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Uniform analysis clock, Hz; `None`: the corner pots' median rate.
    pub rate_hz: Option<f64>,
    /// Damper velocity from pot position.
    pub velocity_filter: VelocityFilter,
    /// Histogram bins and the dampers' knees.
    pub bins: Bins,
    /// Interval settings.
    pub bootstrap: Bootstrap,
    /// Condition thresholds.
    pub conditions: Thresholds,
    /// What the trace figures draw beyond the whole session (`analyse --window`); not
    /// read from the vehicle file.
    pub traces: TraceOptions,
    /// How laps are found and which are analysed.
    pub laps: crate::laps::LapSettings,
}

impl Settings {
    /// The defaults for `vehicle`: each damper's knee its own `knee_mm_s`, else
    /// [`DEFAULT_KNEE_MM_S`]; the histograms over [`DEFAULT_RANGE_MM_S`].
    pub fn for_vehicle(vehicle: &Vehicle) -> Settings {
        Settings {
            rate_hz: None,
            velocity_filter: VelocityFilter::default(),
            bins: Bins {
                bin_mm_s: 5.0,
                range_mm_s: DEFAULT_RANGE_MM_S,
                knees: knees(vehicle, DEFAULT_KNEE_MM_S),
            },
            bootstrap: Bootstrap::default(),
            conditions: Thresholds::default(),
            traces: TraceOptions::default(),
            laps: crate::laps::LapSettings::default(),
        }
    }

    /// Reads and checks the `[analysis]` table of vehicle TOML `text` (the rest of the
    /// file is the car's, checked by `shocklog_vehicle::parse_str`); `origin` names the
    /// file in errors.
    pub fn parse_str(
        text: &str,
        origin: &str,
        vehicle: &Vehicle,
    ) -> Result<Settings, VehicleError> {
        let file: RawFile = deserialize(text, origin)?;
        check(&Checker { origin }, file.analysis, vehicle)
    }
}

/// A car and its analysis settings, from one vehicle file read once.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The car, as fitted in the session once clicks are applied.
    pub vehicle: Vehicle,
    /// The analysis settings of the same file, defaults resolved for that car.
    pub settings: Settings,
    /// Where the file came from, as shown in messages and reports.
    pub origin: String,
}

impl Setup {
    /// The car and settings of a vehicle file read as `file`.
    pub fn from_file(file: VehicleFile) -> Result<Setup, VehicleError> {
        let settings = Settings::parse_str(&file.text, &file.origin, &file.vehicle)?;
        Ok(Setup {
            vehicle: file.vehicle,
            settings,
            origin: file.origin,
        })
    }

    /// Reads and checks the vehicle file at `path`.
    pub fn load(path: &Path) -> Result<Setup, VehicleError> {
        Setup::from_file(shocklog_vehicle::read_file(path)?)
    }

    /// The built-in car of the paper.
    pub fn built_in() -> Result<Setup, VehicleError> {
        Setup::from_file(shocklog_vehicle::default_file()?)
    }
}

/// Where a knee comes from, as the vehicle file's key: `front.corner.knee_mm_s`, or
/// `analysis.knee_mm_s` for the default.
#[derive(Clone, Debug)]
struct KneeSource {
    key: String,
    knee_mm_s: f64,
}

/// The knees of `vehicle`'s dampers: each its own `knee_mm_s`, else `default_mm_s`.
fn knees(vehicle: &Vehicle, default_mm_s: f64) -> PerAxle<AxleKnees> {
    PerAxle::from_fn(|id| {
        let axle = vehicle.axle(id);
        let own = |knee_m_s: Option<f64>| knee_m_s.map_or(default_mm_s, |k| k * 1000.0);
        AxleKnees {
            corner_mm_s: own(axle.corner.knee_m_s),
            heave_mm_s: own(axle.heave_damper.as_ref().and_then(|h| h.knee_m_s)),
        }
    })
}

/// Every damper's knee with the key it comes from (heave dampers only where fitted).
fn knee_sources(vehicle: &Vehicle, knees: &PerAxle<AxleKnees>) -> Vec<KneeSource> {
    let source = |id: AxleId, part: &str, own: bool, knee_mm_s: f64| KneeSource {
        key: if own {
            format!("{id}.{part}.knee_mm_s")
        } else {
            "analysis.knee_mm_s".to_owned()
        },
        knee_mm_s,
    };
    let mut out = Vec::new();
    for (id, k) in knees.iter() {
        let axle = vehicle.axle(id);
        out.push(source(
            id,
            "corner",
            axle.corner.knee_m_s.is_some(),
            k.corner_mm_s,
        ));
        if let Some(heave) = &axle.heave_damper {
            out.push(source(
                id,
                "heave_damper",
                heave.knee_m_s.is_some(),
                k.heave_mm_s,
            ));
        }
    }
    out
}

/// The window of a configured filter that names only its order, ms: the automatic one.
const CONFIGURED_WINDOW_MS: f64 = crate::signals::velocity::AUTO_WINDOW_S * 1000.0;
/// The order of a configured filter that names only its window: the automatic one, so
/// `window_ms = 38` alone is the default filter.
const CONFIGURED_ORDER: usize = crate::signals::velocity::AUTO_ORDER;
/// Highest configurable order: the normal equations of an order-8 fit on the scaled
/// window stay well conditioned (the coefficients differentiate an order-8 polynomial
/// to 1e-9 relative, signals/velocity.rs's tests).
const MAX_ORDER: usize = 8;

/// The vehicle file as this module sees it: only `[analysis]` (other keys are the car's).
#[derive(Deserialize)]
struct RawFile {
    analysis: Option<RawAnalysis>,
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
    corner_quiet_g: Option<f64>,
    steering_quiet_deg: Option<f64>,
    yaw_quiet_deg_s: Option<f64>,
    apex_g: Option<f64>,
    apex_share: Option<f64>,
    apex_top_quantile: Option<f64>,
    apex_top_share: Option<f64>,
    lobe_bridge_s: Option<f64>,
    turn_floor_share: Option<f64>,
    braking_g: Option<f64>,
    braking_smoothing_s: Option<f64>,
    brake_pressure_bar: Option<f64>,
    standstill_kmh: Option<f64>,
    standing_damper_mm_s: Option<f64>,
    standing_accel_g: Option<f64>,
    standing_accel_window_s: Option<f64>,
    standing_window_s: Option<f64>,
    standing_min_s: Option<f64>,
    imu_zero_window_s: Option<[f64; 2]>,
    slalom_min_peaks: Option<usize>,
    slalom_peak_g: Option<f64>,
    slalom_max_half_period_s: Option<f64>,
    slalom_period_tolerance: Option<f64>,
    slalom_max_gap_share: Option<f64>,
    flicker_s: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAnalysis {
    rate_hz: Option<f64>,
    velocity_filter: Option<RawVelocityFilter>,
    bin_mm_s: Option<f64>,
    histogram_range_mm_s: Option<f64>,
    knee_mm_s: Option<f64>,
    bootstrap_resamples: Option<usize>,
    bootstrap_block_s: Option<f64>,
    confidence: Option<f64>,
    conditions: Option<RawConditions>,
    laps: Option<RawLaps>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLaps {
    min_lap_s: Option<f64>,
    start_finish: Option<[[f64; 2]; 2]>,
    include_out_in: Option<bool>,
}

/// `[analysis.laps]`: a positive shortest lap, a start/finish line of two real
/// `[latitude, longitude]` points apart.
fn check_laps(
    checker: &Checker<'_>,
    raw: RawLaps,
    laps: &mut crate::laps::LapSettings,
) -> Result<(), VehicleError> {
    if let Some(min_lap_s) = raw.min_lap_s {
        laps.min_lap_s = checker.positive("analysis.laps.min_lap_s", min_lap_s)?;
    }
    if let Some([a, b]) = raw.start_finish {
        let valid = |p: [f64; 2]| p[0].abs() <= 90.0 && p[1].abs() <= 180.0;
        if !(valid(a) && valid(b)) || a == b {
            return Err(checker.invalid(
                "analysis.laps.start_finish",
                format!("{:?}", [a, b]),
                "expected two different points [latitude, longitude] in degrees, latitude within ±90 and longitude within ±180, e.g. [[49.3278, 8.5656], [49.3280, 8.5657]]",
            ));
        }
        laps.start_finish = Some(crate::laps::StartFinishLine { a_deg: a, b_deg: b });
    }
    if let Some(include) = raw.include_out_in {
        laps.include_out_in = include;
    }
    Ok(())
}

/// The range a whole number of bins each side of the one on zero, bounded, and the bins
/// not too many.
fn check_bins(checker: &Checker<'_>, bins: &Bins) -> Result<(), VehicleError> {
    let (bin, range) = (bins.bin_mm_s, bins.range_mm_s);
    let key = "analysis.histogram_range_mm_s";
    if range > MAX_RANGE_MM_S {
        return Err(checker.invalid(
            key,
            range,
            &format!("expected at most {MAX_RANGE_MM_S} mm/s"),
        ));
    }
    let half_bins = range / bin;
    if half_bins > 10_000.0 {
        return Err(checker.invalid(
            "analysis.bin_mm_s",
            bin,
            "more than 20000 bins; use wider bins",
        ));
    }
    if half_bins.round() < 1.0 || (half_bins - half_bins.round()).abs() > 1e-9 * half_bins {
        return Err(checker.invalid(
            key,
            range,
            &format!(
                "expected a whole number of bins of {bin} mm/s (`analysis.bin_mm_s`): the outer bins are centred on -range and +range"
            ),
        ));
    }
    Ok(())
}

/// Every damper's knee inside the histogram range.
fn check_knees_in_range(
    checker: &Checker<'_>,
    vehicle: &Vehicle,
    settings: &Settings,
) -> Result<(), VehicleError> {
    let range = settings.bins.range_mm_s;
    if let Some(knee) = knee_sources(vehicle, &settings.bins.knees)
        .into_iter()
        .find(|k| k.knee_mm_s >= range)
    {
        return Err(checker.invalid(
            "analysis.histogram_range_mm_s",
            range,
            &format!(
                "expected a range beyond every damper's knee; `{}` is {} mm/s",
                knee.key, knee.knee_mm_s
            ),
        ));
    }
    Ok(())
}

fn check(
    checker: &Checker<'_>,
    raw: Option<RawAnalysis>,
    vehicle: &Vehicle,
) -> Result<Settings, VehicleError> {
    let mut settings = Settings::for_vehicle(vehicle);
    let Some(raw) = raw else {
        // The vehicle file's knees still have to lie inside the default range.
        check_knees_in_range(checker, vehicle, &settings)?;
        return Ok(settings);
    };
    if let Some(rate) = raw.rate_hz {
        let rate = checker.positive("analysis.rate_hz", rate)?;
        if rate > 100_000.0 {
            return Err(checker.invalid("analysis.rate_hz", rate, "expected at most 100000 Hz"));
        }
        settings.rate_hz = Some(rate);
    }
    if let Some(filter) = raw.velocity_filter {
        if filter.kind != "savitzky_golay" {
            return Err(checker.invalid(
                "analysis.velocity_filter.kind",
                format!("{:?}", filter.kind),
                "expected \"savitzky_golay\"",
            ));
        }
        // Either key configures the filter (the other the automatic one's: 38 ms,
        // order 6); neither leaves it chosen from the pot rate.
        if filter.window_ms.is_some() || filter.order.is_some() {
            let window_ms = match filter.window_ms {
                Some(window) => {
                    let window = checker.positive("analysis.velocity_filter.window_ms", window)?;
                    if window > 1000.0 {
                        return Err(checker.invalid(
                            "analysis.velocity_filter.window_ms",
                            window,
                            "expected at most 1000 ms",
                        ));
                    }
                    window
                }
                None => CONFIGURED_WINDOW_MS,
            };
            let order = filter.order.unwrap_or(CONFIGURED_ORDER);
            if !(1..=MAX_ORDER).contains(&order) {
                return Err(checker.invalid(
                    "analysis.velocity_filter.order",
                    order,
                    &format!("expected 1 to {MAX_ORDER}"),
                ));
            }
            settings.velocity_filter = VelocityFilter::Configured { window_ms, order };
        }
    }
    let positive = |key: &str, value: Option<f64>, target: &mut f64| -> Result<(), VehicleError> {
        if let Some(value) = value {
            *target = checker.positive(key, value)?;
        }
        Ok(())
    };
    positive(
        "analysis.bin_mm_s",
        raw.bin_mm_s,
        &mut settings.bins.bin_mm_s,
    )?;
    if let Some(range) = raw.histogram_range_mm_s {
        settings.bins.range_mm_s = checker.positive("analysis.histogram_range_mm_s", range)?;
    }
    check_bins(checker, &settings.bins)?;
    if let Some(knee) = raw.knee_mm_s {
        let knee_mm_s = checker.knee_mm_s("analysis.knee_mm_s", knee)?;
        settings.bins.knees = knees(vehicle, knee_mm_s);
    }
    check_knees_in_range(checker, vehicle, &settings)?;
    if let Some(n) = raw.bootstrap_resamples {
        if !(10..=2000).contains(&n) {
            return Err(checker.invalid("analysis.bootstrap_resamples", n, "expected 10 to 2000"));
        }
        settings.bootstrap.resamples = n;
    }
    positive(
        "analysis.bootstrap_block_s",
        raw.bootstrap_block_s,
        &mut settings.bootstrap.block_s,
    )?;
    if settings.bootstrap.block_s < 0.1 {
        return Err(checker.invalid(
            "analysis.bootstrap_block_s",
            settings.bootstrap.block_s,
            "expected at least 0.1 s (a block must span the damper's correlation time)",
        ));
    }
    if let Some(confidence) = raw.confidence {
        if !(confidence > 0.0 && confidence < 1.0) {
            return Err(checker.invalid(
                "analysis.confidence",
                confidence,
                "expected a fraction between 0 and 1, e.g. 0.9",
            ));
        }
        settings.bootstrap.confidence = confidence;
    }
    if let Some(laps) = raw.laps {
        check_laps(checker, laps, &mut settings.laps)?;
    }
    if let Some(c) = raw.conditions {
        let t = &mut settings.conditions;
        for (key, value, target) in [
            ("smoothing_s", c.smoothing_s, &mut t.smoothing_s),
            ("cornering_g", c.cornering_g, &mut t.cornering_g),
            ("corner_quiet_g", c.corner_quiet_g, &mut t.corner_quiet_g),
            (
                "steering_quiet_deg",
                c.steering_quiet_deg,
                &mut t.steering_quiet_deg,
            ),
            ("yaw_quiet_deg_s", c.yaw_quiet_deg_s, &mut t.yaw_quiet_deg_s),
            ("apex_g", c.apex_g, &mut t.apex_g),
            ("braking_g", c.braking_g, &mut t.braking_g),
            (
                "braking_smoothing_s",
                c.braking_smoothing_s,
                &mut t.braking_smoothing_s,
            ),
            ("lobe_bridge_s", c.lobe_bridge_s, &mut t.lobe_bridge_s),
            (
                "brake_pressure_bar",
                c.brake_pressure_bar,
                &mut t.brake_pressure_bar,
            ),
            ("standstill_kmh", c.standstill_kmh, &mut t.standstill_kmh),
            (
                "standing_damper_mm_s",
                c.standing_damper_mm_s,
                &mut t.standing_damper_mm_s,
            ),
            (
                "standing_accel_g",
                c.standing_accel_g,
                &mut t.standing_accel_g,
            ),
            (
                "standing_accel_window_s",
                c.standing_accel_window_s,
                &mut t.standing_accel_window_s,
            ),
            (
                "standing_window_s",
                c.standing_window_s,
                &mut t.standing_window_s,
            ),
            ("standing_min_s", c.standing_min_s, &mut t.standing_min_s),
            ("slalom_peak_g", c.slalom_peak_g, &mut t.slalom_peak_g),
            (
                "slalom_max_half_period_s",
                c.slalom_max_half_period_s,
                &mut t.slalom_max_half_period_s,
            ),
            (
                "slalom_period_tolerance",
                c.slalom_period_tolerance,
                &mut t.slalom_period_tolerance,
            ),
            ("flicker_s", c.flicker_s, &mut t.flicker_s),
            (
                "slalom_max_gap_share",
                c.slalom_max_gap_share,
                &mut t.slalom_max_gap_share,
            ),
        ] {
            positive(&format!("analysis.conditions.{key}"), value, target)?;
        }
        for (key, value, target) in [
            ("apex_share", c.apex_share, &mut t.apex_share),
            (
                "apex_top_quantile",
                c.apex_top_quantile,
                &mut t.apex_top_quantile,
            ),
            ("apex_top_share", c.apex_top_share, &mut t.apex_top_share),
            (
                "turn_floor_share",
                c.turn_floor_share,
                &mut t.turn_floor_share,
            ),
        ] {
            if let Some(share) = value {
                if !(share > 0.0 && share <= 1.0) {
                    return Err(checker.invalid(
                        &format!("analysis.conditions.{key}"),
                        share,
                        "expected a share above 0 and at most 1, e.g. 0.9",
                    ));
                }
                *target = share;
            }
        }
        if let Some([from, to]) = c.imu_zero_window_s {
            if !(from.is_finite() && to.is_finite() && from >= 0.0 && to > from) {
                return Err(checker.invalid(
                    "analysis.conditions.imu_zero_window_s",
                    format!("[{from}, {to}]"),
                    "expected [from, to] in s from the log's start, 0 <= from < to",
                ));
            }
            t.imu_zero_window_s = Some([from, to]);
        }
        if let Some(n) = c.slalom_min_peaks {
            if !(2..=100).contains(&n) {
                return Err(checker.invalid(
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The built-in car's TOML with `edit` applied and `analysis` appended as its
    /// `[analysis]` table: the car and its settings, or the first error's text.
    fn settings_of(edit: &dyn Fn(&str) -> String, analysis: &str) -> Result<Settings, String> {
        let text = format!(
            "{}\n[analysis]\n{analysis}\n",
            edit(shocklog_vehicle::DEFAULT_VEHICLE_TOML)
        );
        let vehicle = shocklog_vehicle::parse_str(&text, "car.toml", &|_| {
            Ok(shocklog_vehicle::DEFAULT_DYNO_CSV.to_owned())
        })
        .map_err(|e| e.to_string())?;
        Settings::parse_str(&text, "car.toml", &vehicle).map_err(|e| e.to_string())
    }

    fn unchanged(text: &str) -> String {
        text.to_owned()
    }

    /// The front corner damper given its own knee of 40 mm/s.
    fn front_corner_knee_40(text: &str) -> String {
        let edited = text.replacen(
            "clicks = { compression = 3, rebound = 4 }\n",
            "clicks = { compression = 3, rebound = 4 }\nknee_mm_s = 40\n",
            1,
        );
        assert_ne!(edited, text);
        edited
    }

    #[test]
    fn the_defaults_are_250_mm_s_and_a_50_mm_s_knee_not_the_dyno_table() {
        // The default car's dyno table ends at 100 mm/s; the knee no longer follows it.
        let s = settings_of(&unchanged, "").unwrap();
        assert_eq!(s.bins.range_mm_s, 250.0);
        assert_eq!(s.bins.bin_mm_s, 5.0);
        let fifty = AxleKnees {
            corner_mm_s: 50.0,
            heave_mm_s: 50.0,
        };
        assert_eq!(
            s.bins.knees,
            PerAxle {
                front: fifty,
                rear: fifty
            }
        );
        let built_in = Settings::for_vehicle(&shocklog_vehicle::default_vehicle().unwrap());
        assert_eq!(built_in.bins, s.bins);
        let s = settings_of(&unchanged, "histogram_range_mm_s = 400").unwrap();
        assert_eq!(s.bins.range_mm_s, 400.0);
    }

    #[test]
    fn a_damper_knee_beyond_the_default_range_is_refused_without_an_analysis_table() {
        // No `[analysis]` table at all: the 300 mm/s knee still has to lie inside the
        // default +-250 mm/s range (review of issue 15: the check was skipped).
        let text = shocklog_vehicle::DEFAULT_VEHICLE_TOML.replacen(
            "clicks = { compression = 3, rebound = 4 }\n",
            "clicks = { compression = 3, rebound = 4 }\nknee_mm_s = 300\n",
            1,
        );
        assert!(!text.contains("[analysis]"));
        let vehicle = shocklog_vehicle::parse_str(&text, "car.toml", &|_| {
            Ok(shocklog_vehicle::DEFAULT_DYNO_CSV.to_owned())
        })
        .unwrap();
        let error = Settings::parse_str(&text, "car.toml", &vehicle)
            .unwrap_err()
            .to_string();
        assert!(error.contains("beyond every damper's knee"), "{error}");
    }

    #[test]
    fn a_damper_knee_from_the_vehicle_file_wins_over_the_analysis_default() {
        let s = settings_of(&front_corner_knee_40, "").unwrap();
        assert!((s.bins.knees.front.corner_mm_s - 40.0).abs() < 1e-9);
        assert_eq!(s.bins.knees.front.heave_mm_s, 50.0);
        assert_eq!(s.bins.knees.rear.corner_mm_s, 50.0);
        // `[analysis] knee_mm_s` is the default of every damper without its own.
        let s = settings_of(&front_corner_knee_40, "knee_mm_s = 30").unwrap();
        assert!((s.bins.knees.front.corner_mm_s - 40.0).abs() < 1e-9);
        assert_eq!(s.bins.knees.front.heave_mm_s, 30.0);
        assert_eq!(s.bins.knees.rear.corner_mm_s, 30.0);
        assert_eq!(s.bins.knees.rear.heave_mm_s, 30.0);
    }

    #[test]
    fn bad_range_and_knee_values_are_errors_naming_the_key() {
        for (analysis, key, expected) in [
            (
                "histogram_range_mm_s = 0",
                "analysis.histogram_range_mm_s",
                "positive",
            ),
            (
                "histogram_range_mm_s = -250",
                "analysis.histogram_range_mm_s",
                "positive",
            ),
            (
                "histogram_range_mm_s = nan",
                "analysis.histogram_range_mm_s",
                "positive",
            ),
            (
                "histogram_range_mm_s = 6000",
                "analysis.histogram_range_mm_s",
                "at most 5000",
            ),
            (
                "histogram_range_mm_s = 242",
                "analysis.histogram_range_mm_s",
                "whole number of bins of 5",
            ),
            (
                "histogram_range_mm_s = 2",
                "analysis.histogram_range_mm_s",
                "whole number of bins",
            ),
            (
                "knee_mm_s = 0",
                "analysis.knee_mm_s",
                "above 0 and at most 1000 mm/s",
            ),
            (
                "knee_mm_s = 1001",
                "analysis.knee_mm_s",
                "at most 1000 mm/s",
            ),
            // The default knee (50) must lie inside the range, for the lines and shares.
            (
                "histogram_range_mm_s = 50",
                "analysis.histogram_range_mm_s",
                "`analysis.knee_mm_s` is 50 mm/s",
            ),
            (
                "knee_mm_s = 300",
                "analysis.histogram_range_mm_s",
                "`analysis.knee_mm_s` is 300 mm/s",
            ),
            // The old key name is refused, not silently ignored.
            ("range_mm_s = 250", "range_mm_s", "unknown field"),
        ] {
            let message = settings_of(&unchanged, analysis).unwrap_err();
            assert!(
                message.contains(key) && message.contains(expected),
                "{analysis}: {message}"
            );
        }
        let message = settings_of(&front_corner_knee_40, "histogram_range_mm_s = 40").unwrap_err();
        assert!(
            message.contains("`front.corner.knee_mm_s` is 40"),
            "{message}"
        );
        // Range 45 is beyond the front corner's 40 but not the others' 50.
        let message = settings_of(&front_corner_knee_40, "histogram_range_mm_s = 45").unwrap_err();
        assert!(message.contains("`analysis.knee_mm_s` is 50"), "{message}");
        assert!(settings_of(
            &front_corner_knee_40,
            "histogram_range_mm_s = 45\nknee_mm_s = 35"
        )
        .is_ok());
    }
}
