//! Accuracy of the roll identification from motion (issue 14, item 2) against the
//! simulator's truth: per scenario, seed, layout (with and without heave dampers),
//! damper law (the dyno table, or symmetric linear dampers of the table's mean 50 mm/s
//! coefficient at the clicks) and
//! road (flat, the smooth class-A track, the default track (class A) without and with its
//! kerbs) and lateral-acceleration input of the fit (`kinematic`: yaw rate times
//! speed, the analysis's choice where both are logged, with a simulated yaw rate of
//! exactly `a_y / v`; `kinematic-sideslip`: the same with the yaw rate trailing `a_y / v`
//! by the default sideslip lag, as on a car; `accelerometer`: that session with the yaw
//! rate left unmapped), the truth's band-fitted roll zeta and
//! f_n (`modal.*.roll_frequency_response_fit`), the identified figures with their 90 %
//! interval, the status and the error.
//!
//! `cargo run -p shocklog-sim --example accuracy_roll [-- SEEDS]` (default 3 seeds).
//! Columns are tab-separated on stdout; a summary per group at the end.

#[path = "common/analysed.rs"]
mod common;

use shocklog_analysis::identify::FitStatus;
use shocklog_analysis::Summary;
use shocklog_sim::{
    simulate, ClicksOverride, KerbSettings, RoadSettings, ScenarioKind, Session, SimSettings,
    SIDESLIP_LAG_S,
};
use shocklog_vehicle::{default_vehicle, AxleId};
use std::collections::BTreeMap;

/// The session decoded from its own frames and DBC and analysed as `analyse` would;
/// without `kinematic` the yaw rate is left unmapped, so the fit takes the accelerometer.
fn analyse(session: &Session, kinematic: bool) -> Summary {
    let mut log = Vec::new();
    shocklog_sim::write_candump(&session.frames, &mut log).expect("in memory");
    let mut vehicle = session.vehicle.clone();
    if !kinematic {
        if let Some(map) = vehicle.channels.as_mut() {
            map.yaw_rate = None;
        }
    }
    common::analysed(log, &session.dbc, &vehicle)
}

fn main() {
    let seeds: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let paper = default_vehicle().expect("the built-in car");
    println!("scenario\tseed\tlayout\tdampers\troad\tinput\taxle\ttruth_zeta\ttruth_fn_hz\tzeta\tzeta_low\tzeta_high\tfn_hz\tstatus\terror_pct\tcoherence\tband_hz\treason");
    // group -> (identified, within 15 %, not identifiable, worst identified error %)
    let mut groups: BTreeMap<String, (usize, usize, usize, f64)> = BTreeMap::new();
    for scenario in [ScenarioKind::Slalom, ScenarioKind::Autocross] {
        for seed in 1..=seeds {
            for (layout, clicks) in [
                ("heave", ClicksOverride::default()),
                (
                    "no-heave",
                    ClicksOverride::parse("corner=5/6,heave=none").expect("a valid spec"),
                ),
            ] {
                let fitted = clicks.apply(&paper).expect("valid clicks");
                let linear = common::linear_vehicle(&fitted);
                for (dampers, vehicle) in [("dyno", &fitted), ("linear", &linear)] {
                    for (road, road_settings) in [
                        ("flat", RoadSettings::FLAT),
                        ("smooth", RoadSettings::SMOOTH_TRACK),
                        (
                            "track-no-kerbs",
                            RoadSettings {
                                kerbs: KerbSettings::NONE,
                                ..RoadSettings::TRACK
                            },
                        ),
                        ("track", RoadSettings::TRACK),
                    ] {
                        for (input, lag_s) in [
                            ("kinematic", 0.0),
                            ("kinematic-sideslip", SIDESLIP_LAG_S),
                            ("accelerometer", SIDESLIP_LAG_S),
                        ] {
                            let mut settings = SimSettings::new(scenario);
                            settings.seed = seed;
                            settings.road = road_settings;
                            settings.sideslip_lag_s = lag_s;
                            let session = simulate(vehicle, &settings).expect("simulates");
                            let summary = analyse(&session, input != "accelerometer");
                            for id in [AxleId::Front, AxleId::Rear] {
                                let truth =
                                    session.truth.modal[id].modes.roll_frequency_response_fit;
                                let fit = &summary.identification[id];
                                let error = fit.zeta.map(|z| 100.0 * (z / truth.zeta - 1.0));
                                let f = |v: Option<f64>| {
                                    v.map_or("-".to_owned(), |v| format!("{v:.3}"))
                                };
                                println!(
                                "{}\t{seed}\t{layout}\t{dampers}\t{road}\t{input}\t{}\t{:.3}\t{:.2}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}",
                                format!("{scenario:?}").to_lowercase(),
                                id.as_str(),
                                truth.zeta,
                                truth.natural_frequency_hz,
                                f(fit.zeta),
                                f(fit.interval.map(|i| i[0])),
                                f(fit.interval.map(|i| i[1])),
                                match (fit.natural_frequency_hz, fit.natural_frequency_interval_hz) {
                                    (Some(v), Some([lo, hi])) => format!("{v:.2} [{lo:.2}-{hi:.2}]"),
                                    (v, _) => f(v),
                                },
                                if fit.status == FitStatus::Identified { "identified" } else { "not identifiable" },
                                error.map_or("-".to_owned(), |e| format!("{e:+.1}")),
                                f(fit.coherence),
                                fit.band_hz.map_or("-".to_owned(), |b| format!("{:.2}-{:.2}", b[0], b[1])),
                                fit.reason.as_deref().unwrap_or("-"),
                            );
                                let g = groups
                                    .entry(format!(
                                        "{}\t{layout}\t{dampers}\t{road}\t{input}",
                                        format!("{scenario:?}").to_lowercase()
                                    ))
                                    .or_default();
                                if fit.status == FitStatus::Identified {
                                    g.0 += 1;
                                    let e = error.unwrap_or(f64::INFINITY).abs();
                                    if e <= 15.0 {
                                        g.1 += 1;
                                    }
                                    g.3 = g.3.max(e);
                                } else {
                                    g.2 += 1;
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    println!();
    println!("scenario\tlayout\tdampers\troad\tinput\tidentified\twithin_15pct\tnot_identifiable\tworst_identified_error_pct");
    for (group, (identified, within, not, worst)) in groups {
        println!("{group}\t{identified}\t{within}\t{not}\t{worst:.1}");
    }
}
