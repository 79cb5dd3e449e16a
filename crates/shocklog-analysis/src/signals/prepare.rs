//! One channel from its logged samples onto a clock: time order, gaps and rate
//! changes counted, calibration, clipping and NaN runs masked, the zero, resampling.

use super::source::Samples;
use super::{ChannelQuality, Clock};
use shocklog_ingest::table::{median_interval_ns, median_interval_sampled, resample_nan};
use shocklog_vehicle::channels::{Calibration, Channel, Zero};
use std::borrow::Cow;

/// Drops samples whose time goes backwards (keeps the first of each run), in place, and
/// counts gaps and rate changes. Returns the quality and the median interval.
pub(super) fn check_samples(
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
pub(super) fn calibrate(
    values: &mut [f64],
    channel: &Channel,
    quality: &mut ChannelQuality,
) -> (f64, f64) {
    let ((lo, hi), nan_samples, nan_runs) = match channel.calibration {
        Calibration::Linear { gain, offset } => calibrate_with(values, |v| gain * v + offset),
        ref polynomial => calibrate_with(values, |v| polynomial.apply(v)),
    };
    quality.nan_samples += nan_samples;
    quality.nan_runs += nan_runs;
    if quality.nan_runs > 0 {
        quality.warnings.push(format!(
            "{} NaN or infinite samples in {} runs are left out",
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
        // An infinite reading (a CSV's `inf`) is no position either: left out like NaN.
        if !v.is_finite() {
            *v = f64::NAN;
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
pub(super) fn mask_clipping(
    values: &mut [f64],
    (lo, hi): (f64, f64),
    min_run: usize,
) -> (usize, [f64; 3]) {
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
pub(super) fn prepare_samples(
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
