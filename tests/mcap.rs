//! MCAP at the process boundary: export to MCAP and back, the DBC and vehicle taken from
//! the attachments, a damaged file read up to the damage with exit code 3.

mod common;
use common::{shocklog, stderr, temp_dir};

fn repo(path: &str) -> String {
    common::repo(path).display().to_string()
}

use std::process::Output;

fn inspect_json(path: &str) -> (serde_json::Value, Output) {
    let output = shocklog(&["inspect", path, "--json"]);
    let json = serde_json::from_slice(&output.stdout).unwrap_or(serde_json::Value::Null);
    (json, output)
}

#[test]
fn export_to_mcap_reads_back_with_the_attached_dbc_and_the_same_frames() {
    let dir = temp_dir("mcap", "export");
    let out = dir.join("fixture.mcap").display().to_string();
    let output = shocklog(&["export", &repo("fixtures/small.log"), "-o", &out]);
    assert!(
        output.status.code() == Some(0) || output.status.code() == Some(3),
        "{}",
        stderr(&output)
    );
    let (log, _) = inspect_json(&repo("fixtures/small.log"));
    // Alone in its folder: the DBC comes from the attachment.
    let (mcap, output) = inspect_json(&out);
    assert!(
        mcap["dbc"].as_str().unwrap().contains("attached small.dbc"),
        "{}",
        stderr(&output)
    );
    assert_eq!(mcap["stats"]["frames"], log["stats"]["frames"]);
    assert_eq!(mcap["stats"]["per_id"], log["stats"]["per_id"]);
    assert_eq!(mcap["signals"], log["signals"]);
    assert_eq!(mcap["stats"]["mcap"]["summary"], "present");
}

#[test]
fn a_simulated_mcap_analyses_like_its_candump_log_with_vehicle_and_clicks_attached() {
    let dir = temp_dir("mcap", "simulate");
    let prefix = dir.join("run").display().to_string();
    let output = shocklog(&[
        "simulate",
        "--scenario",
        "slalom",
        "--duration",
        "20",
        "--clicks",
        // Per-axle keys over the both-axle one, read back from the sidecar (the log)
        // and the metadata record (the MCAP alone).
        "front.corner=5/6,rear.corner=4/3,heave=none",
        "--out",
        &prefix,
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    // Only the MCAP in its own folder: no DBC, vehicle or clicks file beside it.
    let alone = temp_dir("mcap", "simulate-alone");
    std::fs::copy(format!("{prefix}.mcap"), alone.join("run.mcap")).unwrap();
    let reports = dir.join("reports").display().to_string();
    let from_mcap = shocklog(&[
        "analyse",
        &alone.join("run.mcap").display().to_string(),
        "--out",
        &reports,
    ]);
    assert!(from_mcap.status.success(), "{}", stderr(&from_mcap));
    let mcap_summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("reports/run/summary.json")).unwrap())
            .unwrap();
    let from_log = shocklog(&["analyse", &format!("{prefix}.log"), "--out", &reports]);
    assert!(from_log.status.success(), "{}", stderr(&from_log));
    let log_summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("reports/run/summary.json")).unwrap())
            .unwrap();
    assert_eq!(mcap_summary["clicks"], log_summary["clicks"]);
    for (axle, compression, rebound) in [("front", 5, 6), ("rear", 4, 3)] {
        let clicks = &mcap_summary["clicks"][axle];
        assert_eq!(clicks["corner"]["compression"], compression, "{axle}");
        assert_eq!(clicks["corner"]["rebound"], rebound, "{axle}");
        assert_eq!(clicks["heave"], serde_json::Value::Null, "{axle}");
    }
    assert_eq!(mcap_summary["effective"], log_summary["effective"]);
    assert_eq!(mcap_summary["histograms"], log_summary["histograms"]);
}

#[test]
fn a_cut_mcap_gives_what_is_before_the_cut_and_exit_3() {
    let dir = temp_dir("mcap", "cut");
    let prefix = dir.join("run").display().to_string();
    assert!(shocklog(&[
        "simulate",
        "--scenario",
        "corner",
        "--duration",
        "20",
        "--out",
        &prefix
    ])
    .status
    .success());
    let bytes = std::fs::read(format!("{prefix}.mcap")).unwrap();
    let (whole, _) = inspect_json(&format!("{prefix}.mcap"));
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let (json, output) = inspect_json(&cut.display().to_string());
    assert_eq!(output.status.code(), Some(3), "{}", stderr(&output));
    let err = stderr(&output);
    assert!(err.contains("is damaged") && err.contains("cut"), "{err}");
    let frames = json["stats"]["frames"].as_u64().unwrap();
    let all = whole["stats"]["frames"].as_u64().unwrap();
    assert!(frames > all / 3 && frames < all, "{frames} of {all}");
    // The DBC attachment sits at the start, so the cut file still decodes.
    assert!(json["dbc"].as_str().unwrap().contains("attached"));
}
