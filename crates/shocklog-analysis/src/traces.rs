//! What the report needs from the analysis channels and the car, taken once and small:
//! min/max envelopes per pixel column of the traces (a 30-minute session draws as fast
//! as a minute), a decimated roll against a_y scatter, the roll fit's measured and
//! modelled roll, and the dyno curves at the session's clicks. `from_channels` is the
//! one place the report's data is taken from `Channels`.

use crate::conditions::ConditionKey;
use crate::effective::damper_force;
use crate::identify::{self, FitSettings, RollIdentification};
use crate::signals::Channels;
use crate::summary::{DamperHistogram, Summary};
use rayon::prelude::*;
use shocklog_vehicle::damper::{Clicks, DamperModel};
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

/// A damper's force against velocity at the session's clicks: `(mm/s, N)`, signed
/// (compression positive), over the histograms' range and past the dyno table.
#[derive(Clone, Debug, Default)]
pub struct DynoCurve {
    /// The setpoint the curve is drawn at.
    pub clicks: Clicks,
    /// `(damper velocity mm/s, damper force N)`.
    pub points: Vec<(f64, f64)>,
}

/// An axle's dyno curves at the session's clicks.
#[derive(Clone, Debug, Default)]
pub struct AxleDyno {
    /// The corner damper's highest tabulated velocity, mm/s (beyond it the force is
    /// extrapolated).
    pub table_max_mm_s: f64,
    /// The corner damper.
    pub corner: DynoCurve,
    /// The heave damper, where the axle has one.
    pub heave: Option<DynoCurve>,
    /// The measured velocity distribution of the axle's two corner dampers (condition
    /// `all`): `(bin centre mm/s, % of time)`, the mean of the two corners' shares.
    pub velocity_distribution: Vec<(f64, f64)>,
}

/// Everything the plots draw beyond the summary.
#[derive(Clone, Debug, Default)]
pub struct Traces {
    /// Log time of the analysis clock's first sample, s.
    pub start_s: f64,
    /// Log time one sample past its last, s.
    pub end_s: f64,
    /// Damper velocity envelopes, mm/s (compression positive): corners, then heave
    /// dampers.
    pub damper_velocity_mm_s: Vec<Envelope>,
    /// Damper travel envelopes, mm, in the same order.
    pub damper_mm: Vec<Envelope>,
    /// Roll against a_y per axle (front, rear); empty without lateral acceleration.
    pub roll: Vec<RollScatter>,
    /// The roll fit per axle that has a fitted model.
    pub fits: Vec<FitTrace>,
    /// Per axle, the dyno curves at the session's clicks.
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

/// Signed damper force over `-range_mm_s..range_mm_s` at `clicks`.
fn dyno_curve(model: &DamperModel, clicks: Clicks, range_mm_s: f64) -> DynoCurve {
    let steps = 400;
    let points = (0..=steps)
        .map(|k| {
            let v = -range_mm_s + 2.0 * range_mm_s * k as f64 / steps as f64;
            (v, damper_force(model, clicks, v * 1e-3).0)
        })
        .filter(|(_, f)| f.is_finite())
        .collect();
    DynoCurve { clicks, points }
}

/// An axle's dyno curves over the wider of the histograms' range and 1.2 times the
/// corner damper's table.
fn axle_dyno(
    vehicle: &Vehicle,
    id: AxleId,
    range_mm_s: f64,
    histograms: &[DamperHistogram],
) -> AxleDyno {
    let axle = vehicle.axle(id);
    let table_max_mm_s = axle
        .corner
        .damper
        .velocities_m_s()
        .last()
        .copied()
        .unwrap_or(0.1)
        * 1000.0;
    let range = range_mm_s.max(table_max_mm_s * 1.2);
    AxleDyno {
        table_max_mm_s,
        corner: dyno_curve(&axle.corner.damper, axle.corner.clicks, range),
        heave: axle
            .heave_damper
            .as_ref()
            .map(|hd| dyno_curve(&hd.damper, hd.clicks, range)),
        velocity_distribution: velocity_distribution(id, histograms),
    }
}

/// The mean of the axle's two corner histograms (condition `all`), per bin: what the
/// corner damper's curve is used at.
fn velocity_distribution(id: AxleId, histograms: &[DamperHistogram]) -> Vec<(f64, f64)> {
    let corners = CornerId::of_axle(id).map(CornerId::as_str);
    let hs: Vec<_> = histograms
        .iter()
        .filter(|h| h.condition == ConditionKey::All && corners.contains(&h.damper.as_str()))
        .collect();
    match hs.first() {
        Some(first) => first
            .histogram
            .centres()
            .enumerate()
            .map(|(k, c)| {
                let mean = hs
                    .iter()
                    .map(|h| h.histogram.percent.get(k).copied().unwrap_or(0.0))
                    .sum::<f64>()
                    / hs.len() as f64;
                (c, mean)
            })
            .collect(),
        None => Vec::new(),
    }
}

/// Takes what the plots need from the analysis channels, the car as fitted and the
/// summary (the roll fits, the histograms).
pub(crate) fn from_channels(
    ch: &Channels,
    vehicle: &Vehicle,
    range_mm_s: f64,
    summary: &Summary,
) -> Traces {
    let identification = &summary.identification;
    let time = |i: usize| ch.time_s(i);
    let mut series = Traces {
        start_s: ch.time_s(0),
        end_s: ch.time_s(ch.len),
        dyno: PerAxle::from_fn(|id| axle_dyno(vehicle, id, range_mm_s, &summary.histograms)),
        ..Traces::default()
    };
    // Every pot's travel and velocity, each an envelope of its own (on every core).
    let traces: Vec<(String, &[f64], &[f64])> = ch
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
    let envelopes: Vec<(Envelope, Envelope)> = traces
        .par_iter()
        .map(|(name, travel, velocity)| {
            (
                envelope(name, velocity, time, TRACE_COLUMNS),
                envelope(name, travel, time, TRACE_COLUMNS),
            )
        })
        .collect();
    for (velocity, travel) in envelopes {
        series.damper_velocity_mm_s.push(velocity);
        series.damper_mm.push(travel);
    }
    if let Some(lateral) = ch.slow.lateral_m_s2.as_deref() {
        for id in [AxleId::Front, AxleId::Rear] {
            let roll_deg = ch.slow.roll_deg(id);
            series.roll.push(scatter(id, roll_deg, lateral));
            if let Some(trace) = fit_trace(id, ch, roll_deg, lateral, &identification[id]) {
                series.fits.push(trace);
            }
        }
    }
    series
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
}
