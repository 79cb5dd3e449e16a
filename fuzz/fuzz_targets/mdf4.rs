//! The whole input as an MDF4 file (an ID block is prepended when missing, so the
//! fuzzer spends its time in the blocks after it), read with a small DBC. Damage must
//! be recorded, never panic, never loop, and frames never outnumber records.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shocklog_ingest::dbc::Dbc;
use shocklog_ingest::{read_from, LogFormat, ReadOptions};
use std::sync::OnceLock;

const DBC: &str = "VERSION \"\"\n\nNS_ :\n\nBS_:\n\nBU_: ECU\n\nBO_ 256 POTS: 4 ECU\n SG_ FL : 0|16@1+ (0.01,0) [0|0] \"mm\" ECU\n SG_ FR : 16|16@1- (0.01,0) [0|0] \"mm\" ECU\n";

fn dbc() -> &'static Dbc {
    static DBC_CELL: OnceLock<Dbc> = OnceLock::new();
    DBC_CELL.get_or_init(|| Dbc::from_bytes(DBC.as_bytes(), "fuzz.dbc").expect("fixed DBC"))
}

fuzz_target!(|data: &[u8]| {
    let mut file = Vec::with_capacity(data.len() + 64);
    if !data.starts_with(b"MDF     ") && !data.starts_with(b"UnFinMF ") {
        file.extend_from_slice(b"MDF     4.10    fuzz");
        file.resize(64, 0);
    }
    file.extend_from_slice(data);
    let options = ReadOptions {
        dbc: Some(dbc()),
        size_bytes: Some(file.len() as u64),
        ..ReadOptions::default()
    };
    let ingest = read_from(&file[..], LogFormat::Mdf4, &options, None)
        .expect("reading from memory cannot fail");
    let mdf = ingest.stats.mdf4.expect("MDF4 stats");
    assert!(ingest.stats.frames <= mdf.records);
});
