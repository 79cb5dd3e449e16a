//! Issue 15 item 2, the closed loop: for every scenario, with and without heave
//! dampers, the session simulated at the recommended clicks (same seed) re-measures
//! every aimed-at figure within `EXPECTED_ERROR` of its prediction and closer to the
//! band than before. `cargo test -p shocklog-sim closed_loop -- --nocapture` prints the
//! table docs/analysis.md ("Closed loop") gives.

use super::*;
use crate::accuracy::closed_loop;
use shocklog_analysis::suggest::EXPECTED_ERROR;
use shocklog_vehicle::default_vehicle;

#[test]
fn closed_loop_recommendations_hold_when_re_simulated() {
    let vehicle = default_vehicle().unwrap();
    let targets = &vehicle.targets;
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    let mut failures = Vec::new();
    eprintln!(
        "| scenario | heave dampers | axle | figure | before | predicted | re-measured | error |"
    );
    eprintln!("|---|---|---|---|---|---|---|---|");
    for kind in ScenarioKind::ALL {
        for heave in [true, false] {
            let mut settings = SimSettings::new(kind);
            settings.duration_s = 60.0;
            let base = if heave { "" } else { "heave=none" };
            let result = closed_loop(&vehicle, &settings, base).unwrap();
            for f in &result.figures {
                let error = f.remeasured - f.predicted;
                eprintln!(
                    "| {kind:?} | {} | {} | {} | {:.3} | {:.3} | {:.3} | {error:+.3} |",
                    if heave { "yes" } else { "no" },
                    f.axle,
                    f.figure,
                    f.before,
                    f.predicted,
                    f.remeasured,
                );
                if !f.evidenced {
                    continue;
                }
                checked += 1;
                worst = worst.max(error.abs());
                let closer = targets.distance(f.remeasured) <= targets.distance(f.before) + 1e-9
                    || targets.distance(f.remeasured) <= EXPECTED_ERROR;
                if error.abs() > EXPECTED_ERROR || !closer {
                    failures.push(format!(
                        "{kind:?} heave {heave} {} {}: before {:.3}, predicted {:.3}, re-measured {:.3} ({})",
                        f.axle,
                        f.figure,
                        f.before,
                        f.predicted,
                        f.remeasured,
                        result.text.join("; ")
                    ));
                }
            }
        }
    }
    eprintln!("worst |re-measured - predicted| over {checked} aimed-at figures: {worst:.3}");
    assert!(checked >= 20, "{checked}");
    assert!(failures.is_empty(), "{failures:#?}");
}
