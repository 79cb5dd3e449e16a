//! Strings from input on the terminal (issue 13 item 11), JSON-only MCAP logs without a
//! DBC (item 19), messages and exit codes of the command line (item 20): a missing log,
//! numeric flags that are not numbers.

use crate::common::*;
use std::path::{Path, PathBuf};
use std::process::Output;

const PREFIX: &str = "terminal";
const ESC: u8 = 0x1b;

/// A minimal MCAP as another tool might write it: no chunks, no summary, records one
/// after the other (the layout of the MCAP specification).
struct McapBytes {
    bytes: Vec<u8>,
}

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

fn put_str(out: &mut Vec<u8>, text: &str) {
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(text.as_bytes());
}

fn put_map(out: &mut Vec<u8>, entries: &[(&str, &str)]) {
    let mut body = Vec::new();
    for (key, value) in entries {
        put_str(&mut body, key);
        put_str(&mut body, value);
    }
    out.extend_from_slice(&(body.len() as u32).to_le_bytes());
    out.extend_from_slice(&body);
}

impl McapBytes {
    fn new() -> McapBytes {
        let mut mcap = McapBytes {
            bytes: MAGIC.to_vec(),
        };
        mcap.record(0x01, |r| {
            put_str(r, "");
            put_str(r, "hostile test writer");
        });
        mcap
    }

    fn record(&mut self, opcode: u8, body: impl FnOnce(&mut Vec<u8>)) {
        let mut data = Vec::new();
        body(&mut data);
        self.bytes.push(opcode);
        self.bytes
            .extend_from_slice(&(data.len() as u64).to_le_bytes());
        self.bytes.extend_from_slice(&data);
    }

    fn schema(&mut self, id: u16, name: &str, encoding: &str, data: &[u8]) {
        self.record(0x03, |r| {
            r.extend_from_slice(&id.to_le_bytes());
            put_str(r, name);
            put_str(r, encoding);
            r.extend_from_slice(&(data.len() as u32).to_le_bytes());
            r.extend_from_slice(data);
        });
    }

    fn channel(&mut self, id: u16, schema: u16, topic: &str, encoding: &str) {
        self.record(0x04, |r| {
            r.extend_from_slice(&id.to_le_bytes());
            r.extend_from_slice(&schema.to_le_bytes());
            put_str(r, topic);
            put_str(r, encoding);
            put_map(r, &[]);
        });
    }

    fn message(&mut self, channel: u16, sequence: u32, time_ns: u64, data: &[u8]) {
        self.record(0x05, |r| {
            r.extend_from_slice(&channel.to_le_bytes());
            r.extend_from_slice(&sequence.to_le_bytes());
            r.extend_from_slice(&time_ns.to_le_bytes());
            r.extend_from_slice(&time_ns.to_le_bytes());
            r.extend_from_slice(data);
        });
    }

    fn metadata(&mut self, name: &str, entries: &[(&str, &str)]) {
        self.record(0x0C, |r| {
            put_str(r, name);
            put_map(r, entries);
        });
    }

    fn attachment(&mut self, name: &str, media_type: &str, data: &[u8]) {
        self.record(0x09, |r| {
            r.extend_from_slice(&0u64.to_le_bytes());
            r.extend_from_slice(&0u64.to_le_bytes());
            put_str(r, name);
            put_str(r, media_type);
            r.extend_from_slice(&(data.len() as u64).to_le_bytes());
            r.extend_from_slice(data);
            // 0: no CRC computed.
            r.extend_from_slice(&0u32.to_le_bytes());
        });
    }

    fn finish(mut self) -> Vec<u8> {
        self.record(0x0F, |r| r.extend_from_slice(&0u32.to_le_bytes()));
        self.record(0x02, |r| {
            r.extend_from_slice(&0u64.to_le_bytes());
            r.extend_from_slice(&0u64.to_le_bytes());
            r.extend_from_slice(&0u32.to_le_bytes());
        });
        self.bytes.extend_from_slice(MAGIC);
        self.bytes
    }
}

const TOPIC: &str = "/pots\x1b[2J";
const SCHEMA: &str = "Pots\x1b]52;c;aGFjaw==\x07";
const ENCODING: &str = "proto\x1b[5m";
const META_NAME: &str = "rig\x1b[1m";
const META_KEY: &str = "driver\x1b[31m";
const META_VALUE: &str = "A. N. Other\x1b]0;owned\x07 \u{9b}31m";
const ATTACHMENT: &str = "notes\x1b[2J.txt";

/// An MCAP whose every string carries escape sequences: a JSON channel of two signals,
/// a channel in an encoding shocklog does not read, metadata and an attachment.
fn hostile_mcap() -> Vec<u8> {
    let mut mcap = McapBytes::new();
    let schema = br#"{"type":"object","properties":{"fl":{"type":"number","unit":"mm\u001b[2J"},"fr":{"type":"number"}}}"#;
    mcap.schema(1, SCHEMA, "jsonschema", schema);
    mcap.channel(1, 1, TOPIC, "json");
    mcap.channel(2, 0, "/other", ENCODING);
    mcap.metadata(META_NAME, &[(META_KEY, META_VALUE)]);
    mcap.attachment(ATTACHMENT, "text/plain", b"hello");
    for k in 0..50u32 {
        let payload = format!(r#"{{"fl":{},"fr":{}}}"#, f64::from(k) * 0.5, 10 - k as i32);
        mcap.message(
            1,
            k,
            1_000_000_000 + u64::from(k) * 10_000_000,
            payload.as_bytes(),
        );
        mcap.message(2, k, 1_000_000_000 + u64::from(k) * 10_000_000, b"\x08\x01");
    }
    mcap.finish()
}

/// Neither stream holds a raw ESC (or any C0 control but newline, DEL, a C1 control),
/// and no line was forged by a newline inside a name (`NAME` holds `\nerror: forged`).
fn assert_nothing_obeyed(what: &str, output: &Output) {
    for (stream, bytes) in [("stdout", &output.stdout), ("stderr", &output.stderr)] {
        let forged = String::from_utf8_lossy(bytes)
            .lines()
            .any(|l| l.starts_with("error: forged"));
        assert!(
            !forged,
            "{what}: a line forged on {stream}:\n{}",
            String::from_utf8_lossy(bytes)
        );
        let raw = bytes
            .iter()
            .position(|&b| b == ESC || (b < 0x20 && b != b'\n') || b == 0x7f);
        let text = String::from_utf8_lossy(bytes);
        let c1 = text.chars().any(|c| ('\u{80}'..='\u{9f}').contains(&c));
        assert!(
            raw.is_none() && !c1,
            "{what}: a raw control on {stream} at {raw:?}:\n{text}"
        );
    }
}

fn hostile_file(dir: &Path) -> PathBuf {
    let path = dir.join("hostile.mcap");
    std::fs::write(&path, hostile_mcap()).unwrap();
    path
}

#[test]
fn inspect_shows_mcap_strings_escaped_and_lists_json_signals_without_a_dbc() {
    let dir = temp_dir(PREFIX, "inspect");
    let path = hostile_file(&dir);
    let output = shocklog(&["inspect", path.to_str().unwrap()]);
    assert_nothing_obeyed("inspect", &output);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = stdout(&output);
    for shown in [
        "/pots\\u{1b}[2J",
        "Pots\\u{1b}]52;c;aGFjaw==\\u{7}",
        "proto\\u{1b}[5m",
        "rig\\u{1b}[1m",
        "driver\\u{1b}[31m=A. N. Other\\u{1b}]0;owned\\u{7} \\u{9b}31m",
        "notes\\u{1b}[2J.txt",
    ] {
        assert!(text.contains(shown), "`{shown}` in:\n{text}");
    }
    // Item 19: the JSON channel's numbers are signals, listed as `--json` lists them.
    let signals = text.split("\nSignals\n").nth(1).unwrap_or_default();
    assert!(
        signals.contains("pots\\u{1b}[2J.fl") && signals.contains("mm\\u{1b}[2J"),
        "{text}"
    );
    assert!(signals.contains("pots\\u{1b}[2J.fr"), "{text}");
    assert!(
        signals
            .lines()
            .any(|l| l.contains(".fl") && l.contains(" 50 ")),
        "50 samples of fl: {text}"
    );
    assert!(
        text.contains("dbc: none") && !text.contains("give --dbc"),
        "a DBC is not wanted when there are no raw frames: {text}"
    );
}

#[test]
fn inspect_json_keeps_the_original_strings_json_escaped() {
    let dir = temp_dir(PREFIX, "json");
    let path = hostile_file(&dir);
    let output = shocklog(&["inspect", path.to_str().unwrap(), "--json"]);
    assert_nothing_obeyed("inspect --json", &output);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        !stdout(&output).contains("\\u{1b}"),
        "JSON is not terminal-escaped as well"
    );
    // serde_json leaves C1 controls raw; they are `\u` escapes here (the same value).
    assert!(!stdout(&output).contains('\u{9b}'), "{}", stdout(&output));
    assert!(
        stdout(&output).contains("\\u009b31m"),
        "{}",
        stdout(&output)
    );
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let mcap = &json["stats"]["mcap"];
    assert_eq!(mcap["channels"][0]["topic"], TOPIC);
    assert_eq!(mcap["channels"][0]["schema"], SCHEMA);
    assert_eq!(mcap["channels"][1]["message_encoding"], ENCODING);
    assert_eq!(mcap["metadata"][0]["name"], META_NAME);
    assert_eq!(mcap["metadata"][0]["entries"][META_KEY], META_VALUE);
    assert_eq!(mcap["attachments"][0]["name"], ATTACHMENT);
    let names: Vec<&str> = json["signals"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["signal"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["pots\x1b[2J.fl", "pots\x1b[2J.fr"]);
}

/// A candump session with its DBC: `simulate` writes PREFIX.log and PREFIX.dbc.
fn simulated(dir: &Path) -> PathBuf {
    simulate_slalom(&dir.join("run"))
}

/// The built-in car, named with an escape sequence and a line break.
fn hostile_vehicle(dir: &Path) -> PathBuf {
    let name = "name = \"FS2019 (paper)\"";
    assert!(shocklog_vehicle::DEFAULT_VEHICLE_TOML.contains(name));
    let toml = shocklog_vehicle::DEFAULT_VEHICLE_TOML.replacen(
        name,
        "name = \"\\u001b[2Jcar\\nforged\"",
        1,
    );
    std::fs::write(dir.join("car.toml"), toml).unwrap();
    std::fs::write(
        dir.join("fs2019-dyno.csv"),
        shocklog_vehicle::DEFAULT_DYNO_CSV,
    )
    .unwrap();
    dir.join("car.toml")
}

const NAME: &str = "lap\x1b[2J\x1b]52;c;aGk=\x07\rone\nerror: forged";

#[test]
fn a_log_named_with_escapes_is_shown_escaped_by_every_command() {
    let dir = temp_dir(PREFIX, "name");
    let prefix = simulated(&dir);
    let log = dir.join(format!("{NAME}.log"));
    std::fs::copy(prefix.with_extension("log"), &log).unwrap();
    std::fs::copy(
        prefix.with_extension("dbc"),
        dir.join(format!("{NAME}.dbc")),
    )
    .unwrap();
    let log = log.to_str().unwrap();

    let output = shocklog(&["inspect", log]);
    assert_nothing_obeyed("inspect", &output);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        stdout(&output).contains("lap\\u{1b}[2J"),
        "{}",
        stdout(&output)
    );

    let csv = dir.join(format!("{NAME}.csv"));
    let output = shocklog(&["export", log, "-o", csv.to_str().unwrap()]);
    assert_nothing_obeyed("export", &output);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        stderr(&output).contains("lap\\u{1b}[2J"),
        "{}",
        stderr(&output)
    );

    let car = hostile_vehicle(&dir);
    let car = car.to_str().unwrap();
    let output = shocklog(&["design", "--vehicle", car]);
    assert_nothing_obeyed("design", &output);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        stdout(&output).starts_with("shocklog design: \\u{1b}[2Jcar\\nforged\n"),
        "{}",
        stdout(&output)
    );

    let output = shocklog(&["design", "--vehicle", car, "--json"]);
    assert_nothing_obeyed("design --json", &output);
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(json["vehicle"], "\x1b[2Jcar\nforged");

    let reports = dir.join("reports");
    let output = shocklog(&[
        "analyse",
        log,
        "--vehicle",
        car,
        "--out",
        reports.to_str().unwrap(),
    ]);
    assert_nothing_obeyed("analyse", &output);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        stdout(&output).contains("vehicle \\u{1b}[2Jcar\\nforged,"),
        "{}",
        stdout(&output)
    );
    // (How the session folder is named from the log is not this test's business.)
    assert!(
        stdout(&output).starts_with("session lap"),
        "{}",
        stdout(&output)
    );
    // The name's own line break is shown, not obeyed: no line can be forged.
    let message = stderr(&output);
    assert!(message.contains("lap\\u{1b}[2J"), "{message}");
    assert!(message.contains("\\rone\\nerror: forged"), "{message}");
    for text in [stdout(&output), message] {
        assert!(
            !text.lines().any(|l| l.starts_with("error: forged")),
            "{text}"
        );
    }

    let other = prefix.with_extension("log");
    let output = shocklog(&[
        "compare",
        log,
        other.to_str().unwrap(),
        "--out",
        reports.to_str().unwrap(),
    ]);
    assert_nothing_obeyed("compare", &output);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        stdout(&output).starts_with("compare lap"),
        "{}",
        stdout(&output)
    );

    // A failing run: the error names the file, escaped.
    let missing = dir.join(format!("gone {NAME}.log"));
    for command in [
        &["inspect", missing.to_str().unwrap()][..],
        &[
            "analyse",
            missing.to_str().unwrap(),
            "--out",
            reports.to_str().unwrap(),
        ],
    ] {
        let output = shocklog(command);
        assert_nothing_obeyed("a missing log", &output);
        assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
        let message = stderr(&output);
        assert!(message.contains("gone lap\\u{1b}[2J"), "{message}");
        assert!(message.contains("No such file"), "{message}");
    }
}

#[test]
fn a_usage_error_shows_the_value_escaped() {
    let output = shocklog(&["design", "--velocity", "\x1b[2J25"]);
    assert_nothing_obeyed("design --velocity", &output);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("\\u{1b}[2J25"),
        "{}",
        stderr(&output)
    );
}

/// The simulated session decoded to `time_s,signal,value` (its DBC beside it).
fn decoded_long_form(prefix: &Path) -> String {
    let csv = prefix.with_extension("csv");
    let output = shocklog(&[
        "export",
        prefix.with_extension("log").to_str().unwrap(),
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    std::fs::read_to_string(csv).unwrap()
}

/// The decoded session as an MCAP of JSON channels only (one per DBC message, as
/// Foxglove plots them): no raw frames, no DBC anywhere.
fn json_only_mcap(long_form: &str) -> (Vec<u8>, usize) {
    use std::collections::BTreeMap;
    /// A message's values at one time: (signal, value as written).
    type Values<'a> = Vec<(&'a str, &'a str)>;
    // message -> time -> values
    let mut messages: BTreeMap<&str, BTreeMap<&str, Values>> = BTreeMap::new();
    let mut samples = 0;
    for line in long_form.lines().skip(1) {
        let mut fields = line.split(',');
        let (Some(time), Some(name), Some(value)) = (fields.next(), fields.next(), fields.next())
        else {
            panic!("a long-form line: {line}");
        };
        let (message, signal) = name.split_once('.').unwrap();
        messages
            .entry(message)
            .or_default()
            .entry(time)
            .or_default()
            .push((signal, value));
        samples += 1;
    }
    let mut mcap = McapBytes::new();
    let mut records = Vec::new();
    for (k, (message, times)) in messages.iter().enumerate() {
        let id = k as u16 + 1;
        mcap.schema(id, message, "jsonschema", br#"{"type":"object"}"#);
        mcap.channel(id, id, &format!("/{message}"), "json");
        for (time, values) in times {
            let (s, ns) = time.split_once('.').unwrap();
            let time_ns: u64 = s.parse::<u64>().unwrap() * 1_000_000_000
                + format!("{ns:0<9}").parse::<u64>().unwrap();
            let body: Vec<String> = values.iter().map(|(n, v)| format!("\"{n}\":{v}")).collect();
            records.push((time_ns, id, format!("{{{}}}", body.join(","))));
        }
    }
    records.sort();
    for (sequence, (time_ns, id, payload)) in records.iter().enumerate() {
        mcap.message(*id, sequence as u32, *time_ns, payload.as_bytes());
    }
    (mcap.finish(), samples)
}

#[test]
fn a_json_only_mcap_is_inspected_exported_and_analysed_without_a_dbc() {
    let dir = temp_dir(PREFIX, "json-only");
    let prefix = simulated(&dir);
    let long_form = decoded_long_form(&prefix);
    let (bytes, samples) = json_only_mcap(&long_form);
    let alone = temp_dir(PREFIX, "json-only-alone");
    let mcap = alone.join("session.mcap");
    std::fs::write(&mcap, bytes).unwrap();
    let mcap = mcap.to_str().unwrap();

    let output = shocklog(&["inspect", mcap]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(text.contains("\nSignals\n"), "{text}");
    let first = long_form.lines().nth(1).unwrap().split(',').nth(1).unwrap();
    assert!(text.contains(first), "{first} listed: {text}");

    let csv = alone.join("back.csv");
    let output = shocklog(&["export", mcap, "-o", csv.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(!stderr(&output).contains("DBC"), "{}", stderr(&output));
    let back = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(back.lines().count() - 1, samples, "every sample exported");

    let reports = alone.join("reports");
    let output = shocklog(&["analyse", mcap, "--out", reports.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        stdout(&output).starts_with("session session:"),
        "{}",
        stdout(&output)
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(reports.join("session/summary.json")).unwrap())
            .unwrap();
    assert!(summary["duration_s"].as_f64().unwrap() > 4.5, "{summary}");
}

#[test]
fn raw_frames_without_a_dbc_say_how_many_and_on_which_topic() {
    let dir = temp_dir(PREFIX, "raw-only");
    let prefix = simulated(&dir);
    // The log alone: no DBC beside it, so the MCAP holds raw frames only.
    let alone = temp_dir(PREFIX, "raw-only-alone");
    let log = alone.join("raw.log");
    std::fs::copy(prefix.with_extension("log"), &log).unwrap();
    let mcap = alone.join("raw.mcap");
    let output = shocklog(&[
        "export",
        log.to_str().unwrap(),
        "-o",
        mcap.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let frames: u64 = stderr(&output)
        .split(" (")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("a frame count: {}", stderr(&output)));
    let expected = format!("{frames} raw CAN frames on `/can/can0` need a DBC");
    for command in [
        vec![
            "analyse",
            mcap.to_str().unwrap(),
            "--out",
            alone.to_str().unwrap(),
        ],
        vec!["export", mcap.to_str().unwrap(), "-o", "/nonexistent/x.csv"],
    ] {
        let output = shocklog(&command);
        assert_eq!(output.status.code(), Some(1), "{command:?}");
        let message = stderr(&output);
        assert!(message.contains(&expected), "{command:?}: {message}");
        assert!(message.contains("--dbc FILE"), "{message}");
    }
}

#[test]
fn a_missing_or_unreadable_log_is_named_before_anything_about_dbcs() {
    let dir = temp_dir(PREFIX, "missing");
    let (out_mcap, out_csv) = (dir.join("out.mcap"), dir.join("out.csv"));
    let (mcap, csv) = (out_mcap.to_str().unwrap(), out_csv.to_str().unwrap());
    let reports = dir.join("reports");
    let reports = reports.to_str().unwrap();
    let missing = dir.join("nosuch.log");
    let missing = missing.to_str().unwrap();
    let folder = dir.to_str().unwrap();
    let gone = "No such file";
    for (command, reason) in [
        (vec!["inspect", missing], gone),
        (vec!["export", missing, "-o", csv], gone),
        (vec!["export", missing, "-o", mcap], gone),
        (vec!["analyse", missing, "--out", reports], gone),
        (vec!["compare", missing, missing, "--out", reports], gone),
        (vec!["inspect", folder], "Is a directory"),
        (vec!["export", folder, "-o", csv], "Is a directory"),
        (vec!["export", folder, "-o", mcap], "Is a directory"),
        (vec!["analyse", folder, "--out", reports], "Is a directory"),
        // Before the bus is opened (this machine's kernel has no SocketCAN at all).
        #[cfg(target_os = "linux")]
        (vec!["replay", missing, "--iface", "lo"], gone),
    ] {
        let output = shocklog(&command);
        assert_eq!(output.status.code(), Some(1), "{command:?}");
        let message = stderr(&output);
        assert!(message.contains(reason), "{command:?}: {message}");
        assert!(!message.contains("DBC"), "{command:?}: {message}");
        assert!(stdout(&output).is_empty());
    }
    assert!(!out_mcap.exists() && !out_csv.exists(), "nothing written");
}

#[test]
fn numeric_flags_refuse_nan_infinity_and_meaningless_negatives_as_usage_errors() {
    let simulate = ["simulate", "--scenario", "slalom", "--out", "x"];
    let with = |head: &[&'static str], flag: &'static str| {
        let mut command = head.to_vec();
        command.push(flag);
        (command, flag)
    };
    let mut cases = vec![
        with(&["design"], "--velocity"),
        with(&simulate, "--duration"),
        with(&simulate, "--pot-rate"),
        with(&simulate, "--imu-rate"),
        with(&["export", "a.log", "-o", "a.csv", "--wide"], "--rate"),
    ];
    if cfg!(target_os = "linux") {
        cases.push(with(&["replay", "a.log", "--iface", "vcan0"], "--speed"));
        cases.push(with(
            &["capture", "--iface", "vcan0", "--out", "a.mcap"],
            "--duration",
        ));
    }
    for (command, flag) in &cases {
        for value in ["NaN", "inf", "-inf", "-5"] {
            let mut args = command.clone();
            args.push(value);
            let output = shocklog(&args);
            let message = stderr(&output);
            assert_eq!(output.status.code(), Some(2), "{args:?}: {message}");
            assert!(message.contains(flag), "{args:?} names {flag}: {message}");
            assert!(
                message.contains(value),
                "{args:?} shows the value: {message}"
            );
            assert!(stdout(&output).is_empty());
        }
    }
    // Counts: a negative one names its flag too (it was "unexpected argument '-1'").
    let mut counts = vec![
        with(&simulate, "--seed"),
        with(&["analyse", "a.log"], "--jobs"),
    ];
    if cfg!(target_os = "linux") {
        let capture = ["capture", "--iface", "vcan0", "--out", "a.mcap"];
        counts.push(with(&capture, "--frames"));
        counts.push(with(&capture, "--receive-buffer"));
    }
    for (command, flag) in &counts {
        let mut args = command.clone();
        args.push("-1");
        let output = shocklog(&args);
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {message}");
        assert!(
            message.contains(flag) && message.contains("'-1'"),
            "{args:?}: {message}"
        );
    }
}

/// Regression: with no SocketCAN in the kernel, `capture` said "Address family not
/// supported by protocol" twice (in its message and again as the message's source). On
/// a kernel without AF_CAN, as where this was written, capturing on `lo` fails opening
/// the socket; on one with it, binding a CAN socket to `lo` fails another way: neither
/// says an OS error twice, and neither writes the capture.
#[cfg(target_os = "linux")]
#[test]
fn a_capture_that_cannot_open_its_socket_says_the_os_error_once() {
    let dir = temp_dir(PREFIX, "capture");
    let out = dir.join("bench.mcap");
    let output = shocklog(&[
        "capture",
        "--iface",
        "lo",
        "--out",
        out.to_str().unwrap(),
        "--duration",
        "0.2",
        "--no-live",
    ]);
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(1), "{message}");
    assert_eq!(message.matches("(os error").count(), 1, "{message}");
    if message.contains("no SocketCAN") {
        assert!(message.contains("modprobe can can-raw"), "{message}");
    }
    assert!(!out.exists(), "nothing captured, nothing written");
}

#[test]
fn mcap_export_of_json_channels_alone_is_refused_not_emptied() {
    // MCAP export writes CAN frames; an MCAP of decoded JSON channels has none, so the
    // export would write an empty file and drop every sample while saying "wrote".
    let dir = temp_dir(PREFIX, "json-to-mcap");
    let log = hostile_file(&dir);
    let out = dir.join("again.mcap");
    std::fs::write(&out, b"earlier").unwrap();
    let output = shocklog(&["export", log.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    let message = stderr(&output);
    assert!(
        message.contains("50 decoded (JSON) messages on 1 channel(s) and no CAN frames")
            && message.contains(".parquet"),
        "{message}"
    );
    assert_eq!(
        std::fs::read(&out).unwrap(),
        b"earlier",
        "the earlier file kept"
    );
    assert_nothing_obeyed("export to MCAP", &output);
}
