//! Effective damping from measured velocities and the dyno curves at the session's
//! clicks: the energy-equivalent linear coefficient `c_eq = sum(F v) / sum(v^2)` per corner
//! and direction, and the heave- and roll-mode ratios per axle with the heave damper
//! included (damping.md, "Effective damping measured from a log").

use serde::Serialize;
use shocklog_vehicle::damper::{Clicks, DamperModel, Direction};

/// One energy-equivalent coefficient and its ratio.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Equivalent {
    /// Samples summed (of the direction, or both).
    pub samples: usize,
    /// The energy-equivalent linear coefficient `c_eq = sum(F v) / sum(v^2)`: N*s/m at
    /// the damper (corners, heave dampers); N*s/m at the wheel (heave mode); N*m*s/rad
    /// (roll mode).
    pub coefficient: f64,
    /// Damping ratio zeta: the coefficient over the critical damping of the same
    /// motion.
    pub zeta: f64,
    /// Share of samples beyond the dyno table's highest velocity (force extrapolated
    /// along the table's last segment).
    pub outside_table_share: f64,
    /// One damper's samples below the dyno table's first velocity (force interpolated
    /// linearly to the origin); `None` for the heave and roll modes (several dampers).
    pub below_table_share: Option<BelowTableShare>,
}

/// A damper gets a warning when more of its damping energy (`sum(F v)`, condition `all`)
/// than this comes from below its dyno table's first velocity.
pub const BELOW_TABLE_WARN_ENERGY_SHARE: f64 = 0.5;

/// How much of one damper's figure rests on the range below its dyno table's first
/// velocity, where the force is a straight line to the origin and no dyno point was
/// measured.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct BelowTableShare {
    /// The dyno table's first (lowest) tabulated velocity, mm/s.
    pub first_velocity_mm_s: f64,
    /// Share of the samples whose speed is below it.
    pub samples: f64,
    /// Their share of `sum(F v)`, the damping energy `c_eq` is made of (0 without any).
    pub energy: f64,
}

/// Accumulates `sum(F v)`, `sum(v^2)`, the samples beyond the table and the samples
/// (and their `sum(F v)`) below its first velocity.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Accumulator {
    force_velocity: f64,
    velocity_squared: f64,
    samples: usize,
    outside: usize,
    below: usize,
    below_force_velocity: f64,
}

impl Accumulator {
    #[inline]
    pub(crate) fn add(&mut self, force: f64, velocity: f64, span: TableSpan) {
        let force_velocity = force * velocity;
        self.force_velocity += force_velocity;
        self.velocity_squared += velocity * velocity;
        self.samples += 1;
        match span {
            TableSpan::Below => {
                self.below += 1;
                self.below_force_velocity += force_velocity;
            }
            TableSpan::Within => {}
            TableSpan::Above => self.outside += 1,
        }
    }

    /// Adds another's sums (of other samples).
    fn absorb(&mut self, other: &Accumulator) {
        self.force_velocity += other.force_velocity;
        self.velocity_squared += other.velocity_squared;
        self.samples += other.samples;
        self.outside += other.outside;
        self.below += other.below;
        self.below_force_velocity += other.below_force_velocity;
    }

    /// `None` without samples or motion. `first_velocity_m_s`: the damper's first
    /// tabulated velocity, for one damper's figure; `None` for a mode.
    pub(crate) fn finish(
        &self,
        critical: f64,
        first_velocity_m_s: Option<f64>,
    ) -> Option<Equivalent> {
        if self.samples == 0 || self.velocity_squared <= 0.0 {
            return None;
        }
        let coefficient = self.force_velocity / self.velocity_squared;
        let below_table_share = first_velocity_m_s.map(|first| BelowTableShare {
            first_velocity_mm_s: first * 1e3,
            samples: self.below as f64 / self.samples as f64,
            // F v >= 0 for a damper: no energy at all (zero forces) has none below.
            energy: if self.force_velocity > 0.0 {
                self.below_force_velocity / self.force_velocity
            } else {
                0.0
            },
        });
        Some(Equivalent {
            samples: self.samples,
            coefficient,
            zeta: coefficient / critical,
            outside_table_share: self.outside as f64 / self.samples as f64,
            below_table_share,
        })
    }
}

/// Where a sample's speed lies against the dyno table of its damper: below the first
/// tabulated velocity (interpolated to the origin), within, or above the last
/// (extrapolated). A mode's sample is `Above` when any of its dampers is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum TableSpan {
    /// Below the first tabulated velocity.
    Below,
    /// From the first to the last tabulated velocity.
    Within,
    /// Beyond the last tabulated velocity.
    Above,
}

impl TableSpan {
    /// A mode's span from whether any of its dampers lay beyond the table.
    pub(crate) fn above_if(outside_table: bool) -> TableSpan {
        if outside_table {
            TableSpan::Above
        } else {
            TableSpan::Within
        }
    }
}

/// Signed damper force at a damper velocity (m/s): the dyno force for the direction at
/// the clicks, in the velocity's sign. Returns (force N, outside table).
#[inline]
pub(crate) fn damper_force(model: &DamperModel, clicks: Clicks, velocity_m_s: f64) -> (f64, bool) {
    let direction = Direction::of_velocity(velocity_m_s);
    match model.force(direction, clicks.get(direction), velocity_m_s.abs()) {
        Some(lookup) => (lookup.force_n * velocity_m_s.signum(), lookup.outside_table),
        None => (f64::NAN, false),
    }
}

/// One damper's sample: its velocity and where its speed lies in the dyno table, found
/// once and used for the force at the session's clicks and by the click search.
#[derive(Clone, Copy, Debug)]
pub(crate) struct DamperAt {
    velocity_m_s: f64,
    segment: Option<(usize, f64)>,
}

impl DamperAt {
    #[inline]
    pub(crate) fn new(model: &DamperModel, velocity_m_s: f64) -> DamperAt {
        DamperAt {
            velocity_m_s,
            segment: model.segment(velocity_m_s.abs()),
        }
    }

    pub(crate) fn velocity_m_s(&self) -> f64 {
        self.velocity_m_s
    }

    /// `(j, t)` of [`DamperModel::segment`]; `None` beyond the table.
    pub(crate) fn segment(&self) -> Option<(usize, f64)> {
        self.segment
    }

    /// Where the speed lies against the table.
    #[inline]
    pub(crate) fn span(&self) -> TableSpan {
        match self.segment {
            // On the origin segment short of its end: below the first velocity.
            Some((0, t)) if t < 1.0 => TableSpan::Below,
            Some(_) => TableSpan::Within,
            None => TableSpan::Above,
        }
    }

    /// [`damper_force`] from the segment already found.
    #[inline]
    pub(crate) fn force(&self, model: &DamperModel, clicks: Clicks) -> (f64, bool) {
        let Some((j, t)) = self.segment else {
            return damper_force(model, clicks, self.velocity_m_s);
        };
        let direction = Direction::of_velocity(self.velocity_m_s);
        match model.forces(direction, clicks.get(direction)) {
            Some(row) => {
                let f0 = if j > 0 { row[j - 1] } else { 0.0 };
                let force = f0 + t * (row[j] - f0);
                (force * self.velocity_m_s.signum(), false)
            }
            None => (f64::NAN, false),
        }
    }
}

/// Per direction and both together; `None` without samples or motion.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct ByDirection {
    /// Compression (velocity positive).
    pub compression: Option<Equivalent>,
    /// Rebound (velocity negative).
    pub rebound: Option<Equivalent>,
    /// Both directions in one coefficient.
    pub both: Option<Equivalent>,
}

/// Accumulators per direction, split by the sign of the mode or damper velocity.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct DirectionAccumulators {
    pub(crate) compression: Accumulator,
    pub(crate) rebound: Accumulator,
}

impl DirectionAccumulators {
    /// Adds another's sums (of other samples).
    pub(crate) fn merge(&mut self, other: &DirectionAccumulators) {
        self.compression.absorb(&other.compression);
        self.rebound.absorb(&other.rebound);
    }

    #[inline]
    pub(crate) fn add(&mut self, force: f64, velocity: f64, span: TableSpan) {
        if velocity > 0.0 {
            self.compression.add(force, velocity, span);
        } else if velocity < 0.0 {
            self.rebound.add(force, velocity, span);
        }
    }

    /// A mode's figures (no below-table share: several dampers make them).
    pub(crate) fn finish(&self, critical: f64) -> ByDirection {
        self.finish_with(critical, None)
    }

    /// One damper's figures, with the share below its first tabulated velocity.
    pub(crate) fn finish_damper(&self, critical: f64, model: &DamperModel) -> ByDirection {
        self.finish_with(critical, model.velocities_m_s().first().copied())
    }

    fn finish_with(&self, critical: f64, first_velocity_m_s: Option<f64>) -> ByDirection {
        let mut both = self.compression;
        both.absorb(&self.rebound);
        ByDirection {
            compression: self.compression.finish(critical, first_velocity_m_s),
            rebound: self.rebound.finish(critical, first_velocity_m_s),
            both: both.finish(critical, first_velocity_m_s),
        }
    }
}

/// A 90 % (or other) interval of a ratio per direction: `[low, high]`.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct DirectionIntervals {
    /// Interval of the compression zeta; `None` with too few blocks of motion.
    pub compression: Option<[f64; 2]>,
    /// Interval of the rebound zeta; `None` with too few blocks of motion.
    pub rebound: Option<[f64; 2]>,
    /// Interval of the zeta of both directions together; `None` with too few blocks of
    /// motion.
    pub both: Option<[f64; 2]>,
}

/// `sum(F v)` and `sum(v^2)` per block of consecutive samples and direction, for a block
/// bootstrap of `c_eq`: damper motion is correlated over tenths of a second, so samples
/// are not independent, blocks of about half a second nearly are.
#[derive(Clone, Debug)]
pub(crate) struct BlockAccumulators {
    block_samples: usize,
    current_block: Option<usize>,
    /// One past the last index of the open block.
    block_end: usize,
    /// Per block, its index and (compression sum F v, sum v^2, rebound sum F v, sum v^2).
    blocks: Vec<(usize, [f64; 4])>,
}

impl BlockAccumulators {
    pub(crate) fn new(block_samples: usize) -> BlockAccumulators {
        BlockAccumulators {
            block_samples: block_samples.max(1),
            current_block: None,
            block_end: 0,
            blocks: Vec::new(),
        }
    }

    /// Adds a sample at analysis-clock index `index` (indices increase between calls).
    /// The block index is divided out only when `index` leaves the open block.
    #[inline]
    pub(crate) fn add(&mut self, index: usize, force: f64, velocity: f64) {
        if velocity == 0.0 || !(force.is_finite() && velocity.is_finite()) {
            return;
        }
        if self.current_block.is_none() || index >= self.block_end {
            let block = index / self.block_samples;
            self.current_block = Some(block);
            self.block_end = (block + 1) * self.block_samples;
            self.blocks.push((block, [0.0; 4]));
        }
        if let Some((_, last)) = self.blocks.last_mut() {
            let k = if velocity > 0.0 { 0 } else { 2 };
            last[k] += force * velocity;
            last[k + 1] += velocity * velocity;
        }
    }

    /// The blocks of `parts` (samples of one clock split between them) summed block by
    /// block: what one accumulator of all their samples would hold.
    pub(crate) fn merged<'a>(
        parts: impl IntoIterator<Item = &'a BlockAccumulators>,
    ) -> BlockAccumulators {
        let mut block_samples = 1;
        let mut blocks: Vec<(usize, [f64; 4])> = Vec::new();
        for part in parts {
            block_samples = part.block_samples;
            blocks.extend_from_slice(&part.blocks);
        }
        blocks.sort_by_key(|(index, _)| *index);
        let mut out: Vec<(usize, [f64; 4])> = Vec::with_capacity(blocks.len());
        for (index, sums) in blocks {
            match out.last_mut() {
                Some((last, total)) if *last == index => {
                    for (t, s) in total.iter_mut().zip(sums) {
                        *t += s;
                    }
                }
                _ => out.push((index, sums)),
            }
        }
        BlockAccumulators {
            block_samples,
            current_block: out.last().map(|(index, _)| *index),
            block_end: out
                .last()
                .map_or(0, |(index, _)| (index + 1) * block_samples),
            blocks: out,
        }
    }

    /// Bootstrap intervals of `c_eq / critical` per direction (blocks drawn with
    /// replacement, `resamples` times, seeded); `None` for a direction with under two
    /// blocks of motion.
    pub(crate) fn zeta_intervals(
        &self,
        critical: f64,
        resamples: usize,
        confidence: f64,
        seed: u64,
    ) -> DirectionIntervals {
        let n = self.blocks.len();
        if n < 2 || resamples == 0 {
            return DirectionIntervals::default();
        }
        let mut rng = super::histogram::SplitMix(seed);
        // Compression, rebound, both.
        let mut ratios: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
        for _ in 0..resamples {
            let mut sums = [0.0; 4];
            for _ in 0..n {
                let (_, block) = &self.blocks[rng.below(n)];
                for (sum, value) in sums.iter_mut().zip(block) {
                    *sum += value;
                }
            }
            let both = [sums[0] + sums[2], sums[1] + sums[3]];
            for (d, ratio) in ratios.iter_mut().enumerate() {
                let [force_velocity, velocity_squared] = match d {
                    2 => both,
                    _ => [sums[2 * d], sums[2 * d + 1]],
                };
                if velocity_squared > 0.0 {
                    ratio.push(force_velocity / velocity_squared / critical);
                }
            }
        }
        let tail = (1.0 - confidence) / 2.0;
        let interval = |values: &mut Vec<f64>| -> Option<[f64; 2]> {
            let blocks_with_motion = values.len();
            if blocks_with_motion < resamples / 2 {
                return None;
            }
            values.sort_by(f64::total_cmp);
            Some([
                super::histogram::quantile(values, tail),
                super::histogram::quantile(values, 1.0 - tail),
            ])
        };
        let [mut compression, mut rebound, mut both] = ratios;
        DirectionIntervals {
            compression: interval(&mut compression),
            rebound: interval(&mut rebound),
            both: interval(&mut both),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    /// A linear damper: F = 1500 v in both directions, tabulated to 0.1 m/s.
    fn linear() -> DamperModel {
        let velocities = vec![0.05, 0.1];
        let mut forces = BTreeMap::new();
        forces.insert((Direction::Compression, 1), vec![75.0, 150.0]);
        forces.insert((Direction::Rebound, 1), vec![75.0, 150.0]);
        DamperModel::from_forces("linear".into(), velocities, forces).unwrap()
    }

    #[test]
    fn a_linear_damper_gives_its_coefficient_exactly() {
        let model = linear();
        let clicks = Clicks {
            compression: 1,
            rebound: 1,
        };
        let mut acc = DirectionAccumulators::default();
        for i in 0..1000 {
            let v = 0.08 * (i as f64 * 0.01).sin();
            let at = DamperAt::new(&model, v);
            let (f, _) = at.force(&model, clicks);
            acc.add(f, v, at.span());
        }
        let result = acc.finish(3000.0);
        for e in [
            result.compression.unwrap(),
            result.rebound.unwrap(),
            result.both.unwrap(),
        ] {
            assert!((e.coefficient - 1500.0).abs() < 1e-9, "{e:?}");
            assert!((e.zeta - 0.5).abs() < 1e-12);
            assert_eq!(e.outside_table_share, 0.0);
        }
    }

    #[test]
    fn a_digressive_damper_weights_the_velocities_it_sees() {
        // Paper compression setpoint 3: C = 960 at 25 mm/s, 1260 at 100 mm/s. A damper
        // held at 25 mm/s has c_eq = 960; at 100 mm/s, 1260; beyond the table, flagged.
        let vehicle = shocklog_vehicle::default_vehicle().unwrap();
        let model = &vehicle.front.corner.damper;
        let clicks = Clicks {
            compression: 3,
            rebound: 4,
        };
        for (v, want) in [(0.025, 960.0), (0.1, 1260.0), (-0.05, 1280.0)] {
            let mut acc = Accumulator::default();
            let (f, _) = damper_force(model, clicks, v);
            acc.add(f, v, TableSpan::Within);
            assert!((acc.finish(1.0, None).unwrap().coefficient - want).abs() < 1e-6);
        }
        let (_, outside) = damper_force(model, clicks, 0.2);
        assert!(outside);
    }

    #[test]
    fn block_intervals_bracket_a_steady_ratio_and_widen_with_scatter() {
        // Every block with F = 3000 v: the ratio is 3000/1500 = 2 in every resample.
        let mut steady = BlockAccumulators::new(10);
        let mut scattered = BlockAccumulators::new(10);
        for i in 0..1000 {
            let v = if i % 2 == 0 { 0.05 } else { -0.05 };
            steady.add(i, 3000.0 * v, v);
            // Blocks alternate between 2000 and 4000 N*s/m: mean 3000, spread.
            let c = if (i / 10) % 2 == 0 { 2000.0 } else { 4000.0 };
            scattered.add(i, c * v, v);
        }
        let s = steady.zeta_intervals(1500.0, 200, 0.9, 1);
        let [low, high] = s.compression.unwrap();
        assert!((low - 2.0).abs() < 1e-12 && (high - 2.0).abs() < 1e-12);
        let [low, high] = scattered
            .zeta_intervals(1500.0, 200, 0.9, 1)
            .rebound
            .unwrap();
        assert!(low < 2.0 && high > 2.0 && high - low < 0.5, "{low} {high}");
    }

    #[test]
    fn no_motion_gives_nothing() {
        assert!(Accumulator::default().finish(1.0, None).is_none());
    }

    #[test]
    fn the_share_below_the_first_dyno_velocity_counts_samples_and_energy() {
        // F = 1000 v tabulated at 25, 50, 100 mm/s (25, 50, 100 N): below 25 mm/s the
        // force is the origin segment's, the same law. F v = 1000 v^2 W per sample:
        // 10 mm/s 0.1 W, 20 mm/s 0.4 W, 25 mm/s 0.625 W, 40 mm/s 1.6 W, 150 mm/s 22.5 W
        // (extrapolated along the last segment: 100 N + 1000 * 0.05 = 150 N).
        let velocities = vec![0.025, 0.05, 0.1];
        let mut forces = BTreeMap::new();
        forces.insert((Direction::Compression, 1), vec![25.0, 50.0, 100.0]);
        forces.insert((Direction::Rebound, 1), vec![25.0, 50.0, 100.0]);
        let model = DamperModel::from_forces("law".into(), velocities, forces).unwrap();
        let clicks = Clicks {
            compression: 1,
            rebound: 1,
        };
        // Compression: 6 x 10 mm/s (below), 25 mm/s (tabulated: within), 40 mm/s.
        // Rebound: 2 x 20 mm/s (below), 40 mm/s, 150 mm/s (above the table).
        let mut series = vec![0.010; 6];
        series.extend([0.025, 0.040, -0.020, -0.020, -0.040, -0.150]);
        let mut acc = DirectionAccumulators::default();
        for &v in &series {
            let at = DamperAt::new(&model, v);
            let (f, _) = at.force(&model, clicks);
            acc.add(f, v, at.span());
        }
        let result = acc.finish_damper(1.0, &model);
        // (direction, sample share below, energy share below, share above)
        // compression: 6 of 8; 0.6 / (0.6 + 0.625 + 1.6) = 0.212389
        // rebound: 2 of 4; 0.8 / (0.8 + 1.6 + 22.5) = 0.032129; 1 of 4 above
        // both: 8 of 12; 1.4 / 27.725 = 0.050496; 1 of 12 above
        for (e, samples, energy, above) in [
            (result.compression, 0.75, 0.6 / 2.825, 0.0),
            (result.rebound, 0.5, 0.8 / 24.9, 0.25),
            (result.both, 8.0 / 12.0, 1.4 / 27.725, 1.0 / 12.0),
        ] {
            let e = e.unwrap();
            let below = e.below_table_share.unwrap();
            assert_eq!(below.first_velocity_mm_s, 25.0);
            assert!((below.samples - samples).abs() < 1e-12, "{e:?}");
            assert!((below.energy - energy).abs() < 1e-9, "{e:?}");
            assert!((e.outside_table_share - above).abs() < 1e-12, "{e:?}");
        }
        assert!(
            (result
                .compression
                .unwrap()
                .below_table_share
                .unwrap()
                .energy
                - 0.212389)
                .abs()
                < 1e-6
        );
        // A mode's figure has no single table to be below.
        assert_eq!(acc.finish(1.0).both.unwrap().below_table_share, None);
    }
}
