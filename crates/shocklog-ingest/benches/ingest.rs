//! Ingest throughput on 5 million frames of the synthetic bus (4 pots at 1 kHz, an IMU
//! at 500 Hz, 20 unrelated IDs at 100 Hz), in memory so the disk is not measured.
//! Baseline in the same run: splitting the text into lines and nothing else; the
//! ratios say what parsing and decoding cost on top of touching every byte once.
//! `SHOCKLOG_BENCH_FRAMES` changes the size.
//!
//! MCAP: the same frames as an indexed, zstd-chunked MCAP (shocklog's raw-frame
//! channel), read by shocklog (frames only, and decoded through the DBC) against the
//! `mcap` crate's own `MessageStream` iterating the same bytes.
//!
//! MDF4: with `SHOCKLOG_BENCH_MF4_DIR` set, the files `scripts/bench_mdf4.py` wrote there
//! (CAN frames in a transposed-DZ `CAN_DataFrame` group; float64 value channels), read
//! from memory; the script times python-can's `MF4Reader` and asammdf on the same files.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use shocklog_ingest::dbc::Dbc;
use shocklog_ingest::frame::Frame;
use shocklog_ingest::lines::{Line, LineReader};
use shocklog_ingest::mcap::writer;
use shocklog_ingest::{read_from, synthetic, LogFormat, ReadOptions};
use std::hint::black_box;

fn frames() -> u64 {
    std::env::var("SHOCKLOG_BENCH_FRAMES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(5_000_000)
}

fn ingest(c: &mut Criterion) {
    let frames = frames();
    let mut log = Vec::new();
    synthetic::write_bench_log(&mut log, frames, 1, 1_765_432_100).expect("in-memory write");
    let dbc = Dbc::from_bytes(synthetic::bench_dbc().as_bytes(), "bench.dbc")
        .expect("the bench DBC compiles");
    let mut group = c.benchmark_group(format!("candump_{frames}_frames"));
    group.sample_size(10);
    group.throughput(Throughput::Elements(frames));
    group.bench_function("baseline_line_split", |b| {
        b.iter(|| {
            let mut reader = LineReader::new(&log[..]);
            let mut bytes = 0usize;
            while let Ok(Some(line)) = reader.next_line() {
                if let Line::Text(text) = line {
                    bytes += text.len();
                }
            }
            black_box(bytes)
        })
    });
    group.bench_function("parse_frames", |b| {
        b.iter(|| {
            black_box(
                read_from(
                    &log[..],
                    LogFormat::CandumpLog,
                    &ReadOptions::default(),
                    None,
                )
                .map(|i| i.stats.frames),
            )
        })
    });
    // Sized like `read` does from the file length.
    let decode = ReadOptions {
        dbc: Some(&dbc),
        size_bytes: Some(log.len() as u64),
        ..ReadOptions::default()
    };
    group.bench_function("parse_and_decode", |b| {
        b.iter(|| {
            black_box(
                read_from(&log[..], LogFormat::CandumpLog, &decode, None)
                    .map(|i| i.table.sample_count()),
            )
        })
    });
    group.finish();
}

/// The synthetic bus as an indexed, zstd-chunked MCAP, in memory.
fn bench_mcap(frames: u64) -> Vec<u8> {
    let mut log = Vec::new();
    synthetic::write_bench_log(&mut log, frames, 1, 1_765_432_100).expect("in-memory write");
    let mut out = writer::LogWriter::new(
        std::io::Cursor::new(Vec::new()),
        &writer::WriterSettings::default(),
        None,
    )
    .expect("in-memory MCAP");
    let mut tap = |frame: &Frame| out.frame(frame).expect("in-memory MCAP");
    read_from(
        &log[..],
        LogFormat::CandumpLog,
        &ReadOptions::default(),
        Some(&mut tap),
    )
    .expect("in-memory log");
    out.finish().expect("in-memory MCAP").into_inner()
}

fn mcap(c: &mut Criterion) {
    let frames = frames();
    let bytes = bench_mcap(frames);
    let dbc = Dbc::from_bytes(synthetic::bench_dbc().as_bytes(), "bench.dbc")
        .expect("the bench DBC compiles");
    let mut group = c.benchmark_group(format!("mcap_zstd_{frames}_frames"));
    group.sample_size(10);
    group.throughput(Throughput::Elements(frames));
    group.bench_function("baseline_mcap_message_stream", |b| {
        b.iter(|| {
            let mut payload_bytes = 0usize;
            for message in mcap::MessageStream::new(&bytes).expect("valid MCAP") {
                payload_bytes += message.expect("valid message").data.len();
            }
            black_box(payload_bytes)
        })
    });
    // `read_from` holds an MCAP stream in one buffer first (the size hint reserves it
    // at once): a copy, small beside decompressing and parsing it.
    let read = |dbc: Option<&Dbc>| {
        let options = ReadOptions {
            dbc,
            size_bytes: Some(bytes.len() as u64),
            ..ReadOptions::default()
        };
        read_from(&bytes[..], LogFormat::Mcap, &options, None)
            .map(|i| (i.stats.frames, i.table.sample_count()))
    };
    group.bench_function("shocklog_frames", |b| b.iter(|| black_box(read(None))));
    group.bench_function("shocklog_frames_and_decode", |b| {
        b.iter(|| black_box(read(Some(&dbc))))
    });
    group.finish();
}

fn mdf4(c: &mut Criterion) {
    let Some(dir) = std::env::var_os("SHOCKLOG_BENCH_MF4_DIR") else {
        return;
    };
    let dir = std::path::PathBuf::from(dir);
    let dbc = Dbc::from_bytes(synthetic::bench_dbc().as_bytes(), "bench.dbc")
        .expect("the bench DBC compiles");
    let read = |bytes: &[u8], dbc: Option<&Dbc>| {
        let options = ReadOptions {
            dbc,
            size_bytes: Some(bytes.len() as u64),
            ..ReadOptions::default()
        };
        read_from(bytes, LogFormat::Mdf4, &options, None)
            .map(|i| (i.stats.frames, i.table.sample_count()))
            .expect("reading from memory cannot fail")
    };
    let can = std::fs::read(dir.join("bench_can.mf4")).expect("scripts/bench_mdf4.py DIR");
    let (frames, _) = read(&can, None);
    let mut group = c.benchmark_group(format!("mdf4_can_{frames}_frames"));
    group.sample_size(10);
    group.throughput(Throughput::Elements(frames));
    group.bench_function("shocklog_frames", |b| {
        b.iter(|| black_box(read(&can, None)))
    });
    group.bench_function("shocklog_frames_and_decode", |b| {
        b.iter(|| black_box(read(&can, Some(&dbc))))
    });
    group.finish();
    let values = std::fs::read(dir.join("bench_values.mf4")).expect("scripts/bench_mdf4.py DIR");
    let mut group = c.benchmark_group(format!("mdf4_values_{}_mb", values.len() / 1_000_000));
    group.sample_size(10);
    group.throughput(Throughput::Bytes(values.len() as u64));
    group.bench_function("shocklog_value_channels", |b| {
        b.iter(|| black_box(read(&values, None)))
    });
    group.finish();
}

criterion_group!(benches, ingest, mcap, mdf4);
criterion_main!(benches);
