//! MoTeC `.ld` logs at the process boundary: the sample under `fixtures/` (a simulated
//! corner session written by shocklog's own `.ld` writer, regenerated with
//! `scripts/make_ld_fixture.sh`) analyses to a report through a vehicle whose
//! `[channels]` name MoTeC's channels, and a cut copy exits 3 naming what was lost.

mod common;
use common::{repo, shocklog, stderr, temp_dir, zetas};

use shocklog_ingest::motec::layout::SampleType;
use shocklog_ingest::motec::writer::{write, write_ldx, LdChannel, LdSession};
use shocklog_ingest::table::resample_linear;

/// The sample's rates: pots and IMU as a MoTeC logger would log them.
const POT_RATE_HZ: u16 = 200;
const SLOW_RATE_HZ: u16 = 50;
const STANDARD_GRAVITY: f64 = 9.80665;

/// (MoTeC name, unit, simulated signal, rate, type, [shift, mul, scale, decimals],
/// factor from the simulated unit).
type Channel = (
    &'static str,
    &'static str,
    &'static str,
    u16,
    SampleType,
    [i16; 4],
    f64,
);
const CHANNELS: &[Channel] = &[
    (
        "Susp Pos FL",
        "mm",
        "SHOCK_POTS.pot_fl",
        POT_RATE_HZ,
        SampleType::Int16,
        [0, 1, 1, 2],
        1.0,
    ),
    (
        "Susp Pos FR",
        "mm",
        "SHOCK_POTS.pot_fr",
        POT_RATE_HZ,
        SampleType::Int16,
        [0, 1, 1, 2],
        1.0,
    ),
    (
        "Susp Pos RL",
        "mm",
        "SHOCK_POTS.pot_rl",
        POT_RATE_HZ,
        SampleType::Int16,
        [0, 1, 1, 2],
        1.0,
    ),
    (
        "Susp Pos RR",
        "mm",
        "SHOCK_POTS.pot_rr",
        POT_RATE_HZ,
        SampleType::Int16,
        [0, 1, 1, 2],
        1.0,
    ),
    (
        "Susp Pos Heave F",
        "mm",
        "HEAVE_POTS.pot_heave_front",
        POT_RATE_HZ,
        SampleType::Int32,
        [0, 1, 1, 3],
        1.0,
    ),
    (
        "Susp Pos Heave R",
        "mm",
        "HEAVE_POTS.pot_heave_rear",
        POT_RATE_HZ,
        SampleType::Int32,
        [0, 1, 1, 3],
        1.0,
    ),
    (
        "G Force Lat",
        "G",
        "IMU_ACCEL.imu_ay",
        POT_RATE_HZ,
        SampleType::Float32,
        [0, 1, 1, 0],
        1.0 / STANDARD_GRAVITY,
    ),
    (
        "G Force Long",
        "G",
        "IMU_ACCEL.imu_ax",
        POT_RATE_HZ,
        SampleType::Float32,
        [0, 1, 1, 0],
        1.0 / STANDARD_GRAVITY,
    ),
    (
        "Yaw Rate",
        "deg/s",
        "IMU_GYRO.imu_yaw_rate",
        POT_RATE_HZ,
        SampleType::Float16,
        [0, 1, 1, 0],
        1.0,
    ),
    (
        "Steered Angle",
        "deg",
        "VEHICLE.steering_angle",
        SLOW_RATE_HZ,
        SampleType::Int16,
        [0, 1, 1, 1],
        1.0,
    ),
    (
        "Ground Speed",
        "km/h",
        "VEHICLE.speed",
        SLOW_RATE_HZ,
        SampleType::Int16,
        [0, 1, 1, 1],
        1.0,
    ),
    (
        "Brake Pres Front",
        "bar",
        "VEHICLE.brake_pressure",
        SLOW_RATE_HZ,
        SampleType::Float64,
        [0, 1, 1, 0],
        1.0,
    ),
    (
        "Throttle Pos",
        "%",
        "VEHICLE.throttle",
        SLOW_RATE_HZ,
        SampleType::Int16,
        [0, 1, 1, 1],
        1.0,
    ),
];

/// Regenerates `fixtures/corner.ld` and `.ldx` from a simulated corner session (run by
/// `scripts/make_ld_fixture.sh`; the committed files are its output).
#[test]
#[ignore = "writes the committed fixture; run by scripts/make_ld_fixture.sh"]
fn write_the_ld_fixture() {
    let dir = temp_dir("motec", "fixture");
    let prefix = dir.join("corner");
    let output = shocklog(&[
        "simulate",
        "--scenario",
        "corner",
        "--duration",
        "20",
        "--seed",
        "7",
        "--out",
        prefix.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let dbc = shocklog_ingest::dbc::Dbc::from_bytes(
        &std::fs::read(prefix.with_extension("dbc")).unwrap(),
        "corner.dbc",
    )
    .unwrap();
    let options = shocklog_ingest::ReadOptions {
        dbc: Some(&dbc),
        ..Default::default()
    };
    let ingest = shocklog_ingest::read(&prefix.with_extension("log"), &options).unwrap();
    let start_ns = ingest.table.span_ns().unwrap().0;
    let seconds = 20.0;
    let channels = CHANNELS
        .iter()
        .map(
            |&(name, unit, signal, rate_hz, sample_type, scaling, factor)| {
                let data = ingest
                    .table
                    .get(signal)
                    .unwrap_or_else(|| panic!("{signal}"));
                let count = (seconds * f64::from(rate_hz)) as i64;
                let grid: Vec<i64> = (0..count)
                    .map(|i| start_ns + i * 1_000_000_000 / i64::from(rate_hz))
                    .collect();
                let values = resample_linear(&data.time_ns, &data.values, &grid)
                    .into_iter()
                    .map(|v| v.unwrap_or(0.0) * factor)
                    .collect();
                let [shift, multiplier, scale, decimals] = scaling;
                LdChannel {
                    name: name.into(),
                    short_name: name
                        .chars()
                        .filter(|c| !c.is_whitespace())
                        .take(7)
                        .collect(),
                    unit: unit.into(),
                    rate_hz,
                    sample_type,
                    shift,
                    multiplier,
                    scale,
                    decimals,
                    values,
                }
            },
        )
        .collect();
    let session = LdSession {
        date: "14/06/2026".into(),
        time: "10:32:05".into(),
        driver: "Sim Driver".into(),
        vehicle: "FS2019".into(),
        vehicle_type: "Formula Student".into(),
        venue: "Simulated skidpad".into(),
        event: "shocklog fixture".into(),
        session: "1".into(),
        short_comment: "simulated corner, seed 7".into(),
        long_comment: "shocklog simulate --scenario corner --duration 20 --seed 7".into(),
        device_type: "ADL".into(),
        device_serial: 12007,
        device_version: 420,
        channels,
    };
    std::fs::write(repo("fixtures/corner.ld"), write(&session)).unwrap();
    let ldx = write_ldx(
        &[5_000_000_000, 12_500_000_000],
        &[
            ("Total Laps", "1"),
            ("Fastest Lap", "1"),
            ("Fastest Time", "0:07.500"),
        ],
    );
    std::fs::write(repo("fixtures/corner.ldx"), ldx).unwrap();
}

#[test]
fn a_motec_log_analyses_to_a_report_through_the_vehicles_channel_map() {
    let dir = temp_dir("motec", "analyse");
    let output = shocklog(&[
        "analyse",
        repo("fixtures/corner.ld").to_str().unwrap(),
        "--vehicle",
        repo("fixtures/motec-fs2019.toml").to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(!stderr(&output).contains("warning"), "{}", stderr(&output));
    assert!(dir.join("corner/index.html").is_file());
    let zetas = zetas(&dir.join("corner/summary.json"));
    let all_front_heave = zetas
        .iter()
        .find(|(name, _)| name == "all front heave compression")
        .unwrap_or_else(|| panic!("{zetas:?}"));
    // The paper car's front heave compression, as the CAN log of a session gives it
    // (0.57 on the autocross log, tests/csv.rs).
    assert!(
        all_front_heave.1 > 0.4 && all_front_heave.1 < 0.8,
        "{all_front_heave:?}"
    );
    // The .ldx beacons at 5 s and 12.5 s time an out-lap, one lap of 7.5 s (the
    // fixture's "Fastest Time 0:07.500") and an in-lap; the figures are of lap 2.
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("corner/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["lap_timing"]["source"], "ldx beacons");
    assert_eq!(summary["lap_timing"]["analysed"], serde_json::json!([2]));
    let laps = summary["laps"].as_array().unwrap();
    assert_eq!(laps.len(), 3, "{laps:?}");
    assert_eq!(laps[0]["out_lap"], true);
    assert!(
        (laps[1]["time_s"].as_f64().unwrap() - 7.5).abs() < 1e-6,
        "{:?}",
        laps[1]
    );
    assert_eq!(laps[2]["in_lap"], true);
    assert!((summary["duration_s"].as_f64().unwrap() - 7.5).abs() < 0.01);
    let page = std::fs::read_to_string(dir.join("corner/index.html")).unwrap();
    assert!(page.contains("<section id=\"laps\">") && page.contains("traces-lap-2.png"));
}

#[test]
fn a_cut_motec_log_exits_3_naming_the_channels_lost() {
    let dir = temp_dir("motec", "cut");
    let bytes = std::fs::read(repo("fixtures/corner.ld")).unwrap();
    let cut = dir.join("cut.ld");
    // Inside the last channel's samples (throttle, 1000 int16 samples at the end).
    std::fs::write(&cut, &bytes[..bytes.len() - 100]).unwrap();
    let output = shocklog(&["inspect", cut.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(3), "{}", stderr(&output));
    let text = stderr(&output);
    assert!(
        text.contains("is damaged: 12 of 13 channels read, 1 not"),
        "{text}"
    );
    assert!(
        text.contains("channel `Throttle Pos` not read: 1000 samples at offset"),
        "{text}"
    );
}

#[test]
fn inspect_reads_the_ldx_beside_the_log_and_a_bad_one_is_only_a_warning() {
    let output = shocklog(&[
        "inspect",
        repo("fixtures/corner.ld").to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let json: serde_json::Value = serde_json::from_str(&common::stdout(&output)).unwrap();
    let ld = &json["stats"]["motec"];
    assert_eq!(ld["channels_read"], 13, "{ld}");
    assert_eq!(ld["ldx"], "read (2 beacons)", "{ld}");

    let dir = temp_dir("motec", "bad-ldx");
    std::fs::copy(repo("fixtures/corner.ld"), dir.join("s.ld")).unwrap();
    std::fs::write(dir.join("s.ldx"), "<html>not an ldx</html>").unwrap();
    let output = shocklog(&["inspect", dir.join("s.ld").to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        stderr(&output).contains("s.ldx` is not a MoTeC .ldx: it has no `<LDXFile>` element"),
        "{}",
        stderr(&output)
    );
}
