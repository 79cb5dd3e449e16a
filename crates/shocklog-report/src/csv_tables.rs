//! The summary's tables as CSV for spreadsheets (`analyse --tables csv`): the damper
//! velocity histograms, the four-way shares and the effective damping table, written
//! beside `summary.json`. Numbers are written as the summary holds them (the shortest
//! text that reads back to the same value, as in the JSON); an absent figure is an
//! empty cell. Columns: `docs/analysis.md`, "Tables as CSV".

use shocklog_analysis::effective::{ByDirection, DirectionIntervals, Equivalent};
use shocklog_analysis::histogram::Share;
use shocklog_analysis::suggest::Mode;
use shocklog_analysis::verdicts::effective_verdict;
use shocklog_analysis::Summary;
use shocklog_vehicle::Verdict;

/// The files `--tables csv` writes, by name, each with its content.
pub fn tables(summary: &Summary) -> [(&'static str, String); 3] {
    [
        ("histograms.csv", histograms(summary)),
        ("shares.csv", shares(summary)),
        ("damping.csv", damping(summary)),
    ]
}

/// A text cell, quoted where it holds a delimiter, a quote or a line break (RFC 4180).
fn text(cell: &str) -> String {
    if cell.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", cell.replace('"', "\"\""))
    } else {
        cell.to_owned()
    }
}

/// A number as the summary holds it; empty when absent or not finite.
fn number(value: Option<f64>) -> String {
    match value {
        Some(v) if v.is_finite() => v.to_string(),
        _ => String::new(),
    }
}

fn line(out: &mut String, cells: &[String]) {
    out.push_str(&cells.join(","));
    out.push_str("\r\n");
}

/// One row per velocity bin (lower and upper edge, mm/s, compression positive), one
/// column per damper and condition (`FL all`, `FL slalom`, ...): the percent of the
/// condition's time in the bin. Every histogram of a session has the same bins; a bin a
/// histogram lacks is an empty cell.
pub fn histograms(summary: &Summary) -> String {
    let mut out = String::new();
    let mut header = vec!["lower_mm_s".to_owned(), "upper_mm_s".to_owned()];
    header.extend(
        summary
            .histograms
            .iter()
            .map(|h| text(&format!("{} {}", h.damper, h.condition))),
    );
    line(&mut out, &header);
    let Some(first) = summary.histograms.first().map(|h| &h.histogram) else {
        return out;
    };
    let bin = first.bin_mm_s;
    for (k, centre) in first.centres().enumerate() {
        let mut row = vec![
            number(Some(centre - bin / 2.0)),
            number(Some(centre + bin / 2.0)),
        ];
        row.extend(summary.histograms.iter().map(|h| {
            let h = &h.histogram;
            let same_bins = h.bin_mm_s == bin && h.first_centre_mm_s == first.first_centre_mm_s;
            number(same_bins.then(|| h.percent.get(k).copied()).flatten())
        }));
        line(&mut out, &row);
    }
    out
}

/// One row per damper and condition: its time and samples, knee, the four-way shares
/// of time (low-/high-speed bump and rebound, percent, each with its 90 % interval) and
/// the average bump and rebound velocity.
pub fn shares(summary: &Summary) -> String {
    let mut out = String::new();
    let mut header: Vec<String> = ["damper", "condition", "duration_s", "samples", "knee_mm_s"]
        .map(str::to_owned)
        .to_vec();
    for share in [
        "low_speed_bump",
        "high_speed_bump",
        "low_speed_rebound",
        "high_speed_rebound",
    ] {
        for part in ["percent", "low", "high"] {
            header.push(format!("{share}_{part}"));
        }
    }
    header.extend(["mean_bump_mm_s".to_owned(), "mean_rebound_mm_s".to_owned()]);
    line(&mut out, &header);
    for h in &summary.histograms {
        let (histogram, s) = (&h.histogram, &h.histogram.shares);
        let mut row = vec![
            text(&h.damper),
            text(h.condition.as_str()),
            number(Some(histogram.duration_s)),
            histogram.samples.to_string(),
            number(Some(histogram.knee_mm_s)),
        ];
        for share in [
            &s.low_speed_bump,
            &s.high_speed_bump,
            &s.low_speed_rebound,
            &s.high_speed_rebound,
        ] {
            let Share {
                percent, low, high, ..
            } = *share;
            row.extend([percent, low, high].map(|v| number(Some(v))));
        }
        row.push(number(histogram.moments.mean_bump_mm_s));
        row.push(number(histogram.moments.mean_rebound_mm_s));
        line(&mut out, &row);
    }
    out
}

fn verdict_name(verdict: Verdict) -> &'static str {
    match verdict {
        Verdict::Below => "below",
        Verdict::Inside => "inside",
        Verdict::Above => "above",
        Verdict::Unknown => "unknown",
        Verdict::InsufficientData => "insufficient_data",
    }
}

/// One row per axle, mode (ride, roll), direction (compression, rebound, both) and
/// condition: the energy-equivalent damping ratio zeta, its 90 % interval, the target
/// band, the verdict (the headline rule: `insufficient_data` short of the evidence),
/// the coefficient (N*s/m at the wheel in ride, N*m*s/rad in roll) and the samples.
pub fn damping(summary: &Summary) -> String {
    let mut out = String::new();
    line(
        &mut out,
        &[
            "axle",
            "mode",
            "direction",
            "condition",
            "zeta",
            "low",
            "high",
            "band_min",
            "band_max",
            "verdict",
            "coefficient",
            "samples",
        ]
        .map(str::to_owned),
    );
    let band = [
        summary.targets.damping_ratio_min,
        summary.targets.damping_ratio_max,
    ];
    for e in &summary.effective {
        for (axle, modes) in e.axles.iter() {
            let by_mode: [(Mode, &ByDirection, &DirectionIntervals); 2] = [
                (Mode::Ride, &modes.heave, &modes.intervals.heave),
                (Mode::Roll, &modes.roll, &modes.intervals.roll),
            ];
            for (mode, values, intervals) in by_mode {
                type Figure<'a> = (&'a str, Option<Equivalent>, Option<[f64; 2]>);
                let directions: [Figure; 3] = [
                    ("compression", values.compression, intervals.compression),
                    ("rebound", values.rebound, intervals.rebound),
                    ("both", values.both, intervals.both),
                ];
                for (direction, value, interval) in directions {
                    let Some(value) = value else { continue };
                    let verdict = effective_verdict(&value, interval, summary.rate_hz, band);
                    let mut row = vec![
                        axle.as_str().to_owned(),
                        mode.as_str().to_owned(),
                        direction.to_owned(),
                        text(e.condition.as_str()),
                        number(Some(value.zeta)),
                        number(interval.map(|i| i[0])),
                        number(interval.map(|i| i[1])),
                        number(Some(band[0])),
                        number(Some(band[1])),
                        verdict_name(verdict).to_owned(),
                        number(Some(value.coefficient)),
                    ];
                    row.push(value.samples.to_string());
                    line(&mut out, &row);
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_cells_are_quoted_only_when_they_must_be() {
        assert_eq!(text("FL"), "FL");
        assert_eq!(text("a,b"), "\"a,b\"");
        assert_eq!(text("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(number(None), "");
        assert_eq!(number(Some(f64::NAN)), "");
        assert_eq!(number(Some(0.1)), "0.1");
    }
}
