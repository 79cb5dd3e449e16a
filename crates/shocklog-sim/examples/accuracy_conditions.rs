//! Condition accuracy against the simulator's truth: several seeds of each scenario
//! (endurance shortened to 5 minutes), analysed with every channel the simulator logs,
//! with the IMU (accelerometer and yaw-rate gyro) and pots only, and with the
//! accelerometer and pots only. Prints per scenario the overall time agreement and,
//! per true condition, the share of its time labelled right and where the rest went.
//!
//! Also prints, per scenario with braking, where the detected braking begins and ends
//! against the truth's (each true braking segment against the detected one overlapping
//! it most): median and 10th-90th percentiles, s.
//!
//! `cargo run -p shocklog-sim --example accuracy_conditions [scenario...]` (every
//! scenario without one).

use shocklog_analysis::conditions::Condition;
use shocklog_sim::accuracy::{self, Agreement, DriverChannels};
use shocklog_sim::{simulate, ScenarioKind, SimSettings};

const SEEDS: [u64; 3] = [1, 2, 3];

fn main() {
    let vehicle = shocklog_vehicle::default_vehicle().expect("the default vehicle");
    let only: Vec<String> = std::env::args().skip(1).collect();
    for driver in [
        DriverChannels::All,
        DriverChannels::ImuOnly,
        DriverChannels::AccelerometerOnly,
    ] {
        println!("## channels: {driver:?}");
        let mut total = Agreement::default();
        for scenario in [
            ScenarioKind::Slalom,
            ScenarioKind::Corner,
            ScenarioKind::Autocross,
            ScenarioKind::Endurance,
        ] {
            if !only.is_empty() && !only.iter().any(|o| *o == scenario.to_string()) {
                continue;
            }
            let mut sum = Agreement::default();
            let mut noise = Vec::new();
            let mut braking = Vec::new();
            for seed in SEEDS {
                let mut settings = SimSettings::new(scenario);
                settings.seed = seed;
                if scenario == ScenarioKind::Endurance {
                    settings.duration_s = 300.0;
                }
                let session = simulate(&vehicle, &settings).expect("simulated");
                let summary = accuracy::analyse(&session, driver).expect("analysed");
                let a = accuracy::agreement(&session, &summary);
                println!(
                    "{scenario} seed {seed}: {:.1} % (a_y rate noise {:.2} g/s rms)",
                    100.0 * a.overall(),
                    accuracy::lateral_rate_noise_g_per_s(&session)
                );
                noise.push(accuracy::lateral_rate_noise_g_per_s(&session));
                sum.add(&a);
                braking.extend(braking_errors(&session, &summary));
            }
            println!(
                "{scenario}, seeds {SEEDS:?}: {:.1} %",
                100.0 * sum.overall()
            );
            if !braking.is_empty() {
                let (starts, ends): (Vec<f64>, Vec<f64>) = braking.into_iter().unzip();
                println!(
                    "braking, {} segments: start {}, end {} (detected - truth, s: median [p10, p90])",
                    ends.len(),
                    spread(starts),
                    spread(ends)
                );
            }
            table(&sum);
            total.add(&sum);
        }
        println!("all scenarios: {:.1} %", 100.0 * total.overall());
        table(&total);
        println!();
    }
}

fn table(a: &Agreement) {
    println!(
        "| {:<18} | {:>8} | {:>7} | confused with (share of the truth's time) |",
        "truth", "time s", "right %"
    );
    println!("|{:-<20}|{:->10}|{:->9}|{:-<44}|", "", "", "", "");
    for condition in Condition::ALL {
        let Some((time, found)) = a.by_truth.get(&condition) else {
            continue;
        };
        let mut others: Vec<(f64, String)> = found
            .iter()
            .filter(|(label, _)| **label != Some(condition))
            .map(|(label, s)| (*s, label.map_or("unlabelled", |l| l.as_str()).to_owned()))
            .filter(|(s, _)| *s / time >= 0.005)
            .collect();
        others.sort_by(|x, y| y.0.total_cmp(&x.0));
        let text: Vec<String> = others
            .iter()
            .map(|(s, name)| format!("{name} {:.1} %", 100.0 * s / time))
            .collect();
        println!(
            "| {:<18} | {:>8.1} | {:>7.1} | {} |",
            condition.as_str(),
            time,
            100.0 * a.of(condition).unwrap_or(0.0),
            text.join(", ")
        );
    }
}

/// Each true braking segment's detected start and end less the truth's, s, from the
/// detected braking segment overlapping it most (none found: left out).
fn braking_errors(
    session: &shocklog_sim::Session,
    summary: &shocklog_analysis::Summary,
) -> Vec<(f64, f64)> {
    let found: Vec<_> = summary
        .conditions
        .segments
        .iter()
        .filter(|s| s.condition == Condition::Braking)
        .collect();
    session
        .truth
        .segments
        .iter()
        .filter(|s| s.condition == Condition::Braking)
        .filter_map(|truth| {
            let overlap = |f: &&&shocklog_analysis::summary::SegmentOut| {
                f.end_s.min(truth.end_s) - f.start_s.max(truth.start_s)
            };
            let best = found
                .iter()
                .filter(|f| overlap(f) > 0.0)
                .max_by(|a, b| overlap(a).total_cmp(&overlap(b)))?;
            Some((best.start_s - truth.start_s, best.end_s - truth.end_s))
        })
        .collect()
}

/// `median [p10, p90]` of `values`.
fn spread(mut values: Vec<f64>) -> String {
    values.sort_by(f64::total_cmp);
    let at = |q: f64| values[((values.len() - 1) as f64 * q).round() as usize];
    format!("{:+.3} [{:+.3}, {:+.3}]", at(0.5), at(0.1), at(0.9))
}
