//! The process boundary: exit codes, stdout/stderr separation, the JSON shape.

mod common;
use common::{repo, shocklog, stderr, stdout};

use std::path::PathBuf;

/// A copy of the default vehicle with one edit, in a fresh temp dir with its dyno CSV.
fn edited_vehicle(name: &str, from: &str, to: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shocklog-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(repo("vehicles/fs2019.toml")).unwrap();
    assert!(text.contains(from), "the edit `{from}` applies");
    std::fs::write(dir.join("car.toml"), text.replacen(from, to, 1)).unwrap();
    std::fs::copy(
        repo("vehicles/fs2019-dyno.csv"),
        dir.join("fs2019-dyno.csv"),
    )
    .unwrap();
    dir.join("car.toml")
}

#[test]
fn design_json_has_the_stable_shape_and_the_paper_values() {
    let output = shocklog(&["design", "--json"]);
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(stderr(&output).is_empty());
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(json["vehicle"], "FS2019 (paper)");
    let front = &json["axles"]["front"];
    let number = |v: &serde_json::Value| v.as_f64().unwrap();
    assert!((number(&front["wheel_rate_n_per_mm"]) - 57.4).abs() / 57.4 < 0.005);
    assert!((number(&front["critical_damping_ns_per_m"]) - 3652.1).abs() / 3652.1 < 0.005);
    assert!(
        (number(&front["critical_roll_damping_nms_per_rad"]) - 1227.07).abs() / 1227.07 < 0.005
    );
    assert_eq!(number(&front["roll_motion_ratio"]), 1.0);
    let roll = front["roll_ratio"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| {
            r["compression_setpoint"] == 3
                && r["rebound_setpoint"] == 4
                && r["velocity_mm_s"] == 25.0
        })
        .unwrap();
    assert!((number(&roll["ratio"]) - 0.688).abs() / 0.688 < 0.005);
    let total = front["total_ride_ratio"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| {
            r["direction"] == "compression"
                && r["corner_setpoint"] == 3
                && r["heave_setpoint"] == 4
                && r["velocity_mm_s"] == 25.0
        })
        .unwrap();
    assert!((number(&total["ratio"]) - 0.441).abs() / 0.441 < 0.005);
    // Rebound ratios are positive too; every combination is there.
    let ride = front["ride_ratio"].as_array().unwrap();
    assert_eq!(ride.len(), 112);
    assert!(ride.iter().all(|r| number(&r["ratio"]) > 0.0));
    assert!(ride
        .iter()
        .any(|r| r["damper"] == "heave" && r["direction"] == "rebound"));
    assert_eq!(front["roll_ratio"].as_array().unwrap().len(), 196);
    // The joint search's setting (design/tests.rs works it by hand), with the figures it
    // leaves out of band named.
    let with = &front["recommended"]["with_heave_damper"];
    assert_eq!(with["corner"]["compression"], 3);
    assert_eq!(with["corner"]["rebound"], 4);
    assert_eq!(with["heave"]["compression"], 5);
    assert_eq!(with["reaches_band"], false);
    assert_eq!(with["clicks_changed"], 0);
    assert_eq!(with["out_of_band"].as_array().unwrap().len(), 2);
    assert!(with["statement"].as_str().unwrap().contains(
        "out of band: ride compression 0.57 under-damped, ride rebound 0.81 over-damped"
    ));
}

/// Regression (issue 15 item 9): without heave dampers the design says "ride", names the
/// figures out of band, and prints no heave-spring note.
#[test]
fn design_of_a_car_without_heave_dampers_says_ride_and_names_the_figures_out_of_band() {
    let dir = std::env::temp_dir().join(format!("shocklog-cli-no-heave-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let car = std::fs::read_to_string(repo("vehicles/fs2019.toml")).unwrap();
    // Drop the four heave tables (each runs to the next blank line).
    let mut kept = Vec::new();
    let mut skipping = false;
    for line in car.lines() {
        if line.starts_with('[') {
            skipping = line.contains(".heave_");
        } else if line.is_empty() {
            skipping = false;
        }
        if !skipping {
            kept.push(line);
        }
    }
    std::fs::write(dir.join("car.toml"), kept.join("\n")).unwrap();
    std::fs::copy(
        repo("vehicles/fs2019-dyno.csv"),
        dir.join("fs2019-dyno.csv"),
    )
    .unwrap();
    let path = dir.join("car.toml");
    let output = shocklog(&["design", "--vehicle", path.to_str().unwrap()]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(!text.contains("with heave damper:"), "{text}");
    assert!(!text.contains("ride (heave)") && !text.contains("heave spring:"));
    assert!(
        text.contains(
            "without heave damper: front corner C3/R5: ride 0.217 compression / 0.426 rebound, roll 0.904"
        ),
        "{text}"
    );
    assert!(text.contains("(without a heave damper ride and roll share the corner clickers)"));
    let json = shocklog(&["design", "--json", "--vehicle", path.to_str().unwrap()]);
    let json: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    let front = &json["axles"]["front"]["recommended"];
    assert!(front["with_heave_damper"].is_null());
    assert!(front["without_heave_damper"]["heave"].is_null());
    assert_eq!(
        front["without_heave_damper"]["out_of_band"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
}

#[test]
fn design_tables_print_on_stdout() {
    let output = shocklog(&["design", "--velocity", "25"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(text.contains("Recommended clicks"));
    assert!(text.contains("critical damping"));
    assert!(text.contains("Roll damping ratio, front, 25 mm/s"));
    assert!(
        !text.contains("Roll damping ratio, front, 50 mm/s"),
        "--velocity limits the grids"
    );
}

#[test]
fn a_velocity_that_is_not_tabulated_is_an_error() {
    let output = shocklog(&["design", "--velocity", "30"]);
    assert_eq!(output.status.code(), Some(1));
    assert!(
        stderr(&output).contains("25, 50, 75, 100"),
        "{}",
        stderr(&output)
    );
}

#[test]
fn bad_usage_exits_2() {
    let output = shocklog(&["design", "--no-such-flag"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stdout(&output).is_empty());
    let output = shocklog(&[]);
    assert_eq!(output.status.code(), Some(2));
}

#[test]
fn an_unknown_key_exits_1_naming_file_line_and_key() {
    let path = edited_vehicle(
        "unknown-key",
        "track_mm = 1220",
        "track_mm = 1220\nspring_preload_mm = 3",
    );
    let output = shocklog(&["design", "--vehicle", path.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(1));
    let message = stderr(&output);
    assert!(message.contains("car.toml:"), "{message}");
    assert!(message.contains("`rear.spring_preload_mm`"), "{message}");
    assert!(stdout(&output).is_empty());
}

#[test]
fn a_physically_invalid_value_exits_1_naming_key_and_value() {
    let path = edited_vehicle("bad-track", "track_mm = 1250", "track_mm = 0");
    let output = shocklog(&["design", "--vehicle", path.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(1));
    assert!(
        stderr(&output).contains("`front.track_mm` = 0"),
        "{}",
        stderr(&output)
    );
}

#[test]
fn a_missing_vehicle_file_is_named() {
    let output = shocklog(&["design", "--vehicle", "no/such/car.toml"]);
    assert_eq!(output.status.code(), Some(1));
    assert!(
        stderr(&output).contains("no/such/car.toml"),
        "{}",
        stderr(&output)
    );
}

/// Regression: `analyse` parsed `--vehicle` once per log inside its workers, so a bad
/// file was reported once per log. Now it is checked once, before any log is read.
#[test]
fn a_bad_vehicle_file_is_reported_once_for_many_logs() {
    let car = edited_vehicle(
        "bad-analysis",
        "throttle = { signal = \"VEHICLE.throttle\" }",
        "throttle = { signal = \"VEHICLE.throttle\" }\n\n[analysis]\nbin_mm_s = -5.0",
    );
    let car = car.to_string_lossy().into_owned();
    let out = std::env::temp_dir().join(format!("shocklog-cli-{}-badcar-out", std::process::id()));
    let output = shocklog(&[
        "analyse",
        repo("logs/autocross.log").to_str().unwrap(),
        repo("logs/autocross-no-heave.log").to_str().unwrap(),
        "--vehicle",
        &car,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(1));
    let err = stderr(&output);
    assert_eq!(err.matches("analysis.bin_mm_s").count(), 1, "{err}");
    assert!(!err.contains("read and decoded"), "no log was read: {err}");
    assert!(!out.exists(), "nothing written");
}

/// Regression: `--clicks` was applied per log; a setpoint the dyno tables lack is now
/// one error, before any log is read.
#[test]
fn bad_clicks_are_reported_once_for_many_logs() {
    let output = shocklog(&[
        "analyse",
        repo("logs/autocross.log").to_str().unwrap(),
        repo("logs/autocross-no-heave.log").to_str().unwrap(),
        "--vehicle",
        repo("vehicles/fs2019.toml").to_str().unwrap(),
        "--clicks",
        "corner=99/6",
    ]);
    assert_eq!(output.status.code(), Some(1));
    let err = stderr(&output);
    assert_eq!(err.matches("setpoint 99").count(), 1, "{err}");
    assert!(!err.contains("read and decoded"), "no log was read: {err}");
}

/// Issue 15 item 3: `--clicks` per axle. Each axle's keys land on that axle in
/// summary.json; the older keys still set both axles.
#[test]
fn per_axle_clicks_land_on_their_axle_in_the_summary() {
    let out = std::env::temp_dir().join(format!("shocklog-cli-{}-peraxle", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let output = shocklog(&[
        "analyse",
        repo("logs/autocross.log").to_str().unwrap(),
        "--clicks",
        "front.corner=5/6,front.heave=2/3,rear.corner=4/3,rear.heave=none",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("autocross/summary.json")).unwrap())
            .unwrap();
    let clicks = &summary["clicks"];
    let pair = |v: &serde_json::Value| (v["compression"].clone(), v["rebound"].clone());
    assert_eq!(pair(&clicks["front"]["corner"]), (5.into(), 6.into()));
    assert_eq!(pair(&clicks["front"]["heave"]), (2.into(), 3.into()));
    assert_eq!(pair(&clicks["rear"]["corner"]), (4.into(), 3.into()));
    assert_eq!(clicks["rear"]["heave"], serde_json::Value::Null);
    let _ = std::fs::remove_dir_all(&out);
}

/// Issue 15 item 3: `front=3/4` (what the engineer typed) is refused before any
/// log is read, listing the keys that are accepted.
#[test]
fn an_unknown_clicks_key_lists_the_accepted_ones() {
    let output = shocklog(&[
        "analyse",
        repo("logs/autocross.log").to_str().unwrap(),
        "--clicks",
        "front=3/4",
    ]);
    assert_eq!(output.status.code(), Some(1));
    let err = stderr(&output);
    assert!(
        err.contains(
            "unknown damper `front`; expected `corner`, `heave`, `front.corner`, \
             `front.heave`, `rear.corner`, `rear.heave`"
        ),
        "{err}"
    );
    assert!(!err.contains("read and decoded"), "no log was read: {err}");
    // `compare` reads its two specs the same way; the error names the flag.
    let log = repo("logs/autocross.log");
    let output = shocklog(&[
        "compare",
        log.to_str().unwrap(),
        log.to_str().unwrap(),
        "--clicks-a",
        "rear.corner=4/3",
        "--clicks-b",
        "front.heave=5/6,front.heave=none",
    ]);
    assert_eq!(output.status.code(), Some(1));
    let err = stderr(&output);
    assert!(
        err.contains("`--clicks-b`") && err.contains("`front.heave` is given twice"),
        "{err}"
    );
    assert!(!err.contains("--clicks-a"), "A's spec is valid: {err}");
}

/// `--window START:END`: malformed or reversed is clap's usage error, a window past the
/// session's end is one too (exit 2, found once the log's span is known); a window inside
/// gives `traces-window.png` on the page.
#[test]
fn the_window_flag_is_checked_and_draws_its_traces() {
    let out = common::temp_dir("shocklog-cli-window", "out");
    let log = repo("logs/autocross.log");
    let run = |window: &str| {
        shocklog(&[
            "analyse",
            log.to_str().unwrap(),
            "--window",
            window,
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let output = run("5:3");
    assert_eq!(output.status.code(), Some(2));
    let err = stderr(&output);
    assert!(
        err.contains(
            "invalid value '5:3' for '--window <START:END>': START (5 s) must be before END (3 s)"
        ),
        "{err}"
    );
    let output = run("-2:3");
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("`-2` is not a number of seconds, 0 or above"),
        "{}",
        stderr(&output)
    );
    let output = run("50:700");
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    let err = stderr(&output);
    assert!(
        err.contains("`--window 50:700` is not inside the session: it is ")
            && err.contains("1 of 1 logs could not be analysed"),
        "{err}"
    );
    assert!(!out.join("autocross").exists(), "nothing written");
    let output = run("20:22.5");
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let page = std::fs::read_to_string(out.join("autocross").join("index.html")).unwrap();
    assert!(page.contains("<img src=\"traces-window.png\""), "{page}");
    assert!(page.contains("Traces, 20.00 to 22.50 s"), "{page}");
    assert!(out.join("autocross").join("traces-window.png").is_file());
    let _ = std::fs::remove_dir_all(&out);
}

/// One log that cannot be read does not stop the others: they are analysed and written,
/// in the order given, and the command exits 1 naming the one that failed.
#[test]
fn one_failing_log_leaves_the_others_analysed() {
    let out = std::env::temp_dir().join(format!("shocklog-cli-{}-onefails", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let missing = out.join("no-such.log");
    let output = shocklog(&[
        "analyse",
        missing.to_str().unwrap(),
        repo("logs/autocross.log").to_str().unwrap(),
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(1));
    let err = stderr(&output);
    assert!(err.contains("no-such.log"), "{err}");
    assert!(err.contains("1 of 2 logs could not be analysed"), "{err}");
    assert!(
        stdout(&output).starts_with("session autocross:"),
        "{}",
        stdout(&output)
    );
    assert!(out.join("autocross").join("summary.json").is_file());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_vehicle_file_with_the_paper_fixture_gives_the_default_result() {
    let path = edited_vehicle("same", "name = \"FS2019 (paper)\"", "name = \"copy\"");
    let from_file = shocklog(&["design", "--json", "--vehicle", path.to_str().unwrap()]);
    let built_in = shocklog(&["design", "--json"]);
    assert!(from_file.status.success(), "{}", stderr(&from_file));
    assert_eq!(
        stdout(&from_file).replacen("\"copy\"", "\"FS2019 (paper)\"", 1),
        stdout(&built_in)
    );
}

#[test]
fn inspect_counts_what_it_read_and_exits_3_for_the_bad_line() {
    let output = shocklog(&["inspect", repo("fixtures/small.log").to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(3), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(text.contains("1 malformed"), "{text}");
    assert!(
        text.contains("POTS.FL"),
        "the DBC beside the log is used: {text}"
    );
    assert!(text.contains("(not in DBC)"), "{text}");
    let warning = stderr(&output);
    assert!(
        warning.contains("1 of 6 lines") && warning.contains("line 3"),
        "{warning}"
    );
}

#[test]
fn a_truncated_blf_exits_3_naming_where_it_ends() {
    let whole = std::fs::read(repo("fixtures/python-can.blf")).unwrap();
    let dir = std::env::temp_dir().join(format!("shocklog-blf-cut-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cut.blf");
    std::fs::write(&path, &whole[..3000]).unwrap();
    let output = shocklog(&["inspect", path.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(3));
    let err = stderr(&output);
    assert!(err.contains("is damaged"), "{err}");
    assert!(
        err.contains(
            "at byte 3000: the file ends inside the header of the log container at byte 2984"
        ),
        "{err}"
    );
    let whole_output = shocklog(&["inspect", repo("fixtures/python-can.blf").to_str().unwrap()]);
    assert_eq!(
        whole_output.status.code(),
        Some(0),
        "{}",
        stderr(&whole_output)
    );
    assert!(stdout(&whole_output).contains("(Vector BLF), 0 lines, 150 frames"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn inspect_warns_of_lost_frames_on_stderr_for_decoded_messages_only() {
    // POTS (decoded) every 10 ms with 20 frames lost in the middle; ID 555 (not in the
    // DBC) the same; ID 200 (not in the DBC either) a burst of two every 10 ms.
    let dir = std::env::temp_dir().join(format!("shocklog-lossy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(repo("fixtures/small.dbc"), dir.join("lossy.dbc")).unwrap();
    let mut log = String::new();
    for k in 0..200u32 {
        let t = 1_765_432_100.0 + f64::from(k) * 0.01;
        if !(90..110).contains(&k) {
            log += &format!("({t:.6}) can0 100#10270000\n({t:.6}) can0 555#00\n");
        }
        log += &format!("({t:.6}) can0 200#01\n({:.6}) can0 200#02\n", t + 0.0001);
    }
    let path = dir.join("lossy.log");
    std::fs::write(&path, log).unwrap();
    let output = shocklog(&["inspect", path.to_str().unwrap()]);
    let (out, err) = (stdout(&output), stderr(&output));
    assert!(!out.contains("warning"), "the table alone on stdout: {out}");
    assert!(err.contains("warning: message 100 lost 20 frames"), "{err}");
    assert!(
        !err.contains("message 555"),
        "not decoded, not warned of: {err}"
    );
    assert!(!err.contains("message 200"), "a burst has no period: {err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn export_writes_the_long_form_with_exact_times() {
    let dir = std::env::temp_dir().join(format!("shocklog-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("small.csv");
    let output = shocklog(&[
        "export",
        repo("fixtures/small.log").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(3), "{}", stderr(&output));
    let csv = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "time_s,signal,value");
    assert_eq!(lines[1], "1765432100.000000,POTS.FL,100.0");
    assert!(
        lines.contains(&"1765432100.003000,EXT.TEMP,5.0"),
        "extended ID, signed, scale and offset: {csv}"
    );
    // The 2-byte frame at 4 ms holds FL but not FR; values keep full f64 precision
    // (10032 * 0.01 prints as 100.32000000000001, as cantools computes it).
    let fl = lines
        .iter()
        .find(|l| l.starts_with("1765432100.004000,POTS.FL,"))
        .unwrap();
    let value: f64 = fl.rsplit(',').next().unwrap().parse().unwrap();
    assert_eq!(value, 10032.0 * 0.01);
    assert_eq!(lines.iter().filter(|l| l.contains("POTS.FR")).count(), 2);
    let parquet = dir.join("small.parquet");
    let output = shocklog(&[
        "export",
        repo("fixtures/small.log").to_str().unwrap(),
        "-o",
        parquet.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(3));
    assert_eq!(&std::fs::read(&parquet).unwrap()[..4], b"PAR1");
}

#[test]
fn asc_logs_decode_like_candump() {
    let dir = std::env::temp_dir().join(format!("shocklog-asc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("asc.csv");
    let output = shocklog(&[
        "export",
        repo("fixtures/small.asc").to_str().unwrap(),
        "--dbc",
        repo("fixtures/small.dbc").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let csv = std::fs::read_to_string(&out).unwrap();
    assert!(csv.contains("0.001000,POTS.FL,100.0"), "{csv}");
    assert!(csv.contains("0.002000,EXT.TEMP,5.0"), "{csv}");
    assert!(csv.contains("0.003000,POTS.FR,0.01"), "CAN FD line: {csv}");
}

#[test]
fn a_missing_or_empty_log_is_an_error_naming_it() {
    let output = shocklog(&["inspect", "no/such.log"]);
    assert_eq!(output.status.code(), Some(1));
    assert!(stderr(&output).contains("no/such.log"));
    let empty = std::env::temp_dir().join(format!("shocklog-empty-{}.log", std::process::id()));
    std::fs::write(&empty, b"").unwrap();
    let output = shocklog(&["inspect", empty.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(1));
    assert!(stderr(&output).contains("is empty"), "{}", stderr(&output));
}

#[test]
fn analyse_names_the_missing_channel_and_the_closest_ones() {
    let output = shocklog(&[
        "analyse",
        repo("fixtures/small.log").to_str().unwrap(),
        "--out",
        std::env::temp_dir().to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(1));
    let message = stderr(&output);
    assert!(
        message.contains("SHOCK_POTS.pot_fl") && message.contains("POTS.FL"),
        "{message}"
    );
}

#[test]
fn the_sample_sessions_analyse_and_show_the_papers_contradiction() {
    let out = std::env::temp_dir().join(format!("shocklog-samples-{}", std::process::id()));
    let output = shocklog(&[
        "analyse",
        repo("logs/autocross.log").to_str().unwrap(),
        repo("logs/autocross-no-heave.log").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let with: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("autocross/summary.json")).unwrap())
            .unwrap();
    let without: serde_json::Value = serde_json::from_slice(
        &std::fs::read(out.join("autocross-no-heave/summary.json")).unwrap(),
    )
    .unwrap();
    let roll = |s: &serde_json::Value| {
        s["effective"][0]["axles"]["front"]["roll"]["both"]["zeta"]
            .as_f64()
            .unwrap()
    };
    // Each against the truth the simulator wrote beside the log (the energy-equivalent
    // roll over `all`), and the paper's contradiction: with heave dampers roll is within
    // 0.1 of the 0.65-0.70 band (the kerbed track's velocities, not the design's, set the
    // equivalent coefficient: truth 0.76), without them it is far above (truth 1.85).
    for (summary, truth) in [
        (&with, "logs/autocross.truth.json"),
        (&without, "logs/autocross-no-heave.truth.json"),
    ] {
        let truth: serde_json::Value =
            serde_json::from_slice(&std::fs::read(repo(truth)).unwrap()).unwrap();
        let want = truth["effective"]["all"]["axles"]["front"]["roll"]["zeta"]
            .as_f64()
            .unwrap();
        let got = roll(summary);
        assert!((got / want - 1.0).abs() < 0.03, "{got} vs truth {want}");
    }
    assert!(
        roll(&with) < 0.8,
        "with heave dampers roll is near target: {}",
        roll(&with)
    );
    assert!(
        roll(&without) > 1.5 && roll(&without) > 2.0 * roll(&with),
        "without, far above: {}",
        roll(&without)
    );
    assert_eq!(
        without["clicks"]["front"]["corner"]["compression"], 5,
        "read from autocross-no-heave.clicks"
    );
}

/// Issue 16 item 1: a DBC with bad signals (one overlapping another, one past its
/// message's length) loads; each warning is shown once on stderr for a run over two
/// logs, `inspect` lists them, and the signal past the length is exported from a frame
/// long enough to hold it.
#[test]
fn a_dbc_with_bad_signals_loads_and_warns_once_per_run() {
    let dir = common::temp_dir("cli", "lenient-dbc");
    let original = std::fs::read_to_string(repo("logs/autocross.dbc")).unwrap();
    // HEAVE_POTS is 4 bytes: a 16-bit signal over its first two, one at bytes 4-5.
    let dbc_text = original.replacen(
        "BO_ 257 HEAVE_POTS: 4 SIM\n",
        "BO_ 257 HEAVE_POTS: 4 SIM\n SG_ OVER : 0|16@1+ (1,0) [0|0] \"\" SIM\n SG_ PAST : 32|16@1+ (1,0) [0|0] \"\" SIM\n",
        1,
    );
    assert_ne!(dbc_text, original);
    let dbc = dir.join("lenient.dbc");
    std::fs::write(&dbc, dbc_text).unwrap();
    let dbc = dbc.to_str().unwrap();
    let output = shocklog(&[
        "analyse",
        repo("logs/autocross.log").to_str().unwrap(),
        repo("logs/autocross-no-heave.log").to_str().unwrap(),
        "--dbc",
        dbc,
        "--out",
        dir.join("reports").to_str().unwrap(),
    ]);
    let err = stderr(&output);
    assert_eq!(output.status.code(), Some(0), "{err}");
    assert_eq!(
        err.matches("signal `pot_heave_front`: overlaps signal `OVER`")
            .count(),
        1,
        "{err}"
    );
    assert_eq!(
        err.matches("signal `PAST`: start bit 32, length 16: lies outside the 4-byte frame; decoded only from frames of at least 6 bytes").count(),
        1,
        "{err}"
    );

    let log = dir.join("fd.log");
    std::fs::write(
        &log,
        "(1765432100.000000) can0 101#34120000\n(1765432100.001000) can0 101##03412000078560000\n",
    )
    .unwrap();
    let output = shocklog(&["inspect", log.to_str().unwrap(), "--dbc", dbc]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(text.contains("  warning: DBC `"), "{text}");
    assert!(
        text.contains("message `HEAVE_POTS` signal `PAST`"),
        "{text}"
    );
    let csv = dir.join("fd.csv");
    let output = shocklog(&[
        "export",
        log.to_str().unwrap(),
        "--dbc",
        dbc,
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let rows = std::fs::read_to_string(&csv).unwrap();
    let past: Vec<&str> = rows
        .lines()
        .filter(|l| l.contains("HEAVE_POTS.PAST"))
        .collect();
    assert_eq!(past.len(), 1, "only the 8-byte frame holds it: {rows}");
    assert!(
        past[0].ends_with(",HEAVE_POTS.PAST,22136.0"),
        "bytes 4-5: 0x5678: {rows}"
    );
    let over: Vec<&str> = rows
        .lines()
        .filter(|l| l.contains("HEAVE_POTS.OVER"))
        .collect();
    assert_eq!(over.len(), 2, "{rows}");
    assert!(over[0].ends_with(",4660.0"), "0x1234: {rows}");
    // The signal it overlaps, from the same bits: 0x1234 * 0.018310546875 mm.
    assert!(
        rows.contains("1765432100.001000,HEAVE_POTS.pot_heave_front,85.3271484375\n"),
        "{rows}"
    );
}

/// Issue 15 items 1 and 3: one setup per axle on both sample sessions, led by one line
/// per axle on the terminal, and its `--clicks` spec reruns it: the same data at the
/// recommended clicks measure exactly what was predicted (the prediction is the same
/// energy sum at other dyno rows).
#[test]
fn the_setup_reruns_from_its_own_clicks_spec_and_measures_its_prediction() {
    for session in ["autocross", "autocross-no-heave"] {
        let out = std::env::temp_dir().join(format!("shocklog-cli-setup-{session}"));
        let _ = std::fs::remove_dir_all(&out);
        let log = repo(&format!("logs/{session}.log"));
        let run = |extra: &[&str], dir: &str| {
            let dir = out.join(dir);
            let mut args = vec![
                "analyse",
                log.to_str().unwrap(),
                "--out",
                dir.to_str().unwrap(),
            ];
            args.extend_from_slice(extra);
            let output = shocklog(&args);
            assert!(output.status.success(), "{}", stderr(&output));
            let summary: serde_json::Value = serde_json::from_slice(
                &std::fs::read(dir.join(session).join("summary.json")).unwrap(),
            )
            .unwrap();
            (stdout(&output), summary)
        };
        let (text, first) = run(&[], "first");
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines[1].starts_with("  Front setup: "), "{text}");
        assert!(lines[2].starts_with("  Rear setup: "), "{text}");
        let spec = first["setup"]["clicks"].as_str().unwrap().to_owned();
        assert!(
            text.contains(&format!("rerun with: --clicks {spec}")),
            "{text}"
        );
        let (_, second) = run(&["--clicks", &spec], "second");
        for axle in ["front", "rear"] {
            let a = &first["setup"][axle];
            let b = &second["setup"][axle];
            assert_eq!(second["clicks"][axle], a["recommended"], "{session} {axle}");
            assert_eq!(b["current"], a["recommended"]);
            // Roll may be one figure at one setting and split at the other (the split
            // follows the intervals, which follow the clicks): pair what both have.
            let (fa, fb) = (
                a["figures"].as_array().unwrap(),
                b["figures"].as_array().unwrap(),
            );
            let mut paired = 0;
            for x in fa {
                let key = (&x["mode"], &x["direction"]);
                let Some(y) = fb.iter().find(|y| (&y["mode"], &y["direction"]) == key) else {
                    continue;
                };
                let (predicted, measured) = (
                    x["predicted"].as_f64().unwrap(),
                    y["current"].as_f64().unwrap(),
                );
                assert!(
                    (predicted - measured).abs() < 1e-9,
                    "{session} {axle} {x} {y}"
                );
                paired += 1;
            }
            assert!(paired >= 2, "{session} {axle}: {fa:?} {fb:?}");
        }
        let _ = std::fs::remove_dir_all(&out);
    }
}

/// How far a damping ratio is outside the summary's target band (0 inside).
fn distance_to_band(summary: &serde_json::Value, zeta: f64) -> f64 {
    let t = &summary["targets"];
    let (lo, hi) = (
        t["damping_ratio_min"].as_f64().unwrap(),
        t["damping_ratio_max"].as_f64().unwrap(),
    );
    (lo - zeta).max(zeta - hi).max(0.0)
}

fn read_summary(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// Two sessions' data (with and without heave dampers): each setup figure's distance to
/// the band A -> B as computed from the two summaries, and measured verdicts.
#[test]
fn compare_of_two_sessions_gives_measured_verdicts_on_the_distance_to_the_band() {
    let out = common::temp_dir("cli", "compare-measured");
    let (a_log, b_log) = (
        repo("logs/autocross.log"),
        repo("logs/autocross-no-heave.log"),
    );
    let analysed = shocklog(&[
        "analyse",
        a_log.to_str().unwrap(),
        b_log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(analysed.status.success(), "{}", stderr(&analysed));
    let a = read_summary(&out.join("autocross/summary.json"));
    let b = read_summary(&out.join("autocross-no-heave/summary.json"));
    let compared = shocklog(&[
        "compare",
        a_log.to_str().unwrap(),
        b_log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(compared.status.success(), "{}", stderr(&compared));
    let text = stdout(&compared);
    assert!(
        text.starts_with("compare autocross (A) with autocross-no-heave (B): measured"),
        "{text}"
    );
    assert!(!text.contains("predict"), "two sessions' data: {text}");
    // B splits roll (its compression and rebound intervals are apart), so both sessions
    // show roll compression and rebound. By hand from the summaries: front roll
    // compression 0.72 (0.02 over the 0.65-0.70 band) against 1.94 (1.24 over), worse;
    // rear ride rebound 0.80 (0.10 over) against 0.68 (inside), better; front ride
    // rebound 0.88 -> 0.81 moves 0.07 nearer, but its intervals overlap: no change.
    let figures = [
        ("front", "heave", "ride", "compression", "no change", None),
        (
            "front",
            "heave",
            "ride",
            "rebound",
            "no change",
            Some((0.180, 0.110)),
        ),
        (
            "front",
            "roll",
            "roll",
            "compression",
            "worse",
            Some((0.021, 1.240)),
        ),
        (
            "front",
            "roll",
            "roll",
            "rebound",
            "worse",
            Some((0.105, 1.075)),
        ),
        (
            "rear",
            "heave",
            "ride",
            "compression",
            "no change",
            Some((0.0, 0.0)),
        ),
        (
            "rear",
            "heave",
            "ride",
            "rebound",
            "better",
            Some((0.099, 0.0)),
        ),
        (
            "rear",
            "roll",
            "roll",
            "compression",
            "worse",
            Some((0.0, 1.136)),
        ),
        (
            "rear",
            "roll",
            "roll",
            "rebound",
            "worse",
            Some((0.083, 0.952)),
        ),
    ];
    for (axle, key, mode, direction, verdict, by_hand) in figures {
        let zeta = |s: &serde_json::Value| {
            assert_eq!(s["effective"][0]["condition"], "all");
            s["effective"][0]["axles"][axle][key][direction]["zeta"]
                .as_f64()
                .unwrap()
        };
        let (da, db) = (
            distance_to_band(&a, zeta(&a)),
            distance_to_band(&b, zeta(&b)),
        );
        if let Some((ha, hb)) = by_hand {
            assert!(
                (da - ha).abs() < 0.002 && (db - hb).abs() < 0.002,
                "{axle} {mode} {direction}: {da} {db}"
            );
        }
        let name = format!("  {axle} {mode} {direction} ");
        let line = text
            .lines()
            .find(|l| l.starts_with(&name))
            .unwrap_or_else(|| panic!("no `{name}` in {text}"));
        let distances = format!("{da:.2} -> {db:.2}");
        let (_, rest) = line
            .split_once(&distances)
            .unwrap_or_else(|| panic!("`{distances}` not in `{line}`"));
        assert!(
            rest.trim_start().starts_with(verdict),
            "{verdict}: `{line}`"
        );
    }
    assert!(text.contains("1 better, 4 worse, 3 no change"), "{text}");
    // No prediction table: B's clicks are not A's recommendation.
    assert!(!text.contains("A's recommendation"), "{text}");
    let page =
        std::fs::read_to_string(out.join("compare-autocross-vs-autocross-no-heave/index.html"))
            .unwrap();
    assert!(page.contains("<strong>Measured: two sessions&#39; data</strong>"));
    assert!(
        page.contains("<td class=\"num\">0.10 -&gt; 0.00</td><td>better</td>"),
        "{page}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

/// The same log at its own recommendation (`--clicks-b` = `setup.clicks`): labelled a
/// prediction, never a measured change, with A's predicted figures against B's.
#[test]
fn compare_of_the_same_log_at_its_recommendation_is_a_prediction() {
    let out = common::temp_dir("cli", "compare-predicted");
    let log = repo("logs/autocross.log");
    let analysed = shocklog(&[
        "analyse",
        log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(analysed.status.success(), "{}", stderr(&analysed));
    let a = read_summary(&out.join("autocross/summary.json"));
    let clicks = a["setup"]["clicks"].as_str().unwrap();
    assert_eq!(
        clicks,
        "front.corner=3/4,front.heave=4/5,rear.corner=3/4,rear.heave=5/6"
    );
    let compared = shocklog(&[
        "compare",
        log.to_str().unwrap(),
        log.to_str().unwrap(),
        "--clicks-b",
        clicks,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(compared.status.success(), "{}", stderr(&compared));
    let text = stdout(&compared);
    let headline =
        "same data at other clicks: a prediction through the dyno curves, not a measurement";
    assert!(text.lines().next().unwrap().ends_with(headline), "{text}");
    assert!(!text.contains("outside the noise"), "{text}");
    for word in [" better", " worse", " no change"] {
        assert_eq!(
            text.matches(word).count(),
            text.matches(&format!("predicted{word}")).count(),
            "every `{word}` is predicted: {text}"
        );
    }
    // Front ride rebound 0.88 (0.18 over the band) -> 0.72 (0.02 over: heave C5->4 R6->5,
    // rebound kept above compression).
    assert!(
        text.lines().any(|l| l.starts_with("  front ride rebound")
            && l.contains("0.18 -> 0.02  predicted better")),
        "{text}"
    );
    // Per axle the table of A's prediction and B's figure: the same data, so equal (the
    // report's unit test holds them within 1e-6; here to the printed three decimals).
    for axle in ["front", "rear"] {
        let setup = &a["setup"][axle];
        let title = format!(
            "  {axle} at A's recommendation ({}",
            setup["clicks"].as_str().unwrap()
        );
        let start = text
            .find(&title)
            .unwrap_or_else(|| panic!("no `{title}` in {text}"));
        let table: Vec<&str> = text[start..].lines().skip(2).collect();
        for (figure, line) in setup["figures"].as_array().unwrap().iter().zip(&table) {
            let predicted = format!("{:.3}", figure["predicted"].as_f64().unwrap());
            let cells: Vec<&str> = line.split_whitespace().collect();
            let n = cells.len();
            assert_eq!(
                &cells[n - 4..n - 1],
                [predicted.as_str(), predicted.as_str(), "+0.000"],
                "{line}"
            );
            let in_band = if figure["in_band"].as_bool().unwrap() {
                "yes"
            } else {
                "no"
            };
            assert_eq!(cells[n - 1], in_band, "{line}");
        }
    }
    let page =
        std::fs::read_to_string(out.join("compare-autocross-vs-autocross/index.html")).unwrap();
    assert!(page.contains("<strong>Same data at other clicks: a prediction through the dyno curves, not a measurement</strong>"), "{page}");
    assert!(!page.contains("outside the noise"));
    assert_eq!(page.matches("A&#39;s recommendation").count(), 2, "{page}");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_lap_selection_is_checked_up_front_and_against_the_session() {
    let output = shocklog(&["analyse", "logs/autocross.log", "--laps", "5-2"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("5-2"), "{}", stderr(&output));
    // The sample log has no lap source: asking for laps is an error, not ignored.
    let out = std::env::temp_dir().join(format!("shocklog-laps-{}", std::process::id()));
    let output = shocklog(&[
        "analyse",
        "logs/autocross.log",
        "--laps",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let _ = std::fs::remove_dir_all(&out);
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    assert!(
        stderr(&output).contains("the session has no laps"),
        "{}",
        stderr(&output)
    );
}
