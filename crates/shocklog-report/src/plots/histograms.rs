//! The damper velocity histograms, a panel per damper, one condition per plot.

use super::scale::velocity_range;
use super::style::{canvas, damper_colour, tick, PlotResult, AXIS, FONT, LABEL, SESSION_B, TITLE};
use plotters::prelude::*;
use shocklog_analysis::conditions::ConditionKey;
use shocklog_analysis::summary::DamperHistogram;
use shocklog_analysis::Summary;
use std::path::Path;

/// A share with its interval: `52 % (50-54)`.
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

/// Damper velocity histograms of one condition, a panel per damper, on the shared
/// `y_max`; each panel with the compression and high-speed shares and their intervals.
/// With `other`, the second session's histograms are overlaid (compare).
pub(crate) fn histograms(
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
