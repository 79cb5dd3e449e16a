use super::*;
use crate::frame::frame_key;

pub(super) const HEADER: &str = "VERSION \"\"\n\nNS_ :\n\nBS_:\n\nBU_: ECU\n\n";

pub(super) fn dbc(body: &str) -> Dbc {
    Dbc::from_bytes(format!("{HEADER}{body}").as_bytes(), "test.dbc").unwrap()
}

fn decode_all(dbc: &Dbc, key: u32, data: &[u8]) -> Vec<(String, f64)> {
    let mut values = Vec::new();
    dbc.decode(key, data, |i, v| {
        values.push((dbc.signals[i].signal.clone(), v))
    })
    .unwrap();
    values
}

pub(super) fn value(dbc: &Dbc, key: u32, data: &[u8], name: &str) -> Option<f64> {
    decode_all(dbc, key, data)
        .into_iter()
        .find(|(n, _)| n == name)
        .map(|(_, v)| v)
}

#[test]
fn intel_unsigned_and_signed_with_scale_and_offset() {
    let d = dbc("BO_ 256 POTS: 8 ECU\n \
         SG_ FL : 0|16@1+ (0.01,0) [0|655.35] \"mm\" ECU\n \
         SG_ T : 16|12@1- (0.5,-10) [-1034|1013.5] \"degC\" ECU\n \
         SG_ B : 28|4@1+ (1,0) [0|15] \"\" ECU\n");
    // FL = 0x1234 = 4660 -> 46.60 mm; T raw 12 bits at 16: bytes 2..3 low nibble:
    // data[2] = 0xFF, data[3] = 0x8F -> raw = 0xFFF (12 bits) = -1 -> -10.5; B = 0x8.
    let data = [0x34, 0x12, 0xFF, 0x8F, 0, 0, 0, 0];
    assert!((value(&d, 256, &data, "FL").unwrap() - 46.60).abs() < 1e-9);
    assert_eq!(value(&d, 256, &data, "T"), Some(-10.5));
    assert_eq!(value(&d, 256, &data, "B"), Some(8.0));
    assert_eq!(d.signals[0].name, "POTS.FL");
    assert_eq!(d.signals[0].unit, "mm");
}

#[test]
fn motorola_signals_use_the_sawtooth_start_bit() {
    // Big-endian 16-bit signal with MSB at bit 7 (start bit 7) spans bytes 0..1:
    // raw = 0x1234. A 12-bit one with MSB at bit 23 (byte 2, bit 7) spans byte 2 and
    // the high nibble of byte 3: raw = 0xABC.
    let d = dbc("BO_ 512 IMU: 8 ECU\n \
         SG_ YAW : 7|16@0- (0.01,0) [-327.68|327.67] \"deg/s\" ECU\n \
         SG_ X : 23|12@0+ (1,0) [0|4095] \"\" ECU\n \
         SG_ N : 35|3@0+ (1,0) [0|7] \"\" ECU\n");
    let data = [0x12, 0x34, 0xAB, 0xC0, 0b0000_1010, 0, 0, 0];
    assert!((value(&d, 512, &data, "YAW").unwrap() - 46.60).abs() < 1e-9);
    assert_eq!(value(&d, 512, &data, "X"), Some(f64::from(0xABC)));
    // N: MSB at byte 4 bit 3, 3 bits: bits 3,2,1 of 0b1010 -> 0b101 = 5.
    assert_eq!(value(&d, 512, &data, "N"), Some(5.0));
    // Negative big-endian: 0xFF38 = -200 -> -2.00 deg/s.
    assert!((value(&d, 512, &[0xFF, 0x38, 0, 0, 0, 0, 0, 0], "YAW").unwrap() + 2.0).abs() < 1e-9);
}

#[test]
fn a_63_bit_signed_signal_sign_extends_without_overflow() {
    // Regression: `raw - (1 << 63)` overflowed for 63-bit signals.
    let d = dbc("BO_ 256 W: 8 ECU\n SG_ A : 0|63@1- (1,0) [0|0] \"\" ECU\n");
    assert_eq!(value(&d, 256, &[0xFF; 8], "A"), Some(-1.0));
    assert_eq!(value(&d, 256, &[1, 0, 0, 0, 0, 0, 0, 0], "A"), Some(1.0));
}

#[test]
fn floats_from_sig_valtype() {
    let d = dbc("BO_ 768 F: 12 ECU\n \
         SG_ A : 0|32@1- (1,0) [0|0] \"\" ECU\n \
         SG_ B : 32|64@1- (2,1) [0|0] \"\" ECU\n\n\
         SIG_VALTYPE_ 768 A : 1;\n\
         SIG_VALTYPE_ 768 B : 2;\n");
    let mut data = [0u8; 12];
    data[..4].copy_from_slice(&1.5f32.to_le_bytes());
    data[4..].copy_from_slice(&(-0.25f64).to_le_bytes());
    assert_eq!(value(&d, 768, &data, "A"), Some(1.5));
    assert_eq!(value(&d, 768, &data, "B"), Some(0.5), "-0.25 * 2 + 1");
}

#[test]
fn simple_multiplexing_decodes_only_the_selected_signals() {
    let d = dbc("BO_ 100 MUX: 8 ECU\n \
         SG_ SEL M : 0|8@1+ (1,0) [0|255] \"\" ECU\n \
         SG_ A m0 : 8|16@1+ (1,0) [0|0] \"\" ECU\n \
         SG_ B m1 : 8|16@1+ (1,0) [0|0] \"\" ECU\n \
         SG_ C : 24|8@1+ (1,0) [0|0] \"\" ECU\n");
    assert!(
        d.warnings.is_empty(),
        "pages sharing bits: {:?}",
        d.warnings
    );
    let names = |data: &[u8]| {
        decode_all(&d, 100, data)
            .into_iter()
            .map(|(n, _)| n)
            .collect::<Vec<_>>()
    };
    assert_eq!(names(&[0, 5, 0, 7, 0, 0, 0, 0]), ["SEL", "C", "A"]);
    assert_eq!(names(&[1, 5, 0, 7, 0, 0, 0, 0]), ["SEL", "C", "B"]);
    assert_eq!(names(&[2, 5, 0, 7, 0, 0, 0, 0]), ["SEL", "C"]);
}

#[test]
fn extended_multiplexing_uses_sg_mul_val_ranges() {
    let d = dbc("BO_ 101 XMUX: 8 ECU\n \
         SG_ S1 M : 0|8@1+ (1,0) [0|0] \"\" ECU\n \
         SG_ S2 m1M : 8|8@1+ (1,0) [0|0] \"\" ECU\n \
         SG_ V m2 : 16|8@1+ (1,0) [0|0] \"\" ECU\n\n\
         SG_MUL_VAL_ 101 S2 S1 1-1;\n\
         SG_MUL_VAL_ 101 V S2 2-4, 9-9;\n");
    assert_eq!(value(&d, 101, &[1, 3, 42, 0, 0, 0, 0, 0], "V"), Some(42.0));
    assert_eq!(value(&d, 101, &[1, 9, 42, 0, 0, 0, 0, 0], "V"), Some(42.0));
    assert_eq!(
        value(&d, 101, &[1, 5, 42, 0, 0, 0, 0, 0], "V"),
        None,
        "5 is outside 2-4, 9"
    );
    assert_eq!(
        value(&d, 101, &[0, 3, 42, 0, 0, 0, 0, 0], "V"),
        None,
        "S2 inactive when S1 != 1"
    );
    assert_eq!(value(&d, 101, &[0, 3, 42, 0, 0, 0, 0, 0], "S2"), None);
}

#[test]
fn extended_ids_carry_bit_31_in_bo() {
    let d = dbc("BO_ 2566844926 EXT: 8 ECU\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" ECU\n");
    let key = frame_key(0x18FE_F1FE, true);
    assert!(d.knows(key));
    assert!(!d.knows(0x18FE_F1FE));
    assert_eq!(value(&d, key, &[7, 0, 0, 0, 0, 0, 0, 0], "A"), Some(7.0));
}

#[test]
fn short_frames_skip_the_signals_they_cannot_hold() {
    let d = dbc("BO_ 256 P: 8 ECU\n SG_ A : 0|16@1+ (1,0) [0|0] \"\" ECU\n SG_ B : 48|16@1+ (1,0) [0|0] \"\" ECU\n");
    let mut got = Vec::new();
    let result = d
        .decode(256, &[1, 0, 0, 0], |i, v| got.push((i, v)))
        .unwrap();
    assert_eq!(got, vec![(0, 1.0)]);
    assert_eq!(result.skipped_short, 1);
}

#[test]
fn value_tables_are_kept_as_labels() {
    let d = dbc(
        "BO_ 256 P: 8 ECU\n SG_ MODE : 0|2@1+ (1,0) [0|3] \"\" ECU\n\n\
         VAL_ 256 MODE 0 \"off\" 1 \"heave\" 2 \"roll\" ;\n",
    );
    assert_eq!(
        d.signals[0].labels,
        vec![(0, "off".into()), (1, "heave".into()), (2, "roll".into())]
    );
}

#[test]
fn can_fd_messages_decode_beyond_eight_bytes() {
    let d = dbc("BO_ 300 FD: 64 ECU\n SG_ LAST : 496|16@1+ (1,0) [0|0] \"\" ECU\n");
    let mut data = [0u8; 64];
    data[62] = 0x34;
    data[63] = 0x12;
    assert_eq!(value(&d, 300, &data, "LAST"), Some(f64::from(0x1234)));
}

#[test]
fn selection_limits_the_signals_emitted() {
    let mut d = dbc("BO_ 256 P: 8 ECU\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" ECU\n SG_ B : 8|8@1+ (1,0) [0|0] \"\" ECU\n");
    assert_eq!(
        d.select(&["P.B".into(), "P.Z".into()]),
        vec!["P.Z".to_string()]
    );
    assert_eq!(
        decode_all(&d, 256, &[1, 2, 0, 0, 0, 0, 0, 0]),
        vec![("B".to_string(), 2.0)]
    );
}

fn error(body: &str) -> String {
    Dbc::from_bytes(format!("{HEADER}{body}").as_bytes(), "bad.dbc")
        .unwrap_err()
        .to_string()
}

#[test]
fn syntax_errors_give_the_line() {
    let message =
        error("BO_ 256 P: 8 ECU\n SG_ A : 0|16@1+ (1,0) [0|0] \"\" ECU\nthis is not dbc\n");
    assert!(
        message.starts_with("DBC `bad.dbc` line 11: syntax error"),
        "{message}"
    );
}

#[test]
fn cp1252_files_are_read() {
    let mut bytes =
        format!("{HEADER}BO_ 256 P: 8 ECU\n SG_ T : 0|8@1+ (1,0) [0|0] \"").into_bytes();
    bytes.push(0xB0); // degree sign in cp1252
    bytes.extend_from_slice(b"C\" ECU\n");
    let d = Dbc::from_bytes(&bytes, "cp.dbc").unwrap();
    assert_eq!(d.signals[0].unit, "\u{b0}C");
}

/// Issue 13 item 5: two messages named alike at different IDs are two series, named
/// `M[0xID].SIGNAL`, with a warning; the same signal name in two messages stays apart.
#[test]
fn messages_sharing_a_name_are_qualified_by_their_id() {
    let d = dbc(
        "BO_ 257 M: 2 ECU\n SG_ a : 0|8@1+ (1,0) [0|255] \"\" ECU\n\n\
         BO_ 258 M: 2 ECU\n SG_ a : 0|8@1+ (2,0) [0|255] \"\" ECU\n\n\
         BO_ 2147483905 M: 2 ECU\n SG_ a : 0|8@1+ (3,0) [0|255] \"\" ECU\n\n\
         BO_ 300 N: 2 ECU\n SG_ a : 0|8@1+ (1,0) [0|255] \"\" ECU\n",
    );
    let names: Vec<&str> = d.signals.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        ["M[0x101].a", "M[0x102].a", "M[0x00000101].a", "N.a"]
    );
    assert_eq!(d.message_names[&0x102], "M[0x102]");
    assert_eq!(d.message_names[&300], "N");
    assert_eq!(d.warnings.len(), 1);
    assert!(
        d.warnings[0].contains("message `M` is defined at 3 IDs"),
        "{}",
        d.warnings[0]
    );
    assert!(d.warnings[0].contains("`M[0x101].SIGNAL`"));
}

/// Issue 13 item 16: the file is parsed in pieces of whole statements; a string that
/// spans lines stays whole, and a syntax error names the file's line, not the piece's.
#[test]
fn a_dbc_parsed_in_pieces_keeps_strings_whole_and_names_the_files_line() {
    let mut body = String::new();
    let messages = 4000;
    for m in 0..messages {
        body += &format!(
            "BO_ {} M{m}: 8 ECU\n SG_ S : 0|8@1+ (1,0) [0|255] \"\" ECU\n\n",
            m + 1
        );
    }
    // The comment's first line alone is a piece long: its second line, which reads
    // like a statement, is where a cut would fall if strings were not tracked.
    body += &format!(
        "CM_ BO_ 1 \"{} \\\" \nBO_ 99999 X: 8 ECU\";\n",
        "x".repeat(super::PIECE_BYTES)
    );
    for m in 0..messages {
        body += &format!("VAL_ {} S 0 \"off\" 1 \"on\" ;\n", m + 1);
    }
    assert!(body.len() > 2 * super::PIECE_BYTES);
    let d = dbc(&body);
    assert_eq!(d.signals.len(), messages as usize);
    assert_eq!(d.signals[messages as usize - 1].labels.len(), 2);
    assert!(!d.message_names.contains_key(&99999), "inside a comment");
    let text = format!("{HEADER}{body}VAL_ 1 S oops ;\n");
    let bad_line = text.lines().count();
    let error = Dbc::from_bytes(text.as_bytes(), "test.dbc").unwrap_err();
    match error {
        DbcError::Syntax { line, .. } => assert_eq!(line, Some(bad_line)),
        other => panic!("{other}"),
    }
}

#[test]
fn dbc_bytes_over_the_limit_are_refused_naming_it() {
    let error = Dbc::from_bytes(&vec![b' '; 16 * 1024 * 1024 + 1], "big.dbc")
        .unwrap_err()
        .to_string();
    assert_eq!(
        error,
        "DBC `big.dbc` is 16777217 bytes; the limit is 16777216"
    );
}
