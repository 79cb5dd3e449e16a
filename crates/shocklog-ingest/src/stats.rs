//! What reading a log found, good and bad: the counts every reader keeps, per-ID frame
//! statistics, and the format-specific stats (MCAP, CSV) in one place at the end.

use crate::blf::BlfStats;
use crate::csv::CsvStats;
use crate::format::LogFormat;
use crate::lines::MAX_LINE_BYTES;
use crate::mcap::McapStats;
use crate::mdf4::Mdf4Stats;
use crate::motec::LdStats;
use crate::table::{span_ns, SignalTable};
use std::collections::BTreeMap;

/// How many examples of each kind of trouble (malformed lines, gaps, bad cells, bad
/// payloads) are kept: enough to find them in the file, few enough to print.
pub(crate) const EXAMPLES: usize = 10;
/// Above this share of frames missing from an ID's period, the analysis warns.
pub const MISSING_WARN_SHARE: f64 = 0.001;

/// Frame statistics of one CAN ID: count, time span, gaps.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct IdStats {
    /// Frames with this ID.
    pub count: u64,
    /// Timestamp of the first frame, ns (the log's clock).
    pub first_ns: i64,
    /// Timestamp of the last frame, ns.
    pub last_ns: i64,
    /// Intervals longer than five times the running mean interval (and over 1 ms).
    pub gaps: u64,
    /// The longest of those gaps, ns.
    pub longest_gap_ns: i64,
    /// The first gaps: (start ns, length ns).
    pub gap_examples: Vec<(i64, i64)>,
    /// Whether the DBC decoded this ID.
    pub decoded: bool,
    /// The DBC's name of the message, where known.
    pub name: Option<String>,
    /// The expected period: the median interval between frames (each interval counted
    /// whole, gaps included), refined to the mean of the intervals within a quarter of
    /// it, ns; `None` with fewer than [`MIN_PERIOD_INTERVALS`] intervals, or unless more
    /// than half the intervals lie within a quarter of it and cover at least a tenth of
    /// the span (bursts of frames and event messages have no period: no missing frames).
    pub expected_period_ns: Option<f64>,
    /// Frames missing from the expected period: every interval `I` counts
    /// `round(I / period) - 1` (timestamp jitter under half a period counts nothing).
    pub missing_frames: u64,
    #[serde(skip)]
    mean_interval_ns: f64,
    #[serde(skip)]
    intervals: u64,
    /// Intervals by log2 bin ([`BINS_PER_OCTAVE`] to the octave): (count, sum ns). The
    /// sums are exact integers, so chunks read apart add up to the same bins.
    #[serde(skip)]
    interval_bins: BTreeMap<i32, (u64, i128)>,
    /// Intervals far over the running mean (long gaps), exactly, up to [`MAX_LONG_GAPS`].
    #[serde(skip)]
    long_intervals_ns: Vec<i64>,
}

/// The log2 bin of a positive interval, by its definition.
fn log_bin(interval_ns: i64) -> i32 {
    ((interval_ns as f64).log2() * BINS_PER_OCTAVE).round() as i32
}

/// The mantissas (in `[1, 2)`) where the bin steps up within an octave: bin `k` of the
/// octave starts at `2^((k - 1/2) / B)`, for `k` = 1 to [`BINS_PER_OCTAVE`].
static BIN_STEPS: std::sync::LazyLock<[f64; 128]> = std::sync::LazyLock::new(|| {
    std::array::from_fn(|k| ((k as f64 + 0.5) / BINS_PER_OCTAVE).exp2())
});

/// [`log_bin`] without a logarithm (which cost a tenth of reading a frame on a bus whose
/// intervals jitter): the f64's exponent is the octave, a search of [`BIN_STEPS`] the
/// bin within it. A mantissa within 1e-12 of a step, where the logarithm's own rounding
/// could decide, is handed to [`log_bin`], so the two agree on every interval.
fn fast_bin(interval_ns: i64) -> i32 {
    let x = interval_ns as f64;
    let bits = x.to_bits();
    let octave = ((bits >> 52) & 0x7ff) as i32 - 1023;
    let mantissa = f64::from_bits((bits & ((1u64 << 52) - 1)) | (1023u64 << 52));
    let steps = &*BIN_STEPS;
    let k = steps.partition_point(|&step| step <= mantissa);
    let near = |i: usize| {
        steps
            .get(i)
            .is_some_and(|&step| (mantissa - step).abs() < 1e-12)
    };
    if !(1..=0x7fe).contains(&((bits >> 52) & 0x7ff)) || near(k) || (k > 0 && near(k - 1)) {
        return log_bin(interval_ns);
    }
    octave * BINS_PER_OCTAVE as i32 + k as i32
}

/// Fewest intervals an expected period is given from.
pub const MIN_PERIOD_INTERVALS: u64 = 8;
/// The intervals within a quarter of the period cover at least this share of an ID's
/// span, or it has no period: a burst of `k` frames `d` apart every `P` covers
/// `(k - 1) d / P`, a few % (`d` is a frame's time on the bus, 0.1-0.25 ms; `P` 10 ms
/// or more), while a periodic message covers `1 - ` the share of the time lost (a
/// message silent for nine tenths of the log still has its period and its warning).
const MIN_PERIOD_COVERAGE: f64 = 0.1;
/// Interval bins per octave: 0.5 % wide, so one bin never spans two frame counts of a
/// gap under about 90 periods (longer gaps are kept exactly).
const BINS_PER_OCTAVE: f64 = 128.0;
/// Intervals over this many running-mean intervals are kept exactly.
const LONG_GAP_FACTOR: f64 = 32.0;
/// Most long gaps kept exactly per ID (further ones go to the bins).
const MAX_LONG_GAPS: usize = 4096;

/// The bin of an interval (not negative), [`BINS_PER_OCTAVE`] to the octave.
fn bin_of(interval_ns: i64) -> i32 {
    if interval_ns == 0 {
        i32::MIN
    } else {
        fast_bin(interval_ns)
    }
}

impl IdStats {
    /// Counts a frame at `t` ns, noting a gap when the interval is far over the mean.
    pub(crate) fn record(&mut self, t: i64) {
        if self.count == 0 {
            self.first_ns = t;
        } else {
            // Saturating: a reader's times are bounded, but the sink takes any source's.
            let interval = t.saturating_sub(self.last_ns);
            if self.classify(self.last_ns, interval) {
                self.bin(interval);
            }
        }
        self.count += 1;
        self.last_ns = t;
    }

    /// The part of an interval (from the frame at `previous_ns`) that depends on the
    /// intervals before it: a gap, a long interval kept exactly, the running mean.
    /// Whether the interval goes to the bins (not negative, not kept as long).
    fn classify(&mut self, previous_ns: i64, interval: i64) -> bool {
        let gap = self.intervals >= 8
            && interval as f64 > 5.0 * self.mean_interval_ns
            && interval > 1_000_000;
        if gap {
            self.gaps += 1;
            self.longest_gap_ns = self.longest_gap_ns.max(interval);
            if self.gap_examples.len() < EXAMPLES {
                self.gap_examples.push((previous_ns, interval));
            }
        }
        let long = self.intervals >= MIN_PERIOD_INTERVALS
            && interval as f64 > LONG_GAP_FACTOR * self.mean_interval_ns
            && self.long_intervals_ns.len() < MAX_LONG_GAPS;
        let binned = interval >= 0 && !long;
        if interval >= 0 && long {
            self.long_intervals_ns.push(interval);
        }
        if !gap && interval >= 0 {
            self.intervals += 1;
            let weight = if self.intervals >= 64 {
                1.0 / 64.0
            } else {
                1.0 / self.intervals as f64
            };
            self.mean_interval_ns += weight * (interval as f64 - self.mean_interval_ns);
        }
        binned
    }

    /// Files an interval (not negative) in its bin.
    fn bin(&mut self, interval_ns: i64) {
        let slot = self.interval_bins.entry(bin_of(interval_ns)).or_default();
        slot.0 += 1;
        slot.1 += i128::from(interval_ns);
    }

    /// Counts a frame at `t` ns of a chunk read on its own (see [`IdStats::absorb`]):
    /// count, span and the intervals between the chunk's frames, all binned; what
    /// depends on the intervals before the chunk (gaps, the running mean) is left to
    /// the merge, which replays the chunk's times.
    pub(crate) fn record_in_chunk(&mut self, t: i64) {
        if self.count == 0 {
            self.first_ns = t;
        } else {
            let interval = t.saturating_sub(self.last_ns);
            if interval >= 0 {
                self.bin(interval);
            }
        }
        self.count += 1;
        self.last_ns = t;
    }

    /// Takes in the frames of the next chunk, counted by [`IdStats::record_in_chunk`]
    /// with their times `times_ns` (in order): the result is what [`IdStats::record`]
    /// on every one of them would give. The chunk's bins are exact integer sums, so they
    /// add; the sequential part (gaps, the running mean, long intervals, which leave the
    /// bins) is replayed over the times, a few operations a frame.
    pub(crate) fn absorb(&mut self, chunk: IdStats, times_ns: &[i64]) {
        let Some((&first, rest)) = times_ns.split_first() else {
            return;
        };
        // The interval across the boundary was not in the chunk: counted here whole.
        self.record(first);
        let mut bins = chunk.interval_bins;
        let mut previous = first;
        for &t in rest {
            let interval = t.saturating_sub(previous);
            if interval >= 0 && !self.classify(previous, interval) {
                let key = bin_of(interval);
                if let Some(slot) = bins.get_mut(&key) {
                    slot.0 -= 1;
                    slot.1 -= i128::from(interval);
                }
            }
            previous = t;
        }
        for (key, (count, sum)) in bins {
            if count > 0 {
                let slot = self.interval_bins.entry(key).or_default();
                slot.0 += count;
                slot.1 += sum;
            }
        }
        self.count += rest.len() as u64;
        self.last_ns = previous;
        self.decoded |= chunk.decoded;
    }

    /// Works out the expected period and the missing frames from the intervals seen.
    pub(crate) fn finish(&mut self) {
        let binned: u64 = self.interval_bins.values().map(|b| b.0).sum();
        let total = binned + self.long_intervals_ns.len() as u64;
        if total < MIN_PERIOD_INTERVALS || binned == 0 {
            self.expected_period_ns = None;
            self.missing_frames = 0;
            return;
        }
        // The median of all intervals (long gaps are above it by construction).
        let half = total.div_ceil(2);
        let mut seen = 0;
        let mut median = 0.0;
        for &(count, sum) in self.interval_bins.values() {
            seen += count;
            if seen >= half {
                median = sum as f64 / count as f64;
                break;
            }
        }
        if median <= 0.0 {
            // Most frames share a timestamp: no period to count against.
            self.expected_period_ns = None;
            self.missing_frames = 0;
            return;
        }
        let (count, sum) = self
            .interval_bins
            .values()
            .filter(|(c, s)| {
                let mean = *s as f64 / *c as f64;
                (0.75 * median..=1.25 * median).contains(&mean)
            })
            .fold((0u64, 0.0), |(n, t), (c, s)| (n + c, t + *s as f64));
        // A period only where the frames keep one: most intervals within a quarter of
        // it, and those covering a share of the span. A message sent as a burst (two
        // frames 0.1 ms apart every 10 ms: a multiplexed or multi-frame message) has a
        // median interval of 0.1 ms, and counted against it each 9.9 ms interval would
        // be 98 frames missing; an event message has no period at all.
        let covered = sum / span_ns(self.first_ns, self.last_ns).max(1.0);
        if 2 * count <= total || covered < MIN_PERIOD_COVERAGE {
            self.expected_period_ns = None;
            self.missing_frames = 0;
            return;
        }
        let period = sum / count as f64;
        let frames_in = |interval_ns: f64, count: u64| -> u64 {
            let k = (interval_ns / period).round();
            if k > 1.0 {
                // Saturating: a hostile interval of 2^62 ns over a period of 1 ns.
                ((k - 1.0).min(u64::MAX as f64 / 2.0) as u64).saturating_mul(count)
            } else {
                0
            }
        };
        let mut missing = 0u64;
        for &(count, sum) in self.interval_bins.values() {
            // Within a bin the intervals differ by under 0.6 %: their mean stands for them.
            missing = missing.saturating_add(frames_in(sum as f64 / count as f64, count));
        }
        for &interval in &self.long_intervals_ns {
            missing = missing.saturating_add(frames_in(interval as f64, 1));
        }
        self.expected_period_ns = Some(period);
        self.missing_frames = missing;
    }

    /// Frames missing over frames expected (seen + missing), 0 to 1.
    pub fn missing_share(&self) -> f64 {
        let expected = self.count.saturating_add(self.missing_frames);
        if expected == 0 {
            0.0
        } else {
            self.missing_frames as f64 / expected as f64
        }
    }

    /// Mean frame rate over the span, Hz (0 with fewer than two frames).
    pub fn rate_hz(&self) -> f64 {
        if self.count > 1 && self.last_ns > self.first_ns {
            (self.count - 1) as f64 / (span_ns(self.first_ns, self.last_ns) * 1e-9)
        } else {
            0.0
        }
    }
}

/// What reading a log found, good and bad.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct IngestStats {
    /// The log's path as shown to the user; empty for logs read from memory.
    pub source: String,
    /// The format it was read as.
    pub format: Option<LogFormat>,
    /// Lines read (0 for MCAP, which has none).
    pub lines: u64,
    /// CAN frames read, of every kind.
    pub frames: u64,
    /// Remote-request frames among them (counted, not decoded).
    pub remote_frames: u64,
    /// Error frames among them (counted, not decoded).
    pub error_frames: u64,
    /// Blank, comment and header lines.
    pub comment_lines: u64,
    /// Frames the capturing kernel dropped (candump `DROPCOUNT` lines).
    pub dropped_frames: u64,
    /// Lines that could not be read.
    pub malformed_lines: u64,
    /// The first malformed lines: (line number, what was wrong).
    pub malformed_examples: Vec<(u64, String)>,
    /// Lines over the length limit (skipped whole).
    pub overlong_lines: u64,
    /// Data frames whose ID the DBC lacks.
    pub unknown_id_frames: u64,
    /// Signals a frame was too short to hold.
    pub short_frame_signals: u64,
    /// Frames whose timestamp is earlier than the previous frame's.
    pub backwards_timestamps: u64,
    /// Frames whose ID came after the first 65,536 distinct ones: counted and decoded,
    /// without statistics of their own.
    pub untracked_id_frames: u64,
    /// Per CAN ID, keyed by the ID with bit 31 set for extended IDs.
    pub per_id: BTreeMap<u32, IdStats>,
    /// The ASC `date` header, the stdout timestamp reading used, and similar notes.
    pub notes: Vec<String>,
    // The format-specific stats: one field per format that has any, set by its reader.
    /// MCAP files: channels, attachments, metadata, damage.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mcap: Option<McapStats>,
    /// Vector BLF files: header, containers, skipped objects, damage.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub blf: Option<BlfStats>,
    /// What a CSV log held beyond lines: layout, metadata, ragged rows, bad cells.
    pub csv: Option<CsvStats>,
    /// MoTeC `.ld` files: channels read and not, damage, the `.ldx`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motec: Option<LdStats>,
    /// MDF 4 files: groups, compression, unfinalised flags, damage.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mdf4: Option<Mdf4Stats>,
}

impl IngestStats {
    /// Lines that could not be read at all: the figure behind exit code 3.
    pub fn unreadable_lines(&self) -> u64 {
        self.malformed_lines + self.overlong_lines
    }

    /// CSV rows read only in part (wrong field count) and cells of numeric columns that
    /// were not numbers: with [`Self::unreadable_lines`], the figures behind exit code 3.
    pub fn partly_read(&self) -> (u64, u64) {
        self.csv
            .as_ref()
            .map_or((0, 0), |c| (c.ragged_rows, c.non_numeric_cells))
    }

    /// Counts an unreadable line, keeping the first few reasons.
    pub(crate) fn malformed(&mut self, line: u64, reason: impl Into<String>) {
        self.malformed_lines += 1;
        if self.malformed_examples.len() < EXAMPLES {
            self.malformed_examples.push((line, reason.into()));
        }
    }

    /// Adds the counts of the next chunk of a log read in chunks (before its per-ID
    /// statistics, which the sink merges): its line numbers start after `lines_before`.
    /// Every field is named, so a new one cannot be left out of the merge.
    pub(crate) fn absorb(&mut self, chunk: IngestStats, lines_before: u64) {
        let IngestStats {
            source: _,
            format: _,
            lines,
            frames,
            remote_frames,
            error_frames,
            comment_lines,
            dropped_frames,
            malformed_lines,
            malformed_examples,
            overlong_lines,
            unknown_id_frames,
            short_frame_signals,
            backwards_timestamps,
            untracked_id_frames,
            per_id: _,
            notes,
            mcap: _,
            blf: _,
            csv: _,
            motec: _,
            mdf4: _,
        } = chunk;
        self.lines += lines;
        self.frames += frames;
        self.remote_frames += remote_frames;
        self.error_frames += error_frames;
        self.comment_lines += comment_lines;
        self.dropped_frames = self.dropped_frames.saturating_add(dropped_frames);
        self.malformed_lines += malformed_lines;
        self.overlong_lines += overlong_lines;
        let room = EXAMPLES.saturating_sub(self.malformed_examples.len());
        self.malformed_examples.extend(
            malformed_examples
                .into_iter()
                .take(room)
                .map(|(line, reason)| (line + lines_before, reason)),
        );
        self.unknown_id_frames += unknown_id_frames;
        self.short_frame_signals += short_frame_signals;
        self.backwards_timestamps += backwards_timestamps;
        self.untracked_id_frames += untracked_id_frames;
        self.notes.extend(notes);
    }

    /// Counts a line the line reader skipped for its length (`length` bytes).
    pub(crate) fn overlong(&mut self, line: u64, length: u64) {
        self.overlong_lines += 1;
        if self.malformed_examples.len() < EXAMPLES {
            self.malformed_examples.push((
                line,
                format!("line of {length} bytes skipped (limit {MAX_LINE_BYTES})"),
            ));
        }
    }
}

/// A log read into signals.
#[derive(Debug, Default)]
pub struct Ingest {
    /// The decoded signals.
    pub table: SignalTable,
    /// What was read and what was not.
    pub stats: IngestStats,
    /// What the log says about its session (empty where the format carries nothing).
    pub info: crate::SessionInfo,
}

#[cfg(test)]
#[path = "stats_tests.rs"]
mod tests;
