//! The effective damping ratios per axle, mode and condition against the target band.

use super::style::{
    canvas, tick, PlotResult, AXIS, BAND, FONT, LABEL, SESSION_A, SESSION_B, TITLE,
};
use plotters::prelude::*;
use shocklog_analysis::conditions::ConditionKey;
use shocklog_analysis::suggest::Mode;
use shocklog_analysis::summary::ModeEffective;
use shocklog_analysis::Summary;
use shocklog_vehicle::AxleId;
use std::path::Path;

/// One panel per axle and mode: the ratio per condition, compression and rebound with
/// their bootstrap intervals, against the target band. With `other` (compare), B beside A.
pub(crate) fn damping(path: &Path, summary: &Summary, other: Option<&Summary>) -> PlotResult {
    let root = canvas(path, (1200, 1140))?;
    let (top, bottom) = root.split_vertically(1100);
    let panels = top.margin(5, 5, 5, 5).split_evenly((4, 1));
    let conditions: Vec<ConditionKey> = summary.effective.iter().map(|e| e.condition).collect();
    let n = conditions.len().max(1) as f64;
    let t = &summary.targets;
    let mut k = 0;
    for axle in AxleId::BOTH {
        for mode in Mode::BOTH {
            let panel = &panels[k];
            k += 1;
            let pick = |m: &ModeEffective| match mode {
                Mode::Roll => (m.roll, m.intervals.roll),
                Mode::Ride => (m.heave, m.intervals.heave),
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
