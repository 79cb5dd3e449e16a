//! `shocklog simulate` at the process boundary: the four files, their formats, the exit
//! codes of bad arguments.

mod common;
use common::{shocklog, stderr, temp_path as temp_dir};

#[test]
fn simulate_writes_a_candump_log_a_dbc_and_the_truth() {
    let dir = temp_dir("sim", "corner");
    let prefix = dir.join("logs").join("corner");
    let prefix_text = prefix.to_str().unwrap();
    let output = shocklog(&[
        "simulate",
        "--scenario",
        "corner",
        "--duration",
        "12",
        "--seed",
        "3",
        "--out",
        prefix_text,
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let listed = String::from_utf8_lossy(&output.stdout);
    assert_eq!(listed.lines().count(), 4, "{listed}");
    // The MCAP holds the same frames as the candump log (its reading is tested in
    // tests/mcap.rs); here: it is one, with its magic at both ends.
    let mcap = std::fs::read(format!("{prefix_text}.mcap")).unwrap();
    assert!(mcap.starts_with(b"\x89MCAP0\r\n") && mcap.ends_with(b"\x89MCAP0\r\n"));

    let log = std::fs::read_to_string(format!("{prefix_text}.log")).unwrap();
    let mut last_time = 0.0;
    for line in log.lines() {
        // (1765432100.123456) can0 100#0011223344556677
        let (stamp, rest) = line.split_once(") can0 ").expect(line);
        let stamp = stamp.strip_prefix('(').expect(line);
        let (secs, micros) = stamp.split_once('.').expect(line);
        assert_eq!(micros.len(), 6, "{line}");
        let time: f64 = stamp.parse().unwrap();
        assert!(time >= last_time, "{line}");
        last_time = time;
        assert!(secs.starts_with("17654321"), "{line}");
        let (id, data) = rest.split_once('#').expect(line);
        assert_eq!(id.len(), 3, "{line}");
        assert!(u16::from_str_radix(id, 16).is_ok(), "{line}");
        assert!(data.len() % 2 == 0 && data.len() <= 16, "{line}");
        assert!(
            data.chars()
                .all(|c| c.is_ascii_hexdigit() && !c.is_ascii_lowercase()),
            "{line}"
        );
    }
    assert!(
        log.lines().count() > 6 * 1400,
        "{} lines",
        log.lines().count()
    );

    let dbc = std::fs::read_to_string(format!("{prefix_text}.dbc")).unwrap();
    for message in [
        "SHOCK_POTS",
        "HEAVE_POTS",
        "IMU_ACCEL",
        "IMU_GYRO",
        "VEHICLE",
    ] {
        assert!(dbc.contains(message), "{message}");
    }

    let truth: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(format!("{prefix_text}.truth.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(truth["scenario"], "corner");
    assert_eq!(truth["seed"], 3);
    assert_eq!(truth["clicks"]["front"]["corner"]["compression"], 3);
    let segments = truth["segments"].as_array().unwrap();
    // Every session starts standing (a quarter of this short one), then drives.
    assert_eq!(segments[0]["condition"], "standing");
    assert_eq!(segments[1]["condition"], "straight");
    assert!(segments.iter().any(|s| s["condition"] == "braking"));
    let zeta = truth["effective"]["all"]["corners"]["FL"]["compression"]["zeta_eff"]
        .as_f64()
        .unwrap();
    assert!(zeta > 0.1 && zeta < 1.0, "{zeta}");
    assert!(
        truth["modal"]["front"]["roll"]["natural_frequency_hz"]
            .as_f64()
            .unwrap()
            > 1.0
    );
    assert_eq!(truth["channels"]["corner_pots"]["RR"]["signal"], "pot_rr");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_arguments_fail_with_a_message_and_no_panic() {
    let dir = temp_dir("sim", "bad");
    let out = dir.join("x");
    let out = out.to_str().unwrap();
    let cases: [(&[&str], i32, &[&str]); 5] = [
        (&["--scenario", "drag"], 2, &["drag", "slalom", "endurance"]),
        // Not a positive number: a usage error naming the flag and the value.
        (
            &["--scenario", "slalom", "--duration", "-3"],
            2,
            &["--duration", "'-3'"],
        ),
        (
            &["--scenario", "slalom", "--clicks", "corner=8/8"],
            1,
            &["setpoint 8", "1, 2, 3"],
        ),
        (
            &["--scenario", "slalom", "--clicks", "tail=none"],
            1,
            &["unknown damper `tail`", "`corner`, `heave`, `front.corner`"],
        ),
        (
            &["--scenario", "slalom", "--imu-rate", "1e6"],
            1,
            &["--imu-rate"],
        ),
    ];
    for (args, code, needles) in cases {
        let mut argv = vec!["simulate", "--out", out];
        argv.extend_from_slice(args);
        let output = shocklog(&argv);
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(code), "{args:?}: {message}");
        assert!(!message.contains("panicked"), "{message}");
        for needle in needles {
            assert!(
                message.contains(needle),
                "{args:?}: {needle} not in {message}"
            );
        }
    }
    assert!(!dir.exists(), "nothing written on bad arguments");
}

#[test]
fn the_same_seed_writes_the_same_files() {
    let dir = temp_dir("sim", "seed");
    let run = |name: &str, seed: &str| {
        // Same file names in different folders: the MCAP names its DBC attachment after
        // the prefix.
        let prefix = dir.join(name).join("run");
        let output = shocklog(&[
            "simulate",
            "--scenario",
            "autocross",
            "--duration",
            "3",
            "--seed",
            seed,
            "--clicks",
            "corner=5/6,heave=none",
            "--out",
            prefix.to_str().unwrap(),
        ]);
        assert!(output.status.success(), "{}", stderr(&output));
        [".log", ".dbc", ".mcap", ".truth.json"]
            .map(|suffix| std::fs::read(format!("{}{suffix}", prefix.display())).unwrap())
    };
    let a = run("a", "11");
    let b = run("b", "11");
    let c = run("c", "12");
    assert!(a == b, "same seed, different files");
    assert!(a[0] != c[0], "another seed, same log");
    let _ = std::fs::remove_dir_all(&dir);
}
