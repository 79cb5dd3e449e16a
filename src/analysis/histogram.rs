//! Damper velocity histograms as practitioners read them: percent of time per bin (a bin
//! centred on zero), compression/rebound and low/high-speed shares with block-bootstrap
//! intervals, and the distribution's mean, median, percentiles and skew.

use serde::Serialize;

/// A share (percent of the condition's valid samples) with its bootstrap interval.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Share {
    pub percent: f64,
    pub low: f64,
    pub high: f64,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Shares {
    /// Velocity > 0 (bump).
    pub compression: Share,
    /// Velocity < 0.
    pub rebound: Share,
    /// |v| <= knee.
    pub low_speed: Share,
    /// |v| > knee.
    pub high_speed: Share,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Moments {
    pub mean_mm_s: f64,
    pub median_mm_s: f64,
    pub p5_mm_s: f64,
    pub p95_mm_s: f64,
    pub rms_mm_s: f64,
    /// Fisher-Pearson skewness g1: positive means a longer compression (bump) tail.
    pub skew: f64,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Histogram {
    pub bin_mm_s: f64,
    /// Centre of the first bin; bins are `first_centre_mm_s + k * bin_mm_s`.
    pub first_centre_mm_s: f64,
    pub percent: Vec<f64>,
    /// Percent of samples beyond the range, each side.
    pub below_range_percent: f64,
    pub above_range_percent: f64,
    pub samples: usize,
    pub duration_s: f64,
    pub knee_mm_s: f64,
    pub shares: Shares,
    pub moments: Moments,
}

impl Histogram {
    pub fn centres(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.percent.len()).map(|k| self.first_centre_mm_s + k as f64 * self.bin_mm_s)
    }
}

/// Settings of the histograms and their intervals.
#[derive(Clone, Copy, Debug)]
pub struct HistogramSettings {
    pub bin_mm_s: f64,
    pub range_mm_s: f64,
    pub knee_mm_s: f64,
    pub rate_hz: f64,
    pub bootstrap_resamples: usize,
    pub block_samples: usize,
    pub confidence: f64,
    pub seed: u64,
}

/// Builds the histogram of `velocities_mm_s` over the sample `runs` (index ranges of the
/// condition, in order); NaN samples are skipped. `None` with no valid sample.
pub fn histogram(
    velocities_mm_s: &[f64],
    runs: &[(usize, usize)],
    s: &HistogramSettings,
) -> Option<Histogram> {
    let values: Vec<f64> = runs
        .iter()
        .flat_map(|&(a, b)| velocities_mm_s[a..b].iter().copied())
        .filter(|v| v.is_finite())
        .collect();
    if values.is_empty() {
        return None;
    }
    // Bins centred on zero: k * bin for k in -K..=K, K = range / bin.
    let half_bins = (s.range_mm_s / s.bin_mm_s).round() as i64;
    let mut counts = vec![0u64; (2 * half_bins + 1) as usize];
    let (mut below, mut above) = (0u64, 0u64);
    for &v in &values {
        let k = (v / s.bin_mm_s).round() as i64;
        if k < -half_bins {
            below += 1;
        } else if k > half_bins {
            above += 1;
        } else {
            counts[(k + half_bins) as usize] += 1;
        }
    }
    let n = values.len() as f64;
    let percent = counts.iter().map(|&c| 100.0 * c as f64 / n).collect();
    Some(Histogram {
        bin_mm_s: s.bin_mm_s,
        first_centre_mm_s: -(half_bins as f64) * s.bin_mm_s,
        percent,
        below_range_percent: 100.0 * below as f64 / n,
        above_range_percent: 100.0 * above as f64 / n,
        samples: values.len(),
        duration_s: n / s.rate_hz,
        knee_mm_s: s.knee_mm_s,
        shares: shares(&values, s),
        moments: moments(&values),
    })
}

fn moments(values: &[f64]) -> Moments {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let m2 = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    let m3 = values.iter().map(|v| (v - mean).powi(3)).sum::<f64>() / n;
    let mut scratch = values.to_vec();
    Moments {
        mean_mm_s: mean,
        median_mm_s: select_quantile(&mut scratch, 0.5),
        p5_mm_s: select_quantile(&mut scratch, 0.05),
        p95_mm_s: select_quantile(&mut scratch, 0.95),
        rms_mm_s: (values.iter().map(|v| v * v).sum::<f64>() / n).sqrt(),
        skew: if m2 > 0.0 { m3 / m2.powf(1.5) } else { 0.0 },
    }
}

/// The same linear-interpolated quantile as [`quantile`], by selection instead of a full
/// sort (values are reordered).
pub fn select_quantile(values: &mut [f64], q: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let position = q.clamp(0.0, 1.0) * (values.len() - 1) as f64;
    let lo = position.floor() as usize;
    let (_, &mut low, rest) = values.select_nth_unstable_by(lo, f64::total_cmp);
    let high = if position > lo as f64 {
        rest.iter().copied().fold(f64::INFINITY, f64::min)
    } else {
        low
    };
    low + (high - low) * (position - lo as f64)
}

/// Linear-interpolated quantile of sorted values.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let position = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (lo, hi) = (position.floor() as usize, position.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (position - lo as f64)
}

/// splitmix64: the bootstrap's deterministic random numbers.
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// Moving-block bootstrap interval of the mean of an indicator, from its prefix sums:
/// blocks keep the serial correlation of a damper trace, so the interval is honest about
/// a few seconds of data.
fn block_bootstrap(prefix: &[u64], s: &HistogramSettings, rng: &mut SplitMix) -> (f64, f64) {
    let n = prefix.len() - 1;
    let block = s.block_samples.clamp(1, n);
    let blocks = n.div_ceil(block);
    let mut means: Vec<f64> = (0..s.bootstrap_resamples)
        .map(|_| {
            let mut total = 0u64;
            for _ in 0..blocks {
                let start = rng.below(n - block + 1);
                total += prefix[start + block] - prefix[start];
            }
            100.0 * total as f64 / (blocks * block) as f64
        })
        .collect();
    means.sort_by(f64::total_cmp);
    let tail = (1.0 - s.confidence) / 2.0;
    (quantile(&means, tail), quantile(&means, 1.0 - tail))
}

fn shares(values: &[f64], s: &HistogramSettings) -> Shares {
    let mut rng = SplitMix(s.seed);
    let mut share = |indicator: &dyn Fn(f64) -> bool| -> Share {
        let mut prefix = Vec::with_capacity(values.len() + 1);
        prefix.push(0u64);
        for &v in values {
            let last = *prefix.last().unwrap_or(&0);
            prefix.push(last + u64::from(indicator(v)));
        }
        let percent = 100.0 * prefix[values.len()] as f64 / values.len() as f64;
        let (low, high) = block_bootstrap(&prefix, s, &mut rng);
        Share { percent, low, high }
    };
    Shares {
        compression: share(&|v| v > 0.0),
        rebound: share(&|v| v < 0.0),
        low_speed: share(&|v| v.abs() <= s.knee_mm_s),
        high_speed: share(&|v| v.abs() > s.knee_mm_s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(rate_hz: f64) -> HistogramSettings {
        HistogramSettings {
            bin_mm_s: 5.0,
            range_mm_s: 250.0,
            knee_mm_s: 100.0,
            rate_hz,
            bootstrap_resamples: 200,
            block_samples: 50,
            confidence: 0.9,
            seed: 1,
        }
    }

    #[test]
    fn a_sine_gives_the_arcsine_velocity_histogram() {
        // x = A sin(wt) with velocity amplitude 150 mm/s: v = 150 cos(wt). The share of
        // time with |v| > 100 is 1 - (2/pi) asin(100/150) = 0.5353.
        let rate = 1000.0;
        let v: Vec<f64> = (0..100_000)
            .map(|i| 150.0 * (2.0 * std::f64::consts::PI * 1.7 * i as f64 / rate).cos())
            .collect();
        let h = histogram(&v, &[(0, v.len())], &settings(rate)).unwrap();
        assert_eq!(h.percent.len(), 101);
        assert_eq!(h.first_centre_mm_s, -250.0);
        let want_high = 100.0 * (1.0 - 2.0 / std::f64::consts::PI * (100.0f64 / 150.0).asin());
        assert!(
            (h.shares.high_speed.percent - want_high).abs() < 0.2,
            "{} vs {want_high}",
            h.shares.high_speed.percent
        );
        assert!((h.shares.compression.percent - 50.0).abs() < 0.2);
        assert!(
            h.percent.iter().sum::<f64>() > 99.99,
            "all inside the range"
        );
        assert!(h.moments.skew.abs() < 0.01);
        assert!((h.moments.rms_mm_s - 150.0 / 2f64.sqrt()).abs() < 0.5);
        // Percent per bin: the bins next to +-150 hold the most (arcsine density).
        let peak = h
            .centres()
            .zip(&h.percent)
            .max_by(|a, b| a.1.total_cmp(b.1))
            .unwrap()
            .0;
        assert!(peak.abs() >= 145.0, "{peak}");
        // The interval brackets the value and is a few percent wide for 100 s of data.
        let c = h.shares.compression;
        assert!(
            c.low <= c.percent && c.percent <= c.high && c.high - c.low < 5.0,
            "{c:?}"
        );
    }

    #[test]
    fn out_of_range_and_nan_samples() {
        let v = vec![0.0, 2.4, 2.6, -300.0, 300.0, f64::NAN];
        let h = histogram(&v, &[(0, 6)], &settings(100.0)).unwrap();
        assert_eq!(h.samples, 5);
        assert_eq!(h.percent[50], 40.0, "0 and 2.4 round into the zero bin");
        assert_eq!(h.percent[51], 20.0);
        assert_eq!((h.below_range_percent, h.above_range_percent), (20.0, 20.0));
        assert!(histogram(&[f64::NAN], &[(0, 1)], &settings(100.0)).is_none());
    }

    #[test]
    fn intervals_widen_with_less_data() {
        let rate = 500.0;
        let v: Vec<f64> = (0..50_000)
            .map(|i| 60.0 * (i as f64 * 0.013).sin() + 20.0 * (i as f64 * 0.31).cos())
            .collect();
        let long = histogram(&v, &[(0, 50_000)], &settings(rate)).unwrap();
        let short = histogram(&v, &[(0, 1_500)], &settings(rate)).unwrap();
        let width = |h: &Histogram| h.shares.compression.high - h.shares.compression.low;
        assert!(
            width(&short) > width(&long),
            "{} > {}",
            width(&short),
            width(&long)
        );
    }

    #[test]
    fn quantiles_interpolate() {
        assert_eq!(quantile(&[1.0, 2.0, 3.0, 4.0], 0.5), 2.5);
        assert_eq!(select_quantile(&mut [4.0, 1.0, 3.0, 2.0], 0.5), 2.5);
        assert_eq!(select_quantile(&mut [4.0, 1.0, 3.0, 2.0], 0.0), 1.0);
        let mut many: Vec<f64> = (0..1001).map(|i| ((i * 7919) % 1001) as f64).collect();
        assert_eq!(select_quantile(&mut many, 0.05), 50.0);
        assert_eq!(quantile(&[1.0, 2.0, 3.0, 4.0], 0.0), 1.0);
    }
}
