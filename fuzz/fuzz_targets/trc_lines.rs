//! PEAK TRC: the input split into lines, all through one parser (the header's version,
//! start time and columns carry over from line to line). Every line the fast path takes
//! must read the same through the general parser.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shocklog_ingest::candump::Record;
use shocklog_ingest::trc::TrcParser;

fuzz_target!(|data: &[u8]| {
    let mut parser = TrcParser::default();
    for line in data.split(|&b| b == b'\n') {
        if let Some((fast, general)) = parser.fast_and_general(line) {
            assert_eq!(fast, general, "the fast path and the general parser differ");
        }
        if let Record::Frame(frame) = parser.parse_line(line) {
            assert!(frame.payload().len() <= 64);
            assert!(frame.timestamp_ns >= 0);
        }
    }
});
