//! Ingest throughput on 5 million frames of the synthetic bus (4 pots at 1 kHz, an IMU
//! at 500 Hz, 20 unrelated IDs at 100 Hz), in memory so the disk is not measured.
//! Baseline in the same run: splitting the text into lines and nothing else; the
//! ratios say what parsing and decoding cost on top of touching every byte once.
//! `SHOCKLOG_BENCH_FRAMES` changes the size.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use shocklog::ingest::dbc::Dbc;
use shocklog::ingest::lines::{Line, LineReader};
use shocklog::ingest::{ingest_lines, ingest_lines_sized, synthetic, LogFormat};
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
                ingest_lines(&log[..], LogFormat::CandumpLog, None, &mut |_| {})
                    .map(|i| i.stats.frames),
            )
        })
    });
    group.bench_function("parse_and_decode", |b| {
        b.iter(|| {
            black_box(
                // Sized like `read_can_log` does from the file length.
                ingest_lines_sized(
                    &log[..],
                    LogFormat::CandumpLog,
                    Some(&dbc),
                    &mut |_| {},
                    Some(log.len() as u64),
                )
                .map(|i| i.table.sample_count()),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, ingest);
criterion_main!(benches);
