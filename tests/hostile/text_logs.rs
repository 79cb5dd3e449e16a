//! See `main.rs`. The text readers (candump, Vector ASC, CSV), and logs read from pipes,
//! FIFOs and stdin: nothing lost, unreadable lines counted with their line numbers, no
//! arithmetic overflow on times, bounded lines refused by name.

use crate::common::*;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const PREFIX: &str = "text";

/// Writes `bytes` to `NAME` in a fresh scratch directory.
fn scratch_file(test: &str, name: &str, bytes: &[u8]) -> PathBuf {
    let path = temp_dir(PREFIX, test).join(name);
    std::fs::write(&path, bytes).expect("a scratch file");
    path
}

fn arg(path: &Path) -> &str {
    path.to_str().expect("a UTF-8 scratch path")
}

/// `shocklog ARGS` with `input` written to its stdin by a thread.
fn shocklog_with_stdin(args: &[&str], input: Vec<u8>) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_shocklog"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the shocklog binary runs");
    let mut stdin = child.stdin.take().expect("a piped stdin");
    let writer = std::thread::spawn(move || {
        // The reader may stop early (an error); a broken pipe is then no failure here.
        let _ = stdin.write_all(&input);
    });
    let output = child.wait_with_output().expect("shocklog finishes");
    writer.join().expect("the stdin writer");
    output
}

/// `shocklog ARGS`, killed after `limit` (a FIFO opened twice would wait for ever).
fn shocklog_within(args: &[&str], limit: Duration) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_shocklog"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the shocklog binary runs");
    let started = Instant::now();
    while child.try_wait().expect("shocklog runs").is_none() {
        if started.elapsed() > limit {
            let _ = child.kill();
            panic!("shocklog {args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("shocklog finishes")
}

/// `inspect --json` of a log: its stats object.
fn inspect_json(output: &Output) -> serde_json::Value {
    let value: serde_json::Value = serde_json::from_str(&stdout(output))
        .unwrap_or_else(|e| panic!("inspect --json: {e}\n{}", stderr(output)));
    value["stats"].clone()
}

/// A small session made by the simulator: `DIR/s.log`, `s.dbc`, `s.mcap`.
fn simulated(test: &str) -> PathBuf {
    let dir = temp_dir(PREFIX, test);
    simulate_slalom(&dir.join("s"));
    dir
}

/// A log written to a scratch file and inspected, with part of it unreadable (exit 3):
/// its frame count and its unreadable lines (line number, reason). Checks that the
/// warning on stderr counts them.
fn inspect_partly_read(test: &str, name: &str, bytes: &[u8]) -> (u64, Vec<(u64, String)>) {
    let log = scratch_file(test, name, bytes);
    let o = shocklog(&["inspect", "--json", arg(&log)]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let stats = inspect_json(&o);
    let examples = stats["malformed_examples"].as_array().unwrap();
    assert_eq!(
        stats["malformed_lines"].as_u64(),
        Some(examples.len() as u64)
    );
    let examples = examples
        .iter()
        .map(|e| (e[0].as_u64().unwrap(), e[1].as_str().unwrap().to_owned()))
        .collect::<Vec<_>>();
    let plain = shocklog(&["inspect", arg(&log)]);
    let lines = stats["lines"].as_u64().unwrap();
    let warning = format!("{} of {lines} lines", examples.len());
    assert!(stderr(&plain).contains(&warning), "{}", stderr(&plain));
    (stats["frames"].as_u64().unwrap(), examples)
}

// Item 4: ASC frame lines with a negative time or a non-numeric channel.

#[test]
fn asc_lines_with_a_negative_time_or_a_non_numeric_channel_are_unreadable_lines() {
    let asc = b"date Mon Jul 10 08:30:53.850 am 2015\n\
        base hex  timestamps absolute\n\
        Begin Triggerblock\n\
        \x20  0.000000 Start of measurement\n\
        \x20  0.001000 1  123  Rx   d 1 11\n\
        \x20  -0.002000 1  123  Rx   d 1 22\n\
        \x20  0.003000 X  123  Rx   d 1 33\n\
        \x20  0.004000 1  123  Rx   d 1 44\n\
        End TriggerBlock\n";
    let (frames, unreadable) = inspect_partly_read("asc-negative", "neg.asc", asc);
    assert_eq!(frames, 2);
    assert_eq!(unreadable.len(), 2);
    assert_eq!(unreadable[0].0, 6);
    assert!(unreadable[0].1.contains("negative"), "{unreadable:?}");
    assert_eq!(unreadable[1].0, 7);
    assert!(unreadable[1].1.contains("channel"), "{unreadable:?}");
}

// Item 20: candump and ASC seconds at and beyond 2^32, negative candump times.

#[test]
fn candump_negative_times_are_unreadable_lines_with_their_numbers() {
    let log = b"(1.000000) can0 123#11\n(-2.000000) can0 123#22\n(-0.5) can0 123#33\n(3.000000) can0 123#44\n";
    let (frames, unreadable) = inspect_partly_read("candump-negative", "neg.log", log);
    assert_eq!(frames, 2);
    assert_eq!(unreadable.iter().map(|u| u.0).collect::<Vec<_>>(), [2, 3]);
    assert!(unreadable[0].1.contains("negative"), "{unreadable:?}");
}

#[test]
fn seconds_beyond_2_pow_32_name_the_bound() {
    let log = b"(4294967295.000000) can0 123#11\n(4294967296.000000) can0 123#22\n";
    let (frames, unreadable) = inspect_partly_read("candump-2-32", "big.log", log);
    assert_eq!(frames, 1);
    assert_eq!(unreadable[0].0, 2);
    assert!(
        unreadable[0].1.contains("2^32 s (4294967296 s"),
        "{unreadable:?}"
    );
    assert!(!unreadable[0].1.contains("is not `seconds.fraction`"));

    let asc = b"base hex  timestamps absolute\n4294967295.5 1 123 Rx d 1 11\n4294967296.0 1 123 Rx d 1 22\n";
    let (frames, unreadable) = inspect_partly_read("asc-2-32", "big.asc", asc);
    assert_eq!(frames, 1);
    assert_eq!(unreadable[0].0, 3);
    assert!(
        unreadable[0].1.contains("2^32 s (4294967296 s"),
        "{unreadable:?}"
    );
}

// Item 6: pipes, FIFOs and stdin read like files.

#[test]
fn a_log_piped_into_stdin_loses_no_frame() {
    let dir = simulated("stdin");
    let log = std::fs::read(dir.join("s.log")).unwrap();
    let from_file = shocklog(&["inspect", "--json", arg(&dir.join("s.log"))]);
    assert_eq!(from_file.status.code(), Some(0), "{}", stderr(&from_file));
    let frames = inspect_json(&from_file)["frames"].as_u64().unwrap();
    assert!(frames > 5000, "{frames} frames");

    let o = shocklog_with_stdin(&["inspect", "--json", "/dev/stdin"], log.clone());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let stats = inspect_json(&o);
    assert_eq!(stats["frames"].as_u64(), Some(frames));
    assert_eq!(stats["malformed_lines"], 0);

    let out = dir.join("out.csv");
    let dbc = dir.join("s.dbc");
    let o = shocklog_with_stdin(
        &["export", "/dev/stdin", "--dbc", arg(&dbc), "-o", arg(&out)],
        log,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let exported = std::fs::read_to_string(&out).unwrap();
    let o = shocklog(&[
        "export",
        arg(&dir.join("s.log")),
        "-o",
        arg(&dir.join("file.csv")),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let from_file = std::fs::read_to_string(dir.join("file.csv")).unwrap();
    assert_eq!(exported.lines().count(), from_file.lines().count());
    assert!(
        exported == from_file,
        "the export from stdin differs from the file's"
    );
}

#[test]
fn an_mcap_and_a_csv_piped_into_stdin_read_whole() {
    let dir = simulated("stdin-mcap");
    let mcap = std::fs::read(dir.join("s.mcap")).unwrap();
    let from_file = shocklog(&["inspect", "--json", arg(&dir.join("s.mcap"))]);
    assert_eq!(from_file.status.code(), Some(0), "{}", stderr(&from_file));
    let frames = inspect_json(&from_file)["frames"].as_u64().unwrap();
    let o = shocklog_with_stdin(&["inspect", "--json", "/dev/stdin"], mcap);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(inspect_json(&o)["frames"].as_u64(), Some(frames));

    // A CSV longer than the bytes detection looks at.
    let mut csv = b"time,a\n".to_vec();
    for i in 0..20_000 {
        csv.extend_from_slice(format!("{}.000,{i}\n", i).as_bytes());
    }
    let o = shocklog_with_stdin(&["inspect", "--json", "/dev/stdin"], csv);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(inspect_json(&o)["csv"]["data_rows"], 20_000);
}

#[test]
fn a_fifo_reads_like_a_file() {
    let dir = temp_dir(PREFIX, "fifo");
    let fifo = dir.join("log.fifo");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(made.success());
    let mut log = Vec::new();
    for i in 0..10_000u32 {
        log.extend_from_slice(
            format!(
                "({}.{:06}) can0 123#{:08X}\n",
                1000 + i / 1000,
                i % 1000 * 1000,
                i
            )
            .as_bytes(),
        );
    }
    assert!(log.len() > 200_000);
    let path = fifo.clone();
    // Opening a FIFO for writing blocks until the reader opens it: the writer thread
    // waits for shocklog, however many times it opens the path.
    let writer = std::thread::spawn(move || {
        let mut file = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
        let _ = file.write_all(&log);
    });
    let o = shocklog_within(&["inspect", "--json", arg(&fifo)], Duration::from_secs(30));
    writer.join().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let stats = inspect_json(&o);
    assert_eq!(stats["frames"], 10_000);
    assert_eq!(stats["lines"], 10_000);
}

// Item 7: every value export writes, the CSV reader reads, bit for bit.

#[test]
fn every_float_export_writes_reads_back_bit_exactly() {
    let values = [
        "inf",
        "-inf",
        "NaN",
        "-0",
        "0",
        "5e-324",
        "2.2250738585072014e-308",
        "0.30000000000000004",
        "1.7976931348623157e308",
        "-123456789.12345679",
    ];
    let mut csv = "time,x\n".to_owned();
    for (i, v) in values.iter().enumerate() {
        csv += &format!("{i},{v}\n");
    }
    let input = scratch_file("floats", "in.csv", csv.as_bytes());
    let dir = input.parent().unwrap().to_path_buf();
    let first = dir.join("first.csv");
    let o = shocklog(&["export", arg(&input), "-o", arg(&first)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let written = |path: &Path| -> Vec<u64> {
        std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .skip(1)
            .map(|row| {
                row.rsplit(',')
                    .next()
                    .unwrap()
                    .parse::<f64>()
                    .unwrap()
                    .to_bits()
            })
            .collect()
    };
    let expected: Vec<u64> = values
        .iter()
        .map(|v| v.parse::<f64>().unwrap().to_bits())
        .collect();
    let first_bits = written(&first);
    assert_eq!(first_bits.len(), values.len());
    for (got, (want, text)) in first_bits.iter().zip(expected.iter().zip(values)) {
        let same = got == want || (f64::from_bits(*got).is_nan() && f64::from_bits(*want).is_nan());
        assert!(same, "`{text}` exported as {}", f64::from_bits(*got));
    }
    // The export read back: its `value` column holds every value again, bit for bit.
    let second = dir.join("second.csv");
    let o = shocklog(&["export", arg(&first), "-o", arg(&second)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(written(&second), first_bits);
}

// Item 12: CSV times far apart overflow no subtraction.

#[test]
fn csv_times_far_apart_panic_nowhere() {
    let csv = b"time,pot_fl\n-5000000000,1\n5000000000,2\n0,3\n1,4\n";
    let log = scratch_file("csv-far", "far.csv", csv);
    let o = shocklog(&["inspect", arg(&log)]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(!stderr(&o).contains("overflow"), "{}", stderr(&o));
    assert!(stderr(&o).contains("line 2"), "{}", stderr(&o));
    assert!(stderr(&o).contains("line 3"), "{}", stderr(&o));
    let o = shocklog(&["inspect", "--json", arg(&log)]);
    let stats = inspect_json(&o);
    assert_eq!(stats["csv"]["data_rows"], 2);
    assert!(stats["malformed_examples"][0][1]
        .as_str()
        .unwrap()
        .contains("4294967296"));

    // Times within the bound but as far apart as it allows: inspect and analyse finish,
    // the analysis refusing the jump by name.
    let csv = b"time,pot_fl\n-4294967295,1\n4294967295,2\n";
    let log = scratch_file("csv-far-within", "far.csv", csv);
    let o = shocklog(&["inspect", arg(&log)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("(8589934590.000 s)"), "{}", stdout(&o));
    let pots = ["fl", "fr", "rl", "rr"].map(|c| format!("SHOCK_POTS.pot_{c} [mm]"));
    let mut csv = format!("time,{}\n-4294967295,1,1,1,1\n", pots.join(","));
    for i in 0..40 {
        csv += &format!("0.{i:03},1,2,3,4\n");
    }
    csv += "4294967295,1,1,1,1\n";
    let log = scratch_file("csv-far-analyse", "far.csv", csv.as_bytes());
    let out = temp_path(PREFIX, "csv-far-report");
    let o = shocklog(&["analyse", arg(&log), "--out", arg(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    assert!(stderr(&o).contains("timestamps jump"), "{}", stderr(&o));
}

#[test]
fn csv_times_in_ns_and_ms_overflow_nothing() {
    let csv = b"time [ns],a\n-9223372036854775808,1\n9223372036854775807,2\n";
    let log = scratch_file("csv-ns", "ns.csv", csv);
    let o = shocklog(&["inspect", arg(&log)]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let csv = b"time_ms,a\n99999999999999999999,1\n1,2\n2,3\n";
    let log = scratch_file("csv-ms", "ms.csv", csv);
    let o = shocklog(&["inspect", arg(&log)]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("line 2"), "{}", stderr(&o));
}

// Item 17: many columns of one name are renamed in linear time.

#[test]
fn two_thousand_columns_of_one_name_are_read_quickly() {
    let columns = 2000;
    let mut csv = "time".to_owned();
    csv += &",a".repeat(columns);
    csv += "\n";
    for t in 0..3 {
        csv += &t.to_string();
        csv += &",1".repeat(columns);
        csv += "\n";
    }
    let log = scratch_file("columns", "wide.csv", csv.as_bytes());
    let started = Instant::now();
    let o = shocklog(&["inspect", "--json", arg(&log)]);
    let took = started.elapsed();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(took < Duration::from_secs(3), "took {took:?}");
    let value: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let signals = value["signals"].as_array().unwrap();
    assert_eq!(signals.len(), columns);
    assert_eq!(signals[columns - 1]["signal"], format!("a ({columns})"));
    // One note for the renaming, not one per column.
    let notes = value["stats"]["notes"].as_array().unwrap();
    assert!(notes.len() < 20, "{} notes", notes.len());
}

// Item 20 and the bounded-line rule.

#[test]
fn a_csv_header_over_the_line_limit_is_named_as_too_long() {
    let columns = 20_000;
    let mut csv = "time".to_owned();
    for i in 0..columns {
        csv += &format!(",signal_{i}");
    }
    csv += "\n0";
    csv += &",1".repeat(columns);
    csv += "\n";
    let log = scratch_file("csv-long-header", "long.csv", csv.as_bytes());
    let o = shocklog(&["inspect", arg(&log)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let message = stderr(&o);
    assert!(message.contains("line 1"), "{message}");
    assert!(message.contains("65536"), "{message}");
    assert!(!message.contains("first 0 lines"), "{message}");
}

#[test]
fn a_long_line_without_a_newline_is_skipped_by_name() {
    let mut log = b"(1.000000) can0 123#11\n".to_vec();
    log.extend(std::iter::repeat_n(b'7', 4 << 20));
    let path = scratch_file("long-line", "long.log", &log);
    let started = Instant::now();
    let o = shocklog(&["inspect", "--json", arg(&path)]);
    assert!(started.elapsed() < Duration::from_secs(5));
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let stats = inspect_json(&o);
    assert_eq!(stats["frames"], 1);
    assert_eq!(stats["overlong_lines"], 1);
    let reason = stats["malformed_examples"][0][1].as_str().unwrap();
    assert!(
        reason.contains(&(4 << 20).to_string()) && reason.contains("65536"),
        "{reason}"
    );
}

#[test]
fn millions_of_distinct_ids_keep_statistics_for_a_bounded_number() {
    let ids = 70_000u32;
    let mut log = Vec::with_capacity(ids as usize * 30);
    for id in 0..ids {
        log.extend_from_slice(format!("(1.{:06}) can0 {:08X}#\n", id % 1_000_000, id).as_bytes());
    }
    let path = scratch_file("ids", "ids.log", &log);
    let o = shocklog(&["inspect", "--json", arg(&path)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let stats = inspect_json(&o);
    assert_eq!(stats["frames"], 70_000);
    assert_eq!(stats["per_id"].as_object().unwrap().len(), 65_536);
    assert_eq!(stats["untracked_id_frames"], 70_000 - 65_536);
    let notes = stats["notes"].to_string();
    assert!(
        notes.contains("more than 65536 distinct CAN IDs"),
        "{notes}"
    );
}

#[test]
fn infinite_pot_readings_are_left_out_like_nan_and_said() {
    // `inf` is a value since the round trip of item 7; a pot reading `inf` is no
    // position: it must be left out and said, not flow into velocities unnoticed.
    let dir = simulated("inf-pots");
    let wide = dir.join("wide.csv");
    let o = shocklog(&[
        "export",
        arg(&dir.join("s.log")),
        "--wide",
        "--rate",
        "500",
        "-o",
        arg(&wide),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&wide).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    assert!(
        lines[0]
            .split(',')
            .nth(1)
            .unwrap()
            .starts_with("SHOCK_POTS.pot_fl"),
        "{}",
        lines[0]
    );
    for line in &mut lines[100..110] {
        let mut cells: Vec<&str> = line.split(',').collect();
        cells[1] = "inf";
        *line = cells.join(",");
    }
    let damaged = dir.join("inf.csv");
    std::fs::write(&damaged, lines.join("\n") + "\n").unwrap();
    let out = dir.join("reports");
    let o = shocklog(&["analyse", arg(&damaged), "--out", arg(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("inf/summary.json")).unwrap()).unwrap();
    let fl = summary["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["role"] == "pots.fl")
        .unwrap();
    assert_eq!(fl["nan_samples"], 10, "{fl}");
    assert!(
        stdout(&o).contains("10 NaN or infinite samples in 1 runs are left out"),
        "{}",
        stdout(&o)
    );
}
