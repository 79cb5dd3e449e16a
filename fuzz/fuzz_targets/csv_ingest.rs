//! CSV: the whole input through `read_from` as CSV, detected and with the flags a user
//! could give (`;` with decimal commas, a named time column). Errors are fine (no header, no
//! time column); panics and counts that do not add up are findings.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shocklog_ingest::csv::CsvOptions;
use shocklog_ingest::{read_from, LogFormat, ReadOptions};

fuzz_target!(|data: &[u8]| {
    for csv in [
        CsvOptions::default(),
        CsvOptions {
            delimiter: Some(b';'),
            time_column: Some("time".into()),
        },
    ] {
        let options = ReadOptions {
            csv,
            ..ReadOptions::default()
        };
        let Ok(ingest) = read_from(data, LogFormat::Csv, &options, None) else {
            continue;
        };
        let stats = &ingest.stats;
        let csv = stats.csv.as_ref().expect("CSV stats are set");
        assert!(csv.data_rows + stats.malformed_lines + stats.overlong_lines <= stats.lines);
        assert!(csv.ragged_rows <= csv.data_rows);
        for signal in &ingest.table.signals {
            assert_eq!(signal.time_ns.len(), signal.values.len());
            assert!(signal.len() as u64 <= csv.data_rows);
            // Values may be infinite or NaN: `inf` and `NaN` cells are values (export
            // writes them; tests/hostile/fuzz_findings.rs keeps the input that showed it).
        }
    }
});
