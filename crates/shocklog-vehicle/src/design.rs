//! The paper's design procedure for a car with roll-independent (heave) damping:
//! ride rates and critical damping, springs from a catalogue, the roll-stiffness split and
//! anti-roll bar, damping-ratio tables for every setpoint, and the click choice for both
//! layouts (formulas: `shared/domain/damping.md`).
//!
//! The result serialises to the stable `design --json` shape:
//! `{"vehicle": str, "axles": {"front": AXLE, "rear": AXLE}}`.

use super::damper::{Clicks, DamperModel, Direction};
use super::{Axle, AxleId, PerAxle, RollStiffnessSpec, Targets, Vehicle, Verdict};
use crate::units::{self, G};
use serde::Serialize;
use std::f64::consts::PI;

#[derive(Clone, Debug, Serialize)]
pub struct Design {
    pub vehicle: String,
    pub axles: PerAxle<AxleDesign>,
}


#[derive(Clone, Debug, Serialize)]
pub struct AxleDesign {
    pub sprung_mass_kg: f64,
    pub ride_frequency_target_hz: f64,
    /// Wheel rate per corner for the ride-frequency target (all springs acting in heave).
    pub wheel_rate_n_per_mm: f64,
    pub critical_damping_ns_per_m: f64,
    pub critical_roll_damping_nms_per_rad: f64,
    pub roll_motion_ratio: f64,
    pub roll_motion_ratio_source: &'static str,
    pub corner_damper_motion_ratio: f64,
    pub heave_damper_motion_ratio: Option<f64>,
    /// The tabulated piston velocities of the corner damper model.
    pub velocities_mm_s: Vec<f64>,
    pub selection_velocity_mm_s: f64,
    pub ride_ratio: Vec<RideRatio>,
    pub total_ride_ratio: Vec<TotalRideRatio>,
    pub roll_ratio: Vec<RollRatio>,
    pub springs: Springs,
    pub roll_stiffness: RollStiffness,
    pub recommended: Recommended,
    pub current: CurrentSetup,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DamperKind {
    Corner,
    Heave,
}

#[derive(Clone, Copy, Debug, Serialize)]
pub struct RideRatio {
    pub damper: DamperKind,
    pub direction: Direction,
    pub setpoint: u32,
    pub velocity_mm_s: f64,
    pub ratio: f64,
}

#[derive(Clone, Copy, Debug, Serialize)]
pub struct TotalRideRatio {
    pub direction: Direction,
    pub corner_setpoint: u32,
    pub heave_setpoint: u32,
    pub velocity_mm_s: f64,
    pub ratio: f64,
}

#[derive(Clone, Copy, Debug, Serialize)]
pub struct RollRatio {
    pub compression_setpoint: u32,
    pub rebound_setpoint: u32,
    pub velocity_mm_s: f64,
    pub ratio: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct SpringChoice {
    /// The ride frequency this spring is sized for.
    pub frequency_target_hz: f64,
    /// Wheel rate this spring must give (per corner), N/mm.
    pub wheel_rate_n_per_mm: f64,
    pub motion_ratio: f64,
    pub required_n_per_mm: f64,
    pub required_lb_per_in: f64,
    /// Nearest catalogue spring; `None` when the vehicle has no catalogue.
    pub catalogue_lb_per_in: Option<f64>,
    pub catalogue_n_per_mm: Option<f64>,
    /// Motion ratio that makes the catalogue spring give the required wheel rate.
    pub corrected_motion_ratio: Option<f64>,
    pub installed_lb_per_in: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Springs {
    pub corner: SpringChoice,
    pub heave: Option<SpringChoice>,
    /// With the installed springs at the vehicle's motion ratios.
    pub installed_wheel_rate_n_per_mm: f64,
    pub installed_ride_frequency_hz: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct RollStiffness {
    /// Whole-car roll stiffness (tyres included) for the roll-gradient target.
    pub car_total_required_nm_per_deg: f64,
    pub roll_gradient_target_deg_per_g: f64,
    /// This axle's share of the lateral load transfer.
    pub lateral_transfer_share: f64,
    pub axle_required_nm_per_deg: f64,
    pub tyres_nm_per_deg: f64,
    pub tyre_free_required_nm_per_deg: f64,
    /// Corner springs (at the design wheel rate) in roll.
    pub springs_nm_per_deg: f64,
    /// Bar needed on top of the springs; negative: the springs alone are too stiff.
    pub anti_roll_bar_required_nm_per_deg: f64,
    /// Tyre-free stiffness the roll-damping figures use.
    pub tyre_free_used_nm_per_deg: f64,
    pub tyre_free_used_source: &'static str,
}

#[derive(Clone, Debug, Serialize)]
pub struct Recommended {
    pub without_heave_damper: Layout,
    pub with_heave_damper: Option<Layout>,
}

/// A click choice with the ratios it gives at the selection velocity.
#[derive(Clone, Debug, Serialize)]
pub struct Layout {
    pub corner: Clicks,
    pub heave: Option<Clicks>,
    pub ride_compression_ratio: f64,
    pub ride_rebound_ratio: f64,
    pub roll_ratio: f64,
    /// Roll ratio over the tabulated velocities, lowest and highest.
    pub roll_ratio_range: [f64; 2],
    pub ride_compression_verdict: Verdict,
    pub ride_rebound_verdict: Verdict,
    pub roll_verdict: Verdict,
    pub statement: String,
}

/// The clicks fitted now (from the vehicle file) and what they give.
#[derive(Clone, Debug, Serialize)]
pub struct CurrentSetup {
    pub corner: Clicks,
    pub heave: Option<Clicks>,
    pub ride_compression_ratio: f64,
    pub ride_rebound_ratio: f64,
    pub roll_ratio: f64,
}

/// Ride natural frequency of a corner: `f = sqrt(K_w / (m_s/2)) / (2 pi)`.
pub fn ride_frequency_hz(wheel_rate_n_per_m: f64, corner_mass_kg: f64) -> f64 {
    (wheel_rate_n_per_m / corner_mass_kg).sqrt() / (2.0 * PI)
}

/// Wheel rate for a ride frequency: `K_w = 4 pi^2 f^2 m_s/2`.
pub fn wheel_rate_for_frequency(frequency_hz: f64, corner_mass_kg: f64) -> f64 {
    4.0 * PI * PI * frequency_hz * frequency_hz * corner_mass_kg
}

/// Critical damping of a corner: `Cc = 2 sqrt(K_w m_s/2)`.
pub fn critical_damping(wheel_rate_n_per_m: f64, corner_mass_kg: f64) -> f64 {
    2.0 * (wheel_rate_n_per_m * corner_mass_kg).sqrt()
}

/// Roll stiffness of a pair of vertical rates across a track, N*m/rad:
/// `K_phi = K T^2 / 2`.
pub fn roll_stiffness_nm_per_rad(rate_n_per_m: f64, track_m: f64) -> f64 {
    rate_n_per_m * track_m * track_m / 2.0
}

/// Roll damping of two corner dampers, N*m*s/rad:
/// `C_roll = (C_comp + C_reb) T^2 / (4 MR_roll^2)`.
pub fn roll_damping(
    compression_coefficient: f64,
    rebound_coefficient: f64,
    track_m: f64,
    roll_motion_ratio: f64,
) -> f64 {
    (compression_coefficient + rebound_coefficient) * track_m * track_m
        / (4.0 * roll_motion_ratio * roll_motion_ratio)
}

/// Runs the whole procedure.
pub fn design(vehicle: &Vehicle) -> Design {
    let split = RollSplit::new(vehicle);
    let front = AxleCalc::new(vehicle, AxleId::Front, &split).design();
    let rear = AxleCalc::new(vehicle, AxleId::Rear, &split).design();
    Design {
        vehicle: vehicle.name.clone(),
        axles: PerAxle { front, rear },
    }
}

/// The whole-car roll-stiffness requirement and its front/rear split.
struct RollSplit {
    total_nm_per_deg: f64,
    front_nm_per_deg: f64,
    front_share: f64,
}

impl RollSplit {
    fn new(vehicle: &Vehicle) -> RollSplit {
        let (f, r) = (&vehicle.front, &vehicle.rear);
        let m = vehicle.total_mass_kg();
        let m_s = f.sprung_mass_kg + r.sprung_mass_kg;
        let rg = vehicle.targets.roll_gradient_deg_per_g;
        // Sprung CG height and roll arm over the roll axis.
        let h_s = (m * vehicle.cg_height_m
            - f.unsprung_mass_kg * f.tyre_loaded_radius_m
            - r.unsprung_mass_kg * r.tyre_loaded_radius_m)
            / m_s;
        let roll_axis_at_cg = f.roll_centre_height_m
            + (r.roll_centre_height_m - f.roll_centre_height_m) * (1.0 - f.sprung_mass_kg / m_s);
        let h_rm = h_s - roll_axis_at_cg;
        let total_nm_per_deg = m_s * G * h_rm / rg;
        // Lateral load transfer per g (kg), front share = sprung share + extra.
        let track_average = 0.5 * (f.track_m + r.track_m);
        let transfer_per_g = m * vehicle.cg_height_m / track_average;
        let front_share = f.sprung_mass_kg / m_s + vehicle.targets.front_lateral_transfer_extra;
        let front_nm_per_deg = G / rg
            * (front_share * transfer_per_g * f.track_m
                - f.sprung_mass_kg * f.roll_centre_height_m
                - f.unsprung_mass_kg * f.tyre_loaded_radius_m);
        RollSplit {
            total_nm_per_deg,
            front_nm_per_deg,
            front_share,
        }
    }

    fn axle(&self, id: AxleId) -> (f64, f64) {
        match id {
            AxleId::Front => (self.front_nm_per_deg, self.front_share),
            AxleId::Rear => (
                self.total_nm_per_deg - self.front_nm_per_deg,
                1.0 - self.front_share,
            ),
        }
    }
}

/// Everything one axle's tables need, computed once.
struct AxleCalc<'a> {
    axle: &'a Axle,
    id: AxleId,
    targets: &'a Targets,
    catalogue: &'a [f64],
    split: &'a RollSplit,
    corner_mass_kg: f64,
    wheel_rate: f64,
    critical: f64,
    corner_mr: f64,
    heave_mr: Option<f64>,
    roll_mr: f64,
    roll_mr_source: &'static str,
    velocities: Vec<f64>,
    critical_roll: f64,
}

impl<'a> AxleCalc<'a> {
    fn new(vehicle: &'a Vehicle, id: AxleId, split: &'a RollSplit) -> AxleCalc<'a> {
        let axle = vehicle.axle(id);
        let corner_mass_kg = axle.sprung_mass_kg / 2.0;
        let wheel_rate =
            wheel_rate_for_frequency(vehicle.targets.ride_frequency_hz.get(id), corner_mass_kg);
        let (roll_mr, roll_mr_source) = axle.roll_motion_ratio();
        let mut calc = AxleCalc {
            axle,
            id,
            targets: &vehicle.targets,
            catalogue: &vehicle.spring_catalogue_n_per_m,
            split,
            corner_mass_kg,
            wheel_rate,
            critical: critical_damping(wheel_rate, corner_mass_kg),
            corner_mr: axle.corner.damper_motion_ratio.static_ratio(),
            heave_mr: axle
                .heave_damper
                .as_ref()
                .map(|h| h.motion_ratio.static_ratio()),
            roll_mr,
            roll_mr_source,
            velocities: axle.corner.damper.velocities_m_s().to_vec(),
            critical_roll: f64::NAN,
        };
        calc.critical_roll = calc.compute_critical_roll();
        calc
    }

    fn corner_model(&self) -> &DamperModel {
        &self.axle.corner.damper
    }

    fn coefficient(model: &DamperModel, direction: Direction, setpoint: u32, v: f64) -> f64 {
        // Setpoints come from the model's own list or were checked at load time.
        model
            .coefficient(direction, setpoint, v)
            .unwrap_or(f64::NAN)
    }

    /// Corner ride ratio `zeta = C / (MR^2 Cc)`.
    fn corner_ratio(&self, direction: Direction, setpoint: u32, v: f64) -> f64 {
        Self::coefficient(self.corner_model(), direction, setpoint, v)
            / (self.corner_mr * self.corner_mr * self.critical)
    }

    /// Heave damper ratio `zeta3 = C3 / (MR3^2 Cc)`.
    fn heave_ratio(&self, direction: Direction, setpoint: u32, v: f64) -> Option<f64> {
        let heave = self.axle.heave_damper.as_ref()?;
        let mr = heave.motion_ratio.static_ratio();
        Some(Self::coefficient(&heave.damper, direction, setpoint, v) / (mr * mr * self.critical))
    }

    fn total_ratio(&self, direction: Direction, corner: u32, heave: u32, v: f64) -> Option<f64> {
        Some(self.corner_ratio(direction, corner, v) + self.heave_ratio(direction, heave, v)? / 2.0)
    }

    fn roll_ratio(&self, compression: u32, rebound: u32, v: f64) -> f64 {
        let model = self.corner_model();
        roll_damping(
            Self::coefficient(model, Direction::Compression, compression, v),
            Self::coefficient(model, Direction::Rebound, rebound, v),
            self.axle.track_m,
            self.roll_mr,
        ) / self.critical_roll
    }

    fn roll_stiffness(&self) -> RollStiffness {
        let (axle_required, share) = self.split.axle(self.id);
        let to_deg = |nm_per_rad: f64| nm_per_rad * PI / 180.0;
        let tyres = to_deg(roll_stiffness_nm_per_rad(
            self.axle.tyre_rate_n_per_m,
            self.axle.track_m,
        ));
        let tyre_free_required = 1.0 / (1.0 / axle_required - 1.0 / tyres);
        let springs = to_deg(roll_stiffness_nm_per_rad(
            self.corner_spring_wheel_rate(),
            self.axle.track_m,
        ));
        let (used, source) = match self.axle.roll_stiffness {
            RollStiffnessSpec::TyreFree { nm_per_rad } => (to_deg(nm_per_rad), "vehicle file"),
            RollStiffnessSpec::AntiRollBar { nm_per_rad } => {
                let installed_springs = to_deg(roll_stiffness_nm_per_rad(
                    self.installed_corner_wheel_rate(),
                    self.axle.track_m,
                ));
                (
                    installed_springs + to_deg(nm_per_rad),
                    "installed springs and anti-roll bar",
                )
            }
            RollStiffnessSpec::FromDesign => (tyre_free_required, "design requirement"),
        };
        RollStiffness {
            car_total_required_nm_per_deg: self.split.total_nm_per_deg,
            roll_gradient_target_deg_per_g: self.targets.roll_gradient_deg_per_g,
            lateral_transfer_share: share,
            axle_required_nm_per_deg: axle_required,
            tyres_nm_per_deg: tyres,
            tyre_free_required_nm_per_deg: tyre_free_required,
            springs_nm_per_deg: springs,
            anti_roll_bar_required_nm_per_deg: tyre_free_required - springs,
            tyre_free_used_nm_per_deg: used,
            tyre_free_used_source: source,
        }
    }

    /// Critical roll damping `sqrt(4 I_xx K_roll)` with the tyre-free stiffness in use.
    fn compute_critical_roll(&self) -> f64 {
        let used_nm_per_rad =
            units::nm_per_deg_to_nm_per_rad(self.roll_stiffness().tyre_free_used_nm_per_deg);
        (4.0 * self.axle.roll_inertia_kg_m2 * used_nm_per_rad).sqrt()
    }

    /// Wheel rate the corner springs alone must give.
    fn corner_spring_wheel_rate(&self) -> f64 {
        match (
            &self.axle.heave_spring,
            self.targets.corner_spring_frequency_hz,
        ) {
            (Some(_), Some(frequencies)) => {
                wheel_rate_for_frequency(frequencies.get(self.id), self.corner_mass_kg)
            }
            _ => self.wheel_rate,
        }
    }

    fn installed_corner_wheel_rate(&self) -> f64 {
        let mr = self.axle.corner.spring_motion_ratio.static_ratio();
        self.axle.corner.spring_rate_n_per_m / (mr * mr)
    }

    fn spring_choice(
        &self,
        frequency_hz: f64,
        wheel_rate: f64,
        motion_ratio: f64,
        springs_per_wheel_rate: f64,
        installed_n_per_m: f64,
    ) -> SpringChoice {
        // Corner: K_s = K_w MR^2. Heave (one spring for two wheels): K_s3 = 2 MR3^2 K_w3.
        let required = springs_per_wheel_rate * wheel_rate * motion_ratio * motion_ratio;
        let catalogue = nearest(self.catalogue, required);
        SpringChoice {
            frequency_target_hz: frequency_hz,
            wheel_rate_n_per_mm: units::n_per_m_to_n_per_mm(wheel_rate),
            motion_ratio,
            required_n_per_mm: units::n_per_m_to_n_per_mm(required),
            required_lb_per_in: units::n_per_m_to_lb_per_in(required),
            catalogue_lb_per_in: catalogue.map(units::n_per_m_to_lb_per_in),
            catalogue_n_per_mm: catalogue.map(units::n_per_m_to_n_per_mm),
            corrected_motion_ratio: catalogue
                .map(|rate| (rate / (springs_per_wheel_rate * wheel_rate)).sqrt()),
            installed_lb_per_in: units::n_per_m_to_lb_per_in(installed_n_per_m),
        }
    }

    fn springs(&self) -> Springs {
        let corner_rate = self.corner_spring_wheel_rate();
        let corner_frequency = ride_frequency_hz(corner_rate, self.corner_mass_kg);
        let corner = self.spring_choice(
            corner_frequency,
            corner_rate,
            self.axle.corner.spring_motion_ratio.static_ratio(),
            1.0,
            self.axle.corner.spring_rate_n_per_m,
        );
        let heave = self.axle.heave_spring.as_ref().map(|spring| {
            let heave_rate = self.wheel_rate - corner_rate;
            self.spring_choice(
                self.targets.ride_frequency_hz.get(self.id),
                heave_rate,
                spring.motion_ratio.static_ratio(),
                2.0,
                spring.spring_rate_n_per_m,
            )
        });
        let installed = self.installed_corner_wheel_rate()
            + self.axle.heave_spring.as_ref().map_or(0.0, |spring| {
                let mr = spring.motion_ratio.static_ratio();
                spring.spring_rate_n_per_m / (2.0 * mr * mr)
            });
        Springs {
            corner,
            heave,
            installed_wheel_rate_n_per_mm: units::n_per_m_to_n_per_mm(installed),
            installed_ride_frequency_hz: ride_frequency_hz(installed, self.corner_mass_kg),
        }
    }

    fn tables(&self) -> (Vec<RideRatio>, Vec<TotalRideRatio>, Vec<RollRatio>) {
        let corner_model = self.corner_model();
        let mut ride = Vec::new();
        let mut total = Vec::new();
        let mut roll = Vec::new();
        for direction in Direction::BOTH {
            for setpoint in corner_model.setpoints(direction) {
                for &v in &self.velocities {
                    ride.push(RideRatio {
                        damper: DamperKind::Corner,
                        direction,
                        setpoint,
                        velocity_mm_s: v * 1000.0,
                        ratio: self.corner_ratio(direction, setpoint, v),
                    });
                }
            }
        }
        if let Some(heave) = &self.axle.heave_damper {
            for direction in Direction::BOTH {
                for setpoint in heave.damper.setpoints(direction) {
                    for &v in &self.velocities {
                        ride.push(RideRatio {
                            damper: DamperKind::Heave,
                            direction,
                            setpoint,
                            velocity_mm_s: v * 1000.0,
                            ratio: self.heave_ratio(direction, setpoint, v).unwrap_or(f64::NAN),
                        });
                    }
                }
                for corner in corner_model.setpoints(direction) {
                    for heave_setpoint in heave.damper.setpoints(direction) {
                        for &v in &self.velocities {
                            total.push(TotalRideRatio {
                                direction,
                                corner_setpoint: corner,
                                heave_setpoint,
                                velocity_mm_s: v * 1000.0,
                                ratio: self
                                    .total_ratio(direction, corner, heave_setpoint, v)
                                    .unwrap_or(f64::NAN),
                            });
                        }
                    }
                }
            }
        }
        for compression in corner_model.setpoints(Direction::Compression) {
            for rebound in corner_model.setpoints(Direction::Rebound) {
                for &v in &self.velocities {
                    roll.push(RollRatio {
                        compression_setpoint: compression,
                        rebound_setpoint: rebound,
                        velocity_mm_s: v * 1000.0,
                        ratio: self.roll_ratio(compression, rebound, v),
                    });
                }
            }
        }
        (ride, total, roll)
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
            Verdict::Unknown => "not computable (check the roll stiffness inputs)".to_owned(),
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

    fn current(&self) -> CurrentSetup {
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

    fn design(&self) -> AxleDesign {
        let (ride_ratio, total_ride_ratio, roll_ratio) = self.tables();
        AxleDesign {
            sprung_mass_kg: self.axle.sprung_mass_kg,
            ride_frequency_target_hz: self.targets.ride_frequency_hz.get(self.id),
            wheel_rate_n_per_mm: units::n_per_m_to_n_per_mm(self.wheel_rate),
            critical_damping_ns_per_m: self.critical,
            critical_roll_damping_nms_per_rad: self.critical_roll,
            roll_motion_ratio: self.roll_mr,
            roll_motion_ratio_source: self.roll_mr_source,
            corner_damper_motion_ratio: self.corner_mr,
            heave_damper_motion_ratio: self.heave_mr,
            velocities_mm_s: self.velocities.iter().map(|v| v * 1000.0).collect(),
            selection_velocity_mm_s: self.targets.selection_velocity_m_s * 1000.0,
            ride_ratio,
            total_ride_ratio,
            roll_ratio,
            springs: self.springs(),
            roll_stiffness: self.roll_stiffness(),
            recommended: Recommended {
                without_heave_damper: self.recommend_without_heave(),
                with_heave_damper: self.recommend_with_heave(),
            },
            current: self.current(),
        }
    }
}

/// The catalogue rate nearest `rate`.
fn nearest(catalogue: &[f64], rate: f64) -> Option<f64> {
    catalogue
        .iter()
        .copied()
        .min_by(|a, b| (a - rate).abs().total_cmp(&(b - rate).abs()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::default_vehicle;

    fn paper() -> Design {
        design(&default_vehicle().unwrap())
    }

    /// Relative tolerance of the issue: 0.5 %.
    fn close(got: f64, want: f64) -> bool {
        ((got - want) / want).abs() <= 0.005
    }

    macro_rules! assert_close {
        ($got:expr, $want:expr) => {{
            let (got, want) = ($got, $want);
            assert!(
                close(got, want),
                "{} = {got}, expected {want} (0.5 %)",
                stringify!($got)
            );
        }};
    }

    fn ride(
        axle: &AxleDesign,
        damper: DamperKind,
        direction: Direction,
        setpoint: u32,
        v: f64,
    ) -> f64 {
        axle.ride_ratio
            .iter()
            .find(|r| {
                r.damper == damper
                    && r.direction == direction
                    && r.setpoint == setpoint
                    && r.velocity_mm_s == v
            })
            .unwrap()
            .ratio
    }

    fn roll(axle: &AxleDesign, compression: u32, rebound: u32, v: f64) -> f64 {
        axle.roll_ratio
            .iter()
            .find(|r| {
                r.compression_setpoint == compression
                    && r.rebound_setpoint == rebound
                    && r.velocity_mm_s == v
            })
            .unwrap()
            .ratio
    }

    fn total(axle: &AxleDesign, direction: Direction, corner: u32, heave: u32, v: f64) -> f64 {
        axle.total_ride_ratio
            .iter()
            .find(|r| {
                r.direction == direction
                    && r.corner_setpoint == corner
                    && r.heave_setpoint == heave
                    && r.velocity_mm_s == v
            })
            .unwrap()
            .ratio
    }

    #[test]
    fn wheel_rates_and_critical_damping_match_the_paper() {
        let d = paper();
        assert_close!(d.axles.front.wheel_rate_n_per_mm, 57.4);
        assert_close!(d.axles.rear.wheel_rate_n_per_mm, 63.1);
        assert_close!(d.axles.front.critical_damping_ns_per_m, 3652.1);
        assert_close!(d.axles.rear.critical_damping_ns_per_m, 4274.6);
    }

    #[test]
    fn ride_ratios_match_the_paper_spot_values() {
        let d = paper();
        use Direction::*;
        assert_close!(
            ride(&d.axles.front, DamperKind::Corner, Compression, 1, 25.0),
            0.154
        );
        assert_close!(
            ride(&d.axles.rear, DamperKind::Corner, Compression, 7, 25.0),
            2.938
        );
    }

    #[test]
    fn ride_ratios_match_hand_computed_values() {
        let d = paper();
        use Direction::*;
        // Front rebound 6 at 50 mm/s: 4760 / (1.10^2 * 3650.5) with Cc = 2 sqrt(K_w m/2),
        // K_w = 4 pi^2 5^2 58.1 = 57342 N/m -> Cc = 3650.5 N*s/m.
        let cc = 2.0 * (4.0 * PI * PI * 25.0 * 58.1 * 58.1_f64).sqrt();
        assert_close!(
            ride(&d.axles.front, DamperKind::Corner, Rebound, 6, 50.0),
            4760.0 / (1.21 * cc)
        );
        assert_close!(
            ride(&d.axles.front, DamperKind::Corner, Rebound, 6, 50.0),
            1.0776
        );
        // Rear heave compression 5 at 75 mm/s: 3546.67 / (0.98^2 * 4276.1) = 0.8637.
        assert_close!(
            ride(&d.axles.rear, DamperKind::Heave, Compression, 5, 75.0),
            0.8637
        );
    }

    #[test]
    fn springs_match_the_paper() {
        let d = paper();
        let front = &d.axles.front.springs.corner;
        let rear = &d.axles.rear.springs.corner;
        assert_close!(front.required_n_per_mm, 34.01);
        assert_close!(front.required_lb_per_in, 194.4);
        assert_close!(rear.required_n_per_mm, 34.76);
        assert_close!(rear.required_lb_per_in, 198.6);
        assert_eq!(front.catalogue_lb_per_in.map(f64::round), Some(200.0));
        assert_eq!(rear.catalogue_lb_per_in.map(f64::round), Some(200.0));
        assert_close!(front.corrected_motion_ratio.unwrap(), 1.116);
        assert_close!(rear.corrected_motion_ratio.unwrap(), 1.094);
        // Heave spring, by hand: K_w3 = 57342 - 28098 N/m; K_s3 = 2 * 1.04^2 * 29244 = 63.26 N/mm.
        let heave = d.axles.front.springs.heave.as_ref().unwrap();
        assert_close!(heave.required_n_per_mm, 63.26);
    }

    #[test]
    fn critical_roll_damping_matches_the_paper() {
        let d = paper();
        assert_close!(d.axles.front.critical_roll_damping_nms_per_rad, 1227.07);
        // Rear by hand: sqrt(4 * 9.94 * 693.2 * 180/pi) = 1256.6 N*m*s/rad.
        assert_close!(d.axles.rear.critical_roll_damping_nms_per_rad, 1256.6);
    }

    #[test]
    fn roll_ratios_match_the_paper() {
        let d = paper();
        assert_close!(roll(&d.axles.front, 3, 4, 25.0), 0.688);
        // The paper prints 1.885 for this cell; its own data give 1.859 (fs2019-car.md).
        assert_close!(roll(&d.axles.front, 4, 6, 25.0), 1.859);
        assert_eq!(d.axles.front.roll_motion_ratio, 1.0);
        assert_eq!(d.axles.front.roll_motion_ratio_source, "vehicle file");
    }

    #[test]
    fn total_ride_ratio_matches_the_paper() {
        let d = paper();
        assert_close!(
            total(&d.axles.front, Direction::Compression, 3, 4, 25.0),
            0.441
        );
    }

    #[test]
    fn every_combination_appears() {
        let d = paper();
        let a = &d.axles.front;
        // 2 dampers x 2 directions x 7 setpoints x 4 velocities.
        assert_eq!(a.ride_ratio.len(), 2 * 2 * 7 * 4);
        assert_eq!(a.total_ride_ratio.len(), 2 * 7 * 7 * 4);
        assert_eq!(a.roll_ratio.len(), 7 * 7 * 4);
        assert!(a.ride_ratio.iter().all(|r| r.ratio > 0.0));
    }

    #[test]
    fn recommended_clicks_match_the_paper() {
        let d = paper();
        for (_, axle) in d.axles.iter() {
            let without = &axle.recommended.without_heave_damper;
            assert_eq!(
                without.corner,
                Clicks {
                    compression: 5,
                    rebound: 6
                }
            );
            let with = axle.recommended.with_heave_damper.as_ref().unwrap();
            assert_eq!(
                with.corner,
                Clicks {
                    compression: 3,
                    rebound: 4
                }
            );
            assert_eq!(with.heave.unwrap().rebound, 6);
        }
        // Heave compression: front 4-5 in the paper, rear 5.
        let front_heave = d
            .axles
            .front
            .recommended
            .with_heave_damper
            .as_ref()
            .unwrap()
            .heave
            .unwrap();
        assert!([4, 5].contains(&front_heave.compression));
        let rear_heave = d
            .axles
            .rear
            .recommended
            .with_heave_damper
            .as_ref()
            .unwrap()
            .heave
            .unwrap();
        assert_eq!(rear_heave.compression, 5);
    }

    #[test]
    fn without_heave_damper_the_roll_ratio_is_far_above_target() {
        let d = paper();
        let without = &d.axles.front.recommended.without_heave_damper;
        // (2680 + 4120) * 1.25^2 / 4 / 1227.07 = 2.165; paper: 1.9-2.6.
        assert_close!(without.roll_ratio, 2.165);
        assert_eq!(without.roll_verdict, Verdict::Above);
        assert!(
            without.statement.contains("over-damped"),
            "{}",
            without.statement
        );
        let with = d
            .axles
            .front
            .recommended
            .with_heave_damper
            .as_ref()
            .unwrap();
        assert_eq!(with.roll_verdict, Verdict::Inside);
    }

    #[test]
    fn roll_stiffness_split_reproduces_the_paper_within_a_tenth_of_a_percent() {
        let d = paper();
        let front = &d.axles.front.roll_stiffness;
        assert!(((front.tyre_free_required_nm_per_deg - 804.14) / 804.14).abs() < 0.001);
        assert_close!(front.tyres_nm_per_deg, 1230.83);
        let rear = &d.axles.rear.roll_stiffness;
        assert!(((rear.tyre_free_required_nm_per_deg - 693.2) / 693.2).abs() < 0.001);
        // The bar is what the springs leave.
        assert_close!(
            front.anti_roll_bar_required_nm_per_deg + front.springs_nm_per_deg,
            front.tyre_free_required_nm_per_deg
        );
    }

    #[test]
    fn without_a_roll_motion_ratio_the_corner_damper_ratio_is_used() {
        let mut car = default_vehicle().unwrap();
        car.front.roll_motion_ratio = None;
        let d = design(&car);
        assert_eq!(d.axles.front.roll_motion_ratio, 1.10);
        assert_eq!(
            d.axles.front.roll_motion_ratio_source,
            "corner damper motion ratio"
        );
        // C_roll scales with 1/MR^2.
        assert_close!(roll(&d.axles.front, 3, 4, 25.0), 0.688 / 1.21);
    }

    #[test]
    fn a_car_without_heave_parts_gets_corner_and_roll_tables_only() {
        let mut car = default_vehicle().unwrap();
        for axle in [&mut car.front, &mut car.rear] {
            axle.heave_damper = None;
            axle.heave_spring = None;
        }
        let d = design(&car);
        let a = &d.axles.front;
        assert!(a.total_ride_ratio.is_empty());
        assert_eq!(a.ride_ratio.len(), 2 * 7 * 4);
        assert!(a.recommended.with_heave_damper.is_none());
        assert!(a.springs.heave.is_none());
        // The corner spring is now sized for the full 5 Hz.
        assert_close!(a.springs.corner.wheel_rate_n_per_mm, 57.34);
    }
}
