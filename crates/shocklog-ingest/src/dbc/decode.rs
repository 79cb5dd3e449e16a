//! The compiled DBC and its decode plans: per message, the signals' byte ranges,
//! shifts, masks, kinds and scales, so decoding a frame is a lookup and a few shifts.

use std::collections::HashMap;

/// What a decoded signal is.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalInfo {
    /// `MESSAGE.SIGNAL`: its name in the signal table (`MESSAGE[0xID].SIGNAL` when
    /// two messages share the name).
    pub name: String,
    /// The message's name in the DBC.
    pub message: String,
    /// The signal's name in its message.
    pub signal: String,
    /// Its physical unit as the DBC writes it (`mm`, `m/s^2`; may be empty).
    pub unit: String,
    /// The message key: ID with bit 31 set for extended IDs.
    pub key: u32,
    /// Value table (raw value -> label).
    pub labels: Vec<(i64, String)>,
}

/// How a signal's raw bits are read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum ValueKind {
    /// An unsigned integer.
    Unsigned,
    /// A two's-complement integer.
    Signed,
    /// IEEE float32 (`SIG_VALTYPE_ 1`).
    Float32,
    /// IEEE float64 (`SIG_VALTYPE_ 2`).
    Float64,
}

/// How one signal is taken out of a frame.
#[derive(Clone, Debug)]
pub(super) struct SignalPlan {
    /// Index into `Dbc::signals`.
    pub(super) index: usize,
    /// The first data byte the signal's bits touch.
    pub(super) first_byte: usize,
    /// How many bytes from there (at most 9: 64 bits at any bit offset).
    pub(super) byte_count: usize,
    /// Motorola byte order.
    pub(super) big_endian: bool,
    /// Right shift of the assembled bytes to the signal's lowest bit.
    pub(super) shift: u32,
    /// The signal's bits after the shift.
    pub(super) mask: u64,
    /// Its length in bits (1-64).
    pub(super) bits: u32,
    /// How the raw bits are read.
    pub(super) kind: ValueKind,
    /// Physical = raw * factor + offset.
    pub(super) factor: f64,
    /// See `factor`.
    pub(super) offset: f64,
    /// Slot where this signal's raw value is kept when it is a multiplexor.
    pub(super) switch_slot: Option<usize>,
    /// Active only when the switch in `slot` has a raw value in one of `ranges`.
    pub(super) condition: Option<(usize, Vec<(u64, u64)>)>,
    /// The signal lies beyond its message's DBC length (warned about once): a frame of
    /// that length is not counted as too short for it.
    pub(super) outside_dbc_frame: bool,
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

    /// The physical value of raw bits.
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

/// How one message's signals are taken out of a frame.
#[derive(Clone, Debug)]
pub(super) struct MessagePlan {
    /// Multiplexors first, so conditions can be tested as signals are decoded.
    pub(super) signals: Vec<SignalPlan>,
    /// How many multiplexors (switch slots) the message has.
    pub(super) switch_count: usize,
}

/// A compiled DBC: what its signals are and how to decode them.
#[derive(Clone, Debug)]
pub struct Dbc {
    /// Where it came from (a path, `LOG (attached NAME)`), for messages.
    pub origin: String,
    /// Every signal, in DBC order; decoding emits indices into this.
    pub signals: Vec<SignalInfo>,
    /// Message names by key (the ID with bit 31 set for extended IDs).
    pub message_names: HashMap<u32, String>,
    /// Decode plans, one per message.
    pub(super) plans: Vec<MessagePlan>,
    /// Plan index by standard ID (u32::MAX: none): a direct lookup on the hot path.
    pub(super) standard: Vec<u32>,
    /// Plan index by extended key.
    pub(super) extended: HashMap<u32, u32>,
    /// Signals to emit; all when empty.
    pub(super) wanted: Vec<bool>,
    /// What the caller should tell the user, once: each signal decoded otherwise than
    /// the DBC writes it, or left out (overlapping, beyond its frame, badly defined),
    /// and messages sharing a name (renamed).
    pub warnings: Vec<String>,
}

/// What one decode call could not do.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Decoded {
    /// Signals the frame was too short to hold (skipped).
    pub skipped_short: u32,
}

impl Dbc {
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

    /// Whether the DBC has a message with this key (bit 31 set for extended IDs).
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
                result.skipped_short += u32::from(!signal.outside_dbc_frame);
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
