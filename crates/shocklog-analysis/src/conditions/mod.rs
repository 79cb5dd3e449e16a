//! Splitting a session into conditions from the IMU and the pots (and speed, steering and
//! brake pressure where logged): standing, straight, braking, corner entry, apex and
//! corner exit of each side, and slalom. The result is a label per slow-clock sample and
//! a segments table.
//!
//! The rules (thresholds in [`Thresholds`], `[analysis.conditions]`, docs/analysis.md):
//! 1. **standing**: the pots quiet (the slow-clock damper velocity rms over
//!    `standing_window_s` under `standing_damper_mm_s`) and the IMU quiet (its means over
//!    `standing_accel_window_s` within `standing_accel_g` of their value over the quiet
//!    samples) for at least `standing_min_s`; where speed is logged, speed decides
//!    (`standstill_kmh`);
//! 2. the IMU's static tilt (a_x and a_y at rest) is the mean over the standing samples,
//!    or over `imu_zero_window_s` when set; it is taken off a_x and a_y;
//! 3. **corners** are lobes of the turn signal, the smoothed steering angle where logged
//!    (it is noise-free and leads a_y), else the yaw rate (a gyro hardly feels the
//!    chassis vibration that swamps the accelerometer), else smoothed a_y: a lobe runs
//!    while the signal keeps one sign above its quiet level (`steering_quiet_deg`,
//!    `yaw_quiet_deg_s`, `corner_quiet_g`), runs of one sign less than `lobe_bridge_s`
//!    apart joined; each end is then carried outward (at most `lobe_bridge_s`) while the
//!    signal keeps its sign and falls, down to `turn_floor_share` of the quiet level
//!    (steering, yaw rate) or to zero (a_y), towards the turn's true start and end; a
//!    lobe counts when its a_y peaks above `cornering_g`;
//! 4. **slalom**: at least `slalom_min_peaks` consecutive lobes of alternating sign, each
//!    peaking above `slalom_peak_g`, each lasting at most `slalom_max_half_period_s` and
//!    within `slalom_period_tolerance` of the run's median lobe, each starting at most
//!    `slalom_max_gap_share` of the previous lobe's length after it (lengths and gaps
//!    between the quiet-level crossings, before the ends are carried): a rhythm, not any
//!    run of alternating corners;
//! 5. any other lobe is a corner of its side: **apex** where the turn signal is within
//!    `apex_share` of the lobe's plateau (the median of the lobe's samples within
//!    `apex_top_share` of its `apex_top_quantile`), **entry** before, **exit** after; a lobe whose a_y stays under `apex_g` has no apex (entry up to its peak);
//! 6. otherwise **braking** when the brake pressure is above `brake_pressure_bar` (where
//!    logged) or else a_x (smoothed twice over `braking_smoothing_s`) below `-braking_g`,
//!    else **straight**;
//! 7. runs shorter than `flicker_s` take the label of the run before them.
//!
//! Entry and exit come from levels inside each lobe, not from a threshold on the rate of
//! a_y: on a real car's IMU (vibration of about 2 g rms) the rate of a 0.1 s-smoothed
//! |a_y| has 2-3 g/s rms noise, ten times any usable rate threshold, while the plateau
//! level of a lobe is known within a few hundredths of a g.

use crate::dsp;
use crate::signals::{Channels, DriverChannels};
use serde::{Deserialize, Serialize};
use shocklog_vehicle::units::G;

/// Condition thresholds, see the module docs and `docs/analysis.md`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thresholds {
    /// Low-pass of a_x, a_y and steering before classification: moving-average length, s.
    pub smoothing_s: f64,
    /// A lobe whose smoothed |a_y| peaks above this is a corner, g.
    pub cornering_g: f64,
    /// A lobe of smoothed a_y runs while |a_y| stays above this, g.
    pub corner_quiet_g: f64,
    /// A lobe of the steering angle (when logged) runs while |angle| stays above this, deg.
    pub steering_quiet_deg: f64,
    /// A lobe of the yaw rate (when logged, without steering) runs while |rate| stays
    /// above this, deg/s.
    pub yaw_quiet_deg_s: f64,
    /// A corner whose |a_y| peaks under this has no apex, g.
    pub apex_g: f64,
    /// Apex: the turn signal within this share of the lobe's plateau (0-1).
    pub apex_share: f64,
    /// The plateau is the median of the lobe's top: the samples within `apex_top_share`
    /// (0-1) of its `apex_top_quantile` (0-1).
    pub apex_top_quantile: f64,
    /// See `apex_top_quantile`.
    pub apex_top_share: f64,
    /// Lobes of one sign less than this apart are one lobe, and a lobe is carried
    /// outward at most this far, s.
    pub lobe_bridge_s: f64,
    /// a_x below minus this is braking, g.
    pub braking_g: f64,
    /// Low-pass of a_x for braking: moving-average length (applied twice), s.
    pub braking_smoothing_s: f64,
    /// Brake pressure above this is braking (when logged), bar.
    pub brake_pressure_bar: f64,
    /// Below this speed (when logged) the car is standing, km/h.
    pub standstill_kmh: f64,
    /// Pots quiet: the slow-clock damper velocity rms (all corners) under this, mm/s.
    pub standing_damper_mm_s: f64,
    /// IMU quiet: means over `standing_accel_window_s` of a_x and a_y within this of
    /// their value at rest, g.
    pub standing_accel_g: f64,
    /// Window of the IMU's means for standing, s.
    pub standing_accel_window_s: f64,
    /// Window of the pots' rms, s.
    pub standing_window_s: f64,
    /// A standstill lasts at least this long, s.
    pub standing_min_s: f64,
    /// Where the IMU reads zero acceleration, s from the log's start (`[from, to]`);
    /// `None`: the standstill samples, if any.
    pub imu_zero_window_s: Option<[f64; 2]>,
    /// Slalom: at least this many alternating-sign lobes...
    pub slalom_min_peaks: usize,
    /// ...each peaking above this |a_y|, g...
    pub slalom_peak_g: f64,
    /// ...each at most this long, s...
    pub slalom_max_half_period_s: f64,
    /// ...and within this share of the run's median lobe length (a rhythm)...
    pub slalom_period_tolerance: f64,
    /// ...each starting at most this share of the previous lobe's length after that
    /// lobe ends (adjacent).
    pub slalom_max_gap_share: f64,
    /// A lobe of the steering or the yaw rate is carried outward from its quiet level
    /// while the signal keeps falling and stays above this share of that level: towards
    /// the turn's true start and end (0-1; the smoothed a_y, noisy, is carried to zero).
    pub turn_floor_share: f64,
    /// Runs shorter than this take the label of the run before them (a condition must
    /// last to count), s.
    pub flicker_s: f64,
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds {
            smoothing_s: 0.25,
            cornering_g: 0.3,
            corner_quiet_g: 0.1,
            steering_quiet_deg: 0.5,
            yaw_quiet_deg_s: 1.0,
            apex_g: 0.5,
            apex_share: 0.97,
            apex_top_quantile: 0.9,
            apex_top_share: 0.8,
            lobe_bridge_s: 0.2,
            braking_g: 0.15,
            braking_smoothing_s: 0.5,
            brake_pressure_bar: 5.0,
            standstill_kmh: 5.0,
            standing_damper_mm_s: 5.0,
            standing_accel_g: 0.1,
            standing_accel_window_s: 1.0,
            standing_window_s: 0.5,
            standing_min_s: 2.0,
            imu_zero_window_s: None,
            slalom_min_peaks: 3,
            slalom_peak_g: 0.5,
            slalom_max_half_period_s: 1.8,
            slalom_period_tolerance: 0.3,
            slalom_max_gap_share: 0.5,
            flicker_s: 0.15,
            turn_floor_share: 0.1,
        }
    }
}

/// Which way a corner turns: left is positive a_y (ISO 8855).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// A left-hand corner (a_y positive): the right wheels are outside.
    Left,
    /// A right-hand corner (a_y negative): the left wheels are outside.
    Right,
}

impl Side {
    /// The side of a lateral acceleration's sign (positive: left).
    pub fn of_lateral(a_y: f64) -> Side {
        if a_y >= 0.0 {
            Side::Left
        } else {
            Side::Right
        }
    }
}

/// A condition of the session: standing, or a driving condition. Corner phases carry the
/// turn's side, so each damper's histograms of a left and a right corner stay apart
/// (the outside wheel's damper compresses, the inside one extends).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Condition {
    /// The car stands (pots and IMU quiet, or speed below `standstill_kmh` where
    /// logged): no driving condition.
    Standing,
    /// Straight-line driving, constant speed or accelerating.
    Straight,
    /// Straight-line braking before turn-in.
    Braking,
    /// Turn-in of a left-hand corner: lateral acceleration rising.
    CornerEntryLeft,
    /// Turn-in of a right-hand corner.
    CornerEntryRight,
    /// Steady cornering, left-hand.
    ApexLeft,
    /// Steady cornering, right-hand.
    ApexRight,
    /// Lateral acceleration falling out of a left-hand corner.
    CornerExitLeft,
    /// Lateral acceleration falling out of a right-hand corner.
    CornerExitRight,
    /// A rhythmic run of alternating-sign corners (a pylon slalom).
    Slalom,
}

impl Condition {
    /// Every condition, in the order the summary lists them (the declaration order).
    pub const ALL: [Condition; 10] = [
        Condition::Standing,
        Condition::Straight,
        Condition::Braking,
        Condition::CornerEntryLeft,
        Condition::CornerEntryRight,
        Condition::ApexLeft,
        Condition::ApexRight,
        Condition::CornerExitLeft,
        Condition::CornerExitRight,
        Condition::Slalom,
    ];

    /// The condition's name as summary.json writes it (`corner_entry_left`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            Condition::Standing => "standing",
            Condition::Straight => "straight",
            Condition::Braking => "braking",
            Condition::CornerEntryLeft => "corner_entry_left",
            Condition::CornerEntryRight => "corner_entry_right",
            Condition::ApexLeft => "apex_left",
            Condition::ApexRight => "apex_right",
            Condition::CornerExitLeft => "corner_exit_left",
            Condition::CornerExitRight => "corner_exit_right",
            Condition::Slalom => "slalom",
        }
    }

    /// Corner entry on a side.
    pub fn entry(side: Side) -> Condition {
        match side {
            Side::Left => Condition::CornerEntryLeft,
            Side::Right => Condition::CornerEntryRight,
        }
    }

    /// Apex on a side.
    pub fn apex(side: Side) -> Condition {
        match side {
            Side::Left => Condition::ApexLeft,
            Side::Right => Condition::ApexRight,
        }
    }

    /// Corner exit on a side.
    pub fn exit(side: Side) -> Condition {
        match side {
            Side::Left => Condition::CornerExitLeft,
            Side::Right => Condition::CornerExitRight,
        }
    }

    /// The turn's side of a corner phase; `None` for the others (slalom included).
    pub fn side(self) -> Option<Side> {
        match self {
            Condition::CornerEntryLeft | Condition::ApexLeft | Condition::CornerExitLeft => {
                Some(Side::Left)
            }
            Condition::CornerEntryRight | Condition::ApexRight | Condition::CornerExitRight => {
                Some(Side::Right)
            }
            _ => None,
        }
    }

    /// Steady cornering, either side.
    pub fn is_apex(self) -> bool {
        matches!(self, Condition::ApexLeft | Condition::ApexRight)
    }

    /// Corner entry, apex, exit (either side) or slalom: the car is turning.
    pub fn is_cornering(self) -> bool {
        self.side().is_some() || self == Condition::Slalom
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
    /// One per slow-clock sample (`None` where a_y is invalid); empty without lateral
    /// acceleration.
    pub slow: Vec<Option<Condition>>,
    /// The channels the conditions were found from, e.g. `lateral acceleration, speed`,
    /// and how the IMU was zeroed.
    pub source: String,
    /// The IMU's static reading taken off (a_x, a_y), m/s^2; `None` when not zeroed.
    pub imu_zero_m_s2: Option<(f64, f64)>,
}

impl Labels {
    /// The labels of slow-clock ranges `[start, end)` joined end to end, as
    /// [`Channels::select`] joins the channels.
    pub fn select(&self, slow_ranges: &[(usize, usize)]) -> Labels {
        let mut slow =
            Vec::with_capacity(slow_ranges.iter().map(|(a, b)| b.saturating_sub(*a)).sum());
        for &(a, b) in slow_ranges {
            let (a, b) = (a.min(self.slow.len()), b.min(self.slow.len()));
            if a < b {
                slow.extend_from_slice(&self.slow[a..b]);
            }
        }
        Labels {
            slow,
            source: self.source.clone(),
            imu_zero_m_s2: self.imu_zero_m_s2,
        }
    }
}

/// Labels the session's conditions on the slow clock from a_y, the pots and the driver
/// channels. `log_start_ns` is the log's first timestamp (`SignalTable::span_ns`), which
/// `imu_zero_window_s` counts from as a pot's `zero_window_s` does; `None`: the
/// channels' start.
pub fn label(
    channels: &Channels,
    driver: &DriverChannels,
    thresholds: &Thresholds,
    log_start_ns: Option<i64>,
) -> Labels {
    let Some(lateral) = channels.slow.lateral_m_s2.as_deref() else {
        return Labels::default();
    };
    let pots = pot_rms_mm_s(channels, thresholds.standing_window_s);
    let zero_window = thresholds.imu_zero_window_s.map(|[from, to]| {
        zero_window_samples(
            channels,
            log_start_ns.unwrap_or(channels.start_ns),
            [from, to],
        )
    });
    let classified = classify(
        lateral,
        Driver {
            longitudinal_m_s2: driver.longitudinal_m_s2.as_deref(),
            brake_bar: driver.brake_bar.as_deref(),
            speed_kmh: driver.speed_kmh.as_deref(),
            steering_deg: driver.steering_deg.as_deref(),
            yaw_rate_deg_s: driver.yaw_rate_deg_s.as_deref(),
            pot_rms_mm_s: Some(&pots),
            zero_window,
        },
        channels.slow.rate_hz,
        thresholds,
    );
    let mut used = vec!["lateral acceleration", "pots"];
    for (present, name) in [
        (
            driver.longitudinal_m_s2.is_some(),
            "longitudinal acceleration",
        ),
        (driver.brake_bar.is_some(), "brake pressure"),
        (driver.speed_kmh.is_some(), "speed"),
        (driver.steering_deg.is_some(), "steering"),
        (driver.yaw_rate_deg_s.is_some(), "yaw rate"),
    ] {
        if present {
            used.push(name);
        }
    }
    let mut source = used.join(", ");
    match classified.zero_m_s2 {
        Some((ax, ay)) => {
            source += &format!(
                "; IMU zeroed over {} (a_x {:.3} g, a_y {:.3} g taken off)",
                if zero_window.is_some() {
                    "imu_zero_window_s"
                } else {
                    "the standstill"
                },
                ax / G,
                ay / G
            )
        }
        None => source += "; IMU not zeroed (no standstill)",
    }
    Labels {
        slow: classified.labels,
        source,
        imu_zero_m_s2: classified.zero_m_s2,
    }
}

/// The slow-clock samples `[from, to)` whose blocks start in `[from_s, to_s)` s from the
/// log's start: the channels start where every mapped signal has begun, later than the
/// log when a signal starts late, so the window is offset by the difference.
fn zero_window_samples(
    ch: &Channels,
    log_start_ns: i64,
    [from_s, to_s]: [f64; 2],
) -> (usize, usize) {
    let offset_s = (ch.start_ns as f64 - log_start_ns as f64) * 1e-9;
    let rate = ch.slow.rate_hz;
    let index = |t: f64| (((t - offset_s) * rate).ceil().max(0.0) as usize).min(ch.slow.len);
    (index(from_s), index(to_s))
}

/// RMS damper velocity of the corner pots on the slow clock (block means of travel,
/// differenced), over a centred window of `window_s`; NaN where a pot is invalid.
fn pot_rms_mm_s(ch: &Channels, window_s: f64) -> Vec<f64> {
    let n = ch.slow.len;
    let mut squares = vec![0.0; n];
    let rate = ch.slow.rate_hz;
    for corner in ch.corners.values() {
        let travel: Vec<f64> = (0..n)
            .map(|j| {
                let (a, b) = ch.slow_block(j);
                let block = corner.damper_mm.get(a..b).unwrap_or(&[]);
                if block.is_empty() {
                    f64::NAN
                } else {
                    block.iter().sum::<f64>() / block.len() as f64
                }
            })
            .collect();
        // The mean square over the four corners of a central difference.
        for (j, square) in squares.iter_mut().enumerate() {
            let (a, b) = (j.saturating_sub(1), (j + 1).min(n.saturating_sub(1)));
            let v = if b > a {
                (travel[b] - travel[a]) * rate / (b - a) as f64
            } else {
                0.0
            };
            *square += v * v / 4.0;
        }
    }
    let window = ((window_s * rate).round() as usize).max(1) | 1;
    smooth(&squares, window)
        .into_iter()
        .map(|s| if s.is_finite() { s.sqrt() } else { f64::NAN })
        .collect()
}

/// A run of samples `[start, end)` in one condition.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub(crate) struct Segment {
    pub(crate) start: usize,
    pub(crate) end: usize,
    pub(crate) condition: Condition,
}

/// The optional channels, on the same clock as a_y.
#[derive(Clone, Copy, Default)]
pub(crate) struct Driver<'a> {
    pub(crate) longitudinal_m_s2: Option<&'a [f64]>,
    pub(crate) brake_bar: Option<&'a [f64]>,
    pub(crate) speed_kmh: Option<&'a [f64]>,
    pub(crate) steering_deg: Option<&'a [f64]>,
    pub(crate) yaw_rate_deg_s: Option<&'a [f64]>,
    /// RMS damper velocity of the pots ([`pot_rms_mm_s`]).
    pub(crate) pot_rms_mm_s: Option<&'a [f64]>,
    /// Samples `[from, to)` where the IMU reads zero acceleration.
    pub(crate) zero_window: Option<(usize, usize)>,
}

/// The labels and the IMU zero taken off.
pub(crate) struct Classified {
    pub(crate) labels: Vec<Option<Condition>>,
    pub(crate) zero_m_s2: Option<(f64, f64)>,
}

/// A lobe of the turn signal: samples `[start, end)` of one sign.
#[derive(Clone, Copy, Debug)]
struct Lobe {
    start: usize,
    end: usize,
    /// `[start, end)` before the ends were carried outward: where the signal crosses
    /// its quiet level. The slalom's rhythm is judged on these: carried to its true
    /// start, a slalom's first lobe (a turn-in from straight, about 1.3 half periods
    /// from zero to the next zero crossing) would stand out of the run's rhythm.
    core: (usize, usize),
    side: Side,
    /// Peak smoothed |a_y| in the lobe, g.
    peak_g: f64,
}

/// Labels every sample; `None` where a_y is invalid. `rate_hz` is the clock of the
/// inputs (a_y required, the others optional).
pub(crate) fn classify(
    lateral_m_s2: &[f64],
    driver: Driver<'_>,
    rate_hz: f64,
    t: &Thresholds,
) -> Classified {
    let n = lateral_m_s2.len();
    let window = ((t.smoothing_s * rate_hz).round() as usize).max(1) | 1;
    let ay_raw = filled(lateral_m_s2);
    let ax_raw = driver.longitudinal_m_s2.map(filled);
    let quiet = quiet_mask(&ay_raw, ax_raw.as_deref(), driver, rate_hz, t);
    let standing = standing_mask(&quiet, driver, t);
    // The IMU's reading at rest: the zero window, else the standstill where the pots and
    // the IMU are quiet too (below `standstill_kmh` the car may be driving off).
    let zero_samples: Vec<usize> = match driver.zero_window {
        Some((from, to)) => (from.min(n)..to.min(n)).collect(),
        None => {
            let still: Vec<usize> = (0..n).filter(|&i| standing[i] && quiet[i]).collect();
            if still.is_empty() {
                (0..n).filter(|&i| standing[i]).collect()
            } else {
                still
            }
        }
    };
    let zero_m_s2 = (!zero_samples.is_empty()).then(|| {
        let mean =
            |v: &[f64]| zero_samples.iter().map(|&i| v[i]).sum::<f64>() / zero_samples.len() as f64;
        (ax_raw.as_deref().map_or(0.0, mean), mean(&ay_raw))
    });
    let (ax_zero, ay_zero) = zero_m_s2.unwrap_or((0.0, 0.0));
    // Twice: a triangular window, whose sidelobes pass far less vibration.
    let ay: Vec<f64> = smooth(
        &smooth(
            &ay_raw.iter().map(|v| (v - ay_zero) / G).collect::<Vec<_>>(),
            window,
        ),
        window,
    );
    // a_x is the noisier clue (braking lasts longer than a turn-in): its own, longer
    // window, twice.
    let long_window = ((t.braking_smoothing_s * rate_hz).round() as usize).max(1) | 1;
    let ax = ax_raw.map(|a| {
        let g: Vec<f64> = a.iter().map(|v| (v - ax_zero) / G).collect();
        smooth(&smooth(&g, long_window), long_window)
    });
    // The turn signal and its quiet level: steering, else the yaw rate (less its
    // reading at rest: a gyro's bias), else a_y.
    let (turn, quiet) = match (driver.steering_deg, driver.yaw_rate_deg_s) {
        (Some(steering), _) => (
            smooth(&filled(steering), window),
            (
                t.steering_quiet_deg,
                t.turn_floor_share * t.steering_quiet_deg,
            ),
        ),
        (None, Some(yaw)) => {
            let yaw = filled(yaw);
            let zero = if zero_samples.is_empty() {
                0.0
            } else {
                zero_samples.iter().map(|&i| yaw[i]).sum::<f64>() / zero_samples.len() as f64
            };
            let yaw: Vec<f64> = yaw.iter().map(|v| v - zero).collect();
            (
                smooth(&yaw, window),
                (t.yaw_quiet_deg_s, t.turn_floor_share * t.yaw_quiet_deg_s),
            )
        }
        (None, None) => (ay.clone(), (t.corner_quiet_g, 0.0)),
    };
    let lobes = lobes(
        &turn,
        &ay,
        &standing,
        quiet,
        ((t.lobe_bridge_s * rate_hz) as usize).max(1),
    );
    let corners: Vec<Lobe> = lobes
        .into_iter()
        .filter(|l| l.peak_g >= t.cornering_g)
        .collect();
    let slalom = slalom_runs(&corners, rate_hz, t);

    let mut labels: Vec<Option<Condition>> = (0..n)
        .map(|i| {
            if standing[i] {
                return Some(Condition::Standing);
            }
            // The brake pressure where logged (a direct reading), else a_x.
            let braking = match driver.brake_bar {
                Some(b) => b[i].is_finite() && b[i] > t.brake_pressure_bar,
                None => ax.as_ref().is_some_and(|ax| ax[i] < -t.braking_g),
            };
            Some(if braking {
                Condition::Braking
            } else {
                Condition::Straight
            })
        })
        .collect();
    let mut in_slalom = vec![false; corners.len()];
    for &(first, last) in &slalom {
        in_slalom[first..=last].iter_mut().for_each(|s| *s = true);
        let (from, to) = (corners[first].start, corners[last].end);
        labels[from..to]
            .iter_mut()
            .for_each(|l| *l = Some(Condition::Slalom));
    }
    for (lobe, _) in corners.iter().zip(&in_slalom).filter(|(_, s)| !**s) {
        label_corner(&mut labels, lobe, &turn, &ay, t);
    }
    for (i, l) in labels.iter_mut().enumerate() {
        if !lateral_m_s2[i].is_finite() {
            *l = None;
        }
    }
    Classified {
        labels: merge_flicker(labels, ((t.flicker_s * rate_hz).round() as usize).max(1)),
        zero_m_s2,
    }
}

/// Entry, apex and exit of one corner lobe.
fn label_corner(
    labels: &mut [Option<Condition>],
    lobe: &Lobe,
    turn: &[f64],
    ay: &[f64],
    t: &Thresholds,
) {
    let span = lobe.start..lobe.end;
    let magnitude: Vec<f64> = turn[span.clone()].iter().map(|v| v.abs()).collect();
    let (apex_from, apex_to) = if lobe.peak_g >= t.apex_g {
        // The plateau: the median of the lobe's top (within `apex_top_share`, 80 %, of
        // its `apex_top_quantile`, 90th percentile), which noise does not bias as it
        // does a high percentile.
        let high = quantile(&magnitude, t.apex_top_quantile);
        let top: Vec<f64> = magnitude
            .iter()
            .copied()
            .filter(|&m| m >= t.apex_top_share * high)
            .collect();
        let plateau = quantile(&top, 0.5);
        let level = t.apex_share * plateau;
        let first = magnitude.iter().position(|&m| m >= level).unwrap_or(0);
        let last = magnitude.iter().rposition(|&m| m >= level).unwrap_or(0);
        (first, last + 1)
    } else {
        let peak = (0..magnitude.len())
            .max_by(|&a, &b| {
                ay[lobe.start + a]
                    .abs()
                    .total_cmp(&ay[lobe.start + b].abs())
            })
            .unwrap_or(0);
        (peak, peak)
    };
    for (k, l) in labels[span].iter_mut().enumerate() {
        *l = Some(if k < apex_from {
            Condition::entry(lobe.side)
        } else if k < apex_to {
            Condition::apex(lobe.side)
        } else {
            Condition::exit(lobe.side)
        });
    }
}

/// The `q` quantile (0-1) of `values` by sorting a copy; 0 when empty.
fn quantile(values: &[f64], q: f64) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let k = (sorted.len().saturating_sub(1) as f64 * q).round() as usize;
    sorted.get(k).copied().unwrap_or(0.0)
}

/// Lobes of `turn`: runs of one sign above `quiet` (outside standstills), runs of the
/// same sign less than `bridge` samples apart joined; each end is then carried on
/// outward while the signal keeps its sign and falls and stays above `carry_to`
/// (towards the turn's true start and end: the quiet level is crossed after a turn-in
/// has begun), by at most `bridge`; each with its a_y peak.
fn lobes(
    turn: &[f64],
    ay_g: &[f64],
    standing: &[bool],
    (quiet, carry_to): (f64, f64),
    bridge: usize,
) -> Vec<Lobe> {
    let mut out: Vec<Lobe> = Vec::new();
    let mut i = 0;
    let n = turn.len();
    while i < n {
        if standing[i] || turn[i].abs() < quiet {
            i += 1;
            continue;
        }
        let positive = turn[i] > 0.0;
        let start = i;
        while i < n && !standing[i] && turn[i].abs() >= quiet && (turn[i] > 0.0) == positive {
            i += 1;
        }
        let side = if positive { Side::Left } else { Side::Right };
        let peak = ay_g[start..i].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        match out.last_mut() {
            Some(last) if last.side == side && start - last.end < bridge => {
                last.end = i;
                last.core.1 = i;
                last.peak_g = last.peak_g.max(peak);
            }
            _ => out.push(Lobe {
                start,
                end: i,
                core: (start, i),
                side,
                peak_g: peak,
            }),
        }
    }
    let sign = |l: &Lobe| if l.side == Side::Left { 1.0 } else { -1.0 };
    for k in 0..out.len() {
        let s = sign(&out[k]);
        let floor = if k == 0 { 0 } else { out[k - 1].end };
        let mut j = out[k].start;
        while j > floor
            && out[k].start - j < bridge
            && !standing[j - 1]
            && s * turn[j - 1] > carry_to
            && s * turn[j - 1] < s * turn[j]
        {
            j -= 1;
        }
        out[k].start = j;
        let ceiling = out.get(k + 1).map_or(n, |next| next.start);
        let mut j = out[k].end;
        while j < ceiling
            && j - out[k].end < bridge
            && !standing[j]
            && s * turn[j] > carry_to
            && s * turn[j] < s * turn[j - 1]
        {
            j += 1;
        }
        out[k].end = j;
    }
    out
}

/// Runs of slalom lobes `(first, last)` (indices into `corners`, inclusive): alternating
/// sign, adjacent (at most `slalom_max_gap_share`, half, of a lobe apart), each above
/// `slalom_peak_g`, at most `slalom_max_half_period_s` long and within
/// `slalom_period_tolerance` of the run's median length; lengths and gaps of the lobes'
/// cores (their quiet-level crossings).
fn slalom_runs(corners: &[Lobe], rate_hz: f64, t: &Thresholds) -> Vec<(usize, usize)> {
    let max_len = t.slalom_max_half_period_s * rate_hz;
    let length = |l: &Lobe| (l.core.1 - l.core.0) as f64;
    let fits = |l: &Lobe| l.peak_g >= t.slalom_peak_g && length(l) <= max_len;
    let mut out = Vec::new();
    let mut k = 0;
    while k < corners.len() {
        if !fits(&corners[k]) {
            k += 1;
            continue;
        }
        // The longest alternating, adjacent run from k.
        let mut last = k;
        while last + 1 < corners.len() {
            let (a, b) = (&corners[last], &corners[last + 1]);
            let gap = b.core.0 - a.core.1;
            let apart = gap as f64 > t.slalom_max_gap_share * length(a);
            if !fits(b) || a.side == b.side || apart {
                break;
            }
            last += 1;
        }
        // A rhythm: trim the run until every lobe is near the median.
        let (mut first, mut end) = (k, last);
        while end + 1 - first >= t.slalom_min_peaks {
            let mut lengths: Vec<f64> = (first..=end).map(|j| length(&corners[j])).collect();
            let median = quantile(&lengths, 0.5);
            lengths.clear();
            let off = |j: usize| {
                let len = length(&corners[j]);
                (len / median - 1.0).abs() > t.slalom_period_tolerance
            };
            if off(first) {
                first += 1;
            } else if off(end) {
                end -= 1;
            } else if let Some(j) = (first..=end).find(|&j| off(j)) {
                // An irregular lobe inside: keep the longer regular side.
                if j - first >= end - j {
                    end = j - 1;
                } else {
                    first = j + 1;
                }
            } else {
                break;
            }
        }
        if end + 1 >= first + t.slalom_min_peaks {
            out.push((first, end));
        }
        k = last + 1;
    }
    out
}

/// Standing samples: pots and IMU quiet for at least `standing_min_s`, or where speed is
/// logged, below `standstill_kmh`.
fn standing_mask(quiet: &[bool], driver: Driver<'_>, t: &Thresholds) -> Vec<bool> {
    match driver.speed_kmh {
        Some(speed) => (0..quiet.len())
            .map(|i| {
                speed
                    .get(i)
                    .is_some_and(|v| v.is_finite() && *v < t.standstill_kmh)
            })
            .collect(),
        None => quiet.to_vec(),
    }
}

/// Pots and IMU quiet for at least `standing_min_s` (the standstill without a speed
/// channel, and with one the part of it where the IMU reads its tilt: not the drive-off).
fn quiet_mask(
    ay: &[f64],
    ax: Option<&[f64]>,
    driver: Driver<'_>,
    rate_hz: f64,
    t: &Thresholds,
) -> Vec<bool> {
    let n = ay.len();
    let Some(pots) = driver.pot_rms_mm_s else {
        return vec![false; n];
    };
    let pots_quiet: Vec<bool> = (0..n)
        .map(|i| {
            pots.get(i)
                .is_some_and(|v| v.is_finite() && *v < t.standing_damper_mm_s)
        })
        .collect();
    // The IMU quiet too: means over `standing_accel_window_s` (1 s) near their value
    // over the quiet samples.
    let second = ((t.standing_accel_window_s * rate_hz).round() as usize).max(1) | 1;
    let quiet_means = |v: &[f64]| -> Vec<bool> {
        let mean = smooth(v, second);
        let rest: Vec<f64> = (0..n).filter(|&i| pots_quiet[i]).map(|i| mean[i]).collect();
        if rest.is_empty() {
            return vec![false; n];
        }
        let at_rest = quantile(&rest, 0.5);
        mean.iter()
            .map(|m| (m - at_rest).abs() < t.standing_accel_g * G)
            .collect()
    };
    let ay_quiet = quiet_means(ay);
    let ax_quiet = ax.map(quiet_means);
    let mut mask: Vec<bool> = (0..n)
        .map(|i| pots_quiet[i] && ay_quiet[i] && ax_quiet.as_ref().is_none_or(|q| q[i]))
        .collect();
    // Only runs long enough.
    let min_len = ((t.standing_min_s * rate_hz).round() as usize).max(1);
    let mut i = 0;
    while i < n {
        if !mask[i] {
            i += 1;
            continue;
        }
        let start = i;
        while i < n && mask[i] {
            i += 1;
        }
        if i - start < min_len {
            mask[start..i].iter_mut().for_each(|m| *m = false);
        }
    }
    mask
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
mod tests_driving;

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

    fn labels(ay: &[f64], driver: Driver<'_>) -> Vec<Option<Condition>> {
        classify(ay, driver, RATE, &Thresholds::default()).labels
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
        let labels = labels(
            &ay,
            Driver {
                longitudinal_m_s2: Some(&ax),
                ..Driver::default()
            },
        );
        let at = |t: f64| labels[(t * RATE) as usize].unwrap();
        assert_eq!(at(1.0), Condition::Straight);
        assert_eq!(at(2.5), Condition::Braking);
        assert_eq!(at(3.5), Condition::CornerEntryLeft);
        assert_eq!(at(5.5), Condition::ApexLeft);
        assert_eq!(at(7.5), Condition::CornerExitLeft);
        assert_eq!(at(9.0), Condition::Straight);
        let segs = segments(&labels);
        assert_eq!(
            segs.iter().map(|s| s.condition).collect::<Vec<_>>()[..3],
            [
                Condition::Straight,
                Condition::Braking,
                Condition::CornerEntryLeft
            ]
        );
        // The mirror image is a right-hand corner.
        let mirrored: Vec<f64> = ay.iter().map(|v| -v).collect();
        let right = self::labels(&mirrored, Driver::default());
        assert_eq!(right[550], Some(Condition::ApexRight));
        assert_eq!(right[350], Some(Condition::CornerEntryRight));
        assert_eq!(right[750], Some(Condition::CornerExitRight));
    }

    #[test]
    fn regular_alternating_lobes_are_a_slalom_but_one_corner_is_not() {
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
        let labels = labels(&ay, Driver::default());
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
        let labels = self::labels(&one, Driver::default());
        assert!(!labels.contains(&Some(Condition::Slalom)));
    }

    #[test]
    fn invalid_lateral_samples_have_no_label() {
        let mut ay = vec![0.0; 100];
        ay[50] = f64::NAN;
        let labels = labels(&ay, Driver::default());
        assert_eq!(labels[50], None);
        assert_eq!(segments(&labels).len(), 2);
    }

    #[test]
    fn below_the_standstill_speed_the_car_is_standing() {
        let ay = vec![0.0; 300];
        let speed = series(|t| if t < 1.0 { 0.0 } else { 60.0 }, 3.0);
        let driver = Driver {
            speed_kmh: Some(&speed),
            ..Driver::default()
        };
        let labels = labels(&ay, driver);
        assert_eq!(labels[50], Some(Condition::Standing));
        assert_eq!(labels[150], Some(Condition::Straight));
    }

    #[test]
    fn brake_pressure_marks_braking_without_an_accelerometer_reading() {
        let ay = vec![0.0; 100];
        let brake = series(|t| if t > 0.5 { 30.0 } else { 0.0 }, 1.0);
        let labels = labels(
            &ay,
            Driver {
                brake_bar: Some(&brake),
                ..Driver::default()
            },
        );
        assert_eq!(labels[80], Some(Condition::Braking));
        assert_eq!(labels[20], Some(Condition::Straight));
    }
}
