//! The whole input as an MCAP file (the magic is prepended when missing, so the fuzzer
//! spends its time past it), read with a small DBC, then catalogued. Damage must be
//! recorded, never panic, and never claim more frames than messages.
#![no_main]

#[path = "common/pots_dbc.rs"]
mod pots_dbc;

use libfuzzer_sys::fuzz_target;
use shocklog_ingest::mcap::catalog;
use shocklog_ingest::{read_from, LogFormat, ReadOptions};
use std::io::Cursor;

fuzz_target!(|data: &[u8]| {
    let mut file = Vec::with_capacity(data.len() + 8);
    if !data.starts_with(b"\x89MCAP0\r\n") {
        file.extend_from_slice(b"\x89MCAP0\r\n");
    }
    file.extend_from_slice(data);
    let size = file.len() as u64;
    let options = ReadOptions {
        dbc: Some(pots_dbc::dbc()),
        size_bytes: Some(size),
        ..ReadOptions::default()
    };
    let ingest = read_from(&file[..], LogFormat::Mcap, &options, None)
        .expect("reading from memory cannot fail");
    let mcap = ingest.stats.mcap.expect("MCAP stats");
    assert!(ingest.stats.frames <= mcap.messages);
    let _ = catalog(Cursor::new(&file), size).expect("reading from memory cannot fail");
});
