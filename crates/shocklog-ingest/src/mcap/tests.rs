use super::chunk::decompress;
use super::records::count_messages;
use super::writer::{LogWriter, WriterSettings};
use super::*;
use crate::dbc::Dbc;
use crate::frame::Frame;
use crate::{read_from, LogFormat, ReadOptions, SignalTable};
use mcap::records::{op, Record};
use std::collections::BTreeMap;
use std::io::Cursor;

const DBC_TEXT: &[u8] = b"VERSION \"\"\n\nNS_ :\n\nBS_:\n\nBU_: ECU\n\n\
BO_ 256 POTS: 4 ECU\n SG_ FL : 0|16@1+ (0.01,0) [0|0] \"mm\" ECU\n SG_ FR : 16|16@1+ (0.01,0) [0|0] \"mm\" ECU\n\n\
BO_ 2147484160 IMU: 2 ECU\n SG_ ay : 0|16@1- (0.001,0) [0|0] \"m/s^2\" ECU\n";

fn dbc() -> Dbc {
    Dbc::from_bytes(DBC_TEXT, "t.dbc").unwrap()
}

/// A candump log: pots at 1 kHz, an extended-ID IMU at 500 Hz, and an unknown ID.
fn candump(frames: usize) -> String {
    let mut text = String::new();
    for i in 0..frames {
        let t = 1_700_000_000_000_000u64 + i as u64 * 1000;
        let fl = (i * 37 % 5000) as u16;
        let fr = (i * 11 % 7000) as u16;
        let [a, b] = fl.to_le_bytes();
        let [c, d] = fr.to_le_bytes();
        text += &format!(
            "({}.{:06}) can0 100#{a:02X}{b:02X}{c:02X}{d:02X}\n",
            t / 1_000_000,
            t % 1_000_000
        );
        if i % 2 == 0 {
            let ay = ((i as i32 * 7 % 4000) - 2000) as i16;
            let [e, f] = ay.to_le_bytes();
            text += &format!(
                "({}.{:06}) can0 00000200#{e:02X}{f:02X}\n",
                t / 1_000_000,
                t % 1_000_000 + 1
            );
        }
        if i % 100 == 0 {
            text += &format!("({}.{:06}) can0 7A0#01\n", t / 1_000_000, t % 1_000_000 + 2);
        }
    }
    text
}

fn frames_of(text: &str) -> Vec<Frame> {
    let mut frames = Vec::new();
    let mut tap = |f: &Frame| frames.push(*f);
    read_from(
        text.as_bytes(),
        LogFormat::CandumpLog,
        &ReadOptions::default(),
        Some(&mut tap),
    )
    .unwrap();
    frames
}

fn write(frames: &[Frame], settings: &WriterSettings, with_dbc: bool) -> Vec<u8> {
    let dbc = dbc();
    let mut writer = LogWriter::new(
        Cursor::new(Vec::new()),
        settings,
        with_dbc.then_some((&dbc, "t.dbc", DBC_TEXT)),
    )
    .unwrap();
    writer
        .metadata(
            "shocklog",
            BTreeMap::from([("scenario".into(), "test".into())]),
        )
        .unwrap();
    for frame in frames {
        writer.frame(frame).unwrap();
    }
    writer.finish().unwrap().into_inner()
}

fn read(bytes: &[u8], dbc: Option<&Dbc>) -> Ingest {
    let sink = FrameSink::new(dbc);
    super::read(Cursor::new(bytes), bytes.len() as u64, sink, &mut |_| {}).unwrap()
}

fn read_frames(bytes: &[u8]) -> (Vec<Frame>, McapStats) {
    let mut frames = Vec::new();
    let mut tap = |f: &Frame| frames.push(*f);
    let sink = FrameSink::new(None).with_tap(Some(&mut tap));
    let ingest = super::read(Cursor::new(bytes), bytes.len() as u64, sink, &mut |_| {}).unwrap();
    (frames, ingest.stats.mcap.unwrap())
}

fn assert_same_signals(a: &SignalTable, b: &SignalTable) {
    let names = |t: &SignalTable| t.non_empty().map(|s| s.name.clone()).collect::<Vec<_>>();
    assert_eq!(names(a), names(b));
    for signal in a.non_empty() {
        let other = b.get(&signal.name).unwrap();
        assert_eq!(signal.unit, other.unit, "{}", signal.name);
        assert_eq!(signal.len(), other.len(), "{}", signal.name);
        assert!(
            signal.time_ns == other.time_ns,
            "{}: times differ",
            signal.name
        );
        let differ = signal
            .values
            .iter()
            .zip(&other.values)
            .position(|(x, y)| x.to_bits() != y.to_bits());
        assert_eq!(differ, None, "{}: values differ", signal.name);
    }
}

fn settings(compression: Option<mcap::Compression>, chunk_bytes: u64) -> WriterSettings {
    WriterSettings {
        compression,
        chunk_bytes,
        bus: "can0".into(),
    }
}

#[test]
fn the_writers_output_reads_back_identically() {
    let text = candump(3000);
    let frames = frames_of(&text);
    let dbc = dbc();
    let options = ReadOptions {
        dbc: Some(&dbc),
        ..ReadOptions::default()
    };
    let direct = read_from(text.as_bytes(), LogFormat::CandumpLog, &options, None).unwrap();
    for compression in [
        Some(mcap::Compression::Zstd),
        Some(mcap::Compression::Lz4),
        None,
    ] {
        let bytes = write(&frames, &settings(compression, 4096), true);
        let (back, stats) = read_frames(&bytes);
        assert_eq!(back, frames, "{compression:?}");
        assert!(!stats.is_damaged(), "{:?}", stats.damage);
        assert_eq!(stats.summary, "present");
        assert!(stats.chunks > 5);
        // Through the DBC: the same signals as reading the candump file.
        let ingest = read(&bytes, Some(&dbc));
        assert_same_signals(&direct.table, &ingest.table);
        assert_eq!(ingest.stats.frames, direct.stats.frames);
        assert_eq!(
            ingest.stats.unknown_id_frames,
            direct.stats.unknown_id_frames
        );
        let mcap = ingest.stats.mcap.unwrap();
        assert!(mcap
            .channels
            .iter()
            .filter(|c| c.skipped)
            .all(|c| c.message_encoding == "json"));
        // Without a DBC the JSON channels give the same signals, units included.
        let ingest = read(&bytes, None);
        assert_same_signals(&direct.table, &ingest.table);
        let mcap = ingest.stats.mcap.unwrap();
        assert_eq!(mcap.expected_messages, Some(mcap.messages));
        assert_eq!(mcap.attachments.len(), 1);
        assert_eq!(attached(&mcap, ".dbc").map(|a| a.1), Some(DBC_TEXT));
        assert_eq!(mcap.metadata[0].entries["scenario"], "test");
    }
}

/// Chunk start and end offsets and message counts of a complete file, from its summary.
fn chunk_layout(bytes: &[u8]) -> Vec<(u64, u64, u64)> {
    let summary = mcap::Summary::read(bytes).unwrap().unwrap();
    summary
        .chunk_indexes
        .iter()
        .map(|c| {
            let start = c.chunk_start_offset as usize;
            let end = start + c.chunk_length as usize;
            let Ok(Record::Chunk { header, data }) =
                mcap::parse_record(op::CHUNK, &bytes[start + 9..end])
            else {
                panic!("no chunk at {start}");
            };
            let mut records = Vec::new();
            decompress(
                &header.compression,
                &data,
                header.uncompressed_size,
                &mut records,
            )
            .unwrap();
            (start as u64, end as u64, count_messages(&records))
        })
        .collect()
}

#[test]
fn a_file_cut_anywhere_gives_back_every_complete_chunk() {
    let frames = frames_of(&candump(1500));
    for compression in [Some(mcap::Compression::Zstd), None] {
        let bytes = write(&frames, &settings(compression, 2048), true);
        let layout = chunk_layout(&bytes);
        assert!(layout.len() > 10);
        let total: u64 = layout.iter().map(|c| c.2).sum();
        let mut cut = 0;
        while cut < bytes.len() {
            let ingest = read(&bytes[..cut], None);
            let stats = ingest.stats.mcap.unwrap();
            let complete: u64 = layout
                .iter()
                .filter(|c| c.1 <= cut as u64)
                .map(|c| c.2)
                .sum();
            assert!(
                stats.messages >= complete,
                "{compression:?} cut at {cut}: {} messages read, {complete} in complete chunks",
                stats.messages
            );
            assert!(stats.messages <= total);
            assert!(!stats.damage.is_empty(), "cut at {cut} must be reported");
            cut += 97;
        }
        // Cut inside the summary: every message, damage reported.
        let layout_end = layout.last().unwrap().1 as usize;
        let ingest = read(&bytes[..layout_end + 40], None);
        let stats = ingest.stats.mcap.unwrap();
        assert_eq!(stats.messages, total);
        assert!(!stats.damage.is_empty());
    }
}

#[test]
fn a_crc_mismatch_drops_that_chunk_only_and_says_how_many_messages() {
    let frames = frames_of(&candump(1500));
    let mut bytes = write(&frames, &settings(None, 2048), true);
    let layout = chunk_layout(&bytes);
    let (start, end, messages) = layout[3];
    // Flip a byte near the end of the chunk's records (a payload byte).
    bytes[(end - 20) as usize] ^= 0x55;
    let ingest = read(&bytes, None);
    let stats = ingest.stats.mcap.unwrap();
    let total: u64 = layout.iter().map(|c| c.2).sum();
    assert_eq!(stats.damage.len(), 1, "{:?}", stats.damage);
    assert_eq!(stats.damage[0].offset, start);
    assert_eq!(stats.damage[0].lost_messages, Some(messages));
    assert!(stats.damage[0].what.contains("CRC"));
    assert_eq!(stats.messages, total - messages);
    assert_eq!(stats.lost_messages(), Some(messages));
    assert!(stats.is_damaged());
}

/// 1500 frames in an indexed MCAP of 2 KiB zstd chunks, with the DBC attached.
fn zstd_sample() -> Vec<u8> {
    write(
        &frames_of(&candump(1500)),
        &settings(Some(mcap::Compression::Zstd), 2048),
        true,
    )
}

fn patch_u64(bytes: &mut [u8], at: u64, value: u64) {
    bytes[at as usize..at as usize + 8].copy_from_slice(&value.to_le_bytes());
}

#[test]
fn a_chunk_length_past_the_end_resyncs_on_the_index() {
    let mut bytes = zstd_sample();
    let layout = chunk_layout(&bytes);
    let (start, _, messages) = layout[2];
    patch_u64(&mut bytes, start + 1, u64::MAX / 2);
    let ingest = read(&bytes, None);
    let stats = ingest.stats.mcap.unwrap();
    let total: u64 = layout.iter().map(|c| c.2).sum();
    // What decompresses of the damaged chunk is recovered, and every later chunk is read.
    assert!(
        stats.messages >= total - messages && stats.messages <= total,
        "{:?}",
        stats.damage
    );
    assert_eq!(stats.damage.len(), 1);
    assert_eq!(stats.damage[0].offset, start);
}

#[test]
fn a_zstd_chunk_claiming_a_huge_size_is_skipped_without_allocating_it() {
    let mut bytes = zstd_sample();
    let layout = chunk_layout(&bytes);
    let (start, _, messages) = layout[1];
    // Body: start time, end time, uncompressed size.
    patch_u64(&mut bytes, start + 9 + 16, 1 << 50);
    let ingest = read(&bytes, None);
    let stats = ingest.stats.mcap.unwrap();
    assert_eq!(stats.damage.len(), 1);
    assert!(
        stats.damage[0].what.contains("claims"),
        "{}",
        stats.damage[0].what
    );
    assert_eq!(stats.lost_messages(), Some(messages));
    // Claiming less than it holds: the output is capped, the mismatch reported.
    let mut bytes = zstd_sample();
    patch_u64(&mut bytes, start + 9 + 16, 100);
    let stats = read(&bytes, None).stats.mcap.unwrap();
    assert!(
        stats.damage.iter().any(|d| d.offset == start),
        "{:?}",
        stats.damage
    );
}

#[test]
fn ros2_can_channels_decode_through_the_dbc_and_unknown_ones_are_listed() {
    let mut out = mcap::Writer::new(Cursor::new(Vec::new())).unwrap();
    // A ROS 2 message schema and a CDR channel of it.
    let mut cdr_channel = |schema: &str, data: &[u8], topic: &str| {
        let id = out.add_schema(schema, "ros2msg", data).unwrap();
        out.add_channel(id, topic, "cdr", &BTreeMap::new()).unwrap()
    };
    let frames = cdr_channel("can_msgs/msg/Frame", b"uint32 id", "/can/rx");
    let fd = cdr_channel("ros2_socketcan_msgs/msg/FdFrame", b"", "/can/fd");
    let images = cdr_channel("sensor_msgs/msg/Image", b"", "/camera");
    let proto = out
        .add_channel(0, "/proto", "protobuf", &BTreeMap::new())
        .unwrap();
    let header = |channel_id, t| mcap::records::MessageHeader {
        channel_id,
        sequence: 0,
        log_time: t,
        publish_time: t,
    };
    for i in 0..10u32 {
        let payload =
            codec::tests::ros_classic(100, i * 1000, 0x100, false, &[0x10, 0x27, 0x20, 0x4E]);
        out.write_to_known_channel(&header(frames, 5), &payload)
            .unwrap();
        out.write_to_known_channel(&header(images, 5), &[0; 64])
            .unwrap();
    }
    out.write_to_known_channel(&header(proto, 6), &[1, 2])
        .unwrap();
    out.write_to_known_channel(
        &header(fd, 7),
        &codec::tests::ros_fd_be(0x100, &[0x10, 0x27]),
    )
    .unwrap();
    out.write_to_known_channel(&header(frames, 8), &[0, 1, 0, 0, 9])
        .unwrap();
    out.finish().unwrap();
    let bytes = out.into_inner().into_inner();
    let dbc = dbc();
    let ingest = read(&bytes, Some(&dbc));
    assert_eq!(ingest.stats.frames, 11, "10 classic and 1 FD frame");
    assert_eq!(
        ingest.stats.unknown_id_frames, 1,
        "the FD frame has an extended ID"
    );
    let fl = ingest.table.get("POTS.FL").unwrap();
    assert_eq!(fl.len(), 10);
    assert_eq!(fl.time_ns[1], 100_000_001_000);
    assert!((fl.values[0] - 100.0).abs() < 1e-9);
    assert!((ingest.table.get("POTS.FR").unwrap().values[0] - 200.0).abs() < 1e-9);
    let stats = ingest.stats.mcap.unwrap();
    let skipped: Vec<&str> = stats
        .channels
        .iter()
        .filter(|c| c.skipped)
        .map(|c| c.topic.as_str())
        .collect();
    assert_eq!(skipped, ["/camera", "/proto"]);
    assert_eq!(stats.skipped_messages, 11);
    assert_eq!(stats.bad_payloads, 1, "the 5-byte frame");
    assert!(stats.bad_payload_examples[0].contains("CDR"));
}

#[test]
fn garbage_and_tiny_files_never_panic() {
    let frames = frames_of(&candump(200));
    let bytes = write(&frames, &settings(Some(mcap::Compression::Lz4), 1024), true);
    let mut state = 0x1234_5678u64;
    for round in 0..300 {
        let mut damaged = bytes.clone();
        for _ in 0..(round % 8 + 1) {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let at = (state % damaged.len() as u64) as usize;
            damaged[at] = (state >> 32) as u8;
        }
        let _ = read(&damaged, Some(&dbc()));
    }
    for n in 0..20 {
        let _ = read(&bytes[..n], None);
    }
    assert!(!read(b"\x89MCAP0\r\n", None)
        .stats
        .mcap
        .unwrap()
        .damage
        .is_empty());
}

#[test]
fn the_catalog_finds_attachments_with_or_without_a_summary() {
    let frames = frames_of(&candump(300));
    let bytes = write(
        &frames,
        &settings(Some(mcap::Compression::Zstd), 1024),
        true,
    );
    let stats = catalog(Cursor::new(&bytes), bytes.len() as u64).unwrap();
    assert_eq!(attached(&stats, ".dbc").map(|a| a.0), Some("t.dbc"));
    assert_eq!(stats.metadata.len(), 1);
    let cut = &bytes[..bytes.len() / 2];
    let stats = catalog(Cursor::new(cut), cut.len() as u64).unwrap();
    assert_eq!(attached(&stats, ".dbc").map(|a| a.1), Some(DBC_TEXT));
}

/// Issue 13 item 3: candump -> MCAP -> candump gives the same lines, byte for byte:
/// every frame kind with its bytes, its flags and its bus.
#[test]
fn every_frame_kind_and_bus_round_trips_through_mcap_byte_exact() {
    // The export test of the hostile suite covers every kind; here the writer alone.
    let text = "(1.000001) can1 20000004#0004000000000000\n\
                (1.000002) vcan0 7FF#R\n\
                (1.000003) can0 456##F00112233445566778899AABBCC\n\
                (1.000004) can0 456##4\n";
    let frames = frames_of(text);
    assert_eq!(frames.len(), 4);
    let bytes = write(
        &frames,
        &WriterSettings {
            bus: String::new(),
            ..settings(Some(mcap::Compression::Zstd), 4096)
        },
        false,
    );
    let (back, stats) = read_frames(&bytes);
    let topics: Vec<&str> = stats.channels.iter().map(|c| c.topic.as_str()).collect();
    assert_eq!(topics, ["/can/can1", "/can/vcan0", "/can/can0"]);
    let mut lines = String::new();
    for frame in &back {
        crate::frame::write_candump_line(frame, frame.bus.as_str(), &mut lines);
    }
    assert_eq!(lines, text);
}

#[test]
fn metadata_records_describe_the_session() {
    let mut writer =
        LogWriter::new(Cursor::new(Vec::new()), &WriterSettings::default(), None).unwrap();
    let entries = |pairs: &[(&str, &str)]| {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect::<BTreeMap<_, _>>()
    };
    writer
        .metadata(
            "session",
            entries(&[
                ("venue", "Hockenheim <Motodrom>"),
                ("driver", "A. Driver"),
                ("start_time", "2026-06-14T10:32:05+02:00"),
                ("ambient", "21 C"),
            ]),
        )
        .unwrap();
    writer
        .metadata("shocklog", entries(&[("clicks", "corner=5/6")]))
        .unwrap();
    let bytes = writer.finish().unwrap().into_inner();
    let info = read(&bytes, None).info;
    assert_eq!(info.venue.as_deref(), Some("Hockenheim <Motodrom>"));
    assert_eq!(info.driver.as_deref(), Some("A. Driver"));
    assert_eq!(
        info.start_time.as_deref(),
        Some("2026-06-14T10:32:05+02:00")
    );
    // The rest in file order, each record's keys sorted.
    assert_eq!(
        info.extra,
        vec![
            ("ambient".to_owned(), "21 C".to_owned()),
            ("clicks".to_owned(), "corner=5/6".to_owned()),
        ]
    );
}
