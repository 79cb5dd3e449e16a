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

/// An unfinalised unsorted file whose logger wrote the DT header with no length yet (24)
/// and then the records of `frames` (id 1); the DT block's offset.
fn unfinalised_file(flags: u16, frames: &[Frame]) -> (Builder, u64) {
    let mut b = Builder::new(UNFINISHED_MAGIC, flags);
    let cn = can_channels(&mut b, None);
    let cg = b.cg(0, cn, 1, 0, RECORD as u32);
    let dg = b.dg(cg, 0, 1);
    b.patch_link(HD_AT, 0, dg);
    let dt = b.block(b"DT", &[], &[]);
    b.patch_link(dg, 2, dt);
    for frame in frames {
        b.bytes.push(1);
        b.bytes.extend_from_slice(&record(frame, START_NS, None));
    }
    (b, dt)
}

#[test]
fn an_unfinalised_file_is_recovered_up_to_its_last_whole_record() {
    let frames = test_frames();
    let (mut b, _) = unfinalised_file(UNFIN_DT_LENGTH | 1, &frames[..10]);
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

/// A value group: `t` (f64 s, master) and `pos` (f64) in 16-byte records; its CG.
fn value_group(b: &mut Builder) -> u64 {
    let pos = b.cn(0, "pos", (0, 0, 4), 8, 64, 0, 0, 0);
    let time = b.cn(pos, "t", (2, 1, 4), 0, 64, 0, 0, 0);
    b.cg(0, time, 0, 0, 16)
}

/// Records of `value_group`: (seconds, value) pairs.
fn value_records(samples: &[(f64, f64)]) -> Vec<u8> {
    samples
        .iter()
        .flat_map(|(t, v)| [t.to_le_bytes(), v.to_le_bytes()].concat())
        .collect()
}

/// Two sorted data groups of (channel group, data) links, the first linking the second.
fn two_data_groups(b: &mut Builder, first: (u64, u64), second: (u64, u64)) {
    let dg2 = b.dg(second.0, second.1, 0);
    let dg1 = b.dg(first.0, first.1, 0);
    b.patch_link(dg1, 0, dg2);
    b.patch_link(HD_AT, 0, dg1);
}

/// Asserts that one of the damage notes contains `text`.
fn assert_noted(mdf: &Mdf4Stats, text: &str) {
    assert!(
        mdf.damage.iter().any(|d| d.contains(text)),
        "`{text}` not in {:?}",
        mdf.damage
    );
}

fn read_values(bytes: &[u8]) -> Ingest {
    read(bytes, FrameSink::new(None), &mut |_| {})
}

#[test]
fn regression_times_past_the_timestamp_bound_are_dropped_and_counted() {
    let mut b = Builder::new(MAGIC, 0);
    let cg = value_group(&mut b);
    // 4e9 s is 4e18 ns, within the bound alone but not added to the start (1.78e18 ns);
    // 8e9 s is 8e18 ns, past it alone. The old bound (9e18 ns) let both through.
    let records = value_records(&[(0.5, 7.25), (4e9, 1.0), (8e9, 2.0), (-1.0, 3.0)]);
    let dt = b.block(b"DT", &[], &records);
    let dg = b.dg(cg, dt, 0);
    b.patch_link(HD_AT, 0, dg);
    let ingest = read_values(&b.bytes);
    let pos = ingest.table.get("pos").unwrap();
    assert_eq!(
        pos.time_ns,
        vec![START_NS + 500_000_000, START_NS - 1_000_000_000]
    );
    assert_eq!(pos.values, vec![7.25, 3.0]);
    let mdf = ingest.stats.mdf4.unwrap();
    assert_eq!(mdf.bad_records, 2);
    assert!(mdf.is_damaged());

    // An HD start time of 5e18 ns (the year 2128): dropped, times count from 0.
    let hd_start = HD_AT as usize + 24 + 6 * 8;
    b.bytes[hd_start..hd_start + 8].copy_from_slice(&5_000_000_000_000_000_000u64.to_le_bytes());
    let ingest = read_values(&b.bytes);
    assert_eq!(ingest.info.start_time, None);
    let pos = ingest.table.get("pos").unwrap();
    assert_eq!(
        pos.time_ns,
        vec![500_000_000, 4_000_000_000_000_000_000, -1_000_000_000]
    );
    let mdf = ingest.stats.mdf4.unwrap();
    assert_eq!(mdf.bad_records, 1);
    assert!(
        mdf.damage[0].contains("start time, 5000000000000000000 ns, is past"),
        "{:?}",
        mdf.damage
    );
}

#[test]
fn regression_reservations_are_bounded_for_the_whole_file_not_per_channel() {
    // Ten u8 channels in one 16-byte record whose CG claims 2^40 cycles: each channel
    // alone may reserve the file's bytes / 16 * 8; ten of them were 5x the file's size
    // in samples. Over the whole file they now reserve at most its bytes / 2.
    let mut b = Builder::new(MAGIC, 0);
    let mut next = 0;
    for k in 0..10u32 {
        next = b.cn(next, &format!("c{k}"), (0, 0, 0), 8 + k / 2, 8, 0, 0, 0);
    }
    let time = b.cn(next, "t", (2, 1, 4), 0, 64, 0, 0, 0);
    let cg = b.cg(0, time, 0, 0, 16);
    let cycles = cg as usize + 24 + 6 * 8 + 8;
    b.bytes[cycles..cycles + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
    let dt = b.block(b"DT", &[], &value_records(&[(0.0, 0.0)]));
    let dg = b.dg(cg, dt, 0);
    b.patch_link(HD_AT, 0, dg);
    let ingest = read_values(&b.bytes);
    assert_eq!(ingest.table.signals.len(), 10);
    let reserved: usize = ingest
        .table
        .signals
        .iter()
        .map(|s| s.time_ns.capacity())
        .sum();
    let per_channel = b.bytes.len() / 16 * 8;
    // What one channel may reserve, plus the few a first push allocates for the rest.
    assert!(
        reserved <= b.bytes.len() / 2 + 10 * 4,
        "{reserved} samples reserved"
    );
    assert!(reserved < 2 * per_channel, "{reserved}");
}

#[test]
fn regression_channel_groups_sharing_one_channel_list_read_it_once() {
    let mut b = Builder::new(MAGIC, 0);
    let cg1 = value_group(&mut b);
    let first_cn = u64::from_le_bytes(
        b.bytes[cg1 as usize + 32..cg1 as usize + 40]
            .try_into()
            .unwrap(),
    );
    let cg2 = b.cg(0, first_cn, 0, 0, 16);
    let dt1 = b.block(b"DT", &[], &value_records(&[(0.0, 1.0)]));
    let dt2 = b.block(b"DT", &[], &value_records(&[(0.0, 2.0)]));
    two_data_groups(&mut b, (cg1, dt1), (cg2, dt2));
    let ingest = read_values(&b.bytes);
    assert_eq!(ingest.table.signals.len(), 1);
    assert_eq!(ingest.table.get("pos").unwrap().values, vec![1.0]);
    let mdf = ingest.stats.mdf4.unwrap();
    assert_noted(
        &mdf,
        &format!("the CN block at byte {first_cn} is already in another list (lists sharing blocks): this list stopped there"),
    );
}

#[test]
fn regression_a_dz_block_linked_by_several_data_groups_is_inflated_once() {
    let mut b = Builder::new(MAGIC, 0);
    let cg1 = value_group(&mut b);
    let cg2 = value_group(&mut b);
    let dz = b.dz(&value_records(&[(0.0, 1.0), (0.5, 2.0)]), None);
    two_data_groups(&mut b, (cg1, dz), (cg2, dz));
    let ingest = read_values(&b.bytes);
    assert_eq!(
        ingest.table.get("DG0.CG0.pos").unwrap().values,
        vec![1.0, 2.0]
    );
    assert!(ingest.table.get("DG1.CG0.pos").unwrap().values.is_empty());
    let mdf = ingest.stats.mdf4.unwrap();
    assert_eq!(mdf.compressed_blocks, 1);
    assert_noted(&mdf, &format!("the DZ block at byte {dz} is linked again"));
}

#[test]
fn regression_inflated_bytes_are_bounded_over_the_whole_file() {
    // Two 9 MiB DZ blocks of zeros (about 9 kB each) in a file of some 20 kB: the file's
    // budget, max(64x its size, 16 MiB) = 16 MiB, inflates the first and refuses the
    // second (each alone is under the per-block bounds).
    let mut b = Builder::new(MAGIC, 0);
    let cg1 = value_group(&mut b);
    let cg2 = value_group(&mut b);
    let zeros = vec![0u8; 9 << 20];
    let dz1 = b.dz(&zeros, None);
    let dz2 = b.dz(&zeros, None);
    two_data_groups(&mut b, (cg1, dz1), (cg2, dz2));
    assert!(b.bytes.len() * 64 < 16 << 20);
    let ingest = read_values(&b.bytes);
    assert_eq!(
        ingest.table.get("DG0.CG0.pos").unwrap().len(),
        (9 << 20) / 16
    );
    assert!(ingest.table.get("DG1.CG0.pos").unwrap().values.is_empty());
    let mdf = ingest.stats.mdf4.unwrap();
    assert!(mdf.is_damaged());
    assert_eq!(
        mdf.damage,
        vec![format!(
            "the DZ block at byte {dz2} declares 9437184 bytes inflated, more than the 7340032 left of the file's budget (64x its size, at least 16777216): skipped"
        )]
    );
}

#[test]
fn regression_an_unfinalised_last_dt_stops_at_the_next_block_written_after_it() {
    let frames = test_frames();
    // 8 records of 85 bytes: 680, so the next block follows without padding.
    let (mut b, dt) = unfinalised_file(UNFIN_DT_LENGTH, &frames[..8]);
    // The HD comment, written after the data: not records (its `##` would read as an
    // unknown record id 35 and end the group with a false note).
    let tx = b.tx("session 3");
    assert_eq!(tx as usize, dt as usize + 24 + 8 * (RECORD + 1));
    b.patch_link(HD_AT, 5, tx);
    let (read, ingest) = frames_of(&b.bytes);
    assert_eq!(read[..], frames[..8]);
    assert_eq!(ingest.info.comment.as_deref(), Some("session 3"));
    let mdf = ingest.stats.mdf4.unwrap();
    assert_eq!(
        mdf.damage,
        vec![format!(
            "the last DT block (byte {dt}) of the unfinalised file has no length: read up to the next block, at byte {tx}"
        )]
    );
    assert_eq!(mdf.lost_bytes, 0);
}

#[test]
fn times_round_to_the_nearest_ns_as_f64_round_does() {
    // Halves away from zero, the largest f64 below one half, whole numbers past 2^52.
    for ns in [
        0.0,
        0.5,
        -0.5,
        1.5,
        2.5,
        -2.5,
        0.499_999_999_999_999_94,
        -0.499_999_999_999_999_94,
        1_765_432_100.000_000_5e9,
        123_456_789.499_999,
        -987_654_321.5,
        4_503_599_627_370_497.0,
        4.0e18,
        -4.0e18,
    ] {
        assert_eq!(super::round_ns(ns), ns.round() as i64, "{ns}");
    }
}
