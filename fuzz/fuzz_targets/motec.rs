//! MoTeC `.ld`: the whole input through `read_from` as a `.ld`, and its first bytes
//! through the `.ldx` scan. Damage is counted, never an error; panics, samples that
//! could not be in the input and counts that do not add up are findings.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shocklog_ingest::motec::ldx;
use shocklog_ingest::{read_from, LogFormat, ReadOptions};

fuzz_target!(|data: &[u8]| {
    let ingest = read_from(data, LogFormat::MotecLd, &ReadOptions::default(), None)
        .expect("a .ld in memory always reads");
    let stats = ingest.stats.motec.as_ref().expect("MoTeC stats are set");
    assert_eq!(stats.channels_read as usize, ingest.table.signals.len());
    assert!(stats.channels_read <= stats.channels);
    // Every sample read was in the input, at least 2 bytes each.
    assert!(stats.samples as usize <= data.len() / 2);
    for signal in &ingest.table.signals {
        assert_eq!(signal.time_ns.len(), signal.values.len());
        assert!(signal.time_ns.windows(2).all(|w| w[0] < w[1]));
    }
    let _ = ldx::parse(&String::from_utf8_lossy(data));
});
