use super::*;
use crate::format::LogFormat;

/// The records of a TRC text, line by line.
fn records(text: &str) -> Vec<Record> {
    let mut parser = TrcParser::default();
    text.lines()
        .map(|l| parser.parse_line(l.as_bytes()))
        .collect()
}

fn frames(text: &str) -> Vec<Frame> {
    records(text)
        .into_iter()
        .filter_map(|r| match r {
            Record::Frame(f) => Some(f),
            _ => None,
        })
        .collect()
}

fn malformed(text: &str) -> Vec<&'static str> {
    records(text)
        .into_iter()
        .filter_map(|r| match r {
            Record::Malformed(reason) => Some(reason),
            _ => None,
        })
        .collect()
}

/// `$STARTTIME=46006.5` is 2025-12-15 12:00:00 UTC: 1765800000 s.
const START_S: i64 = 1_765_800_000;

#[test]
fn the_start_time_is_days_since_1899_12_30_to_the_microsecond() {
    assert_eq!(start_time_ns(b"46006.5"), Some(START_S * 1_000_000_000));
    assert_eq!(start_time_ns(b"25569"), Some(0));
    // 1 us = 1.1574074074e-11 days; a double's last digits round to the microsecond.
    assert_eq!(start_time_ns(b"25569.000000000011574074"), Some(1000));
    assert_eq!(start_time_ns(b"25568.9"), None, "before 1970");
    assert_eq!(start_time_ns(b"99999"), None, "after 2106");
    assert_eq!(start_time_ns(b"4600x"), None);
    assert_eq!(offset_ns(b"1059.9"), Some(1_059_900_000));
    assert_eq!(offset_ns(b"0.001"), Some(1000));
    assert_eq!(offset_ns(b"12"), Some(12_000_000));
    assert_eq!(offset_ns(b"1.1234567"), None, "past the nanosecond");
    assert_eq!(offset_ns(b"-1.0"), None);
}

#[test]
fn version_1_0_has_no_header_and_times_since_the_start() {
    let got = frames(
        ";   Start time: 15.12.2025 12:00:00.000\n\
         ;----+- ---+--- ----+--- + -+ -- -- ...\n\
              1)      1059  0300  8  00 11 22 33 44 55 66 77\n\
              2)      1060  18FEF1FE  3  0A 0B 0C\n\
              3)      1061  0123  2  RTR\n\
              4)      1062  FFFFFFFF  4  00 00 00 08\n",
    );
    assert_eq!(got.len(), 3, "the bus status line is no frame");
    assert_eq!(got[0].timestamp_ns, 1_059_000_000);
    assert_eq!((got[0].id, got[0].extended), (0x300, false));
    assert_eq!(
        got[0].payload(),
        [0x00, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77]
    );
    assert_eq!((got[1].id, got[1].extended), (0x18FE_F1FE, true));
    assert_eq!(got[1].payload(), [0x0A, 0x0B, 0x0C]);
    assert_eq!((got[2].kind, got[2].len), (FrameKind::Remote, 2));
}

#[test]
fn version_1_1_adds_the_direction_and_the_start_time() {
    let got = frames(
        ";$FILEVERSION=1.1\n;$STARTTIME=46006.5\n\
              1)      1059.9  Rx         0300  2  12 34\n\
              2)      1060.0  Warng  FFFFFFFF  4  00 00 00 08  BUSHEAVY\n\
              3)      1061.5  Tx     00000123  1  FF\n",
    );
    assert_eq!(got.len(), 2);
    assert_eq!(got[0].timestamp_ns, START_S * 1_000_000_000 + 1_059_900_000);
    assert_eq!(got[0].payload(), [0x12, 0x34]);
    assert_eq!(
        (got[1].id, got[1].extended),
        (0x123, true),
        "8 digits: extended"
    );
}

#[test]
fn versions_1_2_and_1_3_add_the_bus_and_a_reserved_column() {
    let v12 = frames(";$FILEVERSION=1.2\n;$STARTTIME=46006.5\n     1)      1059.901 1  Rx        0300  2  12 34\n");
    let v13 = frames(";$FILEVERSION=1.3\n;$STARTTIME=46006.5\n     1)      1059.901 1  Rx        0300 -  2  12 34\n");
    assert_eq!(v12, v13);
    assert_eq!(v12[0].timestamp_ns, START_S * 1_000_000_000 + 1_059_901_000);
    assert_eq!(v12[0].payload(), [0x12, 0x34]);
    assert_eq!(
        malformed(";$FILEVERSION=1.3\n     1)      1059.901 1  Rx        0300  2  12 34\n"),
        ["expected the reserved column `-` before the DLC"]
    );
}

#[test]
fn version_2_0_reads_its_default_columns_with_a_byte_length() {
    let got = frames(
        ";$FILEVERSION=2.0\n;$STARTTIME=46006.5\n\
               1      1059.900 DT     0300 Rx 2  12 34\n\
               2      1060.000 FB 18FEF1FE Rx 12  00 01 02 03 04 05 06 07 08 09 0A 0B\n\
               3      1060.100 ST          Rx    00 00 00 08\n\
               4      1060.200 ER          Rx 5  04 00 08 00 00\n",
    );
    assert_eq!(got.len(), 3, "the status line is no frame");
    assert_eq!(got[0].payload(), [0x12, 0x34]);
    assert!(got[1].fd);
    assert_eq!(got[1].fd_flags, 1, "FB: bit rate switch");
    assert_eq!(got[1].len, 12);
    assert_eq!(got[1].data[11], 0x0B);
    assert_eq!(got[2].kind, FrameKind::Error);
}

#[test]
fn version_2_1_reads_the_columns_it_names_with_a_dlc() {
    let got = frames(
        ";$FILEVERSION=2.1\n;$STARTTIME=46006.5\n;$COLUMNS=N,O,T,B,I,d,R,L,D\n\
               1      1059.900 DT 1      0300 Rx -  2    12 34\n\
               2      1060.000 FE 2  18FEF1FE Tx -  9    00 01 02 03 04 05 06 07 08 09 0A 0B\n\
               3      1060.100 RR 1      0123 Rx -  4\n\
               4      1060.200 DT 1      0124 Rx -  9    01 02 03 04 05 06 07 08\n",
    );
    assert_eq!(got.len(), 4);
    assert_eq!(got[0].timestamp_ns, START_S * 1_000_000_000 + 1_059_900_000);
    assert_eq!(
        (got[1].len, got[1].fd_flags),
        (12, 3),
        "DLC 9 of CAN FD: 12 bytes; FE: BRS, ESI"
    );
    assert_eq!((got[2].kind, got[2].len), (FrameKind::Remote, 4));
    assert_eq!(
        (got[3].len, got[3].len8_dlc),
        (8, 9),
        "a classic DLC over 8 keeps 8 bytes"
    );
    // Columns in another order.
    let got = frames(";$FILEVERSION=2.1\n;$STARTTIME=46006.5\n;$COLUMNS=N,O,T,I,d,l,D\n1 5.000 DT 0300 Rx 1 AB\n");
    assert_eq!(
        (got[0].timestamp_ns % 1_000_000_000, got[0].data[0]),
        (5_000_000, 0xAB)
    );
}

#[test]
fn damaged_lines_say_what_was_expected() {
    let text = ";$FILEVERSION=2.1\n;$STARTTIME=46006.5\n\
                1 1059.900 DT 1 0300 Rx - 2 12\n\
                2 1059.900 DT 1 0800 Rx - 1 12\n\
                3 1059.9x DT 1 0300 Rx - 1 12\n\
                4 1059.900 DT 1 0300 Rx - 1 1G\n\
                5 1059.900 DT 1 0300 Rx - 1 12 34\n\
                6 1059.900 FD 1 0300 Rx - 16 12\n";
    assert_eq!(
        malformed(text),
        [
            "fewer data bytes than the length says",
            "the ID is not a standard (up to 4 hex digits, <= 7FF) or extended (<= 1FFFFFFF) ID",
            "the time offset is not milliseconds (up to 6 fraction digits)",
            "a data byte is not one or two hex digits",
            "more data bytes than the length says",
            "the DLC is not 0-15",
        ]
    );
    assert_eq!(
        malformed(";$FILEVERSION=3.0\n;$STARTTIME=1\n;$COLUMNS=N,O\n"),
        [
            "unknown TRC file version: expected 1.0, 1.1, 1.2, 1.3, 2.0 or 2.1",
            "`$STARTTIME` is not days since 1899-12-30 between 1970 and 2106",
            "`$COLUMNS` needs O, T, I, l or L, and D last (at most 16 columns)",
        ]
    );
    let long = format!("1) 1 0300 8 {}", "00 ".repeat(100));
    assert_eq!(
        malformed(&long),
        ["more fields than a TRC message line has"]
    );
    // Offsets past 2^32 s from the start.
    assert_eq!(
        malformed(";$FILEVERSION=1.1\n;$STARTTIME=46006.5\n1) 4294967295000 Rx 0300 0\n"),
        ["the time is beyond 4294967295 s (2^32 s)"]
    );
}

#[test]
fn trc_files_are_told_from_their_content() {
    assert_eq!(
        LogFormat::detect(b";$FILEVERSION=2.1\n;$STARTTIME=46006.5\n"),
        Ok(LogFormat::Trc)
    );
    assert_eq!(
        LogFormat::detect(b";   comment\n     1)      1059  0300  1  00\n"),
        Ok(LogFormat::Trc)
    );
}

#[test]
fn a_trc_log_reads_into_the_table_with_its_losses_counted() {
    let text = ";$FILEVERSION=2.1\n;$STARTTIME=46006.5\n\
                1 1.000 DT 1 0100 Rx - 2 34 12\n\
                2 2.000 DT 1 0100 Rx - 2 zz 12\n\
                3 3.000 DT 1 0100 Rx - 2 35 12\n";
    let dbc = crate::dbc::Dbc::from_bytes(
        b"VERSION \"\"\n\nBU_: E\n\nBO_ 256 P: 2 E\n SG_ A : 0|16@1+ (1,0) [0|0] \"\" E\n",
        "t.dbc",
    )
    .unwrap();
    let options = crate::ReadOptions {
        dbc: Some(&dbc),
        ..crate::ReadOptions::default()
    };
    let ingest = crate::read_from(text.as_bytes(), LogFormat::Trc, &options, None).unwrap();
    assert_eq!(ingest.stats.frames, 2);
    assert_eq!(ingest.stats.malformed_lines, 1);
    assert_eq!(ingest.stats.malformed_examples[0].0, 4, "the line number");
    let a = ingest
        .table
        .signals
        .iter()
        .find(|s| s.name == "P.A")
        .unwrap();
    assert_eq!(
        a.time_ns,
        [
            START_S * 1_000_000_000 + 1_000_000,
            START_S * 1_000_000_000 + 3_000_000
        ]
    );
    assert_eq!(a.len(), 2);
    assert!(ingest
        .stats
        .notes
        .iter()
        .any(|n| n == "PEAK TRC file version 2.1"));
}

/// Each version's header and a well-formed data line of it.
const VERSIONS: [(&str, &str); 8] = [
    ("", "1)  1059  0300  8  00 11 22 33 44 55 66 77"),
    (
        ";$FILEVERSION=1.1\n;$STARTTIME=46006.5",
        "1)  1059.9  Rx  0300  2  12 34",
    ),
    (
        ";$FILEVERSION=1.2\n;$STARTTIME=46006.5",
        "1)  1059.901 1  Rx  18FEF1FE  9  12 34 56 78 9A BC DE F0",
    ),
    (
        ";$FILEVERSION=1.3\n;$STARTTIME=46006.5",
        "1)  1059.901 1  Tx  0300 -  2  12 34",
    ),
    (
        ";$FILEVERSION=2.0\n;$STARTTIME=46006.5",
        "1  1059.900 FB 18FEF1FE Rx 12  00 01 02 03 04 05 06 07 08 09 0A 0B",
    ),
    (
        ";$FILEVERSION=2.1\n;$STARTTIME=46006.5",
        "1  1059.900 DT 1  0300 Rx -  2    12 34",
    ),
    (
        ";$FILEVERSION=2.1\n;$STARTTIME=46006.5\n;$COLUMNS=N,O,T,B,I,d,R,L,D",
        "2  1060.000 FE 2  18FEF1FE Tx -  9    00 01 02 03 04 05 06 07 08 09 0A 0B",
    ),
    (
        ";$FILEVERSION=2.1\n;$COLUMNS=O,I,T,l,D",
        "5.000 0300 DT 1 AB",
    ),
];

/// A parser that has read `header`.
fn after_header(header: &str) -> TrcParser {
    let mut parser = TrcParser::default();
    for line in header.lines() {
        assert_eq!(
            parser.parse_line(line.as_bytes()),
            Record::Comment,
            "{line}"
        );
    }
    parser
}

#[test]
fn the_fast_path_reads_ordinary_data_frames_of_every_version() {
    for (header, line) in VERSIONS {
        let parser = after_header(header);
        let fast = parser.fast_data_frame(line.as_bytes());
        assert!(fast.is_some(), "the fast path takes `{line}`");
        assert_eq!(
            fast.map(Record::Frame),
            Some(parser.general(line.as_bytes())),
            "{line}"
        );
    }
    // The values themselves, for one line of 1.2 (a DLC over 8) and one of 2.0 (FD).
    let parser = after_header(VERSIONS[2].0);
    let frame = parser.fast_data_frame(VERSIONS[2].1.as_bytes()).unwrap();
    assert_eq!(frame.timestamp_ns, START_S * 1_000_000_000 + 1_059_901_000);
    assert_eq!(
        (frame.id, frame.extended, frame.len, frame.len8_dlc),
        (0x18FE_F1FE, true, 8, 9)
    );
    assert_eq!(frame.data[7], 0xF0);
    let parser = after_header(VERSIONS[4].0);
    let frame = parser.fast_data_frame(VERSIONS[4].1.as_bytes()).unwrap();
    assert_eq!(
        (frame.fd, frame.fd_flags, frame.len, frame.data[11]),
        (true, 1, 12, 0x0B)
    );
}

#[test]
fn lines_the_fast_path_hands_to_the_general_parser() {
    let cases: [(&str, &str, Record); 14] = [
        (
            "",
            "1)  1061  0123  2  RTR",
            Record::Frame(Frame {
                kind: FrameKind::Remote,
                len: 2,
                ..Frame::new(1_061_000_000, 0x123, false)
            }),
        ),
        ("", "4)  1062  FFFFFFFF  4  00 00 00 08", Record::Comment),
        (
            "",
            "1)  1059  0300  0  RTR",
            Record::Frame(Frame {
                kind: FrameKind::Remote,
                ..Frame::new(1_059_000_000, 0x300, false)
            }),
        ),
        (
            "",
            "1  1059  0300  1  00",
            Record::Malformed("expected a message number `N)` first"),
        ),
        (
            VERSIONS[1].0,
            "2)  1060.0  Warng  FFFFFFFF  4  00 00 00 08  BUSHEAVY",
            Record::Comment,
        ),
        (
            VERSIONS[1].0,
            "2)  1060.0  Error  0000  0",
            error_frame(START_S * 1_000_000_000 + 1_060_000_000),
        ),
        (
            VERSIONS[3].0,
            "1)  1059.901 1  Rx  0300  2  12 34",
            Record::Malformed("expected the reserved column `-` before the DLC"),
        ),
        (
            VERSIONS[5].0,
            "4  1060.200 ER 1  0000 Rx -  5  04 00 08 00 00",
            error_frame(START_S * 1_000_000_000 + 1_060_200_000),
        ),
        (
            VERSIONS[5].0,
            "3  1060.100 ST 1  Rx  00 00 00 08",
            Record::Comment,
        ),
        (
            VERSIONS[5].0,
            "3  1060.100 RR 1  0123 Rx -  4",
            Record::Frame(Frame {
                kind: FrameKind::Remote,
                len: 4,
                ..Frame::new(START_S * 1_000_000_000 + 1_060_100_000, 0x123, false)
            }),
        ),
        (
            VERSIONS[5].0,
            "1  1059.900 DT 1  0300 Rx -  2    12 34 56",
            Record::Malformed("more data bytes than the length says"),
        ),
        (
            VERSIONS[5].0,
            "1  1059.900 DT 1  0300 Rx -  2    12 345",
            Record::Malformed("a data byte is not one or two hex digits"),
        ),
        (
            VERSIONS[5].0,
            "1  1059.900 DT 1  0300 Rx -  2",
            Record::Malformed("fewer data bytes than the length says"),
        ),
        (
            VERSIONS[5].0,
            &format!("1 1059.900 DT 1 0300 Rx - 8 {}", "00 ".repeat(80)),
            Record::Malformed("more fields than a TRC message line has"),
        ),
    ];
    for (header, line, expected) in cases {
        let mut parser = after_header(header);
        assert_eq!(
            parser.fast_data_frame(line.as_bytes()),
            None,
            "`{line}` is not for the fast path"
        );
        assert_eq!(parser.parse_line(line.as_bytes()), expected, "{line}");
    }
}

/// A tiny xorshift: fixed seeds, no dependency.
struct Random(u64);

impl Random {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n as u64) as usize
    }
}

#[test]
fn fast_and_general_parsers_agree_on_damaged_lines() {
    // Bytes damage is made of: digits, hex, the separators, the types and directions'
    // letters, and bytes no field has.
    const ALPHABET: &[u8] = b"0123456789ABCDEFabcdefx .)-\tRTxDBEFSL\xff";
    let mut random = Random(0x005E_ED1E_557A_B1E5);
    let (mut fast_taken, mut handed_on) = (0, 0);
    for (header, template) in VERSIONS {
        let parser = after_header(header);
        for _ in 0..3000 {
            let mut line = template.as_bytes().to_vec();
            for _ in 0..1 + random.below(3) {
                let at = random.below(line.len() + 1);
                let byte = ALPHABET[random.below(ALPHABET.len())];
                match random.below(3) {
                    0 if at < line.len() => line[at] = byte,
                    1 if at < line.len() => {
                        line.remove(at);
                    }
                    _ => line.insert(at, byte),
                }
            }
            let line = line.trim_ascii();
            if line.is_empty() || line[0] == b';' {
                continue;
            }
            match parser.fast_data_frame(line) {
                Some(frame) => {
                    fast_taken += 1;
                    assert_eq!(Record::Frame(frame), parser.general(line), "{line:?}");
                }
                None => handed_on += 1,
            }
        }
    }
    // Both paths are exercised: one damage in three or so leaves a frame.
    assert!(
        fast_taken > 2000 && handed_on > 8000,
        "{fast_taken} / {handed_on}"
    );
}

/// The offset parser as first written (split at the point, parse both sides): the
/// one-pass parser must agree with it on every input.
fn offset_ns_by_parts(text: &[u8]) -> Option<i64> {
    let (whole, fraction) = match memchr::memchr(b'.', text) {
        Some(dot) => (&text[..dot], &text[dot + 1..]),
        None => (text, &b""[..]),
    };
    if whole.is_empty() || fraction.len() > 6 || !fraction.iter().all(u8::is_ascii_digit) {
        return None;
    }
    let ms = parse_decimal_u64(whole).filter(|&ms| ms <= 4_294_967_296_000)?;
    let mut ns = if fraction.is_empty() {
        0
    } else {
        parse_decimal_u64(fraction)?
    };
    for _ in fraction.len()..6 {
        ns *= 10;
    }
    Some(ms as i64 * 1_000_000 + ns as i64)
}

#[test]
fn the_one_pass_offset_parser_reads_as_splitting_at_the_point_did() {
    // The one-pass offset parser keeps the general rules: a point with no digits after
    // it, at most 19 whole digits (leading zeros too), nothing else.
    assert_eq!(offset_ns(b"12."), Some(12_000_000));
    assert_eq!(offset_ns(b"0.123456"), Some(123_456));
    assert_eq!(offset_ns(b"0000000000000000001.5"), Some(1_500_000));
    assert_eq!(offset_ns(b"00000000000000000001.5"), None, "20 digits");
    assert_eq!(offset_ns(b"4294967296000"), Some(4_294_967_296_000_000_000));
    assert_eq!(offset_ns(b"4294967296001"), None);
    assert_eq!(offset_ns(b"99999999999999999999999"), None);
    for bad in [&b".5"[..], b"", b"1x", b"1.2.3", b"+1", b"1.", b"1.x"] {
        assert_eq!(
            offset_ns(bad),
            (bad == b"1.").then_some(1_000_000),
            "{bad:?}"
        );
    }
    let mut random = Random(0x0FF5E7);
    for _ in 0..20_000 {
        let text: Vec<u8> = (0..random.below(24))
            .map(|_| b"0000123456789..-x "[random.below(18)])
            .collect();
        assert_eq!(offset_ns(&text), offset_ns_by_parts(&text), "{text:?}");
    }
}
