//! The click choice: the setpoints nearest the target band for both layouts (without
//! and with a heave damper), the ratios they give, and the clicks fitted now.

use super::axle::AxleCalc;
use crate::damper::{Clicks, Direction};
use crate::Verdict;
use serde::Serialize;

/// The recommended clicks of an axle, for both layouts.
#[derive(Clone, Debug, Serialize)]
pub struct Recommended {
    /// Corner dampers alone: clicks for the ride target; roll damping follows.
    pub without_heave_damper: Layout,
    /// Corner clicks for the roll target, heave clicks for the total ride target;
    /// `None` without a heave damper.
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
    /// One line for the engineer: clicks, ratios, band, and the roll verdict in words.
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

impl AxleCalc<'_> {
    /// The clicks for both layouts.
    pub(super) fn recommended(&self) -> Recommended {
        Recommended {
            without_heave_damper: self.recommend_without_heave(),
            with_heave_damper: self.recommend_with_heave(),
        }
    }

    /// The candidate nearest the band (then nearest its centre).
    fn pick<I: Iterator<Item = (u32, f64)>>(&self, candidates: I) -> Option<(u32, f64)> {
        candidates.min_by(|a, b| self.rank(a.1).total_cmp(&self.rank(b.1)))
    }

    fn rank(&self, ratio: f64) -> f64 {
        // Outside-band distance dominates; distance to the centre breaks ties.
        self.targets.distance(ratio) * 1e6 + (ratio - self.targets.band_centre()).abs()
    }

    fn layout(&self, corner: Clicks, heave: Option<Clicks>) -> Layout {
        let v = self.targets.selection_velocity_m_s;
        let ride = |direction: Direction| match heave {
            Some(h) => self
                .total_ratio(direction, corner.get(direction), h.get(direction), v)
                .unwrap_or(f64::NAN),
            None => self.corner_ratio(direction, corner.get(direction), v),
        };
        let (compression, rebound) = (ride(Direction::Compression), ride(Direction::Rebound));
        let roll = self.roll_ratio(corner.compression, corner.rebound, v);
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
        let statement = self.statement(corner, heave, compression, rebound, roll, range);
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
            statement,
        }
    }

    fn statement(
        &self,
        corner: Clicks,
        heave: Option<Clicks>,
        compression: f64,
        rebound: f64,
        roll: f64,
        range: [f64; 2],
    ) -> String {
        let t = self.targets;
        let band = format!("{:.2}-{:.2}", t.damping_ratio_min, t.damping_ratio_max);
        let v = t.selection_velocity_m_s * 1000.0;
        let clicks = match heave {
            Some(h) => format!(
                "corner C{}/R{}, heave C{}/R{}",
                corner.compression, corner.rebound, h.compression, h.rebound
            ),
            None => format!("corner C{}/R{}", corner.compression, corner.rebound),
        };
        let roll_words = match t.verdict(roll) {
            Verdict::Inside => "on target".to_owned(),
            // The design's figures are computed, never measured: never short of data.
            Verdict::Unknown | Verdict::InsufficientData => {
                "not computable (check the roll stiffness inputs)".to_owned()
            }
            Verdict::Above => format!(
                "over-damped, {:.1}x the upper target {:.2}",
                roll / t.damping_ratio_max,
                t.damping_ratio_max
            ),
            Verdict::Below => format!(
                "under-damped, {:.0} % of the lower target {:.2}",
                100.0 * roll / t.damping_ratio_min,
                t.damping_ratio_min
            ),
        };
        format!(
            "{axle} {clicks}: ride {compression:.3} compression / {rebound:.3} rebound, roll {roll:.3} \
             at {v:.0} mm/s ({lo:.2}-{hi:.2} over {v0:.0}-{v1:.0} mm/s); target {band}: roll {roll_words}",
            axle = self.id.as_str(),
            lo = range[0],
            hi = range[1],
            v0 = self.velocities.first().copied().unwrap_or(0.0) * 1000.0,
            v1 = self.velocities.last().copied().unwrap_or(0.0) * 1000.0,
        )
    }

    /// Without a heave damper: compression nearest the band, then rebound nearest the
    /// band among those damping more than that compression.
    fn recommend_without_heave(&self) -> Layout {
        let v = self.targets.selection_velocity_m_s;
        let model = self.corner_model();
        let (compression, compression_ratio) = self
            .pick(
                model
                    .setpoints(Direction::Compression)
                    .map(|s| (s, self.corner_ratio(Direction::Compression, s, v))),
            )
            .unwrap_or((self.axle.corner.clicks.compression, f64::NAN));
        let rebound = self.pick_rebound(
            model
                .setpoints(Direction::Rebound)
                .map(|s| (s, self.corner_ratio(Direction::Rebound, s, v))),
            compression_ratio,
        );
        self.layout(
            Clicks {
                compression,
                rebound,
            },
            None,
        )
    }

    /// Rebound nearest the band among those above the compression ratio; the stiffest
    /// when none is above it.
    fn pick_rebound(&self, candidates: impl Iterator<Item = (u32, f64)>, above: f64) -> u32 {
        let candidates: Vec<(u32, f64)> = candidates.collect();
        self.pick(
            candidates
                .iter()
                .copied()
                .filter(|(_, ratio)| *ratio > above),
        )
        .or_else(|| {
            candidates
                .iter()
                .copied()
                .max_by(|a, b| a.1.total_cmp(&b.1))
        })
        .map_or(self.axle.corner.clicks.rebound, |(s, _)| s)
    }

    /// With a heave damper: corner clicks from the roll target (rebound coefficient above
    /// compression), then heave clicks for the total ride target.
    fn recommend_with_heave(&self) -> Option<Layout> {
        let heave = self.axle.heave_damper.as_ref()?;
        let v = self.targets.selection_velocity_m_s;
        let model = self.corner_model();
        let mut best: Option<(Clicks, f64)> = None;
        for compression in model.setpoints(Direction::Compression) {
            for rebound in model.setpoints(Direction::Rebound) {
                let c = Self::coefficient(model, Direction::Compression, compression, v);
                let r = Self::coefficient(model, Direction::Rebound, rebound, v);
                if r <= c {
                    continue;
                }
                let ratio = self.roll_ratio(compression, rebound, v);
                if best.is_none_or(|(_, b)| self.rank(ratio) < self.rank(b)) {
                    best = Some((
                        Clicks {
                            compression,
                            rebound,
                        },
                        ratio,
                    ));
                }
            }
        }
        let corner = best.map_or(self.axle.corner.clicks, |(clicks, _)| clicks);
        let total = |direction: Direction, setpoint: u32| {
            self.total_ratio(direction, corner.get(direction), setpoint, v)
                .unwrap_or(f64::NAN)
        };
        let (heave_compression, compression_ratio) = self
            .pick(
                heave
                    .damper
                    .setpoints(Direction::Compression)
                    .map(|s| (s, total(Direction::Compression, s))),
            )
            .unwrap_or((heave.clicks.compression, f64::NAN));
        let heave_rebound = self.pick_rebound(
            heave
                .damper
                .setpoints(Direction::Rebound)
                .map(|s| (s, total(Direction::Rebound, s))),
            compression_ratio,
        );
        Some(self.layout(
            corner,
            Some(Clicks {
                compression: heave_compression,
                rebound: heave_rebound,
            }),
        ))
    }

    /// The clicks fitted now and what they give.
    pub(super) fn current(&self) -> CurrentSetup {
        let corner = self.axle.corner.clicks;
        let heave = self.axle.heave_damper.as_ref().map(|h| h.clicks);
        let layout = self.layout(corner, heave);
        CurrentSetup {
            corner,
            heave,
            ride_compression_ratio: layout.ride_compression_ratio,
            ride_rebound_ratio: layout.ride_rebound_ratio,
            roll_ratio: layout.roll_ratio,
        }
    }
}
