//! The report's PNG plots (plotters, bitmap backend, DejaVu Sans embedded in the binary:
//! no system font libraries). Each function draws one file from the `Summary` and the
//! `Traces` only; sizes are for a laptop screen at full width, with fonts large enough
//! to stay legible scaled to a phone. What the plots share is in `style` (font, colours,
//! ticks, canvas) and `scale` (the velocity range, the histograms' common height).

pub(crate) mod bars;
mod damping;
mod dyno;
mod histograms;
mod roll;
mod scale;
mod spectra;
pub(crate) mod style;
mod traces;

pub(crate) use bars::speed_bars;
pub(crate) use damping::damping;
pub(crate) use dyno::dyno;
pub(crate) use histograms::histograms;
pub(crate) use roll::{identification, roll_gradient};
pub(crate) use scale::histogram_scale;
pub(crate) use spectra::spectra;
pub(crate) use style::condition_colour;
pub(crate) use traces::traces;
