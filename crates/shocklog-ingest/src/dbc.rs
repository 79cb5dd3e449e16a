//! DBC decoding at runtime: the file is parsed with `can-dbc`, then every message is
//! compiled once into a decode plan (byte range, shift, mask, sign, float kind, scale,
//! multiplexing condition), so decoding a frame is a table lookup and a few shifts.
//!
//! Covered: Intel and Motorola byte order (Motorola start bits in the DBC's sawtooth
//! numbering), signed values, IEEE float32/float64 (`SIG_VALTYPE_`), factor and offset,
//! value tables (kept as labels), simple and extended multiplexing (`SG_MUL_VAL_`), the
//! extended-ID flag (bit 31) of `BO_` IDs, CAN FD lengths, cp1252 files. A frame shorter
//! than a signal skips that signal (counted by the caller).

use super::frame::frame_key;
use can_dbc::{ByteOrder, MessageId, MultiplexIndicator, SignalExtendedValueType, ValueType};
use std::collections::HashMap;
use std::path::Path;

/// DBC files larger than this are refused (a real one is well under a megabyte).
const MAX_DBC_BYTES: u64 = 64 * 1024 * 1024;

#[derive(Debug, thiserror::Error)]
pub enum DbcError {
    #[error("cannot read DBC `{path}`")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("DBC `{path}` is {size} bytes; the limit is {MAX_DBC_BYTES}")]
    TooLarge { path: String, size: u64 },
    #[error("DBC `{origin}`{}: syntax error: {message}", line_suffix(*line))]
    Syntax {
        origin: String,
        line: Option<usize>,
        message: String,
    },
    #[error("DBC `{origin}`{}: message `{message}` signal `{signal}`: {problem}", line_suffix(*line))]
    Signal {
        origin: String,
        line: Option<usize>,
        message: String,
        signal: String,
        problem: String,
    },
}

fn line_suffix(line: Option<usize>) -> String {
    line.map(|l| format!(" line {l}")).unwrap_or_default()
}

/// What a decoded signal is.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalInfo {
    /// `MESSAGE.SIGNAL`.
    pub name: String,
    pub message: String,
    pub signal: String,
    pub unit: String,
    /// The message key: ID with bit 31 set for extended IDs.
    pub key: u32,
    /// Value table (raw value -> label).
    pub labels: Vec<(i64, String)>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ValueKind {
    Unsigned,
    Signed,
    Float32,
    Float64,
}

#[derive(Clone, Debug)]
struct SignalPlan {
    /// Index into `Dbc::signals`.
    index: usize,
    first_byte: usize,
    byte_count: usize,
    big_endian: bool,
    shift: u32,
    mask: u64,
    bits: u32,
    kind: ValueKind,
    factor: f64,
    offset: f64,
    /// Slot where this signal's raw value is kept when it is a multiplexor.
    switch_slot: Option<usize>,
    /// Active only when the switch in `slot` has a raw value in one of `ranges`.
    condition: Option<(usize, Vec<(u64, u64)>)>,
}

impl SignalPlan {
    /// The raw bits, or `None` when the frame is too short for the signal.
    #[inline]
    fn raw(&self, data: &[u8]) -> Option<u64> {
        let bytes = data.get(self.first_byte..self.first_byte + self.byte_count)?;
        let mut value: u128 = 0;
        if self.big_endian {
            for &b in bytes {
                value = value << 8 | u128::from(b);
            }
        } else {
            for &b in bytes.iter().rev() {
                value = value << 8 | u128::from(b);
            }
        }
        Some((value >> self.shift) as u64 & self.mask)
    }

    #[inline]
    fn physical(&self, raw: u64) -> f64 {
        let number = match self.kind {
            ValueKind::Unsigned => raw as f64,
            ValueKind::Signed => {
                // Sign-extend from `bits` by shifting up and arithmetically back.
                let unused = 64 - self.bits;
                (((raw << unused) as i64) >> unused) as f64
            }
            ValueKind::Float32 => f64::from(f32::from_bits(raw as u32)),
            ValueKind::Float64 => f64::from_bits(raw),
        };
        number * self.factor + self.offset
    }
}

#[derive(Clone, Debug)]
struct MessagePlan {
    /// Multiplexors first, so conditions can be tested as signals are decoded.
    signals: Vec<SignalPlan>,
    switch_count: usize,
}

/// A compiled DBC.
#[derive(Clone, Debug)]
pub struct Dbc {
    pub origin: String,
    pub signals: Vec<SignalInfo>,
    /// Message names by key.
    pub message_names: HashMap<u32, String>,
    plans: Vec<MessagePlan>,
    /// Plan index by standard ID (u32::MAX: none): a direct lookup on the hot path.
    standard: Vec<u32>,
    /// Plan index by extended key.
    extended: HashMap<u32, u32>,
    /// Signals to emit; all when empty.
    wanted: Vec<bool>,
}

/// Per decode call: how many signals a short frame could not give.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Decoded {
    pub skipped_short: u32,
}

impl Dbc {
    /// Reads a DBC file (UTF-8 or cp1252).
    pub fn load(path: &Path) -> Result<Dbc, DbcError> {
        let shown = path.display().to_string();
        let read_error = |source| DbcError::Read {
            path: shown.clone(),
            source,
        };
        let size = std::fs::metadata(path).map_err(read_error)?.len();
        if size > MAX_DBC_BYTES {
            return Err(DbcError::TooLarge { path: shown, size });
        }
        let bytes = std::fs::read(path).map_err(read_error)?;
        Dbc::from_bytes(&bytes, &shown)
    }

    /// Parses and compiles DBC bytes; `origin` names them in errors.
    pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Dbc, DbcError> {
        let text = match std::str::from_utf8(bytes) {
            Ok(text) => std::borrow::Cow::Borrowed(text),
            Err(_) => can_dbc::decode_cp1252(bytes).ok_or_else(|| DbcError::Syntax {
                origin: origin.to_owned(),
                line: None,
                message: "neither UTF-8 nor cp1252 text".into(),
            })?,
        };
        let parsed = can_dbc::Dbc::try_from(text.as_ref()).map_err(|error| {
            let message = error.to_string();
            DbcError::Syntax {
                origin: origin.to_owned(),
                line: pest_line(&message),
                message: message
                    .replace('\n', " ")
                    .split_whitespace()
                    .collect::<Vec<_>>()
                    .join(" "),
            }
        })?;
        Compiler {
            origin,
            lines: signal_lines(&text),
        }
        .compile(&parsed)
    }

    /// Restricts decoding to the named signals (`MESSAGE.SIGNAL`); unknown names are
    /// returned so the caller can report them with the closest known ones.
    pub fn select(&mut self, names: &[String]) -> Vec<String> {
        let mut unknown = Vec::new();
        self.wanted = vec![false; self.signals.len()];
        for name in names {
            match self.signals.iter().position(|s| &s.name == name) {
                Some(i) => self.wanted[i] = true,
                None => unknown.push(name.clone()),
            }
        }
        unknown
    }

    #[inline]
    fn plan(&self, key: u32) -> Option<&MessagePlan> {
        let index = if key < 0x800 {
            self.standard[key as usize]
        } else {
            *self.extended.get(&key)?
        };
        self.plans.get(index as usize)
    }

    pub fn knows(&self, key: u32) -> bool {
        self.plan(key).is_some()
    }

    /// Decodes one frame's data; `emit(signal_index, value)` for each active signal.
    /// Returns `None` when the DBC has no message with this key.
    #[inline]
    pub fn decode(
        &self,
        key: u32,
        data: &[u8],
        mut emit: impl FnMut(usize, f64),
    ) -> Option<Decoded> {
        let plan = self.plan(key)?;
        let mut result = Decoded::default();
        // Raw values of multiplexors; u64::MAX marks an inactive or unreadable switch.
        let mut switches = [u64::MAX; 16];
        let mut overflow: Vec<u64> = Vec::new();
        if plan.switch_count > switches.len() {
            overflow = vec![u64::MAX; plan.switch_count];
        }
        for signal in &plan.signals {
            if let Some((slot, ranges)) = &signal.condition {
                let value = if overflow.is_empty() {
                    switches[*slot]
                } else {
                    overflow[*slot]
                };
                if value == u64::MAX || !ranges.iter().any(|&(lo, hi)| (lo..=hi).contains(&value)) {
                    continue;
                }
            }
            let wanted = self.wanted.is_empty() || self.wanted[signal.index];
            if !wanted && signal.switch_slot.is_none() {
                continue;
            }
            let Some(raw) = signal.raw(data) else {
                result.skipped_short += 1;
                continue;
            };
            if let Some(slot) = signal.switch_slot {
                if overflow.is_empty() {
                    switches[slot] = raw;
                } else {
                    overflow[slot] = raw;
                }
            }
            if wanted {
                emit(signal.index, signal.physical(raw));
            }
        }
        Some(result)
    }
}

/// The line number in a pest error's ` --> L:C` marker.
fn pest_line(message: &str) -> Option<usize> {
    let after = &message[message.find("--> ")? + 4..];
    after.split(':').next()?.trim().parse().ok()
}

/// Line numbers of `SG_` definitions by (message key, signal name), from the text.
fn signal_lines(text: &str) -> HashMap<(u32, String), usize> {
    let mut lines = HashMap::new();
    let mut current: Option<u32> = None;
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        let mut words = trimmed.split_whitespace();
        match words.next() {
            Some("BO_") => current = words.next().and_then(|id| id.parse::<u32>().ok()),
            Some("SG_") => {
                if let (Some(key), Some(name)) = (current, words.next()) {
                    lines.insert((key, name.to_owned()), i + 1);
                }
            }
            Some(_) => {}
            None => current = None,
        }
    }
    lines
}

fn message_key(id: MessageId) -> u32 {
    match id {
        MessageId::Standard(id) => frame_key(u32::from(id), false),
        MessageId::Extended(id) => frame_key(id, true),
    }
}

struct Compiler<'a> {
    origin: &'a str,
    lines: HashMap<(u32, String), usize>,
}

impl Compiler<'_> {
    fn signal_error(&self, key: u32, message: &str, signal: &str, problem: String) -> DbcError {
        DbcError::Signal {
            origin: self.origin.to_owned(),
            line: self.lines.get(&(key, signal.to_owned())).copied(),
            message: message.to_owned(),
            signal: signal.to_owned(),
            problem,
        }
    }

    fn compile(&self, dbc: &can_dbc::Dbc) -> Result<Dbc, DbcError> {
        let mut result = Dbc {
            origin: self.origin.to_owned(),
            signals: Vec::new(),
            message_names: HashMap::new(),
            plans: Vec::new(),
            standard: vec![u32::MAX; 0x800],
            extended: HashMap::new(),
            wanted: Vec::new(),
        };
        for message in &dbc.messages {
            if message.name == "VECTOR__INDEPENDENT_SIG_MSG" {
                continue;
            }
            let key = message_key(message.id);
            // The DBC writes extended IDs with bit 31; text lookups key on that number.
            let text_key = message.id.raw();
            let plan = self.message(dbc, message, key, text_key, &mut result.signals)?;
            result.message_names.insert(key, message.name.clone());
            let index = result.plans.len() as u32;
            result.plans.push(plan);
            if key < 0x800 {
                result.standard[key as usize] = index;
            } else {
                result.extended.insert(key, index);
            }
        }
        Ok(result)
    }

    fn message(
        &self,
        dbc: &can_dbc::Dbc,
        message: &can_dbc::Message,
        key: u32,
        text_key: u32,
        infos: &mut Vec<SignalInfo>,
    ) -> Result<MessagePlan, DbcError> {
        let size = usize::try_from(message.size).unwrap_or(usize::MAX).min(64);
        let error = |signal: &str, problem: String| {
            self.signal_error(text_key, &message.name, signal, problem)
        };
        let plain_switches: Vec<&str> = message
            .signals
            .iter()
            .filter(|s| {
                matches!(
                    s.multiplexer_indicator,
                    MultiplexIndicator::Multiplexor
                        | MultiplexIndicator::MultiplexorAndMultiplexedSignal(_)
                )
            })
            .map(|s| s.name.as_str())
            .collect();
        let switch_slot: HashMap<&str, usize> = plain_switches
            .iter()
            .enumerate()
            .map(|(i, name)| (*name, i))
            .collect();
        let mut plans = Vec::new();
        let mut bit_sets = Vec::new();
        for signal in &message.signals {
            let extended: Vec<&can_dbc::ExtendedMultiplex> = dbc
                .extended_multiplex
                .iter()
                .filter(|x| x.message_id == message.id && x.signal_name == signal.name)
                .collect();
            let condition = match (signal.multiplexer_indicator, extended.as_slice()) {
                (MultiplexIndicator::Plain | MultiplexIndicator::Multiplexor, []) => None,
                (_, [x, ..]) => {
                    let slot = *switch_slot.get(x.multiplexor_signal_name.as_str()).ok_or_else(|| {
                        error(&signal.name, format!("SG_MUL_VAL_ names `{}`, which is not a multiplexor of this message", x.multiplexor_signal_name))
                    })?;
                    let ranges = extended
                        .iter()
                        .flat_map(|x| x.mappings.iter().map(|m| (m.min_value, m.max_value)))
                        .collect();
                    Some((slot, ranges))
                }
                (
                    MultiplexIndicator::MultiplexedSignal(value)
                    | MultiplexIndicator::MultiplexorAndMultiplexedSignal(value),
                    [],
                ) => {
                    // Simple multiplexing: the message's one plain multiplexor.
                    let parents: Vec<&str> = message
                        .signals
                        .iter()
                        .filter(|s| s.multiplexer_indicator == MultiplexIndicator::Multiplexor)
                        .map(|s| s.name.as_str())
                        .collect();
                    let [parent] = parents.as_slice() else {
                        return Err(error(
                            &signal.name,
                            format!("multiplexed signal needs exactly one multiplexor `M` in its message; found {}", parents.len()),
                        ));
                    };
                    Some((switch_slot[parent], vec![(value, value)]))
                }
            };
            let kind = match dbc.extended_value_type_for_signal(message.id, &signal.name) {
                Some(SignalExtendedValueType::IEEEfloat32Bit) => ValueKind::Float32,
                Some(SignalExtendedValueType::IEEEdouble64bit) => ValueKind::Float64,
                _ if signal.value_type == ValueType::Signed => ValueKind::Signed,
                _ => ValueKind::Unsigned,
            };
            let bits = u32::try_from(signal.size).unwrap_or(u32::MAX);
            let expected_bits = match kind {
                ValueKind::Float32 => Some(32),
                ValueKind::Float64 => Some(64),
                _ => None,
            };
            if bits == 0 || bits > 64 || expected_bits.is_some_and(|b| b != bits) {
                return Err(error(
                    &signal.name,
                    format!(
                        "length {bits} bits: expected 1-64{}",
                        expected_bits
                            .map(|b| format!(" ({b} for this float type)"))
                            .unwrap_or_default()
                    ),
                ));
            }
            let start = u32::try_from(signal.start_bit).unwrap_or(u32::MAX);
            let big_endian = signal.byte_order == ByteOrder::BigEndian;
            // Linear bit positions of the signal's bits (LSB-first for Intel,
            // MSB-first stream for Motorola).
            let (first_bit, last_bit) = if big_endian {
                let msb = (start / 8) * 8 + (7 - start % 8);
                (msb, msb.saturating_add(bits - 1))
            } else {
                (start, start.saturating_add(bits - 1))
            };
            let frame_bits = (size * 8) as u32;
            if last_bit >= frame_bits || start >= 512 {
                return Err(error(
                    &signal.name,
                    format!("start bit {start}, length {bits}: lies outside the {size}-byte frame"),
                ));
            }
            let first_byte = (first_bit / 8) as usize;
            let last_byte = (last_bit / 8) as usize;
            let byte_count = last_byte - first_byte + 1;
            let shift = if big_endian {
                (byte_count as u32) * 8 - 1 - (last_bit - first_byte as u32 * 8)
            } else {
                start % 8
            };
            let mask = if bits == 64 {
                u64::MAX
            } else {
                (1u64 << bits) - 1
            };
            // Bits used, in the byte-address space, for the overlap check.
            let mut set = [0u64; 8];
            for linear in first_bit..=last_bit {
                let byte = linear / 8;
                let bit = if big_endian {
                    7 - linear % 8
                } else {
                    linear % 8
                };
                let address = byte * 8 + bit;
                set[(address / 64) as usize] |= 1 << (address % 64);
            }
            bit_sets.push((signal.name.as_str(), set, condition.clone()));
            let index = infos.len();
            infos.push(SignalInfo {
                name: format!("{}.{}", message.name, signal.name),
                message: message.name.clone(),
                signal: signal.name.clone(),
                unit: signal.unit.clone(),
                key,
                labels: dbc
                    .value_descriptions_for_signal(message.id, &signal.name)
                    .map(|values| {
                        values
                            .iter()
                            .map(|v| (v.id, v.description.clone()))
                            .collect()
                    })
                    .unwrap_or_default(),
            });
            plans.push(SignalPlan {
                index,
                first_byte,
                byte_count,
                big_endian,
                shift,
                mask,
                bits,
                kind,
                factor: signal.factor,
                offset: signal.offset,
                switch_slot: switch_slot.get(signal.name.as_str()).copied(),
                condition,
            });
        }
        check_overlaps(&bit_sets).map_err(|(a, b)| error(a, format!("overlaps signal `{b}`")))?;
        // Multiplexors before the signals they select; deeper switches after their parents.
        let depth = |plan: &SignalPlan| -> usize {
            let mut depth = 0;
            let mut condition = plan.condition.as_ref();
            while let Some((slot, _)) = condition {
                depth += 1;
                if depth > plans.len() {
                    break;
                }
                condition = plans
                    .iter()
                    .find(|p| p.switch_slot == Some(*slot))
                    .and_then(|p| p.condition.as_ref());
            }
            depth * 2 + usize::from(plan.switch_slot.is_none())
        };
        let mut ordered: Vec<(usize, SignalPlan)> =
            plans.iter().map(|p| (depth(p), p.clone())).collect();
        ordered.sort_by_key(|(d, p)| (*d, p.index));
        Ok(MessagePlan {
            signals: ordered.into_iter().map(|(_, p)| p).collect(),
            switch_count: switch_slot.len(),
        })
    }
}

type Condition = Option<(usize, Vec<(u64, u64)>)>;

/// Two signals may share bits only when they can never be active in the same frame:
/// selected by the same multiplexor with disjoint values.
fn check_overlaps<'a>(sets: &[(&'a str, [u64; 8], Condition)]) -> Result<(), (&'a str, &'a str)> {
    for (i, (name_a, bits_a, cond_a)) in sets.iter().enumerate() {
        for (name_b, bits_b, cond_b) in &sets[..i] {
            if !bits_a.iter().zip(bits_b).any(|(a, b)| a & b != 0) {
                continue;
            }
            let exclusive = match (cond_a, cond_b) {
                (Some((slot_a, ranges_a)), Some((slot_b, ranges_b))) if slot_a == slot_b => {
                    !ranges_a.iter().any(|&(lo_a, hi_a)| {
                        ranges_b
                            .iter()
                            .any(|&(lo_b, hi_b)| lo_a <= hi_b && lo_b <= hi_a)
                    })
                }
                _ => false,
            };
            if !exclusive {
                return Err((name_a, name_b));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "VERSION \"\"\n\nNS_ :\n\nBS_:\n\nBU_: ECU\n\n";

    fn dbc(body: &str) -> Dbc {
        Dbc::from_bytes(format!("{HEADER}{body}").as_bytes(), "test.dbc").unwrap()
    }

    fn decode_all(dbc: &Dbc, key: u32, data: &[u8]) -> Vec<(String, f64)> {
        let mut values = Vec::new();
        dbc.decode(key, data, |i, v| {
            values.push((dbc.signals[i].signal.clone(), v))
        })
        .unwrap();
        values
    }

    fn value(dbc: &Dbc, key: u32, data: &[u8], name: &str) -> Option<f64> {
        decode_all(dbc, key, data)
            .into_iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v)
    }

    #[test]
    fn intel_unsigned_and_signed_with_scale_and_offset() {
        let d = dbc("BO_ 256 POTS: 8 ECU\n \
             SG_ FL : 0|16@1+ (0.01,0) [0|655.35] \"mm\" ECU\n \
             SG_ T : 16|12@1- (0.5,-10) [-1034|1013.5] \"degC\" ECU\n \
             SG_ B : 28|4@1+ (1,0) [0|15] \"\" ECU\n");
        // FL = 0x1234 = 4660 -> 46.60 mm; T raw 12 bits at 16: bytes 2..3 low nibble:
        // data[2] = 0xFF, data[3] = 0x8F -> raw = 0xFFF (12 bits) = -1 -> -10.5; B = 0x8.
        let data = [0x34, 0x12, 0xFF, 0x8F, 0, 0, 0, 0];
        assert!((value(&d, 256, &data, "FL").unwrap() - 46.60).abs() < 1e-9);
        assert_eq!(value(&d, 256, &data, "T"), Some(-10.5));
        assert_eq!(value(&d, 256, &data, "B"), Some(8.0));
        assert_eq!(d.signals[0].name, "POTS.FL");
        assert_eq!(d.signals[0].unit, "mm");
    }

    #[test]
    fn motorola_signals_use_the_sawtooth_start_bit() {
        // Big-endian 16-bit signal with MSB at bit 7 (start bit 7) spans bytes 0..1:
        // raw = 0x1234. A 12-bit one with MSB at bit 23 (byte 2, bit 7) spans byte 2 and
        // the high nibble of byte 3: raw = 0xABC.
        let d = dbc("BO_ 512 IMU: 8 ECU\n \
             SG_ YAW : 7|16@0- (0.01,0) [-327.68|327.67] \"deg/s\" ECU\n \
             SG_ X : 23|12@0+ (1,0) [0|4095] \"\" ECU\n \
             SG_ N : 35|3@0+ (1,0) [0|7] \"\" ECU\n");
        let data = [0x12, 0x34, 0xAB, 0xC0, 0b0000_1010, 0, 0, 0];
        assert!((value(&d, 512, &data, "YAW").unwrap() - 46.60).abs() < 1e-9);
        assert_eq!(value(&d, 512, &data, "X"), Some(f64::from(0xABC)));
        // N: MSB at byte 4 bit 3, 3 bits: bits 3,2,1 of 0b1010 -> 0b101 = 5.
        assert_eq!(value(&d, 512, &data, "N"), Some(5.0));
        // Negative big-endian: 0xFF38 = -200 -> -2.00 deg/s.
        assert!(
            (value(&d, 512, &[0xFF, 0x38, 0, 0, 0, 0, 0, 0], "YAW").unwrap() + 2.0).abs() < 1e-9
        );
    }

    #[test]
    fn a_63_bit_signed_signal_sign_extends_without_overflow() {
        // Regression: `raw - (1 << 63)` overflowed for 63-bit signals.
        let d = dbc("BO_ 256 W: 8 ECU\n SG_ A : 0|63@1- (1,0) [0|0] \"\" ECU\n");
        assert_eq!(value(&d, 256, &[0xFF; 8], "A"), Some(-1.0));
        assert_eq!(value(&d, 256, &[1, 0, 0, 0, 0, 0, 0, 0], "A"), Some(1.0));
    }

    #[test]
    fn floats_from_sig_valtype() {
        let d = dbc("BO_ 768 F: 12 ECU\n \
             SG_ A : 0|32@1- (1,0) [0|0] \"\" ECU\n \
             SG_ B : 32|64@1- (2,1) [0|0] \"\" ECU\n\n\
             SIG_VALTYPE_ 768 A : 1;\n\
             SIG_VALTYPE_ 768 B : 2;\n");
        let mut data = [0u8; 12];
        data[..4].copy_from_slice(&1.5f32.to_le_bytes());
        data[4..].copy_from_slice(&(-0.25f64).to_le_bytes());
        assert_eq!(value(&d, 768, &data, "A"), Some(1.5));
        assert_eq!(value(&d, 768, &data, "B"), Some(0.5), "-0.25 * 2 + 1");
    }

    #[test]
    fn simple_multiplexing_decodes_only_the_selected_signals() {
        let d = dbc("BO_ 100 MUX: 8 ECU\n \
             SG_ SEL M : 0|8@1+ (1,0) [0|255] \"\" ECU\n \
             SG_ A m0 : 8|16@1+ (1,0) [0|0] \"\" ECU\n \
             SG_ B m1 : 8|16@1+ (1,0) [0|0] \"\" ECU\n \
             SG_ C : 24|8@1+ (1,0) [0|0] \"\" ECU\n");
        let names = |data: &[u8]| {
            decode_all(&d, 100, data)
                .into_iter()
                .map(|(n, _)| n)
                .collect::<Vec<_>>()
        };
        assert_eq!(names(&[0, 5, 0, 7, 0, 0, 0, 0]), ["SEL", "C", "A"]);
        assert_eq!(names(&[1, 5, 0, 7, 0, 0, 0, 0]), ["SEL", "C", "B"]);
        assert_eq!(names(&[2, 5, 0, 7, 0, 0, 0, 0]), ["SEL", "C"]);
    }

    #[test]
    fn extended_multiplexing_uses_sg_mul_val_ranges() {
        let d = dbc("BO_ 101 XMUX: 8 ECU\n \
             SG_ S1 M : 0|8@1+ (1,0) [0|0] \"\" ECU\n \
             SG_ S2 m1M : 8|8@1+ (1,0) [0|0] \"\" ECU\n \
             SG_ V m2 : 16|8@1+ (1,0) [0|0] \"\" ECU\n\n\
             SG_MUL_VAL_ 101 S2 S1 1-1;\n\
             SG_MUL_VAL_ 101 V S2 2-4, 9-9;\n");
        assert_eq!(value(&d, 101, &[1, 3, 42, 0, 0, 0, 0, 0], "V"), Some(42.0));
        assert_eq!(value(&d, 101, &[1, 9, 42, 0, 0, 0, 0, 0], "V"), Some(42.0));
        assert_eq!(
            value(&d, 101, &[1, 5, 42, 0, 0, 0, 0, 0], "V"),
            None,
            "5 is outside 2-4, 9"
        );
        assert_eq!(
            value(&d, 101, &[0, 3, 42, 0, 0, 0, 0, 0], "V"),
            None,
            "S2 inactive when S1 != 1"
        );
        assert_eq!(value(&d, 101, &[0, 3, 42, 0, 0, 0, 0, 0], "S2"), None);
    }

    #[test]
    fn extended_ids_carry_bit_31_in_bo() {
        let d = dbc("BO_ 2566844926 EXT: 8 ECU\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" ECU\n");
        let key = frame_key(0x18FE_F1FE, true);
        assert!(d.knows(key));
        assert!(!d.knows(0x18FE_F1FE));
        assert_eq!(value(&d, key, &[7, 0, 0, 0, 0, 0, 0, 0], "A"), Some(7.0));
    }

    #[test]
    fn short_frames_skip_the_signals_they_cannot_hold() {
        let d = dbc("BO_ 256 P: 8 ECU\n SG_ A : 0|16@1+ (1,0) [0|0] \"\" ECU\n SG_ B : 48|16@1+ (1,0) [0|0] \"\" ECU\n");
        let mut got = Vec::new();
        let result = d
            .decode(256, &[1, 0, 0, 0], |i, v| got.push((i, v)))
            .unwrap();
        assert_eq!(got, vec![(0, 1.0)]);
        assert_eq!(result.skipped_short, 1);
    }

    #[test]
    fn value_tables_are_kept_as_labels() {
        let d = dbc(
            "BO_ 256 P: 8 ECU\n SG_ MODE : 0|2@1+ (1,0) [0|3] \"\" ECU\n\n\
             VAL_ 256 MODE 0 \"off\" 1 \"heave\" 2 \"roll\" ;\n",
        );
        assert_eq!(
            d.signals[0].labels,
            vec![(0, "off".into()), (1, "heave".into()), (2, "roll".into())]
        );
    }

    #[test]
    fn can_fd_messages_decode_beyond_eight_bytes() {
        let d = dbc("BO_ 300 FD: 64 ECU\n SG_ LAST : 496|16@1+ (1,0) [0|0] \"\" ECU\n");
        let mut data = [0u8; 64];
        data[62] = 0x34;
        data[63] = 0x12;
        assert_eq!(value(&d, 300, &data, "LAST"), Some(f64::from(0x1234)));
    }

    #[test]
    fn selection_limits_the_signals_emitted() {
        let mut d = dbc("BO_ 256 P: 8 ECU\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" ECU\n SG_ B : 8|8@1+ (1,0) [0|0] \"\" ECU\n");
        assert_eq!(
            d.select(&["P.B".into(), "P.Z".into()]),
            vec!["P.Z".to_string()]
        );
        assert_eq!(
            decode_all(&d, 256, &[1, 2, 0, 0, 0, 0, 0, 0]),
            vec![("B".to_string(), 2.0)]
        );
    }

    fn error(body: &str) -> String {
        Dbc::from_bytes(format!("{HEADER}{body}").as_bytes(), "bad.dbc")
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn overlapping_and_out_of_frame_signals_are_errors_with_lines() {
        let message = error("BO_ 256 P: 8 ECU\n SG_ A : 0|16@1+ (1,0) [0|0] \"\" ECU\n SG_ B : 8|8@1+ (1,0) [0|0] \"\" ECU\n");
        assert!(message.contains("line 11"), "{message}");
        assert!(message.contains("`B`: overlaps signal `A`"), "{message}");
        let message = error("BO_ 256 P: 2 ECU\n SG_ A : 8|16@1+ (1,0) [0|0] \"\" ECU\n");
        assert!(message.contains("outside the 2-byte frame"), "{message}");
        assert!(message.contains("line 10"), "{message}");
        let message = error("BO_ 256 P: 8 ECU\n SG_ A : 0|0@1+ (1,0) [0|0] \"\" ECU\n");
        assert!(message.contains("length 0"), "{message}");
    }

    #[test]
    fn syntax_errors_give_the_line() {
        let message =
            error("BO_ 256 P: 8 ECU\n SG_ A : 0|16@1+ (1,0) [0|0] \"\" ECU\nthis is not dbc\n");
        assert!(
            message.starts_with("DBC `bad.dbc` line 11: syntax error"),
            "{message}"
        );
    }

    #[test]
    fn cp1252_files_are_read() {
        let mut bytes =
            format!("{HEADER}BO_ 256 P: 8 ECU\n SG_ T : 0|8@1+ (1,0) [0|0] \"").into_bytes();
        bytes.push(0xB0); // degree sign in cp1252
        bytes.extend_from_slice(b"C\" ECU\n");
        let d = Dbc::from_bytes(&bytes, "cp.dbc").unwrap();
        assert_eq!(d.signals[0].unit, "\u{b0}C");
    }
}
