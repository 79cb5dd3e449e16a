//! What every plot shares: the embedded font and its sizes, the colours, the axis tick
//! text and the canvas.

use plotters::coord::Shift;
use plotters::prelude::*;
use shocklog_analysis::conditions::Condition;
use std::error::Error;
use std::path::Path;

/// What drawing one plot gives.
pub(crate) type PlotResult = Result<(), Box<dyn Error>>;

/// The font family every plot draws in (the embedded DejaVu Sans).
pub(crate) const FONT: &str = "sans-serif";
/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/LICENSE`).
static DEJAVU_SANS: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");

/// Font size of plot captions, px.
pub(crate) const TITLE: u32 = 26;
/// Font size of tick labels, legends and notes in the panels, px.
pub(crate) const LABEL: u32 = 18;
/// Font size of axis descriptions, px.
pub(crate) const AXIS: u32 = 20;

/// Registers the embedded font once; plotters looks fonts up by family name.
fn register_font() -> Result<(), String> {
    static RESULT: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    RESULT
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU_SANS)
                .map_err(|_| "the embedded DejaVu Sans font could not be read".to_owned())
        })
        .clone()
}

/// Corner and heave damper colours, in the order FL, FR, RL, RR, heave front, heave rear.
pub(crate) const DAMPER_COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];
/// Session A in a comparison (the session itself in a session report).
pub(crate) const SESSION_A: RGBColor = RGBColor(31, 119, 180);
/// Session B in a comparison, and the fitted lines of a session's roll plots.
pub(crate) const SESSION_B: RGBColor = RGBColor(214, 39, 40);
/// The target band and the target roll gradient.
pub(crate) const BAND: RGBColor = RGBColor(60, 170, 90);

/// Background colour of a condition in the trace plots (and the page's legend).
pub(crate) fn condition_colour(condition: Condition) -> RGBColor {
    match condition {
        // Grey, darker than straight's: visible on the white page and apart from it.
        Condition::Standing => RGBColor(200, 200, 200),
        Condition::Straight => RGBColor(225, 225, 225),
        Condition::Braking => RGBColor(250, 200, 200),
        // Left-hand corners a shade lighter than right-hand ones.
        Condition::CornerEntryLeft => RGBColor(254, 232, 195),
        Condition::CornerEntryRight => RGBColor(250, 210, 145),
        Condition::ApexLeft => RGBColor(205, 225, 250),
        Condition::ApexRight => RGBColor(170, 200, 240),
        Condition::CornerExitLeft => RGBColor(215, 242, 215),
        Condition::CornerExitRight => RGBColor(180, 225, 180),
        Condition::Slalom => RGBColor(225, 205, 240),
    }
}

/// The colour of a damper by its name: `FL` .. `RR`; a name ending in `front` is the
/// front heave damper, any other the rear one.
pub(crate) fn damper_colour(name: &str) -> RGBColor {
    let k = match name {
        "FL" => 0,
        "FR" => 1,
        "RL" => 2,
        "RR" => 3,
        n if n.ends_with("front") => 4,
        _ => 5,
    };
    DAMPER_COLOURS[k]
}

/// A colour at 55 % of its brightness: an outline that stays apart from the same colour's
/// translucent fill.
pub(crate) fn darker(c: RGBColor) -> RGBColor {
    let dim = |v: u8| (u16::from(v) * 55 / 100) as u8;
    RGBColor(dim(c.0), dim(c.1), dim(c.2))
}

/// Axis tick text: at most two decimals, no trailing zeros, no `-0`.
pub(crate) fn tick(v: &f64) -> String {
    let text = format!("{v:.2}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".to_owned()
    } else {
        text.to_owned()
    }
}

/// A white canvas of `size` pixels backed by the PNG at `path`, the font registered.
pub(crate) fn canvas(
    path: &Path,
    size: (u32, u32),
) -> Result<DrawingArea<BitMapBackend<'_>, Shift>, Box<dyn Error>> {
    register_font()?;
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE)?;
    Ok(root)
}

/// A legend entry's swatch.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Swatch {
    /// A line of the colour and width, px.
    Line(RGBColor, u32),
    /// A dashed line of the colour.
    Dashed(RGBColor),
    /// A filled box of the colour.
    Fill(RGBColor),
}

/// Height of one row of [`key_row`], px.
pub(crate) const KEY_ROW: i32 = 24;

/// Draws legend entries left to right from `(x, y)` on `area` (a strip outside the data),
/// wrapping at the area's width; returns the rows used.
pub(crate) fn key_row(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    (x, y): (i32, i32),
    entries: &[(Swatch, String)],
) -> Result<i32, Box<dyn Error>> {
    let font = TextStyle::from((FONT, LABEL).into_font()).color(&BLACK);
    let width = area.dim_in_pixel().0 as i32;
    let (mut cx, mut row) = (x, 0);
    for (swatch, text) in entries {
        let text_w = area.estimate_text_size(text, &font)?.0 as i32;
        let entry_w = 28 + text_w + 18;
        if cx > x && cx + entry_w > width {
            (cx, row) = (x, row + 1);
        }
        let cy = y + row * KEY_ROW + 10;
        match *swatch {
            Swatch::Line(c, w) => area.draw(&PathElement::new(
                [(cx, cy), (cx + 22, cy)],
                c.stroke_width(w),
            ))?,
            Swatch::Dashed(c) => {
                for k in 0..3 {
                    let a = cx + k * 8;
                    area.draw(&PathElement::new([(a, cy), (a + 5, cy)], c.stroke_width(2)))?;
                }
            }
            Swatch::Fill(c) => {
                area.draw(&Rectangle::new(
                    [(cx, cy - 7), (cx + 22, cy + 7)],
                    c.filled(),
                ))?;
                area.draw(&Rectangle::new(
                    [(cx, cy - 7), (cx + 22, cy + 7)],
                    BLACK.mix(0.3),
                ))?;
            }
        }
        area.draw_text(text, &font, (cx + 28, cy - 9))?;
        cx += entry_w;
    }
    Ok(row + 1)
}
