//! How well the analysis finds the simulator's true conditions: a session decoded in
//! memory through its own DBC, analysed, and its condition segments compared with the
//! truth's on a 10 ms grid (`examples/accuracy_conditions.rs`, the conditions tests).

use crate::can;
use crate::car::Car;
use crate::scenario::Script;
use crate::session::Session;
use shocklog_analysis::conditions::Condition;
use shocklog_analysis::{self as analysis, Summary};
use shocklog_ingest::dbc::Dbc;
use shocklog_ingest::frame::Frame;
use shocklog_ingest::{FrameSink, Ingest};
use shocklog_vehicle::units::G;
use std::collections::BTreeMap;

/// The channels the analysis is given besides the pots and the accelerometer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DriverChannels {
    /// Everything the simulator logs: speed, steering, brake pressure too.
    All,
    /// The IMU (accelerometer and yaw-rate gyro) and the pots only (no speed, steering
    /// or brake pressure), as on a car that logs no vehicle bus.
    ImuOnly,
    /// The accelerometer and the pots only (no gyro either): the worst case.
    AccelerometerOnly,
}

/// Time agreement of the found conditions with the truth's.
#[derive(Clone, Debug, Default)]
pub struct Agreement {
    /// Per true condition: its time and the time of each found label (`None`:
    /// unlabelled) over it, s.
    pub by_truth: BTreeMap<Condition, (f64, BTreeMap<Option<Condition>, f64>)>,
}

impl Agreement {
    /// Share of the whole time labelled as the truth (0-1).
    pub fn overall(&self) -> f64 {
        let (total, same) =
            self.by_truth
                .iter()
                .fold((0.0, 0.0), |(total, same), (truth, (t, found))| {
                    (
                        total + t,
                        same + found.get(&Some(*truth)).copied().unwrap_or(0.0),
                    )
                });
        if total > 0.0 {
            same / total
        } else {
            0.0
        }
    }

    /// Share of a true condition's time labelled as it; `None` when absent.
    pub fn of(&self, condition: Condition) -> Option<f64> {
        let (total, found) = self.by_truth.get(&condition)?;
        Some(found.get(&Some(condition)).copied().unwrap_or(0.0) / total)
    }

    /// Adds another session's times.
    pub fn add(&mut self, other: &Agreement) {
        for (truth, (t, found)) in &other.by_truth {
            let entry = self.by_truth.entry(*truth).or_default();
            entry.0 += t;
            for (label, s) in found {
                *entry.1.entry(*label).or_default() += s;
            }
        }
    }
}

/// The session's frames decoded in memory through its own DBC, as `analyse` would read
/// its candump log.
pub fn decode(session: &Session) -> Result<Ingest, String> {
    let dbc = Dbc::from_bytes(session.dbc.as_bytes(), "sim.dbc").map_err(|e| e.to_string())?;
    let mut sink = FrameSink::new(Some(&dbc));
    for f in &session.frames {
        let mut frame = Frame::new(f.timestamp_ns as i64, u32::from(f.id), false);
        frame.len = f.len;
        frame.data[..8].copy_from_slice(&f.data);
        sink.frame(&frame);
    }
    Ok(sink.finish())
}

/// Analyses `session` with the default settings and the given driver channels.
pub fn analyse(session: &Session, driver: DriverChannels) -> Result<Summary, String> {
    let mut car = session.vehicle.clone();
    if let Some(map) = car.channels.as_mut() {
        if driver != DriverChannels::All {
            map.speed = None;
            map.steering_angle = None;
            map.brake_pressure = None;
        }
        if driver == DriverChannels::AccelerometerOnly {
            map.yaw_rate = None;
        }
    }
    let ingest = decode(session)?;
    let info = analysis::SessionInfo {
        name: "sim",
        ingest: &ingest.stats,
        log_info: &ingest.info,
        clicks_source: "the vehicle file",
    };
    let settings = analysis::Settings::for_vehicle(&car);
    analysis::analyse_table(ingest.table, &car, &settings, &info)
        .map(|a| a.summary)
        .map_err(|e| e.to_string())
}

/// Compares the summary's conditions with the session's truth on a 10 ms grid over the
/// truth's segments.
pub fn agreement(session: &Session, summary: &Summary) -> Agreement {
    const STEP_S: f64 = 0.01;
    let found = &summary.conditions.segments;
    let mut out = Agreement::default();
    let mut cursor = 0;
    for truth in &session.truth.segments {
        let mut t = truth.start_s + 0.5 * STEP_S;
        while t < truth.end_s {
            while cursor < found.len() && found[cursor].end_s <= t {
                cursor += 1;
            }
            let label = found
                .get(cursor)
                .filter(|s| s.start_s <= t)
                .map(|s| s.condition);
            let entry = out.by_truth.entry(truth.condition).or_default();
            entry.0 += STEP_S;
            *entry.1.entry(label).or_default() += STEP_S;
            t += STEP_S;
        }
        // Segments are in time order; the next truth segment starts where this ends.
        cursor = cursor.saturating_sub(1);
    }
    out
}

/// The rms of the rate of a 0.1 s-smoothed a_y's noise over the moving part of the
/// session, g/s: what a threshold on the rate of |a_y| is up against. a_y decoded from
/// the IMU frames less the script's true a_y, a 0.1 s moving average, then the slope of
/// a 0.2 s least-squares line (the old rule's Savitzky-Golay derivative).
pub fn lateral_rate_noise_g_per_s(session: &Session) -> f64 {
    let truth = &session.truth;
    let car = Car::new(&session.vehicle);
    let script = Script::new(
        truth.scenario,
        truth.duration_s,
        truth.seed,
        car.wheelbase_m,
    );
    let noise: Vec<(f64, f64)> = session
        .frames
        .iter()
        .filter(|f| f.id == can::IMU_ACCEL_ID)
        .map(|f| {
            let t = f.timestamp_ns as f64 * 1e-9 - truth.start_time_s;
            let raw = i16::from_le_bytes([f.data[2], f.data[3]]);
            let drive = script.drive(t);
            (
                drive.speed_m_s,
                (f64::from(raw) * can::ACCEL_FACTOR - drive.a_y_m_s2) / G,
            )
        })
        .collect();
    let rate = truth.imu_rate_hz;
    let smooth_n = ((0.1 * rate).round() as usize) | 1;
    let slope_n = ((0.2 * rate).round() as usize) | 1;
    let values: Vec<f64> = noise.iter().map(|n| n.1).collect();
    let smoothed: Vec<f64> = values
        .windows(smooth_n)
        .map(|w| w.iter().sum::<f64>() / smooth_n as f64)
        .collect();
    // Least-squares slope over a centred window: sum(k x_k) / sum(k^2) / dt.
    let h = (slope_n / 2) as f64;
    let denominator: f64 = (0..slope_n).map(|k| (k as f64 - h).powi(2)).sum::<f64>() / rate;
    let (mut sum, mut count) = (0.0, 0usize);
    for (j, w) in smoothed.windows(slope_n).enumerate() {
        // Moving: the sample at the window's centre is driven.
        if noise[j + slope_n / 2 + smooth_n / 2].0 < 1.0 {
            continue;
        }
        let slope: f64 = w
            .iter()
            .enumerate()
            .map(|(k, x)| (k as f64 - h) * x)
            .sum::<f64>()
            / denominator;
        sum += slope * slope;
        count += 1;
    }
    if count == 0 {
        0.0
    } else {
        (sum / count as f64).sqrt()
    }
}

/// One figure of the closed loop: its value in the session simulated at the clicks
/// fitted, its prediction there for the recommended clicks, and its value re-measured
/// on the session simulated at the recommended clicks (same seed: same road, driver
/// and noise).
#[derive(Clone, Debug, PartialEq)]
pub struct LoopFigure {
    /// `front` or `rear`.
    pub axle: &'static str,
    /// `ride compression`, `roll`, ...
    pub figure: String,
    /// Whether the figure had the evidence for a verdict (it was aimed at).
    pub evidenced: bool,
    /// Measured at the clicks fitted.
    pub before: f64,
    /// Predicted for the recommended clicks.
    pub predicted: f64,
    /// Re-measured at the recommended clicks.
    pub remeasured: f64,
}

/// A closed-loop check of the setup recommendation.
#[derive(Clone, Debug)]
pub struct ClosedLoop {
    /// Per step, the recommendation as `--clicks` takes it, the setup lines of the
    /// session it came from, and every figure present in both that session and the one
    /// simulated at the recommendation.
    pub steps: Vec<LoopStep>,
}

/// One step of the closed loop.
#[derive(Clone, Debug)]
pub struct LoopStep {
    /// The recommendation as `--clicks` takes it.
    pub clicks: String,
    /// The setup lines of the session it came from.
    pub text: Vec<String>,
    /// Every figure present in both sessions.
    pub figures: Vec<LoopFigure>,
}

/// Pairs the setup figures of `before` with the re-measured ones of `after`.
fn loop_figures(before: &Summary, after: &Summary) -> Vec<LoopFigure> {
    let mut figures = Vec::new();
    for (id, a) in before.setup.axles() {
        let Some((_, b)) = after.setup.axles().find(|(other, _)| *other == id) else {
            continue;
        };
        for fa in &a.figures {
            let Some(fb) = b.figures.iter().find(|f| f.id() == fa.id()) else {
                continue;
            };
            let figure = fa.id().name();
            figures.push(LoopFigure {
                axle: id.as_str(),
                figure,
                evidenced: fa.evidenced,
                before: fa.current,
                predicted: fa.predicted,
                remeasured: fb.current,
            });
        }
    }
    figures
}

/// Simulates `settings` on `vehicle` with the clicks `base` (a `--clicks` spec, may be
/// empty), analyses it, simulates again at its recommended clicks (`base` first, so a
/// removed heave damper stays removed, then the recommendation) with the same seed, and
/// analyses that; repeated on the re-simulated session up to `steps` times while the
/// recommendation changes the clicks.
pub fn closed_loop(
    vehicle: &shocklog_vehicle::Vehicle,
    settings: &crate::SimSettings,
    base: &str,
    steps: usize,
) -> Result<ClosedLoop, String> {
    let parse =
        |spec: &str| shocklog_vehicle::ClicksOverride::parse(spec).map_err(|e| e.to_string());
    let mut settings = settings.clone();
    if !base.is_empty() {
        settings.clicks = parse(base)?;
    }
    let session = crate::simulate(vehicle, &settings).map_err(|e| e.to_string())?;
    let mut before = analyse(&session, DriverChannels::All)?;
    let mut out = Vec::new();
    for _ in 0..steps {
        let unchanged = before
            .setup
            .axles()
            .all(|(_, a)| a.recommended == a.current);
        if unchanged && !out.is_empty() {
            break;
        }
        let spec = if base.is_empty() {
            before.setup.clicks.clone()
        } else {
            format!("{base},{}", before.setup.clicks)
        };
        settings.clicks = parse(&spec)?;
        let session = crate::simulate(vehicle, &settings).map_err(|e| e.to_string())?;
        let after = analyse(&session, DriverChannels::All)?;
        out.push(LoopStep {
            clicks: before.setup.clicks.clone(),
            text: before.setup.axles().map(|(_, a)| a.text.clone()).collect(),
            figures: loop_figures(&before, &after),
        });
        before = after;
    }
    Ok(ClosedLoop { steps: out })
}
