//! The analysis settings: the `[analysis]` table of the vehicle file, checked, with every
//! default resolved once (the knee from the damper's dyno table). Each room owns its
//! part: the velocity filter (`signals::VelocityFilter`), the histogram bins and the
//! bootstrap (`histogram::Bins`, `histogram::Bootstrap`) and the condition thresholds
//! (`conditions::Thresholds`); this module only reads them from the file.

use crate::conditions::Thresholds;
use crate::histogram::{Bins, Bootstrap};
use crate::signals::VelocityFilter;
use serde::Deserialize;
use shocklog_vehicle::file::{deserialize, Checker, VehicleError};
use shocklog_vehicle::{Vehicle, VehicleFile};
use std::path::Path;

/// Everything the analysis is told by the vehicle file's `[analysis]`, defaults resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Uniform analysis clock, Hz; `None`: the corner pots' median rate.
    pub rate_hz: Option<f64>,
    /// Damper velocity from pot position.
    pub velocity_filter: VelocityFilter,
    /// Histogram bins and knee.
    pub bins: Bins,
    /// Interval settings.
    pub bootstrap: Bootstrap,
    /// Condition thresholds.
    pub conditions: Thresholds,
}

impl Settings {
    /// The defaults for `vehicle`: the knee at its front corner damper's highest
    /// tabulated velocity.
    pub fn for_vehicle(vehicle: &Vehicle) -> Settings {
        let knee_mm_s = vehicle
            .front
            .corner
            .damper
            .velocities_m_s()
            .last()
            .copied()
            .unwrap_or(0.1)
            * 1000.0;
        Settings {
            rate_hz: None,
            velocity_filter: VelocityFilter::default(),
            bins: Bins {
                bin_mm_s: 5.0,
                range_mm_s: 250.0,
                knee_mm_s,
            },
            bootstrap: Bootstrap::default(),
            conditions: Thresholds::default(),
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
    range_mm_s: Option<f64>,
    knee_mm_s: Option<f64>,
    bootstrap_resamples: Option<usize>,
    bootstrap_block_s: Option<f64>,
    confidence: Option<f64>,
    conditions: Option<RawConditions>,
}

fn check(
    checker: &Checker<'_>,
    raw: Option<RawAnalysis>,
    vehicle: &Vehicle,
) -> Result<Settings, VehicleError> {
    let mut settings = Settings::for_vehicle(vehicle);
    let Some(raw) = raw else {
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
    positive(
        "analysis.range_mm_s",
        raw.range_mm_s,
        &mut settings.bins.range_mm_s,
    )?;
    if settings.bins.range_mm_s / settings.bins.bin_mm_s > 10_000.0 {
        return Err(checker.invalid(
            "analysis.bin_mm_s",
            settings.bins.bin_mm_s,
            "more than 20000 bins; use wider bins",
        ));
    }
    if let Some(knee) = raw.knee_mm_s {
        settings.bins.knee_mm_s = checker.positive("analysis.knee_mm_s", knee)?;
    }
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
