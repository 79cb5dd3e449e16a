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
const OP_METADATA: u8 = 0x0C;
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

/// `export FILE --wide --rate 10 -o DIR/x.csv EXTRA..`, which must succeed: the CSV and
/// stderr.
fn export_wide_at_10_hz(file: &str, dir: &Path, extra: &[&str]) -> (String, String) {
    let mut args = vec!["--wide", "--rate", "10"];
    args.extend_from_slice(extra);
    let (o, csv) = export(file, &dir.join("x.csv"), &args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    (csv, stderr(&o))
}

/// Two JSON channels whose names meet (`/a/b` {"c"} and `/a` {"b.c"}: both `a.b.c`)
/// were merged into one series and `export --wide` failed on polars' duplicate column.
/// Now the second is `a[ch 2].b.c`, with a warning.
#[test]
fn json_channels_making_one_name_become_two_columns_with_a_warning() {
    let dir = temp_dir(PREFIX, "json-names");
    let mut data = Vec::new();
    record(&mut data, OP_CHANNEL, &channel(1, 0, "/a/b", "json"));
    record(&mut data, OP_CHANNEL, &channel(2, 0, "/a", "json"));
    for t in 0..20u64 {
        let ns = 1_000_000_000 + t * 100_000_000;
        record(&mut data, OP_MESSAGE, &message(1, ns, b"{\"c\": 1}"));
        record(&mut data, OP_MESSAGE, &message(2, ns + 1, b"{\"b.c\": 2}"));
    }
    let file = write(&dir, "names.mcap", &mcap_file(&data));
    let (csv, err) = export_wide_at_10_hz(&file, &dir, &[]);
    assert_eq!(
        csv.lines().next(),
        Some("time_s,a.b.c,a[ch 2].b.c"),
        "{csv}"
    );
    let row = csv.lines().nth(5).unwrap_or_default();
    assert!(row.ends_with(",1,2") || row.ends_with(",1.0,2.0"), "{csv}");
    assert_eq!(err.matches("warning:").count(), 1, "{err}");
    assert!(
        err.contains("channel 2 `/a`: JSON field `b.c` would make signal `a.b.c`, a name channel 1 already has; it is named `a[ch 2].b.c`"),
        "{err}"
    );
}

/// A JSON channel `/M` (not a decoded copy) beside DBC message `M`: the DBC keeps `M.a`.
#[test]
fn a_json_signal_named_like_a_dbc_signal_is_qualified() {
    let dir = temp_dir(PREFIX, "json-dbc");
    let dbc = format!("{HEADER}BO_ 257 M: 1 ECU\n SG_ a : 0|8@1+ (1,0) [0|255] \"mm\" ECU\n");
    let dbc = write(&dir, "m.dbc", dbc.as_bytes());
    let mut data = Vec::new();
    record(
        &mut data,
        OP_CHANNEL,
        &channel(1, 0, "/can/can0", "shocklog.can_frame"),
    );
    record(&mut data, OP_CHANNEL, &channel(7, 0, "/M", "json"));
    for t in 0..20u64 {
        let ns = 1_000_000_000 + t * 100_000_000;
        // Standard ID 0x101, one byte.
        let frame = [0x01, 0x01, 0, 0, 0, 1, 0, 0, 3];
        record(&mut data, OP_MESSAGE, &message(7, ns, b"{\"a\": 9}"));
        record(&mut data, OP_MESSAGE, &message(1, ns + 1, &frame));
    }
    let file = write(&dir, "m.mcap", &mcap_file(&data));
    let (csv, err) = export_wide_at_10_hz(&file, &dir, &["--dbc", &dbc]);
    assert_eq!(
        csv.lines().next(),
        Some("time_s,M.a [mm],M[ch 7].a"),
        "{csv}"
    );
    assert!(
        err.contains("a name the DBC already has; it is named `M[ch 7].a`"),
        "{err}"
    );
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

/// `shocklog inspect FILE` in 1 GB of address space: past it an allocation fails and
/// the process aborts.
fn inspect_in_one_gigabyte(file: &str) -> std::process::Output {
    shocklog_in_one_gigabyte(&["inspect", file])
}

/// One `jsonschema` schema with a 15 MiB name and 4,096 JSON channels pointing at it: the
/// name was copied into every channel (4,096 x 15 MiB = 60 GiB; out of 1 GB after 67
/// channels) and its data parsed once per channel. Now the schema is held once, its
/// units parsed once, and each channel shows its name cut to 256 bytes.
#[test]
fn thousands_of_channels_sharing_a_schema_with_a_15_mib_name_hold_it_once() {
    let dir = temp_dir(PREFIX, "schema-name");
    let name = "s".repeat(15 << 20);
    let units = br#"{"properties":{"x":{"type":"number","unit":"mm"}}}"#;
    let mut data = Vec::new();
    record(&mut data, OP_SCHEMA, &schema(1, &name, "jsonschema", units));
    for id in 1..=4096u16 {
        let topic = format!("/t{id}");
        record(&mut data, OP_CHANNEL, &channel(id, 1, &topic, "json"));
    }
    record(&mut data, OP_MESSAGE, &message(4096, 5, b"{\"x\": 1.5}"));
    let file = write(&dir, "name.mcap", &mcap_file(&data));
    let started = Instant::now();
    let o = inspect_in_one_gigabyte(&file);
    let took = started.elapsed();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("t4096.x"), "{out}");
    assert!(out.contains("… (15728640 bytes)"), "{}", &out[..2000]);
    assert!(out.len() < 8 << 20, "{} bytes of stdout", out.len());
    assert!(took < Duration::from_secs(5), "{took:?}");
}

/// A 132 MB metadata record of 11 M tiny entries (12 bytes each in the file, over 100
/// in a BTreeMap): the mcap crate built the whole map (over 1 GB) before the 1 MiB
/// limit was checked. Now the record's length is checked first and the map never built.
#[test]
fn a_metadata_record_of_millions_of_tiny_entries_is_refused_before_its_map_is_built() {
    let dir = temp_dir(PREFIX, "metadata");
    let entries = 11_000_000u32;
    let mut map = Vec::with_capacity(entries as usize * 12);
    for i in 0..entries {
        // Distinct 4-byte keys of printable ASCII (the map refuses duplicates), in
        // ascending order (the tree's nodes half full), no value.
        let key = [
            b'!' + (i / 729_000 % 90) as u8,
            b'!' + (i / 8100 % 90) as u8,
            b'!' + (i / 90 % 90) as u8,
            b'!' + (i % 90) as u8,
        ];
        map.extend_from_slice(&4u32.to_le_bytes());
        map.extend_from_slice(&key);
        map.extend_from_slice(&0u32.to_le_bytes());
    }
    let mut body = Vec::with_capacity(map.len() + 16);
    string(&mut body, "many");
    body.extend_from_slice(&(map.len() as u32).to_le_bytes());
    body.extend_from_slice(&map);
    drop(map);
    let mut data = Vec::new();
    record(&mut data, OP_METADATA, &body);
    record(
        &mut data,
        OP_CHANNEL,
        &channel(1, 0, "/can/can0", "shocklog.can_frame"),
    );
    record(&mut data, OP_MESSAGE, &message(1, 5, &raw_frame()));
    // A channel whose metadata map is 2.4 MB of the same entries: refused too.
    let mut big_channel = channel(2, 0, "/big", "json");
    big_channel.truncate(big_channel.len() - 4);
    big_channel.extend_from_slice(&(200_000u32 * 12).to_le_bytes());
    big_channel.extend_from_slice(&body[12..12 + 200_000 * 12]);
    record(&mut data, OP_CHANNEL, &big_channel);
    record(&mut data, OP_MESSAGE, &message(2, 6, b"{\"x\": 1}"));
    drop(body);
    let file = write(&dir, "metadata.mcap", &mcap_file(&data));
    drop(data);
    let started = Instant::now();
    let o = inspect_in_one_gigabyte(&file);
    let took = started.elapsed();
    // 134 MB: not left behind.
    let _ = std::fs::remove_file(&file);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("metadata record of 132000012 bytes, over the 1053696-byte limit"),
        "{err}"
    );
    assert!(
        err.contains("channel 2: its record of 2400024 bytes is over the 1053696-byte limit"),
        "{err}"
    );
    assert!(!err.contains("never declared"), "{err}");
    assert!(took < Duration::from_secs(2), "{took:?}");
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
    let log = write(&dir, "val.log", b"(1.000000) can0 001#0100000000000000\n");
    // The same DBC at a tenth and at full size, timed in the same test: linear time
    // takes about 10x as long for the big one; the quadratic compile this pins took
    // about 100x. A ratio, not a wall-clock bound: a loaded machine slows both.
    let inspect = |messages: u32, name: &str| {
        let text = value_table_dbc(messages);
        write(&dir, name, text.as_bytes());
        let started = Instant::now();
        let o = shocklog(&[
            "inspect",
            "--json",
            &log,
            "--dbc",
            dir.join(name).to_str().unwrap(),
        ]);
        let took = started.elapsed();
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let json: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        assert_eq!(
            json["signals"].as_array().unwrap().len(),
            messages as usize * 8
        );
        (text.len(), took)
    };
    let (small_bytes, small) = inspect(1_200, "small.dbc");
    let (big_bytes, big) = inspect(12_000, "val.dbc");
    assert!(
        big_bytes > 9_000_000 && big_bytes > 9 * small_bytes,
        "{big_bytes} bytes"
    );
    assert!(
        big.as_secs_f64() < 25.0 * small.as_secs_f64(),
        "10x the DBC took {:.1}x as long ({big:?} against {small:?})",
        big.as_secs_f64() / small.as_secs_f64()
    );
}

/// A DBC past the 16 MiB bound (the issue's 60 MB one took 6 s to parse) is refused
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
