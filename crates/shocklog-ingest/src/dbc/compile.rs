//! The parsed DBC file compiled into decode plans, each signal checked (length, place
//! in the frame, overlaps, multiplexing). A signal that is wrong never rejects the file:
//! it is decoded where it can be (overlapping signals each from their own bits, a signal
//! beyond the DBC's frame length from frames long enough to hold it) or left out, with
//! one warning naming its line, message, signal and problem.

use super::decode::{Dbc, MessagePlan, SignalInfo, SignalPlan, ValueKind};
use super::Parsed;
use crate::frame::frame_key;
use can_dbc::{ByteOrder, MessageId, MultiplexIndicator, SignalExtendedValueType, ValueType};
use std::collections::{HashMap, VecDeque};

/// The line number in a pest error's ` --> L:C` marker.
pub(super) fn pest_line(message: &str) -> Option<usize> {
    let after = &message[message.find("--> ")? + 4..];
    after.split(':').next()?.trim().parse().ok()
}

/// The lines of every `SG_`, by (the `BO_` number of its message, signal name), in
/// file order; built from the text once, when the first signal problem needs a line.
fn signal_lines(text: &str) -> HashMap<(u32, &str), Vec<usize>> {
    let mut lines: HashMap<(u32, &str), Vec<usize>> = HashMap::new();
    let mut current: Option<u32> = None;
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        let mut words = trimmed.split_whitespace();
        match words.next() {
            Some("BO_") => current = words.next().and_then(|id| id.parse::<u32>().ok()),
            Some("SG_") => {
                if let (Some(key), Some(signal)) = (current, words.next()) {
                    lines.entry((key, signal)).or_default().push(i + 1);
                }
            }
            Some(_) => {}
            None => current = None,
        }
    }
    lines
}

/// The number and line of every `BO_`, by message name, in file order: can-dbc keeps a
/// number without the extended flag (bit 31) as 16 bits, so an ID over 11 bits written
/// that way (as opendbc writes 29-bit IDs) is taken from the text.
fn message_numbers(text: &str) -> HashMap<&str, VecDeque<(u32, usize)>> {
    let mut numbers: HashMap<&str, VecDeque<(u32, usize)>> = HashMap::new();
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() != Some("BO_") {
            continue;
        }
        let (Some(number), Some(name)) = (words.next(), words.next()) else {
            continue;
        };
        if let Ok(number) = number.parse::<u32>() {
            let name = name.trim_end_matches(':');
            numbers.entry(name).or_default().push_back((number, i + 1));
        }
    }
    numbers
}

/// The key and `BO_` number of a message, or why it cannot be decoded; `numbers` is
/// [`message_numbers`] of the text, its entry for the message taken.
fn message_identity(
    message: &can_dbc::Message,
    numbers: &mut HashMap<&str, VecDeque<(u32, usize)>>,
) -> Result<(u32, u32), (usize, String)> {
    let written = numbers
        .get_mut(message.name.as_str())
        .and_then(VecDeque::pop_front);
    match (message.id, written) {
        // The low 16 bits agree: this is the message's own `BO_` line.
        (MessageId::Standard(id), Some((number, line)))
            if number > 0x7FF && number as u16 == id =>
        {
            if number > 0x1FFF_FFFF {
                return Err((
                    line,
                    format!("ID {number} has more than 29 bits and no extended flag (bit 31); not decoded"),
                ));
            }
            Ok((frame_key(number, true), number))
        }
        (id, _) => Ok((message_key(id), id.raw())),
    }
}

fn message_key(id: MessageId) -> u32 {
    match id {
        MessageId::Standard(id) => frame_key(u32::from(id), false),
        MessageId::Extended(id) => frame_key(id, true),
    }
}

/// Signal problems kept as warnings, at most; one more warning counts the rest (a
/// crafted 16 MiB DBC can define hundreds of thousands of bad signals).
const MAX_SIGNAL_WARNINGS: usize = 1000;

/// Names of the other signals listed in one overlap warning, at most.
const MAX_OVERLAPS_NAMED: usize = 4;

/// Compiles a parsed DBC; `text` is its source, for the lines of signals in warnings.
/// Never fails: a signal that is wrong is decoded where it can be or left out, with a
/// warning in [`Dbc::warnings`].
pub(super) fn compile(dbc: Parsed, origin: &str, text: &str) -> Dbc {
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
    /// The DBC's text, for the line of a signal in a warning.
    text: &'a str,
    by_signal: BySignal<'d>,
}

/// A signal that cannot be decoded as the DBC defines it, found while compiling.
struct Problem {
    /// The `BO_` number of its message (bit 31 set for extended IDs), for its line.
    text_key: u32,
    message: String,
    signal: String,
    /// Which definition of the name in its message (0: the first), for its line.
    occurrence: usize,
    problem: String,
}

/// The problems found, the first [`MAX_SIGNAL_WARNINGS`] kept.
#[derive(Default)]
struct Problems {
    kept: Vec<Problem>,
    more: usize,
}

impl Problems {
    fn push(&mut self, problem: Problem) {
        if self.kept.len() < MAX_SIGNAL_WARNINGS {
            self.kept.push(problem);
        } else {
            self.more += 1;
        }
    }

    /// One warning per problem, each naming the line of its `SG_`.
    fn into_warnings(self, origin: &str, text: &str) -> Vec<String> {
        if self.kept.is_empty() {
            return Vec::new();
        }
        let lines = signal_lines(text);
        let mut warnings: Vec<String> = self
            .kept
            .iter()
            .map(|p| {
                let line = lines
                    .get(&(p.text_key, p.signal.as_str()))
                    .and_then(|lines| lines.get(p.occurrence).or(lines.last()))
                    .map(|l| format!(" line {l}"))
                    .unwrap_or_default();
                format!(
                    "DBC `{origin}`{line}: message `{}` signal `{}`: {}",
                    p.message, p.signal, p.problem
                )
            })
            .collect();
        if self.more > 0 {
            warnings.push(format!(
                "DBC `{origin}`: and {} more signals with problems like these",
                self.more
            ));
        }
        warnings
    }
}

/// A signal's bits in the byte-address space (bit `8 * byte + bit`), for the overlap
/// check, with its multiplexing condition.
struct BitSet<'m> {
    name: &'m str,
    bits: [u64; 8],
    condition: Condition,
}

impl Compiler<'_, '_> {
    /// Compiles the messages, each dropped once compiled (the parsed file and the
    /// compiled one are not held whole at once).
    fn compile(&self, messages: Vec<can_dbc::Message>) -> Dbc {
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
        let mut problems = Problems::default();
        let mut message_warnings = Vec::new();
        let mut numbers = message_numbers(self.text);
        for message in messages {
            if message.name == "VECTOR__INDEPENDENT_SIG_MSG" {
                continue;
            }
            // The DBC writes extended IDs with bit 31; text lookups key on that number.
            let (key, text_key) = match message_identity(&message, &mut numbers) {
                Ok(identity) => identity,
                Err((line, problem)) => {
                    message_warnings.push(format!(
                        "DBC `{}` line {line}: message `{}`: {problem}",
                        self.origin, message.name
                    ));
                    continue;
                }
            };
            if matches!(message.id, MessageId::Standard(_)) && key >= 0x800 {
                message_warnings.push(format!(
                    "DBC `{}`: message `{}`: ID {text_key} (0x{text_key:X}) has more than 11 bits and no extended flag (bit 31); read as the extended ID 0x{text_key:08X}",
                    self.origin, message.name
                ));
            }
            let plan = self.message(&message, key, text_key, &mut result.signals, &mut problems);
            result.message_names.insert(key, message.name.clone());
            let index = result.plans.len() as u32;
            result.plans.push(plan);
            if key < 0x800 {
                result.standard[key as usize] = index;
            } else {
                result.extended.insert(key, index);
            }
        }
        result.warnings = message_warnings;
        result
            .warnings
            .extend(problems.into_warnings(self.origin, self.text));
        qualify_duplicates(&mut result);
        result
    }

    /// The multiplexing condition of a signal, or why it has none that can be met.
    fn condition(
        &self,
        message: &can_dbc::Message,
        signal: &can_dbc::Signal,
        switch_slot: &HashMap<&str, usize>,
    ) -> Result<Condition, String> {
        let extended: &[&can_dbc::ExtendedMultiplex] = self
            .by_signal
            .multiplex
            .get(&(message.id, signal.name.as_str()))
            .map_or(&[], Vec::as_slice);
        match (signal.multiplexer_indicator, extended) {
            (MultiplexIndicator::Plain | MultiplexIndicator::Multiplexor, []) => Ok(None),
            (_, [x, ..]) => {
                let slot = *switch_slot
                    .get(x.multiplexor_signal_name.as_str())
                    .ok_or_else(|| {
                        format!(
                            "SG_MUL_VAL_ names `{}`, which is not a multiplexor of this message; not decoded",
                            x.multiplexor_signal_name
                        )
                    })?;
                let ranges = extended
                    .iter()
                    .flat_map(|x| x.mappings.iter().map(|m| (m.min_value, m.max_value)))
                    .collect();
                Ok(Some((slot, ranges)))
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
                match parents.as_slice() {
                    [parent] => Ok(Some((switch_slot[parent], vec![(value, value)]))),
                    _ => Err(format!(
                        "multiplexed signal needs exactly one multiplexor `M` in its message; found {}; not decoded",
                        parents.len()
                    )),
                }
            }
        }
    }

    fn message(
        &self,
        message: &can_dbc::Message,
        key: u32,
        text_key: u32,
        infos: &mut Vec<SignalInfo>,
        problems: &mut Problems,
    ) -> MessagePlan {
        let size = usize::try_from(message.size).unwrap_or(usize::MAX).min(64);
        let mut problem = |signal: &str, occurrence: usize, problem: String| {
            problems.push(Problem {
                text_key,
                message: message.name.clone(),
                signal: signal.to_owned(),
                occurrence,
                problem,
            });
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
        let mut seen: HashMap<&str, usize> = HashMap::new();
        for signal in &message.signals {
            let occurrence = seen.entry(signal.name.as_str()).or_insert(0);
            *occurrence += 1;
            if *occurrence > 1 {
                problem(
                    &signal.name,
                    *occurrence - 1,
                    "defined again in its message (a signal name must be unique in its message); only the first definition is decoded"
                        .into(),
                );
                continue;
            }
            let key_of_signal = (message.id, signal.name.as_str());
            let condition = match self.condition(message, signal, &switch_slot) {
                Ok(condition) => condition,
                Err(text) => {
                    problem(&signal.name, 0, text);
                    continue;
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
                problem(
                    &signal.name,
                    0,
                    format!(
                        "length {bits} bits: expected 1-64{}; not decoded",
                        expected_bits
                            .map(|b| format!(" ({b} for this float type)"))
                            .unwrap_or_default()
                    ),
                );
                continue;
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
            if start >= 512 || last_bit >= 512 {
                problem(
                    &signal.name,
                    0,
                    format!("start bit {start}, length {bits}: lies beyond the 64 bytes of the longest CAN FD frame; never decoded"),
                );
                continue;
            }
            let frame_bits = (size * 8) as u32;
            let outside_dbc_frame = last_bit >= frame_bits;
            if outside_dbc_frame {
                problem(
                    &signal.name,
                    0,
                    format!(
                        "start bit {start}, length {bits}: lies outside the {size}-byte frame; decoded only from frames of at least {} bytes",
                        last_bit / 8 + 1
                    ),
                );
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
            bit_sets.push(BitSet {
                name: signal.name.as_str(),
                bits: set,
                condition: condition.clone(),
            });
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
                outside_dbc_frame,
            });
        }
        for (name, others, more) in overlaps(&bit_sets) {
            let mut named: Vec<String> = others.iter().map(|o| format!("`{o}`")).collect();
            if more {
                named.push("more".into());
            }
            problem(
                name,
                0,
                format!(
                    "overlaps signal {}; each is decoded from its own bits",
                    named.join(", ")
                ),
            );
        }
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
        MessagePlan {
            signals: ordered.into_iter().map(|(_, p)| p).collect(),
            switch_count: switch_slot.len(),
        }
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
/// selected by the same multiplexor with disjoint values. Each signal that shares bits
/// with earlier ones otherwise, with the first [`MAX_OVERLAPS_NAMED`] of their names (in
/// DBC order) and whether there are more: the search for a signal stops there, so a
/// crafted message of 100,000 signals on the same bit takes linear time, not quadratic.
fn overlaps<'m>(sets: &[BitSet<'m>]) -> Vec<(&'m str, Vec<&'m str>, bool)> {
    let mut found = Vec::new();
    for (i, a) in sets.iter().enumerate() {
        let mut others: Vec<&str> = sets[..i]
            .iter()
            .filter(|b| a.bits.iter().zip(&b.bits).any(|(x, y)| x & y != 0))
            .filter(|b| !exclusive(&a.condition, &b.condition))
            .map(|b| b.name)
            .take(MAX_OVERLAPS_NAMED + 1)
            .collect();
        let more = others.len() > MAX_OVERLAPS_NAMED;
        others.truncate(MAX_OVERLAPS_NAMED);
        if !others.is_empty() {
            found.push((a.name, others, more));
        }
    }
    found
}

/// Whether two conditions can never hold in the same frame.
fn exclusive(a: &Condition, b: &Condition) -> bool {
    match (a, b) {
        (Some((slot_a, ranges_a)), Some((slot_b, ranges_b))) if slot_a == slot_b => {
            !ranges_a.iter().any(|&(lo_a, hi_a)| {
                ranges_b
                    .iter()
                    .any(|&(lo_b, hi_b)| lo_a <= hi_b && lo_b <= hi_a)
            })
        }
        _ => false,
    }
}
