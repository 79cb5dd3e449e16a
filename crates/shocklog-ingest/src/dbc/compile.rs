//! The parsed DBC file compiled into decode plans, each signal checked (length, place
//! in the frame, overlaps, multiplexing) with its line named when it is wrong.

use super::decode::{Dbc, MessagePlan, SignalInfo, SignalPlan, ValueKind};
use super::error::DbcError;
use super::Parsed;
use crate::frame::frame_key;
use can_dbc::{ByteOrder, MessageId, MultiplexIndicator, SignalExtendedValueType, ValueType};
use std::collections::HashMap;

/// The line number in a pest error's ` --> L:C` marker.
pub(super) fn pest_line(message: &str) -> Option<usize> {
    let after = &message[message.find("--> ")? + 4..];
    after.split(':').next()?.trim().parse().ok()
}

/// The line of the `SG_` defining `signal` in the message whose `BO_` gives
/// `text_key`, from the text: looked up only for an error.
fn signal_line(text: &str, text_key: u32, signal: &str) -> Option<usize> {
    let mut current: Option<u32> = None;
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        let mut words = trimmed.split_whitespace();
        match words.next() {
            Some("BO_") => current = words.next().and_then(|id| id.parse::<u32>().ok()),
            Some("SG_") => {
                if current == Some(text_key) && words.next() == Some(signal) {
                    return Some(i + 1);
                }
            }
            Some(_) => {}
            None => current = None,
        }
    }
    None
}

fn message_key(id: MessageId) -> u32 {
    match id {
        MessageId::Standard(id) => frame_key(u32::from(id), false),
        MessageId::Extended(id) => frame_key(id, true),
    }
}

/// Compiles a parsed DBC; `text` is its source, for the lines of signals in errors.
pub(super) fn compile(dbc: Parsed, origin: &str, text: &str) -> Result<Dbc, DbcError> {
    let Parsed {
        messages,
        value_descriptions,
        value_types,
        extended_multiplex,
    } = dbc;
    Compiler {
        origin,
        text,
        by_signal: BySignal::new(&value_descriptions, &value_types, &extended_multiplex),
    }
    .compile(messages)
}

/// A signal of a message: (message ID, signal name).
type SignalKey<'d> = (MessageId, &'d str);

/// The per-signal statements (`VAL_`, `SIG_VALTYPE_`, `SG_MUL_VAL_`) indexed once, so
/// compiling is linear in the file: can-dbc's own lookups scan every statement for
/// every signal, which took minutes for 150,000 `VAL_` tables.
struct BySignal<'d> {
    values: HashMap<SignalKey<'d>, &'d [can_dbc::ValDescription]>,
    value_types: HashMap<SignalKey<'d>, SignalExtendedValueType>,
    multiplex: HashMap<SignalKey<'d>, Vec<&'d can_dbc::ExtendedMultiplex>>,
}

impl<'d> BySignal<'d> {
    fn new(
        value_descriptions: &'d [can_dbc::ValueDescription],
        value_type_list: &'d [can_dbc::SignalExtendedValueTypeList],
        extended_multiplex: &'d [can_dbc::ExtendedMultiplex],
    ) -> BySignal<'d> {
        let mut values = HashMap::new();
        for description in value_descriptions {
            if let can_dbc::ValueDescription::Signal {
                message_id,
                name,
                value_descriptions,
            } = description
            {
                // The first statement wins, as can-dbc's lookup has it.
                values
                    .entry((*message_id, name.as_str()))
                    .or_insert(value_descriptions.as_slice());
            }
        }
        let mut value_types = HashMap::new();
        for x in value_type_list {
            value_types
                .entry((x.message_id, x.signal_name.as_str()))
                .or_insert(x.signal_extended_value_type);
        }
        let mut multiplex: HashMap<SignalKey<'d>, Vec<_>> = HashMap::new();
        for x in extended_multiplex {
            multiplex
                .entry((x.message_id, x.signal_name.as_str()))
                .or_default()
                .push(x);
        }
        BySignal {
            values,
            value_types,
            multiplex,
        }
    }
}

struct Compiler<'a, 'd> {
    origin: &'a str,
    /// The DBC's text, for the line of a signal in an error.
    text: &'a str,
    by_signal: BySignal<'d>,
}

impl Compiler<'_, '_> {
    fn signal_error(&self, key: u32, message: &str, signal: &str, problem: String) -> DbcError {
        DbcError::Signal {
            origin: self.origin.to_owned(),
            line: signal_line(self.text, key, signal),
            message: message.to_owned(),
            signal: signal.to_owned(),
            problem,
        }
    }

    /// Compiles the messages, each dropped once compiled (the parsed file and the
    /// compiled one are not held whole at once).
    fn compile(&self, messages: Vec<can_dbc::Message>) -> Result<Dbc, DbcError> {
        let mut result = Dbc {
            origin: self.origin.to_owned(),
            signals: Vec::new(),
            message_names: HashMap::new(),
            plans: Vec::new(),
            standard: vec![u32::MAX; 0x800],
            extended: HashMap::new(),
            wanted: Vec::new(),
            warnings: Vec::new(),
        };
        for message in messages {
            if message.name == "VECTOR__INDEPENDENT_SIG_MSG" {
                continue;
            }
            let key = message_key(message.id);
            // The DBC writes extended IDs with bit 31; text lookups key on that number.
            let text_key = message.id.raw();
            let plan = self.message(&message, key, text_key, &mut result.signals)?;
            result.message_names.insert(key, message.name.clone());
            let index = result.plans.len() as u32;
            result.plans.push(plan);
            if key < 0x800 {
                result.standard[key as usize] = index;
            } else {
                result.extended.insert(key, index);
            }
        }
        qualify_duplicates(&mut result);
        Ok(result)
    }

    fn message(
        &self,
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
        let mut seen = std::collections::HashSet::new();
        for signal in &message.signals {
            if !seen.insert(signal.name.as_str()) {
                return Err(error(
                    &signal.name,
                    "defined twice in its message: a signal name must be unique in its message"
                        .into(),
                ));
            }
            let key_of_signal = (message.id, signal.name.as_str());
            let extended: &[&can_dbc::ExtendedMultiplex] = self
                .by_signal
                .multiplex
                .get(&key_of_signal)
                .map_or(&[], Vec::as_slice);
            let condition = match (signal.multiplexer_indicator, extended) {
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
            let kind = match self.by_signal.value_types.get(&key_of_signal) {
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
                labels: self
                    .by_signal
                    .values
                    .get(&key_of_signal)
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

/// Messages that share a name at different IDs are named `NAME[0xID]`, and so are
/// their signals (`M[0x101].a`): one series per message, never two merged under one
/// name. Each shared name gets a warning.
fn qualify_duplicates(dbc: &mut Dbc) {
    let mut keys_by_name: HashMap<&str, Vec<u32>> = HashMap::new();
    for (&key, name) in &dbc.message_names {
        keys_by_name.entry(name.as_str()).or_default().push(key);
    }
    let mut shared: Vec<(String, Vec<u32>)> = keys_by_name
        .into_iter()
        .filter(|(_, keys)| keys.len() > 1)
        .map(|(name, mut keys)| {
            keys.sort_unstable();
            (name.to_owned(), keys)
        })
        .collect();
    if shared.is_empty() {
        return;
    }
    shared.sort();
    let mut renamed: HashMap<u32, String> = HashMap::new();
    for (name, keys) in &shared {
        let qualified: Vec<String> = keys.iter().map(|&k| qualified_name(name, k)).collect();
        dbc.warnings.push(format!(
            "DBC `{}`: message `{name}` is defined at {} IDs; its signals are named {}",
            dbc.origin,
            keys.len(),
            qualified
                .iter()
                .map(|q| format!("`{q}.SIGNAL`"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        renamed.extend(keys.iter().copied().zip(qualified));
    }
    for signal in &mut dbc.signals {
        if let Some(message) = renamed.get(&signal.key) {
            signal.name = format!("{message}.{}", signal.signal);
        }
    }
    dbc.message_names.extend(renamed);
}

/// `NAME[0x101]` (standard) or `NAME[0x18FF0001]` (extended: eight digits).
fn qualified_name(name: &str, key: u32) -> String {
    format!("{name}[0x{}]", crate::frame::format_key(key))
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
