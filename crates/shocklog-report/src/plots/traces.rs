//! Damper velocity and travel against time, the conditions shaded.

use super::style::{
    canvas, condition_colour, damper_colour, tick, PlotResult, AXIS, FONT, LABEL, TITLE,
};
use plotters::prelude::*;
use shocklog_analysis::traces::{Envelope, Traces};
use shocklog_analysis::Summary;
use std::path::Path;

/// The condition segments as background rectangles, `t0` the time axis' origin, over
/// `y` (low, high).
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

/// The value range of the envelopes with 5 % margins; -1..1 without any value.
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
pub(crate) fn traces(path: &Path, summary: &Summary, series: &Traces) -> PlotResult {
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
