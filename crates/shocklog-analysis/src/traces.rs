//! What the report needs from the analysis channels and the car, taken once and small:
//! min/max envelopes per pixel column of the traces (a 30-minute session draws as fast
//! as a minute) for the whole session, the `--window` and each lap, a decimated roll
//! against a_y scatter, the roll fit's measured and modelled roll, and every click of
//! every damper's dyno table with the session's velocity range. `from_channels` is the
//! one place the report's data is taken from `Channels` and the driver channels.

use crate::histogram::select_quantile;
use crate::identify::{self, FitSettings, RollIdentification};
use crate::signals::{Channels, DriverChannels};
use crate::summary::Summary;
use rayon::prelude::*;
use shocklog_vehicle::damper::{Clicks, DamperModel, Direction};
use shocklog_vehicle::units::G;
use shocklog_vehicle::{AxleId, CornerId};
use shocklog_vehicle::{PerAxle, Vehicle};

/// Columns of the trace envelopes: about one per pixel of the trace plots.
pub(crate) const TRACE_COLUMNS: usize = 1200;
/// Points of the roll scatter per axle, at most.
pub(crate) const SCATTER_POINTS: usize = 4000;
/// Longest stretch of the roll fit shown, s.
pub(crate) const FIT_WINDOW_S: f64 = 20.0;

/// One signal as min/max per column: `(time_s, min, max)`, NaN-free columns only.
#[derive(Clone, Debug, Default)]
pub struct Envelope {
    /// The damper: `FL`, `FR`, `RL`, `RR`, `heave front`, `heave rear`.
    pub name: String,
    /// Per column: log time of its centre sample s, minimum, maximum (the signal's
    /// units: mm or mm/s).
    pub columns: Vec<(f64, f64, f64)>,
}

/// An axle's suspension roll against lateral acceleration, decimated.
#[derive(Clone, Debug)]
pub struct RollScatter {
    /// The axle (displays as `front` or `rear`).
    pub axle: AxleId,
    /// `(a_y g, roll deg)`.
    pub points: Vec<(f64, f64)>,
    /// Sign of the roll-against-a_y slope (+1 or -1): the summary gives magnitudes.
    pub slope_sign: f64,
    /// Mean roll and a_y of the points, where a fitted line is drawn through.
    pub centre: (f64, f64),
}

/// An axle's roll fit over its longest fitted run (at most 20 s): the
/// measured roll and the fitted model's response to the measured a_y.
#[derive(Clone, Debug)]
pub struct FitTrace {
    /// The axle (displays as `front` or `rear`).
    pub axle: AxleId,
    /// Log time of each point, s (slow clock, decimated to about 2000 points).
    pub time_s: Vec<f64>,
    /// Measured suspension roll after the fit's low-pass, deg.
    pub measured_deg: Vec<f64>,
    /// The fitted second-order model's roll, driven by a_y from the measured state at
    /// the run's start, deg.
    pub model_deg: Vec<f64>,
}

/// One clicker setpoint's dyno curve: `(damper velocity mm/s, damper force N)`, signed
/// (compression positive), from the origin through every tabulated velocity (the knots
/// of the piecewise-linear model, so the polyline is the model exactly) and on to the
/// family's range, beyond the table along the extended last segment.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClickCurve {
    /// The clicker setpoint.
    pub setpoint: u32,
    /// `(mm/s, N)`: compression curves at velocities >= 0, rebound curves at <= 0.
    pub points: Vec<(f64, f64)>,
}

/// Every click of one damper's dyno table, with the session's and the recommended clicks
/// and the velocities the damper saw.
#[derive(Clone, Debug, Default)]
pub struct DynoFamily {
    /// What the damper is: `front corner`, `rear heave`.
    pub damper: String,
    /// The highest tabulated velocity, mm/s (beyond it the last segment is extended).
    pub table_max_mm_s: f64,
    /// The curves reach `-range_mm_s..range_mm_s`.
    pub range_mm_s: f64,
    /// One curve per compression setpoint, in increasing order.
    pub compression: Vec<ClickCurve>,
    /// One curve per rebound setpoint, in increasing order.
    pub rebound: Vec<ClickCurve>,
    /// The session's clicks.
    pub current: Clicks,
    /// The setup's recommended clicks (summary `setup`), where the axle has a setup.
    pub recommended: Option<Clicks>,
    /// The measured damper velocity range, mm/s: the 1st and 99th percentile of the
    /// session (for a corner damper the wider of the axle's two corners); `None` without
    /// a valid sample.
    pub measured_mm_s: Option<(f64, f64)>,
}

/// An axle's dyno families.
#[derive(Clone, Debug, Default)]
pub struct AxleDyno {
    /// The corner damper (both corners share the model).
    pub corner: DynoFamily,
    /// The heave damper, where the axle has one.
    pub heave: Option<DynoFamily>,
}

/// A driver channel the trace figure draws under the dampers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DriverSignal {
    /// Lateral acceleration, g (left positive).
    LateralAcceleration,
    /// Longitudinal acceleration, g (forward positive).
    LongitudinalAcceleration,
    /// Vehicle speed, km/h.
    Speed,
    /// Brake pressure, bar.
    BrakePressure,
    /// Steering-wheel angle, deg.
    SteeringAngle,
}

impl DriverSignal {
    /// Every driver channel, in the figure's order.
    pub const ALL: [DriverSignal; 5] = [
        DriverSignal::LateralAcceleration,
        DriverSignal::LongitudinalAcceleration,
        DriverSignal::Speed,
        DriverSignal::BrakePressure,
        DriverSignal::SteeringAngle,
    ];

    /// The vehicle file's `[channels]` key that maps it.
    pub fn role(self) -> &'static str {
        match self {
            DriverSignal::LateralAcceleration => "lateral_acceleration",
            DriverSignal::LongitudinalAcceleration => "longitudinal_acceleration",
            DriverSignal::Speed => "speed",
            DriverSignal::BrakePressure => "brake_pressure",
            DriverSignal::SteeringAngle => "steering_angle",
        }
    }

    /// What its panel shows, with the unit.
    pub fn label(self) -> &'static str {
        match self {
            DriverSignal::LateralAcceleration => "a_y, g",
            DriverSignal::LongitudinalAcceleration => "a_x, g",
            DriverSignal::Speed => "speed, km/h",
            DriverSignal::BrakePressure => "brake, bar",
            DriverSignal::SteeringAngle => "steering, deg",
        }
    }

    /// Its samples on the slow clock in the panel's unit, with the factor to that unit;
    /// `None` where the vehicle maps none or the log lacks it.
    fn samples<'a>(self, ch: &'a Channels, driver: &'a DriverChannels) -> Option<(&'a [f64], f64)> {
        let (values, to_unit) = match self {
            DriverSignal::LateralAcceleration => (&ch.slow.lateral_m_s2, 1.0 / G),
            DriverSignal::LongitudinalAcceleration => (&driver.longitudinal_m_s2, 1.0 / G),
            DriverSignal::Speed => (&driver.speed_kmh, 1.0),
            DriverSignal::BrakePressure => (&driver.brake_bar, 1.0),
            DriverSignal::SteeringAngle => (&driver.steering_deg, 1.0),
        };
        values.as_deref().map(|v| (v, to_unit))
    }
}

/// A driver channel's trace: its envelope, `None` where it is not mapped (the panel says
/// so).
#[derive(Clone, Debug)]
pub struct DriverTrace {
    /// The channel.
    pub signal: DriverSignal,
    /// Min/max per column in the panel's unit ([`DriverSignal::label`]).
    pub envelope: Option<Envelope>,
}

/// The stacked trace panels over one stretch of the session: every damper's travel and
/// velocity, then the driver channels, on one time axis.
#[derive(Clone, Debug, Default)]
pub struct TracePanels {
    /// Log time the stretch starts, s.
    pub start_s: f64,
    /// Log time it ends, s.
    pub end_s: f64,
    /// Damper velocity envelopes, mm/s (compression positive): corners, then heave
    /// dampers.
    pub damper_velocity_mm_s: Vec<Envelope>,
    /// Damper travel envelopes, mm, in the same order.
    pub damper_mm: Vec<Envelope>,
    /// The driver channels, every one of [`DriverSignal::ALL`] in its order.
    pub driver: Vec<DriverTrace>,
}

/// A stretch of the session to draw at full detail (`analyse --window START:END`),
/// seconds from the session's start (the analysed span's first sample).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeWindow {
    /// Seconds from the session start, >= 0.
    pub start_s: f64,
    /// Seconds from the session start, above `start_s`.
    pub end_s: f64,
}

impl TimeWindow {
    /// Parses `START:END` (seconds, finite, 0 <= START < END); the message says what was
    /// expected.
    pub fn parse(text: &str) -> Result<TimeWindow, String> {
        const EXPECTED: &str =
            "expected START:END, seconds from the session start (e.g. `12.5:30`)";
        let Some((start, end)) = text.split_once(':') else {
            return Err(EXPECTED.to_owned());
        };
        let seconds = |part: &str| -> Result<f64, String> {
            match part.trim().parse::<f64>() {
                Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
                _ => Err(format!(
                    "`{part}` is not a number of seconds, 0 or above: {EXPECTED}"
                )),
            }
        };
        let (start_s, end_s) = (seconds(start)?, seconds(end)?);
        if start_s >= end_s {
            return Err(format!(
                "START ({start_s} s) must be before END ({end_s} s): {EXPECTED}"
            ));
        }
        Ok(TimeWindow { start_s, end_s })
    }

    /// The window if it lies inside a session of `duration_s`.
    pub fn within(self, duration_s: f64) -> Result<TimeWindow, WindowError> {
        // Half a microsecond of slack: `0:60` is the whole of a 60 s session however its
        // duration rounds.
        if self.end_s <= duration_s + 5e-7 {
            Ok(self)
        } else {
            Err(WindowError {
                window: self,
                duration_s,
            })
        }
    }
}

impl std::fmt::Display for TimeWindow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.start_s, self.end_s)
    }
}

/// A `--window` past the session's end: a usage error.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("`--window {window}` is not inside the session: it is {duration_s:.3} s long, so START:END must lie within 0:{duration_s:.3} (seconds from its start)")]
pub struct WindowError {
    /// The window asked for.
    pub window: TimeWindow,
    /// The session's analysed span, s.
    pub duration_s: f64,
}

/// What to draw beyond the whole session: the analysis part of the trace figures'
/// settings, resolved once (the CLI's `--window`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TraceOptions {
    /// A stretch to draw at full detail as well.
    pub window: Option<TimeWindow>,
}

/// Everything the plots draw beyond the summary.
#[derive(Clone, Debug, Default)]
pub struct Traces {
    /// Log time of the analysis clock's first sample, s.
    pub start_s: f64,
    /// Log time one sample past its last, s.
    pub end_s: f64,
    /// The whole session's trace panels.
    pub session: TracePanels,
    /// The `--window`'s panels, at full detail.
    pub window: Option<TracePanels>,
    /// Lap boundaries, log time s, increasing: the start of every lap and the end of the
    /// last (the summary's `laps[]`); empty without laps.
    pub laps_s: Vec<f64>,
    /// One set of panels per lap, between consecutive `laps_s`.
    pub laps: Vec<TracePanels>,
    /// Roll against a_y per axle (front, rear); empty without lateral acceleration.
    pub roll: Vec<RollScatter>,
    /// The roll fit per axle that has a fitted model.
    pub fits: Vec<FitTrace>,
    /// Per axle, every click of its dampers' dyno tables.
    pub dyno: PerAxle<AxleDyno>,
    /// Power spectral densities of the body and wheel motion, and the frequencies marked.
    pub spectra: crate::spectra::Spectra,
}

/// Min and max of `values` per column of about `len / columns` samples.
pub(crate) fn envelope(
    name: &str,
    values: &[f64],
    time_s: impl Fn(usize) -> f64,
    columns: usize,
) -> Envelope {
    let per_column = values.len().div_ceil(columns.max(1)).max(1);
    let columns = values
        .chunks(per_column)
        .enumerate()
        .filter_map(|(k, chunk)| {
            // Finite samples only (NaN is an invalid sample).
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for &v in chunk {
                if v.is_finite() {
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
            (lo <= hi).then(|| (time_s(k * per_column + chunk.len() / 2), lo, hi))
        })
        .collect();
    Envelope {
        name: name.to_owned(),
        columns,
    }
}

fn scatter(axle: AxleId, roll_deg: &[f64], lateral_m_s2: &[f64]) -> RollScatter {
    let step = roll_deg.len().div_ceil(SCATTER_POINTS).max(1);
    let points: Vec<(f64, f64)> = roll_deg
        .iter()
        .zip(lateral_m_s2)
        .step_by(step)
        .filter(|(r, a)| r.is_finite() && a.is_finite())
        .map(|(r, a)| (a / G, *r))
        .collect();
    let n = points.len().max(1) as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p.0 / n, y + p.1 / n));
    let covariance: f64 = points.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    RollScatter {
        axle,
        points,
        slope_sign: if covariance < 0.0 { -1.0 } else { 1.0 },
        centre: (mx, my),
    }
}

/// The fit's measured and modelled roll over its longest run (slow clock, as fitted).
fn fit_trace(
    axle: AxleId,
    ch: &Channels,
    roll_deg: &[f64],
    lateral_m_s2: &[f64],
    fit: &RollIdentification,
) -> Option<FitTrace> {
    let model = fit.model.as_ref()?;
    let rate = ch.slow.rate_hz;
    let &(a, e) = model.runs.iter().max_by_key(|(a, e)| e - a)?;
    let e = e.min(a + (FIT_WINDOW_S * rate) as usize);
    let settings = FitSettings::new(rate);
    let (phi, ay) = identify::prefiltered(roll_deg, lateral_m_s2, &settings);
    let response = identify::model_response(&phi, &ay, (a, e), model, rate);
    let step = (e - a).div_ceil(2000).max(1);
    let mut trace = FitTrace {
        axle,
        time_s: Vec::new(),
        measured_deg: Vec::new(),
        model_deg: Vec::new(),
    };
    for (k, i) in (a..e).enumerate().step_by(step) {
        trace.time_s.push(ch.slow_time_s(i));
        trace.measured_deg.push(phi[i]);
        trace.model_deg.push(*response.get(k)?);
    }
    Some(trace)
}

/// One setpoint's curve in `direction`: the origin, every tabulated velocity within
/// `range_mm_s`, and `range_mm_s` itself, each through [`DamperModel::force`] (the
/// interpolation the analysis uses), signed by the direction.
fn click_curve(
    model: &DamperModel,
    direction: Direction,
    setpoint: u32,
    range_mm_s: f64,
) -> ClickCurve {
    let sign = match direction {
        Direction::Compression => 1.0,
        Direction::Rebound => -1.0,
    };
    let knots = model
        .velocities_m_s()
        .iter()
        .map(|v| v * 1000.0)
        .filter(|v| *v < range_mm_s);
    let points = std::iter::once(0.0)
        .chain(knots)
        .chain(std::iter::once(range_mm_s))
        .filter_map(|v| {
            let f = model.force(direction, setpoint, v * 1e-3)?.force_n;
            f.is_finite().then_some((sign * v, sign * f))
        })
        .collect();
    ClickCurve { setpoint, points }
}

/// The 1st and 99th percentile of the valid samples, widened over each series: the
/// velocities a damper (or either of an axle's corners) spent 98 % of its time in.
fn measured_range(series: &[&[f64]]) -> Option<(f64, f64)> {
    series
        .iter()
        .filter_map(|values| {
            let mut finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
            (!finite.is_empty()).then(|| {
                (
                    select_quantile(&mut finite, 0.01),
                    select_quantile(&mut finite, 0.99),
                )
            })
        })
        .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)))
}

/// Every click of `model` in both directions, out to 1.1 times the wider of the table
/// and the measured range.
fn dyno_family(
    damper: String,
    model: &DamperModel,
    current: Clicks,
    recommended: Option<Clicks>,
    measured_mm_s: Option<(f64, f64)>,
) -> DynoFamily {
    let table_max_mm_s = model.velocities_m_s().last().copied().unwrap_or(0.1) * 1000.0;
    let reach = measured_mm_s.map_or(0.0, |(lo, hi)| lo.abs().max(hi.abs()));
    let range_mm_s = table_max_mm_s.max(reach) * 1.1;
    let curves = |direction| {
        model
            .setpoints(direction)
            .map(|setpoint| click_curve(model, direction, setpoint, range_mm_s))
            .collect()
    };
    DynoFamily {
        damper,
        table_max_mm_s,
        range_mm_s,
        compression: curves(Direction::Compression),
        rebound: curves(Direction::Rebound),
        current,
        recommended,
        measured_mm_s,
    }
}

/// An axle's dyno families: the session's clicks, the setup's recommendation, the
/// measured velocity range of its dampers.
fn axle_dyno(ch: &Channels, vehicle: &Vehicle, id: AxleId, summary: &Summary) -> AxleDyno {
    let axle = vehicle.axle(id);
    let recommended = summary
        .setup
        .axles()
        .find(|(a, _)| *a == id)
        .map(|(_, setup)| setup.recommended);
    let corners = CornerId::of_axle(id).map(|c| ch.corners[c].damper_velocity_mm_s.as_slice());
    let heave_velocity = ch
        .heave
        .iter()
        .find(|h| h.axle == id)
        .map(|h| h.damper_velocity_mm_s.as_slice());
    AxleDyno {
        corner: dyno_family(
            format!("{} corner", id.as_str()),
            &axle.corner.damper,
            axle.corner.clicks,
            recommended.as_ref().map(|r| r.corner),
            measured_range(&corners),
        ),
        heave: axle.heave_damper.as_ref().map(|hd| {
            dyno_family(
                format!("{} heave", id.as_str()),
                &hd.damper,
                hd.clicks,
                recommended.as_ref().and_then(|r| r.heave),
                heave_velocity.and_then(|v| measured_range(&[v])),
            )
        }),
    }
}

/// The trace panels from `from_s` to `to_s` (seconds from the session start): every
/// damper's travel and velocity on the analysis clock and the driver channels on the
/// slow clock, each as about [`TRACE_COLUMNS`] min/max columns (every sample where the
/// stretch holds fewer), on every core.
fn panels(ch: &Channels, driver: &DriverChannels, from_s: f64, to_s: f64) -> TracePanels {
    let a = ((from_s * ch.rate_hz).floor().max(0.0) as usize).min(ch.len);
    let b = ((to_s * ch.rate_hz).ceil().max(0.0) as usize).clamp(a, ch.len);
    let time = |i: usize| ch.time_s(a + i);
    let dampers: Vec<(String, &[f64], &[f64])> = ch
        .corners
        .values()
        .map(|c| {
            (
                c.name.to_owned(),
                c.damper_mm.as_slice(),
                c.damper_velocity_mm_s.as_slice(),
            )
        })
        .chain(ch.heave.iter().map(|h| {
            (
                format!("heave {}", h.axle.as_str()),
                h.damper_mm.as_slice(),
                h.damper_velocity_mm_s.as_slice(),
            )
        }))
        .collect();
    let envelopes: Vec<(Envelope, Envelope)> = dampers
        .par_iter()
        .map(|(name, travel, velocity)| {
            (
                envelope(name, &velocity[a..b], time, TRACE_COLUMNS),
                envelope(name, &travel[a..b], time, TRACE_COLUMNS),
            )
        })
        .collect();
    let (damper_velocity_mm_s, damper_mm) = envelopes.into_iter().unzip();
    let factor = ch.slow.factor.max(1);
    let (ja, jb) = (a / factor, b.div_ceil(factor));
    let slow_time = |j: usize| ch.slow_time_s(ja + j);
    let driver = DriverSignal::ALL
        .iter()
        .map(|&signal| DriverTrace {
            signal,
            envelope: signal.samples(ch, driver).map(|(values, to_unit)| {
                let values = &values[ja.min(values.len())..jb.min(values.len())];
                let mut e = envelope(signal.role(), values, slow_time, TRACE_COLUMNS);
                for c in &mut e.columns {
                    (c.1, c.2) = (c.1 * to_unit, c.2 * to_unit);
                }
                e
            }),
        })
        .collect();
    TracePanels {
        start_s: ch.time_s(0) + from_s,
        end_s: ch.time_s(0) + to_s,
        damper_velocity_mm_s,
        damper_mm,
        driver,
    }
}

/// Takes what the plots need from the analysis channels, the driver channels, the car
/// as fitted and the summary (the roll fits, the setup); the window of `options` must
/// lie inside the session.
pub(crate) fn from_channels(
    ch: &Channels,
    driver: &DriverChannels,
    vehicle: &Vehicle,
    summary: &Summary,
    options: &TraceOptions,
) -> Result<Traces, WindowError> {
    let identification = &summary.identification;
    let duration_s = ch.len as f64 / ch.rate_hz;
    let window = options.window.map(|w| w.within(duration_s)).transpose()?;
    let t0 = ch.time_s(0);
    // The laps' boundaries (the summary's, seconds from the clock's start) in log time;
    // the per-lap panels follow.
    let laps_s: Vec<f64> = match (summary.laps.first(), summary.laps.last()) {
        (Some(_), Some(last)) => summary
            .laps
            .iter()
            .map(|l| t0 + l.lap.start_s)
            .chain(std::iter::once(t0 + last.lap.end_s))
            .collect(),
        _ => Vec::new(),
    };
    let laps = laps_s
        .windows(2)
        .map(|lap| panels(ch, driver, lap[0] - t0, lap[1] - t0))
        .collect();
    let mut series = Traces {
        start_s: t0,
        end_s: ch.time_s(ch.len),
        session: panels(ch, driver, 0.0, duration_s),
        window: window.map(|w| panels(ch, driver, w.start_s, w.end_s)),
        laps_s,
        laps,
        dyno: PerAxle::from_fn(|id| axle_dyno(ch, vehicle, id, summary)),
        ..Traces::default()
    };
    if let Some(lateral) = ch.slow.lateral_m_s2.as_deref() {
        for id in [AxleId::Front, AxleId::Rear] {
            let roll_deg = ch.slow.roll_deg(id);
            series.roll.push(scatter(id, roll_deg, lateral));
            if let Some(trace) = fit_trace(id, ch, roll_deg, lateral, &identification[id]) {
                series.fits.push(trace);
            }
        }
    }
    Ok(series)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelopes_keep_the_extremes_of_each_column() {
        let values: Vec<f64> = (0..1000)
            .map(|i| if i == 517 { 90.0 } else { (i % 10) as f64 })
            .collect();
        let e = envelope("x", &values, |i| i as f64 * 0.01, 10);
        assert_eq!(e.columns.len(), 10);
        assert_eq!(
            e.columns[5],
            (5.5, 0.0, 90.0),
            "the spike survives decimation"
        );
        assert_eq!(e.columns[0], (0.5, 0.0, 9.0));
        let gappy = [f64::NAN, f64::NAN, 1.0, 2.0];
        let e = envelope("x", &gappy, |i| i as f64, 2);
        assert_eq!(
            e.columns,
            vec![(3.0, 1.0, 2.0)],
            "an all-NaN column is left out"
        );
    }

    /// Linear interpolation along a polyline sorted by x.
    fn along(points: &[(f64, f64)], x: f64) -> f64 {
        let k = points
            .partition_point(|p| p.0 < x)
            .clamp(1, points.len() - 1);
        let ((x0, y0), (x1, y1)) = (points[k - 1], points[k]);
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    }

    #[test]
    fn every_click_curve_passes_through_every_table_point_and_is_the_model_between() {
        let car = shocklog_vehicle::default_vehicle().unwrap();
        for id in [AxleId::Front, AxleId::Rear] {
            let axle = car.axle(id);
            let heave = axle.heave_damper.as_ref().map(|h| &h.damper);
            for model in std::iter::once(&axle.corner.damper).chain(heave) {
                let family = dyno_family(
                    "x".into(),
                    model,
                    Clicks::default(),
                    None,
                    Some((-400.0, 300.0)),
                );
                let table_max = model.velocities_m_s().last().unwrap() * 1000.0;
                // 1.1 x the wider of the table and the measured 400 mm/s.
                assert!((family.range_mm_s - 1.1 * table_max.max(400.0)).abs() < 1e-9);
                for (direction, curves, sign) in [
                    (Direction::Compression, &family.compression, 1.0),
                    (Direction::Rebound, &family.rebound, -1.0),
                ] {
                    let setpoints: Vec<u32> = model.setpoints(direction).collect();
                    assert_eq!(
                        curves.iter().map(|c| c.setpoint).collect::<Vec<_>>(),
                        setpoints
                    );
                    for curve in curves {
                        let forces = model.forces(direction, curve.setpoint).unwrap();
                        assert_eq!(curve.points[0], (0.0, 0.0), "from the origin");
                        for (v, f) in model.velocities_m_s().iter().zip(forces) {
                            let knot = (sign * v * 1000.0, sign * f);
                            assert!(
                                curve
                                    .points
                                    .iter()
                                    .any(|p| (p.0 - knot.0).abs() < 1e-9
                                        && (p.1 - knot.1).abs() < 1e-9),
                                "{direction} {}: {knot:?} not on {:?}",
                                curve.setpoint,
                                curve.points
                            );
                        }
                        // Between the points the polyline is the model: no stair steps.
                        let mut sorted = curve.points.clone();
                        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
                        for k in 1..200 {
                            let v = family.range_mm_s * k as f64 / 200.0;
                            let model_n = model
                                .force(direction, curve.setpoint, v * 1e-3)
                                .unwrap()
                                .force_n;
                            let drawn = along(&sorted, sign * v);
                            assert!(
                                (drawn - sign * model_n).abs() < 1e-6 * model_n.max(1.0),
                                "{v}: {drawn} vs {model_n}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_measured_range_is_the_1st_to_99th_percentile_widened_over_the_corners() {
        // 0..=100 (101 values): the 1st percentile is 1, the 99th 99; NaN skipped.
        let left: Vec<f64> = (0..=100).map(f64::from).chain([f64::NAN]).collect();
        let right: Vec<f64> = (0..=100).map(|v| f64::from(v) * 2.0 - 150.0).collect();
        assert_eq!(measured_range(&[&left]), Some((1.0, 99.0)));
        assert_eq!(measured_range(&[&left, &right]), Some((-148.0, 99.0)));
        assert_eq!(measured_range(&[&[f64::NAN][..]]), None);
    }

    fn test_channels(seconds: f64, rate_hz: f64) -> Channels {
        use crate::signals::CornerSeries;
        use shocklog_vehicle::MotionRatio;
        let n = (seconds * rate_hz) as usize;
        let corner = |name, spike: Option<usize>| {
            let mut mm: Vec<f64> = (0..n).map(|i| (i % 7) as f64).collect();
            if let Some(i) = spike.filter(|i| *i < n) {
                mm[i] = 55.0;
            }
            CornerSeries::new(name, mm, vec![0.0; n], MotionRatio::constant(1.0))
        };
        Channels::for_tests(
            rate_hz,
            [
                corner("FL", Some(12_345)),
                corner("FR", None),
                corner("RL", None),
                corner("RR", None),
            ],
            [1200.0, 1200.0],
        )
    }

    #[test]
    fn the_panels_keep_a_one_sample_spike_and_say_which_driver_channels_are_missing() {
        // 60 s at 1 kHz into about 1200 columns (50 samples each): FL's single 55 mm sample
        // at 12.345 s survives in the session's panels and in a window around it.
        let mut ch = test_channels(60.0, 1000.0);
        ch.slow.lateral_m_s2 = Some(vec![G; ch.len]);
        let driver = DriverChannels {
            speed_kmh: Some(vec![80.0; ch.len]),
            ..DriverChannels::default()
        };
        let session = panels(&ch, &driver, 0.0, 60.0);
        let fl = &session.damper_mm[0];
        assert_eq!(fl.name, "FL");
        assert_eq!(fl.columns.len(), TRACE_COLUMNS);
        let peak = fl
            .columns
            .iter()
            .max_by(|a, b| a.2.total_cmp(&b.2))
            .unwrap();
        assert_eq!(peak.2, 55.0);
        assert!((peak.0 - 12.325).abs() < 0.03, "{peak:?}");
        assert_eq!(
            session.damper_mm[1]
                .columns
                .iter()
                .map(|c| c.2)
                .fold(0.0, f64::max),
            6.0
        );
        let window = panels(&ch, &driver, 12.0, 13.0);
        assert_eq!(
            window.damper_mm[0].columns.len(),
            1000,
            "every sample of 1 s at 1 kHz"
        );
        assert!(window.damper_mm[0]
            .columns
            .iter()
            .any(|c| c == &(12.345, 55.0, 55.0)));
        assert_eq!((window.start_s, window.end_s), (12.0, 13.0));
        let mapped: Vec<(DriverSignal, Option<(f64, f64)>)> = window
            .driver
            .iter()
            .map(|d| {
                (
                    d.signal,
                    d.envelope
                        .as_ref()
                        .map(|e| (e.columns[0].1, e.columns[0].2)),
                )
            })
            .collect();
        assert_eq!(
            mapped,
            vec![
                (DriverSignal::LateralAcceleration, Some((1.0, 1.0))),
                (DriverSignal::LongitudinalAcceleration, None),
                (DriverSignal::Speed, Some((80.0, 80.0))),
                (DriverSignal::BrakePressure, None),
                (DriverSignal::SteeringAngle, None),
            ],
            "a_y in g; the unmapped channels have no envelope"
        );
    }

    #[test]
    fn the_window_flag_is_checked() {
        assert_eq!(
            TimeWindow::parse("12.5:30"),
            Ok(TimeWindow {
                start_s: 12.5,
                end_s: 30.0
            })
        );
        assert_eq!(
            TimeWindow::parse("5:3").unwrap_err(),
            "START (5 s) must be before END (3 s): expected START:END, seconds from the session start (e.g. `12.5:30`)"
        );
        assert!(TimeWindow::parse("4:4")
            .unwrap_err()
            .starts_with("START (4 s) must be before END (4 s)"));
        assert_eq!(
            TimeWindow::parse("10").unwrap_err(),
            "expected START:END, seconds from the session start (e.g. `12.5:30`)"
        );
        for bad in ["-1:5", "a:5", "1:inf", "1:NaN", ":5"] {
            let e = TimeWindow::parse(bad).unwrap_err();
            assert!(
                e.contains("is not a number of seconds, 0 or above"),
                "{bad}: {e}"
            );
        }
        let w = TimeWindow::parse("50:70").unwrap();
        assert_eq!(
            w.within(60.0).unwrap_err().to_string(),
            "`--window 50:70` is not inside the session: it is 60.000 s long, so START:END must lie within 0:60.000 (seconds from its start)"
        );
        assert_eq!(
            TimeWindow::parse("0:60").unwrap().within(60.0),
            Ok(TimeWindow {
                start_s: 0.0,
                end_s: 60.0
            })
        );
    }
}
