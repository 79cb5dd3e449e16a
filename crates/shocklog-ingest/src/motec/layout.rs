//! The byte layout of a MoTeC `.ld` file, as the public readers describe it: where each
//! header and channel field sits, shared by the reader and the writer so both use one
//! table of offsets. All numbers are little-endian.

/// The `.ld` marker at offset 0.
pub const LD_MARKER: u32 = 0x40;
/// Bytes of the file header.
pub const HEADER_BYTES: usize = 1762;
/// Bytes of a channel's metadata block.
pub const CHANNEL_BYTES: usize = 124;
/// Bytes of the event block (name, session, long comment, venue pointer).
pub const EVENT_BYTES: usize = 1154;
/// Bytes of the venue block (name, vehicle pointer).
pub const VENUE_BYTES: usize = 1100;
/// Bytes of the vehicle block (id, weight, type, comment).
pub const VEHICLE_BYTES: usize = 260;

/// Header field offsets.
pub mod header {
    /// u32: first channel's metadata block.
    pub const META_PTR: usize = 8;
    /// u32: first channel's data.
    pub const DATA_PTR: usize = 12;
    /// u32: the event block.
    pub const EVENT_PTR: usize = 36;
    /// u32: device serial number.
    pub const DEVICE_SERIAL: usize = 70;
    /// 8 bytes: device type (`ADL`).
    pub const DEVICE_TYPE: usize = 74;
    /// u16: device version.
    pub const DEVICE_VERSION: usize = 82;
    /// u32: channels in the file.
    pub const CHANNEL_COUNT: usize = 86;
    /// 16 bytes: `dd/mm/yyyy`.
    pub const DATE: usize = 94;
    /// 16 bytes: `hh:mm:ss`.
    pub const TIME: usize = 126;
    /// 64 bytes each.
    pub const DRIVER: usize = 158;
    /// 64 bytes.
    pub const VEHICLE: usize = 222;
    /// 64 bytes.
    pub const VENUE: usize = 350;
    /// 64 bytes: the session, where the event block has none.
    pub const SESSION: usize = 1508;
    /// 64 bytes.
    pub const SHORT_COMMENT: usize = 1572;
}

/// Channel metadata field offsets (within its block).
pub mod channel {
    /// u32: previous block (0 for the first).
    pub const PREV: usize = 0;
    /// u32: next block (0 for the last).
    pub const NEXT: usize = 4;
    /// u32: the samples.
    pub const DATA_PTR: usize = 8;
    /// u32: sample count.
    pub const COUNT: usize = 12;
    /// u16: a counter loggers number channels with (not used).
    pub const COUNTER: usize = 16;
    /// u16: data type (0, 3, 5 integer; 7 float).
    pub const KIND: usize = 18;
    /// u16: bytes per sample.
    pub const SIZE: usize = 20;
    /// u16: sample rate, Hz.
    pub const RATE_HZ: usize = 22;
    /// i16 each: the scaling.
    pub const SHIFT: usize = 24;
    /// i16.
    pub const MULTIPLIER: usize = 26;
    /// i16.
    pub const SCALE: usize = 28;
    /// i16.
    pub const DECIMALS: usize = 30;
    /// 32 bytes.
    pub const NAME: usize = 32;
    /// 8 bytes.
    pub const SHORT_NAME: usize = 64;
    /// 12 bytes.
    pub const UNIT: usize = 72;
}

/// Event block: name (64), session (64), comment (1024), then the u16 venue pointer.
pub mod event {
    /// 64 bytes.
    pub const NAME: usize = 0;
    /// 64 bytes.
    pub const SESSION: usize = 64;
    /// 1024 bytes.
    pub const COMMENT: usize = 128;
    /// u16.
    pub const VENUE_PTR: usize = 1152;
}

/// Venue block: name (64), then the u16 vehicle pointer at 1098.
pub mod venue {
    /// 64 bytes.
    pub const NAME: usize = 0;
    /// u16.
    pub const VEHICLE_PTR: usize = 1098;
}

/// Vehicle block: id (64), weight u32 at 192, type (32) at 196, comment (32) at 228.
pub mod vehicle {
    /// 64 bytes.
    pub const ID: usize = 0;
    /// 32 bytes.
    pub const KIND: usize = 196;
}

/// A sample's storage type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SampleType {
    /// Two's complement 16-bit integer.
    Int16,
    /// Two's complement 32-bit integer.
    Int32,
    /// IEEE 754 half precision.
    Float16,
    /// IEEE 754 single precision.
    Float32,
    /// IEEE 754 double precision.
    Float64,
}

impl SampleType {
    /// The type a channel's (kind, size) fields name: kinds 0, 3 and 5 are integers,
    /// 7 (and 8, in one public writer, for doubles) floats.
    pub fn from_fields(kind: u16, size: u16) -> Option<SampleType> {
        match (kind, size) {
            (0 | 3 | 5, 2) => Some(SampleType::Int16),
            (0 | 3 | 5, 4) => Some(SampleType::Int32),
            (7, 2) => Some(SampleType::Float16),
            (7, 4) => Some(SampleType::Float32),
            (7 | 8, 8) => Some(SampleType::Float64),
            _ => None,
        }
    }

    /// The (kind, size) fields a writer gives it.
    pub fn fields(self) -> (u16, u16) {
        match self {
            SampleType::Int16 => (3, 2),
            SampleType::Int32 => (3, 4),
            SampleType::Float16 => (7, 2),
            SampleType::Float32 => (7, 4),
            SampleType::Float64 => (7, 8),
        }
    }

    /// Its name: `int16`, `float32`, ...
    pub fn as_str(self) -> &'static str {
        match self {
            SampleType::Int16 => "int16",
            SampleType::Int32 => "int32",
            SampleType::Float16 => "float16",
            SampleType::Float32 => "float32",
            SampleType::Float64 => "float64",
        }
    }

    /// Bytes per sample.
    pub fn bytes(self) -> usize {
        self.fields().1 as usize
    }
}

/// IEEE 754 half precision to f64 (subnormals, infinities and NaN included).
pub fn f16_to_f64(bits: u16) -> f64 {
    let sign = if bits & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exponent = i32::from((bits >> 10) & 0x1f);
    let mantissa = f64::from(bits & 0x3ff);
    sign * match exponent {
        0 => mantissa * (2f64).powi(-24),
        0x1f if mantissa == 0.0 => f64::INFINITY,
        0x1f => f64::NAN,
        _ => (1.0 + mantissa / 1024.0) * (2f64).powi(exponent - 15),
    }
}

/// The nearest half-precision value to `value` (round to nearest even; the writer's
/// inverse of [`f16_to_f64`]).
pub fn f64_to_f16(value: f64) -> u16 {
    let sign: u16 = if value.is_sign_negative() { 0x8000 } else { 0 };
    let magnitude = value.abs();
    if magnitude.is_nan() {
        return 0x7e00;
    }
    if magnitude >= 65520.0 {
        return sign | 0x7c00;
    }
    if magnitude < (2f64).powi(-14) {
        // Subnormal: multiples of 2^-24.
        return sign | (magnitude * (2f64).powi(24)).round_ties_even() as u16;
    }
    let exponent = magnitude.log2().floor() as i32;
    let mut mantissa = ((magnitude / (2f64).powi(exponent) - 1.0) * 1024.0).round_ties_even();
    let mut biased = exponent + 15;
    if mantissa >= 1024.0 {
        mantissa = 0.0;
        biased += 1;
    }
    sign | ((biased as u16) << 10) | mantissa as u16
}

/// A little-endian u16 at `at`, `None` past the end.
pub fn u16_at(bytes: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(
        bytes.get(at..at.checked_add(2)?)?.try_into().ok()?,
    ))
}

/// A little-endian i16 at `at`.
pub fn i16_at(bytes: &[u8], at: usize) -> Option<i16> {
    u16_at(bytes, at).map(|v| v as i16)
}

/// A little-endian u32 at `at`.
pub fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(
        bytes.get(at..at.checked_add(4)?)?.try_into().ok()?,
    ))
}

/// A fixed-width text field: up to the first NUL, trimmed; bytes that are not UTF-8
/// become U+FFFD (loggers write ASCII or Latin-1).
pub fn text_at(bytes: &[u8], at: usize, width: usize) -> String {
    let Some(field) = at.checked_add(width).and_then(|end| bytes.get(at..end)) else {
        return String::new();
    };
    let end = field.iter().position(|&b| b == 0).unwrap_or(field.len());
    String::from_utf8_lossy(&field[..end]).trim().to_string()
}
