//! The parsed DBC file compiled into decode plans, each signal checked (length, place
//! in the frame, overlaps, multiplexing) with its line named when it is wrong.

use super::decode::{Dbc, MessagePlan, SignalInfo, SignalPlan, ValueKind};
use super::error::DbcError;
use crate::frame::frame_key;
use can_dbc::{ByteOrder, MessageId, MultiplexIndicator, SignalExtendedValueType, ValueType};
use std::collections::HashMap;

/// The line number in a pest error's ` --> L:C` marker.
pub(super) fn pest_line(message: &str) -> Option<usize> {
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

/// Compiles a parsed DBC; `text` is its source, for the lines of signals in errors.
pub(super) fn compile(dbc: &can_dbc::Dbc, origin: &str, text: &str) -> Result<Dbc, DbcError> {
    Compiler {
        origin,
        lines: signal_lines(text),
    }
    .compile(dbc)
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
