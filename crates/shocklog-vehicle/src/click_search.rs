//! The joint click search: one click setting per axle for all of its damping figures at
//! once (ride compression, ride rebound, roll), nearest the target band together.
//!
//! Every figure is separable over the axle's clickers (corner compression and rebound,
//! heave compression and rebound): each damper's force depends on the one clicker of the
//! direction it moves in, so a figure is `scale * sum over clickers of that clicker's part
//! at its setpoint` ([`Figure`]). Evaluating a setting is then O(1) and nothing is held per
//! setting. A session's figures come from its measured velocities (the analysis) and the
//! design's from the design velocity (`design`); both search the same way.
//!
//! The search: minimise the distance of the figures to the band, the Euclidean distance
//! of the figure vector from the target box (`sqrt(sum d_i^2)`, `d_i` a figure's distance
//! from the band): a figure far out weighs more than several a little out, so one figure
//! is not traded away wholesale for others. A figure without the evidence for a verdict
//! is not aimed at, but must not be made worse: it counts only by how much further from
//! the band it is predicted than it is now. Among the settings at the nearest distance
//! (or, when none reaches the band, within [`TIE_TOLERANCE`] of it): fewest clicks
//! moved, then fewest clickers turned, then the smaller distance, then nearest the band
//! centre. Up to [`EXHAUSTIVE_COMBINATIONS`]
//! settings an axle is searched exhaustively; above that (a heave damper and more than 32
//! setpoints per clicker) among the settings that change at most two clickers, O(N^2).

use crate::damper::{DamperModel, Direction};
use crate::Targets;

/// An axle's clickers: corner compression, corner rebound, heave compression, heave
/// rebound (the order ties are broken in).
pub const CLICKERS: usize = 4;

/// Setpoint indices of the four clickers (heave ones 0 and unused without a heave damper).
pub type ClickIndex = [usize; CLICKERS];

/// Axles with at most this many settings (32 setpoints on each of four clickers) are
/// searched exhaustively, O(N^4) at O(1) a setting and no memory; above it, among the
/// settings that change at most two clickers, O(N^2): an engineer changes one or two
/// clickers between runs.
pub const EXHAUSTIVE_COMBINATIONS: u64 = 1 << 20;

/// When no setting brings every figure into the band, settings within this much
/// distance of the nearest count as equally near, and the one with the fewest clicks
/// wins: a hundredth of damping ratio is inside what a re-run measures differently
/// (docs/analysis.md, "Closed loop").
pub const TIE_TOLERANCE: f64 = 0.01;

/// The setpoints an axle's clickers can take.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClickSpace {
    /// Per clicker, its setpoints in increasing order (the heave pair empty without a
    /// heave damper).
    pub setpoints: [Vec<u32>; CLICKERS],
}

impl ClickSpace {
    /// The clickers searched: the corner pair, and the heave pair when it has setpoints.
    pub fn clickers(&self) -> usize {
        if self.setpoints[2].is_empty() || self.setpoints[3].is_empty() {
            2
        } else {
            CLICKERS
        }
    }

    /// Whether the heave clickers take part.
    pub fn with_heave(&self) -> bool {
        self.clickers() == CLICKERS
    }

    /// The setpoint indices of the clickers' setpoints (heave ones ignored without a
    /// heave pair); `None` if one is not in the space.
    pub fn index_of(&self, setpoints: [u32; CLICKERS]) -> Option<ClickIndex> {
        let mut index = [0; CLICKERS];
        for c in 0..self.clickers() {
            index[c] = self.setpoints[c].iter().position(|&s| s == setpoints[c])?;
        }
        Some(index)
    }

    /// The setpoint of clicker `c` at `index` (0 for an unused clicker).
    pub fn setpoint(&self, index: ClickIndex, c: usize) -> u32 {
        self.setpoints[c].get(index[c]).copied().unwrap_or(0)
    }

    /// How many settings the axle has (widened: up to 256^4).
    pub fn combinations(&self) -> u64 {
        self.setpoints[..self.clickers()]
            .iter()
            .map(|s| s.len() as u64)
            .product()
    }

    /// Clickers turned and clicks moved (widened: setpoints are any u32) from `current`.
    pub fn distance(&self, current: ClickIndex, index: ClickIndex) -> (usize, u64) {
        let mut moved = 0;
        let mut clicks = 0u64;
        for c in 0..self.clickers() {
            if index[c] != current[c] {
                moved += 1;
                let (from, to) = (self.setpoints[c][current[c]], self.setpoints[c][index[c]]);
                clicks += u64::from(from.abs_diff(to));
            }
        }
        (moved, clicks)
    }

    /// The settings searched: every one when there are at most `exhaustive_up_to`, else
    /// those that change at most two clickers from `current` (some more than once; the
    /// search's key does not depend on the order).
    fn for_each_candidate(
        &self,
        current: ClickIndex,
        exhaustive_up_to: u64,
        mut visit: impl FnMut(ClickIndex),
    ) {
        let n = self.clickers();
        if self.setpoints[..n].iter().any(Vec::is_empty) {
            return;
        }
        if self.combinations() <= exhaustive_up_to {
            // An odometer over the clickers, the last one fastest.
            let mut index = [0; CLICKERS];
            loop {
                visit(index);
                let Some(c) = (0..n)
                    .rev()
                    .find(|&c| index[c] + 1 < self.setpoints[c].len())
                else {
                    return;
                };
                index[c] += 1;
                index[c + 1..n].iter_mut().for_each(|i| *i = 0);
            }
        }
        visit(current);
        for a in 0..n {
            for b in a + 1..n {
                for i in 0..self.setpoints[a].len() {
                    for j in 0..self.setpoints[b].len() {
                        let mut index = current;
                        index[a] = i;
                        index[b] = j;
                        visit(index);
                    }
                }
            }
        }
    }
}

/// One damping figure as a separable sum over the clickers.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Figure {
    /// Per clicker, per setpoint index, its part of the figure (before `scale`); a
    /// setpoint the figure cannot be computed at holds NaN.
    pub parts: [Vec<f64>; CLICKERS],
    /// The figure is `scale * (sum of the clickers' parts)`.
    pub scale: f64,
    /// Whether the search aims it at the band; a figure without the evidence for a
    /// verdict is only predicted.
    pub searched: bool,
}

impl Figure {
    /// The figure at a setting of `space`.
    pub fn value(&self, space: &ClickSpace, index: ClickIndex) -> f64 {
        let sum: f64 = (0..space.clickers())
            .map(|c| self.parts[c].get(index[c]).copied().unwrap_or(f64::NAN))
            .sum();
        self.scale * sum
    }
}

/// The distance of a figure from the band; a figure that cannot be computed is
/// infinitely far.
fn band_distance(targets: &Targets, value: f64) -> f64 {
    if value.is_finite() {
        targets.distance(value)
    } else {
        f64::INFINITY
    }
}

/// The search's result for an axle.
#[derive(Clone, Debug, PartialEq)]
pub struct JointChoice {
    /// The recommended setting.
    pub index: ClickIndex,
    /// Every figure at it, in the order given.
    pub values: Vec<f64>,
    /// The distance from the band there (0: every aimed-at figure inside, none of the
    /// others made worse).
    pub distance: f64,
    /// Clickers turned from the current setting.
    pub clickers_moved: usize,
    /// Clicks moved from the current setting, summed over the clickers.
    pub clicks_moved: u64,
    /// Per figure, the lowest and highest value any searched setting gives.
    pub reach: Vec<[f64; 2]>,
    /// Per figure, the setting nearest the band for that figure alone (ties by fewest
    /// clicks) and every figure there: what the figure would need, and what it costs.
    pub alone: Vec<(ClickIndex, Vec<f64>)>,
}

/// Whether a damper at `clicks` damps more in rebound than in compression at `speed_m_s`
/// (the paper's convention, which `design` and the setup keep: rebound controls the
/// sprung mass coming back up, and a damper softer in rebound than in bump packs down
/// over bumps).
pub fn rebound_above_compression(
    model: &DamperModel,
    compression: u32,
    rebound: u32,
    speed_m_s: f64,
) -> bool {
    let force = |direction, setpoint| {
        model
            .force(direction, setpoint, speed_m_s)
            .map_or(f64::NAN, |f| f.force_n)
    };
    force(Direction::Rebound, rebound) > force(Direction::Compression, compression)
}

/// The setting of `space` that brings `figures` nearest the band together (the rule in
/// the module's documentation); `None` when the space is empty.
pub fn joint_best(
    space: &ClickSpace,
    figures: &[Figure],
    targets: &Targets,
    current: ClickIndex,
    exhaustive_up_to: u64,
) -> Option<JointChoice> {
    joint_best_where(space, figures, targets, current, exhaustive_up_to, &|_| {
        true
    })
}

/// [`joint_best`] among the settings `allowed` accepts (rebound damping above
/// compression on every damper, say); over every setting when none is allowed.
pub fn joint_best_where(
    space: &ClickSpace,
    figures: &[Figure],
    targets: &Targets,
    current: ClickIndex,
    exhaustive_up_to: u64,
    allowed: &dyn Fn(ClickIndex) -> bool,
) -> Option<JointChoice> {
    let among = |allowed: &dyn Fn(ClickIndex) -> bool| {
        search(space, figures, targets, current, exhaustive_up_to, allowed)
    };
    among(allowed).or_else(|| among(&|_| true))
}

/// [`joint_best_where`] without its fall-back to every setting.
fn search(
    space: &ClickSpace,
    figures: &[Figure],
    targets: &Targets,
    current: ClickIndex,
    exhaustive_up_to: u64,
    allowed: &dyn Fn(ClickIndex) -> bool,
) -> Option<JointChoice> {
    let values =
        |index: ClickIndex| -> Vec<f64> { figures.iter().map(|f| f.value(space, index)).collect() };
    // A figure not aimed at counts by how much further out it gets than it is now.
    let now: Vec<f64> = values(current)
        .iter()
        .map(|v| band_distance(targets, *v))
        .collect();
    let total = |values: &[f64]| -> f64 {
        figures
            .iter()
            .zip(values)
            .zip(&now)
            .map(|((f, v), d_now)| {
                let d = band_distance(targets, *v);
                let d = if f.searched {
                    d
                } else if d_now.is_finite() {
                    (d - d_now).max(0.0)
                } else {
                    0.0
                };
                d * d
            })
            .sum::<f64>()
            .sqrt()
    };
    // Pass 1: the nearest summed distance, each figure's reach, and each figure's best
    // setting alone.
    let mut nearest = f64::INFINITY;
    let mut reach = vec![[f64::INFINITY, f64::NEG_INFINITY]; figures.len()];
    // Per figure: (its distance, clicks, clickers, index) and the setting.
    type AloneKey = (OrderedF64, u64, usize, ClickIndex);
    let mut alone: Vec<Option<(AloneKey, ClickIndex)>> = vec![None; figures.len()];
    let mut any = false;
    space.for_each_candidate(current, exhaustive_up_to, |index| {
        if !allowed(index) {
            return;
        }
        any = true;
        let v = values(index);
        nearest = nearest.min(total(&v));
        let (moved, clicks) = space.distance(current, index);
        for (f, value) in v.iter().enumerate() {
            if value.is_finite() {
                reach[f][0] = reach[f][0].min(*value);
                reach[f][1] = reach[f][1].max(*value);
            }
            let key = (
                OrderedF64(band_distance(targets, *value)),
                clicks,
                moved,
                index,
            );
            if alone[f].as_ref().is_none_or(|(k, _)| key < *k) {
                alone[f] = Some((key, index));
            }
        }
    });
    if !any {
        return None;
    }
    // Pass 2: among the settings as near as the nearest (within the tolerance when
    // nothing reaches the band), fewest clicks, fewest clickers, nearest, most central.
    let within = if nearest == 0.0 {
        0.0
    } else {
        nearest + TIE_TOLERANCE
    };
    type Key = (u64, usize, OrderedF64, OrderedF64, ClickIndex);
    let mut best: Option<(Key, ClickIndex)> = None;
    space.for_each_candidate(current, exhaustive_up_to, |index| {
        if !allowed(index) {
            return;
        }
        let v = values(index);
        let distance = total(&v);
        if distance > within {
            return;
        }
        let (moved, clicks) = space.distance(current, index);
        let centre: f64 = figures
            .iter()
            .zip(&v)
            .filter(|(f, _)| f.searched)
            .map(|(_, v)| (v - targets.band_centre()).abs())
            .sum();
        let key = (
            clicks,
            moved,
            OrderedF64(distance),
            OrderedF64(centre),
            index,
        );
        if best.as_ref().is_none_or(|(k, _)| key < *k) {
            best = Some((key, index));
        }
    });
    let (_, index) = best?;
    let chosen = values(index);
    let (clickers_moved, clicks_moved) = space.distance(current, index);
    Some(JointChoice {
        index,
        distance: total(&chosen),
        values: chosen,
        clickers_moved,
        clicks_moved,
        reach,
        alone: alone
            .into_iter()
            .map(|a| {
                let index = a.map_or(current, |(_, index)| index);
                (index, values(index))
            })
            .collect(),
    })
}

/// Total order on floats for the search's keys (NaN sorts last).
#[derive(Clone, Copy, Debug, PartialEq)]
struct OrderedF64(f64);

impl Eq for OrderedF64 {}

impl PartialOrd for OrderedF64 {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for OrderedF64 {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        let key = |x: f64| if x.is_nan() { f64::INFINITY } else { x };
        key(self.0).total_cmp(&key(other.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn targets() -> Targets {
        let mut t = crate::default_vehicle().unwrap().targets;
        t.damping_ratio_min = 0.6;
        t.damping_ratio_max = 0.8;
        t
    }

    /// Two corner clickers of setpoints 1..=5; figure A = 0.1 (c + r), figure B = 0.25 c.
    fn two_figures() -> (ClickSpace, Vec<Figure>) {
        let space = ClickSpace {
            setpoints: [(1..=5).collect(), (1..=5).collect(), vec![], vec![]],
        };
        let ramp = |k: f64| (1..=5).map(|s| k * s as f64).collect::<Vec<f64>>();
        let a = Figure {
            parts: [ramp(0.1), ramp(0.1), vec![], vec![]],
            scale: 1.0,
            searched: true,
        };
        let b = Figure {
            parts: [ramp(0.25), vec![0.0; 5], vec![], vec![]],
            scale: 1.0,
            searched: true,
        };
        (space, vec![a, b])
    }

    #[test]
    fn both_figures_in_band_with_the_fewest_clicks() {
        // A = 0.1 (c + r) in 0.6-0.8 needs c + r in 6..=8; B = 0.25 c in band needs
        // c = 3 (0.75). From c1/r1 the fewest clicks are c3 r3 (A 0.6), 4 clicks on two
        // clickers.
        let (space, figures) = two_figures();
        let best = joint_best(&space, &figures, &targets(), [0, 0, 0, 0], u64::MAX).unwrap();
        assert_eq!((best.index[0], best.index[1]), (2, 2), "{best:?}");
        assert_eq!(best.distance, 0.0);
        assert_eq!((best.clickers_moved, best.clicks_moved), (2, 4));
        assert!((best.values[0] - 0.6).abs() < 1e-12 && (best.values[1] - 0.75).abs() < 1e-12);
        // Reach: A 0.2-1.0.
        assert!((best.reach[0][0] - 0.2).abs() < 1e-12 && (best.reach[0][1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn an_unsearched_figure_is_predicted_not_aimed_at() {
        let (space, mut figures) = two_figures();
        figures[1].searched = false;
        // A alone from c1/r1: c1 r5 (0.6) or c5 r1 (0.6) or c2 r4...: 4 clicks on one
        // clicker beats 4 on two; c1 r5 keeps the lower index.
        let best = joint_best(&space, &figures, &targets(), [0, 0, 0, 0], u64::MAX).unwrap();
        assert_eq!((best.index[0], best.index[1]), (0, 4));
        assert!(
            (best.values[1] - 0.25).abs() < 1e-12,
            "B predicted: {best:?}"
        );
    }

    #[test]
    fn only_allowed_settings_are_chosen_and_none_allowed_falls_back() {
        // From c1/r1 the fewest clicks to the band are c3 r3; with c < r required the
        // nearest allowed is c3 r4 (A 0.7, B 0.75): 5 clicks.
        let (space, figures) = two_figures();
        let rule = |i: ClickIndex| i[0] < i[1];
        let best = joint_best_where(&space, &figures, &targets(), [0; 4], u64::MAX, &rule).unwrap();
        assert_eq!((best.index[0], best.index[1]), (2, 3), "{best:?}");
        assert_eq!(best.clicks_moved, 5);
        let never = |_: ClickIndex| false;
        let any = joint_best_where(&space, &figures, &targets(), [0; 4], u64::MAX, &never);
        assert_eq!(any.unwrap().index, [2, 2, 0, 0]);
    }

    #[test]
    fn rebound_above_compression_compares_the_dyno_forces() {
        // The paper's dyno table at 25 mm/s (fs2019-car.md): compression setpoint 3 is
        // 960 N*s/m, rebound 4 is 1200 N*s/m; compression 7 (14920) beats rebound 1 (520).
        let vehicle = crate::default_vehicle().unwrap();
        let model = &vehicle.front.corner.damper;
        let f = |d, s| model.force(d, s, 0.025).unwrap().force_n;
        assert!(f(Direction::Rebound, 4) > f(Direction::Compression, 3));
        assert!(rebound_above_compression(model, 3, 4, 0.025));
        assert!(f(Direction::Compression, 7) > f(Direction::Rebound, 1));
        assert!(!rebound_above_compression(model, 7, 1, 0.025));
    }

    #[test]
    fn a_figure_not_aimed_at_is_not_made_worse() {
        // A = 0.1 (6 - c) + 0.1 r, B = 0.25 c (not aimed at). From c3 r2 (A 0.5, B 0.75
        // in band) A needs one click: c2 r2 (the lower index) would take B to 0.5, out
        // of the band; c3 r3 keeps it.
        let space = ClickSpace {
            setpoints: [(1..=5).collect(), (1..=5).collect(), vec![], vec![]],
        };
        let a = Figure {
            parts: [
                (1..=5).map(|s| 0.1 * (6 - s) as f64).collect(),
                (1..=5).map(|s| 0.1 * s as f64).collect(),
                vec![],
                vec![],
            ],
            scale: 1.0,
            searched: true,
        };
        let b = Figure {
            parts: [
                (1..=5).map(|s| 0.25 * s as f64).collect(),
                vec![0.0; 5],
                vec![],
                vec![],
            ],
            scale: 1.0,
            searched: false,
        };
        let best = joint_best(&space, &[a, b], &targets(), [2, 1, 0, 0], u64::MAX).unwrap();
        assert_eq!((best.index[0], best.index[1]), (2, 2), "{best:?}");
        assert!((best.values[1] - 0.75).abs() < 1e-12);
        assert_eq!(best.distance, 0.0);
    }

    #[test]
    fn one_figure_far_out_weighs_more_than_two_a_little_out() {
        // One clicker, three figures: at setpoint 1 A is 0.30 out and B, C in band; at
        // setpoint 2 all three are 0.15 out. Summed distances are 0.30 and 0.45 (1 wins);
        // the Euclidean ones 0.30 and 0.26 (2 wins).
        let space = ClickSpace {
            setpoints: [vec![1, 2], vec![1], vec![], vec![]],
        };
        let figure = |at1: f64, at2: f64| Figure {
            parts: [vec![at1, at2], vec![0.0], vec![], vec![]],
            scale: 1.0,
            searched: true,
        };
        let figures = [figure(0.3, 0.45), figure(0.7, 0.95), figure(0.7, 0.95)];
        let best = joint_best(&space, &figures, &targets(), [0, 0, 0, 0], u64::MAX).unwrap();
        assert_eq!(best.index[0], 1, "{best:?}");
        assert!((best.distance - (3.0f64 * 0.15 * 0.15).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn conflicting_figures_are_reported_with_what_each_needs_alone() {
        // B = 0.25 c is in band at c = 3 only; a third figure C = 0.1 (6 - c) never is
        // (at most 0.5, at c = 1), and there B is 0.25.
        let (space, mut figures) = two_figures();
        figures.push(Figure {
            parts: [
                (1..=5).map(|s| 0.1 * (6 - s) as f64).collect(),
                vec![0.0; 5],
                vec![],
                vec![],
            ],
            scale: 1.0,
            searched: true,
        });
        let best = joint_best(&space, &figures, &targets(), [2, 2, 0, 0], u64::MAX).unwrap();
        assert!(best.distance > 0.0);
        let (index, at) = &best.alone[2];
        assert_eq!(index[0], 0, "C nearest the band at c1");
        assert!((at[2] - 0.5).abs() < 1e-12 && (at[1] - 0.25).abs() < 1e-12);
        assert!(
            (best.reach[2][1] - 0.5).abs() < 1e-12,
            "C reaches 0.5 at most"
        );
    }

    /// A space of `n` setpoints per clicker numbered from `first` and four figures with
    /// pseudo-random parts (a fixed LCG).
    fn random(seed: u64, n: usize, first: u32) -> (ClickSpace, Vec<Figure>) {
        let mut state = seed;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let space = ClickSpace {
            setpoints: std::array::from_fn(|_| (0..n as u32).map(|k| first + k).collect()),
        };
        let figures = (0..4)
            .map(|_| Figure {
                parts: std::array::from_fn(|_| (0..n).map(|_| next() * 0.4).collect()),
                scale: 1.0,
                searched: true,
            })
            .collect();
        (space, figures)
    }

    #[test]
    fn the_pair_search_agrees_with_the_exhaustive_one_when_two_clickers_suffice() {
        let targets = targets();
        let (mut agreed, mut wider) = (0, 0);
        for seed in 0..200 {
            let (space, figures) = random(seed, 6, 1);
            let current = [seed as usize % 6, 2, 3, (seed as usize / 6) % 6];
            let exhaustive = joint_best(&space, &figures, &targets, current, u64::MAX).unwrap();
            let pairs = joint_best(&space, &figures, &targets, current, 0).unwrap();
            assert!(pairs.clickers_moved <= 2);
            // With every figure in the band by at most two clickers, both searches admit
            // only in-band settings and the exhaustive choice is among the pairs.
            if exhaustive.distance == 0.0 && exhaustive.clickers_moved <= 2 {
                assert_eq!(exhaustive.index, pairs.index, "seed {seed}");
                agreed += 1;
            } else if exhaustive.clickers_moved > 2 {
                wider += 1;
            }
        }
        // Both kinds occur, so the comparison means something.
        assert!(agreed > 50 && wider > 0, "{agreed} {wider}");
    }

    /// Regression (issue 13 item 13): setpoints 1 and 3000000000 on every clicker; the
    /// clicks moved summed in u32 overflowed.
    #[test]
    fn clicks_moved_are_summed_wide() {
        let (mut space, figures) = random(7, 2, 1);
        for setpoints in &mut space.setpoints {
            setpoints[1] = 3_000_000_000;
        }
        assert_eq!(space.distance([0; 4], [1; 4]), (4, 4 * 2_999_999_999));
        assert!(joint_best(&space, &figures, &targets(), [0; 4], u64::MAX).is_some());
    }

    #[test]
    fn a_figure_that_cannot_be_computed_is_never_chosen() {
        let (space, mut figures) = two_figures();
        // c3 would put B in band, but B cannot be computed there.
        figures[1].parts[0][2] = f64::NAN;
        let best = joint_best(&space, &figures, &targets(), [0, 0, 0, 0], u64::MAX).unwrap();
        assert_ne!(best.index[0], 2);
        assert!(best.values.iter().all(|v| v.is_finite()));
    }
}
