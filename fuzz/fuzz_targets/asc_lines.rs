//! Vector ASC: the input split into lines, all through one parser (header state such as
//! `base dec` and `timestamps relative` carries over from line to line).
#![no_main]

use libfuzzer_sys::fuzz_target;
use shocklog_ingest::asc::AscParser;
use shocklog_ingest::candump::Record;

fuzz_target!(|data: &[u8]| {
    let mut parser = AscParser::default();
    for line in data.split(|&b| b == b'\n') {
        if let Record::Frame(frame) = parser.parse_line(line) {
            assert!(frame.payload().len() <= 64);
        }
    }
});
