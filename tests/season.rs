//! `shocklog season` at the process boundary: the Parquet rows against `analyse`'s
//! summary of the same log, the cache across runs, a log that fails.

mod common;
use common::{shocklog, stderr, stdout, temp_dir};
use polars::prelude::*;

/// A 20 s corner session with `seed` as `DIR/NAME.log` (and its DBC; the MCAP twin
/// removed, so each session is found once).
fn simulated(dir: &std::path::Path, name: &str, seed: &str) -> std::path::PathBuf {
    let prefix = dir.join(name);
    let output = shocklog(&[
        "simulate",
        "--scenario",
        "corner",
        "--duration",
        "20",
        "--seed",
        seed,
        "--out",
        prefix.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    std::fs::remove_file(prefix.with_extension("mcap")).unwrap();
    prefix.with_extension("log")
}

fn read_parquet(path: &std::path::Path) -> DataFrame {
    ParquetReader::new(std::fs::File::open(path).unwrap())
        .finish()
        .unwrap()
}

#[test]
fn season_rows_match_analyse_and_a_second_run_analyses_nothing() {
    let base = temp_dir("season", "rows");
    let logs = base.join("logs");
    let nested = logs.join("event-2");
    std::fs::create_dir_all(&nested).unwrap();
    let first = simulated(&logs, "s1", "1");
    simulated(&nested, "s2", "2");
    let out = base.join("season");
    let run = || {
        shocklog(&[
            "season",
            logs.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let output = run();
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        stderr(&output).contains("0 sessions unchanged, 2 analysed"),
        "{}",
        stderr(&output)
    );
    assert!(
        stdout(&output).contains("2 sessions"),
        "{}",
        stdout(&output)
    );
    let frame = read_parquet(&out.join("season.parquet"));
    for column in [
        "session",
        "log",
        "start_time",
        "venue",
        "driver",
        "axle",
        "mode",
        "direction",
        "condition",
        "lap",
        "zeta",
        "low",
        "high",
        "duration_s",
        "corner_compression",
        "corner_rebound",
        "heave_compression",
        "heave_rebound",
        "high_speed_bump_pct",
    ] {
        assert!(frame.column(column).is_ok(), "{column} missing");
    }
    assert!(matches!(
        frame.column("start_time").unwrap().dtype(),
        DataType::Datetime(TimeUnit::Microseconds, Some(_))
    ));
    // The front ride compression of s1 in `all` is analyse's figure of the same log.
    let analysed = base.join("analyse");
    let output = shocklog(&[
        "analyse",
        first.to_str().unwrap(),
        "--out",
        analysed.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(analysed.join("s1/summary.json")).unwrap()).unwrap();
    let expected = summary["effective"][0]["axles"]["front"]["heave"]["compression"]["zeta"]
        .as_f64()
        .unwrap();
    let mask = frame.column("session").unwrap().str().unwrap().equal("s1")
        & frame.column("axle").unwrap().str().unwrap().equal("front")
        & frame.column("mode").unwrap().str().unwrap().equal("ride")
        & frame
            .column("direction")
            .unwrap()
            .str()
            .unwrap()
            .equal("compression")
        & frame
            .column("condition")
            .unwrap()
            .str()
            .unwrap()
            .equal("all");
    let picked = frame.filter(&mask).unwrap();
    assert_eq!(picked.height(), 1);
    let zeta = picked
        .column("zeta")
        .unwrap()
        .f64()
        .unwrap()
        .get(0)
        .unwrap();
    assert!((zeta - expected).abs() < 1e-9, "{zeta} vs {expected}");
    assert!(std::fs::read_to_string(out.join("season.html"))
        .unwrap()
        .contains("season-front.png"));

    // Unchanged: nothing analysed, the same rows.
    let output = run();
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        stderr(&output).contains("2 sessions unchanged, 0 analysed"),
        "{}",
        stderr(&output)
    );
    assert!(read_parquet(&out.join("season.parquet")).equals_missing(&frame));

    // A new log is analysed, the others not; a log that cannot be analysed is listed
    // and the rest written (exit 3).
    simulated(&nested, "s3", "3");
    std::fs::write(logs.join("broken.log"), "(1765432100.000000) can0 100#00\n").unwrap();
    let output = run();
    assert_eq!(output.status.code(), Some(3), "{}", stderr(&output));
    let message = stderr(&output);
    assert!(
        message.contains("2 sessions unchanged, 1 analysed, 1 log could not be analysed"),
        "{message}"
    );
    assert!(message.contains("broken.log"), "{message}");
    let html = std::fs::read_to_string(out.join("season.html")).unwrap();
    assert!(html.contains("broken.log"));
    let _ = std::fs::remove_dir_all(&base);
}
