//! Issue 15 item 2, the closed loop: for every scenario, with and without heave
//! dampers, the session simulated again at the recommended clicks (same seed: same road,
//! driver and noise) and analysed. `cargo test -p shocklog-sim closed_loop --
//! --nocapture` prints the table docs/analysis.md ("Closed loop") gives.
//!
//! What holds: the first step's re-measured figures lie within `EXPECTED_ERROR` of their
//! prediction; the axle's distance from the band (the search's objective over its aimed-at
//! figures) is smaller re-measured than before wherever it was off; and after iterating
//! the recommendation on the re-simulated session (at most three steps) the last step's
//! re-measured figures lie within 0.05 of its prediction.

use super::*;
use crate::accuracy::{closed_loop, LoopFigure};
use shocklog_analysis::suggest::EXPECTED_ERROR;
use shocklog_vehicle::{default_vehicle, Targets};

/// Per axle, the Euclidean distance of the aimed-at figures from the band, before and
/// re-measured.
fn axle_distances(targets: &Targets, figures: &[LoopFigure]) -> Vec<(&'static str, f64, f64)> {
    let mut out: Vec<(&'static str, f64, f64)> = Vec::new();
    for f in figures.iter().filter(|f| f.evidenced) {
        let (b, r) = (targets.distance(f.before), targets.distance(f.remeasured));
        match out.iter_mut().find(|(axle, _, _)| *axle == f.axle) {
            Some(entry) => {
                entry.1 += b * b;
                entry.2 += r * r;
            }
            None => out.push((f.axle, b * b, r * r)),
        }
    }
    out.into_iter()
        .map(|(axle, b, r)| (axle, b.sqrt(), r.sqrt()))
        .collect()
}

#[test]
fn closed_loop_recommendations_hold_when_re_simulated() {
    let vehicle = default_vehicle().unwrap();
    let targets = &vehicle.targets;
    let (mut first_worst, mut last_worst): (f64, f64) = (0.0, 0.0);
    // Figures predicted only (too little data for a verdict): reported, not held.
    let mut predicted_only_worst: (f64, String) = (0.0, String::new());
    let mut checked = 0;
    let mut failures = Vec::new();
    eprintln!(
        "| scenario | heave dampers | step | axle | figure | before | predicted | re-measured | error |"
    );
    eprintln!("|---|---|---|---|---|---|---|---|---|");
    for kind in ScenarioKind::ALL {
        for heave in [true, false] {
            let mut settings = SimSettings::new(kind);
            settings.duration_s = 60.0;
            let base = if heave { "" } else { "heave=none" };
            let result = closed_loop(&vehicle, &settings, base, 3).unwrap();
            let label = format!("{kind:?} heave {heave}");
            for (k, step) in result.steps.iter().enumerate() {
                for f in step.figures.iter().filter(|f| f.evidenced) {
                    let error = f.remeasured - f.predicted;
                    eprintln!(
                        "| {kind:?} | {} | {} | {} | {} | {:.3} | {:.3} | {:.3} | {error:+.3} |",
                        if heave { "yes" } else { "no" },
                        k + 1,
                        f.axle,
                        f.figure,
                        f.before,
                        f.predicted,
                        f.remeasured,
                    );
                }
            }
            let first = &result.steps[0];
            let last = result.steps.last().unwrap();
            for f in &first.figures {
                let error = (f.remeasured - f.predicted).abs();
                if f.evidenced {
                    checked += 1;
                    first_worst = first_worst.max(error);
                } else if error > predicted_only_worst.0 {
                    predicted_only_worst = (
                        error,
                        format!(
                            "{label} {} {}: predicted {:.3}, re-measured {:.3}",
                            f.axle, f.figure, f.predicted, f.remeasured
                        ),
                    );
                }
            }
            for f in last.figures.iter().filter(|f| f.evidenced) {
                let error = (f.remeasured - f.predicted).abs();
                last_worst = last_worst.max(error);
                if error > 0.05 {
                    failures.push(format!(
                        "{label}: last step {} {} off by {error:.3}",
                        f.axle, f.figure
                    ));
                }
            }
            for (axle, before, after) in axle_distances(targets, &first.figures) {
                // An axle whose recommendation keeps its clicks (nothing nearer) has
                // nothing to re-measure.
                let changed = first
                    .figures
                    .iter()
                    .any(|f| f.axle == axle && f.predicted != f.before);
                if changed && before > 0.0 && after >= before {
                    failures.push(format!(
                        "{label} {axle}: distance from the band {before:.3} -> {after:.3} ({})",
                        first.text.join("; ")
                    ));
                }
            }
        }
    }
    eprintln!(
        "worst |re-measured - predicted| over {checked} aimed-at figures: first step {first_worst:.3}, last step {last_worst:.3}"
    );
    eprintln!(
        "predicted-only figures: worst {:.3} ({})",
        predicted_only_worst.0, predicted_only_worst.1
    );
    assert!(checked >= 20, "{checked}");
    assert!(
        first_worst <= EXPECTED_ERROR,
        "first step {first_worst:.3} > {EXPECTED_ERROR}"
    );
    assert!(failures.is_empty(), "{failures:#?}");
}
