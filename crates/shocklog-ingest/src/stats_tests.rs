//! The expected period and the frames missing from it (issue 14, item 4).

use super::*;

/// A small deterministic generator: uniform in 0..1.
struct Lcg(u64);

impl Lcg {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Frames every `period_ns`, late by a uniform 0..`jitter_ns`, each lost with
/// probability `drop`: the stats and the true number lost.
fn periodic(n: u64, period_ns: i64, jitter_ns: f64, drop: f64, seed: u64) -> (IdStats, u64) {
    let mut rng = Lcg(seed);
    let mut stats = IdStats::default();
    let mut lost = 0;
    for k in 0..n {
        let t = 1_000_000_000 + k as i64 * period_ns + (rng.uniform() * jitter_ns) as i64;
        // The first and last frames are kept: what is lost between them is countable.
        if k > 0 && k + 1 < n && rng.uniform() < drop {
            lost += 1;
            continue;
        }
        stats.record(t);
    }
    stats.finish();
    (stats, lost)
}

#[test]
fn random_drops_are_counted_within_a_tenth() {
    for (period_ns, jitter_ns) in [(2_000_000, 100_000.0), (500_000, 100_000.0)] {
        for drop in [0.01, 0.10] {
            let (stats, lost) = periodic(50_000, period_ns, jitter_ns, drop, 7);
            let period = stats.expected_period_ns.unwrap();
            assert!(
                (period - period_ns as f64).abs() < 0.002 * period_ns as f64,
                "{period} vs {period_ns}"
            );
            let error = stats.missing_frames as f64 - lost as f64;
            assert!(
                error.abs() <= 0.1 * lost as f64,
                "{drop}: {} missing against {lost} lost",
                stats.missing_frames
            );
            let share = lost as f64 / (stats.count + lost) as f64;
            assert!((stats.missing_share() - share).abs() < 0.1 * share);
        }
    }
}

#[test]
fn a_clean_log_misses_nothing_and_a_long_gap_counts_whole() {
    let (clean, _) = periodic(10_000, 2_000_000, 100_000.0, 0.0, 3);
    assert_eq!(clean.missing_frames, 0);
    assert_eq!(clean.missing_share(), 0.0);
    // 100 frames every 10 ms, one second of silence, 100 more: 99 frames missing.
    let mut stats = IdStats::default();
    for k in 0..100 {
        stats.record(k * 10_000_000);
    }
    for k in 0..100 {
        stats.record(1_990_000_000 + k * 10_000_000);
    }
    stats.finish();
    assert_eq!(stats.expected_period_ns, Some(10_000_000.0));
    assert_eq!(stats.missing_frames, 99);
    assert_eq!(stats.gaps, 1);
}

#[test]
fn too_few_or_simultaneous_frames_give_no_period() {
    let mut few = IdStats::default();
    for t in [0, 10, 20] {
        few.record(t);
    }
    few.finish();
    assert_eq!(few.expected_period_ns, None);
    assert_eq!(few.missing_frames, 0);
    let mut same = IdStats::default();
    for _ in 0..100 {
        same.record(5);
    }
    same.record(i64::MAX);
    same.finish();
    assert_eq!(same.expected_period_ns, None);
    // Hostile extremes overflow nothing: 19 intervals of 1 ns then one of 2^63 ns cover
    // nothing of the span (no period), and 1 ns frames for a ninth of it count the
    // rest whole.
    let mut wild = IdStats::default();
    for k in 0..20 {
        wild.record(k);
    }
    wild.record(i64::MAX);
    wild.finish();
    assert_eq!(wild.expected_period_ns, None);
    assert_eq!(wild.missing_frames, 0);
    let mut wild = IdStats::default();
    for k in 0..=1000 {
        wild.record(k);
    }
    wild.record(9_000);
    wild.finish();
    assert_eq!(wild.expected_period_ns, Some(1.0));
    assert_eq!(wild.missing_frames, 7_999);
}

/// `frames` frames `spacing_ns` apart every `period_ns`, `bursts` times.
fn bursts(frames: i64, spacing_ns: i64, period_ns: i64, bursts: i64) -> IdStats {
    let mut stats = IdStats::default();
    for b in 0..bursts {
        for f in 0..frames {
            stats.record(b * period_ns + f * spacing_ns);
        }
    }
    stats.finish();
    stats
}

#[test]
fn bursts_and_event_messages_have_no_period_and_miss_nothing() {
    // A message sent as two (a multiplexed pair) or three frames 0.1 ms apart every
    // 10 ms: its median interval is 0.1 ms, against which each 9.9 ms interval would
    // count 98 frames missing.
    for frames in [2, 3, 8] {
        let stats = bursts(frames, 100_000, 10_000_000, 500);
        assert_eq!(stats.expected_period_ns, None, "{frames} frames a burst");
        assert_eq!(stats.missing_frames, 0);
        assert_eq!(stats.missing_share(), 0.0);
    }
    // Sent on change: exponential intervals, mean 20 ms.
    let mut rng = Lcg(11);
    let mut events = IdStats::default();
    let mut t = 0.0;
    for _ in 0..2_000 {
        t += -20e6 * (1.0 - rng.uniform()).ln();
        events.record(t as i64);
    }
    events.finish();
    assert_eq!(events.expected_period_ns, None);
    assert_eq!(events.missing_frames, 0);
    // A periodic message silent for four fifths of the log keeps its period and its
    // missing frames: 100 frames every 10 ms, 8 s of silence, 100 more.
    let mut silent = IdStats::default();
    for k in 0..100 {
        silent.record(k * 10_000_000);
    }
    for k in 0..100 {
        silent.record(8_990_000_000 + k * 10_000_000);
    }
    silent.finish();
    assert_eq!(silent.expected_period_ns, Some(10_000_000.0));
    assert_eq!(silent.missing_frames, 799);
}

#[test]
fn the_table_gives_every_interval_the_bin_its_logarithm_gives() {
    let mut rng = Lcg(29);
    let mut near_steps = 0;
    for _ in 0..400_000 {
        let interval_ns = match (rng.uniform() * 3.0) as u32 {
            // Anywhere from 1 ns to 2^62 ns, log-uniform.
            0 => (rng.uniform() * 62.0).exp2() as i64,
            // Within a few ns of a bin's bound, where rounding decides.
            1 => {
                near_steps += 1;
                let bound = ((rng.uniform() * 5_400.0).round() as i32 as f64 + 0.5) / 128.0;
                bound.exp2() as i64 + (rng.uniform() * 7.0) as i64 - 3
            }
            // Jitter around 1 ms: a periodic ID.
            _ => 1_000_000 + (rng.uniform() * 40_000.0) as i64 - 20_000,
        }
        .max(1);
        assert_eq!(
            fast_bin(interval_ns),
            log_bin(interval_ns),
            "{interval_ns} ns"
        );
    }
    for interval_ns in [1, 2, 3, 1 << 52, (1 << 53) + 1, i64::MAX] {
        assert_eq!(
            fast_bin(interval_ns),
            log_bin(interval_ns),
            "{interval_ns} ns"
        );
    }
    assert!(near_steps > 100_000);
}
