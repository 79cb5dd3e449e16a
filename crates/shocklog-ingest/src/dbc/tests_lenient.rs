//! Issue 16 item 1: a signal that is wrong never rejects the DBC. The four kinds of bad
//! signal found in real files (opendbc), each decoded as far as its bits allow, each with
//! one warning; and the signals that cannot be decoded at all, left out with theirs.

use super::tests::{dbc, value, HEADER};
use super::*;

/// The line of `HEADER` + body where the body's first line is.
const FIRST_BODY_LINE: usize = 9;

/// Every (signal, value) the frame decodes to, and the signals counted as too short.
fn decode(dbc: &Dbc, key: u32, data: &[u8]) -> (Vec<(String, f64)>, u32) {
    let mut values = Vec::new();
    let decoded = dbc
        .decode(key, data, |i, v| {
            values.push((dbc.signals[i].signal.clone(), v))
        })
        .expect("the message is in the DBC");
    (values, decoded.skipped_short)
}

/// FORD_CADS_64.dbc: a 1-bit Motorola flag at start bit 200 in a message of 24 bytes
/// (it needs 26). Frames of the DBC's length decode the rest and skip it without
/// counting it as a short frame; a longer CAN FD frame decodes it.
#[test]
fn a_signal_beyond_the_dbc_length_is_decoded_from_frames_long_enough() {
    let d = dbc("BO_ 1280 RADAR: 24 ECU\n \
         SG_ RANGE : 7|14@0+ (0.015625,0) [0|255.98] \"m\" ECU\n \
         SG_ SUPER_RES : 200|1@0+ (1,0) [0|1] \"\" ECU\n");
    assert_eq!(
        d.warnings,
        [format!(
            "DBC `test.dbc` line {}: message `RADAR` signal `SUPER_RES`: start bit 200, \
             length 1: lies outside the 24-byte frame; decoded only from frames of at least \
             26 bytes",
            FIRST_BODY_LINE + 2
        )]
    );
    // RANGE: 14 bits from byte 0 bit 7: 0x12 0x34 -> 0x1234 >> 2 = 0x48D = 1165.
    let mut frame = vec![0u8; 24];
    frame[0] = 0x12;
    frame[1] = 0x34;
    let (values, skipped) = decode(&d, 1280, &frame);
    assert_eq!(values, [("RANGE".to_string(), 1165.0 * 0.015625)]);
    assert_eq!(skipped, 0, "the DBC's own length is not a short frame");
    frame.resize(32, 0);
    frame[25] = 0x01; // start bit 200 = byte 25, bit 0
    assert_eq!(value(&d, 1280, &frame, "SUPER_RES"), Some(1.0));
    frame[25] = 0xFE;
    assert_eq!(value(&d, 1280, &frame, "SUPER_RES"), Some(0.0));
    assert_eq!(value(&d, 1280, &frame, "RANGE"), Some(1165.0 * 0.015625));
}

/// gm_global_a_lowspeed_1818125.dbc, vw_pq.dbc: a "group" signal over the signals it
/// groups. Each is decoded from its own bits, as if the other were not there.
#[test]
fn overlapping_signals_are_each_decoded_from_their_own_bits() {
    let d = dbc("BO_ 2150236160 CRYPT: 8 ECU\n \
         SG_ GROUP : 4|61@0+ (1,0) [0|0] \"\" ECU\n \
         SG_ DATA : 3|60@0+ (1,0) [0|0] \"\" ECU\n \
         SG_ FLAG : 4|1@0+ (1,0) [0|1] \"\" ECU\n");
    assert_eq!(
        d.warnings,
        [
            format!(
                "DBC `test.dbc` line {}: message `CRYPT` signal `DATA`: overlaps signal \
                 `GROUP`; each is decoded from its own bits",
                FIRST_BODY_LINE + 2
            ),
            format!(
                "DBC `test.dbc` line {}: message `CRYPT` signal `FLAG`: overlaps signal \
                 `GROUP`; each is decoded from its own bits",
                FIRST_BODY_LINE + 3
            ),
        ]
    );
    let key = crate::frame::frame_key(0x002A_0000, true);
    let frame = [0x1A, 0x23, 0x45, 0x67, 0x89, 0xAB, 0xCD, 0xEF];
    // GROUP: the low 61 bits of the big-endian 64-bit word; DATA its low 60; FLAG bit 4
    // of byte 0.
    assert_eq!(
        value(&d, key, &frame, "GROUP"),
        Some((0x1A23_4567_89AB_CDEFu64 & ((1 << 61) - 1)) as f64)
    );
    assert_eq!(
        value(&d, key, &frame, "DATA"),
        Some(0x0A23_4567_89AB_CDEFu64 as f64)
    );
    assert_eq!(value(&d, key, &frame, "FLAG"), Some(1.0));
    assert_eq!(value(&d, key, &[0x0F; 8], "FLAG"), Some(0.0));
}

/// mazda_3_2019.dbc: a 30-bit Motorola signal from start bit 55 in an 8-byte message
/// (it runs to byte 9). Skipped from 8-byte frames, decoded from a 12-byte CAN FD frame.
#[test]
fn a_motorola_signal_running_past_the_frame_is_skipped_until_a_frame_holds_it() {
    let d = dbc("BO_ 354 KEEP_ALIVE: 8 ECU\n \
         SG_ A : 7|16@0+ (1,0) [0|65535] \"\" ECU\n \
         SG_ D : 55|30@0+ (1,0) [0|65535] \"\" ECU\n");
    assert_eq!(d.warnings.len(), 1);
    assert!(
        d.warnings[0].ends_with(
            "signal `D`: start bit 55, length 30: lies outside the 8-byte frame; decoded \
             only from frames of at least 10 bytes"
        ),
        "{}",
        d.warnings[0]
    );
    let mut frame = vec![0xAB, 0xCD, 0, 0, 0, 0, 0x12, 0x34];
    assert_eq!(decode(&d, 354, &frame), (vec![("A".into(), 43981.0)], 0));
    frame.extend_from_slice(&[0x56, 0x78, 0, 0]);
    // Bytes 6..9 big-endian 0x12345678; the 30 bits from its MSB: 0x12345678 >> 2.
    assert_eq!(
        value(&d, 354, &frame, "D"),
        Some(f64::from(0x1234_5678u32 >> 2))
    );
    assert_eq!(value(&d, 354, &frame, "A"), Some(43981.0));
}

/// A 3-bit Intel flag whose top bit lies in a Motorola 12-bit signal (byte 3 bit 4):
/// both decode, each from its own bits.
#[test]
fn a_flag_overlapping_a_motorola_signal_decodes_beside_it() {
    let d = dbc("BO_ 512 IMU: 8 ECU\n \
         SG_ X : 23|12@0+ (0.5,-100) [0|0] \"mm\" ECU\n \
         SG_ MODE : 26|3@1+ (1,0) [0|7] \"\" ECU\n");
    assert_eq!(d.warnings.len(), 1);
    assert!(
        d.warnings[0].contains("signal `MODE`: overlaps signal `X`"),
        "{}",
        d.warnings[0]
    );
    // X: byte 2 and the high nibble of byte 3: 0xABC. MODE: bits 2-4 of 0xCD: 0b011.
    let frame = [0, 0, 0xAB, 0xCD, 0, 0, 0, 0];
    assert_eq!(
        decode(&d, 512, &frame).0,
        [
            ("X".to_string(), f64::from(0xABC) * 0.5 - 100.0),
            ("MODE".to_string(), 3.0)
        ]
    );
    // Only the shared bit set: X = 0x001, MODE = 0b100.
    let frame = [0, 0, 0, 0x10, 0, 0, 0, 0];
    assert_eq!(value(&d, 512, &frame, "X"), Some(0.5 - 100.0));
    assert_eq!(value(&d, 512, &frame, "MODE"), Some(4.0));
}

/// Signals that cannot be decoded at all are left out, each with a warning naming its
/// line; the message's other signals decode.
#[test]
fn signals_that_cannot_be_decoded_are_left_out_with_their_lines() {
    let d = dbc("BO_ 256 P: 8 ECU\n \
         SG_ OK : 0|8@1+ (1,0) [0|0] \"\" ECU\n \
         SG_ EMPTY : 8|0@1+ (1,0) [0|0] \"\" ECU\n \
         SG_ FAR : 600|8@1+ (1,0) [0|0] \"\" ECU\n \
         SG_ OK : 16|8@1+ (1,0) [0|0] \"\" ECU\n \
         SG_ ORPHAN m1 : 24|8@1+ (1,0) [0|0] \"\" ECU\n \
         SG_ F : 32|16@1- (1,0) [0|0] \"\" ECU\n\n\
         SIG_VALTYPE_ 256 F : 1;\n");
    let problems: Vec<(usize, &str)> = d
        .warnings
        .iter()
        .map(|w| {
            let line = w
                .split(" line ")
                .nth(1)
                .and_then(|rest| rest.split(':').next())
                .and_then(|n| n.parse().ok())
                .unwrap_or(0);
            (line - FIRST_BODY_LINE, w.rsplit(": ").next().unwrap())
        })
        .collect();
    assert_eq!(
        problems,
        [
            (2, "expected 1-64; not decoded"),
            (
                3,
                "lies beyond the 64 bytes of the longest CAN FD frame; never decoded"
            ),
            (
                4,
                "defined again in its message (a signal name must be unique in its message); only the first definition is decoded"
            ),
            (
                5,
                "multiplexed signal needs exactly one multiplexor `M` in its message; found 0; not decoded"
            ),
            (6, "expected 1-64 (32 for this float type); not decoded"),
        ]
    );
    assert!(d.warnings[0].contains("signal `EMPTY`: length 0 bits"));
    let names: Vec<&str> = d.signals.iter().map(|s| s.signal.as_str()).collect();
    assert_eq!(names, ["OK"]);
    let (values, skipped) = decode(&d, 256, &[7, 1, 2, 3, 4, 5, 6, 8]);
    assert_eq!(values, [("OK".to_string(), 7.0)], "the first OK, byte 0");
    assert_eq!(skipped, 0);
}

/// A signal over the pages of a multiplexor overlaps each page's signals (pages sharing
/// bits with each other are no overlap: `simple_multiplexing_decodes_only_the_selected_signals`).
#[test]
fn a_signal_over_multiplexed_pages_overlaps_them() {
    let with_c = dbc("BO_ 100 MUX: 8 ECU\n \
         SG_ SEL M : 0|8@1+ (1,0) [0|255] \"\" ECU\n \
         SG_ A m0 : 8|16@1+ (1,0) [0|0] \"\" ECU\n \
         SG_ B m1 : 8|16@1+ (1,0) [0|0] \"\" ECU\n \
         SG_ C : 20|8@1+ (1,0) [0|0] \"\" ECU\n");
    assert_eq!(with_c.warnings.len(), 1);
    assert!(
        with_c.warnings[0]
            .ends_with("signal `C`: overlaps signal `A`, `B`; each is decoded from its own bits"),
        "{}",
        with_c.warnings[0]
    );
}

/// A crafted DBC of thousands of bad signals keeps 1,000 warnings and counts the rest.
#[test]
fn warnings_are_bounded() {
    let mut body = String::from("BO_ 256 P: 8 ECU\n");
    for i in 0..1500 {
        body += &format!(" SG_ S{i} : 0|0@1+ (1,0) [0|0] \"\" ECU\n");
    }
    let d = dbc(&body);
    assert_eq!(d.warnings.len(), 1001);
    assert_eq!(
        d.warnings[1000],
        "DBC `test.dbc`: and 500 more signals with problems like these"
    );
    assert!(d.warnings[999].contains(&format!("line {}", FIRST_BODY_LINE + 1000)));
}

/// The file's own problems are still errors.
#[test]
fn syntax_errors_still_reject_the_file() {
    let error = Dbc::from_bytes(
        format!("{HEADER}BO_ 256 P: 8 ECU\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" ECU\nnot dbc\n")
            .as_bytes(),
        "bad.dbc",
    )
    .unwrap_err();
    assert!(
        matches!(error, DbcError::Syntax { line: Some(11), .. }),
        "{error}"
    );
}

/// opendbc writes 29-bit IDs without the extended flag (`BO_ 65792`, 0x10100); can-dbc
/// keeps such a number as 16 bits (0x0100), which clobbered the message at 0x100. Read
/// as the extended ID, with a warning; an ID over 29 bits is left out.
#[test]
fn an_id_over_11_bits_without_the_extended_flag_is_read_as_extended() {
    let d = dbc(
        "BO_ 65792 WIDE: 8 ECU\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" ECU\n\n\
         BO_ 256 LOW: 8 ECU\n SG_ B : 0|8@1+ (2,0) [0|0] \"\" ECU\n\n\
         BO_ 1073741824 HUGE: 8 ECU\n SG_ C : 0|8@1+ (1,0) [0|0] \"\" ECU\n\n\
         VAL_ 65792 A 1 \"one\" ;\n",
    );
    let wide = crate::frame::frame_key(0x10100, true);
    assert_eq!(value(&d, wide, &[7; 8], "A"), Some(7.0));
    assert_eq!(value(&d, 256, &[7; 8], "B"), Some(14.0));
    assert_eq!(d.message_names.len(), 2, "HUGE left out");
    assert_eq!(d.signals[0].labels, [(1, "one".to_string())]);
    assert_eq!(
        d.warnings,
        [
            "DBC `test.dbc`: message `WIDE`: ID 65792 (0x10100) has more than 11 bits and \
             no extended flag (bit 31); read as the extended ID 0x00010100",
            "DBC `test.dbc` line 15: message `HUGE`: ID 1073741824 has more than 29 bits \
             and no extended flag (bit 31); not decoded",
        ]
    );
}

/// A crafted message of thousands of signals on one bit: each names four it overlaps
/// and `more`, and compiling stays linear (once quadratic in time and memory).
#[test]
fn a_message_of_many_overlapping_signals_compiles_in_linear_time() {
    let mut body = String::from("BO_ 256 P: 8 ECU\n");
    let count = 20_000;
    for i in 0..count {
        body += &format!(" SG_ S{i} : 0|1@1+ (1,0) [0|0] \"\" ECU\n");
    }
    let started = std::time::Instant::now();
    let d = dbc(&body);
    assert!(
        started.elapsed().as_secs_f64() < 5.0,
        "{:?}",
        started.elapsed()
    );
    assert_eq!(d.signals.len(), count);
    assert!(
        d.warnings[0]
            .ends_with("signal `S1`: overlaps signal `S0`; each is decoded from its own bits"),
        "{}",
        d.warnings[0]
    );
    assert!(
        d.warnings[5].ends_with(
            "signal `S6`: overlaps signal `S0`, `S1`, `S2`, `S3`, more; each is decoded from its own bits"
        ),
        "{}",
        d.warnings[5]
    );
    assert_eq!(
        value(&d, 256, &[1; 8], &format!("S{}", count - 1)),
        Some(1.0)
    );
}
