//! The scales shared between plots: the velocity range and the histograms' common
//! height.

use shocklog_analysis::histogram::DEFAULT_RANGE_MM_S;
use shocklog_analysis::Summary;

/// The velocity range every histogram shows, mm/s: the analysis's fixed histogram range
/// to the outer bin edge (252.5 for +-250 in bins of 5), the widest over the sessions, so
/// every corner, condition and page has the same axis; the default's without histograms.
pub(crate) fn histogram_range(summaries: &[&Summary]) -> f64 {
    let widest = summaries
        .iter()
        .flat_map(|s| &s.histograms)
        .map(|h| h.histogram.first_centre_mm_s.abs() + h.histogram.bin_mm_s / 2.0)
        .fold(0.0, f64::max);
    if widest > 0.0 {
        widest
    } else {
        DEFAULT_RANGE_MM_S + 2.5
    }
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
