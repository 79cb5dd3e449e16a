//! candump default stdout lines: any bytes must parse without panicking.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shocklog_ingest::candump::{parse_stdout_line, StdoutRecord};

fuzz_target!(|data: &[u8]| {
    if let StdoutRecord::Frame { frame, .. } = parse_stdout_line(data) {
        assert!(frame.payload().len() <= 64);
    }
});
