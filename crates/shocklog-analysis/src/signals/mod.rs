//! From logged signals to the analysis channels: calibration, zero, checks (flat,
//! clipped, NaN runs, time going backwards, gaps, sample-rate changes), resampling, the
//! velocity filter, wheel motion through the motion ratios, and the suspension roll per
//! axle.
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
use shocklog_vehicle::{AxleId, MotionRatio, PerAxle, PerCorner};

pub use velocity::{FilterSource, VelocityFilter};

/// Why the analysis channels cannot be built from a log.
#[derive(Debug, thiserror::Error)]
pub enum SignalError {
    /// The vehicle maps no channels.
    #[error("the vehicle has no `[channels]` map; add one naming the pot and IMU signals (docs/vehicle.md)")]
    NoChannelMap,
    /// A mapped signal is not in the log.
    #[error(
        "channel `{role}`: signal `{signal}` is not in the log{hint}; the log has: {available}"
    )]
    Missing {
        /// The channel's role, e.g. `pots.fl`.
        role: String,
        /// The signal the vehicle maps to it.
        signal: String,
        /// ` (closest: ...)` naming the log's nearest signal names, or empty.
        hint: String,
        /// The log's signals with samples, listed.
        available: String,
    },
    /// A mapped signal has too few samples to analyse.
    #[error("channel `{role}` (`{signal}`) has fewer than {minimum} samples ({samples})")]
    TooShort {
        /// The channel's role, e.g. `pots.fl`.
        role: String,
        /// The signal the vehicle maps to it.
        signal: String,
        /// Samples it has.
        samples: usize,
        /// Samples it needs.
        minimum: usize,
    },
    /// The corner pots share no time span.
    #[error("the pots do not overlap in time: no common span to analyse")]
    NoOverlap,
    /// The pots' time span is far longer than their samples can fill (a clock jump).
    #[error("the pots span {span_s:.0} s but hold only {samples} samples: the timestamps jump (a clock set mid-log?); analyse the part with a steady clock")]
    Span {
        /// The pots' common span, s.
        span_s: f64,
        /// Samples of the pot with the most.
        samples: usize,
    },
    /// The velocity filter's window is too short for its polynomial order.
    #[error("the velocity filter: a {window} sample window cannot fit order {order}; use a longer `window_ms` or a lower order")]
    Filter {
        /// Window length, samples of the analysis clock.
        window: usize,
        /// Polynomial order.
        order: usize,
    },
}

/// What the checks found on one channel.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ChannelQuality {
    /// The channel's role, e.g. `pots.fl` or `lateral_acceleration`.
    pub role: String,
    /// The log signal mapped to it.
    pub signal: String,
    /// Samples as logged.
    pub samples: usize,
    /// Mean rate of the samples as logged, Hz.
    pub rate_hz: f64,
    /// Samples dropped because their time went backwards.
    pub backwards_dropped: usize,
    /// NaN samples after calibration.
    pub nan_samples: usize,
    /// Runs of consecutive NaN samples.
    pub nan_runs: usize,
    /// Gaps longer than five median intervals.
    pub gaps: usize,
    /// The longest of them, s.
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
    /// What the checks found on this channel, in words.
    pub warnings: Vec<String>,
}

/// A corner: damper motion, mm and mm/s, NaN where invalid, and the motion ratio that
/// takes it to the wheel. Wheel motion is computed per sample ([`CornerSeries::wheel_mm`]
/// and friends) rather than held: two more full-length vectors per corner otherwise.
#[derive(Clone, Debug)]
pub struct CornerSeries {
    /// `FL`, `FR`, `RL` or `RR`.
    pub name: &'static str,
    /// Damper travel from the zero, mm (compression positive), NaN where invalid.
    pub damper_mm: Vec<f64>,
    /// Damper velocity, mm/s (compression positive), NaN where invalid.
    pub damper_velocity_mm_s: Vec<f64>,
    motion_ratio: MotionRatio,
    static_ratio: f64,
}

impl CornerSeries {
    pub(crate) fn new(
        name: &'static str,
        damper_mm: Vec<f64>,
        damper_velocity_mm_s: Vec<f64>,
        motion_ratio: MotionRatio,
    ) -> CornerSeries {
        let static_ratio = motion_ratio.static_ratio();
        CornerSeries {
            name,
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
    /// The axle of the heave (third) damper.
    pub axle: AxleId,
    /// Heave damper travel from the zero, mm, NaN where invalid.
    pub damper_mm: Vec<f64>,
    /// Heave damper velocity, mm/s, NaN where invalid.
    pub damper_velocity_mm_s: Vec<f64>,
}

/// The damper velocity filter as applied.
#[derive(Clone, Debug, Serialize)]
pub struct FilterReport {
    /// The filter: `savitzky_golay`.
    pub kind: &'static str,
    /// Polynomial order.
    pub order: usize,
    /// Window length, samples of the analysis clock (odd).
    pub window_samples: usize,
    /// Window length, ms.
    pub window_ms: f64,
    /// Where the derivative gain is 3 dB below an ideal differentiator, Hz.
    pub cutoff_hz: f64,
    /// What the filter does to the damper velocities, in words.
    pub effect: String,
    /// Chosen from the pot rate, or configured.
    pub source: FilterSource,
    /// The window configured, ms; `None` when chosen from the pot rate.
    pub configured_window_ms: Option<f64>,
    /// The derivative's gain at 20 Hz (top of the wheel-hop band) relative to an ideal
    /// differentiator (0 when 20 Hz is past the Nyquist frequency).
    pub gain_at_20_hz: f64,
    /// White pot noise of 1 mm rms reads as this much velocity noise, mm/s rms: the noise
    /// floor is this times the pot noise.
    pub noise_gain_mm_s_per_mm: f64,
    /// What the window and the rate cost, in words (also in the summary's warnings).
    pub warnings: Vec<String>,
}

/// A uniform clock: sample `i` at `start_ns + i * step_ns` (rounded to the ns).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Clock {
    pub(crate) start_ns: i64,
    pub(crate) step_ns: f64,
    pub(crate) len: usize,
}

impl Clock {
    #[inline]
    pub(crate) fn time_ns(&self, i: usize) -> i64 {
        // Rounded half up (the offset is never negative), without a libm call per sample.
        self.start_ns + (i as f64 * self.step_ns + 0.5) as i64
    }

    pub(crate) fn rate_hz(&self) -> f64 {
        1e9 / self.step_ns
    }

    pub(crate) fn times(&self) -> impl Iterator<Item = i64> + '_ {
        (0..self.len).map(|i| self.time_ns(i))
    }
}

/// The slow clock's channels (module docs): sample `j` stands for the analysis-clock
/// samples `j * factor .. (j + 1) * factor` and sits at their centre.
#[derive(Clone, Debug)]
pub struct SlowChannels {
    /// Analysis-clock samples per slow sample.
    pub factor: usize,
    /// The slow clock, Hz (about [`SLOW_RATE_HZ`]).
    pub rate_hz: f64,
    /// Slow samples.
    pub len: usize,
    /// Lateral acceleration, m/s^2 (left positive); `None` when the vehicle maps none.
    pub lateral_m_s2: Option<Vec<f64>>,
    /// Lateral acceleration from yaw rate times speed, m/s^2 (left positive), where both
    /// are mapped: free of the chassis vibration that swamps an accelerometer (about
    /// 2 g rms on a hard-mounted IMU), short of the sideslip rate's share (`v beta'`).
    pub lateral_kinematic_m_s2: Option<Vec<f64>>,
    /// Vertical acceleration of the body at the IMU, m/s^2, up positive; `None` when the
    /// vehicle maps none. For the body/wheel transmissibility only.
    pub vertical_m_s2: Option<Vec<f64>>,
    /// Suspension roll `(x_left - x_right) / T` per axle, deg, left compressed positive:
    /// the block mean of the wheel travels, NaN where a block holds an invalid sample.
    pub roll_deg: PerAxle<Vec<f64>>,
}

impl SlowChannels {
    /// The suspension roll of `axle` on the slow clock, deg.
    pub fn roll_deg(&self, axle: AxleId) -> &[f64] {
        &self.roll_deg[axle]
    }
}

/// The driver channels on the slow clock (each `None` where the vehicle maps none or
/// the log lacks it): what the conditions are found from besides a_y, and what the trace
/// figure draws under the dampers (`traces`).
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
    /// Yaw rate, deg/s (turning left positive).
    pub yaw_rate_deg_s: Option<Vec<f64>>,
}

/// What [`build`] gives: the analysis channels and the driver channels.
#[derive(Clone, Debug)]
pub struct Signals {
    /// The pots, modes, a_y and roll.
    pub channels: Channels,
    /// For the conditions and the trace figure.
    pub driver: DriverChannels,
}

/// Every analysis channel.
#[derive(Clone, Debug)]
pub struct Channels {
    /// The analysis clock, Hz.
    pub rate_hz: f64,
    /// Log time of sample 0, ns.
    pub start_ns: i64,
    /// Analysis-clock samples.
    pub len: usize,
    /// The four corners.
    pub corners: PerCorner<CornerSeries>,
    /// The heave dampers with a mapped pot, front first.
    pub heave: Vec<HeaveSeries>,
    /// Track widths, mm: for the roll formulas.
    pub track_mm: PerAxle<f64>,
    /// The wheelbase, mm: for pitch.
    pub wheelbase_mm: f64,
    /// a_y and roll on the slow clock.
    pub slow: SlowChannels,
    /// What the checks found per channel.
    pub quality: Vec<ChannelQuality>,
    /// The velocity filter as applied.
    pub filter: FilterReport,
}

impl Channels {
    /// The samples of slow-clock ranges `[start, end)` joined end to end, in order (for
    /// the laps analysed): every series is cut at the ranges' analysis-clock blocks, so
    /// the slow clock stays aligned. Derived before the cut (filters, zeros, roll), so a
    /// join adds no filter transient; the clock restarts at the first range's start.
    pub fn select(&self, slow_ranges: &[(usize, usize)]) -> Channels {
        let f = self.slow.factor;
        let slow_ranges: Vec<(usize, usize)> = slow_ranges
            .iter()
            .map(|&(a, b)| (a.min(self.slow.len), b.min(self.slow.len)))
            .filter(|(a, b)| a < b)
            .collect();
        let fast: Vec<(usize, usize)> = slow_ranges
            .iter()
            .map(|&(a, b)| ((a * f).min(self.len), (b * f).min(self.len)))
            .collect();
        let cut = |v: &[f64], ranges: &[(usize, usize)]| -> Vec<f64> {
            let mut out = Vec::with_capacity(ranges.iter().map(|(a, b)| b - a).sum());
            for &(a, b) in ranges {
                out.extend_from_slice(&v[a.min(v.len())..b.min(v.len())]);
            }
            out
        };
        let corner = |c: &CornerSeries| CornerSeries {
            name: c.name,
            damper_mm: cut(&c.damper_mm, &fast),
            damper_velocity_mm_s: cut(&c.damper_velocity_mm_s, &fast),
            motion_ratio: c.motion_ratio.clone(),
            static_ratio: c.static_ratio,
        };
        let len = fast.iter().map(|(a, b)| b - a).sum();
        let first_ns = fast.first().map_or(0, |&(a, _)| a);
        Channels {
            rate_hz: self.rate_hz,
            start_ns: self.start_ns + (first_ns as f64 * 1e9 / self.rate_hz).round() as i64,
            len,
            corners: PerCorner {
                fl: corner(&self.corners.fl),
                fr: corner(&self.corners.fr),
                rl: corner(&self.corners.rl),
                rr: corner(&self.corners.rr),
            },
            heave: self
                .heave
                .iter()
                .map(|h| HeaveSeries {
                    axle: h.axle,
                    damper_mm: cut(&h.damper_mm, &fast),
                    damper_velocity_mm_s: cut(&h.damper_velocity_mm_s, &fast),
                })
                .collect(),
            track_mm: self.track_mm,
            wheelbase_mm: self.wheelbase_mm,
            slow: SlowChannels {
                factor: f,
                rate_hz: self.slow.rate_hz,
                len: slow_ranges.iter().map(|(a, b)| b - a).sum(),
                lateral_m_s2: self
                    .slow
                    .lateral_m_s2
                    .as_deref()
                    .map(|v| cut(v, &slow_ranges)),
                lateral_kinematic_m_s2: self
                    .slow
                    .lateral_kinematic_m_s2
                    .as_deref()
                    .map(|v| cut(v, &slow_ranges)),
                vertical_m_s2: self
                    .slow
                    .vertical_m_s2
                    .as_deref()
                    .map(|v| cut(v, &slow_ranges)),
                roll_deg: PerAxle {
                    front: cut(&self.slow.roll_deg.front, &slow_ranges),
                    rear: cut(&self.slow.roll_deg.rear, &slow_ranges),
                },
            },
            quality: self.quality.clone(),
            filter: self.filter.clone(),
        }
    }

    /// The left and right corners of an axle.
    pub fn axle_corners(&self, axle: AxleId) -> (&CornerSeries, &CornerSeries) {
        match axle {
            AxleId::Front => (&self.corners.fl, &self.corners.fr),
            AxleId::Rear => (&self.corners.rl, &self.corners.rr),
        }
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
        (l.wheel_mm(i) - r.wheel_mm(i)) * (180.0 / std::f64::consts::PI) / self.track_mm[axle]
    }

    /// Roll rate of an axle, deg/s.
    pub fn roll_rate_deg_s(&self, axle: AxleId) -> Vec<f64> {
        let (l, r) = self.axle_corners(axle);
        let to_deg = 180.0 / std::f64::consts::PI / self.track_mm[axle];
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
                let front = 0.5 * (c.fl.wheel_mm(i) + c.fr.wheel_mm(i));
                let rear = 0.5 * (c.rl.wheel_mm(i) + c.rr.wheel_mm(i));
                (front - rear) * to_deg
            })
            .collect()
    }

    /// Warp `(FL - FR) - (RL - RR)` wheel travel, mm.
    pub fn warp_mm(&self) -> Vec<f64> {
        let c = &self.corners;
        (0..self.len)
            .map(|i| (c.fl.wheel_mm(i) - c.fr.wheel_mm(i)) - (c.rl.wheel_mm(i) - c.rr.wheel_mm(i)))
            .collect()
    }
}

mod build;
mod prepare;
mod source;
pub mod velocity;

pub(crate) use build::block_means;
pub use build::{build, SLOW_RATE_HZ};

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_velocity;
