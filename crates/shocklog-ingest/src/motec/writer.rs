//! A `.ld` writer from the format's public description, for tests, the bench, the fuzz
//! corpus and the sample under `fixtures/`: the header, the event, venue and vehicle
//! blocks, the channel list and each channel's samples, scaled the inverse way of the
//! reader (`raw = (value / multiplier - shift) * scale * 10^decimals`, rounded for
//! integer types, clamped to the type's range).

use super::layout::{self, channel, event, f64_to_f16, header, venue, SampleType};
use super::layout::{
    CHANNEL_BYTES, EVENT_BYTES, HEADER_BYTES, LD_MARKER, VEHICLE_BYTES, VENUE_BYTES,
};

/// One channel to write.
#[derive(Clone, Debug)]
pub struct LdChannel {
    /// Name (at most 31 bytes kept).
    pub name: String,
    /// Short name (at most 7 bytes kept).
    pub short_name: String,
    /// Unit (at most 11 bytes kept).
    pub unit: String,
    /// Samples per second.
    pub rate_hz: u16,
    /// Storage type.
    pub sample_type: SampleType,
    /// The scaling (see [`super::ChannelMeta::value`]).
    pub shift: i16,
    /// See `shift`.
    pub multiplier: i16,
    /// See `shift`.
    pub scale: i16,
    /// See `shift`.
    pub decimals: i16,
    /// Physical values, sample `i` at `i / rate_hz` s.
    pub values: Vec<f64>,
}

impl LdChannel {
    /// A float32 channel with the identity scaling.
    pub fn float32(name: &str, unit: &str, rate_hz: u16, values: Vec<f64>) -> LdChannel {
        LdChannel {
            name: name.into(),
            short_name: name.chars().take(7).collect(),
            unit: unit.into(),
            rate_hz,
            sample_type: SampleType::Float32,
            shift: 0,
            multiplier: 1,
            scale: 1,
            decimals: 0,
            values,
        }
    }

    /// The raw sample that stores `value`.
    pub fn raw(&self, value: f64) -> f64 {
        (value / f64::from(self.multiplier) - f64::from(self.shift))
            * f64::from(self.scale)
            * 10f64.powi(i32::from(self.decimals))
    }

    fn encode(&self, out: &mut Vec<u8>) {
        for &value in &self.values {
            let raw = self.raw(value);
            match self.sample_type {
                SampleType::Int16 => {
                    out.extend((raw.round().clamp(-32768.0, 32767.0) as i16).to_le_bytes())
                }
                SampleType::Int32 => out.extend(
                    (raw.round().clamp(i32::MIN as f64, i32::MAX as f64) as i32).to_le_bytes(),
                ),
                SampleType::Float16 => out.extend(f64_to_f16(raw).to_le_bytes()),
                SampleType::Float32 => out.extend((raw as f32).to_le_bytes()),
                SampleType::Float64 => out.extend(raw.to_le_bytes()),
            }
        }
    }
}

/// A session to write: the header's description and the channels.
#[derive(Clone, Debug, Default)]
pub struct LdSession {
    /// `dd/mm/yyyy`.
    pub date: String,
    /// `hh:mm:ss`.
    pub time: String,
    /// Driver.
    pub driver: String,
    /// Vehicle id.
    pub vehicle: String,
    /// Vehicle type (in the vehicle block).
    pub vehicle_type: String,
    /// Venue.
    pub venue: String,
    /// Event name.
    pub event: String,
    /// Session.
    pub session: String,
    /// Short comment (header).
    pub short_comment: String,
    /// Long comment (event block).
    pub long_comment: String,
    /// Device type (`ADL`), serial and version.
    pub device_type: String,
    /// Device serial.
    pub device_serial: u32,
    /// Device version.
    pub device_version: u16,
    /// The channels, in list order.
    pub channels: Vec<LdChannel>,
}

/// Where the writer puts the blocks.
const EVENT_AT: usize = HEADER_BYTES;
const VENUE_AT: usize = EVENT_AT + EVENT_BYTES;
const VEHICLE_AT: usize = VENUE_AT + VENUE_BYTES;
/// The first channel block's offset.
pub const FIRST_CHANNEL_AT: usize = VEHICLE_AT + VEHICLE_BYTES;

/// The session as `.ld` bytes.
pub fn write(session: &LdSession) -> Vec<u8> {
    let channels = &session.channels;
    let data_at = FIRST_CHANNEL_AT + channels.len() * CHANNEL_BYTES;
    let mut out = vec![0u8; data_at];
    put_u32(&mut out, 0, LD_MARKER);
    put_u32(
        &mut out,
        header::META_PTR,
        if channels.is_empty() {
            0
        } else {
            FIRST_CHANNEL_AT as u32
        },
    );
    put_u32(&mut out, header::DATA_PTR, data_at as u32);
    put_u32(&mut out, header::EVENT_PTR, EVENT_AT as u32);
    // Constant words the public writers copy from real files.
    put_u16(&mut out, 64, 1);
    put_u16(&mut out, 66, 0x4240);
    put_u16(&mut out, 68, 0xf);
    put_u32(&mut out, header::DEVICE_SERIAL, session.device_serial);
    put_text(&mut out, header::DEVICE_TYPE, 8, &session.device_type);
    put_u16(&mut out, header::DEVICE_VERSION, session.device_version);
    put_u16(&mut out, 84, 0x80);
    put_u32(&mut out, header::CHANNEL_COUNT, channels.len() as u32);
    put_text(&mut out, header::DATE, 16, &session.date);
    put_text(&mut out, header::TIME, 16, &session.time);
    put_text(&mut out, header::DRIVER, 64, &session.driver);
    put_text(&mut out, header::VEHICLE, 64, &session.vehicle);
    put_text(&mut out, header::VENUE, 64, &session.venue);
    put_text(&mut out, header::SESSION, 64, &session.session);
    put_text(&mut out, header::SHORT_COMMENT, 64, &session.short_comment);
    put_text(&mut out, EVENT_AT + event::NAME, 64, &session.event);
    put_text(&mut out, EVENT_AT + event::SESSION, 64, &session.session);
    put_text(
        &mut out,
        EVENT_AT + event::COMMENT,
        1024,
        &session.long_comment,
    );
    put_u16(&mut out, EVENT_AT + event::VENUE_PTR, VENUE_AT as u16);
    put_text(&mut out, VENUE_AT + venue::NAME, 64, &session.venue);
    put_u16(&mut out, VENUE_AT + venue::VEHICLE_PTR, VEHICLE_AT as u16);
    put_text(
        &mut out,
        VEHICLE_AT + layout::vehicle::ID,
        64,
        &session.vehicle,
    );
    put_text(
        &mut out,
        VEHICLE_AT + layout::vehicle::KIND,
        32,
        &session.vehicle_type,
    );
    let mut data_ptr = data_at;
    for (index, ch) in channels.iter().enumerate() {
        let at = FIRST_CHANNEL_AT + index * CHANNEL_BYTES;
        let prev = if index == 0 { 0 } else { at - CHANNEL_BYTES };
        let next = if index + 1 == channels.len() {
            0
        } else {
            at + CHANNEL_BYTES
        };
        let (kind, size) = ch.sample_type.fields();
        put_u32(&mut out, at + channel::PREV, prev as u32);
        put_u32(&mut out, at + channel::NEXT, next as u32);
        put_u32(&mut out, at + channel::DATA_PTR, data_ptr as u32);
        put_u32(&mut out, at + channel::COUNT, ch.values.len() as u32);
        put_u16(&mut out, at + channel::COUNTER, 0x2ee1 + index as u16);
        put_u16(&mut out, at + channel::KIND, kind);
        put_u16(&mut out, at + channel::SIZE, size);
        put_u16(&mut out, at + channel::RATE_HZ, ch.rate_hz);
        put_u16(&mut out, at + channel::SHIFT, ch.shift as u16);
        put_u16(&mut out, at + channel::MULTIPLIER, ch.multiplier as u16);
        put_u16(&mut out, at + channel::SCALE, ch.scale as u16);
        put_u16(&mut out, at + channel::DECIMALS, ch.decimals as u16);
        put_text(&mut out, at + channel::NAME, 32, &ch.name);
        put_text(&mut out, at + channel::SHORT_NAME, 8, &ch.short_name);
        put_text(&mut out, at + channel::UNIT, 12, &ch.unit);
        data_ptr += ch.values.len() * ch.sample_type.bytes();
    }
    for ch in channels {
        ch.encode(&mut out);
    }
    out
}

fn put_u16(out: &mut [u8], at: usize, value: u16) {
    out[at..at + 2].copy_from_slice(&value.to_le_bytes());
}

fn put_u32(out: &mut [u8], at: usize, value: u32) {
    out[at..at + 4].copy_from_slice(&value.to_le_bytes());
}

/// Text in a fixed field, NUL-terminated (cut to `width - 1` bytes).
fn put_text(out: &mut [u8], at: usize, width: usize, text: &str) {
    let bytes = text.as_bytes();
    let n = bytes.len().min(width - 1);
    out[at..at + n].copy_from_slice(&bytes[..n]);
}

/// An `.ldx` with these beacon times (ns on the log's clock) and details.
pub fn write_ldx(beacons_ns: &[i64], details: &[(&str, &str)]) -> String {
    let mut out = String::from("<?xml version=\"1.0\"?>\n<LDXFile Locale=\"C\" DefaultLocale=\"C\" Version=\"1.6\">\n <Layers>\n  <Layer>\n   <MarkerBlock>\n    <MarkerGroup Name=\"Beacons\" Index=\"3\">\n");
    for (i, ns) in beacons_ns.iter().enumerate() {
        out += &format!(
            "     <Marker Version=\"100\" ClassName=\"BCN\" Name=\"Manual.{}\" Flags=\"77\" Time=\"{}\"/>\n",
            i + 1,
            *ns as f64 / 1000.0
        );
    }
    out += "    </MarkerGroup>\n   </MarkerBlock>\n  </Layer>\n  <Details>\n";
    for (id, value) in details {
        out += &format!("   <String Id=\"{id}\" Value=\"{value}\"/>\n");
    }
    out += "  </Details>\n </Layers>\n</LDXFile>\n";
    out
}
