//! The dyno curves at the session's clicks against the measured velocity distribution.

use super::scale::histogram_range;
use super::style::{canvas, tick, PlotResult, AXIS, DAMPER_COLOURS, FONT, LABEL, TITLE};
use plotters::prelude::*;
use shocklog_analysis::traces::{DynoCurve, Traces};
use shocklog_analysis::Summary;
use std::path::Path;

/// Per axle: the dyno curves at the session's clicks, with the measured velocity
/// distribution of the axle's corner dampers laid over them (right axis).
pub(crate) fn dyno(path: &Path, summary: &Summary, traces: &Traces) -> PlotResult {
    let root = canvas(path, (1200, 860))?;
    let panels = root.margin(5, 5, 5, 5).split_evenly((2, 1));
    for (panel, (id, dyno)) in panels.iter().zip(traces.dyno.iter()) {
        let name = id.as_str();
        let table_max = dyno.table_max_mm_s;
        // The histograms' axis, wider where the dyno table reaches beyond it.
        let range = histogram_range(&[summary]).max(table_max * 1.2);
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
        let dist = dyno.velocity_distribution.clone();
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
