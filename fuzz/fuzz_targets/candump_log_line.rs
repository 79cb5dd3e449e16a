//! `candump -l` log lines: any bytes must parse to a record without panicking.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shocklog_ingest::candump::{parse_log_line, Record};

fuzz_target!(|data: &[u8]| {
    if let Record::Frame(frame) = parse_log_line(data) {
        // The payload slice must stay inside the 64-byte buffer.
        assert!(frame.payload().len() <= 64);
    }
});
