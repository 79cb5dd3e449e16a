//! The click choice: for both layouts (without and with a heave damper) one setting of
//! the axle's clickers that brings its three figures at the selection velocity (ride
//! compression, ride rebound, roll) nearest the band together, the figures it leaves out
//! of band and why, and the clicks fitted now.
//!
//! The search is `analyse`'s (`click_search::joint_best`): at one velocity every figure is
//! a sum of one part per clicker (ride: the corner ratio plus half the heave ratio of that
//! direction; roll: the corner compression part plus the corner rebound part), so the
//! design builds the [`Figure`]s from the dyno model at the selection velocity and
//! searches the corner pair (without a heave damper) or all four clickers (with one),
//! ties broken by the fewest clicks from the vehicle file's. The paper's rule of rebound
//! damping above compression ties two clickers together, which the separable figures
//! cannot express, so it filters the candidates (`joint_best_where`).

use super::axle::AxleCalc;
use crate::click_search::{
    joint_best_where, rebound_above_compression, ClickIndex, ClickSpace, Figure, JointChoice,
    CLICKERS, EXHAUSTIVE_COMBINATIONS,
};
use crate::damper::{Clicks, DamperModel, Direction};
use crate::Verdict;
use serde::Serialize;

/// The recommended clicks of an axle, for both layouts.
#[derive(Clone, Debug, Serialize)]
pub struct Recommended {
    /// Corner dampers alone: the corner pair searched for ride and roll together.
    pub without_heave_damper: Layout,
    /// Corner and heave clickers searched together for ride and roll; `None` without a
    /// heave damper.
    pub with_heave_damper: Option<Layout>,
}

/// A click choice with the ratios it gives at the selection velocity.
#[derive(Clone, Debug, Serialize)]
pub struct Layout {
    /// Corner damper clicks.
    pub corner: Clicks,
    /// Heave damper clicks; `None` in the layout without a heave damper.
    pub heave: Option<Clicks>,
    /// Ride damping ratio in compression (total with a heave damper).
    pub ride_compression_ratio: f64,
    /// Ride damping ratio in rebound (total with a heave damper).
    pub ride_rebound_ratio: f64,
    /// Roll damping ratio.
    pub roll_ratio: f64,
    /// Roll ratio over the tabulated velocities, lowest and highest.
    pub roll_ratio_range: [f64; 2],
    /// The compression ride ratio against the target band.
    pub ride_compression_verdict: Verdict,
    /// The rebound ride ratio against the target band.
    pub ride_rebound_verdict: Verdict,
    /// The roll ratio against the target band.
    pub roll_verdict: Verdict,
    /// Whether all three figures are in the band at these clicks.
    pub reaches_band: bool,
    /// Clicks moved from the vehicle file's setting, summed over the layout's clickers.
    pub clicks_changed: u64,
    /// Per figure out of band, why: beyond what the clicks reach, or what bringing it in
    /// alone would need and which figures that puts out.
    pub out_of_band: Vec<String>,
    /// One line for the engineer: clicks, ratios, band, the figures on target and those
    /// still out of band.
    pub statement: String,
}

/// The clicks fitted now (from the vehicle file) and what they give.
#[derive(Clone, Debug, Serialize)]
pub struct CurrentSetup {
    /// Corner damper clicks.
    pub corner: Clicks,
    /// Heave damper clicks; `None` without a heave damper.
    pub heave: Option<Clicks>,
    /// Ride damping ratio in compression at the selection velocity.
    pub ride_compression_ratio: f64,
    /// Ride damping ratio in rebound at the selection velocity.
    pub ride_rebound_ratio: f64,
    /// Roll damping ratio at the selection velocity.
    pub roll_ratio: f64,
}

/// The figures searched, in the order of [`AxleCalc::figures`].
const FIGURE_NAMES: [&str; 3] = ["ride compression", "ride rebound", "roll"];

/// The clickers of a direction: (corner, heave) indices in a [`ClickIndex`].
fn clickers_of(direction: Direction) -> (usize, usize) {
    match direction {
        Direction::Compression => (0, 2),
        Direction::Rebound => (1, 3),
    }
}

/// `corner C3/R4, heave C5/R6`.
fn clicks_words(corner: Clicks, heave: Option<Clicks>) -> String {
    let corner_words = format!("corner C{}/R{}", corner.compression, corner.rebound);
    match heave {
        Some(h) => format!("{corner_words}, heave C{}/R{}", h.compression, h.rebound),
        None => corner_words,
    }
}

impl AxleCalc<'_> {
    /// The clicks for both layouts.
    pub(super) fn recommended(&self) -> Recommended {
        Recommended {
            without_heave_damper: self.recommend(false),
            with_heave_damper: self
                .axle
                .heave_damper
                .as_ref()
                .map(|_| self.recommend(true)),
        }
    }

    /// The layout's clickers: the corner pair, and the heave pair `with_heave`.
    fn click_space(&self, with_heave: bool) -> ClickSpace {
        let corner = Some(self.corner_model());
        let heave = self
            .axle
            .heave_damper
            .as_ref()
            .filter(|_| with_heave)
            .map(|h| &*h.damper);
        let list = |model: Option<&DamperModel>, direction: Direction| -> Vec<u32> {
            model.map_or_else(Vec::new, |m| m.setpoints(direction).collect())
        };
        ClickSpace {
            setpoints: [
                list(corner, Direction::Compression),
                list(corner, Direction::Rebound),
                list(heave, Direction::Compression),
                list(heave, Direction::Rebound),
            ],
        }
    }

    /// Ride compression, ride rebound and roll at the selection velocity, each the sum of
    /// one part per clicker of `space`.
    fn figures(&self, space: &ClickSpace) -> [Figure; 3] {
        let v = self.targets.selection_velocity_m_s;
        let parts = |c: usize, part: &dyn Fn(u32) -> f64| -> Vec<f64> {
            space.setpoints[c].iter().map(|&s| part(s)).collect()
        };
        // A clicker a figure does not depend on adds nothing at any of its setpoints.
        let zero = || -> [Vec<f64>; CLICKERS] { std::array::from_fn(|c| parts(c, &|_| 0.0)) };
        let figure = |parts: [Vec<f64>; CLICKERS]| Figure {
            parts,
            scale: 1.0,
            searched: true,
        };
        let ride = |direction: Direction| {
            let (corner, heave) = clickers_of(direction);
            let mut p = zero();
            p[corner] = parts(corner, &|s| self.corner_ratio(direction, s, v));
            p[heave] = parts(heave, &|s| {
                self.heave_share(direction, s, v).unwrap_or(f64::NAN)
            });
            figure(p)
        };
        let mut roll = zero();
        roll[0] = parts(0, &|s| self.roll_part(Direction::Compression, s, v));
        roll[1] = parts(1, &|s| self.roll_part(Direction::Rebound, s, v));
        [
            ride(Direction::Compression),
            ride(Direction::Rebound),
            figure(roll),
        ]
    }

    /// The layout's setting from the joint search; the vehicle file's clicks when the
    /// space is empty.
    fn recommend(&self, with_heave: bool) -> Layout {
        let space = self.click_space(with_heave);
        let figures = self.figures(&space);
        let fitted = self.axle.corner.clicks;
        let fitted_heave = self
            .axle
            .heave_damper
            .as_ref()
            .filter(|_| with_heave)
            .map(|h| h.clicks);
        let setpoints = [
            fitted.compression,
            fitted.rebound,
            fitted_heave.map_or(0, |h| h.compression),
            fitted_heave.map_or(0, |h| h.rebound),
        ];
        // The vehicle file's clicks were checked against the dyno table at load time.
        let current = space.index_of(setpoints).unwrap_or([0; CLICKERS]);
        // Rebound damping above compression on every damper at the selection velocity.
        let v = self.targets.selection_velocity_m_s;
        let corner_model = self.corner_model();
        let heave_model = self
            .axle
            .heave_damper
            .as_ref()
            .filter(|_| with_heave)
            .map(|h| h.damper.as_ref());
        let allowed = |index: ClickIndex| {
            let at = |c: usize| space.setpoint(index, c);
            rebound_above_compression(corner_model, at(0), at(1), v)
                && heave_model.is_none_or(|m| rebound_above_compression(m, at(2), at(3), v))
        };
        let Some(choice) = joint_best_where(
            &space,
            &figures,
            self.targets,
            current,
            EXHAUSTIVE_COMBINATIONS,
            &allowed,
        ) else {
            return self.layout(fitted, fitted_heave, 0, Vec::new());
        };
        let clicks_at = |index: ClickIndex| {
            let corner = Clicks {
                compression: space.setpoint(index, 0),
                rebound: space.setpoint(index, 1),
            };
            let heave = space.with_heave().then(|| Clicks {
                compression: space.setpoint(index, 2),
                rebound: space.setpoint(index, 3),
            });
            (corner, heave)
        };
        let (corner, heave) = clicks_at(choice.index);
        let reasons = self.out_of_band_reasons(&choice, &clicks_at);
        self.layout(corner, heave, choice.clicks_moved, reasons)
    }

    /// Per figure out of band at the choice, why (the analysis's `setup` says the same
    /// of a session).
    fn out_of_band_reasons(
        &self,
        choice: &JointChoice,
        clicks_at: &dyn Fn(ClickIndex) -> (Clicks, Option<Clicks>),
    ) -> Vec<String> {
        let t = self.targets;
        let in_band = |v: f64| t.verdict(v) == Verdict::Inside;
        let mut reasons = Vec::new();
        for (f, &value) in choice.values.iter().enumerate() {
            if in_band(value) {
                continue;
            }
            let name = FIGURE_NAMES[f];
            let [low, high] = choice.reach[f];
            if !value.is_finite() || !low.is_finite() {
                reasons.push(format!(
                    "{name}: not computable (check the dyno table and the roll stiffness inputs)"
                ));
                continue;
            }
            let side = if value < t.damping_ratio_min {
                "below"
            } else {
                "above"
            };
            if high < t.damping_ratio_min || low > t.damping_ratio_max {
                reasons.push(format!(
                    "{name} {value:.2} stays {side} the band: the dyno table's clicks reach \
                     {low:.2}-{high:.2} only"
                ));
                continue;
            }
            let (alone, at) = &choice.alone[f];
            if !in_band(at[f]) {
                // The clicks step over the band: no setting puts the figure in it.
                let (corner, heave) = clicks_at(*alone);
                reasons.push(format!(
                    "{name} {value:.2} stays {side} the band: the clicks step over it (the \
                     nearest, {:.2}, at {})",
                    at[f],
                    clicks_words(corner, heave)
                ));
                continue;
            }
            let costs: Vec<String> = at
                .iter()
                .enumerate()
                .filter(|&(g, v)| g != f && !in_band(*v))
                .map(|(g, v)| format!("{} {v:.2}", FIGURE_NAMES[g]))
                .collect();
            let (corner, heave) = clicks_at(*alone);
            reasons.push(format!(
                "{name} {value:.2} stays {side} the band: the band needs {}, which puts {} \
                 out of it",
                clicks_words(corner, heave),
                costs.join(", ")
            ));
        }
        reasons
    }

    fn layout(
        &self,
        corner: Clicks,
        heave: Option<Clicks>,
        clicks_changed: u64,
        out_of_band: Vec<String>,
    ) -> Layout {
        let v = self.targets.selection_velocity_m_s;
        let ride = |direction: Direction| match heave {
            Some(h) => self
                .total_ratio(direction, corner.get(direction), h.get(direction), v)
                .unwrap_or(f64::NAN),
            None => self.corner_ratio(direction, corner.get(direction), v),
        };
        let values = [
            ride(Direction::Compression),
            ride(Direction::Rebound),
            self.roll_ratio(corner.compression, corner.rebound, v),
        ];
        let over_velocities: Vec<f64> = self
            .velocities
            .iter()
            .map(|&u| self.roll_ratio(corner.compression, corner.rebound, u))
            .collect();
        let range = [
            over_velocities
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min),
            over_velocities
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max),
        ];
        let [compression, rebound, roll] = values;
        let statement = self.statement(corner, heave, values, range);
        Layout {
            corner,
            heave,
            ride_compression_ratio: compression,
            ride_rebound_ratio: rebound,
            roll_ratio: roll,
            roll_ratio_range: range,
            ride_compression_verdict: self.targets.verdict(compression),
            ride_rebound_verdict: self.targets.verdict(rebound),
            roll_verdict: self.targets.verdict(roll),
            reaches_band: values
                .iter()
                .all(|v| self.targets.verdict(*v) == Verdict::Inside),
            clicks_changed,
            out_of_band,
            statement,
        }
    }

    /// `front corner C3/R4: ride ... ; target 0.65-0.70: roll 0.69 on target; out of band:
    /// ride compression 0.57 under-damped, ride rebound 0.81 over-damped (...)`.
    fn statement(
        &self,
        corner: Clicks,
        heave: Option<Clicks>,
        values: [f64; 3],
        range: [f64; 2],
    ) -> String {
        let t = self.targets;
        let band = format!("{:.2}-{:.2}", t.damping_ratio_min, t.damping_ratio_max);
        let v = t.selection_velocity_m_s * 1000.0;
        let [compression, rebound, roll] = values;
        let mut on_target = Vec::new();
        let mut out = Vec::new();
        for (name, value) in FIGURE_NAMES.iter().zip(values) {
            match t.verdict(value) {
                Verdict::Inside => on_target.push(format!("{name} {value:.2}")),
                // The design's figures are computed, never measured: never short of data.
                Verdict::Unknown | Verdict::InsufficientData => {
                    out.push(format!("{name} not computable"))
                }
                Verdict::Above => out.push(format!("{name} {value:.2} over-damped")),
                Verdict::Below => out.push(format!("{name} {value:.2} under-damped")),
            }
        }
        let words = if out.is_empty() {
            "all on target".to_owned()
        } else {
            let why = if heave.is_some() {
                "no setting of the four clickers brings all three into the band"
            } else {
                "without a heave damper ride and roll share the corner clickers"
            };
            let on = if on_target.is_empty() {
                String::new()
            } else {
                format!("{} on target; ", on_target.join(", "))
            };
            format!("{on}out of band: {} ({why})", out.join(", "))
        };
        format!(
            "{axle} {clicks}: ride {compression:.3} compression / {rebound:.3} rebound, roll {roll:.3} \
             at {v:.0} mm/s (roll {lo:.2}-{hi:.2} over {v0:.0}-{v1:.0} mm/s); target {band}: {words}",
            axle = self.id.as_str(),
            clicks = clicks_words(corner, heave),
            lo = range[0],
            hi = range[1],
            v0 = self.velocities.first().copied().unwrap_or(0.0) * 1000.0,
            v1 = self.velocities.last().copied().unwrap_or(0.0) * 1000.0,
        )
    }

    /// The clicks fitted now and what they give.
    pub(super) fn current(&self) -> CurrentSetup {
        let corner = self.axle.corner.clicks;
        let heave = self.axle.heave_damper.as_ref().map(|h| h.clicks);
        let layout = self.layout(corner, heave, 0, Vec::new());
        CurrentSetup {
            corner,
            heave,
            ride_compression_ratio: layout.ride_compression_ratio,
            ride_rebound_ratio: layout.ride_rebound_ratio,
            roll_ratio: layout.roll_ratio,
        }
    }
}
