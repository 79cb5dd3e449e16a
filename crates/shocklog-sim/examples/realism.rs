//! How hard the simulated car is: the true damper velocity distribution per scenario,
//! pot rate and corner, from the integrator state (issue 14 item 6).
//!
//! ```sh
//! cargo run -p shocklog-sim --example realism            # the default track
//! cargo run -p shocklog-sim --example realism -- smooth  # or track, rough
//! ```
//!
//! Prints one row per scenario, pot rate and corner: rms, p95, p99.9 and max of `|v|`
//! (mm/s), the share of samples above 50 and 100 mm/s (%), and the share of time the tyre
//! was off the road (%). A real Formula Student car shows an rms of 25-50 mm/s at 500 Hz
//! and kerb strikes past 150 mm/s.

use shocklog_sim::{true_damper_velocities, RoadSettings, ScenarioKind, SimSettings};

/// Distribution figures of one corner's damper velocity, mm/s and %.
struct Figures {
    rms: f64,
    p95: f64,
    p999: f64,
    max: f64,
    above_50_pct: f64,
    above_100_pct: f64,
}

/// Nearest-rank percentile of sorted values, `q` in 0..1.
fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

fn figures(velocities_m_s: &[f64]) -> Figures {
    let mut speeds: Vec<f64> = velocities_m_s.iter().map(|v| v.abs() * 1000.0).collect();
    speeds.sort_by(f64::total_cmp);
    let n = speeds.len().max(1) as f64;
    let share = |limit: f64| 100.0 * speeds.iter().filter(|&&s| s > limit).count() as f64 / n;
    Figures {
        rms: (speeds.iter().map(|s| s * s).sum::<f64>() / n).sqrt(),
        p95: percentile(&speeds, 0.95),
        p999: percentile(&speeds, 0.999),
        max: speeds.last().copied().unwrap_or(f64::NAN),
        above_50_pct: share(50.0),
        above_100_pct: share(100.0),
    }
}

fn main() {
    let road = match std::env::args().nth(1).as_deref() {
        None | Some("track") => RoadSettings::TRACK,
        Some("smooth") => RoadSettings::SMOOTH_TRACK,
        Some("rough") => RoadSettings::ROUGH_TRACK,
        Some(other) => {
            eprintln!("error: unknown road `{other}`; choose `smooth`, `track` or `rough`");
            std::process::exit(2);
        }
    };
    let vehicle = match shocklog_vehicle::default_vehicle() {
        Ok(vehicle) => vehicle,
        Err(e) => {
            eprintln!("error: the built-in vehicle: {e}");
            std::process::exit(1);
        }
    };
    println!("road: {road:?}");
    println!(
        "{:<10} {:>6} {:<3} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}",
        "scenario", "pot_hz", "cnr", "rms", "p95", "p99.9", "max", ">50%", ">100%", "air%"
    );
    for scenario in [
        ScenarioKind::Slalom,
        ScenarioKind::Corner,
        ScenarioKind::Autocross,
    ] {
        for rate in [200.0, 500.0, 1000.0] {
            let mut settings = SimSettings::new(scenario);
            settings.pot_rate_hz = rate;
            settings.road = road;
            let truth = match true_damper_velocities(&vehicle, &settings) {
                Ok(truth) => truth,
                Err(e) => {
                    eprintln!("error: {scenario:?} at {rate} Hz: {e}");
                    std::process::exit(1);
                }
            };
            for (corner, velocities) in truth.corners_m_s.iter() {
                let f = figures(velocities);
                println!(
                    "{:<10} {:>6} {:<3} {:>7.1} {:>7.1} {:>7.1} {:>7.1} {:>7.2} {:>7.2} {:>7.2}",
                    format!("{scenario:?}").to_lowercase(),
                    rate,
                    corner.as_str(),
                    f.rms,
                    f.p95,
                    f.p999,
                    f.max,
                    f.above_50_pct,
                    f.above_100_pct,
                    100.0 * truth.airborne_share[corner],
                );
            }
        }
    }
}
