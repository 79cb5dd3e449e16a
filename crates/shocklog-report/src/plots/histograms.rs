//! The damper velocity histograms of one condition as MoTeC i2 draws them: per axle the
//! left and right corner dampers overlaid, and the heave damper beside, all on the same
//! velocity axis (the analysis's fixed range) and the same height.

use super::scale::histogram_range;
use super::style::{canvas, damper_colour, darker, tick, PlotResult, AXIS, FONT, LABEL};
use plotters::coord::Shift;
use plotters::prelude::*;
use shocklog_analysis::conditions::ConditionKey;
use shocklog_analysis::histogram::{Histogram, Shares};
use shocklog_analysis::summary::DamperHistogram;
use shocklog_analysis::Summary;
use shocklog_vehicle::AxleId;
use std::path::Path;

/// Height of a panel's header line (the legend and shares above the plot), px.
const LINE: i32 = 22;
/// Height of a panel's caption, px.
const CAPTION: i32 = 34;
/// Width of the white halo under B's outline (compare), px.
const HALO: u32 = 6;

/// One panel: an axle's corner dampers (left and right) or its heave damper.
struct Panel<'a> {
    title: String,
    /// A comparison: the first session filled, the second as outlines.
    compare: bool,
    /// The dampers drawn, with their histograms in the second session (compare).
    dampers: Vec<(&'a DamperHistogram, Option<&'a DamperHistogram>)>,
}

/// The damper's histogram of `condition` in `summary`.
fn find<'a>(
    summary: &'a Summary,
    damper: &str,
    condition: ConditionKey,
) -> Option<&'a DamperHistogram> {
    summary
        .histograms
        .iter()
        .find(|h| h.condition == condition && h.damper == damper)
}

/// The panels of one condition: per axle its corners, then its heave damper where
/// measured; `columns` is 2 when any axle has a heave damper histogram.
fn panels<'a>(
    summary: &'a Summary,
    other: Option<&'a Summary>,
    condition: ConditionKey,
) -> (Vec<Option<Panel<'a>>>, usize) {
    let with_other = |name: &str| {
        find(summary, name, condition).map(|h| (h, other.and_then(|o| find(o, name, condition))))
    };
    let mut out = Vec::new();
    for axle in AxleId::BOTH {
        let [left, right] = match axle {
            AxleId::Front => ["FL", "FR"],
            AxleId::Rear => ["RL", "RR"],
        };
        let corners: Vec<_> = [left, right].into_iter().filter_map(with_other).collect();
        out.push((!corners.is_empty()).then(|| Panel {
            title: format!("{left} / {right} ({condition})"),
            compare: other.is_some(),
            dampers: corners,
        }));
        out.push(with_other(&format!("heave_{axle}")).map(|h| Panel {
            title: format!("heave_{axle} ({condition})"),
            compare: other.is_some(),
            dampers: vec![h],
        }));
    }
    let columns = if out.iter().skip(1).step_by(2).any(Option::is_some) {
        2
    } else {
        out = out.into_iter().step_by(2).collect();
        1
    };
    (out, columns)
}

/// `LS/HS bump 38/7 %  rebound 41/6 %`: the four-way shares.
fn four_way(s: &Shares) -> String {
    format!(
        "LS/HS bump {:.0}/{:.0} %  rebound {:.0}/{:.0} %",
        s.low_speed_bump.percent,
        s.high_speed_bump.percent,
        s.low_speed_rebound.percent,
        s.high_speed_rebound.percent
    )
}

/// The header lines of a panel: per damper (and session) its colour, whether it is
/// drawn filled, and its text.
fn header_lines(panel: &Panel<'_>) -> Vec<(RGBColor, bool, String)> {
    let mut lines = Vec::new();
    for (a, b) in &panel.dampers {
        let colour = damper_colour(&a.damper);
        match b {
            None if panel.compare => lines.push((
                colour,
                true,
                format!(
                    "{} A  {} (not in B)",
                    a.damper,
                    four_way(&a.histogram.shares)
                ),
            )),
            None => lines.push((
                colour,
                true,
                format!("{}  {}", a.damper, four_way(&a.histogram.shares)),
            )),
            Some(b) => {
                lines.push((
                    colour,
                    true,
                    format!("{} A  {}", a.damper, four_way(&a.histogram.shares)),
                ));
                lines.push((
                    colour,
                    false,
                    format!("{} B  {}", b.damper, four_way(&b.histogram.shares)),
                ));
            }
        }
    }
    lines
}

/// The step outline of a histogram's bars.
fn outline(hist: &Histogram) -> Vec<(f64, f64)> {
    let half = hist.bin_mm_s / 2.0;
    let mut points = Vec::with_capacity(2 * hist.percent.len() + 2);
    points.push((hist.first_centre_mm_s - half, 0.0));
    for (c, p) in hist.centres().zip(&hist.percent) {
        points.extend([(c - half, *p), (c + half, *p)]);
    }
    points.push((points[points.len() - 1].0, 0.0));
    points
}

/// Damper velocity histograms of one condition on the shared `y_max` and the shared
/// velocity range: per axle the left and right corners overlaid (each its colour, the
/// four-way shares in the legend above the plot), the heave damper beside, the knees as
/// vertical lines. With `other`, the second session is drawn as dark outlines on a white
/// halo over the first's filled bars (compare).
pub(crate) fn histograms(
    path: &Path,
    summary: &Summary,
    other: Option<&Summary>,
    condition: ConditionKey,
    y_max: f64,
) -> PlotResult {
    let range = match other {
        Some(o) => histogram_range(&[summary, o]),
        None => histogram_range(&[summary]),
    };
    let (panels, columns) = panels(summary, other, condition);
    let header = panels
        .iter()
        .flatten()
        .map(|p| header_lines(p).len())
        .max()
        .unwrap_or(0) as i32
        * LINE
        + CAPTION
        + 8;
    let rows = panels.len().div_ceil(columns).max(1);
    let root = canvas(path, (1200, (360 + header as u32) * rows as u32 + 10))?;
    let areas = root.margin(5, 5, 5, 5).split_evenly((rows, columns));
    for (area, panel) in areas.iter().zip(&panels) {
        if let Some(panel) = panel {
            draw_panel(area, panel, header, range, y_max)?;
        }
    }
    root.present()?;
    Ok(())
}

/// One panel: the header (caption, legend with the shares) above the plot, so the legend
/// never covers a bar.
fn draw_panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    panel: &Panel<'_>,
    header: i32,
    range: f64,
    y_max: f64,
) -> PlotResult {
    let (top, plot) = area.split_vertically(header);
    let text = TextStyle::from((FONT, LABEL).into_font()).color(&BLACK);
    let mut knees: Vec<f64> = panel
        .dampers
        .iter()
        .map(|(a, _)| a.histogram.knee_mm_s)
        .collect();
    knees.dedup();
    let knee_text: Vec<String> = knees.iter().map(|k| format!("{k:.0}")).collect();
    top.draw_text(
        &format!("{}, knee {} mm/s", panel.title, knee_text.join("/")),
        &TextStyle::from((FONT, AXIS + 2).into_font()).color(&BLACK),
        (72, 4),
    )?;
    for (k, (colour, filled, line)) in header_lines(panel).iter().enumerate() {
        let y = CAPTION + LINE * k as i32;
        let swatch = [(72, y + 3), (90, y + 17)];
        if *filled {
            top.draw(&Rectangle::new(swatch, colour.mix(0.6).filled()))?;
            top.draw(&Rectangle::new(swatch, colour.stroke_width(2)))?;
        } else {
            top.draw(&Rectangle::new(swatch, WHITE.stroke_width(HALO)))?;
            top.draw(&Rectangle::new(swatch, darker(*colour).stroke_width(2)))?;
        }
        top.draw_text(line, &text, (98, y))?;
    }
    let mut chart = ChartBuilder::on(&plot)
        .margin(8)
        .margin_top(2)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(-range..range, 0.0..y_max)?;
    chart
        .configure_mesh()
        .light_line_style(WHITE.mix(0.0))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .x_desc("damper velocity, mm/s (bump +, rebound -)")
        .y_desc("% of time")
        .label_style((FONT, LABEL))
        .axis_desc_style((FONT, AXIS))
        .draw()?;
    for knee in &knees {
        for x in [-knee, *knee] {
            chart.draw_series(DashedLineSeries::new(
                [(x, 0.0), (x, y_max)],
                6,
                4,
                BLACK.mix(0.55).stroke_width(1),
            ))?;
        }
    }
    // Left and right overlaid: translucent fills (their overlap shows both), each with
    // its outline; the second session's as outlines only.
    let compare = panel.compare;
    for (a, _) in &panel.dampers {
        let colour = damper_colour(&a.damper);
        let hist = &a.histogram;
        let half = hist.bin_mm_s / 2.0;
        chart.draw_series(hist.centres().zip(&hist.percent).map(|(c, p)| {
            Rectangle::new([(c - half, 0.0), (c + half, *p)], colour.mix(0.4).filled())
        }))?;
    }
    for (a, b) in &panel.dampers {
        let colour = damper_colour(&a.damper);
        if !compare {
            chart.draw_series(LineSeries::new(
                outline(&a.histogram),
                colour.stroke_width(2),
            ))?;
        }
        // B over A's fill, the other corner's and the knee lines: a dark line of the
        // damper's colour on a white halo stands out on every colour under it.
        if let Some(b) = b {
            chart.draw_series(LineSeries::new(
                outline(&b.histogram),
                WHITE.stroke_width(HALO),
            ))?;
            chart.draw_series(LineSeries::new(
                outline(&b.histogram),
                darker(colour).stroke_width(2),
            ))?;
        }
    }
    Ok(())
}
