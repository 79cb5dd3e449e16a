//! The session's story on one time axis: per damper its travel and velocity, then the
//! driver channels (a_y, a_x, speed, brake, steering), the condition segments shaded and
//! the laps marked, the key in a strip above the panels (never over the data).

use super::style::{
    canvas, condition_colour, damper_colour, key_row, tick, PlotResult, Swatch, AXIS, FONT,
    KEY_ROW, LABEL,
};
use plotters::coord::Shift;
use plotters::prelude::*;
use shocklog_analysis::conditions::Condition;
use shocklog_analysis::traces::{Envelope, TracePanels};
use shocklog_analysis::Summary;
use std::path::Path;

/// Height of a panel with data, px.
const PANEL: u32 = 92;
/// Height of a panel that only says its channel is not mapped, px.
const MISSING: u32 = 30;
/// Height of the time axis under the last panel, px.
const TIME_AXIS: u32 = 50;
/// Width of the panel names left of the data, px.
const NAME_W: u32 = 150;

/// One panel of the stack.
struct Row<'a> {
    /// The channel, e.g. `FL`, and what is drawn, e.g. `travel, mm`.
    name: String,
    what: String,
    /// `None`: not mapped, the panel says so.
    envelope: Option<&'a Envelope>,
    colour: RGBColor,
    /// The y range shared with its kind (every damper's travel on one scale).
    y: (f64, f64),
}

/// The value range of the envelopes with 5 % margins; -1..1 without any value.
fn envelope_range<'a>(envelopes: impl IntoIterator<Item = &'a Envelope>) -> (f64, f64) {
    let (lo, hi) = envelopes
        .into_iter()
        .flat_map(|e| &e.columns)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| {
            (lo.min(c.1), hi.max(c.2))
        });
    if lo < hi {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    } else if lo == hi {
        (lo - 1.0, hi + 1.0)
    } else {
        (-1.0, 1.0)
    }
}

/// The panels top to bottom: each damper's travel then velocity (travels on one scale,
/// velocities on another), then every driver channel.
fn rows(panels: &TracePanels) -> Vec<Row<'_>> {
    let travel_y = envelope_range(&panels.damper_mm);
    let velocity_y = envelope_range(&panels.damper_velocity_mm_s);
    let mut rows = Vec::new();
    for (travel, velocity) in panels.damper_mm.iter().zip(&panels.damper_velocity_mm_s) {
        let colour = damper_colour(&travel.name);
        for (e, what, y) in [
            (travel, "travel, mm", travel_y),
            (velocity, "velocity, mm/s", velocity_y),
        ] {
            rows.push(Row {
                name: e.name.clone(),
                what: what.to_owned(),
                envelope: Some(e),
                colour,
                y,
            });
        }
    }
    for d in &panels.driver {
        let (name, unit) = d
            .signal
            .label()
            .split_once(", ")
            .unwrap_or((d.signal.label(), ""));
        rows.push(Row {
            name: name.to_owned(),
            what: unit.to_owned(),
            envelope: d.envelope.as_ref(),
            colour: RGBColor(40, 40, 40),
            y: envelope_range(d.envelope.as_ref()),
        });
        if d.envelope.is_none() {
            if let Some(row) = rows.last_mut() {
                row.what = format!("not mapped: `[channels] {}`", d.signal.role());
            }
        }
    }
    rows
}

/// The conditions present, in the order of [`Condition`]'s first appearance.
fn conditions_present(summary: &Summary) -> Vec<Condition> {
    let mut seen: Vec<Condition> = Vec::new();
    for s in &summary.conditions.segments {
        if !seen.contains(&s.condition) {
            seen.push(s.condition);
        }
    }
    seen
}

/// Stacked trace panels of `panels` on one time axis (seconds from the session start
/// `session_start_s`), conditions shaded, `laps_s` as vertical lines.
pub(crate) fn traces(
    path: &Path,
    summary: &Summary,
    panels: &TracePanels,
    session_start_s: f64,
    laps_s: &[f64],
) -> PlotResult {
    let rows = rows(panels);
    let mut key: Vec<(Swatch, String)> = conditions_present(summary)
        .into_iter()
        .map(|c| (Swatch::Fill(condition_colour(c)), c.as_str().to_owned()))
        .collect();
    if !laps_s.is_empty() {
        key.push((Swatch::Dashed(BLACK), "lap".to_owned()));
    }
    // The key's rows are known only once drawn; two rows hold every condition at 1200 px.
    let header = 2 * KEY_ROW as u32 + 12;
    let heights: Vec<u32> = rows
        .iter()
        .map(|r| if r.envelope.is_some() { PANEL } else { MISSING })
        .collect();
    let height = header + heights.iter().sum::<u32>() + TIME_AXIS + 10;
    let root = canvas(path, (1200, height))?;
    let root = root.margin(5, 5, 5, 5);
    let (top, mut rest) = root.split_vertically(header);
    key_row(&top, (NAME_W as i32, 4), &key)?;
    let t = (
        panels.start_s - session_start_s,
        (panels.end_s - session_start_s).max(panels.start_s - session_start_s + 1e-3),
    );
    let last = rows.len().saturating_sub(1);
    for (k, (row, h)) in rows.iter().zip(&heights).enumerate() {
        let h = if k == last { h + TIME_AXIS } else { *h };
        let (area, below) = rest.split_vertically(h);
        draw_row(&area, row, summary, t, session_start_s, laps_s, k == last)?;
        rest = below;
    }
    root.present()?;
    Ok(())
}

/// One panel: the name left of the data, the conditions shaded behind it, laps, the
/// envelope; the time axis under the last panel only.
fn draw_row(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    row: &Row<'_>,
    summary: &Summary,
    t: (f64, f64),
    t0: f64,
    laps_s: &[f64],
    last: bool,
) -> PlotResult {
    let (names, plot) = area.split_horizontally(NAME_W);
    let bold = TextStyle::from((FONT, AXIS).into_font()).color(&row.colour);
    let small = TextStyle::from((FONT, LABEL - 2).into_font()).color(&BLACK);
    names.draw_text(&row.name, &bold, (4, 6))?;
    let Some(envelope) = row.envelope else {
        // Unmapped: the name and why, across the panel, nothing drawn.
        plot.draw_text(&row.what, &small, (60, 6))?;
        return Ok(());
    };
    names.draw_text(&row.what, &small, (4, 32))?;
    let mut chart = ChartBuilder::on(&plot)
        .margin_top(4)
        .margin_right(16)
        .x_label_area_size(if last { TIME_AXIS } else { 0 })
        .y_label_area_size(60)
        .build_cartesian_2d(t.0..t.1, row.y.0..row.y.1)?;
    // The conditions behind everything, clipped to the panel's stretch.
    chart.draw_series(
        summary
            .conditions
            .segments
            .iter()
            .filter(|s| s.end_s - t0 > t.0 && s.start_s - t0 < t.1)
            .map(|s| {
                Rectangle::new(
                    [
                        ((s.start_s - t0).max(t.0), row.y.0),
                        ((s.end_s - t0).min(t.1), row.y.1),
                    ],
                    condition_colour(s.condition).filled(),
                )
            }),
    )?;
    let mut mesh = chart.configure_mesh();
    mesh.light_line_style(WHITE.mix(0.0))
        .bold_line_style(BLACK.mix(0.08))
        .y_labels(4)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style((FONT, LABEL - 2))
        .axis_desc_style((FONT, AXIS));
    if last {
        mesh.x_desc("time from the session start, s");
    }
    mesh.draw()?;
    for lap in laps_s
        .iter()
        .map(|l| l - t0)
        .filter(|l| *l > t.0 && *l < t.1)
    {
        chart.draw_series(DashedLineSeries::new(
            [(lap, row.y.0), (lap, row.y.1)],
            6,
            4,
            BLACK.stroke_width(1),
        ))?;
    }
    // Down to the minimum and up to the maximum in every column: the envelope, so a
    // one-sample spike stays a line to its peak.
    let path: Vec<(f64, f64)> = envelope
        .columns
        .iter()
        .flat_map(|c| [(c.0 - t0, c.1), (c.0 - t0, c.2)])
        .collect();
    chart.draw_series(LineSeries::new(path, row.colour.stroke_width(1)))?;
    Ok(())
}
