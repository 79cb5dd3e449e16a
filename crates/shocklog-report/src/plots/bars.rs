//! The low-/high-speed bump and rebound shares of time per corner and condition (the
//! histograms' four-way shares at each damper's knee), left against right per axle, one
//! scale over every panel.

use super::style::{canvas, damper_colour, tick, PlotResult, AXIS, FONT, LABEL};
use plotters::prelude::*;
use shocklog_analysis::conditions::ConditionKey;
use shocklog_analysis::histogram::Shares;
use shocklog_analysis::Summary;
use shocklog_vehicle::{AxleId, CornerId};
use std::path::Path;

/// The four shares in drawing order.
pub(crate) const CATEGORIES: [&str; 4] = ["LS bump", "HS bump", "LS rebound", "HS rebound"];
/// Height of one condition's row of panels, px.
const ROW: u32 = 120;
/// Height of the legend line at the bottom, px.
const LEGEND: u32 = 40;

/// The four shares of time, percent, in [`CATEGORIES`] order.
pub(crate) fn four_shares(s: &Shares) -> [f64; 4] {
    [
        s.low_speed_bump.percent,
        s.high_speed_bump.percent,
        s.low_speed_rebound.percent,
        s.high_speed_rebound.percent,
    ]
}

/// One condition's shares per axle: left and right corner, `None` where the corner has
/// no histogram in it.
pub(crate) struct BarRow {
    pub(crate) condition: ConditionKey,
    pub(crate) axles: [[Option<[f64; 4]>; 2]; 2],
}

/// The rows drawn, in the summary's condition order (`all` first), and the common top of
/// the scale (the largest share times 1.15, at least 10 %).
pub(crate) fn bar_rows(summary: &Summary) -> (Vec<BarRow>, f64) {
    let mut conditions: Vec<ConditionKey> = Vec::new();
    for h in &summary.histograms {
        if !conditions.contains(&h.condition) {
            conditions.push(h.condition);
        }
    }
    let shares = |condition: ConditionKey, corner: CornerId| {
        summary
            .histograms
            .iter()
            .find(|h| h.condition == condition && h.damper == corner.as_str())
            .map(|h| four_shares(&h.histogram.shares))
    };
    let rows: Vec<BarRow> = conditions
        .into_iter()
        .map(|condition| BarRow {
            condition,
            axles: AxleId::BOTH.map(|axle| CornerId::of_axle(axle).map(|c| shares(condition, c))),
        })
        .filter(|row| row.axles.iter().flatten().any(Option::is_some))
        .collect();
    let top = rows
        .iter()
        .flat_map(|r| r.axles.iter().flatten().flatten().flatten())
        .fold(0.0f64, |m, v| m.max(*v));
    (rows, (top * 1.15).max(10.0))
}

/// `speed_bars.png`: a row per condition, a panel per axle; in each panel the four
/// shares with the left corner's bar beside the right's.
pub(crate) fn speed_bars(path: &Path, summary: &Summary) -> PlotResult {
    let (rows, top) = bar_rows(summary);
    let height = ROW * rows.len().max(1) as u32 + LEGEND;
    let root = canvas(path, (1200, height))?;
    let (grid, legend) = root.split_vertically(height - LEGEND);
    let panels = grid.margin(5, 5, 5, 5).split_evenly((rows.len().max(1), 2));
    for (row, pair) in rows.iter().zip(panels.chunks(2)) {
        for ((axle, corners), panel) in AxleId::BOTH.iter().zip(&row.axles).zip(pair) {
            let names = CornerId::of_axle(*axle).map(CornerId::as_str);
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!("{} / {} ({})", names[0], names[1], row.condition),
                    (FONT, LABEL),
                )
                .margin(3)
                .x_label_area_size(4)
                .y_label_area_size(56)
                .build_cartesian_2d(0.0..4.0, 0.0..top)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .light_line_style(WHITE.mix(0.0))
                .x_labels(0)
                .y_labels(3)
                .y_label_formatter(&tick)
                .y_desc("% of time")
                .label_style((FONT, LABEL))
                .axis_desc_style((FONT, AXIS - 4))
                .draw()?;
            for (k, name) in CATEGORIES.iter().enumerate() {
                chart.draw_series(std::iter::once(Text::new(
                    name.to_string(),
                    (k as f64 + 0.22, top * 0.98),
                    (FONT, LABEL - 2).into_font(),
                )))?;
            }
            for (side, shares) in corners.iter().enumerate() {
                let Some(shares) = shares else { continue };
                let colour = damper_colour(names[side]);
                for (k, &percent) in shares.iter().enumerate() {
                    let x0 = k as f64 + 0.12 + 0.38 * side as f64;
                    chart.draw_series(std::iter::once(Rectangle::new(
                        [(x0, 0.0), (x0 + 0.36, percent)],
                        colour.filled(),
                    )))?;
                    // Above a short bar; inside a tall one, in white, clear of the
                    // category names.
                    let (y, text_colour) = if percent + top * 0.16 < top * 0.8 {
                        (percent + top * 0.16, BLACK)
                    } else {
                        (percent - top * 0.06, WHITE)
                    };
                    chart.draw_series(std::iter::once(Text::new(
                        format!("{percent:.0}"),
                        (x0 + 0.08, y),
                        (FONT, LABEL - 4).into_font().color(&text_colour),
                    )))?;
                }
            }
        }
    }
    let style = TextStyle::from((FONT, LABEL).into_font()).color(&BLACK);
    legend.draw_text(
        "LS / HS: below / above each damper's knee. Left bar FL / RL, right bar FR / RR. One scale on every panel.",
        &style,
        (10, 10),
    )?;
    root.present()?;
    Ok(())
}
