//! Helpers the integration tests share: running the binary, its output, repository
//! paths, scratch directories.
// Each test crate uses its own subset of these.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn shocklog(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shocklog"))
        .args(args)
        .output()
        .expect("the shocklog binary runs")
}

pub fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

pub fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// A path in the repository.
pub fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// A scratch path `shocklog-PREFIX-PID-NAME` in the system's temp dir, not there yet.
pub fn temp_path(prefix: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shocklog-{prefix}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// [`temp_path`], created empty.
pub fn temp_dir(prefix: &str, name: &str) -> PathBuf {
    let dir = temp_path(prefix, name);
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    dir
}

/// `shocklog simulate --scenario slalom --duration 5 --out PREFIX`: a small session
/// (`PREFIX.log`, `.dbc`, `.mcap`, `.truth.json`); returns `PREFIX`.
pub fn simulate_slalom(prefix: &Path) -> PathBuf {
    let output = shocklog(&[
        "simulate",
        "--scenario",
        "slalom",
        "--duration",
        "5",
        "--out",
        prefix.to_str().expect("a UTF-8 path"),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    prefix.to_path_buf()
}

/// `shocklog ARGS` in 1 GB of address space (`ulimit -v`): an allocation past it fails
/// and the process aborts, so a claimed length that is believed shows as a crash.
pub fn shocklog_in_one_gigabyte(args: &[&str]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 1048576 && exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_shocklog"))
        .args(args)
        .output()
        .expect("sh runs")
}

/// (condition, axle, mode, direction) -> zeta from a summary.json.
pub fn zetas(summary: &Path) -> Vec<(String, f64)> {
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(summary).unwrap()).unwrap();
    let mut out = Vec::new();
    for effective in json["effective"].as_array().unwrap() {
        let condition = effective["condition"].as_str().unwrap();
        for (axle, modes) in effective["axles"].as_object().unwrap() {
            for mode in ["heave", "roll"] {
                for direction in ["compression", "rebound"] {
                    if let Some(zeta) = modes[mode][direction]["zeta"].as_f64() {
                        out.push((format!("{condition} {axle} {mode} {direction}"), zeta));
                    }
                }
            }
        }
    }
    out
}

/// `shocklog export logs/autocross.log --wide --rate 500 -o CSV`: the sample session as
/// a wide CSV; returns its text.
pub fn export_wide_csv(csv: &Path) -> String {
    let output = shocklog(&[
        "export",
        repo("logs/autocross.log").to_str().expect("a UTF-8 path"),
        "--wide",
        "--rate",
        "500",
        "-o",
        csv.to_str().expect("a UTF-8 path"),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    std::fs::read_to_string(csv).expect("the exported CSV")
}
