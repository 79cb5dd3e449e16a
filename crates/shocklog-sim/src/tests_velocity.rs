//! Damper velocity from the pots against the truth's true damper velocity (issue 14,
//! item 1), and the truth's frame counts against what a reader finds (item 4): sessions
//! decoded from their candump bytes with the DBC, as `shocklog analyse` reads them.

use super::*;
use shocklog_analysis::signals::{self, Channels, VelocityFilter};
use shocklog_ingest::dbc::Dbc;
use shocklog_ingest::{read_from, LogFormat, ReadOptions};
use shocklog_vehicle::{default_vehicle, CornerId};

/// An autocross session at `pot_rate_hz` with `pot_noise_mm` on the pots, on the
/// realistic track (kerbs, class-A tarmac: where a filter's bias is worst).
fn session(pot_rate_hz: f64, pot_noise_mm: f64, drop_rate: f64, duration_s: f64) -> Session {
    let mut settings = SimSettings::new(ScenarioKind::Autocross);
    settings.duration_s = duration_s;
    settings.pot_rate_hz = pot_rate_hz;
    settings.pot_noise_mm_rms = pot_noise_mm;
    settings.drop_rate = drop_rate;
    simulate(&default_vehicle().unwrap(), &settings).unwrap()
}

/// The session's log read back with its DBC.
pub(crate) fn read_back(session: &Session) -> shocklog_ingest::Ingest {
    let mut log = Vec::new();
    write_candump(&session.frames, &mut log).unwrap();
    let dbc = Dbc::from_bytes(session.dbc.as_bytes(), "sim.dbc").unwrap();
    let options = ReadOptions {
        dbc: Some(&dbc),
        ..Default::default()
    };
    read_from(log.as_slice(), LogFormat::CandumpLog, &options, None).unwrap()
}

/// The analysis channels of a session with `filter`.
fn channels(session: &Session, filter: VelocityFilter) -> Channels {
    let mut settings = shocklog_analysis::Settings::for_vehicle(&session.vehicle);
    settings.velocity_filter = filter;
    signals::build(read_back(session).table, &session.vehicle, &settings)
        .unwrap()
        .channels
}

/// RMS and percent above 50 mm/s of the finite velocities.
fn rms_and_share(v: &[f64]) -> (f64, f64) {
    rms_and_share_above(v, 50.0)
}

/// RMS and percent above `knee_mm_s` of the finite velocities.
fn rms_and_share_above(v: &[f64], knee_mm_s: f64) -> (f64, f64) {
    let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let n = finite.len() as f64;
    let rms = (finite.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
    let above = 100.0 * finite.iter().filter(|x| x.abs() > knee_mm_s).count() as f64 / n;
    (rms, above)
}

/// Per corner: (rms bias, share-above-50 bias, share-above-100 bias), relative.
fn biases(session: &Session, filter: VelocityFilter) -> Vec<(CornerId, f64, f64, f64)> {
    let ch = channels(session, filter);
    let truth = &session.truth.damper_velocity["all"];
    // The truth's `all` leaves out the standstill the session starts with.
    let standing_s: f64 = session
        .truth
        .segments
        .iter()
        .filter(|s| s.condition == crate::scenario::Condition::Standing)
        .map(|s| s.end_s - s.start_s)
        .sum();
    let skip = (standing_s * ch.rate_hz).round() as usize;
    CornerId::ALL
        .into_iter()
        .map(|c| {
            let v = &ch.corners[c].damper_velocity_mm_s[skip..];
            let (rms, share) = rms_and_share(v);
            let (_, share_100) = rms_and_share_above(v, 100.0);
            let t = &truth.corners[c];
            (
                c,
                rms / t.rms_mm_s - 1.0,
                share / t.percent_above_50_mm_s - 1.0,
                share_100 / t.percent_above_100_mm_s - 1.0,
            )
        })
        .collect()
}

#[test]
fn the_default_velocity_is_within_2_percent_rms_and_5_percent_share_at_every_rate() {
    // The shares above 50 mm/s and above 100 mm/s (the default knee, the damper's
    // highest tabulated velocity); 5 % for both: the 2-3 % of samples above 100 mm/s
    // scatter no more over 120 s than the 7 % above 50 mm/s do (measured worst -1.1 %).
    for (rate, noise) in [(200.0, 0.02), (500.0, 0.02), (2000.0, 0.02), (1000.0, 0.0)] {
        let s = session(rate, noise, 0.0, 120.0);
        let truth = &s.truth.damper_velocity["all"].corners[CornerId::Fl];
        assert!(
            truth.rms_mm_s > 25.0
                && truth.percent_above_50_mm_s > 2.0
                && truth.percent_above_100_mm_s > 1.0,
            "a track rough enough to test on: {truth:?}"
        );
        for (corner, rms, share, share_100) in biases(&s, VelocityFilter::default()) {
            assert!(
                rms.abs() < 0.02 && share.abs() < 0.05 && share_100.abs() < 0.05,
                "{rate} Hz, {noise} mm: {corner:?} rms {:+.2} %, share {:+.2} %, \
                 share above 100 mm/s {:+.2} %",
                100.0 * rms,
                100.0 * share,
                100.0 * share_100
            );
        }
    }
}

#[test]
fn the_old_default_reads_wheel_hop_low() {
    // Savitzky-Golay order 2 over 25 ms (-3 dB near 22 Hz): what issue 14 measured.
    let s = session(500.0, 0.02, 0.0, 40.0);
    let old = VelocityFilter::Configured {
        window_ms: 25.0,
        order: 2,
    };
    for (corner, rms, share, _) in biases(&s, old) {
        assert!(rms < -0.04 && share < -0.10, "{corner:?}: {rms} {share}");
    }
}

#[test]
fn a_configured_window_that_rounds_says_so() {
    let s = session(200.0, 0.02, 0.0, 5.0);
    // 12 ms at 200 Hz is 2.4 samples: 3 samples, 15 ms.
    let ch = channels(
        &s,
        VelocityFilter::Configured {
            window_ms: 12.0,
            order: 2,
        },
    );
    assert_eq!(ch.filter.window_samples, 3);
    assert!((ch.filter.window_ms - 15.0).abs() < 1e-9);
    assert_eq!(ch.filter.source, signals::FilterSource::Configured);
    assert!(
        ch.filter
            .warnings
            .iter()
            .any(|w| w.contains("`12` ms") && w.contains("3 samples") && w.contains("15.0 ms")),
        "{:?}",
        ch.filter.warnings
    );
    // Chosen from the rate: no warning at 200 Hz, and the -3 dB point well above hop.
    let auto = channels(&s, VelocityFilter::default());
    assert!(
        auto.filter.warnings.is_empty(),
        "{:?}",
        auto.filter.warnings
    );
    assert_eq!(auto.filter.source, signals::FilterSource::ChosenFromPotRate);
    assert!(auto.filter.cutoff_hz > 40.0, "{}", auto.filter.cutoff_hz);
}

#[test]
fn a_pot_rate_under_200_hz_is_warned_about() {
    let s = session(100.0, 0.02, 0.0, 5.0);
    let ch = channels(&s, VelocityFilter::default());
    let warning = ch
        .filter
        .warnings
        .iter()
        .find(|w| w.contains("under 200 Hz"))
        .expect("a low-rate warning");
    assert!(
        warning.contains("100 Hz") && warning.contains("wheel hop"),
        "{warning}"
    );
    // The measured share missed (the accuracy_velocity example, docs/analysis.md).
    assert!(
        warning.contains("true damper-velocity variance") && warning.contains("100 Hz 1.4-3.7 %"),
        "{warning}"
    );
}

#[test]
fn random_frame_drops_are_reported_within_a_tenth_of_the_truth() {
    for drop_rate in [0.01, 0.10] {
        let s = session(500.0, 0.02, drop_rate, 30.0);
        let stats = read_back(&s).stats;
        let truth = &s.truth.sensors.messages;
        assert_eq!(truth.len(), 5, "{truth:?}");
        for message in truth {
            let id = &stats.per_id[&u32::from(message.id)];
            assert_eq!(id.count, message.written, "{}", message.name);
            assert_eq!(id.name.as_deref(), Some(message.name.as_str()));
            let error = id.missing_frames as f64 - message.dropped as f64;
            assert!(
                message.dropped > 10 && error.abs() <= 0.1 * message.dropped as f64,
                "{drop_rate}: {} reports {} missing, {} dropped",
                message.name,
                id.missing_frames,
                message.dropped
            );
        }
    }
}

#[test]
fn the_summary_reports_lost_frames_per_message_and_warns_over_a_tenth_of_a_percent() {
    for (drop_rate, warned) in [(0.01, true), (0.0, false)] {
        let s = session(500.0, 0.02, drop_rate, 30.0);
        let ingest = read_back(&s);
        let settings = shocklog_analysis::Settings::for_vehicle(&s.vehicle);
        let info = shocklog_analysis::SessionInfo {
            name: "drops",
            ingest: &ingest.stats,
            log_info: &ingest.info,
            clicks_source: "the vehicle file",
        };
        let summary = shocklog_analysis::analyse_table(ingest.table, &s.vehicle, &settings, &info)
            .unwrap()
            .summary;
        let pots = summary
            .data_lost
            .messages
            .iter()
            .find(|m| m.name.as_deref() == Some("SHOCK_POTS"))
            .expect("SHOCK_POTS in data_lost");
        let truth = s
            .truth
            .sensors
            .messages
            .iter()
            .find(|m| m.name == "SHOCK_POTS")
            .unwrap();
        assert!(
            (pots.expected_period_ms.unwrap() - 2.0).abs() < 0.01,
            "{pots:?}"
        );
        assert_eq!(pots.frames_seen, truth.written);
        assert!(
            (pots.frames_missing as f64 - truth.dropped as f64).abs()
                <= 0.1 * truth.dropped as f64 + 1.0
        );
        let warning = summary
            .warnings
            .iter()
            .any(|w| w.contains("`SHOCK_POTS`") && w.contains("missing"));
        assert_eq!(warning, warned, "{:?}", summary.warnings);
    }
}

/// The summary of a `kind` session of `duration_s` read back from its log.
fn summary_of(kind: ScenarioKind, duration_s: f64) -> shocklog_analysis::Summary {
    let mut settings = SimSettings::new(kind);
    settings.duration_s = duration_s;
    let s = simulate(&default_vehicle().unwrap(), &settings).unwrap();
    let ingest = read_back(&s);
    let analysis = shocklog_analysis::Settings::for_vehicle(&s.vehicle);
    let info = shocklog_analysis::SessionInfo {
        name: "thin",
        ingest: &ingest.stats,
        log_info: &ingest.info,
        clicks_source: "the vehicle file",
    };
    shocklog_analysis::analyse_table(ingest.table, &s.vehicle, &analysis, &info)
        .unwrap()
        .summary
}

#[test]
fn thin_evidence_gets_insufficient_data_not_a_verdict() {
    use shocklog_vehicle::Verdict;
    // 8 s of slalom: it corners (entry, apex, exit), but under the 5 s every damping
    // figure needs once the standstill is left out, and its apex is short.
    let thin = summary_of(ScenarioKind::Slalom, 8.0);
    let cornered: f64 = thin
        .conditions
        .durations_s
        .iter()
        .filter(|(k, _)| k.starts_with("apex") || k.starts_with("corner"))
        .map(|(_, s)| s)
        .sum();
    assert!(cornered > 1.0, "{:?}", thin.conditions.durations_s);
    assert!(thin
        .verdicts
        .iter()
        .any(|l| l.figure.contains("roll gradient")));
    assert!(!thin.verdicts.is_empty());
    for line in &thin.verdicts {
        assert_eq!(line.verdict, Verdict::InsufficientData, "{}", line.text);
        assert!(line.text.contains("insufficient data"), "{}", line.text);
        // Short of 5 s, or (roll of both directions together, 5.4 s) an interval
        // wider than the band.
        let wide = line
            .evidence
            .interval
            .is_some_and(|[lo, hi]| hi - lo > 0.05);
        assert!(line.evidence.seconds < 5.0 || wide, "{:?}", line.evidence);
    }
    // No click change from figures without a verdict: every figure is predicted only,
    // and the setup keeps the session's clicks.
    for (_, axle) in thin.setup.axles() {
        assert!(axle.figures.iter().all(|f| !f.evidenced), "{}", axle.text);
        assert_eq!(axle.recommended, axle.current, "{}", axle.text);
        assert!(
            axle.text.contains("no figure has the evidence"),
            "{}",
            axle.text
        );
    }
    // 60 s of corners: the ride rebound figures are judged (intervals about 0.02 wide,
    // under the 0.05 band; at 20 s they are 0.06-0.12 wide and get no verdict).
    let full = summary_of(ScenarioKind::Corner, 60.0);
    let standing = full.conditions.durations_s["standing"];
    let judged: Vec<_> = full
        .verdicts
        .iter()
        .filter(|l| {
            l.figure.contains("damping")
                && !l.figure.contains("identified")
                && l.verdict != Verdict::InsufficientData
        })
        .collect();
    assert!(
        judged.iter().any(|l| l.figure.contains("ride damping")),
        "{:?}",
        full.verdicts.iter().map(|l| &l.text).collect::<Vec<_>>()
    );
    for line in &judged {
        let [low, high] = line.evidence.interval.unwrap();
        assert!(high - low <= 0.05, "{}", line.text);
        // The standstill is not evidence.
        assert!(
            line.evidence.seconds >= 5.0 && line.evidence.seconds <= 60.0 - standing,
            "{:?}",
            line.evidence
        );
    }
    // The setup aims at the judged figures only: a figure is evidenced exactly when its
    // verdict line has a verdict.
    assert!(full.setup.axles().next().is_some());
    for (id, axle) in full.setup.axles() {
        for f in &axle.figures {
            let figure = match f.direction {
                shocklog_analysis::suggest::FigureDirection::Both => {
                    format!("{} {} damping", id.as_str(), f.mode)
                }
                d => format!("{} {} damping, {}", id.as_str(), f.mode, d.as_str()),
            };
            let line = full.verdicts.iter().find(|l| l.figure == figure);
            let line = line.unwrap_or_else(|| panic!("{figure}: no verdict line"));
            assert_eq!(
                f.evidenced,
                line.verdict != Verdict::InsufficientData,
                "{figure}: {}",
                line.text
            );
            assert!((f.current - line.value).abs() < 1e-9, "{figure}");
        }
    }
}

#[test]
fn the_truth_statistics_are_those_of_the_true_velocities_at_the_pot_instants() {
    // Two independent paths through the same run: the truth's counts (fed by the
    // recorder) and the probe's full vectors of true damper velocities.
    let mut settings = SimSettings::new(ScenarioKind::Autocross);
    settings.duration_s = 20.0;
    settings.pot_rate_hz = 1000.0;
    let vehicle = default_vehicle().unwrap();
    let truth = simulate(&vehicle, &settings).unwrap().truth;
    let probe = true_damper_velocities(&vehicle, &settings).unwrap();
    let all = &truth.damper_velocity["all"];
    // `all` leaves the standstill out: the session's first samples.
    let standing = truth.damper_velocity["standing"].samples;
    for corner in CornerId::ALL {
        let v: Vec<f64> = probe.corners_m_s[corner]
            .iter()
            .skip(standing as usize)
            .map(|v| v * 1000.0)
            .collect();
        assert_eq!(
            all.samples + standing,
            probe.corners_m_s[corner].len() as u64
        );
        assert_eq!(all.samples, v.len() as u64);
        let (rms, share) = rms_and_share(&v);
        let t = &all.corners[corner];
        assert!(
            (t.rms_mm_s - rms).abs() < 1e-6 * rms,
            "{corner:?}: {t:?} vs {rms}"
        );
        assert!((t.percent_above_50_mm_s - share).abs() < 1e-9, "{corner:?}");
        let mut speeds: Vec<f64> = v.iter().map(|x| x.abs()).collect();
        speeds.sort_by(f64::total_cmp);
        let p95 = speeds[(0.95 * speeds.len() as f64).ceil() as usize - 1];
        assert!(
            (t.p95_abs_mm_s - p95).abs() <= 0.05 + 1e-9,
            "{corner:?}: {t:?} vs {p95}"
        );
        let above_100 =
            100.0 * v.iter().filter(|x| x.abs() > 100.0).count() as f64 / v.len() as f64;
        assert!((t.percent_above_100_mm_s - above_100).abs() < 1e-9);
    }
    // Every condition's samples add up to all.
    let by_condition: u64 = truth
        .damper_velocity
        .iter()
        .filter(|(k, _)| k.as_str() != "all")
        .map(|(_, v)| v.samples)
        .sum();
    assert!(by_condition <= all.samples + standing && by_condition > all.samples / 2);
}
