//! From logged signals to the analysis channels: calibration, zero, checks (flat,
//! clipped, NaN runs, time going backwards, gaps, sample-rate changes), resampling, the
//! velocity filter, wheel motion through the motion ratios, and the modal (heave, roll,
//! pitch, warp) motion per axle.
//!
//! Two clocks. The pots are resampled onto the analysis clock (their own rate by
//! default) and keep it: velocities, histograms and effective damping need every sample.
//! Lateral acceleration, the driver channels and the roll angle live on the *slow clock*,
//! the analysis clock decimated to about 200 Hz: the conditions and the roll fit are set
//! by motions below 5 Hz, and an IMU logs at 100-500 Hz anyway. This keeps a 30-minute
//! 1 kHz session's analysis under its ingest in time and within 300 MB.
//!
//! Invalid samples are NaN from here on; every consumer skips them, so they are counted,
//! not folded into histograms.

use crate::conditions::{self, Condition};
use crate::dsp;
use rayon::prelude::*;
use serde::Serialize;
use shocklog_ingest::table::{median_interval_ns, median_interval_sampled, resample_nan};
use shocklog_ingest::{SignalData, SignalTable};
use shocklog_vehicle::channels::{Calibration, Channel, ChannelMap, Zero};
use shocklog_vehicle::{AxleId, MotionRatio, Vehicle};
use std::borrow::Cow;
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
    /// Resampled samples left invalid (NaN), of its clock (the analysis clock for the
    /// pots, the slow clock for the others).
    pub invalid_resampled: usize,
    /// Zero subtracted, calibrated units.
    pub zero: f64,
    pub warnings: Vec<String>,
}

/// A corner: damper motion, mm and mm/s, NaN where invalid, and the motion ratio that
/// takes it to the wheel. Wheel motion is computed per sample ([`CornerSeries::wheel_mm`]
/// and friends) rather than held: two more full-length vectors per corner otherwise.
#[derive(Clone, Debug)]
pub struct CornerSeries {
    pub name: &'static str,
    pub axle: AxleId,
    pub damper_mm: Vec<f64>,
    pub damper_velocity_mm_s: Vec<f64>,
    motion_ratio: MotionRatio,
    static_ratio: f64,
}

impl CornerSeries {
    pub fn new(
        name: &'static str,
        axle: AxleId,
        damper_mm: Vec<f64>,
        damper_velocity_mm_s: Vec<f64>,
        motion_ratio: MotionRatio,
    ) -> CornerSeries {
        let static_ratio = motion_ratio.static_ratio();
        CornerSeries {
            name,
            axle,
            damper_mm,
            damper_velocity_mm_s,
            motion_ratio,
            static_ratio,
        }
    }

    /// Wheel over damper motion at sample `i`: the ratio at the wheel travel the static
    /// ratio gives (one fixed-point step), the static ratio for a constant one.
    #[inline]
    pub fn motion_ratio_at(&self, i: usize) -> f64 {
        if self.motion_ratio.is_constant() {
            return self.static_ratio;
        }
        self.motion_ratio
            .at(self.damper_mm[i] * self.static_ratio * 1e-3)
    }

    /// Wheel travel at sample `i`, mm.
    #[inline]
    pub fn wheel_mm(&self, i: usize) -> f64 {
        self.damper_mm[i] * self.motion_ratio_at(i)
    }

    /// Wheel velocity at sample `i`, mm/s.
    #[inline]
    pub fn wheel_velocity_mm_s(&self, i: usize) -> f64 {
        self.damper_velocity_mm_s[i] * self.motion_ratio_at(i)
    }
}

/// A heave damper's motion at the damper, mm and mm/s.
#[derive(Clone, Debug)]
pub struct HeaveSeries {
    pub axle: AxleId,
    pub damper_mm: Vec<f64>,
    pub damper_velocity_mm_s: Vec<f64>,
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

/// A uniform clock: sample `i` at `start_ns + i * step_ns` (rounded to the ns).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clock {
    pub start_ns: i64,
    pub step_ns: f64,
    pub len: usize,
}

impl Clock {
    #[inline]
    pub fn time_ns(&self, i: usize) -> i64 {
        // Rounded half up (the offset is never negative), without a libm call per sample.
        self.start_ns + (i as f64 * self.step_ns + 0.5) as i64
    }

    pub fn rate_hz(&self) -> f64 {
        1e9 / self.step_ns
    }

    pub fn times(&self) -> impl Iterator<Item = i64> + '_ {
        (0..self.len).map(|i| self.time_ns(i))
    }
}

/// The slow clock's channels (module docs): sample `j` stands for the analysis-clock
/// samples `j * factor .. (j + 1) * factor` and sits at their centre.
#[derive(Clone, Debug)]
pub struct SlowChannels {
    pub factor: usize,
    pub rate_hz: f64,
    pub len: usize,
    /// Lateral acceleration, m/s^2 (left positive); `None` when the vehicle maps none.
    pub lateral_m_s2: Option<Vec<f64>>,
    /// The condition of every slow sample (`None` where a_y is invalid or the car stands);
    /// empty without lateral acceleration.
    pub labels: Vec<Option<Condition>>,
    /// The channels the conditions were found from.
    pub condition_source: String,
    /// Suspension roll `(x_left - x_right) / T` per axle (front, rear), deg, left
    /// compressed positive: the block mean of the wheel travels, NaN where a block holds
    /// an invalid sample.
    pub roll_deg: [Vec<f64>; 2],
}

impl SlowChannels {
    pub fn roll_deg(&self, axle: AxleId) -> &[f64] {
        &self.roll_deg[axle as usize]
    }
}

/// Every analysis channel.
#[derive(Clone, Debug)]
pub struct Channels {
    pub rate_hz: f64,
    /// Log time of sample 0, ns.
    pub start_ns: i64,
    pub len: usize,
    /// FL, FR, RL, RR.
    pub corners: Vec<CornerSeries>,
    pub heave: Vec<HeaveSeries>,
    /// Track widths front and rear, mm, and the wheelbase, mm: for the derived modes.
    pub track_mm: [f64; 2],
    pub wheelbase_mm: f64,
    pub slow: SlowChannels,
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
        (0..self.len)
            .map(|i| 0.5 * (l.wheel_mm(i) + r.wheel_mm(i)))
            .collect()
    }

    /// Heave velocity of an axle at the wheels, mm/s.
    pub fn heave_velocity_mm_s(&self, axle: AxleId) -> Vec<f64> {
        let (l, r) = self.axle_corners(axle);
        (0..self.len)
            .map(|i| 0.5 * (l.wheel_velocity_mm_s(i) + r.wheel_velocity_mm_s(i)))
            .collect()
    }

    /// Suspension roll of an axle at sample `i`, deg (left compressed positive).
    #[inline]
    pub fn roll_deg_at(&self, axle: AxleId, i: usize) -> f64 {
        let (l, r) = self.axle_corners(axle);
        (l.wheel_mm(i) - r.wheel_mm(i)) * (180.0 / std::f64::consts::PI) / self.track(axle)
    }

    /// Roll rate of an axle, deg/s.
    pub fn roll_rate_deg_s(&self, axle: AxleId) -> Vec<f64> {
        let (l, r) = self.axle_corners(axle);
        let to_deg = 180.0 / std::f64::consts::PI / self.track(axle);
        (0..self.len)
            .map(|i| (l.wheel_velocity_mm_s(i) - r.wheel_velocity_mm_s(i)) * to_deg)
            .collect()
    }

    /// Pitch `(heave_front - heave_rear) / wheelbase`, deg (nose down positive).
    pub fn pitch_deg(&self) -> Vec<f64> {
        let to_deg = 180.0 / std::f64::consts::PI / self.wheelbase_mm;
        let c = &self.corners;
        (0..self.len)
            .map(|i| {
                let front = 0.5 * (c[0].wheel_mm(i) + c[1].wheel_mm(i));
                let rear = 0.5 * (c[2].wheel_mm(i) + c[3].wheel_mm(i));
                (front - rear) * to_deg
            })
            .collect()
    }

    /// Warp `(FL - FR) - (RL - RR)` wheel travel, mm.
    pub fn warp_mm(&self) -> Vec<f64> {
        let c = &self.corners;
        (0..self.len)
            .map(|i| (c[0].wheel_mm(i) - c[1].wheel_mm(i)) - (c[2].wheel_mm(i) - c[3].wheel_mm(i)))
            .collect()
    }

    /// Log time of sample `i`, seconds.
    pub fn time_s(&self, i: usize) -> f64 {
        (self.start_ns as f64 + i as f64 * 1e9 / self.rate_hz) * 1e-9
    }

    /// Log time of slow sample `j` (the centre of its block), seconds.
    pub fn slow_time_s(&self, j: usize) -> f64 {
        let f = self.slow.factor as f64;
        self.time_s(0) + (j as f64 * f + (f - 1.0) / 2.0) / self.rate_hz
    }

    /// The analysis-clock samples slow sample `j` stands for.
    pub fn slow_block(&self, j: usize) -> (usize, usize) {
        let f = self.slow.factor;
        ((j * f).min(self.len), ((j + 1) * f).min(self.len))
    }
}

#[cfg(test)]
impl Channels {
    /// Channels of four corners for unit tests: no heave dampers, no slow channels.
    pub(crate) fn for_tests(
        rate_hz: f64,
        corners: Vec<CornerSeries>,
        track_mm: [f64; 2],
    ) -> Channels {
        let len = corners.first().map_or(0, |c| c.damper_mm.len());
        Channels {
            rate_hz,
            start_ns: 0,
            len,
            corners,
            heave: Vec::new(),
            track_mm,
            wheelbase_mm: 1575.0,
            slow: SlowChannels {
                factor: 1,
                rate_hz,
                len,
                lateral_m_s2: None,
                labels: Vec::new(),
                condition_source: String::new(),
                roll_deg: [Vec::new(), Vec::new()],
            },
            quality: Vec::new(),
            filter: FilterReport {
                kind: "test",
                order: 2,
                window_samples: 3,
                window_ms: 3.0 / rate_hz * 1000.0,
                cutoff_hz: 0.0,
                effect: String::new(),
            },
        }
    }
}

const CORNERS: [(&str, AxleId); 4] = [
    ("FL", AxleId::Front),
    ("FR", AxleId::Front),
    ("RL", AxleId::Rear),
    ("RR", AxleId::Rear),
];

/// The slow clock's target rate, Hz: the analysis clock is decimated by the whole factor
/// that brings it nearest this from above.
pub const SLOW_RATE_HZ: f64 = 200.0;

/// The signal a channel maps; the error lists `names` (the log's signals with samples)
/// and the closest of them.
fn find_index(
    table: &SignalTable,
    names: &[&str],
    role: &str,
    channel: &Channel,
) -> Result<usize, SignalError> {
    if let Some(index) = table
        .signals
        .iter()
        .position(|s| s.name == channel.signal && !s.is_empty())
    {
        return Ok(index);
    }
    let closest = shocklog_ingest::names::closest(&channel.signal, names.iter().copied());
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

/// Drops samples whose time goes backwards (keeps the first of each run), in place, and
/// counts gaps and rate changes. Returns the quality and the median interval.
fn check_samples(
    role: &str,
    signal_name: &str,
    times: &mut Cow<'_, [i64]>,
    values: &mut Vec<f64>,
) -> (ChannelQuality, i64) {
    let mut quality = ChannelQuality {
        role: role.to_owned(),
        signal: signal_name.to_owned(),
        samples: values.len(),
        // Of the samples as logged, like `samples`.
        rate_hz: match (times.first(), times.last()) {
            (Some(&first), Some(&last)) if last > first && times.len() > 1 => {
                (times.len() - 1) as f64 / ((last - first) as f64 * 1e-9)
            }
            _ => 0.0,
        },
        ..ChannelQuality::default()
    };
    // Backwards intervals are left out of the median, so it holds either way.
    let median = median_interval_ns(times);
    let max_gap = median.saturating_mul(5);
    let count_gaps = |times: &[i64], quality: &mut ChannelQuality| -> bool {
        let (mut gaps, mut longest, mut backwards) = (0, 0, false);
        for w in times.windows(2) {
            let interval = w[1] - w[0];
            backwards |= interval <= 0;
            if interval > max_gap && median > 0 {
                gaps += 1;
                longest = longest.max(interval);
            }
        }
        quality.gaps = gaps;
        quality.longest_gap_s = longest as f64 * 1e-9;
        backwards
    };
    if count_gaps(times, &mut quality) {
        let times = times.to_mut();
        let mut kept = 0;
        for k in 0..times.len() {
            if kept > 0 && times[k] <= times[kept - 1] {
                quality.backwards_dropped += 1;
                continue;
            }
            times[kept] = times[k];
            values[kept] = values[k];
            kept += 1;
        }
        times.truncate(kept);
        values.truncate(kept);
        count_gaps(times, &mut quality);
    }
    let times: &[i64] = times;
    if median > 0 {
        // One-second blocks, each block's median interval (of at most 64 of its
        // intervals, at pseudo-random places).
        let block = (1_000_000_000 / median).max(8) as usize;
        for chunk in times.chunks(block) {
            let block_median = median_interval_sampled(chunk, 64);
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
    (quality, median)
}

/// Calibrates in place and counts NaN samples and runs; returns the finite minimum and
/// maximum.
fn calibrate(values: &mut [f64], channel: &Channel, quality: &mut ChannelQuality) -> (f64, f64) {
    let ((lo, hi), nan_samples, nan_runs) = match channel.calibration {
        Calibration::Linear { gain, offset } => calibrate_with(values, |v| gain * v + offset),
        ref polynomial => calibrate_with(values, |v| polynomial.apply(v)),
    };
    quality.nan_samples += nan_samples;
    quality.nan_runs += nan_runs;
    if quality.nan_runs > 0 {
        quality.warnings.push(format!(
            "{} NaN samples in {} runs are left out",
            quality.nan_samples, quality.nan_runs
        ));
    }
    (lo, hi)
}

/// The loop of [`calibrate`], one per calibration kind: `((lo, hi), NaN samples, runs)`.
#[inline]
fn calibrate_with(values: &mut [f64], apply: impl Fn(f64) -> f64) -> ((f64, f64), usize, usize) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut nan_samples, mut nan_runs, mut in_nan) = (0, 0, false);
    for v in values.iter_mut() {
        if v.is_nan() {
            nan_samples += 1;
            nan_runs += usize::from(!in_nan);
            in_nan = true;
            continue;
        }
        in_nan = false;
        *v = apply(*v);
        // The finite extremes (an infinite sample is not where a pot clips).
        if v.is_finite() {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    ((lo, hi), nan_samples, nan_runs)
}

/// Marks runs of at least `min_run` samples held at the channel's minimum `lo` or
/// maximum `hi` (clipping, ADC saturation) as NaN; returns how many, with the count, sum
/// and sum of squares of the finite samples left. A run at an extreme that the signal
/// visits only in passing is not clipping.
fn mask_clipping(values: &mut [f64], (lo, hi): (f64, f64), min_run: usize) -> (usize, [f64; 3]) {
    let mut kept = [0.0; 3];
    let mut keep = |v: f64| {
        if v.is_finite() {
            kept[0] += 1.0;
            kept[1] += v;
            kept[2] += v * v;
        }
    };
    // (Never NaN: both come from comparisons, starting at the infinities.)
    if lo >= hi {
        values.iter().for_each(|&v| keep(v));
        return (0, kept);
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
            } else {
                (start..i).for_each(|_| keep(v));
            }
        } else {
            keep(v);
            i += 1;
        }
    }
    (masked, kept)
}

fn zero_value(
    zero: &Zero,
    clock: &Clock,
    log_start_ns: i64,
    values: &[f64],
) -> (f64, Option<String>) {
    match *zero {
        Zero::None => (0.0, None),
        Zero::Static(value) => (value, None),
        Zero::Window { start_s, end_s } => {
            let index = |s: f64| {
                let t = log_start_ns as f64 + s * 1e9;
                (((t - clock.start_ns as f64) / clock.step_ns).max(0.0) as usize).min(values.len())
            };
            let (from, to) = (index(start_s), index(end_s));
            let (sum, count) = values[from..to.max(from)]
                .iter()
                .filter(|v| v.is_finite())
                .fold((0.0, 0usize), |(sum, n), &v| (sum + v, n + 1));
            if count == 0 {
                (0.0, Some(format!("the zero window [{start_s}, {end_s}] s has no valid samples; zero left at 0")))
            } else {
                (sum / count as f64, None)
            }
        }
    }
}

/// Resampled, calibrated, zeroed and checked values of one channel on `clock`, from its
/// samples (`values` raw, calibrated here in place).
fn prepare_samples(
    role: &str,
    channel: &Channel,
    samples: Samples<'_>,
    clock: &Clock,
    log_start_ns: i64,
    is_pot: bool,
) -> (Vec<f64>, ChannelQuality, Vec<f64>) {
    let Samples { mut times, values } = samples;
    let mut values = values.into_owned();
    let (mut quality, median) = check_samples(role, &channel.signal, &mut times, &mut values);
    let extremes = calibrate(&mut values, channel, &mut quality);
    if is_pot {
        let (clipped, [n, sum, sum_sq]) = mask_clipping(&mut values, extremes, 5);
        quality.clipped_samples = clipped;
        if clipped > 0 {
            quality.warnings.push(format!(
                "{clipped} samples held at the pot's extreme (clipped or saturated) are left out"
            ));
        }
        let n = n.max(1.0);
        let mean = sum / n;
        let std = (sum_sq / n - mean * mean).max(0.0).sqrt();
        if std < 0.01 {
            quality.flat = true;
            quality.warnings.push(format!(
                "the pot is flat (std {std:.4} mm): disconnected or stuck; its corner is left out"
            ));
        }
    }
    // NaN samples (NaN runs, clipping) stay invalid: every interpolation touching one is
    // NaN, and gaps over five median intervals are not bridged.
    let mut resampled = Vec::with_capacity(clock.len);
    if quality.flat {
        resampled.resize(clock.len, f64::NAN);
    } else {
        resample_nan(
            &times,
            &values,
            clock.times(),
            median.saturating_mul(5),
            &mut resampled,
        );
    }
    drop(times);
    let (zero, warning) = zero_value(&channel.zero, clock, log_start_ns, &resampled);
    quality.zero = zero;
    quality.warnings.extend(warning);
    let mut invalid = 0;
    for v in &mut resampled {
        *v -= zero;
        invalid += usize::from(v.is_nan());
    }
    quality.invalid_resampled = invalid;
    // The source values' buffer, done with: the caller may reuse it.
    (resampled, quality, values)
}

/// Builds every channel from the table, per the vehicle's channel map and settings.
pub fn build(table: &SignalTable, vehicle: &Vehicle) -> Result<Channels, SignalError> {
    build_inner(&mut Source::Borrowed(table), vehicle)
}

/// [`build`] consuming the table: each signal's samples are freed once its channel is on
/// its clock, so the decoded log and the channels are never both held whole.
pub fn build_owned(table: SignalTable, vehicle: &Vehicle) -> Result<Channels, SignalError> {
    // A signal is handed over when the last role mapping it is prepared.
    let mut uses: HashMap<String, usize> = HashMap::new();
    if let Some(map) = &vehicle.channels {
        for channel in mapped(map) {
            *uses.entry(channel.signal.clone()).or_default() += 1;
        }
    }
    let names = table.non_empty().map(|s| s.name.clone()).collect();
    let log_start_ns = table.span_ns().map(|s| s.0);
    let mut table = table;
    // Signals no role maps are never read: free them before the channels are built
    // (their names stay for the messages about missing channels).
    for signal in &mut table.signals {
        if !uses.contains_key(&signal.name) {
            signal.time_ns = Vec::new();
            signal.values = Vec::new();
        }
    }
    build_inner(
        &mut Source::Owned(table, uses, names, log_start_ns),
        vehicle,
    )
}

/// Every channel the map names (pots, then the optional ones).
fn mapped(map: &ChannelMap) -> impl Iterator<Item = &Channel> {
    [&map.pots.fl, &map.pots.fr, &map.pots.rl, &map.pots.rr]
        .into_iter()
        .chain(
            [
                &map.pots.heave_front,
                &map.pots.heave_rear,
                &map.lateral_acceleration,
                &map.longitudinal_acceleration,
                &map.speed,
                &map.brake_pressure,
                &map.steering_angle,
            ]
            .into_iter()
            .flatten(),
        )
}

enum Source<'a> {
    Borrowed(&'a SignalTable),
    /// The table, the uses left per signal, the names of the signals with samples, and
    /// the log's first timestamp (all before any signal was freed).
    Owned(
        SignalTable,
        HashMap<String, usize>,
        Vec<String>,
        Option<i64>,
    ),
}

impl<'a> Source<'a> {
    fn table(&self) -> &SignalTable {
        match self {
            Source::Borrowed(t) => t,
            Source::Owned(t, _, _, _) => t,
        }
    }

    /// The log's signals with samples (before any was handed over).
    fn names(&self) -> Vec<&str> {
        match self {
            Source::Borrowed(t) => t.non_empty().map(|s| s.name.as_str()).collect(),
            Source::Owned(_, _, names, _) => names.iter().map(String::as_str).collect(),
        }
    }

    /// The log's first timestamp, ns (what zero windows count from).
    fn log_start_ns(&self) -> Option<i64> {
        match self {
            Source::Borrowed(t) => t.span_ns().map(|s| s.0),
            Source::Owned(_, _, _, start) => *start,
        }
    }

    /// A channel's samples. An owned table hands them over (no copy) when no other role
    /// needs them; a borrowed one lends them.
    fn take(&mut self, role: &str, channel: &Channel) -> Result<Samples<'a>, SignalError> {
        let index = find_index(self.table(), &self.names(), role, channel)?;
        let samples = self.table().signals[index].len();
        if samples < 16 {
            return Err(SignalError::TooShort {
                role: role.to_owned(),
                signal: channel.signal.clone(),
                samples,
                minimum: 16,
            });
        }
        Ok(match self {
            Source::Owned(table, uses, _, _) => {
                let left = uses.entry(channel.signal.clone()).or_insert(1);
                *left = left.saturating_sub(1);
                let signal = &mut table.signals[index];
                let (times, values) = if *left == 0 {
                    (
                        std::mem::take(&mut signal.time_ns),
                        std::mem::take(&mut signal.values),
                    )
                } else {
                    (signal.time_ns.clone(), signal.values.clone())
                };
                Samples {
                    times: Cow::Owned(times),
                    values: Cow::Owned(values),
                }
            }
            Source::Borrowed(table) => {
                let table: &'a SignalTable = table;
                let signal = &table.signals[index];
                Samples {
                    times: Cow::Borrowed(&signal.time_ns),
                    values: Cow::Borrowed(&signal.values),
                }
            }
        })
    }

    /// [`Self::take`]s a channel and prepares it on `clock`.
    fn prepare(
        &mut self,
        role: &str,
        channel: &Channel,
        clock: &Clock,
        log_start_ns: i64,
        is_pot: bool,
    ) -> Result<(Vec<f64>, ChannelQuality), SignalError> {
        let samples = self.take(role, channel)?;
        let (values, quality, _) =
            prepare_samples(role, channel, samples, clock, log_start_ns, is_pot);
        Ok((values, quality))
    }
}

/// One signal's samples as handed to [`prepare_samples`].
struct Samples<'a> {
    times: Cow<'a, [i64]>,
    values: Cow<'a, [f64]>,
}

/// The block means of `value(i)` over the analysis-clock samples of each slow sample,
/// NaN where a block holds an invalid sample.
fn block_means(len: usize, factor: usize, value: impl Fn(usize) -> f64) -> Vec<f64> {
    (0..len.div_ceil(factor))
        .map(|j| {
            let (a, b) = (j * factor, ((j + 1) * factor).min(len));
            (a..b).map(&value).sum::<f64>() / (b - a) as f64
        })
        .collect()
}

fn build_inner(source: &mut Source<'_>, vehicle: &Vehicle) -> Result<Channels, SignalError> {
    let table = source.table();
    let map: &ChannelMap = vehicle.channels.as_ref().ok_or(SignalError::NoChannelMap)?;
    let pots = [&map.pots.fl, &map.pots.fr, &map.pots.rl, &map.pots.rr];
    let mut spans = Vec::new();
    let mut pot_rates = Vec::new();
    let names = source.names();
    for ((name, _), channel) in CORNERS.iter().zip(pots) {
        let role = format!("pots.{}", name.to_lowercase());
        let signal = &table.signals[find_index(table, &names, &role, channel)?];
        spans.push((signal.time_ns[0], signal.time_ns[signal.len() - 1]));
        pot_rates.push(median_interval_ns(&signal.time_ns));
    }
    let start = spans.iter().map(|s| s.0).max().unwrap_or(0);
    let end = spans.iter().map(|s| s.1).min().unwrap_or(0);
    if end <= start {
        return Err(SignalError::NoOverlap);
    }
    let log_start_ns = source.log_start_ns().unwrap_or(start);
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
    let clock = Clock {
        start_ns: start,
        step_ns,
        len,
    };
    let factor = ((rate_hz / SLOW_RATE_HZ).floor() as usize).max(1);
    let slow_clock = Clock {
        start_ns: start + ((factor - 1) as f64 * step_ns / 2.0 + 0.5) as i64,
        step_ns: step_ns * factor as f64,
        len: len.div_ceil(factor),
    };

    let settings = &vehicle.analysis.velocity_filter;
    let window_samples = (((settings.window_ms * 1e-3 * rate_hz).round() as usize) | 1).max(3);
    let coefficients = dsp::savitzky_golay_coefficients(window_samples / 2, settings.order, 1)
        .ok_or(SignalError::Filter {
            window: window_samples,
            order: settings.order,
        })?;
    let cutoff_hz = dsp::derivative_cutoff_hz(&coefficients, rate_hz);

    // The pots: handed over in order (the first missing one is the error), then
    // prepared and differentiated on every core.
    let mut pot_jobs: Vec<(String, &Channel, Samples<'_>)> = Vec::new();
    for ((name, _), channel) in CORNERS.iter().zip(pots) {
        let role = format!("pots.{}", name.to_lowercase());
        let samples = source.take(&role, channel)?;
        pot_jobs.push((role, channel, samples));
    }
    let mut unmapped_heave = Vec::new();
    let mut heave_axles = Vec::new();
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
        let samples = source.take(&role, channel)?;
        pot_jobs.push((role, channel, samples));
        heave_axles.push(axle);
    }
    let prepared: Vec<(Vec<f64>, Vec<f64>, ChannelQuality)> = pot_jobs
        .into_par_iter()
        .map(|(role, channel, samples)| {
            let (damper_mm, q, mut damper_velocity_mm_s) =
                prepare_samples(&role, channel, samples, &clock, log_start_ns, true);
            // Into the source samples' buffer, already paged in.
            dsp::convolve_centred_into(
                &damper_mm,
                &coefficients,
                rate_hz,
                &mut damper_velocity_mm_s,
            );
            damper_velocity_mm_s.shrink_to_fit();
            (damper_mm, damper_velocity_mm_s, q)
        })
        .collect();
    let mut quality = Vec::new();
    let mut corners = Vec::new();
    let mut heave = Vec::new();
    for (k, (damper_mm, damper_velocity_mm_s, q)) in prepared.into_iter().enumerate() {
        quality.push(q);
        if let Some(&(name, axle)) = CORNERS.get(k) {
            corners.push(CornerSeries::new(
                name,
                axle,
                damper_mm,
                damper_velocity_mm_s,
                vehicle.axle(axle).corner.damper_motion_ratio.clone(),
            ));
        } else if let Some(&axle) = heave_axles.get(k - CORNERS.len()) {
            heave.push(HeaveSeries {
                axle,
                damper_mm,
                damper_velocity_mm_s,
            });
        }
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
            // A channel logged faster than the slow clock is resampled on the analysis
            // clock and block-averaged, as roll is: no aliasing, and a_y and roll see
            // the same filter in the roll fit.
            let source_rate = source
                .table()
                .get(&channel.signal)
                .map_or(0.0, SignalData::rate_hz);
            let prepared = if source_rate > 1.05 * slow_clock.rate_hz() && factor > 1 {
                source
                    .prepare(role, channel, &clock, log_start_ns, false)
                    .map(|(full, mut q)| {
                        let slow = block_means(len, factor, |i| full[i]);
                        q.invalid_resampled = slow.iter().filter(|v| v.is_nan()).count();
                        (slow, q)
                    })
            } else {
                source.prepare(role, channel, &slow_clock, log_start_ns, false)
            };
            // An optional channel the log lacks is left out with a warning; the analysis
            // works from the pots and a_y alone.
            match prepared {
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
    // The driver channels serve the conditions only: labelled here, then dropped.
    let labels = lateral_m_s2.as_deref().map_or_else(Vec::new, |lateral| {
        conditions::classify(
            lateral,
            conditions::Driver {
                longitudinal_m_s2: longitudinal_m_s2.as_deref(),
                brake_bar: brake_bar.as_deref(),
                speed_kmh: speed_kmh.as_deref(),
                steering_deg: steering_deg.as_deref(),
            },
            slow_clock.rate_hz(),
            &vehicle.analysis.conditions,
        )
    });
    let mut used = vec!["lateral acceleration"];
    for (present, name) in [
        (longitudinal_m_s2.is_some(), "longitudinal acceleration"),
        (brake_bar.is_some(), "brake pressure"),
        (speed_kmh.is_some(), "speed"),
        (steering_deg.is_some(), "steering"),
    ] {
        if present {
            used.push(name);
        }
    }
    let condition_source = used.join(", ");
    drop((longitudinal_m_s2, speed_kmh, brake_bar, steering_deg));

    let roll_deg = [(AxleId::Front, 0, 1), (AxleId::Rear, 2, 3)].map(|(axle, l, r)| {
        let to_deg = 180.0 / std::f64::consts::PI / (vehicle.axle(axle).track_m * 1000.0);
        let (l, r) = (&corners[l], &corners[r]);
        block_means(len, factor, |i| (l.wheel_mm(i) - r.wheel_mm(i)) * to_deg)
    });
    Ok(Channels {
        rate_hz,
        start_ns: start,
        len,
        corners,
        heave,
        track_mm: [
            vehicle.axle(AxleId::Front).track_m * 1000.0,
            vehicle.axle(AxleId::Rear).track_m * 1000.0,
        ],
        wheelbase_mm: vehicle.wheelbase_m.unwrap_or(1.575) * 1000.0,
        slow: SlowChannels {
            factor,
            rate_hz: slow_clock.rate_hz(),
            len: slow_clock.len,
            lateral_m_s2,
            labels,
            condition_source,
            roll_deg,
        },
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
    fn modes_follow_the_hand_formulas() {
        // Damper travel 10, 6, 4, 2 mm at a constant motion ratio of 1.25 (wheel 12.5,
        // 7.5, 5, 2.5 mm), velocities 100, -100, 40, 0 mm/s; track 1250/1200 mm.
        let corner = |name, axle, x: f64, v: f64| {
            CornerSeries::new(
                name,
                axle,
                vec![x; 3],
                vec![v; 3],
                MotionRatio::constant(1.25),
            )
        };
        let ch = Channels::for_tests(
            500.0,
            vec![
                corner("FL", AxleId::Front, 10.0, 100.0),
                corner("FR", AxleId::Front, 6.0, -100.0),
                corner("RL", AxleId::Rear, 4.0, 40.0),
                corner("RR", AxleId::Rear, 2.0, 0.0),
            ],
            [1250.0, 1200.0],
        );
        let deg = 180.0 / std::f64::consts::PI;
        assert_eq!(ch.heave_mm(AxleId::Front)[0], 10.0);
        assert_eq!(ch.heave_mm(AxleId::Rear)[0], 3.75);
        assert_eq!(ch.heave_velocity_mm_s(AxleId::Rear)[0], 25.0);
        assert!((ch.roll_deg_at(AxleId::Front, 0) - 5.0 / 1250.0 * deg).abs() < 1e-12);
        assert!((ch.roll_rate_deg_s(AxleId::Front)[0] - 250.0 / 1250.0 * deg).abs() < 1e-12);
        assert!((ch.pitch_deg()[0] - (10.0 - 3.75) / 1575.0 * deg).abs() < 1e-12);
        assert_eq!(ch.warp_mm()[0], (12.5 - 7.5) - (5.0 - 2.5));
    }

    #[test]
    fn a_flat_pot_and_a_nan_run_with_a_motion_ratio_table_are_left_out_not_a_panic() {
        // Front corners on a travel-dependent motion ratio; FL flat (disconnected), FR
        // with a NaN run. A NaN travel used to index the table before its first point.
        let mut car = shocklog_vehicle::default_vehicle().unwrap();
        car.front.corner.damper_motion_ratio =
            MotionRatio::table(vec![-0.025, 0.0, 0.025], vec![1.12, 1.10, 1.07]);
        let pot = |k: usize, i: i64, rate: f64| match k {
            0 => 25.0,
            1 if (1000..1200).contains(&i) => f64::NAN,
            _ => wave(k, i, rate),
        };
        let table = pots_table(500.0, 10.0, pot, |t| 4.0 * (2.0 * t).sin(), Vec::new());
        let ch = build(&table, &car).unwrap();
        assert!(ch.quality[0].flat, "FL is flat");
        assert!(ch.corners[0].wheel_mm(100).is_nan());
        assert!(ch.corners[1].wheel_mm(1100).is_nan(), "inside the NaN run");
        assert!(ch.corners[1].wheel_mm(3000).is_finite());
        assert!(ch.slow.roll_deg(AxleId::Front).iter().all(|v| v.is_nan()));
        assert!(ch.slow.roll_deg(AxleId::Rear).iter().any(|v| v.is_finite()));
        let design = shocklog_vehicle::design::design(&car);
        let stats = shocklog_ingest::IngestStats::default();
        let summary = crate::analyse("t", &table, &stats, &car, &design).unwrap();
        assert!(
            summary.histograms.iter().all(|h| h.damper != "FL"),
            "FL left out"
        );
        assert!(summary.histograms.iter().any(|h| h.damper == "FR"));
    }

    /// Pot `k`'s sample `i`, mm: 25 mm plus a 2 Hz wave.
    fn wave(_: usize, i: i64, rate: f64) -> f64 {
        25.0 + 3.0 * (2.0 * std::f64::consts::TAU * i as f64 / rate).sin()
    }

    /// Six pots (`pot(k, i, rate)`) and a_y (`ay(t)`) at `rate` Hz for `seconds`, plus
    /// `extra` signals.
    fn pots_table(
        rate: f64,
        seconds: f64,
        pot: impl Fn(usize, i64, f64) -> f64,
        ay: impl Fn(f64) -> f64,
        extra: Vec<SignalData>,
    ) -> SignalTable {
        // The default car's channel map names the signals: the four corner pots, the
        // two heave pots, then a_y.
        let car = shocklog_vehicle::default_vehicle().unwrap();
        let map = car.channels.unwrap();
        let mut signals: Vec<SignalData> = mapped(&map)
            .take(6)
            .map(|c| SignalData::new(c.signal.clone(), ""))
            .collect();
        let lateral_name = map.lateral_acceleration.map(|c| c.signal).unwrap();
        let mut lateral = SignalData::new(lateral_name, "");
        let step = (1e9 / rate) as i64;
        for i in 0..(seconds * rate) as i64 {
            let t = i as f64 / rate;
            for (k, signal) in signals.iter_mut().enumerate() {
                signal.push(i * step, pot(k, i, rate));
            }
            lateral.push(i * step, ay(t));
        }
        signals.push(lateral);
        signals.extend(extra);
        SignalTable { signals }
    }

    #[test]
    fn a_fast_imu_is_averaged_onto_the_slow_clock_not_aliased() {
        // a_y at 1 kHz: 1 m/s^2 plus 5 m/s^2 at 199 Hz. Point samples at 200 Hz would show
        // a 1 Hz, 5 m/s^2 wave; block means of 5 leave about 0.03 m/s^2 of it.
        let car = shocklog_vehicle::default_vehicle().unwrap();
        let table = pots_table(
            1000.0,
            10.0,
            wave,
            |t| 1.0 + 5.0 * (std::f64::consts::TAU * 199.0 * t).sin(),
            Vec::new(),
        );
        let ch = build(&table, &car).unwrap();
        assert_eq!((ch.slow.factor, ch.slow.rate_hz), (5, 200.0));
        let lateral = ch.slow.lateral_m_s2.as_deref().unwrap();
        let worst = lateral
            .iter()
            .filter(|v| v.is_finite())
            .map(|v| (v - 1.0).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.1, "{worst}");
    }

    #[test]
    fn the_zero_window_counts_from_the_log_start_whichever_signals_are_mapped() {
        // An unmapped signal starts 2 s before the pots: the default pot zero window, the
        // first second of the log, holds no pot samples, on both paths alike.
        let car = shocklog_vehicle::default_vehicle().unwrap();
        let mut early = SignalData::new("ECU.status", "");
        for i in 0..100i64 {
            early.push(-2_000_000_000 + i * 10_000_000, 1.0);
        }
        let table = pots_table(500.0, 10.0, wave, |_| 0.0, vec![early]);
        let borrowed = build(&table, &car).unwrap();
        let owned = build_owned(table, &car).unwrap();
        let zeros = |ch: &Channels| ch.quality.iter().map(|q| q.zero).collect::<Vec<_>>();
        assert_eq!(zeros(&borrowed), zeros(&owned));
        assert_eq!(borrowed.quality[0].zero, 0.0);
    }

    #[test]
    fn clipping_runs_are_masked_but_passing_extremes_are_not() {
        let mut values = vec![1.0, 2.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 2.0, 0.0, 1.0];
        let (masked, [n, sum, _]) = mask_clipping(&mut values, (0.0, 5.0), 5);
        assert_eq!(masked, 6);
        assert_eq!((n, sum), (5.0, 6.0), "the five samples left, 1+2+2+0+1");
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
        let mut times = Cow::Borrowed(&signal.time_ns[..]);
        let mut values = signal.values.clone();
        let (mut q, median) = check_samples("pots.fl", "S", &mut times, &mut values);
        let channel = Channel {
            signal: "S".into(),
            calibration: shocklog_vehicle::channels::Calibration::Linear {
                gain: 1.0,
                offset: 0.0,
            },
            zero: Zero::None,
        };
        calibrate(&mut values, &channel, &mut q);
        assert_eq!(median, 2_000_000);
        assert_eq!(values.len(), 100);
        assert_eq!(times.len(), 100);
        assert_eq!(
            (q.backwards_dropped, q.nan_samples, q.nan_runs, q.gaps),
            (1, 3, 1, 1)
        );
        assert!((q.longest_gap_s - 0.1).abs() < 1e-9);
        assert_eq!(q.warnings.len(), 3);
    }
}
