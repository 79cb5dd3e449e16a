//! The MDF4 reader against files of the reference writers (python-can's MF4Writer,
//! asammdf: fixtures made by `scripts/compare_mdf4.py --fixtures
//! crates/shocklog-ingest/tests/fixtures/mdf4`) and against files built here block by
//! block: unsorted groups with VLSD CAN FD data, DL lists, DZ blocks, damage.

use super::*;
use crate::frame::{Frame, FrameKind};
use crate::{read_from, LogFormat, ReadOptions};

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/mdf4");

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(format!("{FIXTURES}/{name}"))
        .expect("fixture (scripts/compare_mdf4.py --fixtures)")
}

/// Frames as compared across formats: time, key, kind, FD, FD flags, data.
fn key(frame: &Frame) -> (i64, u32, u8, bool, Vec<u8>) {
    let kind = match frame.kind {
        FrameKind::Data => 0,
        FrameKind::Remote => 1,
        FrameKind::Error => 2,
    };
    let data = if frame.kind == FrameKind::Data {
        frame.payload().to_vec()
    } else {
        Vec::new()
    };
    // An error frame's FD flag is the writer's business (candump has none).
    (
        frame.timestamp_ns,
        frame.key(),
        kind,
        frame.fd && kind == 0,
        data,
    )
}

#[test]
fn mf4writer_frames_are_their_candump_twins() {
    let (frames, ingest) = frames_of(&fixture("mf4writer_can.mf4"));
    let log = fixture("mf4writer_can.log");
    let mut twin = Vec::new();
    let mut tap = |frame: &Frame| twin.push(*frame);
    read_from(
        &log[..],
        LogFormat::CandumpLog,
        &ReadOptions::default(),
        Some(&mut tap),
    )
    .expect("candump twin");
    assert_eq!(frames.len(), 120);
    assert_eq!(frames.len(), twin.len());
    // MF4Writer keeps data, error and remote frames in three data groups: compared in
    // time order. Its times are float seconds since its start: within 0.5 us.
    let mut ours: Vec<_> = frames.iter().map(key).collect();
    let mut theirs: Vec<_> = twin.iter().map(key).collect();
    for list in [&mut ours, &mut theirs] {
        list.sort_by_key(|k| (k.0 / 1000, k.1));
    }
    for (a, b) in ours.iter().zip(&theirs) {
        assert!((a.0 - b.0).abs() <= 500, "{a:?} vs {b:?}");
        assert_eq!(a.1..=a.1, b.1..=b.1);
        assert_eq!((a.2, a.3, &a.4), (b.2, b.3, &b.4), "{a:?} vs {b:?}");
    }
    let remote = twin.iter().filter(|f| f.kind == FrameKind::Remote).count() as u64;
    assert_eq!(ingest.stats.remote_frames, remote);
    let mdf = ingest.stats.mdf4.expect("MDF4 stats");
    assert_eq!((mdf.bus_groups, mdf.compressed_blocks), (3, 3));
    assert!(!mdf.is_damaged(), "{mdf:?}");
}

#[test]
fn asammdf_value_channels_read_as_asammdf_reads_them() {
    let bytes = fixture("asammdf_values.mf4");
    let expected: serde_json::Value =
        serde_json::from_slice(&fixture("asammdf_values.json")).expect("JSON");
    let ingest = read(&bytes, FrameSink::new(None), &mut |_| {});
    let expected = expected.as_object().expect("object");
    assert_eq!(ingest.table.signals.len(), expected.len());
    for (qualified, want) in expected {
        let (_, bare) = qualified.split_once('.').expect("group.channel");
        let signal = ingest
            .table
            .get(bare)
            .or_else(|| ingest.table.get(qualified))
            .unwrap_or_else(|| panic!("`{qualified}` missing"));
        // `temperature` is in every group: group-qualified; the others keep their name.
        assert_eq!(signal.name == *qualified, bare == "temperature");
        assert_eq!(signal.len() as u64, want["samples"].as_u64().unwrap());
        assert_eq!(signal.unit, want["unit"].as_str().unwrap());
        assert_eq!(signal.time_ns[0], want["first_ns"].as_i64().unwrap());
        assert_eq!(
            *signal.time_ns.last().unwrap(),
            want["last_ns"].as_i64().unwrap()
        );
        for (got, want) in [
            (signal.values[0], &want["first"]),
            (*signal.values.last().unwrap(), &want["last"]),
        ] {
            let want = want.as_f64().unwrap();
            assert!(
                (got - want).abs() <= 1e-9 * want.abs().max(1.0),
                "{qualified}: {got} vs {want}"
            );
        }
    }
    let mdf = ingest.stats.mdf4.expect("stats");
    assert_eq!((mdf.value_groups, mdf.value_channels), (3, 12));
    assert!(mdf.compressed_blocks >= 3);
}

/// A file built block by block.
struct Builder {
    bytes: Vec<u8>,
}

const HD_AT: u64 = 64;

impl Builder {
    /// The ID block and an empty HD block (links patched later).
    fn new(magic: &[u8; 8], unfinalised_flags: u16) -> Builder {
        let mut bytes = Vec::new();
        bytes.extend_from_slice(magic);
        bytes.extend_from_slice(b"4.10    shocktst");
        bytes.extend_from_slice(&[0; 4]);
        bytes.extend_from_slice(&410u16.to_le_bytes());
        bytes.extend_from_slice(&[0; 30]);
        bytes.extend_from_slice(&unfinalised_flags.to_le_bytes());
        bytes.extend_from_slice(&[0; 2]);
        let mut builder = Builder { bytes };
        let mut hd = Vec::new();
        hd.extend_from_slice(&1_781_425_925_000_000_000u64.to_le_bytes());
        hd.extend_from_slice(&60i16.to_le_bytes());
        hd.extend_from_slice(&60i16.to_le_bytes());
        hd.extend_from_slice(&[2, 0, 0, 0]);
        hd.extend_from_slice(&[0; 16]);
        assert_eq!(builder.block(b"HD", &[0; 6], &hd), HD_AT);
        builder
    }

    fn block(&mut self, id: &[u8; 2], links: &[u64], data: &[u8]) -> u64 {
        while self.bytes.len() % 8 != 0 {
            self.bytes.push(0);
        }
        let at = self.bytes.len() as u64;
        let length = 24 + 8 * links.len() + data.len();
        self.bytes.extend_from_slice(b"##");
        self.bytes.extend_from_slice(id);
        self.bytes.extend_from_slice(&[0; 4]);
        self.bytes.extend_from_slice(&(length as u64).to_le_bytes());
        self.bytes
            .extend_from_slice(&(links.len() as u64).to_le_bytes());
        for link in links {
            self.bytes.extend_from_slice(&link.to_le_bytes());
        }
        self.bytes.extend_from_slice(data);
        at
    }

    fn patch_link(&mut self, block: u64, index: usize, to: u64) {
        let at = block as usize + 24 + 8 * index;
        self.bytes[at..at + 8].copy_from_slice(&to.to_le_bytes());
    }

    fn tx(&mut self, text: &str) -> u64 {
        let mut data = text.as_bytes().to_vec();
        data.push(0);
        self.block(b"TX", &[], &data)
    }

    /// A CN: (name, type, sync, data type, byte offset, bits), CC and composition links.
    #[allow(clippy::too_many_arguments)]
    fn cn(
        &mut self,
        next: u64,
        name: &str,
        kind: (u8, u8, u8),
        byte_offset: u32,
        bits: u32,
        cc: u64,
        composition: u64,
        data_link: u64,
    ) -> u64 {
        let name = self.tx(name);
        let mut data = vec![kind.0, kind.1, kind.2, 0];
        data.extend_from_slice(&byte_offset.to_le_bytes());
        data.extend_from_slice(&bits.to_le_bytes());
        data.extend_from_slice(&[0; 12]);
        data.extend_from_slice(&[0; 4]);
        data.extend_from_slice(&[0; 48]);
        self.block(
            b"CN",
            &[next, composition, name, 0, cc, data_link, 0, 0],
            &data,
        )
    }

    fn cc(&mut self, cc_type: u8, values: &[f64]) -> u64 {
        let mut data = vec![cc_type, 0, 0, 0, 0, 0];
        data.extend_from_slice(&(values.len() as u16).to_le_bytes());
        data.extend_from_slice(&[0; 16]);
        for v in values {
            data.extend_from_slice(&v.to_le_bytes());
        }
        self.block(b"CC", &[0, 0, 0, 0], &data)
    }

    fn cg(&mut self, next: u64, first_cn: u64, record_id: u64, flags: u16, data_bytes: u32) -> u64 {
        let mut data = Vec::new();
        data.extend_from_slice(&record_id.to_le_bytes());
        data.extend_from_slice(&0u64.to_le_bytes());
        data.extend_from_slice(&flags.to_le_bytes());
        data.extend_from_slice(&[0; 6]);
        data.extend_from_slice(&data_bytes.to_le_bytes());
        data.extend_from_slice(&0u32.to_le_bytes());
        self.block(b"CG", &[next, first_cn, 0, 0, 0, 0], &data)
    }

    fn dg(&mut self, first_cg: u64, data: u64, id_bytes: u8) -> u64 {
        let mut bytes = vec![id_bytes];
        bytes.extend_from_slice(&[0; 7]);
        self.block(b"DG", &[0, first_cg, data, 0], &bytes)
    }

    fn dz(&mut self, original: &[u8], transposed_columns: Option<u32>) -> u64 {
        let stored = match transposed_columns {
            Some(columns) => {
                let columns = columns as usize;
                let rows = original.len() / columns;
                let mut out = Vec::with_capacity(original.len());
                for c in 0..columns {
                    for r in 0..rows {
                        out.push(original[r * columns + c]);
                    }
                }
                out.extend_from_slice(&original[rows * columns..]);
                out
            }
            None => original.to_vec(),
        };
        let mut encoder =
            flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        std::io::Write::write_all(&mut encoder, &stored).unwrap();
        let compressed = encoder.finish().unwrap();
        let mut data = b"DT".to_vec();
        data.push(u8::from(transposed_columns.is_some()));
        data.push(0);
        data.extend_from_slice(&transposed_columns.unwrap_or(0).to_le_bytes());
        data.extend_from_slice(&(original.len() as u64).to_le_bytes());
        data.extend_from_slice(&(compressed.len() as u64).to_le_bytes());
        data.extend_from_slice(&compressed);
        self.block(b"DZ", &[], &data)
    }

    /// A DL list of one DL holding `blocks`.
    fn dl(&mut self, blocks: &[u64]) -> u64 {
        let mut links = vec![0];
        links.extend_from_slice(blocks);
        let mut data = vec![0, 0, 0, 0];
        data.extend_from_slice(&(blocks.len() as u32).to_le_bytes());
        data.extend_from_slice(&[0; 8]);
        for _ in blocks {
            data.extend_from_slice(&0u64.to_le_bytes());
        }
        self.block(b"DL", &links, &data)
    }
}

/// The bytes of a CAN frame record laid out as MF4Writer lays it out (84 bytes: time,
/// bus, ID, IDE, DLC, DataLength, 64 data bytes or a VLSD offset, Dir, EDL, BRS, ESI).
const RECORD: usize = 84;

/// The CAN_DataFrame channel group: a time master and the composed frame channel; the
/// data bytes VLSD (offset at byte 16) into `vlsd` when given.
fn can_channels(b: &mut Builder, vlsd: Option<u64>) -> u64 {
    let u8_at = |byte| ((0u8, 0u8, 0u8), byte, 8);
    let mut next = 0;
    for (name, (kind, byte, bits)) in [
        ("ESI", u8_at(83)),
        ("BRS", u8_at(82)),
        ("EDL", u8_at(81)),
        ("Dir", u8_at(80)),
        (
            "DataBytes",
            match vlsd {
                Some(_) => ((1, 0, 0), 16, 64),
                None => ((0, 0, 10), 16, 512),
            },
        ),
        ("DataLength", u8_at(15)),
        ("DLC", u8_at(14)),
        ("IDE", u8_at(13)),
        ("ID", ((0, 0, 0), 9, 32)),
        ("BusChannel", u8_at(8)),
    ] {
        let data_link = if name == "DataBytes" {
            vlsd.unwrap_or(0)
        } else {
            0
        };
        next = b.cn(
            next,
            &format!("CAN_DataFrame.{name}"),
            kind,
            byte,
            bits,
            0,
            0,
            data_link,
        );
    }
    let frame = b.cn(0, "CAN_DataFrame", (0, 0, 10), 8, 608, 0, next, 0);
    b.cn(frame, "time", (2, 1, 4), 0, 64, 0, 0, 0)
}

fn test_frames() -> Vec<Frame> {
    let mut frames = Vec::new();
    for i in 0..40u32 {
        let mut frame = Frame::new(
            1_781_425_925_000_000_000 + i64::from(i) * 1_250_000,
            if i % 3 == 0 {
                0x18FE_F100 + i
            } else {
                0x100 + i
            },
            i % 3 == 0,
        );
        frame.fd = i % 4 == 1;
        frame.fd_flags = u8::from(frame.fd && i % 8 == 1);
        frame.len = if frame.fd {
            [12, 64, 20][i as usize % 3]
        } else {
            (i % 9) as u8
        };
        for (k, byte) in frame.data[..usize::from(frame.len)].iter_mut().enumerate() {
            *byte = (i as u8).wrapping_mul(7).wrapping_add(k as u8);
        }
        frame.bus = crate::frame::Bus::new(b"can1").unwrap();
        frames.push(frame);
    }
    frames
}

fn dlc_of(len: u8) -> u8 {
    match len {
        0..=8 => len,
        12 => 9,
        20 => 11,
        64 => 15,
        _ => unreachable!(),
    }
}

/// A frame's fixed record (data bytes inline, or the VLSD offset).
fn record(frame: &Frame, start_ns: i64, vlsd_offset: Option<u64>) -> Vec<u8> {
    let mut r = vec![0u8; RECORD];
    let seconds = (frame.timestamp_ns - start_ns) as f64 * 1e-9;
    r[0..8].copy_from_slice(&seconds.to_le_bytes());
    r[8] = 1;
    r[9..13].copy_from_slice(&frame.id.to_le_bytes());
    r[13] = u8::from(frame.extended);
    r[14] = dlc_of(frame.len);
    r[15] = frame.len;
    match vlsd_offset {
        Some(offset) => r[16..24].copy_from_slice(&offset.to_le_bytes()),
        None => r[16..16 + usize::from(frame.len)].copy_from_slice(frame.payload()),
    }
    r[81] = u8::from(frame.fd);
    r[82] = frame.fd_flags & 1;
    r
}

const START_NS: i64 = 1_781_425_925_000_000_000;

/// A sorted file of `frames` in one DT block; the DT block's offset.
fn sorted_file(frames: &[Frame]) -> (Vec<u8>, u64) {
    let mut b = Builder::new(MAGIC, 0);
    let cn = can_channels(&mut b, None);
    let cg = b.cg(0, cn, 0, 0, RECORD as u32);
    let records: Vec<u8> = frames
        .iter()
        .flat_map(|f| record(f, START_NS, None))
        .collect();
    let dt = b.block(b"DT", &[], &records);
    let dg = b.dg(cg, dt, 0);
    b.patch_link(HD_AT, 0, dg);
    (b.bytes, dt)
}

#[test]
fn sorted_frames_read_back_exactly() {
    let frames = test_frames();
    let (bytes, _) = sorted_file(&frames);
    let (read, ingest) = frames_of(&bytes);
    assert_eq!(read, frames);
    assert_eq!(
        ingest.info.start_time.as_deref(),
        Some("2026-06-14T10:32:05+02:00")
    );
    assert!(!ingest.stats.mdf4.unwrap().is_damaged());
}

/// An unsorted file: CAN_DataFrame records (id 1) and a VLSD group (id 2) with the data
/// bytes, in a DL of DZ (transposed), DZ (plain) and DT blocks cut mid-record.
fn unsorted_vlsd_file(frames: &[Frame]) -> Vec<u8> {
    let mut b = Builder::new(MAGIC, 0);
    let vlsd_cg = b.cg(0, 0, 2, 1, 0);
    let cn = can_channels(&mut b, Some(vlsd_cg));
    let cg = b.cg(vlsd_cg, cn, 1, 0, RECORD as u32);
    let mut stream = Vec::new();
    let mut offset = 0u64;
    for frame in frames {
        stream.push(2);
        stream.extend_from_slice(&u32::from(frame.len).to_le_bytes());
        stream.extend_from_slice(frame.payload());
        stream.push(1);
        stream.extend_from_slice(&record(frame, START_NS, Some(offset)));
        offset += 4 + u64::from(frame.len);
    }
    let (a, rest) = stream.split_at(stream.len() / 3 + 5);
    let (c, d) = rest.split_at(rest.len() / 2 + 3);
    let blocks = [
        b.dz(a, Some(RECORD as u32 + 1)),
        b.dz(c, None),
        b.block(b"DT", &[], d),
    ];
    let dl = b.dl(&blocks);
    let hl = b.block(b"HL", &[dl], &[1, 0, 0, 0, 0, 0, 0, 0]);
    let dg = b.dg(cg, hl, 1);
    b.patch_link(HD_AT, 0, dg);
    b.bytes
}

#[test]
fn unsorted_vlsd_fd_frames_across_compressed_blocks_read_back_exactly() {
    let frames = test_frames();
    let (read, ingest) = frames_of(&unsorted_vlsd_file(&frames));
    assert_eq!(read, frames);
    let mdf = ingest.stats.mdf4.unwrap();
    assert_eq!(mdf.compressed_blocks, 2);
    assert_eq!(mdf.records, 80);
    assert!(!mdf.is_damaged(), "{mdf:?}");
}

#[test]
fn truncation_anywhere_reads_the_whole_records_before_it() {
    let frames = test_frames();
    let (bytes, _) = sorted_file(&frames);
    for cut in 0..bytes.len() {
        let (read, ingest) = frames_of(&bytes[..cut]);
        let mdf = ingest.stats.mdf4.unwrap();
        assert!(mdf.is_damaged(), "cut at {cut}");
        // The DG comes after the data: cut before its end, nothing is found.
        assert!(read.len() < frames.len());
        assert_eq!(read[..], frames[..read.len()]);
    }
    // Cut inside the DT block of a file whose DT comes last: whole records up to the cut.
    let mut b = Builder::new(MAGIC, 0);
    let cn = can_channels(&mut b, None);
    let cg = b.cg(0, cn, 0, 0, RECORD as u32);
    let dg = b.dg(cg, 0, 0);
    b.patch_link(HD_AT, 0, dg);
    let records: Vec<u8> = frames
        .iter()
        .flat_map(|f| record(f, START_NS, None))
        .collect();
    let dt = b.block(b"DT", &[], &records);
    b.patch_link(dg, 2, dt);
    let records_start = dt as usize + 24;
    for cut in records_start..b.bytes.len() {
        let (read, ingest) = frames_of(&b.bytes[..cut]);
        let whole = (cut - records_start) / RECORD;
        assert_eq!(read[..], frames[..whole], "cut at {cut}");
        let mdf = ingest.stats.mdf4.unwrap();
        assert_eq!(mdf.lost_bytes as usize, (cut - records_start) % RECORD);
        assert!(mdf.is_damaged());
    }
}

#[test]
fn every_flipped_byte_is_read_without_a_panic() {
    let frames = test_frames();
    let bytes = unsorted_vlsd_file(&frames[..8]);
    for at in 0..bytes.len() {
        for flip in [0x01, 0x80, 0xFF] {
            let mut damaged = bytes.clone();
            damaged[at] ^= flip;
            let (read, _) = frames_of(&damaged);
            assert!(read.len() <= 16, "flip at {at}");
        }
    }
}

#[test]
fn an_unfinalised_file_is_recovered_up_to_its_last_whole_record() {
    let frames = test_frames();
    // The logger wrote the DT header with no length yet (24) and lost power mid-record.
    let mut b = Builder::new(UNFINISHED_MAGIC, UNFIN_DT_LENGTH | 1);
    let cn = can_channels(&mut b, None);
    let cg = b.cg(0, cn, 1, 0, RECORD as u32);
    let dg = b.dg(cg, 0, 1);
    b.patch_link(HD_AT, 0, dg);
    let dt = b.block(b"DT", &[], &[]);
    b.patch_link(dg, 2, dt);
    for frame in &frames[..10] {
        b.bytes.push(1);
        b.bytes.extend_from_slice(&record(frame, START_NS, None));
    }
    b.bytes.extend_from_slice(&[1, 0, 0, 7]);
    let (read, ingest) = frames_of(&b.bytes);
    assert_eq!(read[..], frames[..10]);
    let mdf = ingest.stats.mdf4.unwrap();
    assert!(mdf.unfinalised && mdf.is_damaged());
    assert_eq!(mdf.unfinalised_flags, 5);
    assert_eq!(mdf.lost_bytes, 4);
}

#[test]
fn loops_in_linked_lists_are_stopped() {
    let frames = test_frames();
    let (mut bytes, _) = sorted_file(&frames[..3]);
    let mut b = Builder {
        bytes: std::mem::take(&mut bytes),
    };
    // The DG's next link back to itself: read once, the loop noted.
    let dg = u64::from_le_bytes(b.bytes[88..96].try_into().unwrap());
    b.patch_link(dg, 0, dg);
    let (read, ingest) = frames_of(&b.bytes);
    assert_eq!(read[..], frames[..3]);
    let mdf = ingest.stats.mdf4.unwrap();
    assert!(
        mdf.damage.iter().any(|d| d.contains("loops")),
        "{:?}",
        mdf.damage
    );
}

#[test]
fn value_channels_convert_name_and_skip_as_documented() {
    let mut b = Builder::new(MAGIC, 0);
    // Record: time u32 with a linear CC to seconds (1e-3 s ticks), `pos` i16 linear,
    // `ratio` u8 rational, `gear` u8 value-to-text (skipped), `pos` again in group 2.
    let ticks = b.cc(1, &[0.0, 1e-3]);
    let linear = b.cc(1, &[-2.5, 0.01]);
    let rational = b.cc(2, &[0.0, 2.0, 1.0, 0.0, 0.0, 4.0]);
    let text = b.cc(7, &[]);
    let gear = b.cn(0, "gear", (0, 0, 0), 7, 8, text, 0, 0);
    let ratio = b.cn(gear, "ratio", (0, 0, 0), 6, 8, rational, 0, 0);
    let pos = b.cn(ratio, "pos", (0, 0, 2), 4, 16, linear, 0, 0);
    let time = b.cn(pos, "t", (2, 1, 0), 0, 32, ticks, 0, 0);
    let acq = b.tx("pots");
    let cg1 = b.cg(0, time, 0, 0, 8);
    b.patch_link(cg1, 2, acq);
    let mut records = Vec::new();
    for (ms, raw_pos, raw_ratio) in [(0u32, 250i16, 3u8), (10, -1000, 0)] {
        records.extend_from_slice(&ms.to_le_bytes());
        records.extend_from_slice(&raw_pos.to_le_bytes());
        records.extend_from_slice(&[raw_ratio, 2]);
    }
    let dt1 = b.block(b"DT", &[], &records);
    let dg1 = b.dg(cg1, dt1, 0);
    let pos2 = b.cn(0, "pos", (0, 0, 4), 8, 64, 0, 0, 0);
    let time2 = b.cn(pos2, "t", (2, 1, 4), 0, 64, 0, 0, 0);
    let cg2 = b.cg(0, time2, 0, 0, 16);
    let mut records = 0.5f64.to_le_bytes().to_vec();
    records.extend_from_slice(&7.25f64.to_le_bytes());
    let dt2 = b.block(b"DT", &[], &records);
    let dg2 = b.dg(cg2, dt2, 0);
    b.patch_link(dg1, 0, dg2);
    b.patch_link(HD_AT, 0, dg1);
    let ingest = read(&b.bytes, FrameSink::new(None), &mut |_| {});
    let table = &ingest.table;
    let pos = table
        .get("pots.pos")
        .expect("qualified by its acquisition name");
    assert_eq!(pos.time_ns, vec![START_NS, START_NS + 10_000_000]);
    // 0.01 * 250 - 2.5 = 0; 0.01 * -1000 - 2.5 = -12.5.
    assert_eq!(pos.values, vec![0.0, -12.5]);
    // (2 * 3 + 1) / 4 = 1.75; (0 + 1) / 4 = 0.25.
    assert_eq!(table.get("ratio").unwrap().values, vec![1.75, 0.25]);
    assert_eq!(table.get("DG1.CG0.pos").unwrap().values, vec![7.25]);
    assert_eq!(
        table.get("DG1.CG0.pos").unwrap().time_ns,
        vec![START_NS + 500_000_000]
    );
    assert!(table.get("gear").is_none());
    let mdf = ingest.stats.mdf4.unwrap();
    assert_eq!(mdf.skipped.len(), 1);
    assert!(
        mdf.skipped[0].contains("`gear` has a value to text conversion"),
        "{:?}",
        mdf.skipped
    );
}

#[test]
fn start_times_and_header_comments_fill_the_session_info() {
    assert_eq!(
        iso8601(1_781_425_925_000_000_000, 60, 60, 2),
        "2026-06-14T10:32:05+02:00"
    );
    assert_eq!(
        iso8601(1_781_425_925_250_000_000, -300, 0, 2),
        "2026-06-14T03:32:05.250-05:00"
    );
    assert_eq!(
        iso8601(1_781_425_925_000_000_000, 60, 0, 1),
        "2026-06-14T08:32:05"
    );
    assert_eq!(
        iso8601(1_781_425_925_000_000_000, 60, 0, 0),
        "2026-06-14T08:32:05Z"
    );
    let mut b = Builder::new(MAGIC, 0);
    let comment = "<HDcomment><TX>test day &amp; tune</TX><common_properties><e name=\"vehicle\">FS19</e><e name=\"driver\">A. Driver</e><tree name=\"Device\"><e name=\"serial number\" ro=\"true\">ABCD1234</e></tree></common_properties></HDcomment>";
    let mut data = comment.as_bytes().to_vec();
    data.push(0);
    let md = b.block(b"MD", &[], &data);
    b.patch_link(HD_AT, 5, md);
    let ingest = read(&b.bytes, FrameSink::new(None), &mut |_| {});
    let info = &ingest.info;
    assert_eq!(info.comment.as_deref(), Some("test day & tune"));
    assert_eq!(info.vehicle.as_deref(), Some("FS19"));
    assert_eq!(info.driver.as_deref(), Some("A. Driver"));
    assert_eq!(
        info.extra,
        vec![("serial number".to_string(), "ABCD1234".to_string())]
    );
}

#[test]
fn a_dz_block_claiming_a_huge_size_is_refused() {
    let mut b = Builder::new(MAGIC, 0);
    let cn = can_channels(&mut b, None);
    let cg = b.cg(0, cn, 0, 0, RECORD as u32);
    let dz = b.dz(&[0; RECORD], None);
    // Original length 2^40 bytes for a few compressed ones.
    let at = dz as usize + 24 + 8;
    b.bytes[at..at + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
    let dg = b.dg(cg, dz, 0);
    b.patch_link(HD_AT, 0, dg);
    let (read, ingest) = frames_of(&b.bytes);
    assert!(read.is_empty());
    let mdf = ingest.stats.mdf4.unwrap();
    assert!(
        mdf.damage[0].contains("declares 1099511627776 bytes"),
        "{:?}",
        mdf.damage
    );
}
