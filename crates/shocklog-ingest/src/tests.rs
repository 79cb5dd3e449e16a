use super::*;
use std::cell::Cell;

fn read_text(text: &str, format: LogFormat, dbc: Option<&Dbc>) -> Ingest {
    let options = ReadOptions {
        dbc,
        ..ReadOptions::default()
    };
    read_from(text.as_bytes(), format, &options, None).unwrap()
}

fn test_dbc() -> Dbc {
    Dbc::from_bytes(
        b"VERSION \"\"\n\nNS_ :\n\nBS_:\n\nBU_: ECU\n\nBO_ 256 POTS: 4 ECU\n SG_ FL : 0|16@1+ (0.01,0) [0|0] \"mm\" ECU\n SG_ FR : 16|16@1+ (0.01,0) [0|0] \"mm\" ECU\n",
        "t.dbc",
    )
    .unwrap()
}

/// A file in the temporary directory, removed when dropped.
struct TempFile(PathBuf);

impl TempFile {
    fn new(name: &str, bytes: &[u8]) -> TempFile {
        let path =
            std::env::temp_dir().join(format!("shocklog-ingest-{}-{name}", std::process::id()));
        std::fs::write(&path, bytes).unwrap();
        TempFile(path)
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

#[test]
fn formats_are_told_from_content() {
    assert_eq!(
        LogFormat::detect(b"(1.000000) can0 123#00\n"),
        Ok(LogFormat::CandumpLog)
    );
    assert_eq!(
        LogFormat::detect(b"  can0  123   [1]  00\n"),
        Ok(LogFormat::CandumpStdout)
    );
    assert_eq!(
        LogFormat::detect(b"date Mon Jul 10 08:30:53 2015\nbase hex\n"),
        Ok(LogFormat::Asc)
    );
    assert_eq!(
        LogFormat::detect(b"   0.001 1 123 Rx d 1 00\n"),
        Ok(LogFormat::Asc)
    );
    assert_eq!(LogFormat::detect(b"\x89MCAP0\r\n"), Ok(LogFormat::Mcap));
    // No CAN frame, delimited text: CSV.
    assert_eq!(LogFormat::detect(b"time,value\n1,2\n"), Ok(LogFormat::Csv));
    assert_eq!(
        LogFormat::detect(b"\"Format\",\"MoTeC CSV File\"\n"),
        Ok(LogFormat::Csv)
    );
    assert!(LogFormat::detect(b"no frame and no delimiter\n").is_err());
    assert!(LogFormat::detect(b"\x00\x01\x02\x03\n")
        .unwrap_err()
        .contains("binary"));
}

#[test]
fn garbage_between_valid_lines_is_counted_and_the_rest_decoded() {
    let text = "(1.000000) can0 100#10270000\n\
                \x00\x01binary junk\n\
                (1.001000) can0 100#20270000\n\
                not a frame\n\
                (1.002000) can0 555#00\n\
                (1.003000) can0 100#3027\n\
                (1.004000) can0 20000080#0000000000000000\n\
                DROPCOUNT: dropped 2 CAN frames on 'can0' socket (total drops 2)\n";
    let dbc = test_dbc();
    let ingest = read_text(text, LogFormat::CandumpLog, Some(&dbc));
    let s = &ingest.stats;
    assert_eq!((s.lines, s.frames, s.malformed_lines), (8, 5, 2));
    assert_eq!(
        s.malformed_examples.iter().map(|e| e.0).collect::<Vec<_>>(),
        vec![2, 4]
    );
    assert_eq!(
        (s.unknown_id_frames, s.error_frames, s.dropped_frames),
        (1, 1, 2)
    );
    assert_eq!(s.short_frame_signals, 1, "the 2-byte frame lacks FR");
    let fl = ingest.table.get("POTS.FL").unwrap();
    assert_eq!(
        fl.time_ns,
        vec![1_000_000_000, 1_001_000_000, 1_003_000_000]
    );
    assert!((fl.values[0] - 100.0).abs() < 1e-9);
    assert_eq!(ingest.table.get("POTS.FR").unwrap().len(), 2);
    assert_eq!(s.per_id[&0x100].count, 3);
    assert_eq!(s.format, Some(LogFormat::CandumpLog));
}

#[test]
fn gaps_are_found_per_id() {
    let mut text = String::new();
    for i in 0..20 {
        let t = if i < 10 { i } else { i + 50 };
        text += &format!("({}.{:06}) can0 100#00000000\n", 1, t * 1000);
    }
    let ingest = read_text(&text, LogFormat::CandumpLog, None);
    let id = &ingest.stats.per_id[&0x100];
    assert_eq!(id.gaps, 1);
    assert_eq!(id.gap_examples, vec![(1_009_000_000, 51_000_000)]);
}

#[test]
fn stdout_delta_timestamps_are_summed() {
    let text = " (000.000000)  can0  100   [4]  10 27 00 00\n (000.010000)  can0  100   [4]  10 27 00 00\n (000.010000)  can0  100   [4]  10 27 00 00\n (000.009000)  can0  100   [4]  10 27 00 00\n";
    let ingest = read_text(text, LogFormat::CandumpStdout, None);
    let id = &ingest.stats.per_id[&0x100];
    assert_eq!((id.first_ns, id.last_ns), (0, 29_000_000));
    assert!(ingest.stats.notes[0].contains("-td"));
    let text = " (000.000000)  can0  100   [4]  10 27 00 00\n (000.010000)  can0  100   [4]  10 27 00 00\n (000.020000)  can0  100   [4]  10 27 00 00\n";
    let ingest = read_text(text, LogFormat::CandumpStdout, None);
    assert_eq!(ingest.stats.per_id[&0x100].last_ns, 20_000_000);
}

#[test]
fn huge_dropcounts_saturate_and_constant_deltas_are_deltas() {
    let text = "DROPCOUNT: dropped 9999999999999999999 CAN frames\nDROPCOUNT: dropped 9999999999999999999 CAN frames\n";
    assert_eq!(
        read_text(text, LogFormat::CandumpLog, None)
            .stats
            .dropped_frames,
        u64::MAX
    );
    // Regression: `candump -td` on a periodic bus gives equal deltas, never decreasing.
    let line = " (000.010000)  can0  100   [1]  00\n";
    let ingest = read_text(&line.repeat(5), LogFormat::CandumpStdout, None);
    assert_eq!(ingest.stats.per_id[&0x100].last_ns, 50_000_000);
    assert_eq!(ingest.stats.backwards_timestamps, 0);
}

#[test]
fn asc_date_headers_become_notes() {
    let text = "date Mon Jul 10 08:30:53.850 am 2015\nbase hex  timestamps absolute\n   0.001 1 123 Rx d 1 00\n";
    let ingest = read_text(text, LogFormat::Asc, None);
    assert_eq!((ingest.stats.frames, ingest.stats.comment_lines), (1, 2));
    assert_eq!(
        ingest.stats.notes,
        vec!["ASC date header: Mon Jul 10 08:30:53.850 am 2015".to_owned()]
    );
}

#[test]
fn csv_through_read_from_uses_the_csv_reader() {
    let dbc = test_dbc();
    let ingest = read_text("time,a\n0.5,2\n", LogFormat::Csv, Some(&dbc));
    assert_eq!(ingest.table.get("a").unwrap().time_ns, vec![500_000_000]);
    assert_eq!(ingest.stats.format, Some(LogFormat::Csv));
    assert!(ingest
        .stats
        .notes
        .iter()
        .any(|n| n.contains("`t.dbc` is not used")));
    let error =
        read_from(&b"1,2\n"[..], LogFormat::Csv, &ReadOptions::default(), None).unwrap_err();
    assert!(
        matches!(
            error,
            IngestError::Csv {
                source: csv::CsvError::NoHeader { first_data_line: 1 },
                ..
            }
        ),
        "{error}"
    );
    assert_eq!(error.to_string(), "cannot read `<input>` as CSV");
}

#[test]
fn overlong_lines_count_as_unreadable() {
    let mut text = "(1.000000) can0 100#10270000\n".to_string();
    text += &"x".repeat(lines::MAX_LINE_BYTES * 3);
    text += "\n(1.001000) can0 100#10270000\n";
    let ingest = read_text(&text, LogFormat::CandumpLog, None);
    assert_eq!(
        (
            ingest.stats.frames,
            ingest.stats.overlong_lines,
            ingest.stats.unreadable_lines()
        ),
        (2, 1, 1)
    );
}

#[test]
fn files_are_read_with_their_name_progress_and_a_tap() {
    let text = "(1.000000) can0 100#10270000\n(1.001000) can0 100#20270000\n";
    let file = TempFile::new("tap.log", text.as_bytes());
    let dbc = test_dbc();
    let read_bytes = Cell::new(0u64);
    let progress = |bytes: u64| read_bytes.set(bytes);
    let options = ReadOptions {
        dbc: Some(&dbc),
        progress: Some(&progress),
        ..ReadOptions::default()
    };
    let ingest = read(&file.0, &options).unwrap();
    assert_eq!(ingest.stats.source, file.0.display().to_string());
    assert_eq!(ingest.stats.format, Some(LogFormat::CandumpLog));
    assert_eq!(ingest.table.get("POTS.FL").unwrap().len(), 2);
    assert_eq!(read_bytes.get(), text.len() as u64);
    assert_eq!(
        OpenLog::open(&file.0).unwrap().format(),
        LogFormat::CandumpLog
    );
    let mut seen = Vec::new();
    let stats = read_frames(&file.0, &ReadOptions::default(), &mut |frame| {
        seen.push(frame.timestamp_ns)
    })
    .unwrap();
    assert_eq!(seen, vec![1_000_000_000, 1_001_000_000]);
    assert_eq!((stats.frames, stats.unknown_id_frames), (2, 0));
}

#[test]
fn unreadable_files_are_errors_naming_them() {
    let empty = TempFile::new("empty.log", b"");
    let error = read(&empty.0, &ReadOptions::default()).unwrap_err();
    assert!(matches!(error, IngestError::Empty { .. }), "{error}");
    let junk = TempFile::new("junk.log", b"no frame and no delimiter\n");
    let error = read(&junk.0, &ReadOptions::default()).unwrap_err();
    assert!(
        error.to_string().contains("cannot tell the format of `")
            && error.to_string().contains("junk.log"),
        "{error}"
    );
    let missing = std::env::temp_dir().join("shocklog-ingest-no-such-file.log");
    assert!(matches!(
        read(&missing, &ReadOptions::default()),
        Err(IngestError::Read { .. })
    ));
}
