//! Laps on a simulated session (issue 16, item 5): a beacon channel added to its log,
//! the laps it times, the figures of the laps analysed and each lap's own.

use super::*;
use shocklog_analysis::laps::LapSelection;
use shocklog_analysis::{analyse_table, SessionInfo, Settings, Summary};
use shocklog_ingest::SignalData;
use shocklog_vehicle::channels::{Calibration, Channel, Zero};
use shocklog_vehicle::default_vehicle;

/// Beacon pulses (0.1 s of 1 at 10 Hz) at these seconds from the log's start.
const CROSSINGS_S: [f64; 4] = [12.5, 27.5, 42.5, 57.5];

/// A 70 s autocross session, its log read back with a `LAP.beacon` signal added and
/// mapped, analysed with `laps` settings.
fn analysed(laps: shocklog_analysis::laps::LapSettings) -> Result<Summary, String> {
    let mut settings = SimSettings::new(ScenarioKind::Autocross);
    settings.duration_s = 70.0;
    let session = simulate(&default_vehicle().unwrap(), &settings).unwrap();
    let mut ingest = crate::tests_velocity::read_back(&session);
    let (start_ns, end_ns) = ingest.table.span_ns().unwrap();
    let mut beacon = SignalData::new("LAP.beacon", "");
    let mut t = start_ns;
    while t <= end_ns {
        let s = (t - start_ns) as f64 * 1e-9;
        let on = CROSSINGS_S.iter().any(|c| s >= *c && s < c + 0.1);
        beacon.push(t, if on { 1.0 } else { 0.0 });
        t += 100_000_000;
    }
    ingest.table.signals.push(beacon);
    let mut vehicle = session.vehicle.clone();
    vehicle.channels.as_mut().unwrap().lap_beacon = Some(Channel {
        signal: "LAP.beacon".into(),
        calibration: Calibration::Linear {
            gain: 1.0,
            offset: 0.0,
        },
        zero: Zero::None,
    });
    let mut analysis = Settings::for_vehicle(&vehicle);
    analysis.laps = laps;
    let info = SessionInfo {
        name: "laps",
        ingest: &ingest.stats,
        log_info: &ingest.info,
        clicks_source: "the vehicle file",
    };
    analyse_table(ingest.table, &vehicle, &analysis, &info)
        .map(|a| a.summary)
        .map_err(|e| e.to_string())
}

fn ride_compression(summary: &Summary) -> f64 {
    summary.effective[0]
        .axles
        .front
        .heave
        .compression
        .as_ref()
        .unwrap()
        .zeta
}

#[test]
fn a_beacon_times_the_laps_and_all_is_of_the_timed_ones() {
    let summary = analysed(Default::default()).unwrap();
    let timing = summary.lap_timing.as_ref().expect("laps timed");
    assert_eq!(timing.source, "beacon channel");
    assert_eq!(timing.crossings, 4);
    assert_eq!(timing.analysed, vec![2, 3, 4]);
    let flags: Vec<(u32, bool, bool)> = summary
        .laps
        .iter()
        .map(|l| (l.lap.number, l.lap.out_lap, l.lap.in_lap))
        .collect();
    assert_eq!(
        flags,
        vec![
            (1, true, false),
            (2, false, false),
            (3, false, false),
            (4, false, false),
            (5, false, true)
        ]
    );
    for lap in &summary.laps[1..4] {
        assert!((lap.lap.time_s - 15.0).abs() < 0.011, "{:?}", lap.lap);
        assert!(lap.analysed);
        let axles = lap.axles.expect("a 15 s lap is analysed");
        assert!(axles
            .front
            .ride_compression
            .is_some_and(|z| z > 0.1 && z < 2.0));
        assert_eq!(
            lap.shares.len(),
            4 + summary
                .histograms
                .iter()
                .filter(|h| h.damper.starts_with("heave")
                    && h.condition == shocklog_analysis::ConditionKey::All)
                .count()
        );
        let shares = &lap.shares[0];
        let total = shares.low_speed_bump
            + shares.high_speed_bump
            + shares.low_speed_rebound
            + shares.high_speed_rebound;
        assert!((total - 100.0).abs() < 0.5, "{shares:?}");
    }
    // `all` is the three timed laps: 45 s, the 12 s standstill of the out-lap left out.
    assert!(
        (summary.duration_s - 45.0).abs() < 0.02,
        "{}",
        summary.duration_s
    );
    assert_eq!(timing.fastest.map(|n| (2..=4).contains(&n)), Some(true));
}

#[test]
fn a_selection_is_analysed_as_its_laps_and_a_missing_lap_is_named() {
    let lap_3 = analysed(shocklog_analysis::laps::LapSettings {
        selection: Some("3".parse::<LapSelection>().unwrap()),
        ..Default::default()
    })
    .unwrap();
    assert!((lap_3.duration_s - 15.0).abs() < 0.02);
    // The whole session's lap 3 figures are those of `--laps 3`.
    let whole = analysed(Default::default()).unwrap();
    let own = whole.laps[2].axles.unwrap().front.ride_compression.unwrap();
    assert!(
        (own - ride_compression(&lap_3)).abs() < 1e-12,
        "{own} vs {}",
        ride_compression(&lap_3)
    );
    // Out- and in-laps included: the whole session, as without laps.
    let everything = analysed(shocklog_analysis::laps::LapSettings {
        include_out_in: true,
        ..Default::default()
    })
    .unwrap();
    assert_eq!(everything.lap_timing.unwrap().analysed, vec![1, 2, 3, 4, 5]);
    assert!(everything.duration_s > 69.0, "{}", everything.duration_s);
    let error = analysed(shocklog_analysis::laps::LapSettings {
        selection: Some("4-9".parse::<LapSelection>().unwrap()),
        ..Default::default()
    })
    .unwrap_err();
    assert!(
        error.contains("5 laps") && error.contains("no lap 6, 7, 8, 9"),
        "{error}"
    );
}
