//! See `main.rs`. Outputs: an output over an input is refused, every file is written
//! whole or not at all, never through a symlink and never outside `--out`, and two runs
//! into one folder never mix; Parquet carries the exact integer `time_ns`. Unix only:
//! the cases are symlinks, hard links and inodes.
#![cfg(unix)]

use crate::common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

const PREFIX: &str = "outputs";

/// A small simulated session (`slalom.log`, `.dbc`, `.mcap`), made once for the module.
fn session() -> &'static Path {
    static SESSION: OnceLock<PathBuf> = OnceLock::new();
    SESSION.get_or_init(|| {
        let dir = temp_dir(PREFIX, "session");
        simulate_slalom(&dir.join("slalom"));
        dir
    })
}

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// The names in a folder, hidden ones included, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn copy(from: &Path, to: &Path) {
    std::fs::copy(from, to).unwrap();
}

/// The smallest DBC: one message of two 16-bit signals in 0.01 mm.
const DBC: &str = "VERSION \"\"\n\nNS_ :\n\nBS_:\n\nBU_: ECU\n\nBO_ 256 POTS: 4 ECU\n SG_ FL : 0|16@1+ (0.01,0) [0|0] \"mm\" ECU\n SG_ FR : 16|16@1+ (0.01,0) [0|0] \"mm\" ECU\n";

#[test]
fn export_over_its_own_input_is_refused_and_the_input_kept() {
    let dir = temp_dir(PREFIX, "self");
    let mcap = dir.join("self.mcap");
    copy(&session().join("slalom.mcap"), &mcap);
    let before = std::fs::read(&mcap).unwrap();
    let o = shocklog(&["export", s(&mcap), "-o", s(&mcap)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is the input"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&mcap).unwrap(),
        before,
        "the input is untouched"
    );

    // Through a symlink to the log: the same file.
    let link = dir.join("L.mcap");
    std::os::unix::fs::symlink(&mcap, &link).unwrap();
    let o = shocklog(&["export", s(&mcap), "-o", s(&link)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let message = stderr(&o);
    assert!(
        message.contains("L.mcap") && message.contains("self.mcap"),
        "{message}"
    );
    assert_eq!(std::fs::read(&mcap).unwrap(), before);
    assert!(std::fs::symlink_metadata(&link).unwrap().is_symlink());

    // A CSV exported over itself, and to Parquet over a hard link: refused too.
    let csv = dir.join("x.csv");
    let text = "time_s,pot\n0.000,1.5\n0.001,1.6\n0.002,1.7\n";
    std::fs::write(&csv, text).unwrap();
    let o = shocklog(&["export", s(&csv), "-o", s(&csv)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), text);
    let hard = dir.join("x.parquet");
    std::fs::hard_link(&csv, &hard).unwrap();
    let o = shocklog(&["export", s(&csv), "-o", s(&hard)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), text);

    // The DBC is an input of an MCAP export too.
    let log = dir.join("run.log");
    copy(&session().join("slalom.log"), &log);
    let dbc = dir.join("run.mcap");
    copy(&session().join("slalom.dbc"), &dbc);
    let dbc_bytes = std::fs::read(&dbc).unwrap();
    let o = shocklog(&["export", s(&log), "--dbc", s(&dbc), "-o", s(&dbc)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(std::fs::read(&dbc).unwrap(), dbc_bytes);
}

#[test]
fn a_failed_export_leaves_the_earlier_output_and_no_empty_file() {
    let dir = temp_dir(PREFIX, "failed");
    // Two samples a hundred years apart: the `--wide` guard refuses the grid.
    let log = dir.join("jump.csv");
    std::fs::write(&log, "time_s,pot\n0.0,1\n0.001,2\n3155760000.0,3\n").unwrap();
    let earlier = dir.join("out.csv");
    std::fs::write(&earlier, "earlier export\n").unwrap();
    let o = shocklog(&[
        "export",
        s(&log),
        "-o",
        s(&earlier),
        "--wide",
        "--rate",
        "1000",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("timestamps jump"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(&earlier).unwrap(),
        "earlier export\n"
    );
    // A new output that fails is not left behind empty, nor any temporary file.
    let o = shocklog(&[
        "export",
        s(&log),
        "-o",
        s(&dir.join("new.parquet")),
        "--wide",
        "--rate",
        "1000",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(names(&dir), ["jump.csv", "out.csv"]);

    // An MCAP export that cannot read its log (not a CAN log at all) keeps the earlier
    // MCAP.
    let garbage = dir.join("garbage.log");
    std::fs::write(&garbage, [0xffu8; 64]).unwrap();
    let earlier_mcap = dir.join("out.mcap");
    std::fs::write(&earlier_mcap, "earlier mcap").unwrap();
    let o = shocklog(&["export", s(&garbage), "-o", s(&earlier_mcap)]);
    assert_ne!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(&earlier_mcap).unwrap(),
        "earlier mcap"
    );
    assert_eq!(
        names(&dir),
        ["garbage.log", "jump.csv", "out.csv", "out.mcap"]
    );
}

fn parquet(path: &Path) -> polars::prelude::DataFrame {
    use polars::prelude::SerReader as _;
    polars::prelude::ParquetReader::new(std::fs::File::open(path).unwrap())
        .finish()
        .unwrap()
}

fn int64_column(frame: &polars::prelude::DataFrame, name: &str) -> Vec<i64> {
    frame
        .column(name)
        .unwrap()
        .i64()
        .unwrap()
        .into_no_null_iter()
        .collect()
}

#[test]
fn parquet_time_ns_is_exact_for_frames_50_ns_apart() {
    use shocklog_ingest::frame::Frame;
    use shocklog_ingest::mcap::writer::{LogWriter, WriterSettings};
    let dir = temp_dir(PREFIX, "time-ns");
    let dbc = shocklog_ingest::dbc::Dbc::from_bytes(DBC.as_bytes(), "test DBC").unwrap();
    let start: i64 = 1_700_000_000_123_456_789;
    let mut bytes = std::io::Cursor::new(Vec::new());
    let mut writer = LogWriter::new(
        &mut bytes,
        &WriterSettings::default(),
        Some((&dbc, "pots.dbc", DBC.as_bytes())),
    )
    .unwrap();
    for k in 0..10 {
        let mut frame = Frame::new(start + k * 50, 256, false);
        frame.len = 4;
        frame.data[..4].copy_from_slice(&[k as u8, 0, 0, 1]);
        writer.frame(&frame).unwrap();
    }
    writer.finish().unwrap();
    let mcap = dir.join("fast.mcap");
    std::fs::write(&mcap, bytes.into_inner()).unwrap();
    let out = dir.join("fast.parquet");
    let o = shocklog(&["export", s(&mcap), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let frame = parquet(&out);
    assert_eq!(
        frame.get_column_names(),
        ["time_ns", "time_s", "signal", "value"]
    );
    let mut times = int64_column(&frame, "time_ns");
    assert_eq!(times.len(), 20, "two signals, ten frames");
    times.dedup();
    let expected: Vec<i64> = (0..10).map(|k| start + k * 50).collect();
    assert_eq!(times, expected);

    // The wide form (1 MHz, one row over 450 ns): its time exact too.
    let wide = dir.join("wide.parquet");
    let o = shocklog(&[
        "export",
        s(&mcap),
        "-o",
        s(&wide),
        "--wide",
        "--rate",
        "1000000",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let frame = parquet(&wide);
    assert_eq!(frame.get_column_names()[..2], ["time_ns", "time_s"]);
    assert_eq!(int64_column(&frame, "time_ns"), [start]);
}

#[test]
fn parquet_time_ns_reads_back_candump_microseconds() {
    let dir = temp_dir(PREFIX, "time-us");
    let log = dir.join("bus.log");
    std::fs::write(
        &log,
        "(1700000000.000001) can0 100#01000200\n(1700000000.000003) can0 100#02000300\n(1700000000.999999) can0 100#03000400\n",
    )
    .unwrap();
    std::fs::write(dir.join("bus.dbc"), DBC).unwrap();
    let out = dir.join("bus.parquet");
    let o = shocklog(&["export", s(&log), "-o", s(&out), "--signals", "POTS.FL"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        int64_column(&parquet(&out), "time_ns"),
        [
            1_700_000_000_000_001_000,
            1_700_000_000_000_003_000,
            1_700_000_000_999_999_000
        ]
    );
}

fn analyse(logs: &[&Path], extra: &[&str], out: &Path) -> Output {
    let dbc = session().join("slalom.dbc");
    let mut args = vec!["analyse", "--dbc", s(&dbc), "--out", s(out), "-j", "2"];
    args.extend(logs.iter().map(|l| s(l)));
    args.extend_from_slice(extra);
    shocklog(&args)
}

/// The folders a run made: every non-hidden entry of `out`.
fn folders(out: &Path) -> Vec<String> {
    names(out)
        .into_iter()
        .filter(|n| !n.starts_with('.'))
        .collect()
}

fn summary_session(folder: &Path) -> String {
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(folder.join("summary.json")).unwrap()).unwrap();
    json["session"].as_str().unwrap().to_owned()
}

#[test]
fn session_folder_names_stay_inside_out() {
    let dir = temp_dir(PREFIX, "names");
    let logs_dir = dir.join("logs");
    std::fs::create_dir_all(logs_dir.join("a")).unwrap();
    std::fs::create_dir_all(logs_dir.join("b")).unwrap();
    let dots = logs_dir.join("...log");
    let control = logs_dir.join("x\u{1b}[2J\\y\n.log");
    let (a, b) = (logs_dir.join("a/run.log"), logs_dir.join("b/run.log"));
    for log in [&dots, &control, &a, &b] {
        copy(&session().join("slalom.log"), log);
    }
    let out = dir.join("parent/reports");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(dir.join("parent/summary.json"), "keep").unwrap();
    let o = analyse(&[&dots, &control, &a, &b], &[], &out);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(names(&dir.join("parent")), ["reports", "summary.json"]);
    assert_eq!(
        std::fs::read_to_string(dir.join("parent/summary.json")).unwrap(),
        "keep"
    );
    let made = folders(&out);
    assert_eq!(made.len(), 4, "{made:?}");
    assert_eq!(
        names(&out).len(),
        4,
        "no staging folder left: {:?}",
        names(&out)
    );
    for folder in &made {
        assert!(
            !folder.contains("..") && !folder.chars().any(char::is_control),
            "{folder:?}"
        );
        assert!(!folder.contains('\\'), "{folder:?}");
        assert!(out.join(folder).join("index.html").is_file(), "{folder:?}");
    }
    assert!(made.contains(&"run".to_owned()) && made.contains(&"run-2".to_owned()));
    // The summary keeps the session's own name; stderr says where it went.
    let sessions: Vec<String> = made.iter().map(|f| summary_session(&out.join(f))).collect();
    assert!(sessions.contains(&"..".to_owned()), "{sessions:?}");
    assert!(
        sessions.contains(&"x\u{1b}[2J\\y\n".to_owned()),
        "{sessions:?}"
    );
    assert!(stderr(&o).contains("run-2"), "{}", stderr(&o));
}

#[test]
fn symlinks_in_the_session_folder_are_not_written_through() {
    let dir = temp_dir(PREFIX, "links");
    let log = dir.join("s.log");
    copy(&session().join("slalom.log"), &log);
    let out = dir.join("out");
    std::fs::create_dir_all(out.join("s")).unwrap();
    let targets = dir.join("targets");
    std::fs::create_dir_all(&targets).unwrap();
    for name in ["index.html", "summary.json", "damping.png"] {
        std::fs::write(targets.join(name), "target").unwrap();
        std::os::unix::fs::symlink(targets.join(name), out.join("s").join(name)).unwrap();
    }
    let o = analyse(&[&log], &[], &out);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for name in ["index.html", "summary.json", "damping.png"] {
        assert!(
            std::fs::read(targets.join(name)).unwrap() == b"target",
            "{name}'s target was written through"
        );
        let placed = std::fs::symlink_metadata(out.join("s").join(name)).unwrap();
        assert!(placed.is_file() && placed.len() > 6, "{name}");
    }
    // The session folder itself a link to another folder: not entered.
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::fs::remove_dir_all(out.join("s")).unwrap();
    std::os::unix::fs::symlink(&elsewhere, out.join("s")).unwrap();
    let o = analyse(&[&log], &[], &out);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(names(&elsewhere).is_empty(), "{:?}", names(&elsewhere));
    assert!(std::fs::symlink_metadata(out.join("s")).unwrap().is_dir());
    assert!(out.join("s/summary.json").is_file());
}

#[test]
fn concurrent_runs_into_one_folder_do_not_mix() {
    let dir = temp_dir(PREFIX, "race");
    let log = dir.join("s.log");
    copy(&session().join("slalom.log"), &log);
    let dbc = session().join("slalom.dbc");
    let out = dir.join("out");
    let run = |clicks: &str| {
        Command::new(env!("CARGO_BIN_EXE_shocklog"))
            .args(["analyse", s(&log), "--dbc", s(&dbc), "--out", s(&out)])
            .args(["--clicks", clicks])
            .output()
    };
    for attempt in 0..4 {
        let (a, b) = std::thread::scope(|scope| {
            let a = scope.spawn(|| run("corner=3/4"));
            let b = scope.spawn(|| run("corner=5/6"));
            (a.join().unwrap().unwrap(), b.join().unwrap().unwrap())
        });
        assert_eq!(a.status.code(), Some(0), "{}", stderr(&a));
        assert_eq!(b.status.code(), Some(0), "{}", stderr(&b));
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("s/summary.json")).unwrap()).unwrap();
        let compression = json["clicks"]["front"]["corner"]["compression"]
            .as_u64()
            .unwrap();
        let rebound = compression + 1;
        let page = std::fs::read_to_string(out.join("s/index.html")).unwrap();
        assert!(
            page.contains(&format!("front: corner C{compression}/R{rebound}")),
            "attempt {attempt}: summary.json has C{compression}, the page another run's"
        );
        assert_eq!(names(&out), ["s"], "attempt {attempt}");
    }
}

#[test]
fn simulate_does_not_write_through_a_symlink() {
    let dir = temp_dir(PREFIX, "sim-link");
    let target = dir.join("precious.txt");
    std::fs::write(&target, "precious").unwrap();
    std::os::unix::fs::symlink(&target, dir.join("sim.log")).unwrap();
    std::os::unix::fs::symlink(&target, dir.join("sim.truth.json")).unwrap();
    let o = shocklog(&[
        "simulate",
        "--scenario",
        "slalom",
        "--duration",
        "2",
        "--out",
        s(&dir.join("sim")),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "precious");
    let log = std::fs::symlink_metadata(dir.join("sim.log")).unwrap();
    assert!(log.is_file() && log.len() > 1000);
    assert_eq!(
        names(&dir),
        [
            "precious.txt",
            "sim.dbc",
            "sim.log",
            "sim.mcap",
            "sim.truth.json"
        ]
    );
}

#[test]
fn a_session_folder_holding_an_input_is_not_replaced() {
    let dir = temp_dir(PREFIX, "input-inside");
    let out = dir.join("out");
    std::fs::create_dir_all(out.join("s")).unwrap();
    let log = out.join("s/s.log");
    copy(&session().join("slalom.log"), &log);
    let before = std::fs::read(&log).unwrap();
    let o = analyse(&[&log], &[], &out);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("holds the input"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&log).unwrap(), before);
    assert_eq!(names(&out), ["s"]);
}

#[test]
fn compare_does_not_write_through_a_symlink() {
    let dir = temp_dir(PREFIX, "compare");
    let (a, b) = (dir.join("a.log"), dir.join("b.log"));
    copy(&session().join("slalom.log"), &a);
    copy(&session().join("slalom.log"), &b);
    let out = dir.join("out");
    let folder = out.join("compare-a-vs-b");
    std::fs::create_dir_all(&folder).unwrap();
    let target = dir.join("target.html");
    std::fs::write(&target, "target").unwrap();
    std::os::unix::fs::symlink(&target, folder.join("index.html")).unwrap();
    let dbc = session().join("slalom.dbc");
    let o = shocklog(&["compare", s(&a), s(&b), "--dbc", s(&dbc), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "target");
    assert!(std::fs::symlink_metadata(folder.join("index.html"))
        .unwrap()
        .is_file());
    assert_eq!(names(&out), ["compare-a-vs-b"]);
    let names = names(&folder);
    assert!(
        names.starts_with(&["damping.png".to_owned(), "histograms-all.png".to_owned()])
            && names.last().map(String::as_str) == Some("index.html")
            && names.iter().all(|n| shocklog_report::is_report_file(n)),
        "{names:?}"
    );
}

#[cfg(target_os = "linux")]
#[test]
fn capture_refuses_an_existing_output_or_a_symlink_before_opening_the_bus() {
    let dir = temp_dir(PREFIX, "capture");
    let earlier = dir.join("bench.mcap");
    std::fs::write(&earlier, "earlier capture").unwrap();
    let o = shocklog(&["capture", "--iface", "vcan-none", "--out", s(&earlier)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("exists already"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(&earlier).unwrap(),
        "earlier capture"
    );
    let target = dir.join("target.log");
    std::fs::write(&target, "target").unwrap();
    let link = dir.join("bench.log");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let o = shocklog(&[
        "capture",
        "--iface",
        "vcan-none",
        "--out",
        s(&dir.join("new.mcap")),
        "--candump",
        s(&link),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "target");
    assert_eq!(names(&dir), ["bench.log", "bench.mcap", "target.log"]);
}

#[test]
fn a_rerun_keeps_what_the_user_put_in_the_session_folder() {
    // The folder is replaced as one, but only the report's own files are the tool's to
    // replace: notes beside the plots survive the next run; a stale plot does not.
    let dir = temp_dir(PREFIX, "keep");
    let log = dir.join("s.log");
    copy(&session().join("slalom.log"), &log);
    let out = dir.join("out");
    let o = analyse(&[&log], &[], &out);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    std::fs::write(out.join("s/notes.txt"), "rebound +1 felt better").unwrap();
    std::fs::write(out.join("s/setup-sheet.png"), "a photo").unwrap();
    std::fs::create_dir(out.join("s/photos")).unwrap();
    std::fs::write(out.join("s/photos/sheet.jpg"), "jpeg").unwrap();
    std::fs::write(out.join("s/histograms-old_condition.png"), "stale").unwrap();
    let o = analyse(&[&log], &[], &out);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("s/notes.txt")).unwrap(),
        "rebound +1 felt better"
    );
    assert_eq!(
        std::fs::read(out.join("s/photos/sheet.jpg")).unwrap(),
        b"jpeg"
    );
    assert!(
        !out.join("s/histograms-old_condition.png").exists(),
        "a stale plot of ours"
    );
    assert!(out.join("s/summary.json").is_file());
    assert!(
        names(&out).iter().all(|n| !n.starts_with('.')),
        "{:?}",
        names(&out)
    );
}

#[test]
fn a_dbc_from_a_pipe_is_read_once_and_attached_whole() {
    // `--dbc <(...)`: the DBC was read to check it and again for the bytes to attach, so
    // the MCAP got an empty DBC and read back with no signals.
    let dir = temp_dir(PREFIX, "dbc-pipe");
    let log = dir.join("s.log");
    copy(&session().join("slalom.log"), &log);
    let out = dir.join("s.mcap");
    let dbc = std::fs::read(session().join("slalom.dbc")).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_shocklog"))
        .args(["export", s(&log), "--dbc", "/dev/stdin", "-o", s(&out)])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    {
        use std::io::Write as _;
        let mut stdin = child.stdin.take().unwrap();
        stdin.write_all(&dbc).unwrap();
    }
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // Read back without a DBC: the attached one decodes it, as from a file.
    let back = dir.join("back.csv");
    let o = shocklog(&["export", s(&out), "-o", s(&back)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let from_pipe = std::fs::read_to_string(&back).unwrap();
    let direct = dir.join("direct.csv");
    let o = shocklog(&[
        "export",
        s(&log),
        "--dbc",
        s(&session().join("slalom.dbc")),
        "-o",
        s(&direct),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let from_file = std::fs::read_to_string(&direct).unwrap();
    assert!(
        from_pipe.lines().count() > 1000,
        "{}",
        from_pipe.lines().count()
    );
    assert_eq!(from_pipe.lines().count(), from_file.lines().count());
}

#[test]
fn a_dbc_without_an_end_is_read_only_to_its_bound() {
    // `--dbc /dev/zero`: the size was checked with metadata (0 for a device), then the
    // whole "file" read.
    let dir = temp_dir(PREFIX, "dbc-zero");
    let log = dir.join("s.log");
    copy(&session().join("slalom.log"), &log);
    let o = shocklog(&["inspect", s(&log), "--dbc", "/dev/zero"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("the limit is 16777216"),
        "{}",
        stderr(&o)
    );
}
