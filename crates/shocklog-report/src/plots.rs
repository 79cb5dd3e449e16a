//! The report's PNG plots (plotters, bitmap backend, DejaVu Sans embedded in the binary:
//! no system font libraries). Each function draws one file; sizes are for a laptop
//! screen at full width, with fonts large enough to stay legible scaled to a phone.

use plotters::coord::Shift;
use plotters::prelude::*;
use shocklog_analysis::conditions::{Condition, ConditionKey};
use shocklog_analysis::identify::FitStatus;
use shocklog_analysis::summary::{DamperHistogram, ModeEffective};
use shocklog_analysis::traces::{DynoCurve, Envelope, Traces};
use shocklog_analysis::Summary;
use shocklog_vehicle::{AxleId, CornerId};
use std::error::Error;
use std::path::Path;

type PlotResult = Result<(), Box<dyn Error>>;

const FONT: &str = "sans-serif";
/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/LICENSE`).
static DEJAVU_SANS: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

const TITLE: u32 = 26;
const LABEL: u32 = 18;
const AXIS: u32 = 20;

/// Registers the embedded font once; plotters looks fonts up by family name.
pub fn register_font() -> Result<(), String> {
    static RESULT: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    RESULT
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU_SANS)
                .map_err(|_| "the embedded DejaVu Sans font could not be read".to_owned())
        })
        .clone()
}

/// Corner and heave damper colours, in the order FL, FR, RL, RR, heave front, heave rear.
pub const DAMPER_COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];
const SESSION_A: RGBColor = RGBColor(31, 119, 180);
const SESSION_B: RGBColor = RGBColor(214, 39, 40);
const BAND: RGBColor = RGBColor(60, 170, 90);

/// Background colour of a condition in the trace plots (and the page's legend).
pub fn condition_colour(condition: Condition) -> RGBColor {
    match condition {
        Condition::Straight => RGBColor(225, 225, 225),
        Condition::Braking => RGBColor(250, 200, 200),
        Condition::CornerEntry => RGBColor(253, 222, 170),
        Condition::Apex => RGBColor(190, 215, 245),
        Condition::CornerExit => RGBColor(200, 235, 200),
        Condition::Slalom => RGBColor(225, 205, 240),
    }
}

fn damper_colour(name: &str) -> RGBColor {
    let k = match name {
        "FL" => 0,
        "FR" => 1,
        "RL" => 2,
        "RR" => 3,
        n if n.ends_with("front") => 4,
        _ => 5,
    };
    DAMPER_COLOURS[k]
}

/// Axis tick text: at most two decimals, no trailing zeros, no `-0`.
fn tick(v: &f64) -> String {
    let text = format!("{v:.2}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".to_owned()
    } else {
        text.to_owned()
    }
}

/// The velocity range the histograms and dyno plots show: the widest measured bin with
/// any time in it over the sessions, rounded up to 50 mm/s, at least `at_least`.
pub fn velocity_range(summaries: &[&Summary], at_least: f64) -> f64 {
    let widest = summaries
        .iter()
        .flat_map(|s| &s.histograms)
        .flat_map(|h| {
            let half = h.histogram.bin_mm_s / 2.0;
            let full = h.histogram.first_centre_mm_s.abs() + half;
            let out_of_range =
                h.histogram.below_range_percent + h.histogram.above_range_percent > 0.0;
            let used = h
                .histogram
                .centres()
                .zip(&h.histogram.percent)
                .filter(|(_, p)| **p > 0.0)
                .map(move |(c, _)| c.abs() + half)
                .fold(0.0, f64::max);
            [if out_of_range { full } else { used }]
        })
        .fold(at_least, f64::max);
    (widest / 50.0).ceil() * 50.0
}

fn canvas(
    path: &Path,
    size: (u32, u32),
) -> Result<DrawingArea<BitMapBackend<'_>, Shift>, Box<dyn Error>> {
    register_font()?;
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE)?;
    Ok(root)
}

fn pct(share: &shocklog_analysis::histogram::Share) -> String {
    format!(
        "{:.0} % ({:.0}-{:.0})",
        share.percent, share.low, share.high
    )
}

/// The histograms to draw for one condition, in damper order.
fn of_condition(summary: &Summary, condition: ConditionKey) -> Vec<&DamperHistogram> {
    summary
        .histograms
        .iter()
        .filter(|h| h.condition == condition)
        .collect()
}

/// The highest bin over every damper and condition: one scale for all histogram plots.
pub fn histogram_scale(summaries: &[&Summary]) -> f64 {
    summaries
        .iter()
        .flat_map(|s| &s.histograms)
        .flat_map(|h| h.histogram.percent.iter().copied())
        .fold(1.0, f64::max)
        * 1.1
}

/// Damper velocity histograms of one condition, a panel per damper, on the shared
/// `y_max`; each panel with the compression and high-speed shares and their intervals.
/// With `other`, the second session's histograms are overlaid (compare).
pub fn histograms(
    path: &Path,
    summary: &Summary,
    other: Option<&Summary>,
    condition: ConditionKey,
    y_max: f64,
) -> PlotResult {
    let hists = of_condition(summary, condition);
    let range = match other {
        Some(o) => velocity_range(&[summary, o], 50.0),
        None => velocity_range(&[summary], 50.0),
    };
    let rows = hists.len().div_ceil(2).max(1);
    let root = canvas(path, (1200, 330 * rows as u32 + 10))?;
    let panels = root.margin(5, 5, 5, 5).split_evenly((rows, 2));
    for (panel, h) in panels.iter().zip(&hists) {
        let hist = &h.histogram;
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("{} ({condition})", h.damper), (FONT, TITLE))
            .margin(8)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(-range..range, 0.0..y_max)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE.mix(0.0))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .x_desc("damper velocity, mm/s (compression +)")
            .y_desc("% of time")
            .label_style((FONT, LABEL))
            .axis_desc_style((FONT, AXIS))
            .draw()?;
        let knee = hist.knee_mm_s;
        for x in [-knee, knee].into_iter().filter(|x| x.abs() < range) {
            chart.draw_series(LineSeries::new(
                [(x, 0.0), (x, y_max)],
                BLACK.mix(0.35).stroke_width(1),
            ))?;
        }
        let draw = |chart: &mut ChartContext<'_, _, _>,
                    hist: &shocklog_analysis::histogram::Histogram,
                    colour: RGBColor,
                    alpha: f64|
         -> PlotResult {
            let half = hist.bin_mm_s / 2.0;
            chart.draw_series(hist.centres().zip(&hist.percent).map(|(c, p)| {
                Rectangle::new(
                    [(c - half, 0.0), (c + half, *p)],
                    colour.mix(alpha).filled(),
                )
            }))?;
            Ok(())
        };
        draw(&mut chart, hist, damper_colour(&h.damper), 0.75)?;
        let s = &hist.shares;
        let mut lines = vec![format!("C {}  R {}", pct(&s.compression), pct(&s.rebound))];
        lines.push(format!("|v| > {knee:.0} mm/s: {}", pct(&s.high_speed)));
        if let Some(b) = other.and_then(|o| {
            o.histograms
                .iter()
                .find(|x| x.damper == h.damper && x.condition == condition)
        }) {
            // B drawn as an outline over A so both stay visible.
            let half = b.histogram.bin_mm_s / 2.0;
            let outline: Vec<(f64, f64)> = b
                .histogram
                .centres()
                .zip(&b.histogram.percent)
                .flat_map(|(c, p)| [(c - half, *p), (c + half, *p)])
                .collect();
            chart.draw_series(LineSeries::new(outline, SESSION_B.stroke_width(2)))?;
            let bs = &b.histogram.shares;
            lines = vec![
                format!("A: C {}  HS {}", pct(&s.compression), pct(&s.high_speed)),
                format!("B: C {}  HS {}", pct(&bs.compression), pct(&bs.high_speed)),
            ];
        }
        let (x0, y0) = chart.backend_coord(&(-range, y_max));
        let style = TextStyle::from((FONT, LABEL).into_font()).color(&BLACK);
        for (k, line) in lines.iter().enumerate() {
            root.draw_text(line, &style, (x0 + 8, y0 + 6 + 22 * k as i32))?;
        }
    }
    root.present()?;
    Ok(())
}

/// Per axle: the dyno curves at the session's clicks, with the measured velocity
/// distribution of the axle's corner dampers laid over them (right axis).
pub fn dyno(path: &Path, summary: &Summary, traces: &Traces) -> PlotResult {
    let root = canvas(path, (1200, 860))?;
    let panels = root.margin(5, 5, 5, 5).split_evenly((2, 1));
    for (panel, (id, dyno)) in panels.iter().zip(traces.dyno.iter()) {
        let name = id.as_str();
        let table_max = dyno.table_max_mm_s;
        let range = velocity_range(&[summary], table_max * 1.2);
        let within = |curve: &DynoCurve| -> Vec<(f64, f64)> {
            curve
                .points
                .iter()
                .copied()
                .filter(|(v, _)| v.abs() <= range + 1e-9)
                .collect()
        };
        let corner = within(&dyno.corner);
        let heave_damper = dyno.heave.as_ref().map(|c| (within(c), c.clicks));
        let force_max = corner
            .iter()
            .chain(heave_damper.iter().flat_map(|(c, _)| c))
            .map(|(_, f)| f.abs())
            .fold(100.0, f64::max)
            * 1.1;
        // The axle's two corners, averaged: what the curve is used at.
        let dist: Vec<(f64, f64)> = {
            let hs: Vec<_> = summary
                .histograms
                .iter()
                .filter(|h| h.condition == ConditionKey::All && corner_names(id).contains(&h.damper.as_str()))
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
        };
        let dist_max = dist.iter().map(|p| p.1).fold(1.0, f64::max) * 1.2;
        let mut chart = ChartBuilder::on(panel)
            .caption(
                format!("{name} dampers at the session's clicks"),
                (FONT, TITLE),
            )
            .margin(8)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .right_y_label_area_size(70)
            .build_cartesian_2d(-range..range, -force_max..force_max)?
            .set_secondary_coord(-range..range, 0.0..dist_max);
        chart
            .configure_mesh()
            .light_line_style(WHITE.mix(0.0))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .x_desc("damper velocity, mm/s (compression +, rebound -)")
            .y_desc("damper force, N")
            .label_style((FONT, LABEL))
            .axis_desc_style((FONT, AXIS))
            .draw()?;
        chart
            .configure_secondary_axes()
            .y_label_formatter(&tick)
            .y_desc("% of time (corners, all)")
            .label_style((FONT, LABEL))
            .axis_desc_style((FONT, AXIS))
            .draw()?;
        chart
            .draw_secondary_series(AreaSeries::new(dist, 0.0, BLACK.mix(0.15)))?
            .label("measured velocity distribution")
            .legend(|(x, y)| {
                Rectangle::new([(x, y - 6), (x + 20, y + 6)], BLACK.mix(0.15).filled())
            });
        for x in [-table_max, table_max] {
            chart.draw_series(DashedLineSeries::new(
                [(x, -force_max), (x, force_max)],
                6,
                4,
                BLACK.mix(0.5).stroke_width(1),
            ))?;
        }
        chart
            .draw_series(LineSeries::new(corner, DAMPER_COLOURS[0].stroke_width(3)))?
            .label(format!(
                "corner C{}/R{}",
                dyno.corner.clicks.compression, dyno.corner.clicks.rebound
            ))
            .legend(|(x, y)| {
                PathElement::new([(x, y), (x + 20, y)], DAMPER_COLOURS[0].stroke_width(3))
            });
        if let Some((curve, c)) = heave_damper {
            chart
                .draw_series(LineSeries::new(curve, DAMPER_COLOURS[4].stroke_width(3)))?
                .label(format!("heave C{}/R{}", c.compression, c.rebound))
                .legend(|(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], DAMPER_COLOURS[4].stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font((FONT, LABEL))
            .draw()?;
    }
    root.present()?;
    Ok(())
}

fn corner_names(axle: AxleId) -> [&'static str; 2] {
    CornerId::of_axle(axle).map(CornerId::as_str)
}

/// One panel per axle and mode: the ratio per condition, compression and rebound with
/// their bootstrap intervals, against the target band. With `other` (compare), B beside A.
pub fn damping(path: &Path, summary: &Summary, other: Option<&Summary>) -> PlotResult {
    let root = canvas(path, (1200, 1140))?;
    let (top, bottom) = root.split_vertically(1100);
    let panels = top.margin(5, 5, 5, 5).split_evenly((4, 1));
    let conditions: Vec<ConditionKey> = summary.effective.iter().map(|e| e.condition).collect();
    let n = conditions.len().max(1) as f64;
    let t = &summary.targets;
    let mut k = 0;
    for axle in AxleId::BOTH {
        for mode in ["ride (heave)", "roll"] {
            let panel = &panels[k];
            k += 1;
            let pick = |m: &ModeEffective| {
                if mode == "roll" {
                    (m.roll, m.intervals.roll)
                } else {
                    (m.heave, m.intervals.heave)
                }
            };
            let mut points: Vec<RatioPoint> = Vec::new();
            for (session, colour, offset) in
                [(Some(summary), SESSION_A, 0.0), (other, SESSION_B, 0.12)]
            {
                let Some(session) = session else { continue };
                for (i, condition) in conditions.iter().enumerate() {
                    let Some(m) = session
                        .effective
                        .iter()
                        .find(|e| e.condition == *condition)
                        .map(|e| &e.axles[axle])
                    else {
                        continue;
                    };
                    let (values, intervals) = pick(m);
                    if let Some(c) = values.compression {
                        points.push((
                            i as f64 - 0.18 + offset,
                            c.zeta,
                            intervals.compression,
                            true,
                            colour,
                        ));
                    }
                    if let Some(r) = values.rebound {
                        points.push((
                            i as f64 + 0.06 + offset,
                            r.zeta,
                            intervals.rebound,
                            false,
                            colour,
                        ));
                    }
                }
            }
            let y_max = points
                .iter()
                .map(|p| p.2.map_or(p.1, |i| i[1]).max(p.1))
                .fold(t.damping_ratio_max * 1.3, f64::max)
                * 1.15;
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("{axle} {mode} damping ratio"), (FONT, TITLE))
                .margin(6)
                .x_label_area_size(10)
                .y_label_area_size(64)
                .build_cartesian_2d(-0.5..(n - 0.5), 0.0..y_max)?;
            chart
                .configure_mesh()
                .light_line_style(WHITE.mix(0.0))
                .x_label_formatter(&tick)
                .y_label_formatter(&tick)
                .disable_x_mesh()
                .x_labels(0)
                .y_desc("zeta")
                .label_style((FONT, LABEL))
                .axis_desc_style((FONT, AXIS))
                .draw()?;
            chart.draw_series(std::iter::once(Rectangle::new(
                [(-0.5, t.damping_ratio_min), (n - 0.5, t.damping_ratio_max)],
                BAND.mix(0.35).filled(),
            )))?;
            for (i, condition) in conditions.iter().enumerate() {
                chart.draw_series(std::iter::once(Text::new(
                    condition.to_string(),
                    (i as f64 - 0.4, y_max * 0.97),
                    (FONT, LABEL).into_font(),
                )))?;
            }
            for (x, y, interval, compression, colour) in &points {
                if let Some([lo, hi]) = interval {
                    chart.draw_series(LineSeries::new(
                        [(*x, *lo), (*x, *hi)],
                        colour.stroke_width(2),
                    ))?;
                }
                if *compression {
                    chart.draw_series(std::iter::once(Circle::new(
                        (*x, *y),
                        6,
                        colour.filled(),
                    )))?;
                } else {
                    chart.draw_series(std::iter::once(TriangleMarker::new(
                        (*x, *y),
                        7,
                        colour.filled(),
                    )))?;
                }
            }
        }
    }
    let style = TextStyle::from((FONT, LABEL).into_font()).color(&BLACK);
    let legend = match other {
        Some(_) => "circle: compression, triangle: rebound; blue A, red B; bars: 90 % intervals; green: target band",
        None => "circle: compression, triangle: rebound; bars: 90 % intervals; green: target band",
    };
    bottom.draw_text(legend, &style, (80, 8))?;
    root.present()?;
    Ok(())
}

/// A ratio to draw: x, zeta, its interval, compression (else rebound), colour.
type RatioPoint = (f64, f64, Option<[f64; 2]>, bool, RGBColor);

fn shade_conditions<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    summary: &Summary,
    t0: f64,
    y: (f64, f64),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart.draw_series(summary.conditions.segments.iter().map(|s| {
        Rectangle::new(
            [(s.start_s - t0, y.0), (s.end_s - t0, y.1)],
            condition_colour(s.condition).filled(),
        )
    }))?;
    Ok(())
}

fn envelope_range(envelopes: &[Envelope]) -> (f64, f64) {
    let (lo, hi) = envelopes
        .iter()
        .flat_map(|e| &e.columns)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| {
            (lo.min(c.1), hi.max(c.2))
        });
    if lo < hi {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    } else {
        (-1.0, 1.0)
    }
}

/// Damper velocity and pot traces against time (min/max per pixel column), with the
/// condition segments shaded.
pub fn traces(path: &Path, summary: &Summary, series: &Traces) -> PlotResult {
    let root = canvas(path, (1200, 860))?;
    let panels = root.margin(5, 5, 5, 5).split_evenly((2, 1));
    let t0 = series.start_s;
    let t = (0.0, (series.end_s - t0).max(1e-3));
    for (panel, (envelopes, what)) in panels.iter().zip([
        (&series.damper_velocity_mm_s, "damper velocity, mm/s"),
        (&series.damper_mm, "damper travel, mm"),
    ]) {
        let y = envelope_range(envelopes);
        let mut chart = ChartBuilder::on(panel)
            .caption(what.split(',').next().unwrap_or(what), (FONT, TITLE))
            .margin(8)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(t.0..t.1, y.0..y.1)?;
        shade_conditions(&mut chart, summary, t0, y)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE.mix(0.0))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .x_desc("time from the session start, s")
            .y_desc(what)
            .label_style((FONT, LABEL))
            .axis_desc_style((FONT, AXIS))
            .draw()?;
        // Heave dampers first: they move least and would hide the corners drawn under them.
        let heave_first = envelopes
            .iter()
            .filter(|e| e.name.starts_with("heave"))
            .chain(envelopes.iter().filter(|e| !e.name.starts_with("heave")));
        for e in heave_first {
            let colour = damper_colour(&e.name);
            // Down to the minimum and up to the maximum in every column: the envelope.
            let path: Vec<(f64, f64)> = e
                .columns
                .iter()
                .flat_map(|c| [(c.0 - t0, c.1), (c.0 - t0, c.2)])
                .collect();
            chart
                .draw_series(LineSeries::new(path, colour.mix(0.8).stroke_width(1)))?
                .label(e.name.clone())
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font((FONT, LABEL))
            .draw()?;
    }
    root.present()?;
    Ok(())
}

/// Roll angle against lateral acceleration per axle, with the steady-cornering gradient
/// and the target gradient through the data's centre.
pub fn roll_gradient(path: &Path, summary: &Summary, series: &Traces) -> PlotResult {
    let root = canvas(path, (1200, 560))?;
    let panels = root.margin(5, 5, 5, 5).split_evenly((1, 2));
    for (panel, scatter) in panels.iter().zip(&series.roll) {
        let x_max = scatter.points.iter().map(|p| p.0.abs()).fold(0.5, f64::max) * 1.1;
        let y_max = scatter.points.iter().map(|p| p.1.abs()).fold(0.2, f64::max) * 1.15;
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("{} suspension roll", scatter.axle), (FONT, TITLE))
            .margin(8)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(-x_max..x_max, -y_max..y_max)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE.mix(0.0))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .x_desc("lateral acceleration, g")
            .y_desc("roll, deg (left compressed +)")
            .label_style((FONT, LABEL))
            .axis_desc_style((FONT, AXIS))
            .draw()?;
        chart.draw_series(
            scatter
                .points
                .iter()
                .map(|p| Circle::new(*p, 1, DAMPER_COLOURS[0].mix(0.35).filled())),
        )?;
        let (cx, cy) = scatter.centre;
        let line = |slope: f64| {
            [
                (-x_max, cy + slope * (-x_max - cx)),
                (x_max, cy + slope * (x_max - cx)),
            ]
        };
        if let Some(g) = axle_of(scatter.axle).and_then(|a| summary.roll_gradient[a]) {
            chart
                .draw_series(LineSeries::new(
                    line(scatter.slope_sign * g.deg_per_g),
                    SESSION_B.stroke_width(3),
                ))?
                .label(format!("steady cornering {:.2} deg/g", g.deg_per_g))
                .legend(|(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], SESSION_B.stroke_width(3))
                });
        }
        let target = summary.targets.roll_gradient_deg_per_g;
        chart
            .draw_series(DashedLineSeries::new(
                line(scatter.slope_sign * target),
                10,
                6,
                BAND.stroke_width(3),
            ))?
            .label(format!("target {target:.2} deg/g"))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BAND.stroke_width(3)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font((FONT, LABEL))
            .draw()?;
    }
    root.present()?;
    Ok(())
}

/// The roll identification: the (low-passed) measured roll and the fitted model driven
/// by a_y over the longest fitted stretch, per axle.
pub fn identification(path: &Path, summary: &Summary, series: &Traces) -> PlotResult {
    let rows = series.fits.len().max(1);
    let root = canvas(path, (1200, 380 * rows as u32 + 10))?;
    let panels = root.margin(5, 5, 5, 5).split_evenly((rows, 1));
    for (panel, fit) in panels.iter().zip(&series.fits) {
        let start = series.start_s;
        let (Some(t0), Some(t1)) = (
            fit.time_s.first().map(|t| t - start),
            fit.time_s.last().map(|t| t - start),
        ) else {
            continue;
        };
        let y_max = fit
            .measured_deg
            .iter()
            .chain(&fit.model_deg)
            .map(|v| v.abs())
            .fold(0.1, f64::max)
            * 1.2;
        let caption = match axle_of(fit.axle).map(|a| &summary.identification[a]) {
            Some(id) => format!(
                "{} roll fit: zeta {}, f_n {} Hz, R^2 {} ({})",
                fit.axle,
                id.zeta.map_or("-".into(), |z| format!("{z:.2}")),
                id.natural_frequency_hz
                    .map_or("-".into(), |f| format!("{f:.1}")),
                id.fit_r_squared.map_or("-".into(), |r| format!("{r:.2}")),
                match id.status {
                    FitStatus::Identified => "identified",
                    FitStatus::NotIdentifiable => "not identifiable",
                }
            ),
            None => format!("{} roll fit", fit.axle),
        };
        let mut chart = ChartBuilder::on(panel)
            .caption(caption, (FONT, TITLE))
            .margin(8)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(t0..t1.max(t0 + 1e-3), -y_max..y_max)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE.mix(0.0))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .x_desc("time from the session start, s")
            .y_desc("roll, deg")
            .label_style((FONT, LABEL))
            .axis_desc_style((FONT, AXIS))
            .draw()?;
        chart
            .draw_series(LineSeries::new(
                fit.time_s
                    .iter()
                    .map(|t| t - start)
                    .zip(fit.measured_deg.iter().copied()),
                BLACK.stroke_width(2),
            ))?
            .label("measured (low-passed)")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(
                fit.time_s
                    .iter()
                    .map(|t| t - start)
                    .zip(fit.model_deg.iter().copied()),
                SESSION_B.stroke_width(2),
            ))?
            .label("fitted model driven by a_y")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], SESSION_B.stroke_width(2)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font((FONT, LABEL))
            .draw()?;
    }
    if series.fits.is_empty() {
        let style = TextStyle::from((FONT, TITLE).into_font()).color(&BLACK);
        root.draw_text("roll not identified: no fit to show", &style, (40, 150))?;
    }
    root.present()?;
    Ok(())
}

/// The axle a trace names (`front`, `rear`).
fn axle_of(name: &str) -> Option<AxleId> {
    AxleId::BOTH.into_iter().find(|a| a.as_str() == name)
}
