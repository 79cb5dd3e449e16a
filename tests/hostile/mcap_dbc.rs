//! See `main.rs`. MCAP and DBC: what export keeps (issue 13 item 3), messages sharing a
//! name (item 5), the caps on what an MCAP file can make the reader hold (item 15) and
//! the DBC compile time (item 16). Every hostile file is built here, byte by byte.

use crate::common::*;
use std::path::Path;
use std::time::{Duration, Instant};

const PREFIX: &str = "mcapdbc";

// ---- MCAP bytes, written by hand (see docs/mcap.md for the records) ----

const MAGIC: &[u8] = b"\x89MCAP0\r\n";
const OP_HEADER: u8 = 0x01;
const OP_FOOTER: u8 = 0x02;
const OP_SCHEMA: u8 = 0x03;
const OP_CHANNEL: u8 = 0x04;
const OP_MESSAGE: u8 = 0x05;
const OP_CHUNK: u8 = 0x06;
const OP_DATA_END: u8 = 0x0F;

fn record(out: &mut Vec<u8>, opcode: u8, body: &[u8]) {
    out.push(opcode);
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(body);
}

fn string(out: &mut Vec<u8>, text: &str) {
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(text.as_bytes());
}

fn schema(id: u16, name: &str, encoding: &str, data: &[u8]) -> Vec<u8> {
    let mut body = id.to_le_bytes().to_vec();
    string(&mut body, name);
    string(&mut body, encoding);
    body.extend_from_slice(&(data.len() as u32).to_le_bytes());
    body.extend_from_slice(data);
    body
}

fn channel(id: u16, schema_id: u16, topic: &str, encoding: &str) -> Vec<u8> {
    let mut body = id.to_le_bytes().to_vec();
    body.extend_from_slice(&schema_id.to_le_bytes());
    string(&mut body, topic);
    string(&mut body, encoding);
    body.extend_from_slice(&0u32.to_le_bytes());
    body
}

fn message(channel_id: u16, log_time: u64, data: &[u8]) -> Vec<u8> {
    let mut body = channel_id.to_le_bytes().to_vec();
    body.extend_from_slice(&0u32.to_le_bytes());
    body.extend_from_slice(&log_time.to_le_bytes());
    body.extend_from_slice(&log_time.to_le_bytes());
    body.extend_from_slice(data);
    body
}

/// An uncompressed chunk record body holding `records`, claiming `claimed` bytes
/// uncompressed, with `crc`.
fn chunk(records: &[u8], claimed: u64, crc: u32, compression: &str) -> Vec<u8> {
    let mut body = Vec::new();
    body.extend_from_slice(&0u64.to_le_bytes());
    body.extend_from_slice(&1u64.to_le_bytes());
    body.extend_from_slice(&claimed.to_le_bytes());
    body.extend_from_slice(&crc.to_le_bytes());
    string(&mut body, compression);
    body.extend_from_slice(&(records.len() as u64).to_le_bytes());
    body.extend_from_slice(records);
    body
}

/// A file: magic, header, `data`, data end, a footer without a summary, magic.
fn mcap_file(data: &[u8]) -> Vec<u8> {
    let mut out = MAGIC.to_vec();
    let mut header = Vec::new();
    string(&mut header, "");
    string(&mut header, "hostile");
    record(&mut out, OP_HEADER, &header);
    out.extend_from_slice(data);
    record(&mut out, OP_DATA_END, &0u32.to_le_bytes());
    let mut footer = Vec::new();
    footer.extend_from_slice(&0u64.to_le_bytes());
    footer.extend_from_slice(&0u64.to_le_bytes());
    footer.extend_from_slice(&0u32.to_le_bytes());
    record(&mut out, OP_FOOTER, &footer);
    out.extend_from_slice(MAGIC);
    out
}

/// A raw-frame payload (docs/mcap.md): standard ID 0x123, one data byte.
fn raw_frame() -> Vec<u8> {
    vec![0x23, 0x01, 0, 0, 0, 1, 0, 0, 0xAB]
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path.to_str().unwrap().to_owned()
}

// ---- item 3: MCAP export keeps every frame's bytes, flags and bus ----

/// candump -> MCAP -> candump, byte-exact: standard, extended, remote (with and without
/// a length), error frames with their data and whole error class, a DLC over 8, CAN FD
/// with BRS, ESI and candump's other flag bits; each on its own bus.
#[test]
fn mcap_export_keeps_error_frame_bytes_flags_and_every_bus() {
    let dir = temp_dir(PREFIX, "round-trip");
    let text = "(1.000001) can0 123#DEADBEEF\n\
                (1.000002) can1 12345678#0102\n\
                (1.000003) vcan0 7FF#R\n\
                (1.000004) can0 12345678#R5\n\
                (1.000005) can1 20000004#0004000000000000\n\
                (1.000006) can0 3FFFFFFF#00\n\
                (1.000007) can0 010#1122334455667788_E\n\
                (1.000008) vcan0 123##1AABB\n\
                (1.000009) can1 1ABCDEF0##3\n\
                (1.000010) can0 456##F00112233445566778899AABBCC\n";
    let log = write(&dir, "bus.log", text.as_bytes());
    let out = dir.join("bus.mcap");
    let o = shocklog(&["export", &log, "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let mut back = String::new();
    let stats = shocklog_ingest::read_frames(
        &out,
        &shocklog_ingest::ReadOptions::default(),
        &mut |frame| {
            shocklog_ingest::frame::write_candump_line(frame, frame.bus.as_str(), &mut back)
        },
    )
    .unwrap();
    assert_eq!(back, text);
    let topics: Vec<&str> = stats
        .mcap
        .as_ref()
        .unwrap()
        .channels
        .iter()
        .map(|c| c.topic.as_str())
        .collect();
    assert_eq!(topics, ["/can/can0", "/can/can1", "/can/vcan0"]);
    assert_eq!((stats.error_frames, stats.remote_frames), (2, 2));
}

// ---- item 5: DBC messages sharing a name ----

const HEADER: &str = "VERSION \"\"\n\nNS_ :\n\nBS_:\n\nBU_: ECU\n\n";

/// Two messages `M` at 0x101 and 0x102 with a signal `a` each, and their frames.
fn shared_name_log(dir: &Path) -> String {
    let dbc = format!(
        "{HEADER}BO_ 257 M: 1 ECU\n SG_ a : 0|8@1+ (1,0) [0|255] \"mm\" ECU\n\n\
         BO_ 258 M: 1 ECU\n SG_ a : 0|8@1+ (1,0) [0|255] \"mm\" ECU\n"
    );
    write(dir, "shared.dbc", dbc.as_bytes());
    let mut log = String::new();
    for i in 0..20u32 {
        log += &format!("(1.{:06}) can0 101#{:02X}\n", i * 10_000, i);
        log += &format!("(1.{:06}) can0 102#{:02X}\n", i * 10_000 + 1, 100 + i);
    }
    write(dir, "shared.log", log.as_bytes())
}

/// `shocklog export LOG -o OUT EXTRA..`, and what OUT holds (empty when not written).
fn export(log: &str, out: &Path, extra: &[&str]) -> (std::process::Output, String) {
    let mut args = vec!["export", log, "-o", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = shocklog(&args);
    (o, std::fs::read_to_string(out).unwrap_or_default())
}

#[test]
fn messages_sharing_a_name_become_two_qualified_series_with_a_warning() {
    let dir = temp_dir(PREFIX, "shared-wide");
    let log = shared_name_log(&dir);
    let (o, csv) = export(&log, &dir.join("wide.csv"), &["--wide", "--rate", "100"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("warning: DBC"), "{err}");
    assert!(err.contains("message `M` is defined at 2 IDs"), "{err}");
    let header = csv.lines().next().unwrap();
    assert_eq!(header, "time_s,M[0x101].a [mm],M[0x102].a [mm]");
    // The long form keeps the two series apart too: 20 samples each.
    let (o, csv) = export(&log, &dir.join("long.csv"), &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for name in [",M[0x101].a,", ",M[0x102].a,"] {
        assert_eq!(csv.lines().filter(|l| l.contains(name)).count(), 20);
    }
}

#[test]
fn an_unqualified_name_that_became_ambiguous_asks_which_one() {
    let dir = temp_dir(PREFIX, "shared-ambiguous");
    let log = shared_name_log(&dir);
    let (o, _) = export(&log, &dir.join("one.csv"), &["--signals", "M.a"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("did you mean `M[0x101].a` or `M[0x102].a`?"),
        "{err}"
    );
    // The qualified name is usable.
    let (o, csv) = export(&log, &dir.join("one.csv"), &["--signals", "M[0x102].a"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(csv.lines().count(), 21, "{csv}");
}

// ---- item 15: caps on what an MCAP file can make the reader hold ----

#[test]
fn a_chunk_claiming_4_gb_uncompressed_is_refused_naming_the_bound() {
    let dir = temp_dir(PREFIX, "bomb");
    let mut data = Vec::new();
    record(
        &mut data,
        OP_CHUNK,
        &chunk(&[0x28, 0xB5, 0x2F, 0xFD, 0, 0], 4 << 30, 0, "zstd"),
    );
    let file = write(&dir, "bomb.mcap", &mcap_file(&data));
    let o = shocklog(&["inspect", &file]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(
        stderr(&o)
            .contains("chunk claims 4294967296 uncompressed bytes, over the 67108864-byte limit"),
        "{}",
        stderr(&o)
    );
}

/// 100,000 chunks with bad CRCs: a bounded number of stderr lines, the rest in one
/// summary line with the messages they cost.
#[test]
fn many_chunks_with_bad_crcs_are_summarised_in_one_line() {
    let dir = temp_dir(PREFIX, "crc");
    let mut data = Vec::new();
    record(
        &mut data,
        OP_CHANNEL,
        &channel(1, 0, "/can/can0", "shocklog.can_frame"),
    );
    let mut records = Vec::new();
    record(&mut records, OP_MESSAGE, &message(1, 5, &raw_frame()));
    let bad = chunk(&records, records.len() as u64, 1, "");
    let chunks = 100_000;
    for _ in 0..chunks {
        record(&mut data, OP_CHUNK, &bad);
    }
    let file = write(&dir, "crc.mcap", &mcap_file(&data));
    let started = Instant::now();
    let o = shocklog(&["inspect", &file]);
    let took = started.elapsed();
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.lines().count() < 40, "{} lines", err.lines().count());
    assert_eq!(err.matches("chunk CRC mismatch").count(), 10, "{err}");
    assert!(
        err.contains("and 99990 more chunks with bad CRCs; 99990 messages lost in them"),
        "{err}"
    );
    assert!(err.contains("100000 lost"), "{err}");
    assert!(stdout(&o).lines().count() < 60, "{}", stdout(&o));
    assert!(took < Duration::from_secs(5), "{took:?}");
}

#[test]
fn channels_and_schemas_past_their_caps_are_counted_not_held() {
    let dir = temp_dir(PREFIX, "channels");
    let mut data = Vec::new();
    for id in 1..=5000u16 {
        record(&mut data, OP_SCHEMA, &schema(id, "s", "jsonschema", b"{}"));
        let topic = format!("/t{id}");
        record(&mut data, OP_CHANNEL, &channel(id, id, &topic, "json"));
    }
    record(&mut data, OP_MESSAGE, &message(4999, 5, b"{\"x\": 1}"));
    let file = write(&dir, "channels.mcap", &mcap_file(&data));
    let o = shocklog(&["inspect", "--json", &file]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let mcap = &json["stats"]["mcap"];
    assert_eq!(mcap["channels"].as_array().unwrap().len(), 4096);
    assert_eq!(mcap["skipped_messages"], 1);
    let more = mcap["more_damage"].as_array().unwrap();
    assert_eq!(more.len(), 1, "{more:?}");
    assert_eq!(more[0]["kind"], "limit");
    // 904 schemas and 904 channels past the caps, less the 10 listed.
    assert_eq!(more[0]["count"], 2 * 904 - 10);
    let err = stderr(&o);
    assert!(err.contains("over the limit of 4096 schemas"), "{err}");
    assert!(err.contains("more than 4096 channels"), "{err}");
}

#[test]
fn a_json_message_over_the_size_limit_is_not_parsed() {
    let dir = temp_dir(PREFIX, "json");
    let mut data = Vec::new();
    record(&mut data, OP_CHANNEL, &channel(1, 0, "/big", "json"));
    let mut payload = b"{\"a\":[".to_vec();
    for _ in 0..600_000 {
        payload.extend_from_slice(b"0,");
    }
    payload.extend_from_slice(b"0]}");
    record(&mut data, OP_MESSAGE, &message(1, 5, &payload));
    record(&mut data, OP_MESSAGE, &message(1, 6, b"{\"b\": 2.5}"));
    let file = write(&dir, "json.mcap", &mcap_file(&data));
    let o = shocklog(&["inspect", "--json", &file]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("over the 1048576-byte limit"), "{err}");
    let json: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let names: Vec<&str> = json["signals"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["signal"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["big.b"]);
}

// ---- item 16: DBC compile time ----

/// A DBC of `messages` messages with 8 signals each and a value table for every
/// signal: about 10 MB at 12,000 messages.
fn value_table_dbc(messages: u32) -> String {
    let mut text = HEADER.to_owned();
    for m in 0..messages {
        text += &format!("BO_ {} M{m}: 8 ECU\n", m + 1);
        for s in 0..8 {
            text += &format!(" SG_ S{s} : {}|8@1+ (1,0) [0|255] \"\" ECU\n", s * 8);
        }
        text += "\n";
    }
    for m in 0..messages {
        for s in 0..8 {
            text += &format!(
                "VAL_ {} S{s} 0 \"off\" 1 \"on\" 2 \"fault\" 3 \"unknown state\" 4 \"spare\" ;\n",
                m + 1
            );
        }
    }
    text
}

#[test]
fn a_10_mb_dbc_of_value_tables_compiles_in_linear_time() {
    let dir = temp_dir(PREFIX, "val");
    let text = value_table_dbc(12_000);
    assert!(text.len() > 9_000_000, "{} bytes", text.len());
    write(&dir, "val.dbc", text.as_bytes());
    let log = write(&dir, "val.log", b"(1.000000) can0 001#0100000000000000\n");
    let started = Instant::now();
    let o = shocklog(&[
        "inspect",
        "--json",
        &log,
        "--dbc",
        dir.join("val.dbc").to_str().unwrap(),
    ]);
    let took = started.elapsed();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(json["signals"].as_array().unwrap().len(), 96_000);
    assert!(took < Duration::from_secs(5), "{took:?}");
}

/// A DBC past the 16 MiB bound (the 60 MB one took 6 s to parse) is refused
/// before it is read, naming the bound.
#[test]
fn a_dbc_over_16_mib_is_refused_naming_the_bound() {
    let dir = temp_dir(PREFIX, "big-dbc");
    let dbc = dir.join("big.dbc");
    // Sparse: nothing is written, the size is what counts.
    std::fs::File::create(&dbc)
        .unwrap()
        .set_len(60 << 20)
        .unwrap();
    let log = write(&dir, "big.log", b"(1.000000) can0 001#01\n");
    let o = shocklog(&["inspect", &log, "--dbc", dbc.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("is 62914560 bytes; the limit is 16777216"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn json_fields_past_the_signal_limit_are_not_read_and_said_once() {
    let dir = temp_dir(PREFIX, "json-fields");
    let mut data = Vec::new();
    record(&mut data, OP_CHANNEL, &channel(1, 0, "/wide", "json"));
    let fields: Vec<String> = (0..5000).map(|i| format!("\"f{i}\":{i}")).collect();
    let payload = format!("{{{}}}", fields.join(","));
    for t in 0..3 {
        record(&mut data, OP_MESSAGE, &message(1, t, payload.as_bytes()));
    }
    let file = write(&dir, "fields.mcap", &mcap_file(&data));
    let o = shocklog(&["inspect", "--json", &file]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(json["signals"].as_array().unwrap().len(), 4096);
    let err = stderr(&o);
    assert_eq!(
        err.matches("JSON fields past the 4096-signal limit")
            .count(),
        1,
        "{err}"
    );
}
