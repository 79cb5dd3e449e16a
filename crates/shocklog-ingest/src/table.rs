//! The signal table every reader feeds: per signal its name (`MESSAGE.SIGNAL` for CAN,
//! `topic.field` for JSON channels, the column for CSV), unit, and columns of time and
//! value. Stored per signal, so decoding appends to two vectors and nothing is copied;
//! the binary builds polars tables from it where it writes CSV or Parquet.

/// One signal's samples in the log's own clock.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SignalData {
    /// `MESSAGE.SIGNAL` for CAN, `topic.field` for JSON channels, the column for CSV.
    pub name: String,
    /// Physical unit as the source writes it (`mm`, `m/s^2`; may be empty).
    pub unit: String,
    /// Timestamps in nanoseconds, as the log has them (not shifted).
    pub time_ns: Vec<i64>,
    /// Physical values, one per timestamp.
    pub values: Vec<f64>,
    /// Value table (raw value -> label), where the source has one.
    pub labels: Vec<(i64, String)>,
}

impl SignalData {
    /// A signal with no samples yet.
    pub fn new(name: impl Into<String>, unit: impl Into<String>) -> SignalData {
        SignalData {
            name: name.into(),
            unit: unit.into(),
            ..SignalData::default()
        }
    }

    /// Appends a sample at `time_ns`.
    #[inline]
    pub fn push(&mut self, time_ns: i64, value: f64) {
        self.time_ns.push(time_ns);
        self.values.push(value);
    }

    /// Samples held.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether it has no samples.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Mean sample rate over the span, Hz (0 with fewer than two samples).
    pub fn rate_hz(&self) -> f64 {
        match (self.time_ns.first(), self.time_ns.last()) {
            (Some(&first), Some(&last)) if last > first && self.len() > 1 => {
                (self.len() - 1) as f64 / (span_ns(first, last) * 1e-9)
            }
            _ => 0.0,
        }
    }

    /// Smallest and largest finite value.
    pub fn min_max(&self) -> Option<(f64, f64)> {
        self.values
            .iter()
            .filter(|v| v.is_finite())
            .fold(None, |acc, &v| match acc {
                None => Some((v, v)),
                Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
            })
    }
}

/// All signals of one session.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SignalTable {
    /// The signals, in the order their source declares them.
    pub signals: Vec<SignalData>,
}

impl SignalTable {
    /// The signal named `name`, if any.
    pub fn get(&self, name: &str) -> Option<&SignalData> {
        self.signals.iter().find(|s| s.name == name)
    }

    /// Total samples.
    pub fn sample_count(&self) -> usize {
        self.signals.iter().map(SignalData::len).sum()
    }

    /// Signals that have samples.
    pub fn non_empty(&self) -> impl Iterator<Item = &SignalData> {
        self.signals.iter().filter(|s| !s.is_empty())
    }

    /// First and last timestamp over all signals, ns.
    pub fn span_ns(&self) -> Option<(i64, i64)> {
        let first = self.non_empty().filter_map(|s| s.time_ns.first()).min()?;
        let last = self.non_empty().filter_map(|s| s.time_ns.last()).max()?;
        Some((*first, *last))
    }

    /// Visits every sample in time order (ties in signal order): a k-way merge over the
    /// per-signal columns, which are each in log order.
    fn for_each_in_time_order<'a>(&'a self, mut visit: impl FnMut(&'a SignalData, i64, f64)) {
        use std::cmp::Reverse;
        use std::collections::BinaryHeap;
        let mut heads: BinaryHeap<Reverse<(i64, usize, usize)>> = self
            .signals
            .iter()
            .enumerate()
            .filter(|(_, s)| !s.is_empty())
            .map(|(i, s)| Reverse((s.time_ns[0], i, 0)))
            .collect();
        while let Some(Reverse((time, signal, at))) = heads.pop() {
            let data = &self.signals[signal];
            visit(data, time, data.values[at]);
            if let Some(&next) = data.time_ns.get(at + 1) {
                heads.push(Reverse((next, signal, at + 1)));
            }
        }
    }

    /// The long form in time order, in batches of at most `batch_rows` rows (times in
    /// ns, signal names, values), so exports of large sessions hold one batch at a time.
    pub fn long_batches<E>(
        &self,
        batch_rows: usize,
        mut sink: impl FnMut(&[i64], &[&str], &[f64]) -> Result<(), E>,
    ) -> Result<(), E> {
        let batch_rows = batch_rows.max(1);
        let capacity = batch_rows.min(self.sample_count());
        let mut times = Vec::with_capacity(capacity);
        let mut names: Vec<&str> = Vec::with_capacity(capacity);
        let mut values = Vec::with_capacity(capacity);
        let mut result = Ok(());
        self.for_each_in_time_order(|data, time, value| {
            if result.is_err() {
                return;
            }
            times.push(time);
            names.push(&data.name);
            values.push(value);
            if times.len() == batch_rows {
                result = sink(&times, &names, &values);
                times.clear();
                names.clear();
                values.clear();
            }
        });
        result?;
        if !times.is_empty() || self.sample_count() == 0 {
            sink(&times, &names, &values)?;
        }
        Ok(())
    }

    /// The uniform clock at `rate_hz` from the first to the last sample, for a wide
    /// table; refused when the grid would be far longer than the samples (a timestamp
    /// jump, not a session).
    pub fn wide_grid(&self, rate_hz: f64) -> Result<Vec<i64>, String> {
        let Some((first, last)) = self.span_ns() else {
            return Ok(Vec::new());
        };
        let step_ns = 1e9 / rate_hz;
        let span = (last as f64 - first as f64) / step_ns;
        let limit = (self.sample_count() as f64 * 10.0).max(1e6);
        if span.is_nan() || span > limit {
            return Err(format!("resampling at {rate_hz} Hz over {:.0} s would make {span:.0} rows for {} samples: the timestamps jump; export the long form instead", (last as f64 - first as f64) * 1e-9, self.sample_count()));
        }
        let count = span.floor() as usize + 1;
        Ok((0..count)
            .map(|i| first + (i as f64 * step_ns).round() as i64)
            .collect())
    }
}

/// Nanoseconds from `first` to `last`, widened: any two i64 times differ by an i128.
pub fn span_ns(first: i64, last: i64) -> f64 {
    (i128::from(last) - i128::from(first)) as f64
}

/// Exact decimal seconds of a nanosecond timestamp.
pub fn format_seconds(time_ns: i64) -> String {
    let sign = if time_ns < 0 { "-" } else { "" };
    let magnitude = time_ns.unsigned_abs();
    let (whole, nanos) = (magnitude / 1_000_000_000, magnitude % 1_000_000_000);
    if nanos % 1000 == 0 {
        format!("{sign}{whole}.{:06}", nanos / 1000)
    } else {
        format!("{sign}{whole}.{nanos:09}")
    }
}

/// Median interval between samples, ns (0 for fewer than two samples).
pub fn median_interval_ns(time_ns: &[i64]) -> i64 {
    median_interval_sampled(time_ns, 1 << 16)
}

/// [`median_interval_ns`] of at most `most` intervals: past that, runs of 64 consecutive
/// intervals starting at pseudo-random places (a fixed seed: repeatable), so that no
/// periodic jitter lines up with the picks and memory is read in runs, not scattered.
/// The median of a logger's intervals is set by its rate; a full copy of a 30-minute
/// 1 kHz channel's intervals would cost 14 MB and a selection per call.
pub fn median_interval_sampled(time_ns: &[i64], most: usize) -> i64 {
    const RUN: usize = 64;
    let count = time_ns.len().saturating_sub(1);
    let interval = |k: usize| time_ns[k + 1].saturating_sub(time_ns[k]);
    let mut intervals: Vec<i64> = if count <= most.max(RUN) {
        (0..count).map(interval).filter(|&d| d > 0).collect()
    } else {
        let starts = count - RUN + 1;
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut picks = Vec::with_capacity(most);
        for _ in 0..most.div_ceil(RUN) {
            // xorshift64*, then a multiply-shift into 0..starts.
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            let r = state.wrapping_mul(0x2545_F491_4F6C_DD1D);
            let start = ((u128::from(r) * starts as u128) >> 64) as usize;
            picks.extend((start..start + RUN).map(interval).filter(|&d| d > 0));
        }
        picks
    };
    if intervals.is_empty() {
        return 0;
    }
    let middle = intervals.len() / 2;
    *intervals.select_nth_unstable(middle).1
}

/// Linear interpolation of (time, value) at `grid` times; `None` outside the samples and
/// inside gaps longer than five median intervals.
pub fn resample_linear(time_ns: &[i64], values: &[f64], grid: &[i64]) -> Vec<Option<f64>> {
    let max_gap = median_interval_ns(time_ns).saturating_mul(5);
    let mut out = Vec::with_capacity(grid.len());
    resample_each(time_ns, values, grid.iter().copied(), max_gap, |v| {
        out.push(v)
    });
    out
}

/// [`resample_linear`] as plain values, NaN where it gives `None`, with the gap limit
/// given (the caller has the median interval already). A NaN sample makes the grid
/// points between its neighbours NaN, since every interpolation touching it is NaN.
pub fn resample_nan(
    time_ns: &[i64],
    values: &[f64],
    grid: impl IntoIterator<Item = i64>,
    max_gap_ns: i64,
    out: &mut Vec<f64>,
) {
    resample_each(time_ns, values, grid, max_gap_ns, |v| {
        out.push(v.unwrap_or(f64::NAN))
    });
}

fn resample_each(
    time_ns: &[i64],
    values: &[f64],
    grid: impl IntoIterator<Item = i64>,
    max_gap: i64,
    mut emit: impl FnMut(Option<f64>),
) {
    let n = time_ns.len().min(values.len());
    let mut i = 0;
    for t in grid {
        while i + 1 < n && time_ns[i + 1] < t {
            i += 1;
        }
        // Now `t <= time_ns[i + 1]`, and `time_ns[i] < t` unless `t` is at or before the
        // first sample.
        let value = if i + 1 < n {
            let (t0, t1) = (time_ns[i], time_ns[i + 1]);
            if t0 == t {
                Some(values[i])
            } else if t1 == t {
                Some(values[i + 1])
            } else if t < t0 || (t1.saturating_sub(t0) > max_gap && max_gap > 0) {
                None
            } else {
                let f = span_ns(t0, t) / span_ns(t0, t1);
                Some(values[i] + f * (values[i + 1] - values[i]))
            }
        } else if n > 0 && time_ns[i] == t {
            Some(values[i])
        } else {
            None
        };
        emit(value);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> SignalTable {
        let mut a = SignalData::new("M.A", "mm");
        let mut b = SignalData::new("M.B", "");
        for i in 0..5 {
            a.push(i * 10_000_000, i as f64);
            b.push(i * 10_000_000 + 5_000_000, 10.0 * i as f64);
        }
        SignalTable {
            signals: vec![a, b],
        }
    }

    #[test]
    fn batches_split_the_long_form() {
        let mut heights = Vec::new();
        table()
            .long_batches(4, |times, _, _| {
                heights.push(times.len());
                Ok::<(), ()>(())
            })
            .unwrap();
        assert_eq!(heights, vec![4, 4, 2]);
    }

    #[test]
    fn wide_grid_spans_the_samples_and_refuses_jumps() {
        assert_eq!(table().wide_grid(200.0).unwrap().len(), 10);
        let mut jump = table();
        jump.signals[0].push(1_000_000_000_000_000, 1.0);
        assert!(jump
            .wide_grid(1000.0)
            .unwrap_err()
            .contains("timestamps jump"));
    }

    #[test]
    fn resampling_leaves_gaps_empty() {
        let mut gappy = SignalData::new("G", "");
        for t in [0, 10, 20, 30, 200, 210] {
            gappy.push(t * 1_000_000, 1.0);
        }
        let grid: Vec<i64> = (0..22).map(|i| i * 10_000_000).collect();
        let resampled = resample_linear(&gappy.time_ns, &gappy.values, &grid);
        assert_eq!(resampled[3], Some(1.0));
        assert_eq!(resampled[10], None, "inside a 170 ms gap of a 10 ms signal");
        assert_eq!(resampled[20], Some(1.0));
    }

    #[test]
    fn seconds_print_exactly() {
        assert_eq!(
            format_seconds(1_765_432_100_001_000_000),
            "1765432100.001000"
        );
        assert_eq!(
            format_seconds(1_765_432_100_000_000_123),
            "1765432100.000000123"
        );
        assert_eq!(format_seconds(-1_500_000), "-0.001500");
    }

    #[test]
    fn the_median_interval_of_a_long_channel_does_not_lock_onto_periodic_jitter() {
        // 2 million samples at 1 ms with every 28th interval 10 ms (a logger flushing):
        // evenly strided picks every 28th interval would all land on the 10 ms ones.
        let mut t = 0i64;
        let times: Vec<i64> = (0..2_000_000)
            .map(|k| {
                t += if k % 28 == 0 { 10_000_000 } else { 1_000_000 };
                t
            })
            .collect();
        assert_eq!(median_interval_ns(&times), 1_000_000);
        assert_eq!(median_interval_sampled(&times[..1000], 64), 1_000_000);
    }

    #[test]
    fn times_at_the_ends_of_i64_overflow_nothing() {
        let mut s = SignalData::new("S", "");
        s.push(i64::MIN, 1.0);
        s.push(i64::MAX, 2.0);
        assert!(s.rate_hz() > 0.0);
        assert_eq!(median_interval_ns(&s.time_ns), i64::MAX);
        let resampled = resample_linear(&s.time_ns, &s.values, &[0]);
        assert!((resampled[0].unwrap() - 1.5).abs() < 1e-9);
        let mut id = crate::IdStats::default();
        for t in [i64::MIN, i64::MAX, i64::MIN] {
            id.record(t);
        }
        assert_eq!(id.count, 3);
    }

    #[test]
    fn rates_and_ranges() {
        let t = table();
        assert!((t.signals[0].rate_hz() - 100.0).abs() < 1e-9);
        assert_eq!(t.signals[1].min_max(), Some((0.0, 40.0)));
    }
}
