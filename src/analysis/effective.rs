//! Effective damping from measured velocities and the dyno curves at the session's
//! clicks: the energy-equivalent linear coefficient `c_eq = sum(F v) / sum(v^2)` per corner
//! and direction, and the heave- and roll-mode ratios per axle with the heave damper
//! included (damping.md, "Effective damping measured from a log").

use crate::vehicle::damper::{Clicks, DamperModel, Direction};
use serde::Serialize;

/// One energy-equivalent coefficient and its ratio.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Equivalent {
    pub samples: usize,
    /// N*s/m at the damper (corners, heave dampers); N*s/m at the wheel (heave mode);
    /// N*m*s/rad (roll mode).
    pub coefficient: f64,
    pub zeta: f64,
    /// Share of samples beyond the dyno table's highest velocity (force extrapolated).
    pub outside_table_share: f64,
}

/// Accumulates `sum(F v)`, `sum(v^2)` and the samples beyond the table.
#[derive(Clone, Copy, Debug, Default)]
pub struct Accumulator {
    force_velocity: f64,
    velocity_squared: f64,
    samples: usize,
    outside: usize,
}

impl Accumulator {
    #[inline]
    pub fn add(&mut self, force: f64, velocity: f64, outside_table: bool) {
        self.force_velocity += force * velocity;
        self.velocity_squared += velocity * velocity;
        self.samples += 1;
        self.outside += usize::from(outside_table);
    }

    /// `None` without samples or motion.
    pub fn finish(&self, critical: f64) -> Option<Equivalent> {
        if self.samples == 0 || self.velocity_squared <= 0.0 {
            return None;
        }
        let coefficient = self.force_velocity / self.velocity_squared;
        Some(Equivalent {
            samples: self.samples,
            coefficient,
            zeta: coefficient / critical,
            outside_table_share: self.outside as f64 / self.samples as f64,
        })
    }
}

/// Signed damper force at a damper velocity (m/s): the dyno force for the direction at
/// the clicks, in the velocity's sign. Returns (force N, outside table).
#[inline]
pub fn damper_force(model: &DamperModel, clicks: Clicks, velocity_m_s: f64) -> (f64, bool) {
    let direction = Direction::of_velocity(velocity_m_s);
    match model.force(direction, clicks.get(direction), velocity_m_s.abs()) {
        Some(lookup) => (lookup.force_n * velocity_m_s.signum(), lookup.outside_table),
        None => (f64::NAN, false),
    }
}

/// Per direction and both together.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct ByDirection {
    pub compression: Option<Equivalent>,
    pub rebound: Option<Equivalent>,
    pub both: Option<Equivalent>,
}

/// Accumulators per direction, split by the sign of the mode or damper velocity.
#[derive(Clone, Copy, Debug, Default)]
pub struct DirectionAccumulators {
    pub compression: Accumulator,
    pub rebound: Accumulator,
}

impl DirectionAccumulators {
    #[inline]
    pub fn add(&mut self, force: f64, velocity: f64, outside: bool) {
        if velocity > 0.0 {
            self.compression.add(force, velocity, outside);
        } else if velocity < 0.0 {
            self.rebound.add(force, velocity, outside);
        }
    }

    pub fn finish(&self, critical: f64) -> ByDirection {
        let mut both = self.compression;
        both.force_velocity += self.rebound.force_velocity;
        both.velocity_squared += self.rebound.velocity_squared;
        both.samples += self.rebound.samples;
        both.outside += self.rebound.outside;
        ByDirection {
            compression: self.compression.finish(critical),
            rebound: self.rebound.finish(critical),
            both: both.finish(critical),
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
        DamperModel::from_forces("linear".into(), velocities, forces)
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
            let (f, outside) = damper_force(&model, clicks, v);
            acc.add(f, v, outside);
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
        let vehicle = crate::vehicle::default_vehicle().unwrap();
        let model = &vehicle.front.corner.damper;
        let clicks = Clicks {
            compression: 3,
            rebound: 4,
        };
        for (v, want) in [(0.025, 960.0), (0.1, 1260.0), (-0.05, 1280.0)] {
            let mut acc = Accumulator::default();
            let (f, outside) = damper_force(model, clicks, v);
            acc.add(f, v, outside);
            assert!((acc.finish(1.0).unwrap().coefficient - want).abs() < 1e-6);
        }
        let (_, outside) = damper_force(model, clicks, 0.2);
        assert!(outside);
    }

    #[test]
    fn no_motion_gives_nothing() {
        assert!(Accumulator::default().finish(1.0).is_none());
    }
}
