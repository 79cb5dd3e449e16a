//! Vehicle files and dyno tables (issue 13 items 13, 14 and 18, and the reader rule for
//! the vehicle TOML and the dyno CSV): setpoint numbers that overflow click arithmetic,
//! click tables the suggestion search must not explode on, dyno tables with more velocity
//! points or setpoints than any damper has, and files larger than any vehicle file.
//! Every input is written here; the simulated session is made by `shocklog simulate`.

use crate::common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const PREFIX: &str = "veh";

/// The shipped clicks, in the TOML's words (corner, then heave).
const CORNER_CLICKS: &str = "clicks = { compression = 3, rebound = 4 }";
const HEAVE_CLICKS: &str = "clicks = { compression = 5, rebound = 6 }";

/// The shipped car with `edits` applied and `dyno` as its dyno CSV, in a fresh directory.
fn car(name: &str, edits: &[(&str, &str)], dyno: &str) -> PathBuf {
    let dir = temp_dir(PREFIX, name);
    let mut text = std::fs::read_to_string(repo("vehicles/fs2019.toml")).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "the shipped car has `{from}`");
        text = text.replace(from, to);
    }
    std::fs::write(dir.join("fs2019-dyno.csv"), dyno).unwrap();
    let path = dir.join("car.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Every clicker of the car at `setpoint`/`setpoint`.
fn all_clicks(setpoint: u32) -> String {
    format!("clicks = {{ compression = {setpoint}, rebound = {setpoint} }}")
}

/// A dyno CSV of damping coefficients: `setpoints` in both directions, rising with the
/// setpoint's position, flat in velocity.
fn dyno_csv(velocities_mm_s: &[f64], setpoints: &[u32]) -> String {
    let mut text = String::from("direction,setpoint");
    for v in velocities_mm_s {
        text += &format!(",v{v}");
    }
    text.push('\n');
    for direction in ["compression", "rebound"] {
        for (k, setpoint) in setpoints.iter().enumerate() {
            text += &format!("{direction},{setpoint}");
            let coefficient = 300 + 40 * k;
            for _ in velocities_mm_s {
                text += &format!(",{coefficient}");
            }
            text.push('\n');
        }
    }
    text
}

/// `n` velocities from 1 mm/s, 1 mm/s apart.
fn velocities(n: usize) -> Vec<f64> {
    (1..=n).map(|v| v as f64).collect()
}

/// A 5 s simulated session of the shipped car (`LOG` with its DBC beside it), made once.
fn session() -> &'static Path {
    static LOG: OnceLock<PathBuf> = OnceLock::new();
    LOG.get_or_init(|| {
        let dir = temp_dir(PREFIX, "session");
        simulate_slalom(&dir.join("slalom")).with_extension("log")
    })
}

/// A 30 s slalom (22 s of it moving): enough evidence for the damping verdicts, so the
/// click search runs (a figure with insufficient data is not aimed at, and 5 s holds
/// under 2 s of each direction once the standstill is left out).
fn evidenced_session() -> &'static Path {
    static LOG: OnceLock<PathBuf> = OnceLock::new();
    LOG.get_or_init(|| {
        let prefix = temp_dir(PREFIX, "evidenced").join("slalom");
        let output = shocklog(&[
            "simulate",
            "--scenario",
            "slalom",
            "--duration",
            "30",
            "--out",
            prefix.to_str().unwrap(),
        ]);
        assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
        prefix.with_extension("log")
    })
}

/// Runs shocklog under a 4 GB address-space limit (a search that explodes fails to
/// allocate instead of taking the machine), killed after `deadline`. The output and the
/// wall time it took; a run past the deadline fails the test.
fn shocklog_within(args: &[&str], deadline: Duration) -> (Output, Duration) {
    let started = Instant::now();
    let mut child = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 1048576 && exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_shocklog"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sh runs");
    // Drain the pipes while waiting, so a large output cannot stall the child.
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let out_reader = std::thread::spawn(move || {
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut out, &mut bytes).map(|_| bytes)
    });
    let err_reader = std::thread::spawn(move || {
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut err, &mut bytes).map(|_| bytes)
    });
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "`shocklog {}` still running after {deadline:?}",
                args.join(" ")
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let elapsed = started.elapsed();
    let output = Output {
        status,
        stdout: out_reader.join().unwrap().unwrap(),
        stderr: err_reader.join().unwrap().unwrap(),
    };
    (output, elapsed)
}

/// `analyse` of the simulated session with the car at `vehicle`, reports beside it; the
/// output, the time it took and the session's `summary.json` path.
fn analyse(vehicle: &Path, deadline: Duration) -> (Output, Duration, PathBuf) {
    analyse_session(session(), vehicle, deadline)
}

/// [`analyse`] of `log`.
fn analyse_session(log: &Path, vehicle: &Path, deadline: Duration) -> (Output, Duration, PathBuf) {
    let out = vehicle.with_file_name("reports");
    let (output, elapsed) = shocklog_within(
        &[
            "analyse",
            log.to_str().unwrap(),
            "--vehicle",
            vehicle.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        deadline,
    );
    (output, elapsed, out.join("slalom/summary.json"))
}

fn assert_no_panic(output: &Output) {
    let err = stderr(output);
    assert!(!err.contains("panicked"), "{err}");
}

/// Regression (issue 13 item 13): setpoints 1 and 3000000000 made `analyse` panic in
/// `suggest::click_distance` (the clicks moved, summed in u32, overflowed).
#[test]
fn setpoints_three_billion_apart_do_not_overflow_the_click_search() {
    let ones = all_clicks(1);
    let path = car(
        "three-billion",
        &[(CORNER_CLICKS, &ones), (HEAVE_CLICKS, &ones)],
        &dyno_csv(&[25.0, 50.0, 75.0, 100.0], &[1, 3_000_000_000]),
    );
    let (output, _, summary) = analyse_session(evidenced_session(), &path, Duration::from_secs(30));
    assert_no_panic(&output);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    // The setup may move clickers to 3000000000: the JSON carries the numbers.
    let summary = std::fs::read_to_string(summary).unwrap();
    let json: serde_json::Value = serde_json::from_str(&summary).unwrap();
    let setpoints: Vec<u64> = ["front", "rear"]
        .iter()
        .map(|axle| &json["setup"][axle]["recommended"])
        .flat_map(|r| [&r["corner"], &r["heave"]])
        .flat_map(|c| [c["compression"].as_u64(), c["rebound"].as_u64()])
        .flatten()
        .collect();
    assert!(setpoints.contains(&3_000_000_000), "{summary}");
}

/// Regression (issue 13 item 14): the click search enumerated every combination of the
/// axle's four clickers (N^4: 60 setpoints took 1.13 GB and 15 s, 100 over 7.7 GB).
#[test]
fn a_hundred_setpoints_per_direction_are_searched_quickly() {
    let setpoints: Vec<u32> = (1..=100).collect();
    let path = car(
        "hundred-setpoints",
        &[],
        &dyno_csv(&[25.0, 50.0, 75.0, 100.0], &setpoints),
    );
    let (output, elapsed, summary) =
        analyse_session(evidenced_session(), &path, Duration::from_secs(60));
    assert_no_panic(&output);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    // The bound is 2 s and 200 MB (measured: under 1 s, 30 MB); this debug test
    // allows 5 s and, through `shocklog_within`, 1 GB of address space (the N^4 search
    // needed 7.7 GB).
    assert!(elapsed < Duration::from_secs(5), "{elapsed:?}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(summary).unwrap()).unwrap();
    for axle in ["front", "rear"] {
        let setup = &summary["setup"][axle];
        for f in setup["figures"].as_array().unwrap() {
            assert!(f["predicted"].as_f64().unwrap().is_finite(), "{f}");
        }
        let r = &setup["recommended"];
        for c in [&r["corner"], &r["heave"]]
            .into_iter()
            .filter(|c| !c.is_null())
        {
            for d in ["compression", "rebound"] {
                let to = c[d].as_u64().unwrap();
                assert!((1..=100).contains(&to), "{setup}");
            }
        }
    }
}

/// `design --json --vehicle PATH` refused: exit 1 within 10 s, nothing on stdout, no
/// panic, and each of `wanted` in the message.
fn assert_design_refused(vehicle: &Path, wanted: &[&str]) {
    let args = ["design", "--json", "--vehicle", vehicle.to_str().unwrap()];
    let (output, elapsed) = shocklog_within(&args, Duration::from_secs(30));
    assert_no_panic(&output);
    let err = stderr(&output);
    assert_eq!(output.status.code(), Some(1), "{err}");
    for want in wanted {
        assert!(err.contains(want), "`{want}` in {err}");
    }
    assert!(output.stdout.is_empty());
    assert!(elapsed < Duration::from_secs(10), "{elapsed:?}");
}

/// Regression (issue 13 item 18): a dyno table with 100,000 velocity points made
/// `design` run for minutes. No damper needs more than 1,000: refused, naming the bound.
#[test]
fn a_hundred_thousand_velocity_points_are_refused_naming_the_bound() {
    let ones = all_clicks(1);
    let path = car(
        "hundred-thousand",
        &[(CORNER_CLICKS, &ones), (HEAVE_CLICKS, &ones)],
        &dyno_csv(&velocities(100_000), &[1]),
    );
    assert_design_refused(
        &path,
        &["fs2019-dyno.csv", "100000 velocity points", "at most 1000 "],
    );
}

/// Issue 13 item 18, the accepted side: 1,000 velocity points (the limit) with eight
/// setpoints (the design grid near its limit too): `design`, `design --json` and `analyse`
/// finish quickly (force lookups no longer scan the table; the tables are rendered in
/// one pass).
#[test]
fn a_dyno_table_at_the_velocity_limit_designs_and_analyses_quickly() {
    let path = car(
        "thousand-nine",
        &[],
        &dyno_csv(&velocities(1_000), &[1, 2, 3, 4, 5, 6, 7, 8, 9]),
    );
    // 9 x 9 x 1,000 is over the grid limit; eight setpoints fit it.
    assert_design_refused(&path, &["at most 65536"]);

    let path = car(
        "thousand-eight",
        &[],
        &dyno_csv(&velocities(1_000), &[1, 2, 3, 4, 5, 6, 7, 8]),
    );
    let vehicle = path.to_str().unwrap();
    for args in [
        &["design", "--vehicle", vehicle][..],
        &["design", "--json", "--vehicle", vehicle][..],
    ] {
        let (output, elapsed) = shocklog_within(args, Duration::from_secs(60));
        assert_no_panic(&output);
        assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
        assert!(elapsed < Duration::from_secs(10), "{args:?}: {elapsed:?}");
        assert!(
            stdout(&output).contains("C3/R4") || stdout(&output).contains("\"roll_ratio\""),
            "{args:?}"
        );
    }
    let (output, elapsed, _) = analyse(&path, Duration::from_secs(60));
    assert_no_panic(&output);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(elapsed < Duration::from_secs(10), "{elapsed:?}");
}

/// The reader rule: more setpoints per direction than any clicker has is refused,
/// naming the bound and the line (CSV) or the key (inline).
#[test]
fn more_than_256_setpoints_per_direction_are_refused_naming_the_bound() {
    let setpoints: Vec<u32> = (1..=300).collect();
    let path = car("setpoint-limit", &[], &dyno_csv(&[25.0, 50.0], &setpoints));
    // The header is line 1, compression setpoints 1..=256 lines 2..=257.
    assert_design_refused(&path, &["line 258", "at most 256 compression setpoints"]);

    let rows: String = (1..=257).map(|s| format!("{s} = [1, 2], ")).collect();
    let inline = format!(
        "velocities_mm_s = [25, 50]\ncompression = {{ {rows} }}\nrebound = {{ 4 = [1, 2], 6 = [1, 2] }}"
    );
    let path = car(
        "setpoint-limit-inline",
        &[("csv = \"fs2019-dyno.csv\"", &inline)],
        "",
    );
    assert_design_refused(&path, &["`dampers.fs2019.compression`", "at most 256"]);
}

/// The reader rule: the design tabulates every compression x rebound pair at every
/// velocity; a table whose grid would exceed 65,536 cells is refused up front.
#[test]
fn a_design_grid_over_the_limit_is_refused_naming_the_bound() {
    let setpoints: Vec<u32> = (1..=200).collect();
    let path = car("grid-limit", &[], &dyno_csv(&velocities(10), &setpoints));
    assert_design_refused(
        &path,
        &[
            "200 compression x 200 rebound setpoints x 10 velocities",
            "at most 65536",
        ],
    );
}

/// The reader rule: a vehicle TOML far larger than any car's is refused before parsing
/// (the TOML parser holds ~90 bytes per byte of a number array: 16 MiB took 1.4 GB and
/// 15 s), naming the bound.
#[test]
fn a_vehicle_toml_over_its_size_limit_is_refused_naming_the_bound() {
    let catalogue = format!("rates_lb_in = [{}150,", "1, ".repeat(200_000));
    let dyno = std::fs::read_to_string(repo("vehicles/fs2019-dyno.csv")).unwrap();
    let path = car("toml-limit", &[("rates_lb_in = [150,", &catalogue)], &dyno);
    assert_design_refused(&path, &["car.toml", "limited to 524288 bytes"]);
}

/// The reader rule: a vehicle file whose size the file system does not tell (a device,
/// a FIFO) is read only up to the bound, not until memory runs out.
#[test]
fn an_endless_vehicle_file_is_cut_at_the_bound() {
    assert_design_refused(
        Path::new("/dev/zero"),
        &["/dev/zero", "over 524288 bytes", "limited to 524288 bytes"],
    );
}

/// The reader rule for the channel map: a calibration polynomial is evaluated per
/// sample; one with more coefficients than any sensor's is refused, naming the key.
#[test]
fn a_calibration_polynomial_over_the_limit_is_refused_naming_the_key() {
    let coefficients = vec!["0.001"; 40].join(", ");
    let pot = format!("fl = {{ signal = \"SHOCK_POTS.pot_fl\", polynomial = [{coefficients}] }}");
    let dyno = std::fs::read_to_string(repo("vehicles/fs2019-dyno.csv")).unwrap();
    let path = car(
        "polynomial",
        &[("fl = { signal = \"SHOCK_POTS.pot_fl\" }", &pot)],
        &dyno,
    );
    assert_design_refused(
        &path,
        &["`channels.pots.fl.polynomial`", "at most 16 coefficients"],
    );
}

/// The reader rule for `.clicks` sidecars: one that is not a clicks spec is refused
/// naming the bound, read only up to it, and quoted briefly (the whole file was read and
/// echoed into the message).
#[test]
fn a_clicks_sidecar_of_garbage_is_refused_briefly() {
    let dir = temp_dir(PREFIX, "sidecar");
    let log = dir.join("slalom.log");
    std::fs::copy(session(), &log).unwrap();
    std::fs::copy(session().with_extension("dbc"), dir.join("slalom.dbc")).unwrap();
    std::fs::write(dir.join("slalom.clicks"), "corner".repeat(50_000)).unwrap();
    let out = dir.join("reports");
    let (output, elapsed) = shocklog_within(
        &[
            "analyse",
            log.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        Duration::from_secs(30),
    );
    assert_no_panic(&output);
    let err = stderr(&output);
    assert_eq!(output.status.code(), Some(1), "{err}");
    assert!(err.contains("slalom.clicks"), "{err}");
    assert!(err.contains("at most 1024 bytes"), "{err}");
    assert!(err.len() < 1000, "{} bytes of stderr", err.len());
    assert!(elapsed < Duration::from_secs(10));
}
