//! DBC text, then frames: the input is split at the first NUL byte. The part before it
//! is compiled as a DBC; if that succeeds, the part after it is cut into frames of up to
//! 64 bytes (each chunk's first byte gives its length, 0..=64) and every chunk is
//! decoded as every message of the DBC.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shocklog_ingest::dbc::Dbc;

fuzz_target!(|data: &[u8]| {
    let (dbc_bytes, mut frames) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[][..]),
    };
    let Ok(dbc) = Dbc::from_bytes(dbc_bytes, "fuzz.dbc") else {
        return;
    };
    let mut keys: Vec<u32> = dbc.message_names.keys().copied().collect();
    keys.sort_unstable();
    let signal_count = dbc.signals.len();
    let mut chunks: Vec<&[u8]> = Vec::new();
    while let Some((&len, rest)) = frames.split_first() {
        let len = usize::from(len % 65).min(rest.len());
        chunks.push(&rest[..len]);
        frames = &rest[len..];
    }
    if chunks.is_empty() {
        chunks.push(&[]);
        chunks.push(&[0xFF; 64]);
    }
    for key in keys {
        for chunk in &chunks {
            let decoded = dbc.decode(key, chunk, |index, _value| {
                assert!(index < signal_count, "signal index out of range");
            });
            assert!(decoded.is_some(), "a key from message_names did not decode");
        }
    }
});
