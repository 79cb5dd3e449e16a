//! Writes the synthetic benchmark bus: `DIR/bench.log` (candump -l), the same frames as
//! `DIR/bench.blf` (Vector BLF, zlib containers of 128 KiB as python-can writes) and
//! `DIR/bench.dbc`.
//! Usage: `cargo run --release --example make_bench_log -- DIR [FRAMES] [SEED]`.

use std::io::{BufWriter, Write as _};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let dir = std::path::PathBuf::from(
        args.next()
            .ok_or("usage: make_bench_log DIR [FRAMES] [SEED]")?,
    );
    let frames: u64 = args
        .next()
        .map(|a| a.parse())
        .transpose()?
        .unwrap_or(5_000_000);
    let seed: u64 = args.next().map(|a| a.parse()).transpose()?.unwrap_or(1);
    std::fs::create_dir_all(&dir)?;
    std::fs::write(
        dir.join("bench.dbc"),
        shocklog_ingest::synthetic::bench_dbc(),
    )?;
    let mut out = BufWriter::new(std::fs::File::create(dir.join("bench.log"))?);
    let bytes = shocklog_ingest::synthetic::write_bench_log(&mut out, frames, seed, 1_765_432_100)?;
    out.flush()?;
    drop(out);
    let blf = std::fs::File::create(dir.join("bench.blf"))?;
    let mut writer =
        shocklog_ingest::blf::writer::BlfWriter::new(BufWriter::new(blf), 1 << 17, true)?;
    let mut failed = None;
    let mut tap = |frame: &shocklog_ingest::frame::Frame| {
        if let Err(e) = writer.frame(frame) {
            failed.get_or_insert(e);
        }
    };
    let log = std::io::BufReader::new(std::fs::File::open(dir.join("bench.log"))?);
    shocklog_ingest::read_from(
        log,
        shocklog_ingest::LogFormat::CandumpLog,
        &shocklog_ingest::ReadOptions::default(),
        Some(&mut tap),
    )?;
    if let Some(e) = failed {
        return Err(e.into());
    }
    writer.finish()?.flush()?;
    eprintln!(
        "wrote {} ({frames} frames, {bytes} bytes), bench.blf and bench.dbc",
        dir.join("bench.log").display()
    );
    Ok(())
}
