//! The design targets and where a figure lies against the damping-ratio band.

use crate::axles::PerAxle;

/// Design targets: ride frequencies, roll gradient and the damping-ratio band.
#[derive(Clone, Debug)]
pub struct Targets {
    /// Ride frequency with every spring that acts in heave, Hz.
    pub ride_frequency_hz: PerAxle<f64>,
    /// Ride frequency of the corner springs alone (cars with a heave spring), Hz.
    pub corner_spring_frequency_hz: Option<PerAxle<f64>>,
    /// Roll gradient target, deg of body roll per g of lateral acceleration.
    pub roll_gradient_deg_per_g: f64,
    /// Lower end of the target damping-ratio band (ride and roll).
    pub damping_ratio_min: f64,
    /// Upper end of the target damping-ratio band (ride and roll).
    pub damping_ratio_max: f64,
    /// Damper velocity at which clicks are chosen, m/s.
    pub selection_velocity_m_s: f64,
    /// Front share of lateral load transfer above its sprung-mass share (0.05: 5 %).
    pub front_lateral_transfer_extra: f64,
}

impl Targets {
    /// Where a damping ratio lies against the target band.
    pub fn verdict(&self, ratio: f64) -> Verdict {
        if !ratio.is_finite() {
            Verdict::Unknown
        } else if ratio < self.damping_ratio_min {
            Verdict::Below
        } else if ratio > self.damping_ratio_max {
            Verdict::Above
        } else {
            Verdict::Inside
        }
    }

    /// Distance from the band, zero inside it.
    pub fn distance(&self, ratio: f64) -> f64 {
        if ratio < self.damping_ratio_min {
            self.damping_ratio_min - ratio
        } else if ratio > self.damping_ratio_max {
            ratio - self.damping_ratio_max
        } else {
            0.0
        }
    }

    /// The middle of the damping-ratio band.
    pub fn band_centre(&self) -> f64 {
        0.5 * (self.damping_ratio_min + self.damping_ratio_max)
    }
}

/// A figure against the target band.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// Below the band: under-damped.
    Below,
    /// Inside the band.
    Inside,
    /// Above the band: over-damped.
    Above,
    /// Not a number: the figure could not be computed (say why where it is shown).
    Unknown,
    /// Computed from too little evidence (too short, too few samples, or an interval
    /// wider than the target band) for a verdict; say what was short where it is shown.
    #[serde(rename = "insufficient_data")]
    InsufficientData,
}
