//! The dyno family of each damper: every click of its table as a thin curve, the
//! session's and the recommended clicks highlighted and labelled, the measured velocity
//! range shaded. The curves are the analysis's piecewise-linear model through the table's
//! knots (`traces::DynoFamily`), so nothing is stepped or smoothed here.

use super::style::{
    canvas, key_row, tick, PlotResult, Swatch, AXIS, DAMPER_COLOURS, FONT, KEY_ROW, LABEL,
    SESSION_B, TITLE,
};
use plotters::coord::Shift;
use plotters::prelude::*;
use shocklog_analysis::traces::{ClickCurve, DynoFamily, Traces};
use std::path::Path;

/// The session's clicks.
const CURRENT: RGBColor = DAMPER_COLOURS[0];
/// The recommended clicks.
const RECOMMENDED: RGBColor = SESSION_B;
/// Every other click.
const OTHER: RGBColor = RGBColor(150, 150, 150);

/// Per axle (rows) the corner damper's family and, where any axle has one, the heave
/// damper's beside it.
pub(crate) fn dyno(path: &Path, traces: &Traces) -> PlotResult {
    let families: Vec<[Option<&DynoFamily>; 2]> = traces
        .dyno
        .iter()
        .map(|(_, axle)| [Some(&axle.corner), axle.heave.as_ref()])
        .collect();
    let columns = if families.iter().any(|f| f[1].is_some()) {
        2
    } else {
        1
    };
    let rows = families.len().max(1);
    let root = canvas(path, (1200, 520 * rows as u32 + 10))?;
    let areas = root.margin(5, 5, 5, 5).split_evenly((rows, columns));
    for (area, family) in areas
        .iter()
        .zip(families.iter().flat_map(|f| &f[..columns]))
    {
        match family {
            Some(family) => panel(area, family)?,
            None => {
                let text = TextStyle::from((FONT, AXIS).into_font()).color(&BLACK);
                area.draw_text("no heave damper on this axle", &text, (80, 40))?;
            }
        }
    }
    root.present()?;
    Ok(())
}

/// `C3/R4`.
fn clicks_text(c: shocklog_vehicle::damper::Clicks) -> String {
    format!("C{}/R{}", c.compression, c.rebound)
}

/// One damper's family: the title and key above the plot, the plot below.
fn panel(area: &DrawingArea<BitMapBackend<'_>, Shift>, family: &DynoFamily) -> PlotResult {
    let current = family.current;
    let recommended = family.recommended.filter(|r| *r != current);
    let mut key = vec![
        (Swatch::Line(OTHER, 1), "every click".to_owned()),
        (
            Swatch::Line(CURRENT, 3),
            format!(
                "session {}{}",
                clicks_text(current),
                if family.recommended == Some(current) {
                    " (recommended)"
                } else {
                    ""
                }
            ),
        ),
    ];
    if let Some(r) = recommended {
        key.push((
            Swatch::Line(RECOMMENDED, 3),
            format!("recommended {}", clicks_text(r)),
        ));
    }
    if family.measured_mm_s.is_some() {
        key.push((
            Swatch::Fill(RGBColor(224, 224, 224)),
            "measured 1-99 %".to_owned(),
        ));
    }
    key.push((Swatch::Dashed(BLACK), "table end".to_owned()));
    let header = 34 + 2 * KEY_ROW;
    let (top, plot) = area.split_vertically(header);
    top.draw_text(
        &format!("{} damper", family.damper),
        &TextStyle::from((FONT, TITLE).into_font()).color(&BLACK),
        (70, 2),
    )?;
    key_row(&top, (70, 32), &key)?;
    let range = family.range_mm_s;
    let curves = family.compression.iter().chain(&family.rebound);
    let force_max = curves
        .clone()
        .flat_map(|c| &c.points)
        .map(|p| p.1.abs())
        .fold(100.0, f64::max)
        * 1.05;
    let mut chart = ChartBuilder::on(&plot)
        .margin(8)
        .margin_top(2)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d(-range..range, -force_max..force_max)?;
    if let Some((lo, hi)) = family.measured_mm_s {
        chart.draw_series([Rectangle::new(
            [(lo.max(-range), -force_max), (hi.min(range), force_max)],
            BLACK.mix(0.12).filled(),
        )])?;
    }
    chart
        .configure_mesh()
        .light_line_style(WHITE.mix(0.0))
        .bold_line_style(BLACK.mix(0.08))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .x_desc("damper velocity, mm/s (compression +, rebound -)")
        .y_desc("damper force, N")
        .label_style((FONT, LABEL))
        .axis_desc_style((FONT, AXIS))
        .draw()?;
    for x in [-family.table_max_mm_s, family.table_max_mm_s] {
        chart.draw_series(DashedLineSeries::new(
            [(x, -force_max), (x, force_max)],
            6,
            4,
            BLACK.mix(0.6).stroke_width(1),
        ))?;
    }
    for curve in curves {
        chart.draw_series(LineSeries::new(curve.points.clone(), OTHER.stroke_width(1)))?;
    }
    // The recommendation under the session's clicks: where they share a curve the
    // session's shows.
    let highlight = |clicks: shocklog_vehicle::damper::Clicks| {
        let find = |curves: &[ClickCurve], setpoint| {
            curves.iter().find(|c| c.setpoint == setpoint).cloned()
        };
        [
            find(&family.compression, clicks.compression).map(|c| (c, "C")),
            find(&family.rebound, clicks.rebound).map(|c| (c, "R")),
        ]
    };
    let label = TextStyle::from((FONT, LABEL).into_font());
    for (clicks, colour) in recommended
        .map(|r| (r, RECOMMENDED))
        .into_iter()
        .chain([(current, CURRENT)])
    {
        for (curve, side) in highlight(clicks).into_iter().flatten() {
            chart.draw_series(LineSeries::new(
                curve.points.clone(),
                colour.stroke_width(3),
            ))?;
            // The click's name at the curve's outer end, inside the plot's edge and clear
            // of the line: above it on the compression side, below it on the rebound side
            // (the text hangs down from its anchor).
            if let Some(&(v, f)) = curve.points.last() {
                let text = format!("{side}{}", curve.setpoint);
                let anchor = if side == "C" {
                    (v - range * 0.1, f + force_max * 0.14)
                } else {
                    (v + range * 0.02, f - force_max * 0.04)
                };
                chart.draw_series([Text::new(text, anchor, label.clone().color(&colour))])?;
            }
        }
    }
    Ok(())
}
