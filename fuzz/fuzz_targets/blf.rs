//! The whole input as a Vector BLF file (a 144-byte file header is prepended when the
//! input does not start `LOGG`, so the fuzzer spends its time on the objects), read with
//! a small DBC. Damage must be recorded, never panic; a frame is never longer than 64
//! bytes, never before 0, and there are no more frames than objects.
#![no_main]

#[path = "common/pots_dbc.rs"]
mod pots_dbc;

use libfuzzer_sys::fuzz_target;
use shocklog_ingest::{read_from, LogFormat, ReadOptions};

fuzz_target!(|data: &[u8]| {
    let mut file = Vec::with_capacity(data.len() + 144);
    if !data.starts_with(b"LOGG") {
        let mut header = [0u8; 144];
        header[..4].copy_from_slice(b"LOGG");
        header[4..8].copy_from_slice(&144u32.to_le_bytes());
        // Start 2025-12-15 12:00:00.000.
        for (i, field) in [2025u16, 12, 1, 15, 12, 0, 0, 0].iter().enumerate() {
            header[40 + 2 * i..42 + 2 * i].copy_from_slice(&field.to_le_bytes());
        }
        file.extend_from_slice(&header);
    }
    file.extend_from_slice(data);
    let options = ReadOptions {
        dbc: Some(pots_dbc::dbc()),
        size_bytes: Some(file.len() as u64),
        ..ReadOptions::default()
    };
    let mut tap = |frame: &shocklog_ingest::frame::Frame| {
        assert!(frame.payload().len() <= 64);
        assert!(frame.timestamp_ns >= 0);
    };
    let ingest = read_from(&file[..], LogFormat::Blf, &options, Some(&mut tap))
        .expect("reading from memory cannot fail");
    let blf = ingest.stats.blf.expect("BLF stats");
    assert!(ingest.stats.frames <= blf.objects);
});
