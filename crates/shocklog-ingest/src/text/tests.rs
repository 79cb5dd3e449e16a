//! Text logs read on several threads in chunks small enough that boundaries fall
//! everywhere give exactly what one thread gives: every format, with malformed lines,
//! comments, drop counts, overlong lines, out-of-order times, gaps, CAN FD, remote and
//! error frames; and hand-worked figures across a chunk boundary.

use super::parallel::{read, Merged, Plan};
use super::LineParser;
use crate::dbc::Dbc;
use crate::lines::MAX_LINE_BYTES;
use crate::synthetic::{self, Rng};
use crate::{asc, candump, read_from, trc, Ingest, LogFormat, ReadOptions};
use std::fmt::Write as _;

/// Whether `rng` draws one in `n`.
fn one_in(rng: &mut Rng, n: u64) -> bool {
    rng.next() % n == 0
}

/// One line's worth of a random log.
enum Event {
    Frame {
        t_us: u64,
        id: u32,
        extended: bool,
        data: Vec<u8>,
        fd: bool,
        remote: bool,
    },
    Comment,
    Junk,
    Drop(u64),
    /// A line at or over the length limit: see [`overlong_line`].
    Overlong(usize),
}

/// A random bus: the synthetic bus's IDs every millisecond, with gaps, out-of-order
/// times, unknown and extended IDs, CAN FD and remote frames, and non-frame lines.
fn random_events(seed: u64, ticks: u64) -> Vec<Event> {
    let mut rng = Rng(seed);
    let mut events = Vec::new();
    let mut t_us = 1_765_432_100_000_000u64;
    for tick in 0..ticks {
        t_us += 1000;
        if one_in(&mut rng, 100) {
            // A gap of 5 to 40 ms: frames lost.
            t_us += 1000 * (5 + rng.next() % 36);
        }
        let mut ids = vec![0x100, 0x200 + (tick % 2) as u32, 0x300 + (tick % 20) as u32];
        if one_in(&mut rng, 7) {
            ids.push(0x555);
        }
        for (k, id) in ids.into_iter().enumerate() {
            let late = if one_in(&mut rng, 200) { 3000 } else { 0 };
            let mut data: Vec<u8> = (0..8).map(|_| rng.next() as u8).collect();
            let fd = one_in(&mut rng, 40);
            if fd {
                data = (0..[12, 16, 24, 64][rng.next() as usize % 4])
                    .map(|_| rng.next() as u8)
                    .collect();
            }
            events.push(Event::Frame {
                t_us: (t_us + 100 * k as u64).saturating_sub(late),
                id,
                extended: false,
                data,
                fd,
                remote: !fd && one_in(&mut rng, 90),
            });
        }
        if one_in(&mut rng, 11) {
            events.push(Event::Frame {
                t_us: t_us + 900,
                id: 0x18FF_0001 + (rng.next() % 3) as u32,
                extended: true,
                data: vec![1, 2, 3],
                fd: false,
                remote: false,
            });
        }
        match rng.next() % 60 {
            0 => events.push(Event::Comment),
            1 => events.push(Event::Junk),
            2 => events.push(Event::Drop(rng.next() % 9)),
            3 if one_in(&mut rng, 20) => events.push(Event::Overlong(tick as usize)),
            _ => {}
        }
        if tick == ticks / 2 {
            events.push(Event::Overlong(1));
        }
    }
    events
}

fn hex(data: &[u8], separator: &str) -> String {
    data.iter()
        .map(|b| format!("{b:02X}"))
        .collect::<Vec<_>>()
        .join(separator)
}

/// Lines right at the limit, by `variant`, with their `\n`: one byte over it; exactly at
/// it (malformed, not overlong); at it with a `\r` before the `\n` (over it); 17 bytes
/// over it.
fn overlong_line(variant: usize) -> String {
    let line = match variant % 4 {
        0 => "x".repeat(MAX_LINE_BYTES),
        1 => "x".repeat(MAX_LINE_BYTES + 1),
        2 => "x".repeat(MAX_LINE_BYTES) + "\r",
        _ => "x".repeat(MAX_LINE_BYTES + 17),
    };
    line + "\n"
}

fn candump_log(events: &[Event]) -> Vec<u8> {
    let mut out = String::new();
    for event in events {
        match event {
            Event::Frame {
                t_us,
                id,
                extended,
                data,
                fd,
                remote,
            } => {
                let id = if *extended {
                    format!("{id:08X}")
                } else {
                    format!("{id:03X}")
                };
                let body = match (fd, remote) {
                    (true, _) => format!("#1{}", hex(data, "")),
                    (false, true) => "R".to_owned(),
                    (false, false) => hex(data, ""),
                };
                let _ = writeln!(
                    out,
                    "({}.{:06}) can0 {id}#{body}",
                    t_us / 1_000_000,
                    t_us % 1_000_000
                );
            }
            Event::Comment => out.push_str("# a comment\n\n"),
            Event::Junk => out.push_str("(1.0) can0 800#00\n"),
            Event::Drop(n) => {
                let _ = writeln!(out, "DROPCOUNT: dropped {n} CAN frames on 'can0' socket");
            }
            Event::Overlong(variant) => out += &overlong_line(*variant),
        }
    }
    // An error frame, and a last line without its newline.
    let end_us = events
        .iter()
        .filter_map(|e| match e {
            Event::Frame { t_us, .. } => Some(*t_us),
            _ => None,
        })
        .max()
        .unwrap_or(0);
    let (s, us) = (end_us / 1_000_000, end_us % 1_000_000);
    let _ = write!(
        out,
        "({s}.{us:06}) can0 20000080#0000000000000000\n({s}.{us:06}) can0 100#01"
    );
    out.into_bytes()
}

/// candump's stdout with `-ta` stamps, or with `-td` deltas (`deltas`).
fn candump_stdout(events: &[Event], deltas: bool) -> Vec<u8> {
    let mut out = String::new();
    let mut previous_us = None;
    for event in events {
        match event {
            Event::Frame {
                t_us,
                id,
                extended,
                data,
                fd,
                remote,
            } => {
                let shown_us = if deltas {
                    let delta = t_us.saturating_sub(previous_us.unwrap_or(*t_us));
                    previous_us = Some(*t_us);
                    delta
                } else {
                    *t_us
                };
                let id = if *extended {
                    format!("{id:08X}")
                } else {
                    format!("{id:03X}")
                };
                let payload = if *remote {
                    format!("[{}]  remote request", data.len())
                } else if *fd {
                    format!("[{:02}]  {}", data.len(), hex(data, " "))
                } else {
                    format!("[{}]  {}", data.len(), hex(data, " "))
                };
                let _ = writeln!(
                    out,
                    " ({:03}.{:06})  can0  {id}   {payload}",
                    shown_us / 1_000_000,
                    shown_us % 1_000_000
                );
            }
            Event::Comment => out.push('\n'),
            Event::Junk => out.push_str("  can0  123   [4]  DE AD\n"),
            Event::Drop(n) => {
                let _ = writeln!(out, "DROPCOUNT: dropped {n} CAN frames on 'can0' socket");
            }
            Event::Overlong(variant) => out += &overlong_line(*variant),
        }
    }
    out.into_bytes()
}

/// Vector ASC, absolute times in hex; with `switch`, a `base dec timestamps relative`
/// header half way (the rest then read in order).
fn asc_log(events: &[Event], switch: bool) -> Vec<u8> {
    let mut out = String::from(
        "date Mon Jul 10 08:30:53.850 am 2015\nbase hex  timestamps absolute\n\
         internal events logged\n// version 9.0.0\nBegin Triggerblock Mon Jul 10 2015\n",
    );
    let start = 1_765_432_100_000_000u64;
    for (k, event) in events.iter().enumerate() {
        if switch && k == events.len() / 2 {
            out.push_str("base dec  timestamps relative\n");
        }
        match event {
            Event::Frame {
                t_us,
                id,
                extended,
                data,
                fd,
                remote,
            } => {
                let t = t_us.saturating_sub(start);
                let stamp = format!("{}.{:06}", t / 1_000_000, t % 1_000_000);
                let id = format!("{id:X}{}", if *extended { "x" } else { "" });
                let _ = if *fd {
                    writeln!(
                        out,
                        "   {stamp} CANFD   1 Rx   {id}  1 0 {} {} {}",
                        data.len().min(15),
                        data.len(),
                        hex(data, " ")
                    )
                } else if *remote {
                    writeln!(out, "   {stamp} 1  {id}  Rx   r 8")
                } else {
                    writeln!(
                        out,
                        "   {stamp} 1  {id}  Rx   d {} {}",
                        data.len(),
                        hex(data, " ")
                    )
                };
            }
            Event::Comment => out.push_str("// a comment\n"),
            Event::Junk => out.push_str("   0.003000 X  123  Rx   d 1 33\n"),
            Event::Drop(_) => out.push_str("   0.004000 1  Statistic: D 0 R 0\n"),
            Event::Overlong(variant) => out += &overlong_line(*variant),
        }
    }
    out.push_str("End TriggerBlock\n");
    out.into_bytes()
}

/// A PEAK TRC 2.1 trace, as the bench writes it.
fn trc_log(events: &[Event]) -> Vec<u8> {
    let mut out =
        String::from(";$FILEVERSION=2.1\n;$STARTTIME=46000.0\n;$COLUMNS=N,O,T,B,I,d,R,L,D\n");
    let start = 1_765_432_100_000_000u64;
    for (n, event) in events.iter().enumerate() {
        match event {
            Event::Frame {
                t_us,
                id,
                extended,
                data,
                fd,
                remote,
            } => {
                let offset_ms = t_us.saturating_sub(start) as f64 * 1e-3;
                let id = if *extended {
                    format!("{id:08X}")
                } else {
                    format!("{id:04X}")
                };
                let (kind, dlc) = match (fd, remote) {
                    (true, _) => (
                        "FD",
                        [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64]
                            .iter()
                            .position(|&l| l == data.len())
                            .unwrap_or(15),
                    ),
                    (false, true) => ("RR", data.len()),
                    (false, false) => ("DT", data.len()),
                };
                let bytes = if *remote {
                    String::new()
                } else {
                    hex(data, " ")
                };
                let _ = writeln!(
                    out,
                    "{:>7} {offset_ms:>13.3} {kind} 1 {id} Rx - {dlc:>2} {bytes}",
                    n + 1
                );
            }
            Event::Comment => out.push_str("; a comment\n"),
            Event::Junk => out.push_str("    12 not a message line\n"),
            Event::Drop(_) => out.push_str("     9      1.000 ST 1 00000004\n"),
            Event::Overlong(variant) => out += &overlong_line(*variant),
        }
    }
    out.into_bytes()
}

fn bench_dbc() -> Dbc {
    Dbc::from_bytes(synthetic::bench_dbc().as_bytes(), "bench.dbc").unwrap()
}

/// Everything an ingest holds, private statistics included (their `Debug`).
fn everything(ingest: &Ingest) -> String {
    format!("{ingest:?}")
}

/// Reads `log` on one thread, then on 2 and 3 at several chunk sizes, and asserts each
/// equals the one-thread read; returns the one-thread read and the merges of the
/// smallest chunks on two threads.
fn same_on_every_thread_count<P: LineParser + Clone + Send>(
    log: &[u8],
    format: LogFormat,
    parser: impl Fn() -> P,
) -> (Ingest, Merged) {
    let dbc = bench_dbc();
    let one = read_from(
        log,
        format,
        &ReadOptions {
            dbc: Some(&dbc),
            threads: Some(1),
            ..ReadOptions::default()
        },
        None,
    )
    .unwrap();
    let expected = everything(&one);
    let mut smallest = Merged::default();
    for threads in [2, 3] {
        // 100 000: the overlong lines (64 KiB and more) inside a chunk.
        for chunk_bytes in [1, 97, 300, 4096, 100_000] {
            let options = ReadOptions {
                dbc: Some(&dbc),
                threads: Some(threads),
                chunk_bytes: Some(chunk_bytes),
                // The columns reserved from the size, as `read` does.
                size_bytes: Some(log.len() as u64),
                ..ReadOptions::default()
            };
            let many = read_from(log, format, &options, None).unwrap();
            assert!(
                everything(&many) == expected,
                "{format:?}: {threads} threads, chunks of {chunk_bytes} bytes differ from one thread"
            );
            let plan = Plan {
                threads,
                chunk_bytes,
            };
            let (_, merged) = read(log, parser(), Some(&dbc), &mut |_| {}, None, plan).unwrap();
            if threads == 2 && chunk_bytes == 97 {
                smallest = merged;
            }
        }
    }
    (one, smallest)
}

/// What every random log must show for the test to mean anything.
fn assert_eventful(ingest: &Ingest) {
    let s = &ingest.stats;
    assert!(s.frames > 1000, "{}", s.frames);
    assert!(s.malformed_lines > 0 && s.overlong_lines > 0 && s.comment_lines > 0);
    assert!(s.backwards_timestamps > 0 && s.unknown_id_frames > 0);
    let pots = &s.per_id[&0x100];
    assert!(pots.gaps > 0 && pots.missing_frames > 0, "{pots:?}");
    assert!(ingest.table.sample_count() > 1000);
}

#[test]
fn candump_logs_read_alike_on_every_thread_count() {
    for seed in [1, 2, 3] {
        let log = candump_log(&random_events(seed, 700));
        let (one, merged) =
            same_on_every_thread_count(&log, LogFormat::CandumpLog, || candump::LogLines);
        assert_eventful(&one);
        assert!(one.stats.dropped_frames > 0 && one.stats.error_frames == 1);
        assert!(one.stats.remote_frames > 0);
        assert!(merged.apart > 100, "{merged:?}");
    }
}

#[test]
fn candump_stdout_reads_alike_on_every_thread_count() {
    let events = random_events(4, 700);
    let (one, merged) = same_on_every_thread_count(
        &candump_stdout(&events, false),
        LogFormat::CandumpStdout,
        candump::StdoutLines::default,
    );
    assert_eventful(&one);
    assert!(one.stats.notes.iter().any(|n| n.contains("absolute")));
    assert!(merged.apart > 100, "{merged:?}");
    // `-td` deltas sum from frame to frame: read in order after the first decrease.
    let (one, merged) = same_on_every_thread_count(
        &candump_stdout(&events, true),
        LogFormat::CandumpStdout,
        candump::StdoutLines::default,
    );
    assert!(one.stats.notes.iter().any(|n| n.contains("-td")));
    assert!(merged.in_order > 100, "{merged:?}");
}

/// A chunk without frames keeps the time merged before it: relative times after it
/// build on the last frame's (review finding: it handed back the time it was forked
/// with, and the frame after the switch read 0.010 s instead of 1.010 s).
#[test]
fn asc_relative_times_after_a_chunk_without_frames_build_on_the_last_frame() {
    let log = b"base hex  timestamps absolute\n1.000000 1 100 Rx d 1 00\n// comment\nbase hex  timestamps relative\n0.010000 1 100 Rx d 1 00\n";
    let (one, _) = same_on_every_thread_count(log, LogFormat::Asc, asc::AscParser::default);
    let times = &one.stats.per_id[&0x100];
    assert_eq!(
        (times.first_ns, times.last_ns),
        (1_000_000_000, 1_010_000_000)
    );
    assert_eq!(one.stats.backwards_timestamps, 0);
}

#[test]
fn asc_logs_read_alike_on_every_thread_count() {
    let events = random_events(5, 700);
    let (one, merged) = same_on_every_thread_count(
        &asc_log(&events, false),
        LogFormat::Asc,
        asc::AscParser::default,
    );
    assert_eventful(&one);
    assert!(one
        .stats
        .notes
        .iter()
        .any(|n| n.contains("ASC date header")));
    assert!(merged.apart > 100, "{merged:?}");
    // A header half way: the chunks forked before it are read again, the rest in order.
    let (_, merged) = same_on_every_thread_count(
        &asc_log(&events, true),
        LogFormat::Asc,
        asc::AscParser::default,
    );
    assert!(merged.apart > 50 && merged.in_order > 50, "{merged:?}");
}

#[test]
fn trc_logs_read_alike_on_every_thread_count() {
    let (one, merged) = same_on_every_thread_count(
        &trc_log(&random_events(6, 700)),
        LogFormat::Trc,
        trc::TrcParser::default,
    );
    assert_eventful(&one);
    assert!(merged.apart > 100, "{merged:?}");
}

/// A gap and a malformed line right at a chunk boundary, worked by hand: ID 100 every
/// millisecond, 12 frames, then 10 ms of nothing (9 frames lost), then 12 more.
#[test]
fn a_gap_across_a_chunk_boundary_counts_as_on_one_thread() {
    let mut log = String::new();
    for k in 0..24u64 {
        let t_ms = if k < 12 { k } else { k + 9 };
        let _ = writeln!(log, "(100.{:06}) can0 100#0100020003000400", t_ms * 1000);
        if k == 11 {
            log.push_str("not a frame\n");
        }
    }
    let line = "(100.000000) can0 100#0100020003000400\n".len();
    let dbc = bench_dbc();
    for chunk_bytes in [line, 2 * line, 12 * line, 12 * line + 1] {
        let plan = Plan {
            threads: 2,
            chunk_bytes,
        };
        let (ingest, merged) = read(
            log.as_bytes(),
            candump::LogLines,
            Some(&dbc),
            &mut |_| {},
            None,
            plan,
        )
        .unwrap();
        assert!(merged.apart > 0, "{merged:?}");
        let s = &ingest.stats;
        assert_eq!((s.lines, s.frames, s.malformed_lines), (25, 24, 1));
        assert_eq!(s.malformed_examples[0].0, 13, "the 13th line");
        let id = &s.per_id[&0x100];
        assert_eq!(
            (id.count, id.first_ns, id.last_ns),
            (24, 100_000_000_000, 100_032_000_000)
        );
        assert_eq!((id.gaps, id.longest_gap_ns), (1, 10_000_000));
        assert_eq!(id.gap_examples, vec![(100_011_000_000, 10_000_000)]);
        assert_eq!(id.expected_period_ns, Some(1_000_000.0));
        assert_eq!(id.missing_frames, 9);
        let fl = ingest.table.get("SHOCK_POTS.FL").unwrap();
        assert_eq!(fl.len(), 24);
        assert_eq!(fl.values[23], 0.001);
        assert_eq!(fl.time_ns[12], 100_021_000_000);
    }
}

/// Progress is heard after chunks, ending at the input's size.
#[test]
fn progress_reaches_the_end_on_several_threads() {
    let log = candump_log(&random_events(7, 100));
    let mut heard = Vec::new();
    let plan = Plan {
        threads: 2,
        chunk_bytes: 512,
    };
    read(
        &log[..],
        candump::LogLines,
        None,
        &mut |bytes| heard.push(bytes),
        None,
        plan,
    )
    .unwrap();
    assert!(heard.len() > 10);
    assert!(heard.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(heard.last(), Some(&(log.len() as u64)));
}

/// Each format's random log with bytes overwritten at random (newlines, digits, `#`,
/// spaces, junk): whatever the damage, the threads agree.
#[test]
fn damaged_logs_read_alike_on_every_thread_count() {
    let events = random_events(8, 300);
    let logs = [
        (candump_log(&events), LogFormat::CandumpLog),
        (candump_stdout(&events, false), LogFormat::CandumpStdout),
        (asc_log(&events, false), LogFormat::Asc),
        (trc_log(&events), LogFormat::Trc),
    ];
    let mut rng = Rng(99);
    for (log, format) in logs {
        for _ in 0..3 {
            let mut damaged = log.clone();
            for _ in 0..damaged.len() / 50 {
                let at = rng.next() as usize % damaged.len();
                let bytes = b"\n0123456789#. ()xR;$-\r\xff";
                damaged[at] = bytes[rng.next() as usize % bytes.len()];
            }
            let (one, _) = match format {
                LogFormat::CandumpLog => {
                    same_on_every_thread_count(&damaged, format, || candump::LogLines)
                }
                LogFormat::CandumpStdout => {
                    same_on_every_thread_count(&damaged, format, candump::StdoutLines::default)
                }
                LogFormat::Asc => {
                    same_on_every_thread_count(&damaged, format, asc::AscParser::default)
                }
                _ => same_on_every_thread_count(&damaged, format, trc::TrcParser::default),
            };
            assert!(
                one.stats.malformed_lines > 10,
                "{format:?}: damage is read as such"
            );
        }
    }
}

/// candump lines, but a line `PANIC` panics (on whichever thread parses it).
#[derive(Clone)]
struct PanicsOnMark;

impl LineParser for PanicsOnMark {
    fn parse(
        &mut self,
        text: &[u8],
        _sink: &mut crate::sink::FrameSink<'_>,
    ) -> Option<candump::Record> {
        assert!(text != b"PANIC", "the marked line");
        Some(candump::parse_log_line(text))
    }

    fn fork(&self) -> Option<Self> {
        Some(PanicsOnMark)
    }

    fn join(&mut self, _start: &Self, _end: Self) -> bool {
        true
    }
}

/// A worker's panic reaches the caller, with any number of workers, instead of leaving
/// the merge waiting for the chunk that worker held (review finding: with three
/// threads the caller blocked forever while another worker sat idle in `recv`).
#[test]
fn a_panic_on_a_worker_reaches_the_caller_on_every_thread_count() {
    // The marked line at several places, so that workers (not only the calling thread,
    // which parses chunks too) meet it; every read runs at once, so a hang costs one
    // timeout.
    let mut cases = Vec::new();
    for mark in [300, 700, 1000, 1300, 1700] {
        let mut text = String::new();
        for i in 0..2000 {
            if i == mark {
                text.push_str("PANIC\n");
            }
            let _ = writeln!(text, "(1765432100.{i:06}) can0 100#0102");
        }
        let log = text.into_bytes();
        for threads in [2, 3, 4] {
            let plan = Plan {
                threads,
                chunk_bytes: 300,
            };
            let (sender, finished) = std::sync::mpsc::channel();
            let log = log.clone();
            std::thread::spawn(move || {
                let result = std::panic::catch_unwind(|| {
                    read(&log[..], PanicsOnMark, None, &mut |_| {}, None, plan).map(|_| ())
                });
                let _ = sender.send(result.is_err());
            });
            cases.push((mark, threads, finished));
        }
    }
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    for (mark, threads, finished) in cases {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        let panicked = finished
            .recv_timeout(left)
            .unwrap_or_else(|_| panic!("line {mark}, {threads} threads: the read never returned"));
        assert!(
            panicked,
            "line {mark}, {threads} threads: the panic reached the caller"
        );
    }
}
