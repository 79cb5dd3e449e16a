//! Damper models from dyno data: a damping coefficient or a force per clicker setpoint
//! and direction at tabulated piston velocities.
//!
//! Force is interpolated piecewise-linearly in velocity through the origin (damping.md);
//! beyond the last tabulated velocity the last segment is extended and the caller is
//! told, so analyses can report the share of samples outside the table.

use crate::limits::{
    grid_cells, MAX_DESIGN_GRID_CELLS, MAX_SETPOINTS_PER_DIRECTION, MAX_VELOCITY_POINTS,
};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Compression (bump, positive velocity) or rebound (negative velocity).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// Bump: the damper shortening, positive velocity.
    Compression,
    /// The damper extending, negative velocity.
    Rebound,
}

impl Direction {
    /// Both directions, compression first.
    pub const BOTH: [Direction; 2] = [Direction::Compression, Direction::Rebound];

    /// The direction of a damper moving at `velocity_m_s` (compression positive).
    pub fn of_velocity(velocity_m_s: f64) -> Direction {
        if velocity_m_s >= 0.0 {
            Direction::Compression
        } else {
            Direction::Rebound
        }
    }

    /// `compression` or `rebound`.
    pub(crate) fn as_str(self) -> &'static str {
        match self {
            Direction::Compression => "compression",
            Direction::Rebound => "rebound",
        }
    }
}

impl std::fmt::Display for Direction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Clicker setpoints of one damper, one per direction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Clicks {
    /// Compression clicker setpoint.
    pub compression: u32,
    /// Rebound clicker setpoint.
    pub rebound: u32,
}

impl Clicks {
    /// The setpoint of a direction.
    pub fn get(&self, direction: Direction) -> u32 {
        match direction {
            Direction::Compression => self.compression,
            Direction::Rebound => self.rebound,
        }
    }
}

/// A force at a velocity, with whether the velocity was beyond the tabulated range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceLookup {
    /// Force magnitude in newtons (always >= 0).
    pub force_n: f64,
    /// The speed lay beyond the last tabulated velocity (the last segment was extended).
    pub outside_table: bool,
}

/// One damper model: tabulated piston velocities and, per direction and setpoint,
/// the force magnitude at each velocity.
#[derive(Clone, Debug, PartialEq)]
pub struct DamperModel {
    /// The damper's name in the vehicle file's `[dampers]`.
    pub name: String,
    velocities_m_s: Vec<f64>,
    forces_n: BTreeMap<(Direction, u32), Vec<f64>>,
    /// Per direction, the row of each small setpoint in `rows` (a direct lookup on the
    /// hot path: the analysis asks for a force per sample, per damper and per click).
    slots: [Vec<Option<u32>>; 2],
    rows: Vec<Vec<f64>>,
}

/// Why [`DamperModel::from_forces`] refused a dyno table.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DamperModelError {
    /// No tabulated piston velocities.
    #[error("no tabulated piston velocities")]
    NoVelocities,
    /// A piston velocity that is not positive, finite and above the one before.
    #[error(
        "piston velocity [{index}] = {value} m/s: expected positive, finite and strictly increasing"
    )]
    Velocity {
        /// Index of the velocity in the table.
        index: usize,
        /// The velocity, m/s.
        value: f64,
    },
    /// A setpoint's row without one force per tabulated velocity.
    #[error("{direction} setpoint {setpoint}: {found} forces for {expected} velocities")]
    RowLength {
        /// The row's direction.
        direction: Direction,
        /// The row's clicker setpoint.
        setpoint: u32,
        /// Number of tabulated velocities.
        expected: usize,
        /// Number of forces in the row.
        found: usize,
    },
    /// A force that is not a finite magnitude (>= 0).
    #[error(
        "{direction} setpoint {setpoint}, force [{index}] = {value} N: expected finite and >= 0"
    )]
    Force {
        /// The row's direction.
        direction: Direction,
        /// The row's clicker setpoint.
        setpoint: u32,
        /// Index of the force in the row.
        index: usize,
        /// The force, N.
        value: f64,
    },
    /// More tabulated velocities than [`MAX_VELOCITY_POINTS`].
    #[error("{found} velocity points: a dyno table has at most {MAX_VELOCITY_POINTS}")]
    TooManyVelocities {
        /// Number of velocities in the table.
        found: usize,
    },
    /// More setpoints in a direction than [`MAX_SETPOINTS_PER_DIRECTION`].
    #[error("{found} {direction} setpoints: a damper has at most {MAX_SETPOINTS_PER_DIRECTION} per direction")]
    TooManySetpoints {
        /// The direction.
        direction: Direction,
        /// Number of its setpoints.
        found: usize,
    },
    /// A design grid over [`MAX_DESIGN_GRID_CELLS`].
    #[error(
        "{compression} compression x {rebound} rebound setpoints x {velocities} velocities = \
         {cells} design grid cells: at most {MAX_DESIGN_GRID_CELLS} (fewer setpoints or velocities)"
    )]
    GridTooLarge {
        /// Compression setpoints.
        compression: usize,
        /// Rebound setpoints.
        rebound: usize,
        /// Tabulated velocities.
        velocities: usize,
        /// Their product.
        cells: u64,
    },
}

/// Setpoints below this get a direct lookup; larger ones use the map.
const DIRECT_SETPOINTS: u32 = 256;

fn direction_index(direction: Direction) -> usize {
    match direction {
        Direction::Compression => 0,
        Direction::Rebound => 1,
    }
}

impl DamperModel {
    /// Builds a model named `name` from force magnitudes (N), one row per direction and
    /// clicker setpoint with one force per tabulated piston velocity (m/s).
    ///
    /// # Errors
    /// Unless there is at least one velocity, the velocities are positive, finite and
    /// strictly increasing, every row has one force per velocity and every force is
    /// finite and >= 0; and unless the table is within the limits of [`crate::limits`]
    /// (velocities, setpoints per direction, design grid cells).
    pub fn from_forces(
        name: String,
        velocities_m_s: Vec<f64>,
        forces_n: BTreeMap<(Direction, u32), Vec<f64>>,
    ) -> Result<DamperModel, DamperModelError> {
        check_table(&velocities_m_s, &forces_n)?;
        let mut slots: [Vec<Option<u32>>; 2] = [Vec::new(), Vec::new()];
        let mut rows = Vec::new();
        for (&(direction, setpoint), forces) in &forces_n {
            if setpoint < DIRECT_SETPOINTS {
                let slot = &mut slots[direction_index(direction)];
                if slot.len() <= setpoint as usize {
                    slot.resize(setpoint as usize + 1, None);
                }
                slot[setpoint as usize] = Some(rows.len() as u32);
                rows.push(forces.clone());
            }
        }
        Ok(DamperModel {
            name,
            velocities_m_s,
            forces_n,
            slots,
            rows,
        })
    }

    #[inline]
    fn row(&self, direction: Direction, setpoint: u32) -> Option<&[f64]> {
        match self.slots[direction_index(direction)].get(setpoint as usize) {
            Some(Some(row)) => self.rows.get(*row as usize).map(Vec::as_slice),
            Some(None) => None,
            None => self.forces_n.get(&(direction, setpoint)).map(Vec::as_slice),
        }
    }

    /// The tabulated force magnitudes of a setpoint, one per velocity, N.
    #[inline]
    pub fn forces(&self, direction: Direction, setpoint: u32) -> Option<&[f64]> {
        self.row(direction, setpoint)
    }

    /// Where `speed_m_s` (>= 0) lies in the table: `(j, t)` with the force
    /// `(1 - t) F[j-1] + t F[j]` for every setpoint's row `F` (`F[-1]` the origin, zero);
    /// `None` beyond the last tabulated velocity. The same interpolation as [`Self::force`].
    #[inline]
    pub fn segment(&self, speed_m_s: f64) -> Option<(usize, f64)> {
        let j = segment_index(&self.velocities_m_s, speed_m_s)?;
        let v0 = if j > 0 {
            self.velocities_m_s[j - 1]
        } else {
            0.0
        };
        Some((j, (speed_m_s - v0) / (self.velocities_m_s[j] - v0)))
    }

    /// The tabulated piston velocities, m/s.
    pub fn velocities_m_s(&self) -> &[f64] {
        &self.velocities_m_s
    }

    /// The setpoints tabulated for a direction, in increasing order.
    pub fn setpoints(&self, direction: Direction) -> impl Iterator<Item = u32> + '_ {
        self.forces_n
            .keys()
            .filter(move |(d, _)| *d == direction)
            .map(|(_, setpoint)| *setpoint)
    }

    /// Whether the table has a row for this direction and setpoint.
    pub fn has_setpoint(&self, direction: Direction, setpoint: u32) -> bool {
        self.forces_n.contains_key(&(direction, setpoint))
    }

    /// Force magnitude at `speed_m_s` (>= 0) for a setpoint; `None` when the setpoint is
    /// not in the table.
    pub fn force(
        &self,
        direction: Direction,
        setpoint: u32,
        speed_m_s: f64,
    ) -> Option<ForceLookup> {
        let forces = self.row(direction, setpoint)?;
        Some(interpolate_through_origin(
            &self.velocities_m_s,
            forces,
            speed_m_s.abs(),
        ))
    }

    /// Damping coefficient `F(v)/v` in N*s/m at `speed_m_s` (> 0); exact at tabulated
    /// velocities. `None` when the setpoint is not in the table.
    pub fn coefficient(&self, direction: Direction, setpoint: u32, speed_m_s: f64) -> Option<f64> {
        let speed = speed_m_s.abs();
        if speed == 0.0 {
            // The limit of F(v)/v at zero is the slope of the first segment.
            let forces = self.row(direction, setpoint)?;
            return Some(forces[0] / self.velocities_m_s[0]);
        }
        self.force(direction, setpoint, speed)
            .map(|lookup| lookup.force_n / speed)
    }
}

/// The preconditions of [`DamperModel::from_forces`], which every lookup relies on.
fn check_table(
    velocities_m_s: &[f64],
    forces_n: &BTreeMap<(Direction, u32), Vec<f64>>,
) -> Result<(), DamperModelError> {
    if velocities_m_s.is_empty() {
        return Err(DamperModelError::NoVelocities);
    }
    if velocities_m_s.len() > MAX_VELOCITY_POINTS {
        return Err(DamperModelError::TooManyVelocities {
            found: velocities_m_s.len(),
        });
    }
    let count = |direction: Direction| forces_n.keys().filter(|(d, _)| *d == direction).count();
    let (compression, rebound) = (count(Direction::Compression), count(Direction::Rebound));
    for (direction, found) in [
        (Direction::Compression, compression),
        (Direction::Rebound, rebound),
    ] {
        if found > MAX_SETPOINTS_PER_DIRECTION {
            return Err(DamperModelError::TooManySetpoints { direction, found });
        }
    }
    let cells = grid_cells(compression, rebound, velocities_m_s.len());
    if cells > MAX_DESIGN_GRID_CELLS {
        return Err(DamperModelError::GridTooLarge {
            compression,
            rebound,
            velocities: velocities_m_s.len(),
            cells,
        });
    }
    let mut previous = 0.0;
    for (index, &value) in velocities_m_s.iter().enumerate() {
        if !(value.is_finite() && value > previous) {
            return Err(DamperModelError::Velocity { index, value });
        }
        previous = value;
    }
    for (&(direction, setpoint), row) in forces_n {
        if row.len() != velocities_m_s.len() {
            return Err(DamperModelError::RowLength {
                direction,
                setpoint,
                expected: velocities_m_s.len(),
                found: row.len(),
            });
        }
        if let Some((index, &value)) = row
            .iter()
            .enumerate()
            .find(|(_, f)| !(f.is_finite() && **f >= 0.0))
        {
            return Err(DamperModelError::Force {
                direction,
                setpoint,
                index,
                value,
            });
        }
    }
    Ok(())
}

/// The first `j` with `speed <= velocities[j]` (a binary search: tables may have
/// thousands of points and every sample is looked up); `None` beyond the last velocity
/// or for a NaN speed.
#[inline]
fn segment_index(velocities: &[f64], speed: f64) -> Option<usize> {
    let last = *velocities.last()?;
    // NaN is beyond too.
    if speed.is_nan() || speed > last {
        return None;
    }
    Some(velocities.partition_point(|&v| v < speed))
}

/// Piecewise-linear interpolation of `forces` over `velocities` with an implied point at
/// the origin; beyond the last point the last segment is extended. No allocation, a
/// binary search.
fn interpolate_through_origin(velocities: &[f64], forces: &[f64], speed: f64) -> ForceLookup {
    if let Some(j) = segment_index(velocities, speed) {
        let (v0, f0) = if j > 0 {
            (velocities[j - 1], forces[j - 1])
        } else {
            (0.0, 0.0)
        };
        let t = (speed - v0) / (velocities[j] - v0);
        return ForceLookup {
            force_n: f0 + t * (forces[j] - f0),
            outside_table: false,
        };
    }
    // Beyond the table: extend the last segment (the origin segment for a one-point table).
    let n = velocities.len();
    let (v0, f0) = if n >= 2 {
        (velocities[n - 2], forces[n - 2])
    } else {
        (0.0, 0.0)
    };
    let (v1, f1) = (velocities[n - 1], forces[n - 1]);
    let slope = (f1 - f0) / (v1 - v0);
    ForceLookup {
        force_n: (f1 + slope * (speed - v1)).max(0.0),
        outside_table: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> DamperModel {
        let mut forces = BTreeMap::new();
        // Coefficients 960, 980, 1160, 1260 N*s/m at 25..100 mm/s (paper, compression 3).
        let velocities = vec![0.025, 0.05, 0.075, 0.1];
        let coefficients = [960.0, 980.0, 1160.0, 1260.0];
        forces.insert(
            (Direction::Compression, 3),
            velocities
                .iter()
                .zip(coefficients)
                .map(|(v, c)| v * c)
                .collect(),
        );
        DamperModel::from_forces("test".into(), velocities, forces).unwrap()
    }

    #[test]
    fn coefficients_are_exact_at_tabulated_velocities() {
        let m = model();
        for (v, c) in [
            (0.025, 960.0),
            (0.05, 980.0),
            (0.075, 1160.0),
            (0.1, 1260.0),
        ] {
            let got = m.coefficient(Direction::Compression, 3, v).unwrap();
            assert!((got - c).abs() < 1e-9, "{v}: {got}");
        }
    }

    #[test]
    fn force_is_linear_between_points_and_through_origin() {
        let m = model();
        // Halfway between 25 mm/s (24 N) and 50 mm/s (49 N): 36.5 N.
        let f = m.force(Direction::Compression, 3, 0.0375).unwrap();
        assert!((f.force_n - 36.5).abs() < 1e-9);
        assert!(!f.outside_table);
        // 10 mm/s on the origin segment: 24 N * 10/25 = 9.6 N.
        let f = m.force(Direction::Compression, 3, 0.010).unwrap();
        assert!((f.force_n - 9.6).abs() < 1e-9);
        // The sign of the velocity does not matter: magnitudes.
        let f = m.force(Direction::Compression, 3, -0.010).unwrap();
        assert!((f.force_n - 9.6).abs() < 1e-9);
        // The segment weights give the same forces for every row (the click search).
        let row = m.forces(Direction::Compression, 3).unwrap();
        for (speed, want) in [(0.0, 0.0), (0.010, 9.6), (0.025, 24.0), (0.0375, 36.5)] {
            let (j, t) = m.segment(speed).unwrap();
            let f0 = if j > 0 { row[j - 1] } else { 0.0 };
            assert!(((1.0 - t) * f0 + t * row[j] - want).abs() < 1e-9, "{speed}");
        }
        assert_eq!(m.segment(1.0), None, "beyond the table");
    }

    #[test]
    fn beyond_the_table_the_last_segment_is_extended_and_flagged() {
        let m = model();
        // Last segment: 87 N at 75 mm/s to 126 N at 100 mm/s, slope 1560 N*s/m.
        let f = m.force(Direction::Compression, 3, 0.2).unwrap();
        assert!(f.outside_table);
        assert!((f.force_n - (126.0 + 1560.0 * 0.1)).abs() < 1e-9);
    }

    #[test]
    fn bad_tables_are_refused_not_a_later_panic() {
        use DamperModelError::*;
        let build = |velocities: Vec<f64>, row: Vec<f64>| {
            let mut forces = BTreeMap::new();
            forces.insert((Direction::Rebound, 2), row);
            DamperModel::from_forces("bad".into(), velocities, forces)
        };
        assert_eq!(build(vec![], vec![]), Err(NoVelocities));
        assert_eq!(
            build(vec![0.0, 0.05], vec![1.0, 2.0]),
            Err(Velocity {
                index: 0,
                value: 0.0
            })
        );
        assert_eq!(
            build(vec![0.05, 0.025], vec![1.0, 2.0]),
            Err(Velocity {
                index: 1,
                value: 0.025
            })
        );
        assert!(matches!(
            build(vec![0.025, f64::NAN], vec![1.0, 2.0]),
            Err(Velocity { index: 1, .. })
        ));
        assert_eq!(
            build(vec![0.025, 0.05], vec![1.0]),
            Err(RowLength {
                direction: Direction::Rebound,
                setpoint: 2,
                expected: 2,
                found: 1
            })
        );
        assert!(matches!(
            build(vec![0.025, 0.05], vec![1.0, f64::NAN]),
            Err(Force { index: 1, .. })
        ));
        assert!(matches!(
            build(vec![0.025, 0.05], vec![-1.0, 2.0]),
            Err(Force { index: 0, .. })
        ));
        assert!(build(vec![0.025], vec![1.0]).is_ok());
    }

    #[test]
    fn unknown_setpoints_give_none() {
        assert!(model().force(Direction::Rebound, 3, 0.05).is_none());
        assert!(model()
            .coefficient(Direction::Compression, 9, 0.05)
            .is_none());
    }

    /// The interpolation as once written: a linear scan (the reference for the binary
    /// search).
    fn scanned(velocities: &[f64], forces: &[f64], speed: f64) -> Option<f64> {
        let mut previous = (0.0, 0.0);
        for (&v, &f) in velocities.iter().zip(forces) {
            if speed <= v {
                let (v0, f0) = previous;
                return Some(f0 + (speed - v0) / (v - v0) * (f - f0));
            }
            previous = (v, f);
        }
        None
    }

    #[test]
    fn the_binary_search_gives_the_scanned_forces_bit_for_bit() {
        let velocities: Vec<f64> = (1..=1000).map(|k| k as f64 * 0.37e-3).collect();
        let row: Vec<f64> = (1..=1000).map(|k| ((k * 7919) % 1000) as f64).collect();
        let mut forces = BTreeMap::new();
        forces.insert((Direction::Compression, 1), row.clone());
        forces.insert((Direction::Rebound, 1), row.clone());
        let model = DamperModel::from_forces("long".into(), velocities.clone(), forces).unwrap();
        for k in 0..5000 {
            let speed = k as f64 * 0.0000777;
            let got = model.force(Direction::Compression, 1, speed).unwrap();
            match scanned(&velocities, &row, speed) {
                Some(want) => {
                    assert_eq!(got.force_n.to_bits(), want.to_bits(), "{speed}");
                    assert!(!got.outside_table);
                    let (j, t) = model.segment(speed).unwrap();
                    let f0 = if j > 0 { row[j - 1] } else { 0.0 };
                    assert!(((1.0 - t) * f0 + t * row[j] - want).abs() < 1e-9);
                }
                None => assert!(got.outside_table && model.segment(speed).is_none()),
            }
        }
        assert_eq!(model.segment(f64::NAN), None);
    }

    #[test]
    fn tables_past_the_limits_are_refused() {
        use crate::limits::*;
        let build = |velocities: usize, compression: u32, rebound: u32| {
            let mut forces = BTreeMap::new();
            for (direction, n) in [
                (Direction::Compression, compression),
                (Direction::Rebound, rebound),
            ] {
                for setpoint in 0..n {
                    forces.insert((direction, setpoint * 1_000_000), vec![1.0; velocities]);
                }
            }
            let v = (1..=velocities).map(|k| k as f64).collect();
            DamperModel::from_forces("big".into(), v, forces)
        };
        assert_eq!(
            build(MAX_VELOCITY_POINTS + 1, 1, 1),
            Err(DamperModelError::TooManyVelocities { found: 1_001 })
        );
        assert_eq!(
            build(1, 1, 257),
            Err(DamperModelError::TooManySetpoints {
                direction: Direction::Rebound,
                found: 257
            })
        );
        assert!(matches!(
            build(5, 256, 256),
            Err(DamperModelError::GridTooLarge { cells: 327_680, .. })
        ));
        // At the limits, and setpoint numbers up to 4.29e9 (beyond the direct lookup).
        let model = build(2, 128, 256).unwrap();
        assert_eq!(
            model
                .force(Direction::Rebound, 255_000_000, 1.5)
                .unwrap()
                .force_n,
            1.0
        );
        assert!(build(MAX_VELOCITY_POINTS, 8, 8).is_ok());
    }
}
