//! The true damper velocity statistics of the truth (`damper_velocity` in
//! `PREFIX.truth.json`): rms, 95th percentile of |v| and the shares above 50 and
//! 100 mm/s, from the model's damper velocity at every pot sample instant, the figures a
//! velocity estimate from the pots is measured against (issue 14, item 1).

use crate::truth::{DamperVelocity, VelocityStats};
use shocklog_vehicle::{AxleId, CornerId, PerAxle, PerCorner};

/// Width of the |v| bins the percentile is read from, mm/s: far finer than any figure
/// the analysis reports.
const BIN_MM_S: f64 = 0.05;
/// |v| past this lands in the last bin, mm/s (no FS damper reaches it).
const RANGE_MM_S: f64 = 5000.0;
/// The speeds the shares are counted above, mm/s: the usual low/high-speed knee and
/// twice it.
pub(crate) const SHARE_ABOVE_MM_S: [f64; 2] = [50.0, 100.0];

/// Counts of one damper's |v|, allocated at the first sample.
#[derive(Clone, Debug, Default)]
pub(crate) struct VelocityCounts {
    bins: Vec<u32>,
    v2_mm2_s2: f64,
    n: u64,
    above: [u64; 2],
}

impl VelocityCounts {
    /// One sample of damper velocity, m/s.
    #[inline]
    pub(crate) fn add(&mut self, velocity_m_s: f64) {
        if self.bins.is_empty() {
            self.bins = vec![0; (RANGE_MM_S / BIN_MM_S) as usize + 1];
        }
        let speed = (velocity_m_s * 1000.0).abs();
        let bin = ((speed / BIN_MM_S) as usize).min(self.bins.len() - 1);
        self.bins[bin] += 1;
        self.v2_mm2_s2 += speed * speed;
        self.n += 1;
        for (count, threshold) in self.above.iter_mut().zip(SHARE_ABOVE_MM_S) {
            *count += u64::from(speed > threshold);
        }
    }

    /// The statistics; none without samples.
    pub(crate) fn stats(&self) -> Option<VelocityStats> {
        if self.n == 0 {
            return None;
        }
        let n = self.n as f64;
        // The 95th percentile: the upper edge of the bin where the count passes 95 %
        // (an error of at most one bin, 0.05 mm/s).
        let wanted = (0.95 * n).ceil() as u64;
        let mut seen = 0u64;
        let mut p95 = RANGE_MM_S;
        for (k, &count) in self.bins.iter().enumerate() {
            seen += u64::from(count);
            if seen >= wanted {
                p95 = (k as f64 + 1.0) * BIN_MM_S;
                break;
            }
        }
        Some(VelocityStats {
            rms_mm_s: (self.v2_mm2_s2 / n).sqrt(),
            p95_abs_mm_s: p95,
            percent_above_50_mm_s: 100.0 * self.above[0] as f64 / n,
            percent_above_100_mm_s: 100.0 * self.above[1] as f64 / n,
        })
    }
}

/// Counts of every damper in one condition: the four corners, then the heave dampers.
#[derive(Clone, Debug, Default)]
pub(crate) struct DamperCounts {
    /// Pot samples counted (per damper).
    samples: u64,
    corners: PerAxle<[VelocityCounts; 2]>,
    heave: PerAxle<VelocityCounts>,
}

impl DamperCounts {
    /// One pot sample of axle `id`: both corner damper velocities and the heave damper's
    /// (when fitted), m/s.
    pub(crate) fn add(&mut self, id: AxleId, corners_m_s: [f64; 2], heave_m_s: Option<f64>) {
        if id == AxleId::Front {
            self.samples += 1;
        }
        for (counts, v) in self.corners[id].iter_mut().zip(corners_m_s) {
            counts.add(v);
        }
        if let Some(v) = heave_m_s {
            self.heave[id].add(v);
        }
    }

    /// The truth's figures; none without samples.
    pub(crate) fn truth(&self) -> Option<DamperVelocity> {
        let empty = VelocityStats {
            rms_mm_s: 0.0,
            p95_abs_mm_s: 0.0,
            percent_above_50_mm_s: 0.0,
            percent_above_100_mm_s: 0.0,
        };
        (self.samples > 0).then(|| DamperVelocity {
            samples: self.samples,
            corners: PerCorner::from_fn(|c: CornerId| {
                self.corners[c.axle()][c.side()].stats().unwrap_or(empty)
            }),
            heave_dampers: PerAxle::from_fn(|id| self.heave[id].stats()),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_of_a_known_distribution() {
        // |v| uniform over 0..200 mm/s in 0.01 mm/s steps: rms 200/sqrt(3), p95 190,
        // 75 % above 50 and 50 % above 100.
        let mut counts = VelocityCounts::default();
        for k in 0..20_000 {
            let v_mm_s = (k as f64 + 0.5) * 0.01;
            counts.add(if k % 2 == 0 { v_mm_s } else { -v_mm_s } * 1e-3);
        }
        let s = counts.stats().unwrap();
        assert!((s.rms_mm_s - 200.0 / 3f64.sqrt()).abs() < 0.01, "{s:?}");
        assert!((s.p95_abs_mm_s - 190.0).abs() <= BIN_MM_S, "{s:?}");
        assert!((s.percent_above_50_mm_s - 75.0).abs() < 0.01, "{s:?}");
        assert!((s.percent_above_100_mm_s - 50.0).abs() < 0.01, "{s:?}");
        assert!(VelocityCounts::default().stats().is_none());
    }
}
