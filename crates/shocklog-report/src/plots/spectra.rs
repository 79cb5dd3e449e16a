//! `spectra.png`: the power spectral densities of the body's heave, roll and pitch and of
//! each wheel's travel on log axes, with the ride, identified roll and wheel-hop
//! frequencies marked, and the body/wheel transmissibility per axle.

use super::style::{canvas, damper_colour, tick, PlotResult, AXIS, BAND, FONT, LABEL, TITLE};
use plotters::coord::Shift;
use plotters::prelude::*;
use shocklog_analysis::spectra::{
    FrequencyMark, MarkKind, Psd, Spectra, SpectrumOf, MAX_SHOWN_HZ, MIN_SHOWN_HZ,
};
use shocklog_analysis::traces::Traces;
use shocklog_vehicle::{AxleId, CornerId};
use std::path::Path;

/// Height of a row of spectrum panels, px.
const ROW: u32 = 380;
/// Height of the transmissibility row with curves, and without (a note), px.
const TRANSMISSIBILITY_ROW: u32 = 330;
const NOTE_ROW: u32 = 150;
/// Height of the legend line, px.
const LEGEND: u32 = 40;
/// Decades of density shown below a panel's highest.
const DECADES: f64 = 6.0;

/// The colour of a mark's kind.
fn mark_colour(kind: MarkKind) -> RGBColor {
    match kind {
        MarkKind::Ride => BAND,
        MarkKind::RollIdentified => RGBColor(148, 103, 189),
        MarkKind::WheelHop => RGBColor(90, 90, 90),
    }
}

/// `ride F 5.0`: a mark's label.
fn mark_label(mark: &FrequencyMark) -> String {
    let kind = match mark.kind {
        MarkKind::Ride => "ride",
        MarkKind::RollIdentified => "roll",
        MarkKind::WheelHop => "hop",
    };
    let axle = match mark.axle {
        AxleId::Front => "F",
        AxleId::Rear => "R",
    };
    format!("{kind} {axle} {:.1}", mark.hz)
}

/// Density axis text: `1e-3`.
fn decade(v: &f64) -> String {
    format!("{v:.0e}")
}

/// The colour of a spectrum's curve: the wheel's damper colour, else one per body mode.
fn curve_colour(of: SpectrumOf) -> RGBColor {
    match of {
        SpectrumOf::Wheel(c) => damper_colour(c.as_str()),
        SpectrumOf::BodyHeave => RGBColor(31, 119, 180),
        SpectrumOf::BodyRoll => RGBColor(214, 39, 40),
        SpectrumOf::BodyPitch => RGBColor(44, 160, 44),
    }
}

/// The `(Hz, density)` points of a spectrum inside the shown band with a positive density.
pub(crate) fn shown_points(spectra: &Spectra, psd: &Psd) -> Vec<(f64, f64)> {
    spectra
        .frequency_hz
        .iter()
        .zip(&psd.density)
        .filter(|(f, p)| (MIN_SHOWN_HZ..=MAX_SHOWN_HZ).contains(*f) && **p > 0.0)
        .map(|(f, p)| (*f, *p))
        .collect()
}

/// A chart over the shown band (log Hz) and `y` (log), its mesh drawn.
fn log_log_chart<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    title: &str,
    (y_lo, y_hi): (f64, f64),
    y_desc: &str,
    y_text: &dyn Fn(&f64) -> String,
) -> Result<LogLogChart<'a, 'b>, Box<dyn std::error::Error>> {
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, TITLE - 4))
        .margin(8)
        .x_label_area_size(44)
        .y_label_area_size(72)
        .build_cartesian_2d(
            (MIN_SHOWN_HZ..MAX_SHOWN_HZ).log_scale(),
            (y_lo..y_hi).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_label_formatter(&tick)
        .y_label_formatter(y_text)
        .x_desc("Hz")
        .y_desc(y_desc)
        .label_style((FONT, LABEL))
        .axis_desc_style((FONT, AXIS))
        .draw()?;
    Ok(chart)
}

/// A chart with log axes both ways.
type LogLogChart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<LogCoord<f64>, LogCoord<f64>>>;

/// One log-log panel of `curves` with the marks of `axles`.
fn psd_panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    title: &str,
    unit: &str,
    spectra: &Spectra,
    curves: &[&Psd],
    axles: &[AxleId],
) -> PlotResult {
    let lines: Vec<(SpectrumOf, Vec<(f64, f64)>)> = curves
        .iter()
        .map(|p| (p.of, shown_points(spectra, p)))
        .collect();
    let high = lines
        .iter()
        .flat_map(|(_, l)| l.iter().map(|p| p.1))
        .fold(0.0f64, f64::max);
    if high <= 0.0 {
        let style = TextStyle::from((FONT, LABEL).into_font()).color(&BLACK);
        area.draw_text(&format!("{title}: no spectrum"), &style, (40, 60))?;
        return Ok(());
    }
    let (y_lo, y_hi) = (high * 10f64.powf(-DECADES), high * 3.0);
    let y_desc = format!("{unit}\u{b2}/Hz");
    let mut chart = log_log_chart(area, title, (y_lo, y_hi), &y_desc, &decade)?;
    let marks: Vec<&FrequencyMark> = spectra
        .marks
        .iter()
        .filter(|m| axles.contains(&m.axle) && (MIN_SHOWN_HZ..=MAX_SHOWN_HZ).contains(&m.hz))
        .collect();
    for (k, mark) in marks.iter().enumerate() {
        let colour = mark_colour(mark.kind);
        chart.draw_series(LineSeries::new(
            [(mark.hz, y_lo), (mark.hz, y_hi)],
            colour.stroke_width(if mark.axle == AxleId::Front { 2 } else { 1 }),
        ))?;
        // Staggered down the panel so that neighbouring marks' labels stay apart.
        let y = y_hi * 10f64.powf(-0.45 * (k % 6) as f64 - 0.2);
        chart.draw_series(std::iter::once(Text::new(
            mark_label(mark),
            (mark.hz * 1.03, y),
            (FONT, LABEL - 4).into_font().color(&colour),
        )))?;
    }
    for (of, points) in lines {
        let colour = curve_colour(of);
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(2)))?
            .label(of.name())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(3)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .label_font((FONT, LABEL))
        .draw()?;
    Ok(())
}

/// The transmissibility row: one panel per axle, or why there is none.
fn transmissibility_row(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    spectra: &Spectra,
) -> PlotResult {
    let panels = area.split_evenly((1, 2));
    for (axle, panel) in AxleId::BOTH.iter().zip(&panels) {
        let title = format!("{axle} transmissibility, body over wheel");
        let Some(t) = spectra.transmissibility.iter().find(|t| t.axle == *axle) else {
            let style = TextStyle::from((FONT, LABEL).into_font()).color(&BLACK);
            panel.draw_text(&title, &style, (20, 20))?;
            let reason = spectra
                .transmissibility_reason
                .as_deref()
                .unwrap_or("not measured");
            for (k, line) in wrap(&format!("not measured: {reason}"), 60)
                .iter()
                .enumerate()
            {
                panel.draw_text(line, &style, (20, 50 + 24 * k as i32))?;
            }
            continue;
        };
        let points: Vec<(f64, f64)> = spectra
            .frequency_hz
            .iter()
            .zip(&t.gain)
            .filter(|(f, g)| (MIN_SHOWN_HZ..=MAX_SHOWN_HZ).contains(*f) && **g > 0.0)
            .map(|(f, g)| (*f, *g))
            .collect();
        let high = points.iter().map(|p| p.1).fold(1.0f64, f64::max) * 2.0;
        let low = points
            .iter()
            .map(|p| p.1)
            .fold(high, f64::min)
            .max(high * 1e-4);
        let mut chart = log_log_chart(panel, &title, (low, high), "|H1|", &tick)?;
        chart.draw_series(LineSeries::new(points, BLACK.stroke_width(2)))?;
    }
    Ok(())
}

/// `text` in lines of at most about `width` characters, broken at spaces.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split_whitespace() {
        match lines.last_mut() {
            Some(line) if line.len() + 1 + word.len() <= width => {
                line.push(' ');
                line.push_str(word);
            }
            _ => lines.push(word.to_owned()),
        }
    }
    lines
}

/// Draws `spectra.png` from the traces' spectra.
pub(crate) fn spectra(path: &Path, traces: &Traces) -> PlotResult {
    let s = &traces.spectra;
    let last_row = if s.transmissibility.is_empty() {
        NOTE_ROW
    } else {
        TRANSMISSIBILITY_ROW
    };
    let height = 2 * ROW + last_row + LEGEND;
    let root = canvas(path, (1200, height))?;
    let (plots, legend) = root.split_vertically(height - LEGEND);
    let (psds, last) = plots.split_vertically(2 * ROW);
    let style = TextStyle::from((FONT, LABEL).into_font()).color(&BLACK);
    if let Some(reason) = &s.reason {
        psds.draw_text(&format!("no spectra: {reason}"), &style, (40, 60))?;
    } else {
        let panels = psds.split_evenly((2, 2));
        let find = |of: SpectrumOf| s.all().find(|p| p.of == of);
        let heave: Vec<&Psd> = find(SpectrumOf::BodyHeave).into_iter().collect();
        let angles: Vec<&Psd> = [SpectrumOf::BodyRoll, SpectrumOf::BodyPitch]
            .into_iter()
            .filter_map(find)
            .collect();
        psd_panel(&panels[0], "body heave", "mm", s, &heave, &AxleId::BOTH)?;
        psd_panel(
            &panels[1],
            "body roll and pitch",
            "deg",
            s,
            &angles,
            &AxleId::BOTH,
        )?;
        for (axle, panel) in AxleId::BOTH.iter().zip(&panels[2..]) {
            let wheels: Vec<&Psd> = CornerId::of_axle(*axle)
                .into_iter()
                .filter_map(|c| find(SpectrumOf::Wheel(c)))
                .collect();
            psd_panel(
                panel,
                &format!("{axle} wheel travel"),
                "mm",
                s,
                &wheels,
                &[*axle],
            )?;
        }
    }
    transmissibility_row(&last, s)?;
    legend.draw_text(
        &format!(
            "Welch, Hann, 50 % overlap: {} samples at {:.0} Hz ({:.2} Hz bins)",
            s.segment_samples,
            s.rate_hz,
            s.resolution_hz()
        ),
        &style,
        (10, 10),
    )?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_reasons_wrap_at_spaces() {
        assert_eq!(
            wrap("the pots measure each wheel", 12),
            vec!["the pots", "measure each", "wheel"]
        );
        assert!(wrap("", 10).is_empty());
    }
}
