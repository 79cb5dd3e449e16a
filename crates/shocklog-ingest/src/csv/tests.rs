use super::layout::sniff_delimiter;
use super::tokens::{parse_time_ns, Fields, TimeError};
use super::*;

fn read(text: &str) -> Ingest {
    read_with(text, &CsvOptions::default())
}

fn read_with(text: &str, options: &CsvOptions) -> Ingest {
    super::read(text.as_bytes(), options, None, &mut |_| {}).unwrap()
}

fn csv(ingest: &Ingest) -> &CsvStats {
    ingest.stats.csv.as_ref().unwrap()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

const MOTEC: &str = "\"Format\",\"MoTeC CSV File\",,,\"Workbook\",\"\"\r
\"Venue\",\"Calder Park\",,,\"Worksheet\",\"\"\r
\"Vehicle\",\"FS2019\",,,\"Vehicle Desc\",\"\"\r
\"Driver\",\"A. Driver\",,,\"Engine ID\",\"\"\r
\"Device\",\"ADL3\"\r
\"Comment\",\"\",,,\"Session\",\"Autocross 2\"\r
\"Log Date\",\"13/12/2026\",,,\"Origin Time\",\"0.000\",\"s\"\r
\"Log Time\",\"09:30:00\",,,\"Start Time\",\"0.000\",\"s\"\r
\"Sample Rate\",\"500.000\",\"Hz\",,\"End Time\",\"0.006\",\"s\"\r
\"Duration\",\"0.006\",\"s\",,\"Start Distance\",\"0\",\"m\"\r
\"Range\",\"entire outing\",,,\"End Distance\",\"0\",\"m\"\r
\"Beacon Markers\",\"\"\r
\r
\r
\"Time\",\"Distance\",\"Damper Pos FL\",\"Gear\",\"Brake Pres\"\r
\"s\",\"m\",\"mm\",\"\",\"bar\"\r
\r
\r
\"0.000\",\"0.0\",\"25.10\",\"N\",\"\"\r
\"0.002\",\"0.03\",\"25.20\",\"1\",\"3.5\"\r
\"0.004\",\"0.06\",\"25.30\",\"1\",\"\"\r
\"0.006\",\"0.09\",\"25.40\",\"2\",\"4.0\"\r
";

#[test]
fn motec_exports_give_metadata_units_and_missing_samples() {
    let ingest = read(MOTEC);
    let c = csv(&ingest);
    assert_eq!(c.dialect, CsvDialect::Motec);
    assert_eq!((c.header_line, c.units_line), (15, Some(16)));
    assert_eq!(
        (c.time_column.as_str(), c.time_unit.as_str()),
        ("Time", "s")
    );
    assert_eq!(c.data_rows, 4);
    assert!(c.metadata.contains(&("Venue".into(), "Calder Park".into())));
    assert!(c
        .metadata
        .contains(&("Sample Rate".into(), "500.000 Hz".into())));
    assert!(c
        .metadata
        .contains(&("Origin Time".into(), "0.000 s".into())));
    assert!(c
        .metadata
        .contains(&("Session".into(), "Autocross 2".into())));
    assert!(ingest
        .stats
        .notes
        .iter()
        .any(|n| n == "metadata: Venue = Calder Park"));
    let pos = ingest.table.get("Damper Pos FL").unwrap();
    assert_eq!(pos.unit, "mm");
    assert_eq!(pos.time_ns, vec![0, 2_000_000, 4_000_000, 6_000_000]);
    assert!(close(pos.values[3], 25.4));
    let brake = ingest.table.get("Brake Pres").unwrap();
    assert_eq!(
        brake.time_ns,
        vec![2_000_000, 6_000_000],
        "empty cells are missing"
    );
    assert_eq!(brake.unit, "bar");
    // `N` in an otherwise numeric column is one bad cell, not a text column.
    assert_eq!(c.non_numeric_cells, 1);
    assert_eq!(
        c.non_numeric_examples,
        vec![(19, "column `Gear`: `N`".to_owned())]
    );
    assert_eq!(ingest.table.get("Gear").unwrap().len(), 3);
    assert_eq!(ingest.stats.unreadable_lines(), 0);
    assert_eq!(c.blank_lines, 2, "the two after the units row");
}

const AIM: &str = "Format,AiM CSV File
Session,Test Session
Vehicle,FS2019
Racer,Test Driver
Championship,FS
Comment,
Date,\"Monday, May 5, 2025\"
Time,10:00 AM
Sample Rate,100
Duration,0.030
Segment,Session
Beacon Markers,0.010,0.030
Segment Times,0:00.010,0:00.020

Time,GPS Speed,LatAcc,Lap
s,km/h,g,

0.000,54.0,0.10,Out
0.010,54.5,0.20,Out
0.020,55.0,0.30,Lap 1
0.030,55.5,0.40,Lap 1
";

#[test]
fn aim_exports_skip_the_time_of_day_row_and_text_columns() {
    let ingest = read(AIM);
    let c = csv(&ingest);
    assert_eq!(c.dialect, CsvDialect::Aim);
    assert_eq!((c.header_line, c.units_line), (15, Some(16)));
    assert!(c.metadata.contains(&("Time".into(), "10:00 AM".into())));
    assert!(c
        .metadata
        .contains(&("Beacon Markers".into(), "0.010 0.030".into())));
    assert!(c
        .metadata
        .contains(&("Date".into(), "Monday, May 5, 2025".into())));
    assert_eq!(c.text_columns, vec!["Lap".to_owned()]);
    assert_eq!(c.non_numeric_cells, 0, "a text column is not an error");
    assert_eq!(ingest.table.signals.len(), 2);
    let speed = ingest.table.get("GPS Speed").unwrap();
    assert_eq!(speed.unit, "km/h");
    assert_eq!(speed.time_ns[3], 30_000_000);
    assert!(close(speed.values[3], 55.5));
    assert_eq!(ingest.table.get("LatAcc").unwrap().unit, "g");
    assert_eq!(ingest.stats.unreadable_lines(), 0);
}

#[test]
fn semicolons_with_decimal_commas_and_units_in_the_header() {
    let text = "Zeit;pot_fl [mm];pot_fr (mm);note\n0,000;25,5;\"24,75\";a\n0,001;26;24,5;b\n";
    let ingest = read_with(
        text,
        &CsvOptions {
            delimiter: None,
            time_column: Some("zeit".into()),
        },
    );
    let c = csv(&ingest);
    assert_eq!((c.delimiter.as_str(), c.decimal_comma), (";", true));
    assert_eq!(c.units_line, None);
    let fl = ingest.table.get("pot_fl").unwrap();
    assert_eq!(fl.unit, "mm");
    assert_eq!(fl.time_ns, vec![0, 1_000_000]);
    assert_eq!(fl.values, vec![25.5, 26.0]);
    let fr = ingest.table.get("pot_fr").unwrap();
    assert_eq!((fr.unit.as_str(), fr.values[0]), ("mm", 24.75));
    assert_eq!(c.text_columns, vec!["note".to_owned()]);
    // Given as a flag, the delimiter is not sniffed.
    let tabs = "time_ms\tx\n1\t2\n2\t3\n";
    let ingest = read_with(
        tabs,
        &CsvOptions {
            delimiter: Some(b'\t'),
            time_column: None,
        },
    );
    assert_eq!(csv(&ingest).time_unit, "ms");
    assert_eq!(
        ingest.table.get("x").unwrap().time_ns,
        vec![1_000_000, 2_000_000]
    );
}

#[test]
fn a_units_row_after_a_plain_header_and_ms_time() {
    let ingest = read("t,pot_fl,speed\nms,mm,km/h\n0,1,2\n2.5,1.5,3\n");
    let c = csv(&ingest);
    assert_eq!((c.units_line, c.time_unit.as_str()), (Some(2), "ms"));
    assert_eq!(c.time_column, "t", "first column, increasing: the time");
    let fl = ingest.table.get("pot_fl").unwrap();
    assert_eq!((fl.unit.as_str(), fl.time_ns[1]), ("mm", 2_500_000));
}

#[test]
fn epoch_seconds_keep_their_microseconds() {
    assert_eq!(
        parse_time_ns("1765432100.000005", 1_000_000_000, false),
        Ok(1_765_432_100_000_005_000)
    );
    assert_eq!(parse_time_ns("-0,5", 1_000_000_000, true), Ok(-500_000_000));
    assert_eq!(parse_time_ns("1e-3", 1_000_000_000, false), Ok(1_000_000));
    assert_eq!(parse_time_ns("1.2.3", 1, false), Err(TimeError::NotNumber));
    assert_eq!(parse_time_ns(".", 1, false), Err(TimeError::NotNumber));
    assert_eq!(parse_time_ns("inf", 1, false), Err(TimeError::NotNumber));
    assert_eq!(parse_time_ns("NaN", 1, false), Err(TimeError::NotNumber));
}

#[test]
fn times_beyond_2_pow_32_seconds_either_side_are_out_of_range() {
    let s = 1_000_000_000;
    let out = Err(TimeError::OutOfRange);
    assert_eq!(
        parse_time_ns("4294967295.999999999", s, false),
        Ok(4_294_967_295_999_999_999)
    );
    assert_eq!(
        parse_time_ns("-4294967295.999999999", s, false),
        Ok(-4_294_967_295_999_999_999)
    );
    assert_eq!(parse_time_ns("4294967296", s, false), out);
    assert_eq!(parse_time_ns("-5000000000", s, false), out);
    assert_eq!(parse_time_ns("99999999999999999999", 1, false), out);
    assert_eq!(parse_time_ns("9223372036854775807", 1, false), out);
    assert_eq!(parse_time_ns(&"9".repeat(60_000), 1_000_000, false), out);
    assert_eq!(parse_time_ns("5e9", s, false), out);
    assert_eq!(parse_time_ns("1e400", s, false), out);
    assert_eq!(
        parse_time_ns("4294967295000", 1_000_000, false),
        Ok(4_294_967_295_000_000_000)
    );
}

#[test]
fn special_floats_are_values_and_empty_cells_missing() {
    use super::tokens::{parse_cell, Cell};
    assert_eq!(parse_cell("inf", false), Cell::Number(f64::INFINITY));
    assert_eq!(parse_cell("-inf", false), Cell::Number(f64::NEG_INFINITY));
    assert_eq!(parse_cell("+Infinity", false), Cell::Number(f64::INFINITY));
    // A number too large for an f64 is not infinity: nobody wrote that value.
    assert_eq!(parse_cell("1111e111111111", false), Cell::Text);
    assert_eq!(parse_cell("-1e400", false), Cell::Text);
    assert_eq!(parse_cell("1e308", false), Cell::Number(1e308));
    assert!(matches!(parse_cell("NaN", false), Cell::Number(v) if v.is_nan()));
    assert_eq!(parse_cell("-0.0", false).clone(), Cell::Number(-0.0));
    assert!(matches!(parse_cell("-0.0", false), Cell::Number(v) if v.is_sign_negative()));
    assert_eq!(parse_cell("5e-324", false), Cell::Number(5e-324));
    assert_eq!(parse_cell(" ", false), Cell::Missing);
    assert_eq!(parse_cell("n/a", false), Cell::Text);
}

#[test]
fn ragged_rows_bad_cells_and_bad_times_are_counted_with_line_numbers() {
    let text = "time,a,b\n\
                0.0,1,2\n\
                0.1,1\n\
                0.2,1,2,3\n\
                0.3,x,2\n\
                ,1,2\n\
                abc,1,2\n\
                0.4,\"open,2\n\
                0.5,1,2\n";
    let ingest = read(text);
    let c = csv(&ingest);
    assert_eq!(c.data_rows, 5);
    assert_eq!(c.ragged_rows, 2);
    assert_eq!(
        c.ragged_examples.iter().map(|e| e.0).collect::<Vec<_>>(),
        vec![3, 4]
    );
    assert_eq!(c.non_numeric_cells, 1);
    assert_eq!(c.non_numeric_examples[0], (5, "column `a`: `x`".to_owned()));
    let s = &ingest.stats;
    assert_eq!(s.malformed_lines, 3);
    assert_eq!(
        s.malformed_examples.iter().map(|e| e.0).collect::<Vec<_>>(),
        vec![6, 7, 8]
    );
    assert!(s.malformed_examples[2].1.contains("line breaks"));
    assert_eq!(ingest.table.get("a").unwrap().len(), 4);
    assert_eq!(ingest.table.get("b").unwrap().len(), 4, "0.1 lacks b");
}

#[test]
fn duplicate_and_backwards_times_are_counted_and_kept() {
    let ingest = read("time,a\n0.0,1\n0.1,2\n0.1,3\n0.05,4\n0.2,5\n");
    let c = csv(&ingest);
    assert_eq!((c.duplicate_times, c.backwards_times), (1, 1));
    assert_eq!(c.duplicate_time_examples[0].0, 4);
    assert_eq!(c.backwards_time_examples[0].0, 5);
    assert!(c.backwards_time_examples[0].1.contains("0.050000"));
    assert_eq!(ingest.table.get("a").unwrap().len(), 5);
    assert_eq!(ingest.stats.unreadable_lines(), 0);
}

#[test]
fn a_byte_order_mark_and_a_trailing_delimiter_are_not_columns() {
    let ingest = read("\u{feff}Time,a,\n0.0,1,\n0.1,2,\n");
    let c = csv(&ingest);
    assert_eq!((c.time_column.as_str(), c.ragged_rows), ("Time", 0));
    assert_eq!(ingest.table.signals.len(), 1);
    assert_eq!(ingest.table.get("a").unwrap().values, vec![1.0, 2.0]);
}

#[test]
fn a_truncated_last_line_is_a_ragged_row() {
    let ingest = read("time,a,b\n0.0,1,2\n0.1,1,2\n0.2,1");
    let c = csv(&ingest);
    assert_eq!((c.data_rows, c.ragged_rows), (3, 1));
    assert_eq!(c.ragged_examples[0].0, 4);
    assert_eq!(ingest.table.get("b").unwrap().len(), 2);
}

#[test]
fn empty_and_header_only_inputs() {
    assert!(matches!(
        super::read(&b""[..], &CsvOptions::default(), None, &mut |_| {}),
        Err(CsvError::NoLayout { .. })
    ));
    assert!(matches!(
        super::read(
            &b"1,2\n3,4\n"[..],
            &CsvOptions::default(),
            None,
            &mut |_| {}
        ),
        Err(CsvError::NoHeader { first_data_line: 1 })
    ));
    let ingest = read("Time,pot_fl [mm]\n");
    assert_eq!(csv(&ingest).data_rows, 0);
    assert_eq!(ingest.table.signals.len(), 1);
    assert_eq!(ingest.table.get("pot_fl").unwrap().unit, "mm");
    assert!(ingest
        .stats
        .notes
        .iter()
        .any(|n| n.contains("no data rows")));
}

#[test]
fn a_missing_time_column_is_a_clear_error() {
    let error = super::read(
        &b"a,b\n2,1\n1,2\n"[..],
        &CsvOptions::default(),
        None,
        &mut |_| {},
    )
    .unwrap_err()
    .to_string();
    assert!(
        error.contains("no time column") && error.contains("`a`"),
        "{error}"
    );
    let error = super::read(
        &b"time,b\n1,2\n"[..],
        &CsvOptions {
            delimiter: None,
            time_column: Some("stamp".into()),
        },
        None,
        &mut |_| {},
    )
    .unwrap_err()
    .to_string();
    assert!(
        error.contains("`stamp`") && error.contains("`time`"),
        "{error}"
    );
    // The header named is the one before the data, not a metadata row.
    let error = super::read(
        MOTEC.as_bytes(),
        &CsvOptions {
            delimiter: None,
            time_column: Some("Zeit".into()),
        },
        None,
        &mut |_| {},
    )
    .unwrap_err()
    .to_string();
    assert!(
        error.contains("line 15 has no column `Zeit`") && error.contains("`Damper Pos FL`"),
        "{error}"
    );
    let error = super::read(
        &b"Time [h],b\n1,2\n"[..],
        &CsvOptions::default(),
        None,
        &mut |_| {},
    )
    .unwrap_err()
    .to_string();
    assert!(error.contains("unit `h`"), "{error}");
}

#[test]
fn a_header_without_data_in_the_first_lines_is_an_error() {
    let text = format!("Time,a\n{}", "note,x\n".repeat(PREAMBLE_LINES));
    assert!(matches!(
        super::read(text.as_bytes(), &CsvOptions::default(), None, &mut |_| {}),
        Err(CsvError::NoLayout {
            lines: PREAMBLE_LINES
        })
    ));
}

#[test]
fn a_megabyte_line_is_skipped_not_buffered() {
    let mut text = "time,a\n0.0,1\n".to_string();
    text += &"9,".repeat(512 * 1024);
    text += "\n0.1,2\n";
    let ingest = read(&text);
    assert_eq!(ingest.stats.overlong_lines, 1);
    assert_eq!(ingest.stats.malformed_examples[0].0, 3);
    assert_eq!(ingest.table.get("a").unwrap().len(), 2);
    assert_eq!(ingest.stats.unreadable_lines(), 1);
}

#[test]
fn long_inputs_stream_past_the_layout_lookahead() {
    let mut text = "time,a\n".to_string();
    for i in 0..5000 {
        text += &format!("{}.{:03},{i}\n", i / 1000, i % 1000);
    }
    let ingest = read(&text);
    let a = ingest.table.get("a").unwrap();
    assert_eq!(a.len(), 5000);
    assert_eq!(a.time_ns[4999], 4_999_000_000);
    assert_eq!(a.values[4999], 4999.0);
    assert_eq!(ingest.stats.lines, 5001);
}

/// The fuzz target's checks (fuzz/fuzz_targets/csv_ingest.rs) over mutated samples
/// with a fixed seed, so they run with the unit tests too.
#[test]
fn mutated_inputs_never_panic_and_counts_add_up() {
    let seeds = [MOTEC, AIM, "time;a;b\n0,0;1;2\n0,1;x\n\"q\"\"\n;;\n"];
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let alphabet = b",;\t\"\n\r .-+e0123456789aNs[]()";
    for round in 0..600 {
        let mut data = seeds[round % seeds.len()].as_bytes().to_vec();
        for _ in 0..(next() % 12) {
            let at = (next() as usize) % (data.len() + 1);
            match next() % 3 {
                0 if at < data.len() => {
                    data.remove(at);
                }
                1 if at < data.len() => {
                    data[at] = alphabet[(next() as usize) % alphabet.len()];
                }
                _ => data.insert(at, alphabet[(next() as usize) % alphabet.len()]),
            }
        }
        for options in [
            CsvOptions::default(),
            CsvOptions {
                delimiter: Some(b';'),
                time_column: Some("time".into()),
            },
        ] {
            let Ok(ingest) = super::read(&data[..], &options, None, &mut |_| {}) else {
                continue;
            };
            let stats = &ingest.stats;
            let csv = stats.csv.as_ref().unwrap();
            assert!(csv.data_rows + stats.malformed_lines + stats.overlong_lines <= stats.lines);
            assert!(csv.ragged_rows <= csv.data_rows);
            for signal in &ingest.table.signals {
                assert_eq!(signal.time_ns.len(), signal.values.len());
                assert!(signal.len() as u64 <= csv.data_rows);
                assert!(signal.values.iter().all(|v| v.is_finite()));
            }
        }
    }
}

#[test]
fn quoted_fields_unescape_and_delimiters_are_sniffed() {
    let mut fields = Fields::default();
    assert!(fields.split(br#" "a ""b"", c" , 2 ,"" "#, b','));
    assert_eq!(
        (fields.get(0), fields.get(1), fields.get(2)),
        ("a \"b\", c", "2", "")
    );
    assert!(!fields.split(br#"1,"open"#, b','));
    let lines = |t: &str| -> Vec<(u64, Vec<u8>)> {
        t.lines().map(|l| (0, l.as_bytes().to_vec())).collect()
    };
    assert_eq!(sniff_delimiter(&lines("a;b;c\n1,5;2;3,25\n")), b';');
    assert_eq!(sniff_delimiter(&lines("a,b\n1,2\n")), b',');
    assert_eq!(sniff_delimiter(&lines("a\tb\n1,5\t2\n")), b'\t');
    assert!(looks_like_csv(b"time,value\n1,2\n"));
    assert!(!looks_like_csv(b"\x00\x01,\n"));
}

#[test]
fn preambles_describe_the_session_with_an_iso_start_time() {
    let motec = read(MOTEC).info;
    assert_eq!(motec.start_time.as_deref(), Some("2026-12-13T09:30:00"));
    assert_eq!(motec.venue.as_deref(), Some("Calder Park"));
    assert_eq!(motec.vehicle.as_deref(), Some("FS2019"));
    assert_eq!(motec.driver.as_deref(), Some("A. Driver"));
    assert_eq!(motec.device.as_deref(), Some("ADL3"));
    assert_eq!(motec.session.as_deref(), Some("Autocross 2"));
    assert_eq!(motec.comment, None, "an empty comment is not one");
    // Seconds into the log, not a time of day.
    assert!(motec
        .extra
        .contains(&("Start Time".to_owned(), "0.000 s".to_owned())));
    let aim = read(AIM).info;
    assert_eq!(aim.start_time.as_deref(), Some("2025-05-05T10:00:00"));
    assert_eq!(aim.driver.as_deref(), Some("Test Driver"));
    assert_eq!(aim.event.as_deref(), Some("FS"));
    assert_eq!(aim.session.as_deref(), Some("Test Session"));
    // A date this reader cannot read stays a pair, never a start time.
    let odd = read("Date,sometime in May\ntime_s,pot\n0.0,1\n0.1,2\n").info;
    assert_eq!(odd.start_time, None);
    assert_eq!(
        odd.extra,
        vec![("Date".to_owned(), "sometime in May".to_owned())]
    );
}
