//! From logged signals to the analysis channels: calibration, zero, checks (flat,
//! clipped, NaN runs, time going backwards, gaps, sample-rate changes), resampling, the
//! velocity filter, wheel motion through the motion ratios, and the modal (heave, roll,
//! pitch, warp) motion per axle.
//!
//! Two clocks. The pots are resampled onto the analysis clock (their own rate by
//! default) and keep it: velocities, histograms and effective damping need every sample.
//! Lateral acceleration, the driver channels and the roll angle live on the *slow clock*,
//! the analysis clock decimated to about 200 Hz: the conditions and the roll fit are set
//! by motions below 5 Hz, and an IMU logs at 100-500 Hz anyway. This keeps a 30-minute
//! 1 kHz session's analysis under its ingest in time and within 300 MB.
//!
//! Invalid samples are NaN from here on; every consumer skips them, so they are counted,
//! not folded into histograms.

use serde::Serialize;
use shocklog_vehicle::{AxleId, MotionRatio};

#[derive(Debug, thiserror::Error)]
pub enum SignalError {
    #[error("the vehicle has no `[channels]` map; add one naming the pot and IMU signals (docs/vehicle.md)")]
    NoChannelMap,
    #[error(
        "channel `{role}`: signal `{signal}` is not in the log{hint}; the log has: {available}"
    )]
    Missing {
        role: String,
        signal: String,
        hint: String,
        available: String,
    },
    #[error("channel `{role}` (`{signal}`) has fewer than {minimum} samples ({samples})")]
    TooShort {
        role: String,
        signal: String,
        samples: usize,
        minimum: usize,
    },
    #[error("the pots do not overlap in time: no common span to analyse")]
    NoOverlap,
    #[error("the pots span {span_s:.0} s but hold only {samples} samples: the timestamps jump (a clock set mid-log?); analyse the part with a steady clock")]
    Span { span_s: f64, samples: usize },
    #[error("the velocity filter: a {window} sample window cannot fit order {order}; use a longer `window_ms` or a lower order")]
    Filter { window: usize, order: usize },
}

/// What the checks found on one channel.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ChannelQuality {
    pub role: String,
    pub signal: String,
    pub samples: usize,
    pub rate_hz: f64,
    pub backwards_dropped: usize,
    pub nan_samples: usize,
    pub nan_runs: usize,
    /// Gaps longer than five median intervals, and the longest, s.
    pub gaps: usize,
    pub longest_gap_s: f64,
    /// One-second blocks whose median interval differs from the session's by over 20 %.
    pub rate_change_blocks: usize,
    /// Samples held at the channel's extreme value in runs (clipping or saturation).
    pub clipped_samples: usize,
    /// The channel barely moves (a disconnected or stuck sensor).
    pub flat: bool,
    /// Resampled samples left invalid (NaN), of its clock (the analysis clock for the
    /// pots, the slow clock for the others).
    pub invalid_resampled: usize,
    /// Zero subtracted, calibrated units.
    pub zero: f64,
    pub warnings: Vec<String>,
}

/// A corner: damper motion, mm and mm/s, NaN where invalid, and the motion ratio that
/// takes it to the wheel. Wheel motion is computed per sample ([`CornerSeries::wheel_mm`]
/// and friends) rather than held: two more full-length vectors per corner otherwise.
#[derive(Clone, Debug)]
pub struct CornerSeries {
    pub name: &'static str,
    pub axle: AxleId,
    pub damper_mm: Vec<f64>,
    pub damper_velocity_mm_s: Vec<f64>,
    motion_ratio: MotionRatio,
    static_ratio: f64,
}

impl CornerSeries {
    pub fn new(
        name: &'static str,
        axle: AxleId,
        damper_mm: Vec<f64>,
        damper_velocity_mm_s: Vec<f64>,
        motion_ratio: MotionRatio,
    ) -> CornerSeries {
        let static_ratio = motion_ratio.static_ratio();
        CornerSeries {
            name,
            axle,
            damper_mm,
            damper_velocity_mm_s,
            motion_ratio,
            static_ratio,
        }
    }

    /// Wheel over damper motion at sample `i`: the ratio at the wheel travel the static
    /// ratio gives (one fixed-point step), the static ratio for a constant one.
    #[inline]
    pub fn motion_ratio_at(&self, i: usize) -> f64 {
        if self.motion_ratio.is_constant() {
            return self.static_ratio;
        }
        self.motion_ratio
            .at(self.damper_mm[i] * self.static_ratio * 1e-3)
    }

    /// Wheel travel at sample `i`, mm.
    #[inline]
    pub fn wheel_mm(&self, i: usize) -> f64 {
        self.damper_mm[i] * self.motion_ratio_at(i)
    }

    /// Wheel velocity at sample `i`, mm/s.
    #[inline]
    pub fn wheel_velocity_mm_s(&self, i: usize) -> f64 {
        self.damper_velocity_mm_s[i] * self.motion_ratio_at(i)
    }
}

/// A heave damper's motion at the damper, mm and mm/s.
#[derive(Clone, Debug)]
pub struct HeaveSeries {
    pub axle: AxleId,
    pub damper_mm: Vec<f64>,
    pub damper_velocity_mm_s: Vec<f64>,
}

/// The velocity filter as applied.
#[derive(Clone, Debug, Serialize)]
pub struct FilterReport {
    pub kind: &'static str,
    pub order: usize,
    pub window_samples: usize,
    pub window_ms: f64,
    /// Where the derivative gain is 3 dB below an ideal differentiator.
    pub cutoff_hz: f64,
    pub effect: String,
}

/// Velocity from position: a Savitzky-Golay derivative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityFilter {
    /// Window length in ms (rounded to an odd number of samples at the analysis rate).
    pub window_ms: f64,
    /// Polynomial order (2 or 3 recommended; the derivative of orders 1 and 2 is the same).
    pub order: usize,
}

impl Default for VelocityFilter {
    fn default() -> Self {
        VelocityFilter {
            window_ms: 25.0,
            order: 2,
        }
    }
}

/// A uniform clock: sample `i` at `start_ns + i * step_ns` (rounded to the ns).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clock {
    pub start_ns: i64,
    pub step_ns: f64,
    pub len: usize,
}

impl Clock {
    #[inline]
    pub fn time_ns(&self, i: usize) -> i64 {
        // Rounded half up (the offset is never negative), without a libm call per sample.
        self.start_ns + (i as f64 * self.step_ns + 0.5) as i64
    }

    pub fn rate_hz(&self) -> f64 {
        1e9 / self.step_ns
    }

    pub fn times(&self) -> impl Iterator<Item = i64> + '_ {
        (0..self.len).map(|i| self.time_ns(i))
    }
}

/// The slow clock's channels (module docs): sample `j` stands for the analysis-clock
/// samples `j * factor .. (j + 1) * factor` and sits at their centre.
#[derive(Clone, Debug)]
pub struct SlowChannels {
    pub factor: usize,
    pub rate_hz: f64,
    pub len: usize,
    /// Lateral acceleration, m/s^2 (left positive); `None` when the vehicle maps none.
    pub lateral_m_s2: Option<Vec<f64>>,
    /// Suspension roll `(x_left - x_right) / T` per axle (front, rear), deg, left
    /// compressed positive: the block mean of the wheel travels, NaN where a block holds
    /// an invalid sample.
    pub roll_deg: [Vec<f64>; 2],
}

impl SlowChannels {
    pub fn roll_deg(&self, axle: AxleId) -> &[f64] {
        &self.roll_deg[axle as usize]
    }
}

/// The driver channels on the slow clock (each `None` where the vehicle maps none or
/// the log lacks it): what the conditions are found from besides a_y, and nothing else.
/// The caller drops them once the conditions are labelled.
#[derive(Clone, Debug, Default)]
pub struct DriverChannels {
    /// Longitudinal acceleration, m/s^2 (forward positive).
    pub longitudinal_m_s2: Option<Vec<f64>>,
    /// Vehicle speed, km/h.
    pub speed_kmh: Option<Vec<f64>>,
    /// Brake pressure, bar.
    pub brake_bar: Option<Vec<f64>>,
    /// Steering-wheel angle, deg.
    pub steering_deg: Option<Vec<f64>>,
}

/// What [`build`] gives: the analysis channels and the driver channels.
#[derive(Clone, Debug)]
pub struct Signals {
    /// The pots, modes, a_y and roll.
    pub channels: Channels,
    /// For the conditions only.
    pub driver: DriverChannels,
}

/// Every analysis channel.
#[derive(Clone, Debug)]
pub struct Channels {
    pub rate_hz: f64,
    /// Log time of sample 0, ns.
    pub start_ns: i64,
    pub len: usize,
    /// FL, FR, RL, RR.
    pub corners: Vec<CornerSeries>,
    pub heave: Vec<HeaveSeries>,
    /// Track widths front and rear, mm, and the wheelbase, mm: for the derived modes.
    pub track_mm: [f64; 2],
    pub wheelbase_mm: f64,
    pub slow: SlowChannels,
    pub quality: Vec<ChannelQuality>,
    pub filter: FilterReport,
}

impl Channels {
    /// The left and right corners of an axle.
    pub fn axle_corners(&self, axle: AxleId) -> (&CornerSeries, &CornerSeries) {
        match axle {
            AxleId::Front => (&self.corners[0], &self.corners[1]),
            AxleId::Rear => (&self.corners[2], &self.corners[3]),
        }
    }

    fn track(&self, axle: AxleId) -> f64 {
        match axle {
            AxleId::Front => self.track_mm[0],
            AxleId::Rear => self.track_mm[1],
        }
    }

    /// Mean wheel travel of an axle, mm.
    pub fn heave_mm(&self, axle: AxleId) -> Vec<f64> {
        let (l, r) = self.axle_corners(axle);
        (0..self.len)
            .map(|i| 0.5 * (l.wheel_mm(i) + r.wheel_mm(i)))
            .collect()
    }

    /// Heave velocity of an axle at the wheels, mm/s.
    pub fn heave_velocity_mm_s(&self, axle: AxleId) -> Vec<f64> {
        let (l, r) = self.axle_corners(axle);
        (0..self.len)
            .map(|i| 0.5 * (l.wheel_velocity_mm_s(i) + r.wheel_velocity_mm_s(i)))
            .collect()
    }

    /// Suspension roll of an axle at sample `i`, deg (left compressed positive).
    #[inline]
    pub fn roll_deg_at(&self, axle: AxleId, i: usize) -> f64 {
        let (l, r) = self.axle_corners(axle);
        (l.wheel_mm(i) - r.wheel_mm(i)) * (180.0 / std::f64::consts::PI) / self.track(axle)
    }

    /// Roll rate of an axle, deg/s.
    pub fn roll_rate_deg_s(&self, axle: AxleId) -> Vec<f64> {
        let (l, r) = self.axle_corners(axle);
        let to_deg = 180.0 / std::f64::consts::PI / self.track(axle);
        (0..self.len)
            .map(|i| (l.wheel_velocity_mm_s(i) - r.wheel_velocity_mm_s(i)) * to_deg)
            .collect()
    }

    /// Pitch `(heave_front - heave_rear) / wheelbase`, deg (nose down positive).
    pub fn pitch_deg(&self) -> Vec<f64> {
        let to_deg = 180.0 / std::f64::consts::PI / self.wheelbase_mm;
        let c = &self.corners;
        (0..self.len)
            .map(|i| {
                let front = 0.5 * (c[0].wheel_mm(i) + c[1].wheel_mm(i));
                let rear = 0.5 * (c[2].wheel_mm(i) + c[3].wheel_mm(i));
                (front - rear) * to_deg
            })
            .collect()
    }

    /// Warp `(FL - FR) - (RL - RR)` wheel travel, mm.
    pub fn warp_mm(&self) -> Vec<f64> {
        let c = &self.corners;
        (0..self.len)
            .map(|i| (c[0].wheel_mm(i) - c[1].wheel_mm(i)) - (c[2].wheel_mm(i) - c[3].wheel_mm(i)))
            .collect()
    }

    /// Log time of sample `i`, seconds.
    pub fn time_s(&self, i: usize) -> f64 {
        (self.start_ns as f64 + i as f64 * 1e9 / self.rate_hz) * 1e-9
    }

    /// Log time of slow sample `j` (the centre of its block), seconds.
    pub fn slow_time_s(&self, j: usize) -> f64 {
        let f = self.slow.factor as f64;
        self.time_s(0) + (j as f64 * f + (f - 1.0) / 2.0) / self.rate_hz
    }

    /// The analysis-clock samples slow sample `j` stands for.
    pub fn slow_block(&self, j: usize) -> (usize, usize) {
        let f = self.slow.factor;
        ((j * f).min(self.len), ((j + 1) * f).min(self.len))
    }
}

#[cfg(test)]
impl Channels {
    /// Channels of four corners for unit tests: no heave dampers, no slow channels.
    pub(crate) fn for_tests(
        rate_hz: f64,
        corners: Vec<CornerSeries>,
        track_mm: [f64; 2],
    ) -> Channels {
        let len = corners.first().map_or(0, |c| c.damper_mm.len());
        Channels {
            rate_hz,
            start_ns: 0,
            len,
            corners,
            heave: Vec::new(),
            track_mm,
            wheelbase_mm: 1575.0,
            slow: SlowChannels {
                factor: 1,
                rate_hz,
                len,
                lateral_m_s2: None,
                roll_deg: [Vec::new(), Vec::new()],
            },
            quality: Vec::new(),
            filter: FilterReport {
                kind: "test",
                order: 2,
                window_samples: 3,
                window_ms: 3.0 / rate_hz * 1000.0,
                cutoff_hz: 0.0,
                effect: String::new(),
            },
        }
    }
}

mod build;
mod prepare;
mod source;

pub use build::{build, build_owned, SLOW_RATE_HZ};

#[cfg(test)]
mod tests;

