//! Click suggestions: for each axle mode and direction off the target band, the click
//! change that brings it into the band, found by evaluating the session's measured
//! velocities with the same energy-equivalent formula as `effective` at every click of
//! the dyno model.
//!
//! `sum(F v)` of a mode is a sum over the dampers of the axle, and each damper's force
//! depends on one clicker setting only (the one of the direction it moves in), so one
//! pass over the samples tabulates, per mode direction, damper and setpoint, that
//! setpoint's share of `sum(F v)`. Any click combination is then a sum of four table
//! entries, and the whole click range is searched without another pass.
//!
//! The search: [`Separable`] holds, per figure (ride and roll, compression and rebound)
//! and per clicker (corner compression and rebound, heave compression and rebound), each
//! setpoint's part of the figure, so evaluating a click choice is O(1) and nothing is
//! held per choice (every combination was once collected: 60 setpoints took 1.13 GB).
//! Up to [`EXHAUSTIVE_COMBINATIONS`] choices an axle is searched exhaustively; above
//! that (a heave damper and more than 32 setpoints per clicker) every pair of clickers
//! is searched over its setpoints with the others as fitted, O(N^2): the suggestion
//! then changes at most two clickers. Without a heave damper the two corner clickers
//! are the whole space, and the pair search is exhaustive.

use super::effective::DamperAt;
#[cfg(test)]
use crate::kinematics::axle_samples;
use crate::kinematics::AxleSample;
use crate::signals::Channels;
use crate::summary::AxleClicks;
use serde::Serialize;
use shocklog_vehicle::damper::{Clicks, DamperModel, Direction};
use shocklog_vehicle::design::Design;
use shocklog_vehicle::{AxleId, Targets, Vehicle, Verdict};

/// One damper and one direction: `sum(F v)`'s part, kept as weights on the dyno table's
/// force points. Force is linear in the forces at the two points around the speed (or
/// the origin), so `sum(F w)` over the samples is `sum_j F_j W_j` for every setpoint's
/// row `F`: one table search per sample serves every setpoint. Samples beyond the table
/// are summed per setpoint (the extended last segment is clamped at zero force).
#[derive(Clone, Debug, Default)]
struct SetpointSums {
    setpoints: Vec<u32>,
    /// `W_j` per tabulated velocity.
    weights: Vec<f64>,
    /// Per setpoint, the part of samples beyond the table.
    beyond: Vec<f64>,
}

impl SetpointSums {
    fn new(model: &DamperModel, direction: Direction) -> SetpointSums {
        let setpoints: Vec<u32> = model.setpoints(direction).collect();
        SetpointSums {
            weights: vec![0.0; model.velocities_m_s().len()],
            beyond: vec![0.0; setpoints.len()],
            setpoints,
        }
    }

    fn get(&self, model: &DamperModel, direction: Direction, setpoint: u32) -> Option<f64> {
        let k = self.setpoints.iter().position(|&p| p == setpoint)?;
        self.at(model, direction, k)
    }

    /// The part of the `k`-th setpoint.
    fn at(&self, model: &DamperModel, direction: Direction, k: usize) -> Option<f64> {
        let row = model.forces(direction, *self.setpoints.get(k)?)?;
        let inside: f64 = row.iter().zip(&self.weights).map(|(f, w)| f * w).sum();
        Some(inside + self.beyond[k])
    }
}

/// One direction of one mode: `sum(v_mode^2)` and the damper parts of `sum(F v_mode)`.
#[derive(Clone, Debug, Default)]
struct ModeBucket {
    velocity_squared: f64,
    /// Corner dampers (both sides share clicks), by the damper's direction.
    corner: [SetpointSums; 2],
    /// Heave damper, by its direction; empty without one.
    heave: [SetpointSums; 2],
}

impl ModeBucket {
    fn new(corner: &DamperModel, heave: Option<&DamperModel>) -> ModeBucket {
        let sums = |m: &DamperModel| {
            [
                SetpointSums::new(m, Direction::Compression),
                SetpointSums::new(m, Direction::Rebound),
            ]
        };
        ModeBucket {
            velocity_squared: 0.0,
            corner: sums(corner),
            heave: heave.map(sums).unwrap_or_default(),
        }
    }

    /// `sum(F v) / sum(v^2)` at the clicks; `None` without motion or for a setpoint
    /// outside the table.
    fn coefficient(
        &self,
        models: (&DamperModel, Option<&DamperModel>),
        corner: Clicks,
        heave: Option<Clicks>,
    ) -> Option<f64> {
        if self.velocity_squared <= 0.0 {
            return None;
        }
        let (c, r) = (Direction::Compression, Direction::Rebound);
        let mut sum = self.corner[0].get(models.0, c, corner.compression)?
            + self.corner[1].get(models.0, r, corner.rebound)?;
        if let (Some(h), Some(model)) = (heave, models.1) {
            sum += self.heave[0].get(model, c, h.compression)?
                + self.heave[1].get(model, r, h.rebound)?;
        }
        Some(sum / self.velocity_squared)
    }
}

fn direction_index(velocity: f64) -> usize {
    usize::from(Direction::of_velocity(velocity) == Direction::Rebound)
}

/// Adds one damper sample whose force enters the mode sum with `weight` (`F * weight`
/// is its part of `F_mode * v_mode`), for every setpoint.
fn add_damper(sums: &mut [SetpointSums; 2], model: &DamperModel, at: &DamperAt, weight: f64) {
    let velocity_m_s = at.velocity_m_s();
    let d = direction_index(velocity_m_s);
    let slot = &mut sums[d];
    let w = velocity_m_s.signum() * weight;
    match at.segment() {
        Some((j, t)) => {
            if j > 0 {
                slot.weights[j - 1] += (1.0 - t) * w;
            }
            slot.weights[j] += t * w;
        }
        None => {
            let direction = Direction::BOTH[d];
            for (setpoint, sum) in slot.setpoints.iter().zip(slot.beyond.iter_mut()) {
                if let Some(lookup) = model.force(direction, *setpoint, velocity_m_s.abs()) {
                    *sum += lookup.force_n * w;
                }
            }
        }
    }
}

/// The tabulated sums of one axle.
#[derive(Clone, Debug)]
pub(crate) struct AxleClickTable {
    pub(crate) axle: AxleId,
    corner_model: std::sync::Arc<DamperModel>,
    heave_model: Option<std::sync::Arc<DamperModel>>,
    /// [compression, rebound] of the heave mode and of the roll mode.
    heave: [ModeBucket; 2],
    roll: [ModeBucket; 2],
    pub(crate) heave_critical: f64,
    pub(crate) roll_critical: f64,
    /// Whether the heave damper's clicks take part (fitted and its pot logged).
    pub(crate) with_heave_damper: bool,
    half_track: f64,
    heave_damper_ratio: Option<f64>,
}

/// A mode of an axle's motion the damping ratios are taken in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Ride: the axle's heave mode (`ride (heave)`).
    Ride,
    /// Roll (`roll`).
    Roll,
}

impl Mode {
    /// Both modes, ride first.
    pub const BOTH: [Mode; 2] = [Mode::Ride, Mode::Roll];

    /// `ride (heave)` or `roll`, as the summary and the report write it.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Ride => "ride (heave)",
            Mode::Roll => "roll",
        }
    }
}

impl std::fmt::Display for Mode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Serialize for Mode {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.as_str())
    }
}

/// The four ratios of an axle at one click choice.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct AxleRatios {
    /// Ride (heave-mode) damping ratio zeta in compression.
    pub ride_compression: Option<f64>,
    /// Ride (heave-mode) damping ratio zeta in rebound.
    pub ride_rebound: Option<f64>,
    /// Roll-mode damping ratio zeta in compression (roll rate positive).
    pub roll_compression: Option<f64>,
    /// Roll-mode damping ratio zeta in rebound (roll rate negative).
    pub roll_rebound: Option<f64>,
}

impl AxleRatios {
    fn all(&self) -> [(Mode, Direction, Option<f64>); 4] {
        use Direction::{Compression, Rebound};
        [
            (Mode::Ride, Compression, self.ride_compression),
            (Mode::Ride, Rebound, self.ride_rebound),
            (Mode::Roll, Compression, self.roll_compression),
            (Mode::Roll, Rebound, self.roll_rebound),
        ]
    }

    fn get(&self, mode: Mode, direction: Direction) -> Option<f64> {
        self.all()
            .into_iter()
            .find(|(m, d, _)| *m == mode && *d == direction)
            .and_then(|(_, _, v)| v)
    }
}

impl AxleClickTable {
    /// An empty table for an axle.
    pub(crate) fn new(
        ch: &Channels,
        vehicle: &Vehicle,
        design: &Design,
        id: AxleId,
    ) -> AxleClickTable {
        let axle = vehicle.axle(id);
        let corner_model = &axle.corner.damper;
        let with_heave_damper =
            axle.heave_damper.is_some() && ch.heave.iter().any(|h| h.axle == id);
        let heave_damper = axle.heave_damper.as_ref().filter(|_| with_heave_damper);
        let heave_model = heave_damper.map(|h| h.damper.as_ref());
        let bucket = || ModeBucket::new(corner_model, heave_model);
        let axle_design = match id {
            AxleId::Front => &design.axles.front,
            AxleId::Rear => &design.axles.rear,
        };
        AxleClickTable {
            axle: id,
            corner_model: corner_model.clone(),
            heave_model: heave_damper.map(|h| h.damper.clone()),
            heave: [bucket(), bucket()],
            roll: [bucket(), bucket()],
            heave_critical: 2.0 * axle_design.critical_damping_ns_per_m,
            roll_critical: axle_design.critical_roll_damping_nms_per_rad,
            with_heave_damper,
            half_track: axle.track_m / 2.0,
            heave_damper_ratio: heave_damper.map(|h| h.motion_ratio.static_ratio()),
        }
    }

    /// One pass over `runs` of the axle's samples (the analysis fills its tables in the
    /// effective-damping pass instead).
    #[cfg(test)]
    pub(crate) fn build(
        ch: &Channels,
        vehicle: &Vehicle,
        design: &Design,
        id: AxleId,
        runs: &[(usize, usize)],
    ) -> AxleClickTable {
        let mut table = AxleClickTable::new(ch, vehicle, design, id);
        let corner = table.corner_model.clone();
        let heave = table.heave_model.clone();
        axle_samples(ch, vehicle, id, runs, |s| {
            let third = heave
                .as_deref()
                .zip(s.heave_damper_m_s)
                .map(|(model, v3)| DamperAt::new(model, v3));
            table.add(
                s,
                &DamperAt::new(&corner, s.damper_left_m_s),
                &DamperAt::new(&corner, s.damper_right_m_s),
                third.as_ref(),
            );
        });
        table
    }

    /// Adds one sample of the axle: its corner dampers where they are in the table, and
    /// the heave damper's where it takes part.
    pub(crate) fn add(
        &mut self,
        s: &AxleSample,
        left: &DamperAt,
        right: &DamperAt,
        third: Option<&DamperAt>,
    ) {
        let corner_model = self.corner_model.as_ref();
        let (mr_l, mr_r) = (s.motion_ratio_left, s.motion_ratio_right);
        let roll_rate = s.roll_rate_rad_s;
        let half_track = self.half_track;
        if roll_rate != 0.0 {
            let b = &mut self.roll[direction_index(roll_rate)];
            b.velocity_squared += roll_rate * roll_rate;
            // M phi' = (F_l/MR_l - F_r/MR_r) T/2 phi'.
            add_damper(
                &mut b.corner,
                corner_model,
                left,
                half_track * roll_rate / mr_l,
            );
            add_damper(
                &mut b.corner,
                corner_model,
                right,
                -half_track * roll_rate / mr_r,
            );
        }
        let v_heave = s.heave_velocity_m_s;
        if !s.heave_valid || v_heave == 0.0 {
            return;
        }
        let b = &mut self.heave[direction_index(v_heave)];
        b.velocity_squared += v_heave * v_heave;
        add_damper(&mut b.corner, corner_model, left, v_heave / mr_l);
        add_damper(&mut b.corner, corner_model, right, v_heave / mr_r);
        if let (Some(model), Some(ratio), Some(at)) =
            (self.heave_model.as_deref(), self.heave_damper_ratio, third)
        {
            add_damper(&mut b.heave, model, at, v_heave / ratio);
        }
    }

    /// The four ratios at a click choice (`heave` ignored without a heave damper).
    pub(crate) fn ratios(&self, corner: Clicks, heave: Option<Clicks>) -> AxleRatios {
        let heave = heave.filter(|_| self.with_heave_damper);
        let models = (self.corner_model.as_ref(), self.heave_model.as_deref());
        let zeta = |b: &ModeBucket, critical: f64| {
            b.coefficient(models, corner, heave).map(|c| c / critical)
        };
        AxleRatios {
            ride_compression: zeta(&self.heave[0], self.heave_critical),
            ride_rebound: zeta(&self.heave[1], self.heave_critical),
            roll_compression: zeta(&self.roll[0], self.roll_critical),
            roll_rebound: zeta(&self.roll[1], self.roll_critical),
        }
    }
}

/// One clicker change.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ClickChange {
    /// `corner` or `heave`.
    pub damper: &'static str,
    /// The clicker turned: compression or rebound.
    pub direction: Direction,
    /// Clicks now.
    pub from: u32,
    /// Clicks suggested.
    pub to: u32,
}

/// A click change for one figure off target.
#[derive(Clone, Debug, Serialize)]
pub struct Suggestion {
    /// The axle (serialised as `front` or `rear`).
    pub axle: AxleId,
    /// The mode (serialised as `ride (heave)` or `roll`).
    pub mode: Mode,
    /// The direction (serialised as `compression` or `rebound`).
    pub direction: Direction,
    /// The damping ratio zeta at the session's clicks (condition `all`).
    pub value: f64,
    /// Below or above the target band.
    pub verdict: Verdict,
    /// The target band of zeta in words, e.g. `0.60-0.80`.
    pub target: String,
    /// Empty when no click choice changes the figure.
    pub changes: Vec<ClickChange>,
    /// The axle's clicks with the changes made.
    pub clicks: AxleClicks,
    /// The figure at the suggested clicks.
    pub predicted: f64,
    /// Whether the suggested clicks bring the figure into the band (else: the closest).
    pub reaches_band: bool,
    /// All four of the axle's ratios at the suggested clicks.
    pub predicted_axle: AxleRatios,
    /// The suggestion as a sentence.
    pub text: String,
}

fn changes(from: AxleClicks, to: AxleClicks) -> Vec<ClickChange> {
    let mut out = Vec::new();
    let mut push = |damper, a: Clicks, b: Clicks| {
        for direction in Direction::BOTH {
            if a.get(direction) != b.get(direction) {
                out.push(ClickChange {
                    damper,
                    direction,
                    from: a.get(direction),
                    to: b.get(direction),
                });
            }
        }
    };
    push("corner", from.corner, to.corner);
    if let (Some(a), Some(b)) = (from.heave, to.heave) {
        push("heave", a, b);
    }
    out
}

/// Axles with at most this many click choices (32 setpoints on each of four clickers)
/// are searched exhaustively, O(N^4) at O(1) a choice and no memory; above it, among the
/// choices that change at most two clickers, O(N^2): an engineer changes one or two
/// clickers between runs. Both give the same suggestion whenever the best choice
/// changes at most two clickers.
pub const EXHAUSTIVE_COMBINATIONS: u64 = 1 << 20;

/// An axle's clickers: corner compression, corner rebound, heave compression, heave
/// rebound (the order ties are broken in).
const CLICKERS: usize = 4;

/// Setpoint indices of the four clickers (heave ones 0 and unused without a heave damper).
type ClickIndex = [usize; CLICKERS];

/// The axle's four figures (`AxleRatios::all` order) as separable sums over its clickers:
/// `parts[figure][clicker][k]` is that clicker's part of the figure's `sum(F v)` at its
/// `k`-th setpoint, independent of the other clickers. A figure at a click choice is
/// `(sum of its clickers' parts) / sum(v^2) / critical`: O(1).
struct Separable {
    /// Per clicker, its setpoints in increasing order (empty: not searched).
    setpoints: [Vec<u32>; CLICKERS],
    /// Per figure, per clicker, per setpoint: its part of `sum(F v)`.
    parts: [[Vec<f64>; CLICKERS]; 4],
    /// Per figure, `sum(v^2)` of its mode and direction.
    velocity_squared: [f64; 4],
    /// Per figure, the critical damping it is a ratio of.
    critical: [f64; 4],
    /// Whether the heave clickers take part.
    with_heave: bool,
}

impl Separable {
    fn new(table: &AxleClickTable) -> Separable {
        let corner = table.corner_model.as_ref();
        let heave = table
            .heave_model
            .as_deref()
            .filter(|_| table.with_heave_damper);
        let buckets = [
            &table.heave[0],
            &table.heave[1],
            &table.roll[0],
            &table.roll[1],
        ];
        let critical = [
            table.heave_critical,
            table.heave_critical,
            table.roll_critical,
            table.roll_critical,
        ];
        // Clicker -> (model, direction, which of the bucket's sums).
        let clicker = |c: usize| {
            let direction = Direction::BOTH[c % 2];
            match (c / 2, heave) {
                (0, _) => Some((corner, direction, false)),
                (_, Some(model)) => Some((model, direction, true)),
                _ => None,
            }
        };
        let setpoints = std::array::from_fn(|c| {
            clicker(c).map_or_else(Vec::new, |(model, d, _)| model.setpoints(d).collect())
        });
        let parts = std::array::from_fn(|f| {
            let bucket = buckets[f];
            std::array::from_fn(|c| {
                let Some((model, direction, is_heave)) = clicker(c) else {
                    return Vec::new();
                };
                let sums = if is_heave {
                    &bucket.heave
                } else {
                    &bucket.corner
                };
                let sums = &sums[c % 2];
                (0..model.setpoints(direction).count())
                    .map(|k| sums.at(model, direction, k).unwrap_or(f64::NAN))
                    .collect()
            })
        });
        Separable {
            setpoints,
            parts,
            velocity_squared: buckets.map(|b| b.velocity_squared),
            critical,
            with_heave: heave.is_some(),
        }
    }

    /// The clickers searched: the corner pair, and the heave pair with a heave damper.
    fn clickers(&self) -> usize {
        if self.with_heave {
            CLICKERS
        } else {
            2
        }
    }

    /// The setpoint indices of `clicks`; `None` if one is not in the table (the vehicle
    /// checks clicks against it, so only a caller's mistake).
    fn index_of(&self, clicks: AxleClicks) -> Option<ClickIndex> {
        let mut index = [0; CLICKERS];
        let heave = if self.with_heave {
            Some(clicks.heave?)
        } else {
            None
        };
        for (c, slot) in index.iter_mut().enumerate().take(self.clickers()) {
            let setpoint = match c / 2 {
                0 => clicks.corner,
                _ => heave?,
            }
            .get(Direction::BOTH[c % 2]);
            *slot = self.setpoints[c].iter().position(|&s| s == setpoint)?;
        }
        Some(index)
    }

    fn clicks(&self, index: ClickIndex) -> AxleClicks {
        let clicks = |first: usize| Clicks {
            compression: self.setpoints[first][index[first]],
            rebound: self.setpoints[first + 1][index[first + 1]],
        };
        AxleClicks {
            corner: clicks(0),
            heave: self.with_heave.then(|| clicks(2)),
        }
    }

    /// The four figures at a click choice, in `AxleRatios::all` order.
    fn figures(&self, index: ClickIndex) -> [Option<f64>; 4] {
        std::array::from_fn(|f| {
            if self.velocity_squared[f] <= 0.0 {
                return None;
            }
            let part = |c: usize| self.parts[f][c][index[c]];
            let mut sum = part(0) + part(1);
            if self.with_heave {
                sum += part(2) + part(3);
            }
            Some(sum / self.velocity_squared[f] / self.critical[f])
        })
    }

    fn ratios(&self, index: ClickIndex) -> AxleRatios {
        let [ride_compression, ride_rebound, roll_compression, roll_rebound] = self.figures(index);
        AxleRatios {
            ride_compression,
            ride_rebound,
            roll_compression,
            roll_rebound,
        }
    }

    /// How many click choices the axle has (widened: up to 256^4).
    fn combinations(&self) -> u64 {
        self.setpoints[..self.clickers()]
            .iter()
            .map(|s| s.len() as u64)
            .product()
    }

    /// The click choices searched: every one when there are at most `exhaustive_up_to`
    /// ([`EXHAUSTIVE_COMBINATIONS`]), else those that change at most two clickers from
    /// `current` (some more than once; the search's key does not depend on the order).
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

    /// Clickers changed and clicks moved (widened: setpoints are any u32) from `current`.
    fn distance(&self, current: ClickIndex, index: ClickIndex) -> (usize, u64) {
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
}

/// How a click choice ranks for one figure, best first: nearest the band, most of the
/// axle's figures inside, fewest clickers changed, fewest clicks, nearest the band
/// centre, then the lowest setpoints (corner compression first).
type Rank = (
    OrderedF64,
    std::cmp::Reverse<usize>,
    usize,
    u64,
    OrderedF64,
    ClickIndex,
);

/// For each figure that is off the band now, the best click choice and its ratios.
fn best_choices(
    figures: &Separable,
    targets: &Targets,
    current: ClickIndex,
    off_band: [bool; 4],
    exhaustive_up_to: u64,
) -> [Option<(ClickIndex, AxleRatios)>; 4] {
    let mut best: [Option<(Rank, ClickIndex)>; 4] = [None; 4];
    figures.for_each_candidate(current, exhaustive_up_to, |index| {
        let values = figures.figures(index);
        let inside = values
            .iter()
            .filter(|v| v.is_some_and(|v| targets.verdict(v) == Verdict::Inside))
            .count();
        let (moved, clicks_moved) = figures.distance(current, index);
        for (f, value) in values.iter().enumerate() {
            if !off_band[f] {
                continue;
            }
            let figure = value.unwrap_or(f64::INFINITY);
            let rank = (
                ordered(targets.distance(figure)),
                std::cmp::Reverse(inside),
                moved,
                clicks_moved,
                ordered((figure - targets.band_centre()).abs()),
                index,
            );
            if best[f].as_ref().is_none_or(|(b, _)| rank < *b) {
                best[f] = Some((rank, index));
            }
        }
    });
    best.map(|b| b.map(|(_, index)| (index, figures.ratios(index))))
}

/// Suggestions for every figure of the axle off the band at the current clicks.
/// `evidenced` says, per figure (ride compression, ride rebound, roll compression, roll
/// rebound), whether it has the evidence for a verdict: a figure with insufficient data
/// is not off the band and gets no suggestion (docs/analysis.md, "Verdicts and
/// evidence").
///
/// Among the click choices that put the figure inside the band, the one that keeps most
/// of the axle's four figures inside, then changes the fewest clickers, then the fewest
/// clicks, then lands nearest the band centre. When no choice reaches the band, the one
/// nearest it (same tie-breaks).
pub(crate) fn suggest(
    table: &AxleClickTable,
    vehicle: &Vehicle,
    current: AxleClicks,
    evidenced: [bool; 4],
) -> Vec<Suggestion> {
    let targets = &vehicle.targets;
    let current = AxleClicks {
        corner: current.corner,
        heave: current.heave.filter(|_| table.with_heave_damper),
    };
    let now = table.ratios(current.corner, current.heave);
    let mut off_band = now.all().map(|(_, _, value)| {
        value.is_some_and(|v| !matches!(targets.verdict(v), Verdict::Inside | Verdict::Unknown))
    });
    for (off, evidenced) in off_band.iter_mut().zip(evidenced) {
        *off &= evidenced;
    }
    if !off_band.contains(&true) {
        return Vec::new();
    }
    let figures = Separable::new(table);
    let Some(current_index) = figures.index_of(current) else {
        return Vec::new();
    };
    let best = best_choices(
        &figures,
        targets,
        current_index,
        off_band,
        EXHAUSTIVE_COMBINATIONS,
    );
    let band = format!(
        "{:.2}-{:.2}",
        targets.damping_ratio_min, targets.damping_ratio_max
    );
    let mut out = Vec::new();
    for ((mode, direction, value), best) in now.all().into_iter().zip(best) {
        let (Some(value), Some((index, ratios))) = (value, best) else {
            continue;
        };
        let verdict = targets.verdict(value);
        let clicks = figures.clicks(index);
        let predicted = ratios.get(mode, direction).unwrap_or(f64::NAN);
        let reaches_band = targets.verdict(predicted) == Verdict::Inside;
        let change_list = changes(current, clicks);
        let words = match verdict {
            Verdict::Above => "over-damped",
            _ => "under-damped",
        };
        let name = table.axle.as_str();
        let mut text =
            format!("{name} {mode} damping, {direction} {value:.2}, target {band}: {words}; ");
        if change_list.is_empty() {
            text += "no click in the dyno table changes it";
        } else {
            let moves: Vec<String> = change_list
                .iter()
                .map(|c| format!("{} {} {} -> {}", c.damper, c.direction, c.from, c.to))
                .collect();
            text += &format!("{} gives {predicted:.2}", moves.join(", "));
            if !reaches_band {
                text += " (the nearest the clicks reach)";
            }
            // What the change costs elsewhere on the axle: figures that leave the band.
            let costs: Vec<String> = now
                .all()
                .iter()
                .zip(ratios.all())
                .filter_map(|((m, d, before), (_, _, after))| {
                    let (b, a) = ((*before)?, after?);
                    let left = targets.verdict(b) == Verdict::Inside
                        && targets.verdict(a) != Verdict::Inside;
                    left.then(|| format!("{m} {d} {b:.2} -> {a:.2}"))
                })
                .collect();
            if !costs.is_empty() {
                text += &format!("; leaves the band: {}", costs.join(", "));
            }
        }
        out.push(Suggestion {
            axle: table.axle,
            mode,
            direction,
            value,
            verdict,
            target: band.clone(),
            changes: change_list,
            clicks,
            predicted,
            reaches_band,
            predicted_axle: ratios,
            text,
        });
    }
    out
}

/// Total order on finite-or-not floats for `min_by_key` (NaN sorts last).
fn ordered(x: f64) -> OrderedF64 {
    OrderedF64(if x.is_nan() { f64::INFINITY } else { x })
}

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
        self.0.total_cmp(&other.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signals::CornerSeries;

    /// The front axle in pure roll at a steady 50 mm/s of damper speed (a square wave),
    /// the rear standing still, no heave pots.
    fn pure_roll_front(vehicle: &Vehicle) -> Channels {
        let n = 2000;
        let mr = vehicle.front.corner.damper_motion_ratio.static_ratio();
        let square: Vec<f64> = (0..n)
            .map(|i| if (i / 100) % 2 == 0 { 50.0 } else { -50.0 })
            .collect();
        let corner = |name, _axle: AxleId, damper: Vec<f64>, ratio: f64| {
            CornerSeries::new(
                name,
                vec![0.0; n],
                damper,
                shocklog_vehicle::MotionRatio::constant(ratio),
            )
        };
        let still = vec![0.0; n];
        Channels::for_tests(
            500.0,
            [
                corner("FL", AxleId::Front, square.clone(), mr),
                corner("FR", AxleId::Front, square.iter().map(|v| -v).collect(), mr),
                corner("RL", AxleId::Rear, still.clone(), 1.09),
                corner("RR", AxleId::Rear, still, 1.09),
            ],
            [
                vehicle.front.track_m * 1000.0,
                vehicle.rear.track_m * 1000.0,
            ],
        )
    }

    #[test]
    fn pure_roll_ratios_follow_the_hand_formula_and_the_suggestion_reaches_the_band() {
        // Pure roll at |v| = 50 mm/s: one damper in compression, the other in rebound, so
        // C_roll = (C_c + C_r) T^2 / (4 MR^2) in both roll directions. Front: T 1.25 m,
        // MR 1.10, Cc_roll 1227.07 N*m*s/rad. C3/R4 at 50 mm/s: 980 + 1280 = 2260 N*s/m,
        // zeta 2260 * 1.5625 / 4.84 / 1227.07 = 0.595 (under the 0.65-0.70 band).
        let vehicle = shocklog_vehicle::default_vehicle().unwrap();
        let design = shocklog_vehicle::design::design(&vehicle);
        let ch = pure_roll_front(&vehicle);
        let table = AxleClickTable::build(&ch, &vehicle, &design, AxleId::Front, &[(0, ch.len)]);
        let critical = design.axles.front.critical_roll_damping_nms_per_rad;
        let zeta = |sum: f64| sum * 1.25 * 1.25 / (4.0 * 1.1 * 1.1) / critical;
        let c3r4 = Clicks {
            compression: 3,
            rebound: 4,
        };
        let now = table.ratios(c3r4, None);
        assert!(
            (now.roll_compression.unwrap() - zeta(2260.0)).abs() < 1e-9,
            "{now:?}"
        );
        assert!((now.roll_rebound.unwrap() - zeta(2260.0)).abs() < 1e-9);
        assert!((zeta(2260.0) - 0.5946).abs() < 1e-3);
        assert_eq!(now.ride_compression, None, "no heave pot: no heave mode");
        // The same figure as the effective-damping pass at the fitted clicks.
        let effective = crate::by_condition::effective_by_condition(
            &ch,
            &vehicle,
            &crate::histogram::Bootstrap::default(),
            &design,
            &[crate::ConditionKey::All],
            &[],
            &vec![crate::histogram::UNLABELLED; ch.len],
        );
        let roll = effective.0[0].axles.front.roll.compression.unwrap().zeta;
        assert!((roll - zeta(2260.0)).abs() < 1e-9, "{roll}");
        // The only in-band pair at 50 mm/s is C1/R5: 420 + 2160 = 2580, zeta 0.679
        // (C4/R2 gives 2420 -> 0.637, C2/R5 2840 -> 0.747, C4/R3 2800 -> 0.737).
        let current = AxleClicks {
            corner: c3r4,
            heave: vehicle.front.heave_damper.as_ref().map(|h| h.clicks),
        };
        let suggestions = suggest(&table, &vehicle, current, [true; 4]);
        assert_eq!(suggestions.len(), 2, "roll compression and rebound");
        // A figure without the evidence for a verdict is not off the band.
        let roll_rebound_only = suggest(&table, &vehicle, current, [true, true, false, true]);
        assert_eq!(roll_rebound_only.len(), 1);
        assert_eq!(roll_rebound_only[0].direction, Direction::Rebound);
        assert!(suggest(&table, &vehicle, current, [false; 4]).is_empty());
        let s = &suggestions[0];
        assert_eq!((s.mode, s.direction), (Mode::Roll, Direction::Compression));
        assert!(s.reaches_band);
        assert_eq!(
            (s.clicks.corner.compression, s.clicks.corner.rebound),
            (1, 5),
            "{s:?}"
        );
        assert!((s.predicted - zeta(2580.0)).abs() < 1e-9);
        assert!((s.predicted - 0.679).abs() < 1e-3);
        assert_eq!(
            s.text,
            "front roll damping, compression 0.59, target 0.65-0.70: under-damped; \
             corner compression 3 -> 1, corner rebound 4 -> 5 gives 0.68"
        );
    }

    /// A [`Separable`] with pseudo-random parts (a fixed LCG), `n` setpoints per clicker
    /// numbered from `first`.
    fn random_figures(seed: u64, n: usize, first: u32) -> Separable {
        let mut state = seed;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let setpoints = std::array::from_fn(|_| (0..n as u32).map(|k| first + k).collect());
        let parts =
            std::array::from_fn(|_| std::array::from_fn(|_| (0..n).map(|_| next()).collect()));
        Separable {
            setpoints,
            parts,
            velocity_squared: [1.0; 4],
            critical: [2.0; 4],
            with_heave: true,
        }
    }

    #[test]
    fn the_pair_search_agrees_with_the_exhaustive_one_when_two_clickers_suffice() {
        let targets = shocklog_vehicle::default_vehicle().unwrap().targets;
        let (mut agreed, mut wider) = (0, 0);
        for seed in 0..200 {
            let figures = random_figures(seed, 6, 1);
            let current = [seed as usize % 6, 2, 3, (seed as usize / 6) % 6];
            let off_band = [true; 4];
            let exhaustive = best_choices(&figures, &targets, current, off_band, u64::MAX);
            let pairs = best_choices(&figures, &targets, current, off_band, 0);
            for (e, p) in exhaustive.iter().zip(&pairs) {
                let (e, p) = (e.unwrap().0, p.unwrap().0);
                if figures.distance(current, e).0 <= 2 {
                    assert_eq!(e, p, "seed {seed}");
                    agreed += 1;
                } else {
                    assert!(figures.distance(current, p).0 <= 2);
                    wider += 1;
                }
            }
        }
        // Both kinds occur, so the comparison means something.
        assert!(agreed > 100 && wider > 0, "{agreed} {wider}");
    }

    /// Regression (issue 13 item 13): setpoints 1 and 3000000000 on every clicker; the
    /// clicks moved summed in u32 overflowed.
    #[test]
    fn clicks_moved_are_summed_wide() {
        let mut figures = random_figures(7, 2, 1);
        for setpoints in &mut figures.setpoints {
            setpoints[1] = 3_000_000_000;
        }
        assert_eq!(figures.distance([0; 4], [1; 4]), (4, 4 * 2_999_999_999));
        let targets = shocklog_vehicle::default_vehicle().unwrap().targets;
        let best = best_choices(&figures, &targets, [0; 4], [true; 4], u64::MAX);
        assert!(best.iter().all(Option::is_some));
    }
}
