//! Springs: the wheel rates the corner and heave springs must give, the spring rates
//! that gives, the nearest catalogue springs and the corrected motion ratios.

use super::axle::AxleCalc;
use super::formulas::{ride_frequency_hz, wheel_rate_for_frequency};
use crate::units;
use serde::Serialize;

/// One spring sized for its share of the wheel rate, and the nearest catalogue spring.
#[derive(Clone, Debug, Serialize)]
pub struct SpringChoice {
    /// The ride frequency this spring is sized for.
    pub frequency_target_hz: f64,
    /// Wheel rate this spring must give (per corner), N/mm.
    pub wheel_rate_n_per_mm: f64,
    /// The vehicle's motion ratio of this spring at static ride height.
    pub motion_ratio: f64,
    /// Spring rate that gives the wheel rate at that motion ratio, N/mm.
    pub required_n_per_mm: f64,
    /// The same, lb/in.
    pub required_lb_per_in: f64,
    /// Nearest catalogue spring; `None` when the vehicle has no catalogue.
    pub catalogue_lb_per_in: Option<f64>,
    /// The same catalogue spring, N/mm.
    pub catalogue_n_per_mm: Option<f64>,
    /// Motion ratio that makes the catalogue spring give the required wheel rate.
    pub corrected_motion_ratio: Option<f64>,
    /// The spring fitted now (vehicle file), lb/in.
    pub installed_lb_per_in: f64,
}

/// An axle's springs: corner and heave, and what the installed ones give.
#[derive(Clone, Debug, Serialize)]
pub struct Springs {
    /// The corner spring.
    pub corner: SpringChoice,
    /// The heave spring; `None` without one.
    pub heave: Option<SpringChoice>,
    /// Wheel rate per corner of the installed springs at the vehicle's motion ratios,
    /// N/mm.
    pub installed_wheel_rate_n_per_mm: f64,
    /// Ride frequency of the installed springs, Hz.
    pub installed_ride_frequency_hz: f64,
}

impl AxleCalc<'_> {
    /// Wheel rate the corner springs alone must give.
    pub(super) fn corner_spring_wheel_rate(&self) -> f64 {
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

    /// Wheel rate of the installed corner spring, N/m.
    pub(super) fn installed_corner_wheel_rate(&self) -> f64 {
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

    /// The corner and heave springs.
    pub(super) fn springs(&self) -> Springs {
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
}

/// The catalogue rate nearest `rate`.
fn nearest(catalogue: &[f64], rate: f64) -> Option<f64> {
    catalogue
        .iter()
        .copied()
        .min_by(|a, b| (a - rate).abs().total_cmp(&(b - rate).abs()))
}
