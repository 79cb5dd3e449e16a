//! The `.ld` reader against files from the writer: values through every data type and
//! the scaling, the header's description, damage (truncation at every block boundary,
//! flipped bytes, loops) without a panic.

use super::layout::{f16_to_f64, f64_to_f16, SampleType, CHANNEL_BYTES, HEADER_BYTES};
use super::writer::{write, write_ldx, LdChannel, LdSession, FIRST_CHANNEL_AT};
use super::*;

fn channel(
    name: &str,
    kind: SampleType,
    scaling: [i16; 4],
    rate_hz: u16,
    values: Vec<f64>,
) -> LdChannel {
    let [shift, multiplier, scale, decimals] = scaling;
    LdChannel {
        name: name.into(),
        short_name: name.chars().take(7).collect(),
        unit: "mm".into(),
        rate_hz,
        sample_type: kind,
        shift,
        multiplier,
        scale,
        decimals,
        values,
    }
}

fn session(channels: Vec<LdChannel>) -> LdSession {
    LdSession {
        date: "14/06/2026".into(),
        time: "10:32:05".into(),
        driver: "A. Driver".into(),
        vehicle: "FS2019".into(),
        vehicle_type: "Formula Student".into(),
        venue: "Hockenheim".into(),
        event: "FSG test day".into(),
        session: "3".into(),
        short_comment: "soft rear".into(),
        long_comment: "rear clicks 5/6, warm tyres".into(),
        device_type: "ADL".into(),
        device_serial: 12007,
        device_version: 420,
        channels,
    }
}

fn read_bytes(bytes: &[u8]) -> Ingest {
    read(bytes, &mut |_| {})
}

/// Raw samples of a channel as stored, read back from the file by offset.
fn raw_words(bytes: &[u8], index: usize) -> ChannelMeta {
    ChannelMeta::parse(bytes, FIRST_CHANNEL_AT + index * CHANNEL_BYTES).unwrap()
}

#[test]
fn values_survive_the_scaling_for_every_data_type() {
    // Each expected value worked by hand from the raw sample the writer must store:
    // value = (raw / scale * 10^-dec + shift) * mul.
    type Case = (SampleType, [i16; 4], Vec<(f64, i64)>);
    let cases: Vec<Case> = vec![
        // int16, shift 10, mul 2, scale 4, 1 decimal: raw 123 -> (123/4*0.1 + 10)*2 = 26.15
        // raw -200 -> (-200/4*0.1 + 10)*2 = 10.0; raw 32767 -> (819.175+10)*2 = 1658.35
        (
            SampleType::Int16,
            [10, 2, 4, 1],
            vec![(26.15, 123), (10.0, -200), (1658.35, 32767)],
        ),
        // int32, shift -3, mul 5, scale 1, 3 decimals: raw 1_000_000 -> (1000 - 3)*5 = 4985
        // raw -12345 -> (-12.345 - 3)*5 = -76.725
        (
            SampleType::Int32,
            [-3, 5, 1, 3],
            vec![(4985.0, 1_000_000), (-76.725, -12345)],
        ),
        // float16, scale 2, -1 decimals (x10): raw 1.5 -> 1.5/2*10 = 7.5; raw -0.25 -> -1.25
        (
            SampleType::Float16,
            [0, 1, 2, -1],
            vec![(7.5, 0x3e00), (-1.25, 0xb400)],
        ),
        // float32, shift 1, mul 1, scale 1, 0 dec: raw 0.5 -> 1.5; raw -2.25 -> -1.25
        (
            SampleType::Float32,
            [1, 1, 1, 0],
            vec![(1.5, 0x3f00_0000), (-1.25, 0xc010_0000)],
        ),
        // float64, mul -1, 2 decimals: raw 12.5 -> -0.125
        (
            SampleType::Float64,
            [0, -1, 1, 2],
            vec![(-0.125, 12.5f64.to_bits() as i64)],
        ),
    ];
    let channels: Vec<LdChannel> = cases
        .iter()
        .enumerate()
        .map(|(i, (kind, scaling, pairs))| {
            channel(
                &format!("Ch {i}"),
                *kind,
                *scaling,
                100,
                pairs.iter().map(|p| p.0).collect(),
            )
        })
        .collect();
    let bytes = write(&session(channels));
    let ingest = read_bytes(&bytes);
    assert_eq!(ingest.table.signals.len(), cases.len());
    for (i, (kind, _, pairs)) in cases.iter().enumerate() {
        let meta = raw_words(&bytes, i);
        let data = meta.data_ptr as usize;
        for (k, (value, raw)) in pairs.iter().enumerate() {
            let at = data + k * kind.bytes();
            let stored = match kind {
                SampleType::Int16 => i64::from(i16_at(&bytes, at).unwrap()),
                SampleType::Int32 => i64::from(u32_at(&bytes, at).unwrap() as i32),
                SampleType::Float16 => i64::from(u16_at(&bytes, at).unwrap()),
                SampleType::Float32 => i64::from(u32_at(&bytes, at).unwrap()),
                SampleType::Float64 => i64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()),
            };
            assert_eq!(stored, *raw, "{kind:?} sample {k}: the raw word stored");
            let read_value = ingest.table.signals[i].values[k];
            assert!(
                (read_value - value).abs() < 1e-9 * value.abs().max(1.0),
                "{kind:?} sample {k}: read {read_value}, expected {value}"
            );
        }
    }
    let stats = ingest.stats.motec.as_ref().unwrap();
    assert_eq!(stats.sample_types.len(), 5);
    assert!(!stats.is_damaged());
}

#[test]
fn channels_keep_their_names_units_and_own_clocks() {
    let pots = channel(
        "Susp Pos FL",
        SampleType::Int16,
        [0, 1, 1, 1],
        500,
        vec![1.0; 5],
    );
    let mut lat = LdChannel::float32("G Force Lat", "G", 3, vec![0.5, -0.5, 0.25, 0.0]);
    lat.short_name = "G Lat".into();
    let ingest = read_bytes(&write(&session(vec![pots, lat])));
    let pots = ingest.table.get("Susp Pos FL").unwrap();
    assert_eq!(pots.unit, "mm");
    assert_eq!(
        pots.time_ns,
        vec![0, 2_000_000, 4_000_000, 6_000_000, 8_000_000]
    );
    let lat = ingest.table.get("G Force Lat").unwrap();
    assert_eq!(lat.unit, "G");
    // 3 Hz: 1/3 s is not a whole number of ns; each time rounds down from i/rate.
    assert_eq!(
        lat.time_ns,
        vec![0, 333_333_333, 666_666_666, 1_000_000_000]
    );
    assert_eq!(lat.values, vec![0.5, -0.5, 0.25, 0.0]);
}

#[test]
fn the_header_describes_the_session() {
    let ingest = read_bytes(&write(&session(vec![])));
    let info = &ingest.info;
    assert_eq!(info.start_time.as_deref(), Some("2026-06-14T10:32:05"));
    assert_eq!(info.driver.as_deref(), Some("A. Driver"));
    assert_eq!(info.vehicle.as_deref(), Some("FS2019"));
    assert_eq!(info.venue.as_deref(), Some("Hockenheim"));
    assert_eq!(info.event.as_deref(), Some("FSG test day"));
    assert_eq!(info.session.as_deref(), Some("3"));
    assert_eq!(info.comment.as_deref(), Some("soft rear"));
    assert_eq!(info.device.as_deref(), Some("ADL serial 12007 version 420"));
    assert_eq!(
        info.extra,
        vec![
            (
                "long comment".to_string(),
                "rear clicks 5/6, warm tyres".to_string()
            ),
            ("vehicle type".to_string(), "Formula Student".to_string()),
        ]
    );
    assert_eq!(
        start_time("1/2/2005", "9:53"),
        Some("2005-02-01T09:53:00".into())
    );
    assert_eq!(start_time("32/01/2005", "09:53:00"), None);
    assert_eq!(start_time("", ""), None);
}

#[test]
fn f16_converts_both_ways() {
    assert_eq!(f16_to_f64(0x3c00), 1.0);
    assert_eq!(f16_to_f64(0xc000), -2.0);
    assert_eq!(f16_to_f64(0x7bff), 65504.0);
    assert_eq!(f16_to_f64(0x0001), 2f64.powi(-24));
    assert_eq!(f16_to_f64(0x7c00), f64::INFINITY);
    assert!(f16_to_f64(0x7e00).is_nan());
    for bits in [
        0x0000u16, 0x0001, 0x03ff, 0x0400, 0x3555, 0x3c00, 0x7bff, 0xbc00, 0x8001,
    ] {
        assert_eq!(f64_to_f16(f16_to_f64(bits)), bits, "{bits:#06x}");
    }
}

fn three_channels() -> Vec<u8> {
    write(&session(vec![
        channel(
            "Susp Pos FL",
            SampleType::Int16,
            [0, 1, 1, 1],
            100,
            (0..50).map(f64::from).collect(),
        ),
        channel(
            "Susp Pos FR",
            SampleType::Int32,
            [0, 1, 1, 0],
            100,
            (0..50).map(f64::from).collect(),
        ),
        LdChannel::float32(
            "G Force Lat",
            "G",
            50,
            (0..25).map(|i| f64::from(i) * 0.01).collect(),
        ),
    ]))
}

#[test]
fn a_truncated_file_reads_every_whole_channel_and_reports_the_rest() {
    let bytes = three_channels();
    let data_at = FIRST_CHANNEL_AT + 3 * CHANNEL_BYTES;
    // Cut inside the second channel's samples: the first is whole, the others not.
    let cut = data_at + 100 + 40;
    let ingest = read_bytes(&bytes[..cut]);
    let names: Vec<&str> = ingest
        .table
        .signals
        .iter()
        .map(|s| s.name.as_str())
        .collect();
    assert_eq!(names, vec!["Susp Pos FL"]);
    let stats = ingest.stats.motec.unwrap();
    assert_eq!(
        (stats.channels, stats.channels_read, stats.unread_channels),
        (3, 1, 2)
    );
    assert!(stats.is_damaged());
    assert!(
        stats.problems[0].contains("`Susp Pos FR` not read: 50 samples at offset")
            && stats.problems[0].contains("only 10 of them"),
        "{:?}",
        stats.problems
    );
}

#[test]
fn truncation_at_every_block_boundary_never_panics_and_counts_what_is_lost() {
    let bytes = three_channels();
    let data_at = FIRST_CHANNEL_AT + 3 * CHANNEL_BYTES;
    let mut boundaries = vec![0, 4, HEADER_BYTES - 1, HEADER_BYTES, FIRST_CHANNEL_AT];
    boundaries.extend((1..=3).map(|k| FIRST_CHANNEL_AT + k * CHANNEL_BYTES));
    boundaries.extend([data_at + 100, data_at + 300, bytes.len() - 1, bytes.len()]);
    for cut in boundaries {
        let ingest = read_bytes(&bytes[..cut]);
        let stats = ingest.stats.motec.unwrap();
        let whole = cut == bytes.len();
        assert_eq!(
            stats.is_damaged(),
            !whole,
            "cut at {cut}: {:?}",
            stats.problems
        );
        assert_eq!(stats.channels_read as usize, ingest.table.signals.len());
        if cut >= data_at {
            assert_eq!(
                stats.channels_read + stats.unread_channels,
                3,
                "cut at {cut}"
            );
        }
    }
    // And at every byte, for the panics.
    for cut in 0..bytes.len() {
        let _ = read_bytes(&bytes[..cut]);
    }
}

#[test]
fn flipped_bytes_never_panic() {
    let bytes = three_channels();
    let mut damaged = bytes.clone();
    for at in 0..FIRST_CHANNEL_AT + 3 * CHANNEL_BYTES {
        for flip in [0x01u8, 0x80, 0xff] {
            damaged[at] ^= flip;
            let ingest = read_bytes(&damaged);
            let stats = ingest.stats.motec.unwrap();
            // Every sample read is in the file: at most one per 2 bytes.
            assert!(
                stats.samples as usize <= damaged.len() / 2,
                "byte {at}: {} samples",
                stats.samples
            );
            damaged[at] ^= flip;
        }
    }
}

#[test]
fn a_loop_in_the_channel_list_is_stopped() {
    let mut bytes = three_channels();
    // The third channel's next pointer back to the first.
    let next = FIRST_CHANNEL_AT + 2 * CHANNEL_BYTES + channel::NEXT;
    bytes[next..next + 4].copy_from_slice(&(FIRST_CHANNEL_AT as u32).to_le_bytes());
    let ingest = read_bytes(&bytes);
    let stats = ingest.stats.motec.unwrap();
    assert_eq!(stats.channels_read, 3);
    assert!(stats.list_broken);
    assert!(
        stats.problems[0].contains("loops back to offset"),
        "{:?}",
        stats.problems
    );
}

#[test]
fn bad_metadata_skips_the_channel_and_names_why() {
    let mut bytes = three_channels();
    let scale = FIRST_CHANNEL_AT + channel::SCALE;
    bytes[scale..scale + 2].copy_from_slice(&0u16.to_le_bytes());
    let kind = FIRST_CHANNEL_AT + CHANNEL_BYTES + channel::KIND;
    bytes[kind..kind + 2].copy_from_slice(&9u16.to_le_bytes());
    let stats = read_bytes(&bytes).stats.motec.unwrap();
    assert_eq!(stats.channels_read, 1);
    assert_eq!(
        stats.problems,
        vec![
            "channel `Susp Pos FL` not read: scale 0 (values are divided by it)".to_string(),
            "channel `Susp Pos FR` not read: data type 9 of 4 bytes is not one known (int16, int32, float16, float32, float64)".to_string(),
        ]
    );
}

#[test]
fn detection_tells_an_ld_from_text_and_binary() {
    let bytes = three_channels();
    assert_eq!(
        crate::LogFormat::detect(&bytes),
        Ok(crate::LogFormat::MotecLd)
    );
    assert_ne!(
        crate::LogFormat::detect(b"@\0\0\0hello"),
        Ok(crate::LogFormat::MotecLd)
    );
}

#[test]
fn the_ldx_gives_beacons_and_the_fastest_lap_and_a_bad_one_is_a_warning() {
    let bytes = three_channels();
    let mut ingest = read_bytes(&bytes);
    let ldx = write_ldx(
        &[83_500_000_000, 170_123_000_000],
        &[("Fastest Lap", "1"), ("Fastest Time", "1:26.623")],
    );
    apply_ldx(&mut ingest, "s.ldx", Some(Ok(ldx.into_bytes())));
    assert_eq!(
        ingest.info.beacons_ns,
        vec![83_500_000_000, 170_123_000_000]
    );
    assert!(ingest
        .info
        .extra
        .contains(&("Fastest Time".to_string(), "1:26.623".to_string())));
    let stats = ingest.stats.motec.as_ref().unwrap();
    assert_eq!(stats.ldx, "read (2 beacons)");
    assert!(stats.ldx_warning.is_none());

    let mut ingest = read_bytes(&bytes);
    apply_ldx(&mut ingest, "s.ldx", Some(Ok(b"not xml".to_vec())));
    let stats = ingest.stats.motec.as_ref().unwrap();
    assert_eq!(
        stats.ldx_warning.as_deref(),
        Some("`s.ldx` is not a MoTeC .ldx: it has no `<LDXFile>` element")
    );
    assert!(!stats.is_damaged(), "a bad .ldx is a warning only");
}

#[test]
fn regression_channels_sharing_one_data_range_stay_within_the_sample_budget() {
    // 20 int16 channels of 1000 samples; then every block points at the first channel's
    // data with all 20000 samples: 40000 bytes of data read 20 times over (400000
    // samples, 6.4 MB) from a file of some 43 kB. The budget (file bytes / 2) lets the
    // first one through and refuses the rest as damage.
    let channels = (0..20)
        .map(|k| {
            let values = (0..1000).map(|i| f64::from(i + k)).collect();
            channel(
                &format!("ch{k}"),
                SampleType::Int16,
                [0, 1, 1, 0],
                100,
                values,
            )
        })
        .collect();
    let mut bytes = write(&session(channels));
    let first_data = raw_words(&bytes, 0).data_ptr;
    for k in 0..20 {
        let at = FIRST_CHANNEL_AT + k * CHANNEL_BYTES;
        bytes[at + layout::channel::DATA_PTR..at + layout::channel::DATA_PTR + 4]
            .copy_from_slice(&first_data.to_le_bytes());
        bytes[at + layout::channel::COUNT..at + layout::channel::COUNT + 4]
            .copy_from_slice(&20_000u32.to_le_bytes());
    }
    let budget = bytes.len() as u64 / 2;
    assert!((20_000..40_000).contains(&budget), "{budget}");
    let ingest = read_bytes(&bytes);
    let stats = ingest.stats.motec.as_ref().unwrap();
    assert_eq!(stats.channels, 20);
    assert_eq!(stats.channels_read, 1);
    assert_eq!(stats.samples, 20_000);
    assert_eq!(stats.unread_channels, 19);
    assert!(stats.is_damaged());
    assert!(
        stats.problems[0].starts_with("channel `ch1` not read: 20000 samples at offset"),
        "{:?}",
        stats.problems
    );
    assert!(stats.problems[0].contains("budget"), "{:?}", stats.problems);
    assert_eq!(ingest.table.signals.len(), 1);
    assert_eq!(ingest.table.signals[0].values[1000], 1.0);
}

#[test]
fn regression_a_day_the_month_does_not_have_gives_no_start_time() {
    let mut bad = session(Vec::new());
    bad.date = "31/02/2025".into();
    assert_eq!(read_bytes(&write(&bad)).info.start_time, None);
    bad.date = "29/02/2024".into();
    assert_eq!(
        read_bytes(&write(&bad)).info.start_time.as_deref(),
        Some("2024-02-29T10:32:05")
    );
    assert_eq!(start_time("31/04/2025", "09:53"), None);
}
