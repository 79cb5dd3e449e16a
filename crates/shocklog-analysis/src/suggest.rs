//! One click setting per axle: the session's measured velocities evaluated through the
//! dyno curves at every click, with the same energy-equivalent formula as `effective`,
//! and the setting that brings all of the axle's damping figures nearest the band
//! together (`shocklog_vehicle::click_search`).
//!
//! `sum(F v)` of a mode is a sum over the dampers of the axle, and each damper's force
//! depends on one clicker setting only (the one of the direction it moves in), so one
//! pass over the samples tabulates, per mode direction, damper and setpoint, that
//! setpoint's share of `sum(F v)`. Every figure is then separable over the clickers, and
//! the whole click range is searched without another pass.

use super::effective::DamperAt;
#[cfg(test)]
use crate::kinematics::axle_samples;
use crate::kinematics::AxleSample;
use crate::signals::Channels;
use crate::summary::AxleClicks;
use serde::Serialize;
use shocklog_vehicle::click_search::{
    joint_best_where, rebound_above_compression, ClickIndex, ClickSpace, Figure,
    EXHAUSTIVE_COMBINATIONS, TIE_TOLERANCE,
};
use shocklog_vehicle::damper::{Clicks, DamperModel, Direction};
use shocklog_vehicle::design::Design;
use shocklog_vehicle::{AxleId, Vehicle, Verdict};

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

    #[cfg(test)]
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
    #[cfg(test)]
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
    /// Ride: the axle's heave mode (`ride`).
    Ride,
    /// Roll (`roll`).
    Roll,
}

impl Mode {
    /// Both modes, ride first.
    pub const BOTH: [Mode; 2] = [Mode::Ride, Mode::Roll];

    /// `ride` or `roll`, as the summary and the report write it.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Ride => "ride",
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
#[cfg(test)]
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

    /// The four ratios at a click choice (`heave` ignored without a heave damper): the
    /// tests' check of the tables against the hand formula.
    #[cfg(test)]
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

/// The direction a damping figure is taken in: one of the two, or both together (roll,
/// where the car makes the two no different).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FigureDirection {
    /// Compression (mode velocity positive).
    Compression,
    /// Rebound (mode velocity negative).
    Rebound,
    /// Both directions in one coefficient.
    Both,
}

impl FigureDirection {
    /// `compression`, `rebound` or `both`.
    pub fn as_str(self) -> &'static str {
        match self {
            FigureDirection::Compression => "compression",
            FigureDirection::Rebound => "rebound",
            FigureDirection::Both => "both",
        }
    }
}

/// One of an axle's damping figures: a mode and a direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FigureId {
    /// Ride or roll.
    pub mode: Mode,
    /// Compression, rebound, or both.
    pub direction: FigureDirection,
}

impl FigureId {
    /// `ride compression`, `roll` (both directions), `roll rebound`.
    pub fn name(self) -> String {
        match self.direction {
            FigureDirection::Both => self.mode.as_str().to_owned(),
            d => format!("{} {}", self.mode, d.as_str()),
        }
    }
}

/// The prediction error of a recommended setting: the largest difference between a
/// figure re-measured on a session simulated at the recommended clicks (same road and
/// driver) and its prediction from the session before, over the simulator's scenarios
/// (docs/analysis.md, "Closed loop"; `cargo test -p shocklog-sim closed_loop` measures
/// it).
pub const EXPECTED_ERROR: f64 = 0.03;

/// One figure of an axle's setup, now and at the recommended clicks.
#[derive(Clone, Debug, Serialize)]
pub struct SetupFigure {
    /// `ride` or `roll`.
    pub mode: Mode,
    /// `compression`, `rebound` or `both`.
    pub direction: FigureDirection,
    /// The damping ratio at the session's clicks (condition `all`).
    pub current: f64,
    /// The damping ratio predicted at the recommended clicks.
    pub predicted: f64,
    /// Whether the prediction is inside the target band.
    pub in_band: bool,
    /// Whether the figure has the evidence for a verdict (docs/analysis.md, "Verdicts
    /// and evidence"): a figure without it is predicted, not aimed at.
    pub evidenced: bool,
}

impl SetupFigure {
    /// Which figure it is.
    pub fn id(&self) -> FigureId {
        FigureId {
            mode: self.mode,
            direction: self.direction,
        }
    }
}

/// One axle's recommended setting against all its figures at once.
#[derive(Clone, Debug, Serialize)]
pub struct AxleSetup {
    /// The clicks the session was logged at.
    pub current: AxleClicks,
    /// The clicks recommended (the current ones when nothing needs to change).
    pub recommended: AxleClicks,
    /// Every figure of the axle, current and predicted.
    pub figures: Vec<SetupFigure>,
    /// Whether every figure with the evidence for a verdict is predicted in the band
    /// (false when no figure has it).
    pub reaches_band: bool,
    /// Clicks moved from the current setting, summed over the clickers.
    pub clicks_changed: u64,
    /// Clickers turned.
    pub clickers_changed: usize,
    /// How far a re-measured aimed-at figure lies from its prediction
    /// ([`EXPECTED_ERROR`]; predicted-only figures can be further off).
    pub expected_error: f64,
    /// The recommendation as `--clicks` takes it (`front.corner=1/5,front.heave=5/5`).
    pub clicks: String,
    /// Per figure out of the band at the recommended clicks, why no setting brings it in.
    pub out_of_band: Vec<String>,
    /// The recommendation in one line.
    pub text: String,
}

/// The axle's figures: ride compression and rebound where the ride mode moved, roll as
/// one figure unless `split_roll` (the car makes the two directions differ).
fn axle_figures(
    table: &AxleClickTable,
    split_roll: bool,
) -> Vec<(FigureId, Vec<&ModeBucket>, f64)> {
    use FigureDirection::{Both, Compression, Rebound};
    let id = |mode, direction| FigureId { mode, direction };
    let mut out = vec![
        (
            id(Mode::Ride, Compression),
            vec![&table.heave[0]],
            table.heave_critical,
        ),
        (
            id(Mode::Ride, Rebound),
            vec![&table.heave[1]],
            table.heave_critical,
        ),
    ];
    if split_roll {
        out.push((
            id(Mode::Roll, Compression),
            vec![&table.roll[0]],
            table.roll_critical,
        ));
        out.push((
            id(Mode::Roll, Rebound),
            vec![&table.roll[1]],
            table.roll_critical,
        ));
    } else {
        out.push((
            id(Mode::Roll, Both),
            vec![&table.roll[0], &table.roll[1]],
            table.roll_critical,
        ));
    }
    out.retain(|(_, buckets, _)| buckets.iter().map(|b| b.velocity_squared).sum::<f64>() > 0.0);
    out
}

impl AxleClickTable {
    /// The clickers' setpoints: the corner pair, and the heave pair when the heave damper
    /// takes part.
    fn space(&self) -> ClickSpace {
        let corner = self.corner_model.as_ref();
        let heave = self
            .heave_model
            .as_deref()
            .filter(|_| self.with_heave_damper);
        ClickSpace {
            setpoints: std::array::from_fn(|c| {
                let direction = Direction::BOTH[c % 2];
                match (c / 2, heave) {
                    (0, _) => corner.setpoints(direction).collect(),
                    (_, Some(model)) => model.setpoints(direction).collect(),
                    _ => Vec::new(),
                }
            }),
        }
    }

    /// A figure over `buckets` (one mode, one or both directions) as separable parts.
    fn figure(&self, buckets: &[&ModeBucket], critical: f64, searched: bool) -> Figure {
        let corner = self.corner_model.as_ref();
        let heave = self
            .heave_model
            .as_deref()
            .filter(|_| self.with_heave_damper);
        let velocity_squared: f64 = buckets.iter().map(|b| b.velocity_squared).sum();
        let parts = std::array::from_fn(|c| {
            let direction = Direction::BOTH[c % 2];
            let (model, is_heave) = match (c / 2, heave) {
                (0, _) => (corner, false),
                (_, Some(model)) => (model, true),
                _ => return Vec::new(),
            };
            (0..model.setpoints(direction).count())
                .map(|k| {
                    buckets
                        .iter()
                        .map(|b| {
                            let sums = if is_heave { &b.heave } else { &b.corner };
                            sums[c % 2].at(model, direction, k).unwrap_or(f64::NAN)
                        })
                        .sum()
                })
                .collect()
        });
        Figure {
            parts,
            scale: 1.0 / (velocity_squared * critical),
            searched,
        }
    }
}

/// `C3->1 R4->5` for the clickers that move, or `None` when neither does.
fn moves(from: Clicks, to: Clicks) -> Option<String> {
    let mut out = Vec::new();
    for (letter, a, b) in [
        ("C", from.compression, to.compression),
        ("R", from.rebound, to.rebound),
    ] {
        if a != b {
            out.push(format!("{letter}{a}->{b}"));
        }
    }
    (!out.is_empty()).then(|| out.join(" "))
}

/// The axle's part of a `--clicks` spec: `front.corner=1/5,front.heave=5/5`, or
/// `front.heave=none` for an axle without a heave damper (so a rerun on a vehicle file
/// that has one reproduces the car as analysed).
pub fn clicks_spec(axle: AxleId, clicks: &AxleClicks) -> String {
    let name = axle.as_str();
    let heave = clicks.heave.map_or("none".to_owned(), |h| {
        format!("{}/{}", h.compression, h.rebound)
    });
    format!(
        "{name}.corner={}/{},{name}.heave={heave}",
        clicks.corner.compression, clicks.corner.rebound
    )
}

/// The one setting recommended for an axle: all its figures searched jointly
/// (`click_search::joint_best`), the figures without the evidence for a verdict predicted
/// but not aimed at. `evidenced(figure)` says whether a figure has that evidence;
/// `split_roll` whether roll is two figures (compression and rebound differ beyond their
/// intervals) rather than one. `None` when the axle has no figure (no motion) or its
/// clicks are not in the dyno table.
pub(crate) fn axle_setup(
    table: &AxleClickTable,
    vehicle: &Vehicle,
    current: AxleClicks,
    split_roll: bool,
    evidenced: impl Fn(FigureId) -> bool,
) -> Option<AxleSetup> {
    let targets = &vehicle.targets;
    let space = table.space();
    let heave_now = current.heave.filter(|_| space.with_heave());
    let current_setpoints = [
        current.corner.compression,
        current.corner.rebound,
        heave_now.map_or(0, |h| h.compression),
        heave_now.map_or(0, |h| h.rebound),
    ];
    let current_index = space.index_of(current_setpoints)?;
    let ids = axle_figures(table, split_roll);
    if ids.is_empty() {
        return None;
    }
    let figures: Vec<Figure> = ids
        .iter()
        .map(|(id, buckets, critical)| table.figure(buckets, *critical, evidenced(*id)))
        .collect();
    // Rebound damping above compression on every damper at the design's selection
    // velocity (the paper's convention, as `design` keeps it; over every setting when
    // none satisfies it).
    let v = targets.selection_velocity_m_s;
    let heave_model = table.heave_model.as_deref().filter(|_| space.with_heave());
    let allowed = |index: ClickIndex| {
        let at = |c: usize| space.setpoint(index, c);
        rebound_above_compression(&table.corner_model, at(0), at(1), v)
            && heave_model.is_none_or(|m| rebound_above_compression(m, at(2), at(3), v))
    };
    let choice = joint_best_where(
        &space,
        &figures,
        targets,
        current_index,
        EXHAUSTIVE_COMBINATIONS,
        &allowed,
    )?;
    let clicks_at = |index: ClickIndex| AxleClicks {
        corner: Clicks {
            compression: space.setpoint(index, 0),
            rebound: space.setpoint(index, 1),
        },
        heave: if space.with_heave() {
            Some(Clicks {
                compression: space.setpoint(index, 2),
                rebound: space.setpoint(index, 3),
            })
        } else {
            current.heave
        },
    };
    let recommended = clicks_at(choice.index);
    let in_band = |v: f64| targets.verdict(v) == Verdict::Inside;
    let setup_figures: Vec<SetupFigure> = ids
        .iter()
        .zip(&figures)
        .zip(&choice.values)
        .map(|(((id, _, _), figure), predicted)| SetupFigure {
            mode: id.mode,
            direction: id.direction,
            current: figure.value(&space, current_index),
            predicted: *predicted,
            in_band: in_band(*predicted),
            evidenced: figure.searched,
        })
        .collect();
    // With nothing aimed at, nothing is reached.
    let reaches_band = setup_figures.iter().any(|f| f.evidenced)
        && setup_figures.iter().all(|f| !f.evidenced || f.in_band);

    // Why a figure stays out: beyond what the clicks reach, or in conflict with others.
    let mut out_of_band = Vec::new();
    let names: Vec<String> = ids.iter().map(|(id, _, _)| id.name()).collect();
    for (f, figure) in setup_figures.iter().enumerate() {
        if !figure.evidenced {
            let (now, then) = (
                targets.distance(figure.current),
                targets.distance(figure.predicted),
            );
            if then > now + TIE_TOLERANCE {
                out_of_band.push(format!(
                    "{} {} has too little data for a verdict; the setting moves it from \
                     {:.2} to {:.2}, the price of bringing the others nearer the band",
                    table.axle.as_str(),
                    names[f],
                    figure.current,
                    figure.predicted
                ));
            }
            continue;
        }
        if figure.in_band {
            continue;
        }
        let [low, high] = choice.reach[f];
        let name = format!("{} {}", table.axle.as_str(), names[f]);
        let side = if figure.predicted < targets.damping_ratio_min {
            "below"
        } else {
            "above"
        };
        if high < targets.damping_ratio_min || low > targets.damping_ratio_max {
            out_of_band.push(format!(
                "{name} {:.2} stays {side} the band: the dyno table's clicks reach {low:.2}-{high:.2} only",
                figure.predicted
            ));
            continue;
        }
        let (alone, at) = &choice.alone[f];
        if !in_band(at[f]) {
            // The clicks step over the band: no setting puts the figure in it.
            out_of_band.push(format!(
                "{name} {:.2} stays {side} the band: the clicks step over it (the nearest, \
                 {:.2}, at {})",
                figure.predicted,
                at[f],
                setting_words(&clicks_at(*alone))
            ));
            continue;
        }
        // What the figure's own best setting costs: aimed-at figures it takes out of the
        // band, predicted-only ones it makes worse.
        let costs: Vec<String> = at
            .iter()
            .enumerate()
            .filter(|&(g, v)| {
                g != f
                    && if setup_figures[g].evidenced {
                        !in_band(*v)
                    } else {
                        targets.distance(*v) > targets.distance(setup_figures[g].current)
                    }
            })
            .map(|(g, v)| format!("{} {v:.2}", names[g]))
            .collect();
        let at_clicks = clicks_at(*alone);
        let mut why = format!(
            "{name} {:.2} stays {side} the band: the band needs {}, which puts {} out of it",
            figure.predicted,
            setting_words(&at_clicks),
            costs.join(", ")
        );
        let conflict_is_ride_roll =
            ids[f].0.mode == Mode::Roll || costs.iter().any(|c| c.starts_with("roll"));
        if !space.with_heave() && conflict_is_ride_roll {
            why += " (without a heave damper ride and roll share the corner clickers)";
        }
        out_of_band.push(why);
    }

    let name = table.axle.as_str();
    let mut changes = Vec::new();
    if let Some(m) = moves(current.corner, recommended.corner) {
        changes.push(format!("corner {m}"));
    }
    if let (Some(a), Some(b)) = (current.heave, recommended.heave) {
        if let Some(m) = moves(a, b) {
            changes.push(format!("heave {m}"));
        }
    }
    let what = if changes.is_empty() {
        format!("keep {}", setting_words(&current))
    } else {
        changes.join(", ")
    };
    let ride: Vec<String> = setup_figures
        .iter()
        .filter(|f| f.mode == Mode::Ride)
        .map(|f| format!("{:.2}", f.predicted))
        .collect();
    let roll: Vec<String> = setup_figures
        .iter()
        .filter(|f| f.mode == Mode::Roll)
        .map(|f| format!("{:.2}", f.predicted))
        .collect();
    let mut values = Vec::new();
    if !ride.is_empty() {
        values.push(format!("ride {}", ride.join("/")));
    }
    if !roll.is_empty() {
        values.push(format!("roll {}", roll.join("/")));
    }
    let thin: Vec<&str> = names
        .iter()
        .zip(&setup_figures)
        .filter(|(_, f)| !f.evidenced)
        .map(|(n, _)| n.as_str())
        .collect();
    let status = if !setup_figures.iter().any(|f| f.evidenced) {
        "no figure has the evidence for a verdict".to_owned()
    } else if setup_figures.iter().all(|f| f.in_band) {
        "all in band".to_owned()
    } else if reaches_band {
        let inside: Vec<&str> = names
            .iter()
            .zip(&setup_figures)
            .filter(|(_, f)| f.evidenced)
            .map(|(n, _)| n.as_str())
            .collect();
        format!("{} in band", inside.join(", "))
    } else {
        let out: Vec<&str> = names
            .iter()
            .zip(&setup_figures)
            .filter(|(_, f)| f.evidenced && !f.in_band)
            .map(|(n, _)| n.as_str())
            .collect();
        format!("{} out of band", out.join(", "))
    };
    let thin_words = if thin.is_empty() || !setup_figures.iter().any(|f| f.evidenced) {
        String::new()
    } else {
        format!("; {}: too little data, predicted only", thin.join(", "))
    };
    let mut capitalised = name.to_owned();
    if let Some(first) = capitalised.get_mut(0..1) {
        first.make_ascii_uppercase();
    }
    let text = format!(
        "{capitalised} setup: {what}: {} ({status}{thin_words})",
        values.join(", ")
    );
    Some(AxleSetup {
        current,
        clicks: clicks_spec(table.axle, &recommended),
        recommended,
        figures: setup_figures,
        reaches_band,
        clicks_changed: choice.clicks_moved,
        clickers_changed: choice.clickers_moved,
        expected_error: EXPECTED_ERROR,
        out_of_band,
        text,
    })
}

/// `corner C3 R4, heave C5 R6`.
fn setting_words(clicks: &AxleClicks) -> String {
    let mut s = format!(
        "corner C{} R{}",
        clicks.corner.compression, clicks.corner.rebound
    );
    if let Some(h) = clicks.heave {
        s += &format!(", heave C{} R{}", h.compression, h.rebound);
    }
    s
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
        let heave = vehicle.front.heave_damper.as_ref().map(|h| h.clicks);
        let current = AxleClicks {
            corner: c3r4,
            heave,
        };
        let setup = axle_setup(&table, &vehicle, current, false, |_| true).unwrap();
        // No heave pot: no ride figure; roll as one figure (both directions).
        assert_eq!(setup.figures.len(), 1, "{setup:?}");
        let roll = &setup.figures[0];
        assert_eq!(
            (roll.mode, roll.direction),
            (Mode::Roll, FigureDirection::Both)
        );
        assert!((roll.current - zeta(2260.0)).abs() < 1e-9);
        assert!((roll.predicted - zeta(2580.0)).abs() < 1e-9);
        assert!((roll.predicted - 0.679).abs() < 1e-3);
        assert!(roll.in_band && setup.reaches_band);
        assert_eq!(
            (
                setup.recommended.corner.compression,
                setup.recommended.corner.rebound
            ),
            (1, 5)
        );
        assert_eq!((setup.clicks_changed, setup.clickers_changed), (3, 2));
        let h = heave.unwrap();
        assert_eq!(
            setup.clicks,
            format!(
                "front.corner=1/5,front.heave={}/{}",
                h.compression, h.rebound
            )
        );
        assert_eq!(
            setup.text,
            "Front setup: corner C3->1 R4->5: roll 0.68 (all in band)"
        );
        // Split into its directions, both roll figures are the same and so is the setting.
        let split = axle_setup(&table, &vehicle, current, true, |_| true).unwrap();
        assert_eq!(split.figures.len(), 2);
        assert_eq!(split.recommended.corner, setup.recommended.corner);
        assert_eq!(
            split.text,
            "Front setup: corner C3->1 R4->5: roll 0.68/0.68 (all in band)"
        );
        // A figure without the evidence for a verdict is predicted, not aimed at.
        let thin = axle_setup(&table, &vehicle, current, false, |_| false).unwrap();
        assert_eq!(thin.recommended.corner, c3r4);
        assert_eq!(thin.clicks_changed, 0);
        assert_eq!(
            thin.text,
            format!(
                "Front setup: keep corner C3 R4, heave C{} R{}: roll 0.59 \
                 (no figure has the evidence for a verdict)",
                h.compression, h.rebound
            )
        );
    }

    #[test]
    fn a_roll_target_beyond_the_clicks_says_what_they_reach() {
        // The band raised to 5-6: no setting reaches it; the nearest is the stiffest,
        // and the reason names what the clicks reach.
        let mut vehicle = shocklog_vehicle::default_vehicle().unwrap();
        vehicle.targets.damping_ratio_min = 5.0;
        vehicle.targets.damping_ratio_max = 6.0;
        let design = shocklog_vehicle::design::design(&vehicle);
        let ch = pure_roll_front(&vehicle);
        let table = AxleClickTable::build(&ch, &vehicle, &design, AxleId::Front, &[(0, ch.len)]);
        let current = AxleClicks {
            corner: Clicks {
                compression: 3,
                rebound: 4,
            },
            heave: None,
        };
        let setup = axle_setup(&table, &vehicle, current, false, |_| true).unwrap();
        assert!(!setup.reaches_band);
        assert_eq!(setup.out_of_band.len(), 1, "{setup:?}");
        let reach_high = setup.figures[0].predicted;
        assert!(
            setup.out_of_band[0].starts_with(&format!(
                "front roll {reach_high:.2} stays below the band: the dyno table's clicks reach "
            )),
            "{}",
            setup.out_of_band[0]
        );
        assert!(setup.text.ends_with("(roll out of band)"), "{}", setup.text);
    }
}
