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
    // Hostile extremes overflow nothing.
    let mut wild = IdStats::default();
    for k in 0..20 {
        wild.record(k);
    }
    wild.record(i64::MAX);
    wild.finish();
    assert_eq!(wild.expected_period_ns, Some(1.0));
    assert!(wild.missing_frames > 0);
}
