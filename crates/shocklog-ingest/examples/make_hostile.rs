//! Writes the hostile MCAP and DBC files of issue 13 (items 15 and 16) at the issue's
//! own sizes, to measure the readers with `/usr/bin/time -v` (see
//! `scripts/measure_hostile.sh`):
//!
//! `cargo run -p shocklog-ingest --example make_hostile -- DIR [KIND]`, KIND one of
//! `schemas`, `channels`, `json`, `crc`, `dbc-big` (also a 16 MB one), `dbc-val` (default: all).
//! `parse-dbc FILE` parses a DBC in-process and prints the time, for profiling.

use std::io::Write;
use std::path::Path;

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

fn record(out: &mut Vec<u8>, opcode: u8, body: &[u8]) {
    out.push(opcode);
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(body);
}

fn string(out: &mut Vec<u8>, text: &[u8]) {
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(text);
}

fn chunk(records: &[u8], compress: bool, crc: u32) -> Vec<u8> {
    let stored = if compress {
        zstd::bulk::compress(records, 19).expect("zstd")
    } else {
        records.to_vec()
    };
    let mut body = Vec::new();
    body.extend_from_slice(&0u64.to_le_bytes());
    body.extend_from_slice(&1u64.to_le_bytes());
    body.extend_from_slice(&(records.len() as u64).to_le_bytes());
    body.extend_from_slice(&crc.to_le_bytes());
    string(&mut body, if compress { b"zstd" } else { b"" });
    body.extend_from_slice(&(stored.len() as u64).to_le_bytes());
    body.extend_from_slice(&stored);
    body
}

fn channel(id: u16, schema_id: u16, topic: &[u8], encoding: &[u8]) -> Vec<u8> {
    let mut body = id.to_le_bytes().to_vec();
    body.extend_from_slice(&schema_id.to_le_bytes());
    string(&mut body, topic);
    string(&mut body, encoding);
    body.extend_from_slice(&0u32.to_le_bytes());
    body
}

fn message(channel_id: u16, data: &[u8]) -> Vec<u8> {
    let mut body = channel_id.to_le_bytes().to_vec();
    body.extend_from_slice(&0u32.to_le_bytes());
    body.extend_from_slice(&5u64.to_le_bytes());
    body.extend_from_slice(&5u64.to_le_bytes());
    body.extend_from_slice(data);
    body
}

fn finish(data: &[u8], path: &Path) {
    let mut out = MAGIC.to_vec();
    let mut header = Vec::new();
    string(&mut header, b"");
    string(&mut header, b"hostile");
    record(&mut out, 0x01, &header);
    out.extend_from_slice(data);
    record(&mut out, 0x0F, &0u32.to_le_bytes());
    record(&mut out, 0x02, &[0u8; 20]);
    out.extend_from_slice(MAGIC);
    std::fs::write(path, out).expect("write");
    eprintln!("{}", path.display());
}

/// 8 schema records of 256 MiB each, in zstd chunks (a 68 KB file in the issue).
fn schemas(path: &Path) {
    let mut data = Vec::new();
    for id in 1..=8u16 {
        let mut body = id.to_le_bytes().to_vec();
        string(&mut body, b"s");
        string(&mut body, b"jsonschema");
        let size = (256 << 20) - 64;
        body.extend_from_slice(&(size as u32).to_le_bytes());
        body.resize(body.len() + size, b' ');
        let mut records = Vec::new();
        record(&mut records, 0x03, &body);
        record(&mut data, 0x06, &chunk(&records, true, 0));
    }
    finish(&data, path);
}

/// 65,536 channels with 4 KiB topics.
fn channels(path: &Path) {
    let mut data = Vec::new();
    for id in 0..=u16::MAX {
        let mut topic = format!("/t{id}/").into_bytes();
        topic.resize(4096, b'x');
        record(&mut data, 0x04, &channel(id, 0, &topic, b"json"));
    }
    finish(&data, path);
}

/// One JSON message with a 60 M-element array.
fn json(path: &Path) {
    let mut data = Vec::new();
    record(&mut data, 0x04, &channel(1, 0, b"/big", b"json"));
    let mut payload = b"{\"a\":[".to_vec();
    for _ in 0..60_000_000 {
        payload.extend_from_slice(b"0,");
    }
    payload.extend_from_slice(b"0]}");
    record(&mut data, 0x05, &message(1, &payload));
    finish(&data, path);
}

/// 1 M chunks with bad CRCs, each with one raw frame.
fn crc(path: &Path) {
    let mut data = Vec::new();
    record(
        &mut data,
        0x04,
        &channel(1, 0, b"/can/can0", b"shocklog.can_frame"),
    );
    let mut records = Vec::new();
    record(
        &mut records,
        0x05,
        &message(1, &[0x23, 0x01, 0, 0, 0, 1, 0, 0, 0xAB]),
    );
    let bad = chunk(&records, false, 1);
    for _ in 0..1_000_000 {
        record(&mut data, 0x06, &bad);
    }
    finish(&data, path);
}

const DBC_HEADER: &str = "VERSION \"\"\n\nNS_ :\n\nBS_:\n\nBU_: ECU\n\n";

/// A DBC of `messages` messages of 8 signals: 59 MB at 120,000 (the 60 MB),
/// just under the 16 MiB bound at 32,000.
fn dbc_big(path: &Path, messages: u32) {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).expect("create"));
    let _ = out.write_all(DBC_HEADER.as_bytes());
    for m in 0..messages {
        let _ = writeln!(out, "BO_ {} MESSAGE_{m}: 8 ECU", 0x8000_0000u32 + m);
        for s in 0..8 {
            let _ = writeln!(
                out,
                " SG_ SIGNAL_{s} : {}|8@1+ (0.1,-40) [-40|215.5] \"degC\" ECU",
                s * 8
            );
        }
        let _ = writeln!(out);
    }
    drop(out);
    eprintln!("{}", path.display());
}

/// 150,000 `VAL_` tables, one per signal.
fn dbc_val(path: &Path) {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).expect("create"));
    let _ = out.write_all(DBC_HEADER.as_bytes());
    let messages: u32 = 150_000 / 8 + 1;
    for m in 0..messages {
        let _ = writeln!(out, "BO_ {} M{m}: 8 ECU", m + 0x8000_0000);
        for s in 0..8 {
            let _ = writeln!(out, " SG_ S{s} : {}|8@1+ (1,0) [0|255] \"\" ECU", s * 8);
        }
        let _ = writeln!(out);
    }
    for m in 0..messages {
        for s in 0..8 {
            let _ = writeln!(
                out,
                "VAL_ {} S{s} 0 \"off\" 1 \"on\" 2 \"fault\" ;",
                m + 0x8000_0000
            );
        }
    }
    drop(out);
    eprintln!("{}", path.display());
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("parse-dbc") {
        let bytes = std::fs::read(&args[1]).expect("read");
        let started = std::time::Instant::now();
        let dbc = shocklog_ingest::dbc::Dbc::from_bytes(&bytes, &args[1]);
        println!(
            "{:?}: (signals, messages) {:?}",
            started.elapsed(),
            dbc.map(|d| (d.signals.len(), d.message_names.len()))
        );
        return;
    }
    let dir = Path::new(args.first().map_or(".", String::as_str));
    let kind = args.get(1).map_or("all", String::as_str);
    let all = kind == "all";
    std::fs::create_dir_all(dir).expect("dir");
    if all || kind == "schemas" {
        schemas(&dir.join("schemas.mcap"));
    }
    if all || kind == "channels" {
        channels(&dir.join("channels.mcap"));
    }
    if all || kind == "json" {
        json(&dir.join("json.mcap"));
    }
    if all || kind == "crc" {
        crc(&dir.join("crc.mcap"));
    }
    if all || kind == "dbc-big" {
        dbc_big(&dir.join("big.dbc"), 120_000);
        dbc_big(&dir.join("16mb.dbc"), 32_000);
    }
    if all || kind == "dbc-val" {
        dbc_val(&dir.join("val.dbc"));
    }
}
