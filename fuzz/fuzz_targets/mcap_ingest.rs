//! The whole input as an MCAP file (the magic is prepended when missing, so the fuzzer
//! spends its time past it), read with a small DBC, then catalogued. Damage must be
//! recorded, never panic, and never claim more frames than messages.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shocklog_ingest::dbc::Dbc;
use shocklog_ingest::mcap::catalog;
use shocklog_ingest::{read_from, LogFormat, ReadOptions};
use std::io::Cursor;
use std::sync::OnceLock;

const DBC: &str = "VERSION \"\"\n\nNS_ :\n\nBS_:\n\nBU_: ECU\n\nBO_ 256 POTS: 4 ECU\n SG_ FL : 0|16@1+ (0.01,0) [0|0] \"mm\" ECU\n SG_ FR : 16|16@1- (0.01,0) [0|0] \"mm\" ECU\n";

fn dbc() -> &'static Dbc {
    static DBC_CELL: OnceLock<Dbc> = OnceLock::new();
    DBC_CELL.get_or_init(|| Dbc::from_bytes(DBC.as_bytes(), "fuzz.dbc").expect("fixed DBC"))
}

fuzz_target!(|data: &[u8]| {
    let mut file = Vec::with_capacity(data.len() + 8);
    if !data.starts_with(b"\x89MCAP0\r\n") {
        file.extend_from_slice(b"\x89MCAP0\r\n");
    }
    file.extend_from_slice(data);
    let size = file.len() as u64;
    let options = ReadOptions {
        dbc: Some(dbc()),
        size_bytes: Some(size),
        ..ReadOptions::default()
    };
    let ingest = read_from(&file[..], LogFormat::Mcap, &options, None)
        .expect("reading from memory cannot fail");
    let mcap = ingest.stats.mcap.expect("MCAP stats");
    assert!(ingest.stats.frames <= mcap.messages);
    let _ = catalog(Cursor::new(&file), size).expect("reading from memory cannot fail");
});
