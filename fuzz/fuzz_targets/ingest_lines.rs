//! The whole input as a log, through `read_from` for each text format, decoded with a
//! small fixed DBC (Intel, Motorola, signed, float, multiplexed, extended ID, CAN FD);
//! read on one thread and on two in chunks of 61 bytes, which must agree in everything.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shocklog_ingest::dbc::Dbc;
use shocklog_ingest::{read_from, LogFormat, ReadOptions};
use std::sync::OnceLock;

const DBC: &str = r#"VERSION ""

NS_ :

BS_:

BU_: ECU

BO_ 291 Intel: 8 ECU
 SG_ Speed : 0|16@1+ (0.01,0) [0|655.35] "m/s" ECU
 SG_ Temp : 16|8@1- (0.5,-40) [-104|23.5] "degC" ECU
 SG_ Flag : 24|1@1+ (1,0) [0|1] "" ECU

BO_ 1110 Motorola: 8 ECU
 SG_ Pos : 7|12@0+ (0.1,0) [0|409.5] "mm" ECU
 SG_ Delta : 19|10@0- (1,0) [-512|511] "" ECU

BO_ 2147488256 Ext: 8 ECU
 SG_ Mux M : 0|8@1+ (1,0) [0|255] "" ECU
 SG_ A m0 : 8|16@1+ (1,0) [0|65535] "" ECU
 SG_ B m1 : 8|24@1- (1,0) [0|0] "" ECU
 SG_ F : 32|32@1- (1,0) [0|0] "" ECU

BO_ 1024 Fd: 64 ECU
 SG_ Wide : 0|64@1+ (1,0) [0|0] "" ECU
 SG_ Last : 504|8@1+ (1,0) [0|255] "" ECU

SIG_VALTYPE_ 2147488256 F : 1;
"#;

fn dbc() -> &'static Dbc {
    static DBC_CELL: OnceLock<Dbc> = OnceLock::new();
    DBC_CELL.get_or_init(|| Dbc::from_bytes(DBC.as_bytes(), "fuzz.dbc").expect("fixed DBC"))
}

fuzz_target!(|data: &[u8]| {
    let options = ReadOptions {
        dbc: Some(dbc()),
        threads: Some(1),
        ..ReadOptions::default()
    };
    let chunked = ReadOptions {
        threads: Some(2),
        chunk_bytes: Some(61),
        ..options.clone()
    };
    for format in [
        LogFormat::CandumpLog,
        LogFormat::CandumpStdout,
        LogFormat::Asc,
        LogFormat::Trc,
    ] {
        let ingest =
            read_from(data, format, &options, None).expect("reading from a slice cannot fail");
        assert!(ingest.stats.frames <= ingest.stats.lines);
        let apart =
            read_from(data, format, &chunked, None).expect("reading from a slice cannot fail");
        assert_eq!(format!("{ingest:?}"), format!("{apart:?}"), "{format:?}");
    }
});
