//! The scales shared between plots: the velocity range and the histograms' common
//! height.

use shocklog_analysis::Summary;

/// The velocity range the histograms and dyno plots show: the widest measured bin with
/// any time in it over the sessions, rounded up to 50 mm/s, at least `at_least`.
pub(crate) fn velocity_range(summaries: &[&Summary], at_least: f64) -> f64 {
    let widest = summaries
        .iter()
        .flat_map(|s| &s.histograms)
        .flat_map(|h| {
            let half = h.histogram.bin_mm_s / 2.0;
            let full = h.histogram.first_centre_mm_s.abs() + half;
            let out_of_range =
                h.histogram.below_range_percent + h.histogram.above_range_percent > 0.0;
            let used = h
                .histogram
                .centres()
                .zip(&h.histogram.percent)
                .filter(|(_, p)| **p > 0.0)
                .map(move |(c, _)| c.abs() + half)
                .fold(0.0, f64::max);
            [if out_of_range { full } else { used }]
        })
        .fold(at_least, f64::max);
    (widest / 50.0).ceil() * 50.0
}

/// The highest bin over every damper and condition: one scale for all histogram plots.
pub(crate) fn histogram_scale(summaries: &[&Summary]) -> f64 {
    summaries
        .iter()
        .flat_map(|s| &s.histograms)
        .flat_map(|h| h.histogram.percent.iter().copied())
        .fold(1.0, f64::max)
        * 1.1
}
