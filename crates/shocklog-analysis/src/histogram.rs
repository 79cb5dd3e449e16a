//! Damper velocity histograms as practitioners read them (MoTeC i2's conventions):
//! percent of time per bin over a fixed range (a bin centred on zero, samples beyond the
//! range in the end bins), compression/rebound, low/high-speed and the four-way
//! low/high-speed bump/rebound shares with block-bootstrap intervals, and the
//! distribution's mean, average bump and rebound velocity, median, percentiles and skew.

use serde::Serialize;
use shocklog_vehicle::PerAxle;

/// A share (percent of the condition's valid samples) with its bootstrap interval.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Share {
    /// The share of the condition's valid samples, percent.
    pub percent: f64,
    /// Lower end of its block-bootstrap interval, percent.
    pub low: f64,
    /// Upper end of its block-bootstrap interval, percent.
    pub high: f64,
}

/// The shares practitioners read off a damper velocity histogram, with their intervals.
/// A sample at exactly 0 is low speed but neither bump nor rebound.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Shares {
    /// Velocity > 0 (bump).
    pub compression: Share,
    /// Velocity < 0.
    pub rebound: Share,
    /// |v| <= knee (the low-speed damper range).
    pub low_speed: Share,
    /// |v| > knee (the high-speed range).
    pub high_speed: Share,
    /// 0 < v <= knee.
    pub low_speed_bump: Share,
    /// v > knee.
    pub high_speed_bump: Share,
    /// -knee <= v < 0.
    pub low_speed_rebound: Share,
    /// v < -knee.
    pub high_speed_rebound: Share,
}

/// The damper velocity distribution's location, spread and skew.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Moments {
    /// Mean damper velocity, mm/s.
    pub mean_mm_s: f64,
    /// Average bump velocity: the mean of v over the samples with v > 0, mm/s; `None`
    /// without any.
    pub mean_bump_mm_s: Option<f64>,
    /// Average rebound velocity: the mean of v over the samples with v < 0, mm/s
    /// (negative); `None` without any.
    pub mean_rebound_mm_s: Option<f64>,
    /// Median, mm/s (within a fine bin; exact beyond the histogram's range).
    pub median_mm_s: f64,
    /// 5th percentile, mm/s.
    pub p5_mm_s: f64,
    /// 95th percentile, mm/s.
    pub p95_mm_s: f64,
    /// Root mean square, mm/s.
    pub rms_mm_s: f64,
    /// Fisher-Pearson skewness g1: positive means a longer compression (bump) tail.
    pub skew: f64,
}

/// A damper velocity histogram: percent of time per bin of damper velocity (mm/s,
/// compression positive), one bin centred on zero; as MoTeC i2 does, a sample beyond the
/// range counts in the end bin on its side (and in `below_range_percent` /
/// `above_range_percent`, which say how much of the end bins lies beyond).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Histogram {
    /// Bin width, mm/s.
    pub bin_mm_s: f64,
    /// Centre of the first bin, mm/s; bins are `first_centre_mm_s + k * bin_mm_s`.
    pub first_centre_mm_s: f64,
    /// Percent of the condition's valid samples per bin (they sum to 100: the end bins
    /// hold the samples beyond the range).
    pub percent: Vec<f64>,
    /// Percent of samples below the range (faster rebound than the first bin's lower
    /// edge), counted in the first bin.
    pub below_range_percent: f64,
    /// Percent of samples above the range (faster compression than the last bin's upper
    /// edge), counted in the last bin.
    pub above_range_percent: f64,
    /// Valid samples counted.
    pub samples: usize,
    /// The time they cover, s.
    pub duration_s: f64,
    /// The damper's low/high-speed knee, mm/s.
    pub knee_mm_s: f64,
    /// Compression, rebound, low- and high-speed and four-way shares with intervals.
    pub shares: Shares,
    /// Mean, average bump and rebound velocity, median, percentiles, rms and skew.
    pub moments: Moments,
}

impl Histogram {
    /// The bin centres, mm/s, one per entry of `percent`.
    pub fn centres(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.percent.len()).map(|k| self.first_centre_mm_s + k as f64 * self.bin_mm_s)
    }
}

/// The histogram range when `[analysis]` gives none, mm/s: MoTeC i2's default, wide
/// enough for kerbs on a Formula Student car and the same for every session.
pub const DEFAULT_RANGE_MM_S: f64 = 250.0;
/// The widest configurable range, mm/s (`histogram_range_mm_s`).
pub const MAX_RANGE_MM_S: f64 = 5_000.0;
/// The low/high-speed knee of a damper neither the vehicle file nor `[analysis]` gives
/// one for, mm/s.
pub const DEFAULT_KNEE_MM_S: f64 = 50.0;

/// The histogram bins of the vehicle file's `[analysis]`, defaults resolved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bins {
    /// Display bin width, mm/s.
    pub bin_mm_s: f64,
    /// The outer bins are centred on `-range_mm_s` and `range_mm_s` (a whole number of
    /// bins each side of the one on zero); samples beyond count in them.
    pub range_mm_s: f64,
    /// Per axle, the corner and heave dampers' low/high-speed knees.
    pub knees: PerAxle<AxleKnees>,
}

/// The low/high-speed knees of an axle's dampers, mm/s: the vehicle file's
/// `knee_mm_s` of the damper, else `[analysis] knee_mm_s`, else [`DEFAULT_KNEE_MM_S`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxleKnees {
    /// The corner dampers' (left and right alike).
    pub corner_mm_s: f64,
    /// The heave damper's (the default where the axle has none).
    pub heave_mm_s: f64,
}

/// The block bootstrap behind every interval (histogram shares, damping ratios).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bootstrap {
    /// Resamples per interval.
    pub resamples: usize,
    /// Block length, s: at least the damper motion's correlation time.
    pub block_s: f64,
    /// Coverage of the intervals, e.g. 0.9.
    pub confidence: f64,
}

impl Default for Bootstrap {
    fn default() -> Self {
        Bootstrap {
            resamples: 200,
            block_s: 0.5,
            confidence: 0.9,
        }
    }
}

/// Settings of the histograms and their intervals.
#[derive(Clone, Copy, Debug)]
pub(crate) struct HistogramSettings {
    pub(crate) bin_mm_s: f64,
    pub(crate) range_mm_s: f64,
    pub(crate) knee_mm_s: f64,
    pub(crate) rate_hz: f64,
    pub(crate) bootstrap_resamples: usize,
    pub(crate) block_samples: usize,
    pub(crate) confidence: f64,
    pub(crate) seed: u64,
}

/// The histogram of the finite values of `velocities_mm_s` over the sample `runs`
/// (index ranges), or `None` without any. One pass bins (fine bins of 1/32 of a display
/// bin, fewer past 2048 bins), sums and counts per bootstrap block; the percentiles come from the fine bins,
/// so no copy of the values is sorted. (The analysis uses [`histograms_by_label`]; this
/// single histogram is the tests' reference.)
#[cfg(test)]
pub(crate) fn histogram(
    velocities_mm_s: &[f64],
    runs: &[(usize, usize)],
    s: &HistogramSettings,
) -> Option<Histogram> {
    let fine = FineBins::new(s);
    let mut acc = Accumulator::new(&fine, s);
    for &(a, b) in runs {
        for &v in &velocities_mm_s[a..b] {
            if v.is_finite() {
                acc.add(v, fine.slot(v), s.knee_mm_s);
            }
        }
    }
    acc.finish(&fine, s, || {
        runs.iter()
            .flat_map(|&(a, b)| velocities_mm_s[a..b].iter().copied())
            .filter(|v| v.is_finite())
    })
}

/// No label: the sample counts in `all` only.
pub(crate) const UNLABELLED: u8 = u8::MAX;

/// The histograms of one damper for all samples and for each label at once, in one pass:
/// `labels[i]` is sample `i`'s label (below `settings.len() - 1`, or [`UNLABELLED`]),
/// `settings[0]` is for all samples and `settings[1 + k]` for label `k`. All shares the
/// labels' bins and sums and keeps only its own bootstrap blocks. The samples of
/// `outside_all` (standing: pot noise, not damper motion) have their own histogram and
/// are not in `all`.
pub(crate) fn histograms_by_label(
    velocities_mm_s: &[f64],
    labels: &[u8],
    settings: &[HistogramSettings],
    outside_all: Option<u8>,
) -> Vec<Option<Histogram>> {
    let Some(all_settings) = settings.first() else {
        return Vec::new();
    };
    let fine = FineBins::new(all_settings);
    let knee = all_settings.knee_mm_s;
    let labelled = settings.len() - 1;
    // One per label, then one for the unlabelled samples (bins and sums only).
    let mut accs: Vec<Accumulator> = settings[1..]
        .iter()
        .chain(std::iter::once(all_settings))
        .map(|s| Accumulator::new(&fine, s))
        .collect();
    let mut all = Accumulator::new(&fine, all_settings);
    // The accumulator left out of `all` (none for an unlabelled `outside_all`).
    let outside = outside_all.map(usize::from).filter(|&k| k < labelled);
    let in_all = |label: u8| outside.is_none_or(|k| usize::from(label) != k);
    for (i, &v) in velocities_mm_s.iter().enumerate() {
        if !v.is_finite() {
            continue;
        }
        // A sample past the labels counts as unlabelled, in `all` only.
        let label = labels.get(i).copied().unwrap_or(UNLABELLED);
        let k = usize::from(label).min(labelled);
        accs[k].add(v, fine.slot(v), knee);
        if in_all(label) {
            all.add_to_block(v, knee);
        }
    }
    all.absorb(
        accs.iter()
            .enumerate()
            .filter(|(k, _)| Some(*k) != outside)
            .map(|(_, a)| a),
    );
    let values = |k: Option<usize>| {
        velocities_mm_s
            .iter()
            .enumerate()
            .filter_map(move |(i, &v)| {
                let label = labels.get(i).copied().unwrap_or(UNLABELLED);
                let wanted = match k {
                    None => in_all(label),
                    Some(k) => usize::from(label) == k,
                };
                (v.is_finite() && wanted).then_some(v)
            })
    };
    let mut out = vec![all.finish(&fine, all_settings, || values(None))];
    for (k, (acc, s)) in accs.into_iter().zip(&settings[1..]).enumerate() {
        out.push(acc.finish(&fine, s, || values(Some(k))));
    }
    out
}

/// Counts per bootstrap block: samples, then one per share in [`Shares`]' order.
const COUNTS: usize = 9;

/// What one histogram gathers in its pass.
struct Accumulator {
    fine_counts: Vec<u32>,
    blocks: Vec<[u32; COUNTS]>,
    /// The open block: samples, compression, rebound, low speed, high speed, low-speed
    /// bump, high-speed bump, low-speed rebound, high-speed rebound.
    current: [u32; COUNTS],
    block: u32,
    n: usize,
    /// Sums of v, v^2, v^3, of v over v > 0 and of v over v < 0.
    sums: [f64; 5],
}

impl Accumulator {
    fn new(fine: &FineBins, s: &HistogramSettings) -> Accumulator {
        Accumulator {
            fine_counts: vec![0; fine.slots()],
            blocks: Vec::new(),
            current: [0; COUNTS],
            block: u32::try_from(s.block_samples.max(1)).unwrap_or(u32::MAX),
            n: 0,
            sums: [0.0; 5],
        }
    }

    #[inline(always)]
    fn add(&mut self, v: f64, slot: usize, knee: f64) {
        self.fine_counts[slot] += 1;
        self.add_to_block(v, knee);
        self.n += 1;
        self.sums[0] += v;
        self.sums[1] += v * v;
        self.sums[2] += v * v * v;
        self.sums[3] += v.max(0.0);
        self.sums[4] += v.min(0.0);
    }

    #[inline(always)]
    fn add_to_block(&mut self, v: f64, knee: f64) {
        let c = &mut self.current;
        let (bump, rebound, low) = (v > 0.0, v < 0.0, v.abs() <= knee);
        c[0] += 1;
        c[1] += u32::from(bump);
        c[2] += u32::from(rebound);
        c[3] += u32::from(low);
        c[4] += u32::from(!low);
        c[5] += u32::from(bump && low);
        c[6] += u32::from(bump && !low);
        c[7] += u32::from(rebound && low);
        c[8] += u32::from(rebound && !low);
        if c[0] == self.block {
            self.blocks.push(*c);
            *c = [0; COUNTS];
        }
    }

    /// Takes the bins and sums of `parts` (which together hold this one's samples).
    fn absorb<'a>(&mut self, parts: impl IntoIterator<Item = &'a Accumulator>) {
        for part in parts {
            for (a, b) in self.fine_counts.iter_mut().zip(&part.fine_counts) {
                *a += b;
            }
            self.n += part.n;
            for (a, b) in self.sums.iter_mut().zip(part.sums) {
                *a += b;
            }
        }
    }

    fn finish<I: Iterator<Item = f64>>(
        mut self,
        fine: &FineBins,
        s: &HistogramSettings,
        values: impl Fn() -> I,
    ) -> Option<Histogram> {
        if self.current[0] > 0 {
            self.blocks.push(self.current);
        }
        if self.n == 0 {
            return None;
        }
        let fine_counts = &self.fine_counts;
        let last = fine_counts.len() - 1;
        let (below, above) = (fine_counts[0], fine_counts[last]);
        let mut counts = vec![0u64; fine.half_bins * 2 + 1];
        for (slot, &c) in fine_counts.iter().enumerate().take(last).skip(1) {
            counts[(slot - 1) / fine.per_bin] += u64::from(c);
        }
        // Beyond the range: in the end bins, as MoTeC i2 counts them.
        let end = counts.len() - 1;
        counts[0] += u64::from(below);
        counts[end] += u64::from(above);
        let total = self.n as f64;
        let percent = counts.iter().map(|&c| 100.0 * c as f64 / total).collect();
        let [sum, sum_sq, sum_cube, sum_bump, sum_rebound] = self.sums;
        let mean = sum / total;
        let m2 = (sum_sq / total - mean * mean).max(0.0);
        let m3 = sum_cube / total - 3.0 * mean * sum_sq / total + 2.0 * mean.powi(3);
        let [median, p5, p95] = fine.quantiles(fine_counts, values, [0.5, 0.05, 0.95]);
        let totals = self.blocks.iter().fold([0u64; COUNTS], |mut acc, b| {
            for (a, &c) in acc.iter_mut().zip(b) {
                *a += u64::from(c);
            }
            acc
        });
        Some(Histogram {
            bin_mm_s: s.bin_mm_s,
            first_centre_mm_s: -(fine.half_bins as f64) * s.bin_mm_s,
            percent,
            below_range_percent: 100.0 * f64::from(below) / total,
            above_range_percent: 100.0 * f64::from(above) / total,
            samples: self.n,
            duration_s: total / s.rate_hz,
            knee_mm_s: s.knee_mm_s,
            shares: shares(&self.blocks, totals, s),
            moments: Moments {
                mean_mm_s: mean,
                mean_bump_mm_s: (totals[1] > 0).then(|| sum_bump / totals[1] as f64),
                mean_rebound_mm_s: (totals[2] > 0).then(|| sum_rebound / totals[2] as f64),
                median_mm_s: median,
                p5_mm_s: p5,
                p95_mm_s: p95,
                rms_mm_s: (sum_sq / total).sqrt(),
                skew: if m2 > 0.0 { m3 / m2.powf(1.5) } else { 0.0 },
            },
        })
    }
}

/// Fine bins: each display bin split in `per_bin`, plus one slot below the
/// range and one above. They give the display counts and the percentiles.
struct FineBins {
    /// Display bins each side of the one on zero (`K`: bins centred on `k * bin`,
    /// `-K..=K`, each the half-open `[(k - 1/2) bin, (k + 1/2) bin)`).
    half_bins: usize,
    /// Lower edge of the range, mm/s.
    low: f64,
    /// Slots per mm/s.
    scale: f64,
    /// Fine bins per display bin: 32, fewer past 2048 display bins (at most 65 536 slots).
    per_bin: usize,
    inside: usize,
}

impl FineBins {
    fn new(s: &HistogramSettings) -> FineBins {
        let (half_bins, bin) = ((s.range_mm_s / s.bin_mm_s).round() as usize, s.bin_mm_s);
        let per_bin = (65_536 / (2 * half_bins + 1)).clamp(1, 32);
        FineBins {
            half_bins,
            low: -(half_bins as f64 + 0.5) * bin,
            scale: per_bin as f64 / bin,
            per_bin,
            inside: (2 * half_bins + 1) * per_bin,
        }
    }

    fn slots(&self) -> usize {
        self.inside + 2
    }

    /// Slot 0 below the range, `slots() - 1` above; monotone in `v`.
    #[inline]
    fn slot(&self, v: f64) -> usize {
        let x = (v - self.low) * self.scale;
        if x < 0.0 {
            0
        } else if x >= self.inside as f64 {
            self.inside + 1
        } else {
            1 + x as usize
        }
    }

    /// Quantiles (linear between order statistics, as [`select_quantile`]) from the
    /// counts: an order statistic inside the range is placed within its fine bin as if
    /// the bin's values were evenly spread (within one fine bin, 0.16 mm/s by
    /// default); one beyond the range is found exactly, by one more pass keeping the
    /// values beyond it.
    fn quantiles<I: Iterator<Item = f64>>(
        &self,
        counts: &[u32],
        values: impl Fn() -> I,
        qs: [f64; 3],
    ) -> [f64; 3] {
        let n: u64 = counts.iter().map(|&c| u64::from(c)).sum();
        let ranks = qs.map(|q| {
            let position = q.clamp(0.0, 1.0) * (n - 1) as f64;
            let lo = position.floor() as u64;
            (lo, (lo + 1).min(n - 1), position - lo as f64)
        });
        // The slot of a rank and the rank of the slot's first value, from the counts
        // before each slot.
        let mut before: Vec<u64> = Vec::with_capacity(counts.len());
        let mut total = 0u64;
        for &c in counts {
            before.push(total);
            total += u64::from(c);
        }
        let locate = |rank: u64| -> (usize, u64) {
            let slot = before.partition_point(|&b| b <= rank).saturating_sub(1);
            (slot, before[slot])
        };
        let last = counts.len() - 1;
        let beyond = ranks
            .iter()
            .flat_map(|&(lo, hi, _)| [lo, hi])
            .any(|rank| matches!(locate(rank).0, 0) || locate(rank).0 == last);
        // Beyond the range: the values there, sorted (rarely needed, and few).
        let (mut below, mut above) = (Vec::new(), Vec::new());
        if beyond {
            for v in values() {
                match self.slot(v) {
                    0 => below.push(v),
                    slot if slot == last => above.push(v),
                    _ => {}
                }
            }
            below.sort_unstable_by(f64::total_cmp);
            above.sort_unstable_by(f64::total_cmp);
        }
        let width = 1.0 / self.scale;
        let order_statistic = |rank: u64| -> f64 {
            let (slot, first) = locate(rank);
            let k = (rank - first) as usize;
            match slot {
                0 => below.get(k).copied().unwrap_or(f64::NAN),
                slot if slot == last => above.get(k).copied().unwrap_or(f64::NAN),
                slot => {
                    let c = f64::from(counts[slot]);
                    self.low + ((slot - 1) as f64 + (k as f64 + 0.5) / c) * width
                }
            }
        };
        ranks.map(|(lo, hi, fraction)| {
            let low = order_statistic(lo);
            if fraction > 0.0 {
                low + (order_statistic(hi) - low) * fraction
            } else {
                low
            }
        })
    }
}

/// The same linear-interpolated quantile as [`quantile`], by selection instead of a full
/// sort (values are reordered): the tests' reference for the percentiles, and the dyno
/// plot's measured velocity range (`traces`).
pub(crate) fn select_quantile(values: &mut [f64], q: f64) -> f64 {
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
pub(crate) fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let position = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (lo, hi) = (position.floor() as usize, position.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (position - lo as f64)
}

/// splitmix64: the bootstrap's deterministic random numbers.
pub(crate) struct SplitMix(pub(crate) u64);

impl SplitMix {
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (n > 0), by a widening multiply rather than a division (the
    /// bootstraps draw millions; the bias is below n / 2^64).
    #[inline]
    pub(crate) fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }
}

/// The eight shares with their block-bootstrap intervals: the blocks (of
/// `block_samples` consecutive values, the last one shorter) drawn with replacement
/// `bootstrap_resamples` times, each draw giving all eight shares at once.
fn shares(blocks: &[[u32; COUNTS]], totals: [u64; COUNTS], s: &HistogramSettings) -> Shares {
    let mut rng = SplitMix(s.seed);
    let mut draws: [Vec<f64>; COUNTS - 1] = Default::default();
    if blocks.len() > 1 {
        for _ in 0..s.bootstrap_resamples {
            let mut sums = [0u64; COUNTS];
            for _ in 0..blocks.len() {
                let block = &blocks[rng.below(blocks.len())];
                for (sum, &c) in sums.iter_mut().zip(block) {
                    *sum += u64::from(c);
                }
            }
            for (k, draw) in draws.iter_mut().enumerate() {
                draw.push(100.0 * sums[k + 1] as f64 / sums[0].max(1) as f64);
            }
        }
    }
    let tail = (1.0 - s.confidence) / 2.0;
    let [compression, rebound, low_speed, high_speed, low_speed_bump, high_speed_bump, low_speed_rebound, high_speed_rebound] =
        std::array::from_fn(|k| {
            let percent = 100.0 * totals[k + 1] as f64 / totals[0].max(1) as f64;
            let draw = &mut draws[k];
            if draw.is_empty() {
                return Share {
                    percent,
                    low: percent,
                    high: percent,
                };
            }
            draw.sort_by(f64::total_cmp);
            Share {
                percent,
                low: quantile(draw, tail),
                high: quantile(draw, 1.0 - tail),
            }
        });
    Shares {
        compression,
        rebound,
        low_speed,
        high_speed,
        low_speed_bump,
        high_speed_bump,
        low_speed_rebound,
        high_speed_rebound,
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
    fn the_label_outside_all_keeps_its_own_histogram_and_is_not_in_all() {
        // 1000 standing samples of noise (label 0), 2000 of motion (label 1), 500
        // unlabelled of motion.
        let velocities: Vec<f64> = (0..3500)
            .map(|i| {
                if i < 1000 {
                    0.5 * ((i % 7) as f64 - 3.0)
                } else {
                    80.0 * (i as f64 * 0.05).sin()
                }
            })
            .collect();
        let labels: Vec<u8> = (0..3500)
            .map(|i| match i {
                0..1000 => 0,
                1000..3000 => 1,
                _ => UNLABELLED,
            })
            .collect();
        let s = [settings(500.0), settings(500.0), settings(500.0)];
        let out = histograms_by_label(&velocities, &labels, &s, Some(0));
        let (all, standing) = (out[0].as_ref().unwrap(), out[1].as_ref().unwrap());
        assert_eq!(all.samples, 2500);
        assert_eq!(standing.samples, 1000);
        let moving = histograms_by_label(&velocities[1000..], &labels[1000..], &s, None);
        let moving_all = moving[0].as_ref().unwrap();
        assert_eq!(all.percent, moving_all.percent);
        assert!((all.moments.rms_mm_s - moving_all.moments.rms_mm_s).abs() < 1e-9);
        assert_eq!(all.moments.p95_mm_s, moving_all.moments.p95_mm_s);
        // Without a label left out, every sample is in `all`.
        let every = histograms_by_label(&velocities, &labels, &s, None);
        assert_eq!(every[0].as_ref().unwrap().samples, 3500);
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
    fn the_zero_bin_is_centred_and_samples_beyond_the_range_clamp_into_the_end_bins() {
        // Bins of 5 mm/s centred on -250, -245, .., 250: edges at +-2.5, +-7.5, ..,
        // +-252.5, each bin [c - 2.5, c + 2.5).
        let v = vec![
            0.0,
            2.4,
            -2.5, // the zero bin (index 50)
            2.6,
            2.5,   // the next (52.5 is not reached: index 51)
            -2.6,  // index 49
            252.4, // inside the last bin
            252.5,
            300.0,
            1.0e6,  // beyond: clamped into the last bin
            -252.6, // beyond: clamped into the first bin
            f64::NAN,
        ];
        let h = histogram(&v, &[(0, v.len())], &settings(100.0)).unwrap();
        assert_eq!(h.samples, 11);
        assert_eq!(h.percent.len(), 101);
        assert_eq!((h.first_centre_mm_s, h.bin_mm_s), (-250.0, 5.0));
        let pct = |n: f64| 100.0 * n / 11.0;
        assert_eq!(h.percent[50], pct(3.0));
        assert_eq!(h.percent[51], pct(2.0));
        assert_eq!(h.percent[49], pct(1.0));
        assert_eq!(h.percent[100], pct(4.0), "252.4 and the three beyond");
        assert_eq!(h.percent[0], pct(1.0));
        assert!((h.percent.iter().sum::<f64>() - 100.0).abs() < 1e-9);
        // The share beyond the range is kept apart too.
        assert_eq!(h.above_range_percent, pct(3.0));
        assert_eq!(h.below_range_percent, pct(1.0));
        assert!(histogram(&[f64::NAN], &[(0, 1)], &settings(100.0)).is_none());
    }

    #[test]
    fn four_way_shares_and_average_bump_and_rebound_velocity_by_hand() {
        // Knee 50 mm/s. Bump (v > 0): 10, 60, 50, 120, 30: 5 of 10, mean 270 / 5 = 54.
        // Rebound: -20, -80, -50, -5: 4 of 10, mean -155 / 4 = -38.75. 0 is neither.
        // Low-speed bump 10, 50, 30; high-speed bump 60, 120; low-speed rebound -20,
        // -50, -5; high-speed rebound -80.
        let v = [
            10.0, 60.0, -20.0, -80.0, 0.0, 50.0, -50.0, 120.0, -5.0, 30.0,
        ];
        let s = HistogramSettings {
            knee_mm_s: 50.0,
            ..settings(100.0)
        };
        let h = histogram(&v, &[(0, v.len())], &s).unwrap();
        let sh = &h.shares;
        let percent = |x: &Share| x.percent;
        assert_eq!(
            [
                percent(&sh.low_speed_bump),
                percent(&sh.high_speed_bump),
                percent(&sh.low_speed_rebound),
                percent(&sh.high_speed_rebound),
            ],
            [30.0, 20.0, 30.0, 10.0]
        );
        assert_eq!(
            [
                percent(&sh.compression),
                percent(&sh.rebound),
                percent(&sh.low_speed),
                percent(&sh.high_speed)
            ],
            [50.0, 40.0, 70.0, 30.0]
        );
        // One bootstrap block (50 samples): the interval is the value.
        assert_eq!(
            sh.high_speed_bump,
            Share {
                percent: 20.0,
                low: 20.0,
                high: 20.0
            }
        );
        assert_eq!(h.moments.mean_bump_mm_s, Some(54.0));
        assert_eq!(h.moments.mean_rebound_mm_s, Some(-38.75));
        assert_eq!(h.knee_mm_s, 50.0);
        // Only bump: no average rebound velocity.
        let h = histogram(&v[..2], &[(0, 2)], &s).unwrap();
        assert_eq!(h.moments.mean_bump_mm_s, Some(35.0));
        assert_eq!(h.moments.mean_rebound_mm_s, None);
        // A knee of 100 moves 60 to low-speed bump and -80 to low-speed rebound.
        let h = histogram(&v, &[(0, v.len())], &settings(100.0)).unwrap();
        assert_eq!(h.shares.low_speed_bump.percent, 40.0);
        assert_eq!(h.shares.high_speed_rebound.percent, 0.0);
    }

    #[test]
    fn the_four_way_intervals_bracket_their_shares_and_all_matches_the_labels() {
        let rate = 500.0;
        let v: Vec<f64> = (0..20_000)
            .map(|i| 70.0 * (i as f64 * 0.021).sin() + 25.0 * (i as f64 * 0.37).cos() + 5.0)
            .collect();
        let h = histogram(&v, &[(0, v.len())], &settings(rate)).unwrap();
        let s = &h.shares;
        let four = [
            s.low_speed_bump,
            s.high_speed_bump,
            s.low_speed_rebound,
            s.high_speed_rebound,
        ];
        for share in four {
            assert!(
                share.low <= share.percent && share.percent <= share.high,
                "{share:?}"
            );
        }
        assert!((four.iter().map(|x| x.percent).sum::<f64>() - 100.0).abs() < 1e-9);
        assert!(
            (s.low_speed_bump.percent + s.high_speed_bump.percent - s.compression.percent).abs()
                < 1e-9
        );
        // `all` of two labels equals the single histogram: four-way shares and averages.
        let labels: Vec<u8> = (0..v.len()).map(|i| u8::from(i >= 7_000)).collect();
        let st = [settings(rate), settings(rate), settings(rate)];
        let out = histograms_by_label(&v, &labels, &st, None);
        let all = out[0].as_ref().unwrap();
        assert_eq!(
            all.shares.high_speed_rebound.percent,
            s.high_speed_rebound.percent
        );
        let (a, b) = (
            all.moments.mean_bump_mm_s.unwrap(),
            h.moments.mean_bump_mm_s.unwrap(),
        );
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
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
    fn percentiles_are_within_a_fine_bin_and_exact_beyond_the_range() {
        // A permutation of -150..250 mm/s in steps of 0.02.
        let v: Vec<f64> = (0..20_001)
            .map(|i| ((i * 7919) % 20_001) as f64 * 0.02 - 150.0)
            .collect();
        let h = histogram(&v, &[(0, v.len())], &settings(1000.0)).unwrap();
        let mut copy = v.clone();
        for (q, got) in [
            (0.5, h.moments.median_mm_s),
            (0.05, h.moments.p5_mm_s),
            (0.95, h.moments.p95_mm_s),
        ] {
            let want = select_quantile(&mut copy, q);
            assert!((got - want).abs() <= 5.0 / 32.0, "{q}: {got} vs {want}");
        }
        assert!((h.moments.median_mm_s - 50.0).abs() < 0.1);
        // 9 % of the samples beyond the range: p95 lies among them and is exact.
        let mut tail: Vec<f64> = (0..1000).map(|i| i as f64 * 0.1).collect();
        tail.extend((0..100).map(|i| 300.0 + i as f64));
        let h = histogram(&tail, &[(0, tail.len())], &settings(1000.0)).unwrap();
        assert_eq!(h.moments.p95_mm_s, select_quantile(&mut tail.clone(), 0.95));
        assert!((h.moments.p95_mm_s - 344.05).abs() < 1e-9);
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
