//! Roll: against lateral acceleration with the steady gradient, and the roll fit.

use super::style::{
    canvas, tick, PlotResult, AXIS, BAND, DAMPER_COLOURS, FONT, LABEL, SESSION_B, TITLE,
};
use plotters::prelude::*;
use shocklog_analysis::identify::FitStatus;
use shocklog_analysis::traces::Traces;
use shocklog_analysis::Summary;
use std::path::Path;

/// Roll angle against lateral acceleration per axle, with the steady-cornering gradient
/// and the target gradient through the data's centre.
pub(crate) fn roll_gradient(path: &Path, summary: &Summary, series: &Traces) -> PlotResult {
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
        if let Some(g) = summary.roll_gradient[scatter.axle] {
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
        // The pots' roll is the suspension's: its target leaves the tyres out too.
        let target = summary.targets.roll_gradient_suspension_deg_per_g[scatter.axle];
        let whole_car = summary.targets.roll_gradient_deg_per_g;
        chart
            .draw_series(DashedLineSeries::new(
                line(scatter.slope_sign * target),
                10,
                6,
                BAND.stroke_width(3),
            ))?
            .label(format!(
                "suspension-only target {target:.2} deg/g ({whole_car:.2} whole car)"
            ))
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
pub(crate) fn identification(path: &Path, summary: &Summary, series: &Traces) -> PlotResult {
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
        let id = &summary.identification[fit.axle];
        let caption = format!(
            "{} roll fit: zeta {}{}, f_n {} Hz, R^2 {} ({})",
            fit.axle,
            id.zeta.map_or("-".into(), |z| format!("{z:.2}")),
            id.interval
                .map_or(String::new(), |[lo, hi]| format!(" (90 % {lo:.2}-{hi:.2})")),
            id.natural_frequency_hz
                .map_or("-".into(), |f| format!("{f:.1}")),
            id.fit_r_squared.map_or("-".into(), |r| format!("{r:.2}")),
            match id.status {
                FitStatus::Identified => "identified",
                FitStatus::NotIdentifiable => "not identifiable",
            }
        );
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
