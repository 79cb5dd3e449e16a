//! Ingest throughput on 5 million frames of the synthetic bus (4 pots at 1 kHz, an IMU
//! at 500 Hz, 20 unrelated IDs at 100 Hz), in memory so the disk is not measured.
//! Baseline in the same run: splitting the text into lines and nothing else; the
//! ratios say what parsing and decoding cost on top of touching every byte once.
//! `SHOCKLOG_BENCH_FRAMES` changes the size. Every leg on one thread, but
//! `parse_and_decode_parallel`: the same read on every core (chunks of 256 KiB parsed and
//! decoded apart, merged in order; `RAYON_NUM_THREADS` sets the threads), against
//! `parse_and_decode` in the same group.
//!
//! MCAP: the same frames as an indexed, zstd-chunked MCAP (shocklog's raw-frame
//! channel), read by shocklog (frames only, and decoded through the DBC) against the
//! `mcap` crate's own `MessageStream` iterating the same bytes.
//!
//! BLF: the same frames as a Vector BLF (zlib containers of 128 KiB, as python-can
//! writes them), read by shocklog (frames only, and decoded), against inflating the
//! containers alone (`baseline_inflate`). python-can's BLFReader on the same file is
//! measured by `scripts/bench_ingest.sh`.
//!
//! MoTeC `.ld`: value channels (8 float32 and 8 int16 with decimals, 1 M samples each by
//! default, `SHOCKLOG_BENCH_LD_SAMPLES`), throughput in bytes of the file, against the
//! floor of touching every sample once (summing the float32 channels' words).
//!
//! TRC: the same frames as a PEAK TRC 2.1 trace, read by shocklog (frames only, and
//! decoded), against splitting its lines alone; with `SHOCKLOG_BENCH_TRC` set, also the
//! file python-can's `TRCWriter` wrote of them (`scripts/bench_ingest.sh`).
//!
//! MDF4: with `SHOCKLOG_BENCH_MF4_DIR` set, the files `scripts/bench_mdf4.py` wrote there
//! (CAN frames in a transposed-DZ `CAN_DataFrame` group; float64 value channels), read
//! from memory; the script times python-can's `MF4Reader` and asammdf on the same files.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use shocklog_ingest::blf::writer::BlfWriter;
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

/// The synthetic bus's DBC.
fn bench_dbc() -> Dbc {
    Dbc::from_bytes(synthetic::bench_dbc().as_bytes(), "bench.dbc").expect("the bench DBC compiles")
}

/// Splitting `text` into lines and nothing else: the text formats' baseline.
fn line_split(text: &[u8]) -> usize {
    let mut reader = LineReader::new(text);
    let mut bytes = 0usize;
    while let Ok(Some(line)) = reader.next_line() {
        if let Line::Text(text) = line {
            bytes += text.len();
        }
    }
    bytes
}

/// Reads `bytes` as `format` on one thread, the columns sized from the length as `read`
/// sizes them from the file's: (frames, samples decoded).
fn read_counts(bytes: &[u8], format: LogFormat, dbc: Option<&Dbc>) -> (u64, usize) {
    let options = ReadOptions {
        dbc,
        size_bytes: Some(bytes.len() as u64),
        threads: Some(1),
        ..ReadOptions::default()
    };
    read_from(bytes, format, &options, None)
        .map(|i| (i.stats.frames, i.table.sample_count()))
        .expect("reading from memory cannot fail")
}

/// The legs every frame format has: frames only, and decoded through `dbc`.
fn frame_legs(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    bytes: &[u8],
    format: LogFormat,
    dbc: &Dbc,
) {
    group.bench_function("shocklog_frames", |b| {
        b.iter(|| black_box(read_counts(bytes, format, None)))
    });
    group.bench_function("shocklog_frames_and_decode", |b| {
        b.iter(|| black_box(read_counts(bytes, format, Some(dbc))))
    });
}

fn ingest(c: &mut Criterion) {
    let frames = frames();
    let mut log = Vec::new();
    synthetic::write_bench_log(&mut log, frames, 1, 1_765_432_100).expect("in-memory write");
    let dbc = bench_dbc();
    let mut group = c.benchmark_group(format!("candump_{frames}_frames"));
    group.sample_size(10);
    group.throughput(Throughput::Elements(frames));
    group.bench_function("baseline_line_split", |b| {
        b.iter(|| black_box(line_split(&log)))
    });
    let one_thread = ReadOptions {
        threads: Some(1),
        ..ReadOptions::default()
    };
    group.bench_function("parse_frames", |b| {
        b.iter(|| {
            black_box(
                read_from(&log[..], LogFormat::CandumpLog, &one_thread, None)
                    .map(|i| i.stats.frames),
            )
        })
    });
    // Sized like `read` does from the file length.
    let decode = ReadOptions {
        dbc: Some(&dbc),
        size_bytes: Some(log.len() as u64),
        threads: Some(1),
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
    let every_core = ReadOptions {
        threads: None,
        ..decode.clone()
    };
    group.bench_function("parse_and_decode_parallel", |b| {
        b.iter(|| {
            black_box(
                read_from(&log[..], LogFormat::CandumpLog, &every_core, None)
                    .map(|i| i.table.sample_count()),
            )
        })
    });
    group.finish();
}

/// Every frame of the synthetic bus, in order, to `tap`.
fn for_each_bench_frame(frames: u64, tap: &mut dyn FnMut(&Frame)) {
    let mut log = Vec::new();
    synthetic::write_bench_log(&mut log, frames, 1, 1_765_432_100).expect("in-memory write");
    read_from(
        &log[..],
        LogFormat::CandumpLog,
        &ReadOptions::default(),
        Some(tap),
    )
    .expect("in-memory log");
}

/// The synthetic bus as an indexed, zstd-chunked MCAP, in memory.
fn bench_mcap(frames: u64) -> Vec<u8> {
    let mut out = writer::LogWriter::new(
        std::io::Cursor::new(Vec::new()),
        &writer::WriterSettings::default(),
        None,
    )
    .expect("in-memory MCAP");
    for_each_bench_frame(frames, &mut |frame| {
        out.frame(frame).expect("in-memory MCAP")
    });
    out.finish().expect("in-memory MCAP").into_inner()
}

fn mcap(c: &mut Criterion) {
    let frames = frames();
    let bytes = bench_mcap(frames);
    let dbc = bench_dbc();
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
    frame_legs(&mut group, &bytes, LogFormat::Mcap, &dbc);
    group.finish();
}

/// The synthetic bus as a BLF, in memory.
fn bench_blf(frames: u64) -> Vec<u8> {
    let mut out =
        BlfWriter::new(std::io::Cursor::new(Vec::new()), 1 << 17, true).expect("in-memory BLF");
    for_each_bench_frame(frames, &mut |frame| {
        out.frame(frame).expect("in-memory BLF")
    });
    out.finish().expect("in-memory BLF").into_inner()
}

/// Inflates every zlib container of a BLF (the file header 144 bytes, containers back
/// to back with their padding): what decompression alone costs.
fn inflate_containers(bytes: &[u8]) -> usize {
    let mut at = 144;
    let mut out = Vec::new();
    let mut total = 0;
    while at + 32 <= bytes.len() {
        let size = u32::from_le_bytes(bytes[at + 8..at + 12].try_into().unwrap()) as usize;
        let uncompressed = u32::from_le_bytes(bytes[at + 24..at + 28].try_into().unwrap()) as usize;
        out.clear();
        out.reserve(uncompressed);
        let mut z = flate2::Decompress::new(true);
        z.decompress_vec(
            &bytes[at + 32..at + size],
            &mut out,
            flate2::FlushDecompress::Finish,
        )
        .expect("valid zlib");
        total += out.len();
        at += size + size % 4;
    }
    total
}

fn blf(c: &mut Criterion) {
    let frames = frames();
    let bytes = bench_blf(frames);
    let dbc = bench_dbc();
    let mut group = c.benchmark_group(format!("blf_zlib_{frames}_frames"));
    group.sample_size(10);
    group.throughput(Throughput::Elements(frames));
    group.bench_function("baseline_inflate", |b| {
        b.iter(|| black_box(inflate_containers(&bytes)))
    });
    frame_legs(&mut group, &bytes, LogFormat::Blf, &dbc);
    group.finish();
}

/// Value channels as a `.ld`, in memory: `samples` per channel.
fn bench_ld(samples: usize) -> Vec<u8> {
    use shocklog_ingest::motec::layout::SampleType;
    use shocklog_ingest::motec::writer::{write, LdChannel, LdSession};
    let wave = |k: usize| -> Vec<f64> {
        (0..samples)
            .map(|i| 20.0 * ((i * (k + 1)) as f64 * 1e-3).sin())
            .collect()
    };
    let mut channels = Vec::new();
    for k in 0..8 {
        channels.push(LdChannel::float32(
            &format!("Float {k}"),
            "G",
            1000,
            wave(k),
        ));
        let mut pot = LdChannel::float32(&format!("Susp Pos {k}"), "mm", 1000, wave(k));
        pot.sample_type = SampleType::Int16;
        pot.decimals = 2;
        channels.push(pot);
    }
    write(&LdSession {
        channels,
        ..LdSession::default()
    })
}

fn motec(c: &mut Criterion) {
    let samples = std::env::var("SHOCKLOG_BENCH_LD_SAMPLES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1_000_000);
    let bytes = bench_ld(samples);
    let mut group = c.benchmark_group(format!("motec_ld_16x{samples}_samples"));
    group.sample_size(10);
    group.throughput(Throughput::Bytes(bytes.len() as u64));
    group.bench_function("baseline_sum_words", |b| {
        b.iter(|| {
            let sum: f32 = bytes
                .chunks_exact(4)
                .map(|w| f32::from_le_bytes([w[0], w[1], w[2], w[3]]))
                .sum();
            black_box(sum)
        })
    });
    let options = ReadOptions {
        size_bytes: Some(bytes.len() as u64),
        ..ReadOptions::default()
    };
    group.bench_function("shocklog_read", |b| {
        b.iter(|| {
            black_box(
                read_from(&bytes[..], LogFormat::MotecLd, &options, None)
                    .map(|i| i.table.sample_count()),
            )
        })
    });
    group.finish();
}

fn mdf4(c: &mut Criterion) {
    let Some(dir) = std::env::var_os("SHOCKLOG_BENCH_MF4_DIR") else {
        return;
    };
    let dir = std::path::PathBuf::from(dir);
    let dbc = bench_dbc();
    let can = std::fs::read(dir.join("bench_can.mf4")).expect("scripts/bench_mdf4.py DIR");
    let (frames, _) = read_counts(&can, LogFormat::Mdf4, None);
    let mut group = c.benchmark_group(format!("mdf4_can_{frames}_frames"));
    group.sample_size(10);
    group.throughput(Throughput::Elements(frames));
    frame_legs(&mut group, &can, LogFormat::Mdf4, &dbc);
    group.finish();
    let values = std::fs::read(dir.join("bench_values.mf4")).expect("scripts/bench_mdf4.py DIR");
    let mut group = c.benchmark_group(format!("mdf4_values_{}_mb", values.len() / 1_000_000));
    group.sample_size(10);
    group.throughput(Throughput::Bytes(values.len() as u64));
    group.bench_function("shocklog_value_channels", |b| {
        b.iter(|| black_box(read_counts(&values, LogFormat::Mdf4, None)))
    });
    group.finish();
}

/// The synthetic bus as a PEAK TRC 2.1 trace (python-can's default columns), in memory:
/// one line per frame, offsets in ms from the first.
fn bench_trc(frames: u64) -> Vec<u8> {
    use std::io::Write as _;
    let mut out = Vec::new();
    out.extend_from_slice(b";$FILEVERSION=2.1\n;$STARTTIME=46000.0\n;$COLUMNS=N,O,T,B,I,d,R,L,D\n");
    let (mut n, mut first) = (0u64, None);
    for_each_bench_frame(frames, &mut |frame| {
        n += 1;
        let t0 = *first.get_or_insert(frame.timestamp_ns);
        let offset_ms = (frame.timestamp_ns - t0) as f64 * 1e-6;
        let id = if frame.extended {
            format!("{:08X}", frame.id)
        } else {
            format!("{:04X}", frame.id)
        };
        let _ = write!(
            out,
            "{n:>7} {offset_ms:>13.3} DT 1 {id} Rx - {:>2}",
            frame.len
        );
        for byte in &frame.data[..usize::from(frame.len)] {
            let _ = write!(out, " {byte:02X}");
        }
        out.push(b'\n');
    });
    out
}

/// The synthetic bus as shocklog's own TRC 2.1 in memory, and with `SHOCKLOG_BENCH_TRC`
/// set (scripts/bench_ingest.sh does) the file python-can's `TRCWriter` wrote of the same
/// frames, which its `TRCReader` is timed on.
fn trc(c: &mut Criterion) {
    let frames = frames();
    let own = bench_trc(frames);
    let dbc = bench_dbc();
    assert_eq!(
        read_counts(&own, LogFormat::Trc, None).0,
        frames,
        "every line of the bench trace is a frame"
    );
    let python_can = std::env::var_os("SHOCKLOG_BENCH_TRC")
        .map(|path| std::fs::read(path).expect("SHOCKLOG_BENCH_TRC names a readable TRC"));
    let traces = [("trc", Some(own)), ("trc_python_can", python_can)];
    for (name, bytes) in traces {
        let Some(bytes) = bytes else { continue };
        let (frames, _) = read_counts(&bytes, LogFormat::Trc, None);
        let mut group = c.benchmark_group(format!("{name}_{frames}_frames"));
        group.sample_size(10);
        group.throughput(Throughput::Elements(frames));
        group.bench_function("baseline_line_split", |b| {
            b.iter(|| black_box(line_split(&bytes)))
        });
        frame_legs(&mut group, &bytes, LogFormat::Trc, &dbc);
        group.finish();
    }
}

criterion_group!(benches, ingest, mcap, motec, blf, mdf4, trc);
criterion_main!(benches);
