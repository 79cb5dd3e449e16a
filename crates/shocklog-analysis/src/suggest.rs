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
        let row = model.forces(direction, setpoint)?;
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

    fn inside(&self, targets: &Targets) -> usize {
        self.all()
            .iter()
            .filter(|(_, _, v)| v.is_some_and(|v| targets.verdict(v) == Verdict::Inside))
            .count()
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

fn every_clicks(model: &DamperModel) -> Vec<Clicks> {
    let mut out = Vec::new();
    for compression in model.setpoints(Direction::Compression) {
        for rebound in model.setpoints(Direction::Rebound) {
            out.push(Clicks {
                compression,
                rebound,
            });
        }
    }
    out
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

fn click_distance(from: AxleClicks, to: AxleClicks) -> (usize, u32) {
    let c = changes(from, to);
    (c.len(), c.iter().map(|c| c.from.abs_diff(c.to)).sum())
}

/// Suggestions for every figure of the axle off the band at the current clicks.
///
/// Among the click choices that put the figure inside the band, the one that keeps most
/// of the axle's four figures inside, then changes the fewest clickers, then the fewest
/// clicks, then lands nearest the band centre. When no choice reaches the band, the one
/// nearest it (same tie-breaks).
pub(crate) fn suggest(
    table: &AxleClickTable,
    vehicle: &Vehicle,
    current: AxleClicks,
) -> Vec<Suggestion> {
    let targets = &vehicle.targets;
    let axle = vehicle.axle(table.axle);
    let heave_clicks = match (&axle.heave_damper, table.with_heave_damper) {
        (Some(hd), true) => every_clicks(&hd.damper).into_iter().map(Some).collect(),
        _ => vec![None],
    };
    let current = AxleClicks {
        corner: current.corner,
        heave: current.heave.filter(|_| table.with_heave_damper),
    };
    let mut candidates: Vec<(AxleClicks, AxleRatios)> = Vec::new();
    for corner in every_clicks(&axle.corner.damper) {
        for heave in &heave_clicks {
            let clicks = AxleClicks {
                corner,
                heave: *heave,
            };
            candidates.push((clicks, table.ratios(corner, *heave)));
        }
    }
    let now = table.ratios(current.corner, current.heave);
    let band = format!(
        "{:.2}-{:.2}",
        targets.damping_ratio_min, targets.damping_ratio_max
    );
    let mut out = Vec::new();
    for (mode, direction, value) in now.all() {
        let Some(value) = value else { continue };
        let verdict = targets.verdict(value);
        if verdict == Verdict::Inside || verdict == Verdict::Unknown {
            continue;
        }
        let key = |(clicks, ratios): &(AxleClicks, AxleRatios)| {
            let figure = ratios.get(mode, direction).unwrap_or(f64::INFINITY);
            let (moved, clicks_moved) = click_distance(current, *clicks);
            (
                ordered(targets.distance(figure)),
                std::cmp::Reverse(ratios.inside(targets)),
                moved,
                clicks_moved,
                ordered((figure - targets.band_centre()).abs()),
            )
        };
        let Some((clicks, ratios)) = candidates.iter().min_by_key(|c| key(c)).cloned() else {
            continue;
        };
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
        let suggestions = suggest(&table, &vehicle, current);
        assert_eq!(suggestions.len(), 2, "roll compression and rebound");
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
}
