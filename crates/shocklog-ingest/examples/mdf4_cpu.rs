//! Reads an MDF4 file from memory several times, with and without the synthetic bench
//! DBC, and prints the best pass's CPU time: frames per CPU second, which (unlike
//! criterion's wall clock) holds up on a machine another build is loading. For profiling
//! the reader (`perf record` on this example) and for figures taken on a busy machine.
//! Usage: `cargo run --example mdf4_cpu -- FILE.mf4 [PASSES]` (`scripts/bench_mdf4.py`
//! writes `bench_can.mf4`).

use shocklog_ingest::dbc::Dbc;
use shocklog_ingest::{read_from, synthetic, LogFormat, ReadOptions};

/// Time this thread has run on a CPU, seconds (Linux's schedstat, in ns).
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().ok_or("usage: mdf4_cpu FILE.mf4 [PASSES]")?;
    let passes: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(5);
    let bytes = std::fs::read(&path)?;
    let dbc = Dbc::from_bytes(synthetic::bench_dbc().as_bytes(), "bench.dbc")?;
    for (label, dbc) in [("frames", None), ("frames_and_decode", Some(&dbc))] {
        let mut best = f64::INFINITY;
        let mut frames = 0;
        for _ in 0..passes {
            let options = ReadOptions {
                dbc,
                size_bytes: Some(bytes.len() as u64),
                ..ReadOptions::default()
            };
            let start = cpu_seconds();
            let ingest = read_from(&bytes[..], LogFormat::Mdf4, &options, None)?;
            best = best.min(cpu_seconds() - start);
            frames = ingest.stats.frames;
        }
        println!(
            "{label}: {frames} frames, best of {passes}: {best:.3} CPU s, {:.2} M frames per CPU s",
            frames as f64 / best / 1e6
        );
    }
    Ok(())
}
