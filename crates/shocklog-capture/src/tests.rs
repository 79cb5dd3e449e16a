use super::live::LiveView;
use super::*;
use shocklog_ingest::dbc::Dbc;
use shocklog_ingest::mcap::writer::WriterSettings;
use std::collections::VecDeque;
use std::io::Cursor;
use std::sync::atomic::AtomicBool;

/// Plays a list of events; optionally raises a stop flag after some frames.
struct Scripted<'a> {
    events: VecDeque<Received>,
    drops: u64,
    stop_after: Option<(u64, &'a AtomicBool)>,
    given: u64,
}

impl FrameSource for Scripted<'_> {
    fn receive(&mut self, _timeout: Duration) -> std::io::Result<Received> {
        if let Some((n, flag)) = self.stop_after {
            if self.given >= n {
                flag.store(true, Ordering::Relaxed);
            }
        }
        let event = self
            .events
            .pop_front()
            .unwrap_or(Received::Closed("script ran out".into()));
        if matches!(event, Received::Frame(_)) {
            self.given += 1;
            if self.given % 1000 == 0 {
                self.drops += 1;
            }
        }
        Ok(event)
    }
    fn kernel_drops(&self) -> Option<u64> {
        Some(self.drops)
    }
}

/// `seconds` of a 1 kHz pot frame plus idle polls now and then.
fn frames(seconds: u64) -> Vec<Frame> {
    (0..seconds * 1000)
        .map(|i| {
            let mut f = Frame::new(
                1_765_432_100_000_000_000 + i as i64 * 1_000_000,
                0x100,
                false,
            );
            f.len = 8;
            f.data[..2].copy_from_slice(&(i as u16).to_le_bytes());
            f
        })
        .collect()
}

fn script(frames: &[Frame]) -> VecDeque<Received> {
    let mut events = VecDeque::new();
    for (i, f) in frames.iter().enumerate() {
        if i % 250 == 0 {
            events.push_back(Received::Idle);
        }
        events.push_back(Received::Frame(*f));
    }
    events
}

fn capture(
    events: VecDeque<Received>,
    settings: &CaptureSettings,
    stop_after: Option<u64>,
) -> (CaptureReport, LogWriter<'static, Cursor<Vec<u8>>>, Vec<u8>) {
    let stop = Box::leak(Box::new(AtomicBool::new(false)));
    let mut source = Scripted {
        events,
        drops: 0,
        stop_after: stop_after.map(|n| (n, &*stop)),
        given: 0,
    };
    let candump = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
    struct Shared(std::rc::Rc<std::cell::RefCell<Vec<u8>>>);
    impl Write for Shared {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.borrow_mut().extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let writer = LogWriter::new(Cursor::new(Vec::new()), &WriterSettings::default(), None).unwrap();
    let mut outputs = Outputs {
        mcap: writer,
        candump: Some(Box::new(Shared(candump.clone()))),
    };
    let report = run(&mut source, &mut outputs, settings, stop, &mut |_, _, _| {}).unwrap();
    let text = candump.borrow().clone();
    (report, outputs.mcap, text)
}

fn read_back(bytes: &[u8]) -> (Vec<Frame>, shocklog_ingest::mcap::McapStats) {
    let mut got = Vec::new();
    // Read back, a frame names its channel's bus (`/can/can0`); the sent ones name none.
    let mut tap = |f: &Frame| {
        assert_eq!(f.bus.as_str(), "can0");
        got.push(Frame {
            bus: Default::default(),
            ..*f
        })
    };
    let ingest = shocklog_ingest::read_from(
        bytes,
        shocklog_ingest::LogFormat::Mcap,
        &shocklog_ingest::ReadOptions::default(),
        Some(&mut tap),
    )
    .unwrap();
    (got, ingest.stats.mcap.unwrap())
}

#[test]
fn chunks_never_span_more_than_a_second_and_everything_reads_back() {
    let sent = frames(5);
    let settings = CaptureSettings::new("vcan0");
    let (report, writer, candump) = capture(script(&sent), &settings, None);
    assert_eq!(report.frames, 5000);
    assert_eq!(
        report.ended,
        EndReason::SourceClosed("script ran out".into())
    );
    assert_eq!(report.kernel_drops, Some(5));
    assert!(report.chunks_closed >= 4, "{}", report.chunks_closed);
    let bytes = writer.finish().unwrap().into_inner();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert!(summary.chunk_indexes.len() >= 5);
    for chunk in &summary.chunk_indexes {
        assert!(chunk.message_end_time - chunk.message_start_time < 1_000_000_000);
    }
    let (back, stats) = read_back(&bytes);
    assert!(!stats.is_damaged());
    assert_eq!(back, sent);
    // The candump file holds the same frames.
    let ingest = shocklog_ingest::read_from(
        &candump[..],
        shocklog_ingest::LogFormat::CandumpLog,
        &shocklog_ingest::ReadOptions::default(),
        None,
    )
    .unwrap();
    assert_eq!(ingest.stats.frames, 5000);
    assert_eq!(ingest.stats.malformed_lines, 0);
}

#[test]
fn a_crash_loses_at_most_the_open_chunk() {
    let sent = frames(4);
    let settings = CaptureSettings::new("vcan0");
    let (report, writer, _) = capture(script(&sent), &settings, None);
    assert_eq!(report.frames, 4000);
    // No summary, no footer, the open chunk never closed: what a SIGKILL leaves.
    let bytes = writer.abandon().into_inner();
    let (back, stats) = read_back(&bytes);
    assert!(stats.is_damaged());
    assert!(back.len() >= 3000, "{} of 4000 frames survive", back.len());
    assert_eq!(back[..], sent[..back.len()]);
}

#[test]
fn stop_frame_count_and_closed_sources_end_with_a_complete_file() {
    let sent = frames(2);
    let settings = CaptureSettings::new("vcan0");
    let (report, writer, _) = capture(script(&sent), &settings, Some(700));
    assert_eq!(report.ended, EndReason::Stopped);
    // The stop arrives while the 701st frame is being received: that frame is kept.
    assert_eq!(report.frames, 701);
    let (back, stats) = read_back(&writer.finish().unwrap().into_inner());
    assert!(!stats.is_damaged());
    assert_eq!(back.len(), 701);

    let mut settings = CaptureSettings::new("vcan0");
    settings.max_frames = Some(1234);
    let (report, writer, _) = capture(script(&sent), &settings, None);
    assert_eq!((report.ended, report.frames), (EndReason::FrameCount, 1234));
    let (back, _) = read_back(&writer.finish().unwrap().into_inner());
    assert_eq!(back.len(), 1234);
}

#[test]
fn the_live_view_builds_a_velocity_histogram_per_corner() {
    let vehicle = shocklog_vehicle::default_vehicle().unwrap();
    let mut settings = shocklog_sim::SimSettings::new(shocklog_sim::ScenarioKind::Slalom);
    settings.duration_s = 10.0;
    let session = shocklog_sim::simulate(&vehicle, &settings).unwrap();
    let dbc = Dbc::from_bytes(session.dbc.as_bytes(), "sim.dbc").unwrap();
    let mut live = LiveView::new(Some(&dbc), vehicle.channels.as_ref());
    for f in &session.frames {
        let mut frame = Frame::new(f.timestamp_ns as i64, u32::from(f.id), false);
        frame.len = f.len;
        frame.data[..8].copy_from_slice(&f.data);
        live.frame(&frame);
    }
    let fl = live.histogram("FL").unwrap();
    let total: u64 = fl.iter().sum();
    // One velocity per 20 ms of a 10 s run.
    assert!((400..=520).contains(&total), "{total}");
    // A slalom moves the dampers both ways: both halves of the histogram fill.
    let (rebound, compression) = fl.split_at(fl.len() / 2);
    assert!(rebound.iter().sum::<u64>() > total / 5 && compression.iter().sum::<u64>() > total / 5);
    assert!(live.frames_per_s > 1000.0, "{}", live.frames_per_s);
    let report = CaptureReport {
        frames: 1,
        error_frames: 0,
        remote_frames: 0,
        fd_frames: 0,
        kernel_drops: Some(0),
        chunks_closed: 0,
        first_ns: None,
        last_ns: None,
        wall_s: 0.0,
        ended: EndReason::Stopped,
    };
    let text = live.render(&report);
    assert!(text.contains("FL") && text.contains("heave F"), "{text}");
}

/// A disk that fills up after `room` bytes.
struct FullDisk {
    bytes: Cursor<Vec<u8>>,
    room: usize,
}

impl Write for FullDisk {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let left = self.room.saturating_sub(self.bytes.get_ref().len());
        if left == 0 {
            return Err(std::io::Error::from_raw_os_error(28));
        }
        let n = buf.len().min(left);
        self.bytes.write(&buf[..n])
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for FullDisk {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.bytes.seek(pos)
    }
}

#[test]
fn a_full_disk_stops_with_an_error_and_the_closed_chunks_stay_readable() {
    let sent = frames(6);
    let stop = AtomicBool::new(false);
    let mut source = Scripted {
        events: script(&sent),
        drops: 0,
        stop_after: None,
        given: 0,
    };
    let disk = FullDisk {
        bytes: Cursor::new(Vec::new()),
        room: 60_000,
    };
    let mut outputs = Outputs {
        mcap: LogWriter::new(disk, &WriterSettings::default(), None).unwrap(),
        candump: None,
    };
    let settings = CaptureSettings::new("vcan0");
    let error = run(
        &mut source,
        &mut outputs,
        &settings,
        &stop,
        &mut |_, _, _| {},
    )
    .unwrap_err();
    assert!(matches!(error, CaptureError::Mcap(_)), "{error}");
    let bytes = outputs.mcap.abandon().bytes.into_inner();
    let (back, stats) = read_back(&bytes);
    assert!(stats.is_damaged());
    assert!(back.len() >= 1000, "{} frames readable", back.len());
    assert_eq!(back[..], sent[..back.len()]);
}
