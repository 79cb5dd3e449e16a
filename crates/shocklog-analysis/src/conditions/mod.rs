//! Splitting a session into conditions from the IMU (and brake pressure where logged):
//! straight, braking, corner entry, apex, corner exit and slalom, the paper's working
//! conditions plus what a lap has between them. The result is a label per sample and a
//! segments table.
//!
//! Rules, on a_x and a_y smoothed by a zero-phase moving average:
//! 1. slalom: a run of at least `slalom_min_peaks` lateral lobes of alternating sign,
//!    each peaking above `slalom_peak_g`, peaks at most `slalom_max_half_period_s` apart;
//!    the span runs from the zero crossing before the first lobe to the one after the last;
//! 2. otherwise, with |a_y| above `cornering_g`: entry while |a_y| rises faster than
//!    `transient_g_per_s`, exit while it falls faster, apex when steady above `apex_g`
//!    (a slow low-g part goes to entry or exit by the sign of the change);
//! 3. otherwise braking when a_x is below `-braking_g` or the brake pressure is above
//!    `brake_pressure_bar`, else straight;
//! 4. runs shorter than `flicker_s` (0.15 s) take the label of the run before them.
//!
//! Where logged: below `standstill_kmh` there is no condition (the car stands), and a
//! steering-wheel angle growing faster than `turn_in_deg_per_s` is corner entry even
//! before a_y builds up (turn-in leads the lateral acceleration).

use crate::dsp;
use crate::signals::{Channels, DriverChannels};
use serde::{Deserialize, Serialize};
use shocklog_vehicle::units::G;

/// Condition thresholds (g and g/s), see `docs/analysis.md`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thresholds {
    /// Low-pass of a_x and a_y before classification: moving-average length, s.
    pub smoothing_s: f64,
    /// |a_y| above this is cornering.
    pub cornering_g: f64,
    /// |a_y| above this with a small rate is a steady apex.
    pub apex_g: f64,
    /// d|a_y|/dt beyond this is entry (rising) or exit (falling).
    pub transient_g_per_s: f64,
    /// a_x below minus this is braking.
    pub braking_g: f64,
    /// Brake pressure above this is braking (when logged), bar.
    pub brake_pressure_bar: f64,
    /// Below this speed (when logged) the car is standing: no condition, km/h.
    pub standstill_kmh: f64,
    /// Steering-wheel angle growing faster than this (when logged) is turn-in, a corner
    /// entry even before a_y builds up, deg/s.
    pub turn_in_deg_per_s: f64,
    /// Slalom: at least this many alternating-sign lateral peaks...
    pub slalom_min_peaks: usize,
    /// ...each above this |a_y|...
    pub slalom_peak_g: f64,
    /// ...at most this far apart, s.
    pub slalom_max_half_period_s: f64,
    /// Runs shorter than this take the label of the run before them (a condition must
    /// last to count), s.
    pub flicker_s: f64,
    /// Window of the Savitzky-Golay derivative that gives d|a_y|/dt (and the steering
    /// rate), s.
    pub rate_window_s: f64,
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds {
            smoothing_s: 0.1,
            cornering_g: 0.1,
            apex_g: 0.5,
            transient_g_per_s: 0.25,
            braking_g: 0.1,
            brake_pressure_bar: 5.0,
            standstill_kmh: 5.0,
            turn_in_deg_per_s: 60.0,
            slalom_min_peaks: 3,
            slalom_peak_g: 0.5,
            slalom_max_half_period_s: 2.0,
            flicker_s: 0.15,
            rate_window_s: 0.2,
        }
    }
}

/// A driving condition.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Condition {
    /// Straight-line driving, constant speed or accelerating.
    Straight,
    /// Straight-line braking before turn-in.
    Braking,
    /// Turn-in: lateral acceleration rising (while the braking fades).
    CornerEntry,
    /// Steady cornering.
    Apex,
    /// Lateral acceleration falling while the car accelerates.
    CornerExit,
    /// A run of alternating-sign corners.
    Slalom,
}

impl Condition {
    /// Every condition, in the order the summary lists them.
    pub const ALL: [Condition; 6] = [
        Condition::Straight,
        Condition::Braking,
        Condition::CornerEntry,
        Condition::Apex,
        Condition::CornerExit,
        Condition::Slalom,
    ];

    /// The condition's name as summary.json writes it (`corner_entry`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            Condition::Straight => "straight",
            Condition::Braking => "braking",
            Condition::CornerEntry => "corner_entry",
            Condition::Apex => "apex",
            Condition::CornerExit => "corner_exit",
            Condition::Slalom => "slalom",
        }
    }
}

/// A key of the per-condition figures: every sample, or one condition's. Serialised as
/// `"all"` or the condition's name, as summary.json has always written it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ConditionKey {
    /// Every sample of the session.
    All,
    /// The samples of one condition.
    Only(Condition),
}

impl ConditionKey {
    /// `all` or the condition's name.
    pub fn as_str(self) -> &'static str {
        match self {
            ConditionKey::All => "all",
            ConditionKey::Only(c) => c.as_str(),
        }
    }

    /// The condition, `None` for [`ConditionKey::All`].
    pub fn condition(self) -> Option<Condition> {
        match self {
            ConditionKey::All => None,
            ConditionKey::Only(c) => Some(c),
        }
    }
}

impl std::fmt::Display for ConditionKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Serialize for ConditionKey {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.as_str())
    }
}

/// Every slow-clock sample's condition, and the channels they were found from.
#[derive(Clone, Debug, Default)]
pub struct Labels {
    /// One per slow-clock sample (`None` where a_y is invalid or the car stands); empty
    /// without lateral acceleration.
    pub slow: Vec<Option<Condition>>,
    /// The channels the conditions were found from, e.g. `lateral acceleration, speed`.
    pub source: String,
}

/// Labels the session's conditions on the slow clock from a_y and the driver channels.
pub fn label(channels: &Channels, driver: &DriverChannels, thresholds: &Thresholds) -> Labels {
    let Some(lateral) = channels.slow.lateral_m_s2.as_deref() else {
        return Labels::default();
    };
    let slow = classify(
        lateral,
        Driver {
            longitudinal_m_s2: driver.longitudinal_m_s2.as_deref(),
            brake_bar: driver.brake_bar.as_deref(),
            speed_kmh: driver.speed_kmh.as_deref(),
            steering_deg: driver.steering_deg.as_deref(),
        },
        channels.slow.rate_hz,
        thresholds,
    );
    let mut used = vec!["lateral acceleration"];
    for (present, name) in [
        (
            driver.longitudinal_m_s2.is_some(),
            "longitudinal acceleration",
        ),
        (driver.brake_bar.is_some(), "brake pressure"),
        (driver.speed_kmh.is_some(), "speed"),
        (driver.steering_deg.is_some(), "steering"),
    ] {
        if present {
            used.push(name);
        }
    }
    Labels {
        slow,
        source: used.join(", "),
    }
}

/// A run of samples `[start, end)` in one condition.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub(crate) struct Segment {
    pub(crate) start: usize,
    pub(crate) end: usize,
    pub(crate) condition: Condition,
}

/// The optional driver and speed channels, on the same clock as a_y.
#[derive(Clone, Copy, Default)]
pub(crate) struct Driver<'a> {
    pub(crate) longitudinal_m_s2: Option<&'a [f64]>,
    pub(crate) brake_bar: Option<&'a [f64]>,
    pub(crate) speed_kmh: Option<&'a [f64]>,
    pub(crate) steering_deg: Option<&'a [f64]>,
}

/// Labels every sample; `None` where a_y is invalid or the car stands. `rate_hz` is the
/// clock of the inputs (a_y required, the driver channels optional).
pub(crate) fn classify(
    lateral_m_s2: &[f64],
    driver: Driver<'_>,
    rate_hz: f64,
    t: &Thresholds,
) -> Vec<Option<Condition>> {
    let Driver {
        longitudinal_m_s2,
        brake_bar,
        speed_kmh,
        steering_deg,
    } = driver;
    let window = ((t.smoothing_s * rate_hz).round() as usize).max(1) | 1;
    let ay_g: Vec<f64> = filled(lateral_m_s2).iter().map(|v| v / G).collect();
    let ay = smooth(&ay_g, window);
    let ax = longitudinal_m_s2
        .map(|a| smooth(&filled(a).iter().map(|v| v / G).collect::<Vec<_>>(), window));
    let magnitude: Vec<f64> = ay.iter().map(|v| v.abs()).collect();
    let rate_window = ((t.rate_window_s * rate_hz).round() as usize).max(3) | 1;
    let rate = dsp::savitzky_golay_derivative(&magnitude, rate_hz, rate_window, 2)
        .unwrap_or_else(|| vec![0.0; ay.len()]);
    let slalom = slalom_mask(&ay, rate_hz, t);
    // Turn-in: the steering-wheel angle's magnitude growing fast.
    let steering_rate = steering_deg.and_then(|steering| {
        let magnitude: Vec<f64> = smooth(&filled(steering), window)
            .iter()
            .map(|v| v.abs())
            .collect();
        dsp::savitzky_golay_derivative(&magnitude, rate_hz, rate_window, 2)
    });
    let labels: Vec<Option<Condition>> = (0..ay.len())
        .map(|i| {
            if !lateral_m_s2[i].is_finite() {
                return None;
            }
            if speed_kmh.is_some_and(|v| v[i].is_finite() && v[i] < t.standstill_kmh) {
                return None;
            }
            if slalom[i] {
                return Some(Condition::Slalom);
            }
            let (g, r) = (
                magnitude[i],
                if rate[i].is_finite() { rate[i] } else { 0.0 },
            );
            if steering_rate
                .as_ref()
                .is_some_and(|s| s[i] > t.turn_in_deg_per_s)
                && r >= 0.0
            {
                return Some(Condition::CornerEntry);
            }
            if g >= t.cornering_g {
                return Some(if r > t.transient_g_per_s {
                    Condition::CornerEntry
                } else if r < -t.transient_g_per_s {
                    Condition::CornerExit
                } else if g >= t.apex_g {
                    Condition::Apex
                } else if r >= 0.0 {
                    Condition::CornerEntry
                } else {
                    Condition::CornerExit
                });
            }
            let braking_ax = ax.as_ref().is_some_and(|ax| ax[i] < -t.braking_g);
            let braking_pressure = brake_bar.is_some_and(|b| b[i] > t.brake_pressure_bar);
            Some(if braking_ax || braking_pressure {
                Condition::Braking
            } else {
                Condition::Straight
            })
        })
        .collect();
    merge_flicker(labels, ((t.flicker_s * rate_hz).round() as usize).max(1))
}

/// Runs shorter than `min_len` samples take the label of the run before them: a
/// threshold crossed for a few samples is noise, not a condition.
fn merge_flicker(mut labels: Vec<Option<Condition>>, min_len: usize) -> Vec<Option<Condition>> {
    let mut i = 0;
    let mut previous: Option<Condition> = None;
    while i < labels.len() {
        let label = labels[i];
        let start = i;
        while i < labels.len() && labels[i] == label {
            i += 1;
        }
        match (label, previous) {
            (Some(_), Some(before)) if i - start < min_len => {
                labels[start..i].iter_mut().for_each(|l| *l = Some(before))
            }
            (Some(current), _) => previous = Some(current),
            (None, _) => {}
        }
    }
    labels
}

/// NaN replaced by the previous valid value (0 before the first), so smoothing spans
/// short dropouts; the labels themselves stay `None` there.
fn filled(values: &[f64]) -> Vec<f64> {
    let mut last = 0.0;
    values
        .iter()
        .map(|&v| {
            if v.is_finite() {
                last = v;
            }
            last
        })
        .collect()
}

/// Moving average with the ends held (no NaN at the edges).
fn smooth(values: &[f64], window: usize) -> Vec<f64> {
    let mut out = dsp::moving_average(values, window);
    let half = window / 2;
    let n = out.len();
    if n > 2 * half {
        for i in 0..half {
            out[i] = out[half];
            out[n - 1 - i] = out[n - 1 - half];
        }
    } else {
        out.copy_from_slice(values);
    }
    out
}

/// Samples inside slalom runs.
fn slalom_mask(ay_g: &[f64], rate_hz: f64, t: &Thresholds) -> Vec<bool> {
    // Lobes between zero crossings: (start, end, peak index, sign).
    let mut lobes: Vec<(usize, usize, usize, f64)> = Vec::new();
    let mut start = 0;
    for i in 1..=ay_g.len() {
        let crossed = i == ay_g.len() || (ay_g[i] >= 0.0) != (ay_g[start] >= 0.0);
        if crossed {
            let peak = (start..i)
                .max_by(|&a, &b| ay_g[a].abs().total_cmp(&ay_g[b].abs()))
                .unwrap_or(start);
            lobes.push((start, i, peak, ay_g[start].signum()));
            start = i;
        }
    }
    let max_gap = (t.slalom_max_half_period_s * rate_hz) as usize;
    let mut mask = vec![false; ay_g.len()];
    let significant: Vec<&(usize, usize, usize, f64)> = lobes
        .iter()
        .filter(|l| ay_g[l.2].abs() >= t.slalom_peak_g)
        .collect();
    let mut run_start = 0;
    for k in 1..=significant.len() {
        let continues = k < significant.len()
            && significant[k].3 != significant[k - 1].3
            && significant[k].2 - significant[k - 1].2 <= max_gap
            // No quiet lobe of its own between two peaks.
            && significant[k].0 == significant[k - 1].1;
        if !continues {
            if k - run_start >= t.slalom_min_peaks {
                // From where the first lobe rises through half the cornering threshold to
                // where the last one falls through it: a lobe that never returns to zero
                // (an accelerometer bias) does not run on to the end of the log.
                let quiet = 0.5 * t.cornering_g;
                let (first, last) = (significant[run_start], significant[k - 1]);
                let from = (first.0..=first.2)
                    .rev()
                    .find(|&i| ay_g[i].abs() < quiet)
                    .map_or(first.0, |i| i + 1);
                let to = (last.2..last.1)
                    .find(|&i| ay_g[i].abs() < quiet)
                    .unwrap_or(last.1);
                mask[from..to].iter_mut().for_each(|m| *m = true);
            }
            run_start = k;
        }
    }
    mask
}

/// Contiguous runs of one label (unlabelled samples end a run and are left out).
pub(crate) fn segments(labels: &[Option<Condition>]) -> Vec<Segment> {
    let mut out: Vec<Segment> = Vec::new();
    for (i, label) in labels.iter().enumerate() {
        let Some(condition) = *label else { continue };
        match out.last_mut() {
            Some(last) if last.condition == condition && last.end == i => last.end = i + 1,
            _ => out.push(Segment {
                start: i,
                end: i + 1,
                condition,
            }),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const RATE: f64 = 100.0;

    fn series(f: impl Fn(f64) -> f64, seconds: f64) -> Vec<f64> {
        (0..(seconds * RATE) as usize)
            .map(|i| f(i as f64 / RATE))
            .collect()
    }

    fn smoothstep(x: f64) -> f64 {
        let x = x.clamp(0.0, 1.0);
        x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)
    }

    #[test]
    fn a_corner_is_braking_entry_apex_exit() {
        // Straight 0-2 s, braking 2-3 s, entry 3-4 s (a_y rises to 1.4 g), apex 4-7 s,
        // exit 7-8 s, straight after.
        let ay = series(
            |t| 1.4 * G * (smoothstep(t - 3.0) - smoothstep(t - 7.0)),
            10.0,
        );
        let ax = series(
            |t| {
                if (2.0..3.5).contains(&t) {
                    -1.2 * G
                } else {
                    0.0
                }
            },
            10.0,
        );
        let labels = classify(
            &ay,
            Driver {
                longitudinal_m_s2: Some(&ax),
                ..Driver::default()
            },
            RATE,
            &Thresholds::default(),
        );
        let at = |t: f64| labels[(t * RATE) as usize].unwrap();
        assert_eq!(at(1.0), Condition::Straight);
        assert_eq!(at(2.5), Condition::Braking);
        assert_eq!(at(3.5), Condition::CornerEntry);
        assert_eq!(at(5.5), Condition::Apex);
        assert_eq!(at(7.5), Condition::CornerExit);
        assert_eq!(at(9.0), Condition::Straight);
        let segs = segments(&labels);
        assert_eq!(
            segs.iter().map(|s| s.condition).collect::<Vec<_>>()[..3],
            [
                Condition::Straight,
                Condition::Braking,
                Condition::CornerEntry
            ]
        );
    }

    #[test]
    fn alternating_lobes_are_a_slalom_but_one_corner_is_not() {
        let ay = series(
            |t| {
                if (2.0..8.0).contains(&t) {
                    1.1 * G * (std::f64::consts::PI * (t - 2.0)).sin()
                } else {
                    0.0
                }
            },
            10.0,
        );
        let labels = classify(&ay, Driver::default(), RATE, &Thresholds::default());
        assert_eq!(labels[(5.0 * RATE) as usize], Some(Condition::Slalom));
        assert_eq!(labels[(2.6 * RATE) as usize], Some(Condition::Slalom));
        assert_eq!(labels[(9.0 * RATE) as usize], Some(Condition::Straight));
        let one = series(
            |t| {
                if (2.0..4.0).contains(&t) {
                    1.1 * G * (std::f64::consts::PI * (t - 2.0) / 2.0).sin()
                } else {
                    0.0
                }
            },
            6.0,
        );
        let labels = classify(&one, Driver::default(), RATE, &Thresholds::default());
        assert!(!labels.contains(&Some(Condition::Slalom)));
    }

    #[test]
    fn invalid_lateral_samples_have_no_label() {
        let mut ay = vec![0.0; 100];
        ay[50] = f64::NAN;
        let labels = classify(&ay, Driver::default(), RATE, &Thresholds::default());
        assert_eq!(labels[50], None);
        assert_eq!(segments(&labels).len(), 2);
    }

    #[test]
    fn standstill_has_no_condition_and_fast_steering_is_turn_in() {
        let ay = vec![0.0; 300];
        let speed = series(|t| if t < 1.0 { 0.0 } else { 60.0 }, 3.0);
        let steering = series(|t| if t > 2.0 { 200.0 * (t - 2.0) } else { 0.0 }, 3.0);
        let driver = Driver {
            speed_kmh: Some(&speed),
            steering_deg: Some(&steering),
            ..Driver::default()
        };
        let labels = classify(&ay, driver, RATE, &Thresholds::default());
        assert_eq!(labels[50], None);
        assert_eq!(labels[150], Some(Condition::Straight));
        assert_eq!(labels[260], Some(Condition::CornerEntry));
    }

    #[test]
    fn brake_pressure_marks_braking_without_an_accelerometer_reading() {
        let ay = vec![0.0; 100];
        let brake = series(|t| if t > 0.5 { 30.0 } else { 0.0 }, 1.0);
        let labels = classify(
            &ay,
            Driver {
                brake_bar: Some(&brake),
                ..Driver::default()
            },
            RATE,
            &Thresholds::default(),
        );
        assert_eq!(labels[80], Some(Condition::Braking));
        assert_eq!(labels[20], Some(Condition::Straight));
    }
}
