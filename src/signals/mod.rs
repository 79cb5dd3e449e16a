//! From logged signals to the analysis channels on one uniform clock: calibration, zero,
//! checks (flat, clipped, NaN runs, time going backwards, gaps, sample-rate changes),
//! resampling, the velocity filter, wheel motion through the motion ratios, and the
//! modal (heave, roll, pitch, warp) channels per axle.
//!
//! Invalid samples are NaN from here on; every consumer skips them, so they are counted,
//! not folded into histograms.

pub mod filter;

use crate::ingest::table::{median_interval_ns, resample_linear};
use crate::ingest::{SignalData, SignalTable};
use crate::vehicle::channels::{Channel, ChannelMap, Zero};
use crate::vehicle::{AxleId, MotionRatio, Vehicle};
use serde::Serialize;
use std::collections::HashMap;

#[derive(Debug, thiserror::Error)]
pub enum SignalError {
    #[error("the vehicle has no `[channels]` map; add one naming the pot and IMU signals (docs/vehicle.md)")]
    NoChannelMap,
    #[error(
        "channel `{role}`: signal `{signal}` is not in the log{hint}; the log has: {available}"
    )]
    Missing {
        role: String,
        signal: String,
        hint: String,
        available: String,
    },
    #[error("channel `{role}` (`{signal}`) has fewer than {minimum} samples ({samples})")]
    TooShort {
        role: String,
        signal: String,
        samples: usize,
        minimum: usize,
    },
    #[error("the pots do not overlap in time: no common span to analyse")]
    NoOverlap,
    #[error("the pots span {span_s:.0} s but hold only {samples} samples: the timestamps jump (a clock set mid-log?); analyse the part with a steady clock")]
    Span { span_s: f64, samples: usize },
    #[error("the velocity filter: a {window} sample window cannot fit order {order}; use a longer `window_ms` or a lower order")]
    Filter { window: usize, order: usize },
}

/// What the checks found on one channel.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ChannelQuality {
    pub role: String,
    pub signal: String,
    pub samples: usize,
    pub rate_hz: f64,
    pub backwards_dropped: usize,
    pub nan_samples: usize,
    pub nan_runs: usize,
    /// Gaps longer than five median intervals, and the longest, s.
    pub gaps: usize,
    pub longest_gap_s: f64,
    /// One-second blocks whose median interval differs from the session's by over 20 %.
    pub rate_change_blocks: usize,
    /// Samples held at the channel's extreme value in runs (clipping or saturation).
    pub clipped_samples: usize,
    /// The channel barely moves (a disconnected or stuck sensor).
    pub flat: bool,
    /// Resampled samples left invalid (NaN), of the analysis clock.
    pub invalid_resampled: usize,
    /// Zero subtracted, calibrated units.
    pub zero: f64,
    pub warnings: Vec<String>,
}

/// A corner: damper and wheel motion, mm and mm/s, NaN where invalid.
#[derive(Clone, Debug)]
pub struct CornerSeries {
    pub name: &'static str,
    pub axle: AxleId,
    pub damper_mm: Vec<f64>,
    pub damper_velocity_mm_s: Vec<f64>,
    pub wheel_mm: Vec<f64>,
    pub wheel_velocity_mm_s: Vec<f64>,
}

/// A heave damper's motion at the damper, mm and mm/s.
#[derive(Clone, Debug)]
pub struct HeaveSeries {
    pub axle: AxleId,
    pub damper_mm: Vec<f64>,
    pub damper_velocity_mm_s: Vec<f64>,
}

/// Roll of an axle from its two corners (wheel travel). Heave, roll rate, pitch and warp
/// are derived on demand ([`Channels::heave_mm`] and friends): a long session at 1 kHz
/// would otherwise hold eight more full-length vectors the analysis does not read.
#[derive(Clone, Debug)]
pub struct AxleModes {
    pub axle: AxleId,
    /// Suspension roll `(x_left - x_right) / T`, deg (left compressed positive).
    pub roll_deg: Vec<f64>,
}

/// The velocity filter as applied.
#[derive(Clone, Debug, Serialize)]
pub struct FilterReport {
    pub kind: &'static str,
    pub order: usize,
    pub window_samples: usize,
    pub window_ms: f64,
    /// Where the derivative gain is 3 dB below an ideal differentiator.
    pub cutoff_hz: f64,
    pub effect: String,
}

/// Every analysis channel on one clock.
#[derive(Clone, Debug)]
pub struct Channels {
    pub rate_hz: f64,
    /// Log time of sample 0, ns.
    pub start_ns: i64,
    pub len: usize,
    /// FL, FR, RL, RR.
    pub corners: Vec<CornerSeries>,
    pub heave: Vec<HeaveSeries>,
    pub modes: Vec<AxleModes>,
    /// Track widths front and rear, mm, and the wheelbase, mm: for the derived modes.
    pub track_mm: [f64; 2],
    pub wheelbase_mm: f64,
    pub lateral_m_s2: Option<Vec<f64>>,
    pub longitudinal_m_s2: Option<Vec<f64>>,
    pub speed_kmh: Option<Vec<f64>>,
    pub brake_bar: Option<Vec<f64>>,
    pub steering_deg: Option<Vec<f64>>,
    pub quality: Vec<ChannelQuality>,
    pub filter: FilterReport,
}

impl Channels {
    /// The left and right corners of an axle.
    pub fn axle_corners(&self, axle: AxleId) -> (&CornerSeries, &CornerSeries) {
        match axle {
            AxleId::Front => (&self.corners[0], &self.corners[1]),
            AxleId::Rear => (&self.corners[2], &self.corners[3]),
        }
    }

    fn track(&self, axle: AxleId) -> f64 {
        match axle {
            AxleId::Front => self.track_mm[0],
            AxleId::Rear => self.track_mm[1],
        }
    }

    /// Mean wheel travel of an axle, mm.
    pub fn heave_mm(&self, axle: AxleId) -> Vec<f64> {
        let (l, r) = self.axle_corners(axle);
        pair(&l.wheel_mm, &r.wheel_mm, |x, y| 0.5 * (x + y))
    }

    /// Heave velocity of an axle at the wheels, mm/s.
    pub fn heave_velocity_mm_s(&self, axle: AxleId) -> Vec<f64> {
        let (l, r) = self.axle_corners(axle);
        pair(&l.wheel_velocity_mm_s, &r.wheel_velocity_mm_s, |x, y| {
            0.5 * (x + y)
        })
    }

    /// Roll rate of an axle, deg/s.
    pub fn roll_rate_deg_s(&self, axle: AxleId) -> Vec<f64> {
        let (l, r) = self.axle_corners(axle);
        let to_deg = 180.0 / std::f64::consts::PI / self.track(axle);
        pair(&l.wheel_velocity_mm_s, &r.wheel_velocity_mm_s, |x, y| {
            (x - y) * to_deg
        })
    }

    /// Pitch `(heave_front - heave_rear) / wheelbase`, deg (nose down positive).
    pub fn pitch_deg(&self) -> Vec<f64> {
        let to_deg = 180.0 / std::f64::consts::PI / self.wheelbase_mm;
        pair(
            &self.heave_mm(AxleId::Front),
            &self.heave_mm(AxleId::Rear),
            |f, r| (f - r) * to_deg,
        )
    }

    /// Warp `(FL - FR) - (RL - RR)` wheel travel, mm.
    pub fn warp_mm(&self) -> Vec<f64> {
        let c = &self.corners;
        (0..self.len)
            .map(|i| (c[0].wheel_mm[i] - c[1].wheel_mm[i]) - (c[2].wheel_mm[i] - c[3].wheel_mm[i]))
            .collect()
    }

    /// Log time of sample `i`, seconds.
    pub fn time_s(&self, i: usize) -> f64 {
        (self.start_ns as f64 + i as f64 * 1e9 / self.rate_hz) * 1e-9
    }
}

fn pair(a: &[f64], b: &[f64], f: impl Fn(f64, f64) -> f64) -> Vec<f64> {
    a.iter().zip(b).map(|(&x, &y)| f(x, y)).collect()
}

const CORNERS: [(&str, AxleId); 4] = [
    ("FL", AxleId::Front),
    ("FR", AxleId::Front),
    ("RL", AxleId::Rear),
    ("RR", AxleId::Rear),
];

fn find<'a>(
    table: &'a SignalTable,
    role: &str,
    channel: &Channel,
) -> Result<&'a SignalData, SignalError> {
    if let Some(signal) = table.get(&channel.signal).filter(|s| !s.is_empty()) {
        return Ok(signal);
    }
    let names: Vec<&str> = table.non_empty().map(|s| s.name.as_str()).collect();
    let closest = crate::names::closest(&channel.signal, names.iter().copied());
    Err(SignalError::Missing {
        role: role.to_owned(),
        signal: channel.signal.clone(),
        hint: if closest.is_empty() {
            String::new()
        } else {
            format!(
                " (closest: {})",
                closest
                    .iter()
                    .map(|c| format!("`{c}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        },
        available: if names.is_empty() {
            "no decoded signals".to_owned()
        } else {
            names.join(", ")
        },
    })
}

/// Drops samples whose time goes backwards (keeps the first of each run) and counts
/// NaN runs, gaps and rate changes.
fn checked_samples(role: &str, signal: &SignalData) -> (Vec<i64>, Vec<f64>, ChannelQuality) {
    let mut quality = ChannelQuality {
        role: role.to_owned(),
        signal: signal.name.clone(),
        samples: signal.len(),
        rate_hz: signal.rate_hz(),
        ..ChannelQuality::default()
    };
    let mut times = Vec::with_capacity(signal.len());
    let mut values = Vec::with_capacity(signal.len());
    let mut in_nan = false;
    for (&t, &v) in signal.time_ns.iter().zip(&signal.values) {
        if times.last().is_some_and(|&last| t <= last) {
            quality.backwards_dropped += 1;
            continue;
        }
        if v.is_nan() {
            quality.nan_samples += 1;
            if !in_nan {
                quality.nan_runs += 1;
            }
            in_nan = true;
        } else {
            in_nan = false;
        }
        times.push(t);
        values.push(v);
    }
    let median = median_interval_ns(&times);
    if median > 0 {
        for w in times.windows(2) {
            let interval = w[1] - w[0];
            if interval > 5 * median {
                quality.gaps += 1;
                quality.longest_gap_s = quality.longest_gap_s.max(interval as f64 * 1e-9);
            }
        }
        let block = (1_000_000_000 / median).max(8) as usize;
        for chunk in times.chunks(block) {
            let block_median = median_interval_ns(chunk);
            if block_median > 0 && ((block_median - median).abs() as f64) > 0.2 * median as f64 {
                quality.rate_change_blocks += 1;
            }
        }
    }
    if quality.backwards_dropped > 0 {
        quality.warnings.push(format!(
            "{} samples with time going backwards were dropped",
            quality.backwards_dropped
        ));
    }
    if quality.nan_runs > 0 {
        quality.warnings.push(format!(
            "{} NaN samples in {} runs are left out",
            quality.nan_samples, quality.nan_runs
        ));
    }
    if quality.gaps > 0 {
        quality.warnings.push(format!(
            "{} gaps (longest {:.3} s) are left out, not interpolated",
            quality.gaps, quality.longest_gap_s
        ));
    }
    if quality.rate_change_blocks > 0 {
        quality.warnings.push(format!(
            "the sample rate changes in {} one-second blocks; resampled onto the analysis clock",
            quality.rate_change_blocks
        ));
    }
    (times, values, quality)
}

/// Marks runs of at least `min_run` samples held at the channel's minimum or maximum
/// (clipping, ADC saturation) as NaN; returns how many. A run at an extreme that the
/// signal visits only in passing is not clipping.
fn mask_clipping(values: &mut [f64], min_run: usize) -> usize {
    let (lo, hi) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if lo >= hi || !lo.is_finite() {
        return 0;
    }
    let mut masked = 0;
    let mut i = 0;
    while i < values.len() {
        let v = values[i];
        if v == lo || v == hi {
            let start = i;
            while i < values.len() && values[i] == v {
                i += 1;
            }
            if i - start >= min_run {
                for value in &mut values[start..i] {
                    *value = f64::NAN;
                }
                masked += i - start;
            }
        } else {
            i += 1;
        }
    }
    masked
}

fn zero_value(
    zero: &Zero,
    grid_start_ns: i64,
    log_start_ns: i64,
    rate_hz: f64,
    values: &[f64],
) -> (f64, Option<String>) {
    match *zero {
        Zero::None => (0.0, None),
        Zero::Static(value) => (value, None),
        Zero::Window { start_s, end_s } => {
            let index = |s: f64| {
                let t = log_start_ns as f64 + s * 1e9;
                (((t - grid_start_ns as f64) * 1e-9 * rate_hz).max(0.0) as usize).min(values.len())
            };
            let window = &values[index(start_s)..index(end_s)];
            let finite: Vec<f64> = window.iter().copied().filter(|v| v.is_finite()).collect();
            if finite.is_empty() {
                (0.0, Some(format!("the zero window [{start_s}, {end_s}] s has no valid samples; zero left at 0")))
            } else {
                (finite.iter().sum::<f64>() / finite.len() as f64, None)
            }
        }
    }
}

/// Resampled, calibrated, zeroed and checked values of one channel.
fn prepare(
    table: &SignalTable,
    role: &str,
    channel: &Channel,
    grid: &[i64],
    log_start_ns: i64,
    rate_hz: f64,
    is_pot: bool,
) -> Result<(Vec<f64>, ChannelQuality), SignalError> {
    let signal = find(table, role, channel)?;
    if signal.len() < 16 {
        return Err(SignalError::TooShort {
            role: role.to_owned(),
            signal: signal.name.clone(),
            samples: signal.len(),
            minimum: 16,
        });
    }
    let (times, values, mut quality) = checked_samples(role, signal);
    let mut calibrated: Vec<f64> = values
        .iter()
        .map(|&v| channel.calibration.apply(v))
        .collect();
    if is_pot {
        quality.clipped_samples = mask_clipping(&mut calibrated, 5);
        if quality.clipped_samples > 0 {
            quality.warnings.push(format!(
                "{} samples held at the pot's extreme (clipped or saturated) are left out",
                quality.clipped_samples
            ));
        }
        let finite: Vec<f64> = calibrated
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
        let mean = finite.iter().sum::<f64>() / finite.len().max(1) as f64;
        let std = (finite.iter().map(|v| (v - mean).powi(2)).sum::<f64>()
            / finite.len().max(1) as f64)
            .sqrt();
        if std < 0.01 {
            quality.flat = true;
            quality.warnings.push(format!(
                "the pot is flat (std {std:.4} mm): disconnected or stuck; its corner is left out"
            ));
        }
    }
    // Resample over the valid samples only: NaN samples act as gaps.
    let (valid_t, valid_v): (Vec<i64>, Vec<f64>) = times
        .iter()
        .zip(&calibrated)
        .filter(|(_, v)| v.is_finite())
        .map(|(&t, &v)| (t, v))
        .unzip();
    let mut resampled: Vec<f64> = resample_linear(&valid_t, &valid_v, grid)
        .into_iter()
        .map(|v| v.unwrap_or(f64::NAN))
        .collect();
    if quality.flat {
        resampled.iter_mut().for_each(|v| *v = f64::NAN);
    }
    // Invalid stretches of the source (NaN runs, clipping) stay invalid after resampling.
    mark_invalid_spans(&times, &calibrated, grid, &mut resampled);
    let (zero, warning) = zero_value(&channel.zero, grid[0], log_start_ns, rate_hz, &resampled);
    quality.zero = zero;
    quality.warnings.extend(warning);
    for v in &mut resampled {
        *v -= zero;
    }
    quality.invalid_resampled = resampled.iter().filter(|v| v.is_nan()).count();
    Ok((resampled, quality))
}

/// Grid points that fall between a NaN source sample and its neighbours become NaN.
fn mark_invalid_spans(times: &[i64], values: &[f64], grid: &[i64], out: &mut [f64]) {
    let mut g = 0;
    for i in 0..values.len() {
        if values[i].is_finite() {
            continue;
        }
        let from = if i > 0 { times[i - 1] } else { times[i] };
        let to = times.get(i + 1).copied().unwrap_or(times[i]);
        while g < grid.len() && grid[g] <= from {
            g += 1;
        }
        let mut k = g;
        while k < grid.len() && grid[k] < to {
            out[k] = f64::NAN;
            k += 1;
        }
    }
}

fn wheel_motion(
    damper_mm: &[f64],
    damper_velocity: &[f64],
    ratio: &MotionRatio,
) -> (Vec<f64>, Vec<f64>) {
    let mut wheel = Vec::with_capacity(damper_mm.len());
    let mut wheel_velocity = Vec::with_capacity(damper_mm.len());
    for (&x, &v) in damper_mm.iter().zip(damper_velocity) {
        // One fixed-point step: the ratio at the wheel travel the static ratio gives.
        let first = x * ratio.static_ratio();
        let mr = ratio.at(first * 1e-3);
        wheel.push(x * mr);
        wheel_velocity.push(v * mr);
    }
    (wheel, wheel_velocity)
}

/// Builds every channel from the table, per the vehicle's channel map and settings.
pub fn build(table: &SignalTable, vehicle: &Vehicle) -> Result<Channels, SignalError> {
    build_inner(&mut Source::Borrowed(table), vehicle)
}

/// [`build`] consuming the table: each signal's samples are freed once its channel is on
/// the analysis clock, so the decoded log and the channels are never both held whole.
pub fn build_owned(table: SignalTable, vehicle: &Vehicle) -> Result<Channels, SignalError> {
    // A signal is freed when the last role mapping it has been prepared.
    let mut uses: HashMap<String, usize> = HashMap::new();
    if let Some(map) = &vehicle.channels {
        let pots = [&map.pots.fl, &map.pots.fr, &map.pots.rl, &map.pots.rr];
        let optional = [
            &map.pots.heave_front,
            &map.pots.heave_rear,
            &map.lateral_acceleration,
            &map.longitudinal_acceleration,
            &map.speed,
            &map.brake_pressure,
            &map.steering_angle,
        ];
        let names = pots
            .into_iter()
            .map(|c| &c.signal)
            .chain(optional.into_iter().flatten().map(|c| &c.signal));
        for name in names {
            *uses.entry(name.clone()).or_default() += 1;
        }
    }
    build_inner(&mut Source::Owned(table, uses), vehicle)
}

enum Source<'a> {
    Borrowed(&'a SignalTable),
    Owned(SignalTable, HashMap<String, usize>),
}

impl Source<'_> {
    fn table(&self) -> &SignalTable {
        match self {
            Source::Borrowed(t) => t,
            Source::Owned(t, _) => t,
        }
    }

    /// [`prepare`]s a channel, then frees its signal when no other role needs it.
    #[allow(clippy::too_many_arguments)]
    fn prepare(
        &mut self,
        role: &str,
        channel: &Channel,
        grid: &[i64],
        log_start_ns: i64,
        rate_hz: f64,
        is_pot: bool,
    ) -> Result<(Vec<f64>, ChannelQuality), SignalError> {
        let prepared = prepare(
            self.table(),
            role,
            channel,
            grid,
            log_start_ns,
            rate_hz,
            is_pot,
        );
        self.release(&channel.signal);
        prepared
    }

    /// Frees a signal's samples when the table is owned and no other role needs them.
    fn release(&mut self, name: &str) {
        if let Source::Owned(table, uses) = self {
            let left = uses.entry(name.to_owned()).or_insert(1);
            *left = left.saturating_sub(1);
            if *left > 0 {
                return;
            }
            if let Some(signal) = table.signals.iter_mut().find(|s| s.name == name) {
                signal.time_ns = Vec::new();
                signal.values = Vec::new();
            }
        }
    }
}

fn build_inner(source: &mut Source<'_>, vehicle: &Vehicle) -> Result<Channels, SignalError> {
    let table = source.table();
    let map: &ChannelMap = vehicle.channels.as_ref().ok_or(SignalError::NoChannelMap)?;
    let pots = [&map.pots.fl, &map.pots.fr, &map.pots.rl, &map.pots.rr];
    let mut spans = Vec::new();
    let mut pot_rates = Vec::new();
    for ((name, _), channel) in CORNERS.iter().zip(pots) {
        let signal = find(table, &format!("pots.{}", name.to_lowercase()), channel)?;
        spans.push((signal.time_ns[0], signal.time_ns[signal.len() - 1]));
        pot_rates.push(median_interval_ns(&signal.time_ns));
    }
    let start = spans.iter().map(|s| s.0).max().unwrap_or(0);
    let end = spans.iter().map(|s| s.1).min().unwrap_or(0);
    if end <= start {
        return Err(SignalError::NoOverlap);
    }
    let log_start_ns = table.span_ns().map_or(start, |s| s.0);
    let rate_hz = vehicle.analysis.rate_hz.unwrap_or_else(|| {
        let median = pot_rates.iter().copied().max().unwrap_or(2_000_000).max(1);
        (1e9 / median as f64).round()
    });
    let step_ns = 1e9 / rate_hz;
    let span_samples = (end - start) as f64 / step_ns;
    // The clock may not outgrow the pots: a timestamp jump (a logger clock starting at
    // 1970, then set) would otherwise ask for a grid of billions of samples.
    let most_pot_samples = pots
        .iter()
        .filter_map(|c| table.get(&c.signal))
        .map(SignalData::len)
        .max()
        .unwrap_or(0);
    let limit = (4 * most_pot_samples).max(1024) as f64 * (1e9 / step_ns)
        / (1e9 / pot_rates.iter().copied().max().unwrap_or(1).max(1) as f64);
    if span_samples > limit.max(1024.0) {
        return Err(SignalError::Span {
            span_s: (end - start) as f64 * 1e-9,
            samples: most_pot_samples,
        });
    }
    let len = span_samples.floor() as usize + 1;
    let grid: Vec<i64> = (0..len)
        .map(|i| start + (i as f64 * step_ns).round() as i64)
        .collect();

    let settings = &vehicle.analysis.velocity_filter;
    let window_samples = (((settings.window_ms * 1e-3 * rate_hz).round() as usize) | 1).max(3);
    let coefficients = filter::savitzky_golay_coefficients(window_samples / 2, settings.order, 1)
        .ok_or(SignalError::Filter {
        window: window_samples,
        order: settings.order,
    })?;
    let cutoff_hz = filter::derivative_cutoff_hz(&coefficients, rate_hz);
    let velocity = |x: &[f64]| filter::convolve_centred(x, &coefficients, rate_hz);

    let mut quality = Vec::new();
    let mut corners = Vec::new();
    for ((name, axle), channel) in CORNERS.iter().zip(pots) {
        let role = format!("pots.{}", name.to_lowercase());
        let (damper_mm, q) = source.prepare(&role, channel, &grid, log_start_ns, rate_hz, true)?;
        quality.push(q);
        let damper_velocity_mm_s = velocity(&damper_mm);
        let ratio = &vehicle.axle(*axle).corner.damper_motion_ratio;
        let (wheel_mm, wheel_velocity_mm_s) =
            wheel_motion(&damper_mm, &damper_velocity_mm_s, ratio);
        corners.push(CornerSeries {
            name,
            axle: *axle,
            damper_mm,
            damper_velocity_mm_s,
            wheel_mm,
            wheel_velocity_mm_s,
        });
    }
    let mut heave = Vec::new();
    let mut unmapped_heave = Vec::new();
    for (axle, channel) in [
        (AxleId::Front, &map.pots.heave_front),
        (AxleId::Rear, &map.pots.heave_rear),
    ] {
        // Only where the car (as set up for this session) has a heave damper.
        let (Some(channel), Some(_)) = (channel, &vehicle.axle(axle).heave_damper) else {
            if vehicle.axle(axle).heave_damper.is_some() {
                unmapped_heave.push(axle);
            }
            continue;
        };
        let role = format!("pots.heave_{}", axle.as_str());
        let (damper_mm, q) = source.prepare(&role, channel, &grid, log_start_ns, rate_hz, true)?;
        quality.push(q);
        let damper_velocity_mm_s = velocity(&damper_mm);
        heave.push(HeaveSeries {
            axle,
            damper_mm,
            damper_velocity_mm_s,
        });
    }
    for axle in unmapped_heave {
        quality.push(ChannelQuality {
            role: format!("pots.heave_{}", axle.as_str()),
            warnings: vec![format!(
                "the {} axle has a heave damper but `[channels.pots] heave_{}` is not mapped: its heave mode cannot be computed",
                axle.as_str(),
                axle.as_str()
            )],
            ..ChannelQuality::default()
        });
    }
    let mut optional =
        |role: &str, channel: &Option<Channel>| -> Result<Option<Vec<f64>>, SignalError> {
            let Some(channel) = channel else {
                return Ok(None);
            };
            // An optional channel the log lacks is left out with a warning; the analysis
            // works from the pots and a_y alone.
            match source.prepare(role, channel, &grid, log_start_ns, rate_hz, false) {
                Ok((values, q)) => {
                    quality.push(q);
                    Ok(Some(values))
                }
                Err(SignalError::TooShort { samples, .. }) if role != "lateral_acceleration" => {
                    quality.push(ChannelQuality {
                        role: role.to_owned(),
                        signal: channel.signal.clone(),
                        samples,
                        warnings: vec![format!("only {samples} samples; left out")],
                        ..ChannelQuality::default()
                    });
                    Ok(None)
                }
                Err(SignalError::Missing { hint, .. }) if role != "lateral_acceleration" => {
                    quality.push(ChannelQuality {
                        role: role.to_owned(),
                        signal: channel.signal.clone(),
                        warnings: vec![format!("not in the log{hint}; left out")],
                        ..ChannelQuality::default()
                    });
                    Ok(None)
                }
                Err(error) => Err(error),
            }
        };
    let lateral_m_s2 = optional("lateral_acceleration", &map.lateral_acceleration)?;
    let longitudinal_m_s2 = optional("longitudinal_acceleration", &map.longitudinal_acceleration)?;
    let speed_kmh = optional("speed", &map.speed)?;
    let brake_bar = optional("brake_pressure", &map.brake_pressure)?;
    let steering_deg = optional("steering_angle", &map.steering_angle)?;

    let modes: Vec<AxleModes> = [(AxleId::Front, 0, 1), (AxleId::Rear, 2, 3)]
        .iter()
        .map(|&(axle, l, r)| {
            let to_deg = 180.0 / std::f64::consts::PI / (vehicle.axle(axle).track_m * 1000.0);
            AxleModes {
                axle,
                roll_deg: pair(&corners[l].wheel_mm, &corners[r].wheel_mm, |x, y| {
                    (x - y) * to_deg
                }),
            }
        })
        .collect();
    Ok(Channels {
        rate_hz,
        start_ns: start,
        len,
        corners,
        heave,
        modes,
        track_mm: [
            vehicle.axle(AxleId::Front).track_m * 1000.0,
            vehicle.axle(AxleId::Rear).track_m * 1000.0,
        ],
        wheelbase_mm: vehicle.wheelbase_m.unwrap_or(1.575) * 1000.0,
        lateral_m_s2,
        longitudinal_m_s2,
        speed_kmh,
        brake_bar,
        steering_deg,
        quality,
        filter: FilterReport {
            kind: "savitzky_golay",
            order: settings.order,
            window_samples,
            window_ms: window_samples as f64 / rate_hz * 1000.0,
            cutoff_hz,
            effect: format!(
                "velocity content above about {cutoff_hz:.0} Hz is attenuated (pot noise and wheel hop beyond it); \
                 a longer window narrows the velocity histogram, a shorter one widens it with noise"
            ),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_runs_are_masked_but_passing_extremes_are_not() {
        let mut values = vec![1.0, 2.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 2.0, 0.0, 1.0];
        assert_eq!(mask_clipping(&mut values, 5), 6);
        assert!(values[2..8].iter().all(|v| v.is_nan()));
        assert_eq!(values[9], 0.0, "a single sample at the minimum stays");
    }

    #[test]
    fn backwards_times_nan_runs_and_gaps_are_counted() {
        let mut signal = SignalData::new("S", "mm");
        let mut t = 0;
        for i in 0..100 {
            t += if i == 50 { 100_000_000 } else { 2_000_000 };
            signal.push(t, if (20..23).contains(&i) { f64::NAN } else { 1.0 });
        }
        signal.push(t - 1, 1.0);
        let (times, _, q) = checked_samples("pots.fl", &signal);
        assert_eq!(times.len(), 100);
        assert_eq!(
            (q.backwards_dropped, q.nan_samples, q.nan_runs, q.gaps),
            (1, 3, 1, 1)
        );
        assert!((q.longest_gap_s - 0.1).abs() < 1e-9);
        assert_eq!(q.warnings.len(), 3);
    }
}
