//! MoTeC `.ld` logs (docs/motec.md): the header (date, time, driver, vehicle, venue,
//! event, session, comment, device), every channel of the linked list of channel
//! blocks as a signal named as in the file, on its own clock (sample `i` at
//! `i / rate`), and the `.ldx` beside it for beacons and the fastest lap ([`ldx`]).
//!
//! Our own reader, not the `motec-i2` crate: that one panics on headers it has not seen
//! (`assert_eq!` on unknown words), on float16 channels (`unimplemented!`) and on text
//! that is not UTF-8 (`unwrap`), reads no float64, applies no scaling, and follows the
//! channel list without a bound, so a list that loops never ends. The format is small.
//!
//! Every pointer and count is checked against the file's size; a loop in the channel
//! list is stopped; a channel whose samples are not all in the file (a truncated log)
//! is reported, not read, and the rest are read as usual.

pub mod layout;
pub mod ldx;
pub mod writer;

use crate::info::SessionInfo;
use crate::stats::EXAMPLES;
use crate::table::{SignalData, SignalTable};
use crate::{Ingest, IngestStats};
use layout::{channel, event, f16_to_f64, header, i16_at, text_at, u16_at, u32_at, venue};
use layout::{SampleType, CHANNEL_BYTES, HEADER_BYTES, LD_MARKER};
use serde::Serialize;
use std::collections::HashSet;

/// Largest decimal-places field read (10^-20 is far past any logger's resolution; a
/// larger one is damage, and would make every value 0 or infinite).
const MAX_DECIMALS: i16 = 20;

/// What a `.ld` file held and what could not be read.
#[derive(Clone, Debug, Default, Serialize)]
pub struct LdStats {
    /// Channels the header says the file has.
    pub declared_channels: u32,
    /// Channel blocks found in the list.
    pub channels: u64,
    /// Channels read into signals.
    pub channels_read: u64,
    /// Samples read, over all channels.
    pub samples: u64,
    /// Channels not read (damaged metadata, samples past the end of the file).
    pub unread_channels: u64,
    /// Whether the channel list ended early (a pointer outside the file, a loop).
    pub list_broken: bool,
    /// What could not be read, the first [`EXAMPLES`]: which channel, what was wrong.
    pub problems: Vec<String>,
    /// Problems past those listed.
    pub more_problems: u64,
    /// The sample types met, with their channel counts.
    pub sample_types: Vec<(SampleType, u64)>,
    /// The `.ldx` beside the log: `absent`, `read (N beacons)`, or why it was not read.
    pub ldx: String,
    /// What was wrong with the `.ldx` (a warning: the log is read all the same).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ldx_warning: Option<String>,
}

impl LdStats {
    /// Whether part of the file could not be read (exit code 3).
    pub fn is_damaged(&self) -> bool {
        self.unread_channels > 0 || self.list_broken
    }

    fn problem(&mut self, what: String) {
        if self.problems.len() < EXAMPLES {
            self.problems.push(what);
        } else {
            self.more_problems += 1;
        }
    }

    fn count_type(&mut self, kind: SampleType) {
        match self.sample_types.iter_mut().find(|(k, _)| *k == kind) {
            Some((_, n)) => *n += 1,
            None => self.sample_types.push((kind, 1)),
        }
    }
}

/// Whether `head` starts like a `.ld` file: the marker (`@` and three NULs, which no
/// text log starts with), and a first channel block after the header (or none).
pub fn looks_like_ld(head: &[u8]) -> bool {
    u32_at(head, 0) == Some(LD_MARKER)
        && head.len() >= header::CHANNEL_COUNT + 4
        && u32_at(head, header::META_PTR).is_some_and(|p| p as usize >= HEADER_BYTES || p == 0)
}

/// One channel's metadata block, as read.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelMeta {
    /// Next block's offset (0: the last).
    pub next: u32,
    /// The samples' offset.
    pub data_ptr: u32,
    /// Samples.
    pub count: u32,
    /// Storage type, `Err((kind, size))` for one not known.
    pub sample_type: Result<SampleType, (u16, u16)>,
    /// Samples per second.
    pub rate_hz: u16,
    /// The scaling: `(raw / scale * 10^-decimals + shift) * multiplier`.
    pub shift: i16,
    /// See `shift`.
    pub multiplier: i16,
    /// See `shift`.
    pub scale: i16,
    /// See `shift`.
    pub decimals: i16,
    /// Name as in the file (`Susp Pos FL`).
    pub name: String,
    /// Short name.
    pub short_name: String,
    /// Unit as in the file.
    pub unit: String,
}

impl ChannelMeta {
    /// Reads the block at `at`; `None` when it does not fit in the file.
    pub fn parse(bytes: &[u8], at: usize) -> Option<ChannelMeta> {
        let block = bytes.get(at..at.checked_add(CHANNEL_BYTES)?)?;
        let word = |o| u32_at(block, o).unwrap_or(0);
        let half = |o| i16_at(block, o).unwrap_or(0);
        let kind = u16_at(block, channel::KIND).unwrap_or(0);
        let size = u16_at(block, channel::SIZE).unwrap_or(0);
        Some(ChannelMeta {
            next: word(channel::NEXT),
            data_ptr: word(channel::DATA_PTR),
            count: word(channel::COUNT),
            sample_type: SampleType::from_fields(kind, size).ok_or((kind, size)),
            rate_hz: u16_at(block, channel::RATE_HZ).unwrap_or(0),
            shift: half(channel::SHIFT),
            multiplier: half(channel::MULTIPLIER),
            scale: half(channel::SCALE),
            decimals: half(channel::DECIMALS),
            name: text_at(block, channel::NAME, 32),
            short_name: text_at(block, channel::SHORT_NAME, 8),
            unit: text_at(block, channel::UNIT, 12),
        })
    }

    /// Why its metadata cannot be read, if it cannot.
    fn metadata_problem(&self) -> Option<String> {
        if let Err((kind, size)) = self.sample_type {
            return Some(format!("data type {kind} of {size} bytes is not one known (int16, int32, float16, float32, float64)"));
        }
        if self.rate_hz == 0 {
            return Some("sample rate 0 Hz".into());
        }
        if self.scale == 0 {
            return Some("scale 0 (values are divided by it)".into());
        }
        if self.multiplier == 0 {
            return Some("multiplier 0 (every value would be 0)".into());
        }
        if self.decimals.unsigned_abs() > MAX_DECIMALS.unsigned_abs() {
            return Some(format!(
                "{} decimal places (expected at most {MAX_DECIMALS} either way)",
                self.decimals
            ));
        }
        None
    }

    /// The physical value of a raw sample: `(raw / scale * 10^-decimals + shift) *
    /// multiplier`, ldparser's formula (docs/motec.md). Worked as one division by
    /// `scale * 10^decimals` (or one product, for negative decimals), so that raw 3441
    /// with 2 decimals is 34.41, not 34.410000000000004.
    #[inline]
    pub fn value(&self, raw: f64) -> f64 {
        let scale = f64::from(self.scale);
        let scaled = if self.decimals >= 0 {
            raw / (scale * 10f64.powi(i32::from(self.decimals)))
        } else {
            raw * 10f64.powi(-i32::from(self.decimals)) / scale
        };
        (scaled + f64::from(self.shift)) * f64::from(self.multiplier)
    }
}

/// Reads a whole `.ld` file from memory into one signal per channel; damage is in the
/// stats (`motec`), never an error. `progress` hears the bytes of channel data read.
pub fn read(bytes: &[u8], progress: &mut dyn FnMut(u64)) -> Ingest {
    let mut stats = LdStats {
        ldx: "absent".into(),
        ..LdStats::default()
    };
    let mut table = SignalTable::default();
    let info = session_info(bytes);
    stats.declared_channels = u32_at(bytes, header::CHANNEL_COUNT).unwrap_or(0);
    if bytes.len() < HEADER_BYTES {
        stats.list_broken = true;
        stats.problem(format!(
            "the header is cut short: {} of its {HEADER_BYTES} bytes",
            bytes.len()
        ));
    }
    let mut next = u32_at(bytes, header::META_PTR).unwrap_or(0);
    let mut seen = HashSet::new();
    let mut done_bytes = 0u64;
    // Samples still allowed, over all channels: the file's bytes over the smallest
    // sample (2 bytes), so blocks sharing one data range cannot multiply the 16 bytes
    // each sample costs in memory past 8x the file's size (docs/motec.md).
    let mut budget = SampleBudget {
        left: bytes.len() as u64 / 2,
    };
    while next != 0 {
        let at = next as usize;
        if !seen.insert(next) {
            stats.list_broken = true;
            stats.problem(format!(
                "the channel list loops back to offset {at} after {} channels",
                stats.channels
            ));
            break;
        }
        let Some(meta) = ChannelMeta::parse(bytes, at) else {
            stats.list_broken = true;
            stats.problem(format!(
                "channel {}'s block at offset {at} lies past the end of the file ({} bytes)",
                stats.channels + 1,
                bytes.len()
            ));
            break;
        };
        stats.channels += 1;
        next = meta.next;
        match read_channel(bytes, &meta, &mut budget) {
            Ok((signal, kind)) => {
                stats.channels_read += 1;
                stats.samples += signal.len() as u64;
                stats.count_type(kind);
                done_bytes += (signal.len() * kind.bytes()) as u64;
                progress(done_bytes);
                table.signals.push(signal);
            }
            Err(why) => {
                stats.unread_channels += 1;
                stats.problem(format!("channel `{}` not read: {why}", meta.name));
            }
        }
    }
    if stats.declared_channels as u64 > stats.channels && stats.list_broken {
        stats.unread_channels += stats.declared_channels as u64 - stats.channels;
    }
    Ingest {
        table,
        stats: IngestStats {
            motec: Some(stats),
            ..IngestStats::default()
        },
        info,
    }
}

/// Adds what the `.ldx` beside the log says (its bytes, or why they could not be read;
/// `None`: there is none) to the ingest: the beacons to `info.beacons_ns`, the details
/// (fastest lap, fastest time, ...) to `info.extra`. A bad `.ldx` is a warning in the
/// stats, never an error.
pub fn apply_ldx(ingest: &mut Ingest, name: &str, ldx_bytes: Option<Result<Vec<u8>, String>>) {
    let Some(stats) = ingest.stats.motec.as_mut() else {
        return;
    };
    let bytes = match ldx_bytes {
        None => {
            stats.ldx = "absent".into();
            return;
        }
        Some(Err(why)) => {
            stats.ldx = "not read".into();
            stats.ldx_warning = Some(format!("`{name}` could not be read: {why}"));
            return;
        }
        Some(Ok(bytes)) => bytes,
    };
    match ldx::parse(&String::from_utf8_lossy(&bytes)) {
        Ok(found) => {
            stats.ldx = format!("read ({} beacons)", found.beacons_ns.len());
            if !found.skipped.is_empty() {
                stats.ldx_warning = Some(format!(
                    "`{name}`: markers skipped: {}",
                    found.skipped.join("; ")
                ));
            }
            ingest.info.beacons_ns = found.beacons_ns;
            ingest.info.extra.extend(found.details);
        }
        Err(why) => {
            stats.ldx = "not read".into();
            stats.ldx_warning = Some(format!("`{name}` is not a MoTeC .ldx: {why}"));
        }
    }
}

/// How many more samples a file may yield (see [`read`]).
struct SampleBudget {
    left: u64,
}

/// One channel's samples, scaled, at `i / rate` s; taken from `budget`, and refused
/// (not read) when more than is left.
fn read_channel(
    bytes: &[u8],
    meta: &ChannelMeta,
    budget: &mut SampleBudget,
) -> Result<(SignalData, SampleType), String> {
    if let Some(problem) = meta.metadata_problem() {
        return Err(problem);
    }
    let kind = meta.sample_type.expect("checked by metadata_problem");
    let start = meta.data_ptr as usize;
    let length = (meta.count as usize)
        .checked_mul(kind.bytes())
        .ok_or("sample count overflows")?;
    let Some(data) = start
        .checked_add(length)
        .and_then(|end| bytes.get(start..end))
    else {
        let present = bytes.len().saturating_sub(start) / kind.bytes();
        return Err(format!(
            "{} samples at offset {start}, only {} of them in the file ({} bytes)",
            meta.count,
            present.min(meta.count as usize),
            bytes.len()
        ));
    };
    let count = u64::from(meta.count);
    if count > budget.left {
        return Err(format!(
            "{count} samples at offset {start}, more than the {} left of the file's budget ({} samples for {} bytes: channels share data)",
            budget.left,
            bytes.len() / 2,
            bytes.len()
        ));
    }
    budget.left -= count;
    let mut signal = SignalData::new(meta.name.clone(), meta.unit.clone());
    // Collected from exact-size iterators, not pushed: no capacity check per sample,
    // and the loops vectorise (the bench's 200 MB/s target).
    signal.time_ns = sample_times(meta.count as usize, meta.rate_hz);
    signal.values = match kind {
        SampleType::Int16 => words(data, |b: [u8; 2]| f64::from(i16::from_le_bytes(b))),
        SampleType::Int32 => words(data, |b: [u8; 4]| f64::from(i32::from_le_bytes(b))),
        SampleType::Float16 => words(data, |b: [u8; 2]| f16_to_f64(u16::from_le_bytes(b))),
        SampleType::Float32 => words(data, |b: [u8; 4]| f64::from(f32::from_le_bytes(b))),
        SampleType::Float64 => words(data, f64::from_le_bytes),
    };
    // The identity scaling skips the arithmetic (most float channels).
    let identity = meta.shift == 0 && meta.multiplier == 1 && meta.scale == 1 && meta.decimals == 0;
    if !identity {
        signal.values.iter_mut().for_each(|v| *v = meta.value(*v));
    }
    Ok((signal, kind))
}

/// Times of `count` samples at `rate_hz` from 0, ns: `i * 10^9 / rate` rounded down
/// (`i * step` when the rate divides 10^9).
fn sample_times(count: usize, rate_hz: u16) -> Vec<i64> {
    let rate = i64::from(rate_hz.max(1));
    let step_ns = 1_000_000_000 / rate;
    if 1_000_000_000 % rate == 0 {
        (0..count as i64).map(|i| i * step_ns).collect()
    } else {
        // i < 2^32 and 10^9 < 2^30: no overflow in i64.
        (0..count as i64)
            .map(|i| i * 1_000_000_000 / rate)
            .collect()
    }
}

/// Every `N`-byte little-endian word of `data` (whole words only) through `decode`.
fn words<const N: usize>(data: &[u8], decode: impl Fn([u8; N]) -> f64) -> Vec<f64> {
    data.chunks_exact(N)
        .map(|b| decode(b.try_into().expect("chunks of N")))
        .collect()
}

/// The header's and the event, venue and vehicle blocks' description of the session.
pub fn session_info(bytes: &[u8]) -> SessionInfo {
    let text = |at, width| text_at(bytes, at, width);
    let mut info = SessionInfo::default();
    if let Some(start) = start_time(&text(header::DATE, 16), &text(header::TIME, 16)) {
        info.start_time = Some(start);
    }
    let event_block = block(bytes, u32_at(bytes, header::EVENT_PTR), layout::EVENT_BYTES);
    let venue_block = event_block.and_then(|e| {
        block(
            bytes,
            u16_at(e, event::VENUE_PTR).map(u32::from),
            layout::VENUE_BYTES,
        )
    });
    let vehicle_block = venue_block.and_then(|v| {
        block(
            bytes,
            u16_at(v, venue::VEHICLE_PTR).map(u32::from),
            layout::VEHICLE_BYTES,
        )
    });
    let of = |b: Option<&[u8]>, at, width| b.map(|b| text_at(b, at, width)).unwrap_or_default();
    let first = |a: String, b: String| if a.is_empty() { b } else { a };
    let set = |slot: &mut Option<String>, value: String| {
        if !value.is_empty() {
            *slot = Some(value);
        }
    };
    set(&mut info.driver, text(header::DRIVER, 64));
    set(
        &mut info.vehicle,
        first(
            text(header::VEHICLE, 64),
            of(vehicle_block, layout::vehicle::ID, 64),
        ),
    );
    set(
        &mut info.venue,
        first(text(header::VENUE, 64), of(venue_block, venue::NAME, 64)),
    );
    set(&mut info.event, of(event_block, event::NAME, 64));
    set(
        &mut info.session,
        first(
            of(event_block, event::SESSION, 64),
            text(header::SESSION, 64),
        ),
    );
    let short_comment = text(header::SHORT_COMMENT, 64);
    let long_comment = of(event_block, event::COMMENT, 1024);
    set(
        &mut info.comment,
        first(short_comment.clone(), long_comment.clone()),
    );
    if !short_comment.is_empty() && !long_comment.is_empty() && long_comment != short_comment {
        info.extra.push(("long comment".into(), long_comment));
    }
    let vehicle_type = of(vehicle_block, layout::vehicle::KIND, 32);
    if !vehicle_type.is_empty() {
        info.extra.push(("vehicle type".into(), vehicle_type));
    }
    let device_type = text(header::DEVICE_TYPE, 8);
    let serial = u32_at(bytes, header::DEVICE_SERIAL).unwrap_or(0);
    let version = u16_at(bytes, header::DEVICE_VERSION).unwrap_or(0);
    if !device_type.is_empty() || serial != 0 {
        info.device = Some(
            format!("{device_type} serial {serial} version {version}")
                .trim()
                .to_string(),
        );
    }
    info
}

/// `len` bytes at `pointer`, where the pointer is set and the block is in the file.
fn block(bytes: &[u8], pointer: Option<u32>, len: usize) -> Option<&[u8]> {
    let at = pointer.filter(|&p| p != 0)? as usize;
    bytes.get(at..at.checked_add(len)?)
}

/// `dd/mm/yyyy` and `hh:mm:ss` (or `hh:mm`) as ISO 8601 local time, no offset (the
/// file gives none), through the shared calendar ([`crate::civil`]): `None` for a day
/// the month does not have (`31/02/2025`), the date alone for an unreadable time.
pub fn start_time(date: &str, time: &str) -> Option<String> {
    crate::civil::local_iso8601(date, Some(time))
}

#[cfg(test)]
mod tests;
