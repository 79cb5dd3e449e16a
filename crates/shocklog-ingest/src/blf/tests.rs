use super::*;
use crate::dbc::Dbc;
use crate::{read_from, LogFormat, ReadOptions};
use writer::object;

/// 2025-12-15 12:00:00.250 UTC (12:00:00 is 1765800000 s, as the TRC tests have it).
const START_NS: i64 = 1_765_800_000_250_000_000;

/// The `SYSTEMTIME` of [`START_NS`]: year, month, weekday (Monday), day, h, min, s, ms.
const START: [u16; 8] = [2025, 12, 1, 15, 12, 0, 0, 250];

/// A BLF file built by hand, as the format lays it out; records where each frame's
/// object ends in the file (for containers stored uncompressed) and where each
/// container ends.
struct Builder {
    /// The inner object stream.
    stream: Vec<u8>,
    /// Stream offsets where each object ends (with its padding), frames and others.
    object_ends: Vec<usize>,
    /// Objects per container, uncompressed bytes.
    container_bytes: usize,
    compress: bool,
    start: [u16; 8],
}

/// What a builder made: the file, the file offset where each object's last byte is
/// written (uncompressed containers only) and where each container ends.
struct Built {
    file: Vec<u8>,
    object_ends: Vec<u64>,
    container_ends: Vec<u64>,
}

/// A `CAN_MESSAGE` (or `CAN_MESSAGE2`) body.
fn classic_body(channel: u16, flags: u8, dlc: u8, id: u32, data: &[u8], two: bool) -> Vec<u8> {
    let mut body = Vec::new();
    body.extend_from_slice(&channel.to_le_bytes());
    body.extend_from_slice(&[flags, dlc]);
    body.extend_from_slice(&id.to_le_bytes());
    let mut bytes = [0u8; 8];
    bytes[..data.len()].copy_from_slice(data);
    body.extend_from_slice(&bytes);
    if two {
        body.extend_from_slice(&[0; 8]); // frame length, bit count, reserved
    }
    body
}

/// A `CAN_FD_MESSAGE` body.
fn fd_body(channel: u16, dlc: u8, id: u32, fd_flags: u8, data: &[u8]) -> Vec<u8> {
    let mut body = Vec::new();
    body.extend_from_slice(&channel.to_le_bytes());
    body.extend_from_slice(&[0, dlc]);
    body.extend_from_slice(&id.to_le_bytes());
    body.extend_from_slice(&0u32.to_le_bytes());
    body.extend_from_slice(&[0, fd_flags, data.len() as u8, 0, 0, 0, 0, 0]);
    let mut bytes = [0u8; 64];
    bytes[..data.len()].copy_from_slice(data);
    body.extend_from_slice(&bytes);
    body
}

/// A `CAN_FD_MESSAGE_64` body with its data (no extended data).
fn fd64_body(channel: u8, dlc: u8, id: u32, flags: u32, data: &[u8]) -> Vec<u8> {
    let mut body = vec![channel, dlc, data.len() as u8, 0];
    body.extend_from_slice(&id.to_le_bytes());
    body.extend_from_slice(&0u32.to_le_bytes()); // frame length
    body.extend_from_slice(&flags.to_le_bytes());
    body.extend_from_slice(&[0; 16]); // bit rates, time offsets
    body.extend_from_slice(&[0, 0, 0, 0]); // bit count, direction, ext data offset
    body.extend_from_slice(&0u32.to_le_bytes()); // CRC
    body.extend_from_slice(data);
    body
}

impl Builder {
    fn new(container_bytes: usize, compress: bool) -> Builder {
        Builder {
            stream: Vec::new(),
            object_ends: Vec::new(),
            container_bytes,
            compress,
            start: START,
        }
    }

    fn push(&mut self, object: Vec<u8>) {
        self.stream.extend_from_slice(&object);
        self.object_ends.push(self.stream.len());
    }

    /// A classic frame at `time_ns` after the start (1 ns units, header version 1).
    fn classic(&mut self, time_ns: u64, id: u32, data: &[u8]) {
        let body = classic_body(1, 0, data.len() as u8, id, data, false);
        self.push(object(CAN_MESSAGE, 1, 2, time_ns, &body));
    }

    fn build(&self) -> Built {
        let mut file = writer::file_header(0, self.object_ends.len() as u32, self.start);
        let mut object_ends = Vec::new();
        let mut container_ends = Vec::new();
        let mut ends = self.object_ends.iter().peekable();
        for (index, chunk) in self.stream.chunks(self.container_bytes).enumerate() {
            let container_at = file.len();
            file.extend_from_slice(&writer::container(chunk, self.compress));
            let chunk_start = index * self.container_bytes;
            while let Some(&&end) = ends.peek() {
                if end > chunk_start + chunk.len() {
                    break;
                }
                object_ends.push((container_at + 32 + end - chunk_start) as u64);
                ends.next();
            }
            container_ends.push(file.len() as u64);
        }
        let size = file.len() as u64;
        file[16..24].copy_from_slice(&size.to_le_bytes());
        Built {
            file,
            object_ends,
            container_ends,
        }
    }
}

fn read_blf(bytes: &[u8]) -> (Vec<Frame>, Ingest) {
    let mut frames = Vec::new();
    let mut tap = |f: &Frame| frames.push(*f);
    let ingest = read_from(
        bytes,
        LogFormat::Blf,
        &ReadOptions::default(),
        Some(&mut tap),
    )
    .expect("reading from memory cannot fail");
    (frames, ingest)
}

fn blf_stats(ingest: &Ingest) -> &BlfStats {
    ingest.stats.blf.as_ref().expect("BLF stats")
}

#[test]
fn classic_frames_with_the_start_time_and_both_time_units() {
    let mut b = Builder::new(1 << 17, true);
    b.classic(1_000, 0x123, &[0xDE, 0xAD, 0xBE, 0xEF]);
    // 10 µs units: 150 is 1.5 ms; version 2 header; extended ID on channel 2.
    let body = classic_body(
        2,
        0,
        8,
        0x18FE_F1FE | EXTENDED_ID,
        &[1, 2, 3, 4, 5, 6, 7, 8],
        false,
    );
    b.push(object(CAN_MESSAGE, 2, TIME_TEN_MICS, 150, &body));
    // CAN_MESSAGE2, a remote request for 3 bytes, and a DLC of 12 (8 bytes).
    let body = classic_body(1, REMOTE_FLAG, 3, 0x7FF, &[], true);
    b.push(object(CAN_MESSAGE2, 1, 2, 2_000_000, &body));
    let body = classic_body(1, 1, 12, 0x100, &[9; 8], true);
    b.push(object(CAN_MESSAGE2, 1, 2, 3_000_000, &body));
    let (frames, ingest) = read_blf(&b.build().file);
    assert_eq!(frames.len(), 4, "{:?}", blf_stats(&ingest));
    assert_eq!(frames[0].timestamp_ns, START_NS + 1_000);
    assert_eq!((frames[0].id, frames[0].extended), (0x123, false));
    assert_eq!(frames[0].payload(), [0xDE, 0xAD, 0xBE, 0xEF]);
    assert_eq!(frames[0].bus.as_str(), "CAN1");
    assert_eq!(frames[1].timestamp_ns, START_NS + 1_500_000);
    assert_eq!((frames[1].id, frames[1].extended), (0x18FE_F1FE, true));
    assert_eq!(frames[1].payload(), [1, 2, 3, 4, 5, 6, 7, 8]);
    assert_eq!(frames[1].bus.as_str(), "CAN2");
    assert_eq!((frames[2].kind, frames[2].len), (FrameKind::Remote, 3));
    assert_eq!((frames[3].len, frames[3].len8_dlc), (8, 12));
    assert_eq!(
        ingest.info.start_time.as_deref(),
        Some("2025-12-15T12:00:00.250")
    );
    assert_eq!(ingest.stats.remote_frames, 1);
    assert_eq!(ingest.stats.format, Some(LogFormat::Blf));
    let blf = blf_stats(&ingest);
    assert!(!blf.is_damaged(), "{:?}", blf.damage);
    assert_eq!(
        (blf.containers, blf.compressed_containers, blf.objects),
        (1, 1, 4)
    );
    assert_eq!(blf.application, "application 5 0.0.0 (BL 2.6.8.1)");
}

#[test]
fn fd_frames_error_frames_and_skipped_objects() {
    let mut b = Builder::new(1 << 17, false);
    let data: Vec<u8> = (0..64).collect();
    b.push(object(
        CAN_FD_MESSAGE,
        1,
        2,
        10,
        &fd_body(1, 15, 0x200, FD_EDL | FD_BRS, &data),
    ));
    // Not an FD frame: a classic frame in an FD object.
    b.push(object(
        CAN_FD_MESSAGE,
        1,
        2,
        20,
        &fd_body(1, 2, 0x201, 0, &[7, 8]),
    ));
    b.push(object(
        CAN_FD_MESSAGE_64,
        1,
        2,
        30,
        &fd64_body(
            3,
            9,
            0x1234_5678 | EXTENDED_ID,
            FD64_EDL | FD64_ESI,
            &[5; 12],
        ),
    ));
    b.push(object(
        CAN_FD_MESSAGE_64,
        1,
        2,
        40,
        &fd64_body(1, 4, 0x10, FD64_REMOTE, &[]),
    ));
    let mut error_ext = vec![0u8; 32];
    error_ext[..2].copy_from_slice(&2u16.to_le_bytes());
    error_ext[16..20].copy_from_slice(&0x55u32.to_le_bytes());
    b.push(object(CAN_ERROR_EXT, 1, 2, 50, &error_ext));
    b.push(object(CAN_ERROR, 1, 2, 60, &[1, 0, 0, 0]));
    b.push(object(96, 1, 2, 70, &[0; 40])); // a global marker
    b.push(object(65, 1, 2, 80, &[0; 3])); // a type this reader does not know, padded
    b.classic(90, 0x300, &[1]);
    let (frames, ingest) = read_blf(&b.build().file);
    assert_eq!(frames.len(), 7);
    assert!(frames[0].fd);
    assert_eq!((frames[0].len, frames[0].fd_flags), (64, 1));
    assert_eq!(frames[0].payload(), &data[..]);
    assert!(!frames[1].fd);
    assert_eq!(frames[1].payload(), [7, 8]);
    assert_eq!((frames[2].id, frames[2].extended), (0x1234_5678, true));
    assert_eq!((frames[2].len, frames[2].fd_flags), (12, 2));
    assert_eq!(frames[2].payload(), [5; 12]);
    assert_eq!(frames[2].bus.as_str(), "CAN3");
    assert_eq!((frames[3].kind, frames[3].len), (FrameKind::Remote, 4));
    assert_eq!(frames[4].kind, FrameKind::Error);
    assert_eq!(frames[4].bus.as_str(), "CAN2");
    assert_eq!(frames[5].kind, FrameKind::Error);
    assert_eq!(frames[6].timestamp_ns, START_NS + 90);
    assert_eq!(ingest.stats.error_frames, 2);
    let blf = blf_stats(&ingest);
    assert!(!blf.is_damaged(), "{:?}", blf.damage);
    assert_eq!(blf.objects, 9);
    assert_eq!(blf.skipped_objects, BTreeMap::from([(65, 1), (96, 1)]));
}

/// Frames of several kinds and sizes, enough to straddle small containers.
fn session(container_bytes: usize, compress: bool) -> Builder {
    let mut b = Builder::new(container_bytes, compress);
    for i in 0..60u64 {
        let byte = i as u8;
        match i % 3 {
            0 => b.classic(i * 1_000_000, 0x100 + i as u32, &[byte, byte ^ 0xFF]),
            1 => b.push(object(
                CAN_FD_MESSAGE,
                1,
                2,
                i * 1_000_000,
                &fd_body(1, 13, 0x400, FD_EDL, &[byte; 32]),
            )),
            _ => b.push(object(
                CAN_MESSAGE,
                2,
                TIME_TEN_MICS,
                i * 100,
                &classic_body(1, 0, 8, 0x101, &[byte; 8], false),
            )),
        }
    }
    b
}

#[test]
fn objects_straddling_containers_read_as_in_one() {
    let (whole, _) = read_blf(&session(1 << 17, true).build().file);
    assert_eq!(whole.len(), 60);
    for (bytes, compress) in [(7, false), (100, true), (333, false), (1000, true)] {
        let built = session(bytes, compress).build();
        assert!(built.container_ends.len() > 1);
        let (frames, ingest) = read_blf(&built.file);
        assert!(
            !blf_stats(&ingest).is_damaged(),
            "{bytes}: {:?}",
            blf_stats(&ingest).damage
        );
        assert_eq!(frames, whole, "containers of {bytes} bytes");
    }
}

#[test]
fn a_dbc_decodes_blf_frames_into_signals() {
    let dbc = Dbc::from_bytes(
        b"VERSION \"\"\n\nNS_ :\n\nBS_:\n\nBU_: ECU\n\nBO_ 291 POTS: 4 ECU\n SG_ FL : 0|16@1+ (0.01,0) [0|0] \"mm\" ECU\n",
        "t.dbc",
    )
    .unwrap();
    let mut b = Builder::new(1 << 17, true);
    b.classic(0, 0x123, &[0x10, 0x27, 0, 0]);
    b.classic(1_000_000, 0x123, &[0x20, 0x4E, 0, 0]);
    let options = ReadOptions {
        dbc: Some(&dbc),
        ..ReadOptions::default()
    };
    let ingest = read_from(&b.build().file[..], LogFormat::Blf, &options, None).unwrap();
    let fl = ingest.table.get("POTS.FL").unwrap();
    assert_eq!(fl.time_ns, [START_NS, START_NS + 1_000_000]);
    assert_eq!(fl.values, [100.0, 200.0]);
}

#[test]
fn a_file_without_a_start_time_counts_from_zero() {
    let mut b = Builder::new(1 << 17, false);
    b.start = [0; 8];
    b.classic(5_000, 0x1, &[]);
    let (frames, ingest) = read_blf(&b.build().file);
    assert_eq!(frames[0].timestamp_ns, 5_000);
    assert_eq!(ingest.info.start_time, None);
}

#[test]
fn the_format_is_told_by_its_magic() {
    let built = session(1 << 17, true).build();
    assert_eq!(LogFormat::detect(&built.file), Ok(LogFormat::Blf));
}

#[test]
fn lengths_over_the_bounds_are_refused_with_their_offset() {
    let mut built = session(1 << 17, false).build();
    // The first container's uncompressed length: 64 MiB + 1.
    built.file[144 + 24..144 + 28].copy_from_slice(&(MAX_CONTAINER_BYTES + 1).to_le_bytes());
    let (frames, ingest) = read_blf(&built.file);
    assert!(frames.is_empty());
    let damage = &blf_stats(&ingest).damage[0];
    assert_eq!(damage.offset, 144);
    assert!(
        damage.describe().contains("67108865 bytes uncompressed"),
        "{damage:?}"
    );
    // A container object claiming 1 GiB.
    let mut built = session(1 << 17, false).build();
    built.file[144 + 8..144 + 12].copy_from_slice(&(1u32 << 30).to_le_bytes());
    let (frames, ingest) = read_blf(&built.file);
    assert!(frames.is_empty());
    assert_eq!(
        blf_stats(&ingest).damage[0].describe(),
        format!(
            "at byte 144: an object of type 10 claims 1073741824 bytes; expected 32 to {}",
            MAX_CONTAINER_BYTES + 32
        )
    );
    // A file header claiming 1 MiB.
    let mut built = session(1 << 17, false).build();
    built.file[4..8].copy_from_slice(&(1u32 << 20).to_le_bytes());
    let (frames, ingest) = read_blf(&built.file);
    assert!(frames.is_empty());
    assert_eq!(blf_stats(&ingest).damage[0].offset, 4);
}

#[test]
fn regression_a_container_shorter_than_its_header_is_a_bad_length_not_the_end() {
    // The first container claims 24 bytes: 8 of body, less than its 16-byte header,
    // with the file going on after it. Was: "the file ends inside the header".
    let mut built = session(1 << 17, false).build();
    built.file[144 + 8..144 + 12].copy_from_slice(&24u32.to_le_bytes());
    let (frames, ingest) = read_blf(&built.file);
    assert!(frames.is_empty());
    assert_eq!(
        blf_stats(&ingest).damage[0].describe(),
        format!(
            "at byte 144: an object of type 10 claims 24 bytes; expected 32 to {}",
            MAX_CONTAINER_BYTES + 32
        )
    );
}

#[test]
fn truncated_at_every_byte_every_frame_before_the_cut_is_read() {
    for container_bytes in [250, 1 << 17] {
        let built = session(container_bytes, false).build();
        let (all, _) = read_blf(&built.file);
        assert_eq!(all.len(), 60);
        for cut in 0..built.file.len() {
            let (frames, ingest) = read_blf(&built.file[..cut]);
            let expected = built
                .object_ends
                .iter()
                .filter(|&&end| end <= cut as u64)
                .count();
            assert_eq!(frames.len(), expected, "cut at {cut}");
            assert_eq!(frames[..], all[..expected], "cut at {cut}");
            let blf = blf_stats(&ingest);
            assert!(blf.is_damaged(), "cut at {cut} not noticed");
            let at = blf.damage[0].offset;
            assert!(at <= cut as u64, "cut at {cut}, damage said at {at}");
        }
    }
}

#[test]
fn truncated_compressed_containers_keep_what_inflates() {
    let built = session(600, true).build();
    let (all, _) = read_blf(&built.file);
    for cut in 0..built.file.len() {
        let (frames, ingest) = read_blf(&built.file[..cut]);
        // At least the frames of the containers before the cut.
        let whole_containers = built
            .container_ends
            .iter()
            .filter(|&&e| e <= cut as u64)
            .count();
        let at_least = session(600, true)
            .object_ends
            .iter()
            .filter(|&&end| end <= whole_containers * 600)
            .count();
        assert!(
            frames.len() >= at_least,
            "cut at {cut}: {} < {at_least}",
            frames.len()
        );
        assert_eq!(frames[..], all[..frames.len()], "cut at {cut}");
        assert!(blf_stats(&ingest).is_damaged(), "cut at {cut} not noticed");
    }
}

#[test]
fn flipped_bytes_never_panic_and_keep_the_frames_before_them() {
    for (container_bytes, compress) in [(250, false), (600, true)] {
        let built = session(container_bytes, compress).build();
        let (all, _) = read_blf(&built.file);
        for at in 0..built.file.len() {
            for flip in [0x01u8, 0x80, 0xFF] {
                let mut file = built.file.clone();
                file[at] ^= flip;
                let (frames, _) = read_blf(&file);
                assert!(frames.len() <= all.len() + 1, "flip at {at}");
                if at < 144 {
                    continue; // the header: the start time moves every frame
                }
                // The frames in the containers wholly before the flipped byte.
                let before = built
                    .container_ends
                    .iter()
                    .filter(|&&e| e <= at as u64)
                    .count();
                let frames_before = if compress {
                    session(container_bytes, compress)
                        .object_ends
                        .iter()
                        .filter(|&&end| end <= before * container_bytes)
                        .count()
                } else {
                    built
                        .object_ends
                        .iter()
                        .filter(|&&end| end <= at as u64)
                        .count()
                };
                assert!(frames.len() >= frames_before, "flip {flip:#x} at {at}");
                assert_eq!(
                    frames[..frames_before],
                    all[..frames_before],
                    "flip at {at}"
                );
            }
        }
    }
}

/// python-can's BLFWriter (the version in scripts/python-can-version) wrote the BLF, the
/// same script its candump twin: `scripts/compare_blf.py --fixture fixtures`. The start
/// is 1765432100 s, 2025-12-11 05:48:20 UTC as Python's `datetime` gives it.
#[test]
fn python_can_blf_reads_as_its_candump_twin() {
    let blf: &[u8] = include_bytes!("../../../../fixtures/python-can.blf");
    let log: &[u8] = include_bytes!("../../../../fixtures/python-can-blf.log");
    let (frames, ingest) = read_blf(blf);
    let mut twin = Vec::new();
    let mut tap = |f: &Frame| twin.push(*f);
    read_from(
        log,
        LogFormat::CandumpLog,
        &ReadOptions::default(),
        Some(&mut tap),
    )
    .unwrap();
    assert_eq!(frames.len(), 150);
    assert_eq!(frames, twin);
    let stats = blf_stats(&ingest);
    assert!(!stats.is_damaged(), "{:?}", stats.damage);
    assert!(stats.containers > 1);
    assert_eq!(stats.declared_objects, 150);
    assert_eq!(
        ingest.info.start_time.as_deref(),
        Some("2025-12-11T05:48:20.000")
    );
    assert!(frames.iter().any(|f| f.fd && f.len == 64));
    assert!(frames.iter().any(|f| f.kind == FrameKind::Error));
    assert!(frames.iter().any(|f| f.kind == FrameKind::Remote));
    assert!(frames.iter().any(|f| f.extended));
}

#[test]
fn the_bench_writer_round_trips_the_synthetic_bus() {
    let mut log = Vec::new();
    crate::synthetic::write_bench_log(&mut log, 20_000, 1, 1_765_432_100).unwrap();
    let mut written = Vec::new();
    let mut out = writer::BlfWriter::new(std::io::Cursor::new(Vec::new()), 1 << 17, true).unwrap();
    let mut tap = |f: &Frame| {
        written.push(*f);
        out.frame(f).unwrap();
    };
    read_from(
        &log[..],
        LogFormat::CandumpLog,
        &ReadOptions::default(),
        Some(&mut tap),
    )
    .unwrap();
    let blf = out.finish().unwrap().into_inner();
    let (frames, ingest) = read_blf(&blf);
    assert!(
        !blf_stats(&ingest).is_damaged(),
        "{:?}",
        blf_stats(&ingest).damage
    );
    assert_eq!(frames.len(), 20_000);
    for (read, wrote) in frames.iter().zip(&written) {
        assert_eq!(read.bus.as_str(), "CAN1");
        assert_eq!(
            *read,
            Frame {
                bus: read.bus,
                ..*wrote
            }
        );
    }
}
