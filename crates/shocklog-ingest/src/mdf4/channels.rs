//! Channel groups and channels (CG, CN, CC, TX/MD, SI) read into layouts: where each
//! value sits in a record, its data type and its conversion to a physical value.

use super::blocks::{Block, MdfBytes};
use std::collections::HashSet;

/// CG flag: the group holds variable-length signal data (VLSD) records.
pub(crate) const CG_VLSD: u16 = 1;
/// CN type: fixed-length data.
pub(crate) const CN_FIXED: u8 = 0;
/// CN type: variable-length data, the record holding an offset into an SD block or VLSD group.
pub(crate) const CN_VLSD: u8 = 1;
/// CN types of a master channel: master and virtual master.
pub(crate) const CN_MASTER: u8 = 2;
pub(crate) const CN_VIRTUAL_MASTER: u8 = 3;
/// CN sync type of a time master.
pub(crate) const SYNC_TIME: u8 = 1;
/// CN flag: the invalidation bit is valid.
const CN_INVALIDATION_VALID: u32 = 2;
/// CN flag: all values invalid.
const CN_ALL_INVALID: u32 = 1;
/// Most members a composed channel (a CAN frame's structure) is read with.
const MAX_MEMBERS: usize = 64;

/// One channel group, its channels read.
pub(crate) struct Group<'a> {
    pub(crate) block: Block<'a>,
    pub(crate) record_id: u64,
    pub(crate) flags: u16,
    pub(crate) data_bytes: u32,
    pub(crate) inval_bytes: u32,
    /// The acquisition name (`CAN`, a logger's group name), empty when none.
    pub(crate) acquisition: String,
    pub(crate) channels: Vec<Channel>,
}

impl Group<'_> {
    pub(crate) fn is_vlsd(&self) -> bool {
        self.flags & CG_VLSD != 0
    }

    /// Bytes of one record after its record id.
    pub(crate) fn record_bytes(&self) -> usize {
        self.data_bytes as usize + self.inval_bytes as usize
    }

    /// The time master: a master or virtual master channel with time sync (or any
    /// master when none says time).
    pub(crate) fn master(&self) -> Option<&Channel> {
        let masters = || {
            self.channels
                .iter()
                .filter(|c| c.cn_type == CN_MASTER || c.cn_type == CN_VIRTUAL_MASTER)
        };
        masters()
            .find(|c| c.sync_type == SYNC_TIME)
            .or_else(|| masters().next())
    }
}

/// One channel: where its value sits and how it converts.
pub(crate) struct Channel {
    pub(crate) offset: u64,
    pub(crate) name: String,
    pub(crate) unit: String,
    pub(crate) cn_type: u8,
    pub(crate) sync_type: u8,
    pub(crate) field: Field,
    pub(crate) conversion: Conversion,
    /// Bit of the invalidation bytes saying a sample is invalid, where valid.
    pub(crate) invalid_bit: Option<u32>,
    pub(crate) all_invalid: bool,
    /// The members of a composed channel (a CAN frame structure).
    pub(crate) members: Vec<Channel>,
    /// cn_data: an SD block (list) or a VLSD channel group, for VLSD channels.
    pub(crate) data_link: u64,
}

/// Where a value sits in a record and how its bits read.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Field {
    pub(crate) byte: usize,
    pub(crate) bytes: usize,
    pub(crate) shift: u32,
    pub(crate) bits: u32,
    pub(crate) kind: Kind,
    pub(crate) big_endian: bool,
}

/// A channel's data type, as far as it is read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    Unsigned,
    Signed,
    Float,
    /// Byte arrays (a CAN frame's data bytes, a structure).
    Bytes,
    /// Strings, MIME, CANopen, complex: not read as values.
    Other(u8),
}

impl Field {
    fn new(data_type: u8, byte_offset: u32, bit_offset: u8, bit_count: u32) -> Field {
        let (kind, big_endian) = match data_type {
            0 => (Kind::Unsigned, false),
            1 => (Kind::Unsigned, true),
            2 => (Kind::Signed, false),
            3 => (Kind::Signed, true),
            4 => (Kind::Float, false),
            5 => (Kind::Float, true),
            10 => (Kind::Bytes, false),
            other => (Kind::Other(other), false),
        };
        let shift = u32::from(bit_offset & 7);
        let bytes = (u64::from(shift) + u64::from(bit_count)).div_ceil(8);
        Field {
            byte: byte_offset as usize,
            bytes: usize::try_from(bytes).unwrap_or(usize::MAX),
            shift,
            bits: bit_count,
            kind,
            big_endian,
        }
    }

    /// Whether the value reads as a number (integers up to 64 bits, 32/64-bit floats).
    pub(crate) fn numeric(&self) -> bool {
        match self.kind {
            Kind::Unsigned | Kind::Signed => (1..=64).contains(&self.bits),
            Kind::Float => (self.bits == 32 || self.bits == 64) && self.shift == 0,
            _ => false,
        }
    }

    /// The raw bits as an unsigned integer; `None` when the record is too short.
    #[inline]
    pub(crate) fn raw(&self, record: &[u8]) -> Option<u64> {
        let bytes = record.get(self.byte..self.byte.checked_add(self.bytes)?)?;
        // Whole little-endian bytes, as nearly every writer lays values out.
        if !self.big_endian && self.shift == 0 && self.bits == 8 * self.bytes as u32 {
            match *bytes {
                [a] => return Some(u64::from(a)),
                [a, b] => return Some(u64::from(u16::from_le_bytes([a, b]))),
                [a, b, c, d] => return Some(u64::from(u32::from_le_bytes([a, b, c, d]))),
                [a, b, c, d, e, f, g, h] => {
                    return Some(u64::from_le_bytes([a, b, c, d, e, f, g, h]))
                }
                _ => {}
            }
        }
        let mut value: u128 = 0;
        if self.big_endian {
            for &b in bytes.iter().take(16) {
                value = (value << 8) | u128::from(b);
            }
        } else {
            for &b in bytes.iter().take(16).rev() {
                value = (value << 8) | u128::from(b);
            }
        }
        value >>= self.shift;
        let mask = if self.bits >= 64 {
            u64::MAX
        } else {
            (1u64 << self.bits) - 1
        };
        Some(value as u64 & mask)
    }

    /// The value as a number (before conversion); `None` when the record is too short
    /// or the type is not numeric.
    #[inline]
    pub(crate) fn number(&self, record: &[u8]) -> Option<f64> {
        let raw = self.raw(record)?;
        Some(match self.kind {
            Kind::Unsigned => raw as f64,
            Kind::Signed if self.bits < 64 => {
                let shift = 64 - self.bits;
                (((raw << shift) as i64) >> shift) as f64
            }
            Kind::Signed => raw as i64 as f64,
            Kind::Float if self.bits == 32 => f64::from(f32::from_bits(raw as u32)),
            Kind::Float => f64::from_bits(raw),
            _ => return None,
        })
    }

    /// The bytes of a byte-array value.
    pub(crate) fn slice<'r>(&self, record: &'r [u8]) -> Option<&'r [u8]> {
        let length = (self.bits / 8) as usize;
        record.get(self.byte..self.byte.checked_add(length)?)
    }
}

/// A channel conversion (CC) to physical values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Conversion {
    Identity,
    /// `a * x + b`.
    Linear {
        a: f64,
        b: f64,
    },
    /// `(p1 x² + p2 x + p3) / (p4 x² + p5 x + p6)`.
    Rational([f64; 6]),
    /// Another conversion type (algebraic, tables, text): not applied.
    Unsupported(u8),
}

impl Conversion {
    #[inline]
    pub(crate) fn apply(&self, x: f64) -> f64 {
        match *self {
            Conversion::Identity | Conversion::Unsupported(_) => x,
            Conversion::Linear { a, b } => a * x + b,
            Conversion::Rational([p1, p2, p3, p4, p5, p6]) => {
                (p1 * x * x + p2 * x + p3) / (p4 * x * x + p5 * x + p6)
            }
        }
    }

    /// What a skipped signal's warning calls it.
    pub(crate) fn describe(&self) -> String {
        let name = match self {
            Conversion::Unsupported(3) => "algebraic",
            Conversion::Unsupported(4) => "value to value with interpolation",
            Conversion::Unsupported(5) => "value to value",
            Conversion::Unsupported(6) => "value range to value",
            Conversion::Unsupported(7) => "value to text",
            Conversion::Unsupported(8) => "value range to text",
            Conversion::Unsupported(9) => "text to value",
            Conversion::Unsupported(10) => "text to text",
            Conversion::Unsupported(11) => "bitfield text",
            _ => "unknown",
        };
        name.to_string()
    }
}

/// The conversion a CC block at `link` gives (identity for nil), with its unit.
fn conversion(mdf: &MdfBytes<'_>, link: u64, damage: &mut Vec<String>) -> (Conversion, String) {
    if link == 0 {
        return (Conversion::Identity, String::new());
    }
    let cc = match mdf.expect(link, b"CC") {
        Ok(cc) => cc,
        Err(why) => {
            damage.push(why);
            return (Conversion::Unsupported(255), String::new());
        }
    };
    let unit = mdf
        .text(cc.link(1))
        .map(|u| unit_text(&u))
        .unwrap_or_default();
    let cc_type = cc.u8_at(0);
    let values = usize::from(cc.u16_at(6));
    let value = |i: usize| cc.f64_at(24 + 8 * i);
    let conversion = match cc_type {
        0 => Conversion::Identity,
        1 if values >= 2 => Conversion::Linear {
            b: value(0),
            a: value(1),
        },
        2 if values >= 6 => {
            Conversion::Rational([value(0), value(1), value(2), value(3), value(4), value(5)])
        }
        other => Conversion::Unsupported(other),
    };
    (conversion, unit)
}

/// A unit as a TX gives it, or from an MD's `<TX>` element.
fn unit_text(text: &str) -> String {
    super::blocks::xml_field(text, "TX").unwrap_or_else(|| text.to_string())
}

/// The channel groups of a data group, each with its channels.
pub(crate) fn groups<'a>(
    mdf: &MdfBytes<'a>,
    first_cg: u64,
    listed: &mut HashSet<u64>,
    damage: &mut Vec<String>,
) -> Vec<Group<'a>> {
    mdf.chain_once(first_cg, b"CG", 0, listed, damage)
        .into_iter()
        .map(|cg| Group {
            record_id: cg.u64_at(0),
            flags: cg.u16_at(16),
            data_bytes: cg.u32_at(24),
            inval_bytes: cg.u32_at(28),
            acquisition: mdf.text(cg.link(2)).unwrap_or_default(),
            channels: channels(mdf, cg.link(1), 0, listed, damage),
            block: cg,
        })
        .collect()
}

/// A CN list from `first`; members of composed channels read `depth` levels down (one:
/// a CAN frame's structure has no deeper nesting).
fn channels(
    mdf: &MdfBytes<'_>,
    first: u64,
    depth: u8,
    listed: &mut HashSet<u64>,
    damage: &mut Vec<String>,
) -> Vec<Channel> {
    let mut out = Vec::new();
    for cn in mdf.chain_once(first, b"CN", 0, listed, damage) {
        if depth > 0 && out.len() >= MAX_MEMBERS {
            damage.push(format!(
                "the structure at byte {first} has more than {MAX_MEMBERS} members: the rest skipped"
            ));
            break;
        }
        out.push(channel(mdf, &cn, depth, listed, damage));
    }
    out
}

fn channel(
    mdf: &MdfBytes<'_>,
    cn: &Block<'_>,
    depth: u8,
    listed: &mut HashSet<u64>,
    damage: &mut Vec<String>,
) -> Channel {
    let (conversion, cc_unit) = conversion(mdf, cn.link(4), damage);
    let unit = mdf
        .text(cn.link(6))
        .map(|u| unit_text(&u))
        .filter(|u| !u.is_empty())
        .unwrap_or(cc_unit);
    let flags = cn.u32_at(12);
    let composition = cn.link(1);
    let members = if composition != 0 && depth == 0 {
        match mdf.block(composition) {
            Ok(block) if &block.id == b"CN" => {
                channels(mdf, composition, depth + 1, listed, damage)
            }
            _ => Vec::new(),
        }
    } else {
        Vec::new()
    };
    Channel {
        offset: cn.offset,
        name: mdf.text(cn.link(2)).unwrap_or_default(),
        unit,
        cn_type: cn.u8_at(0),
        sync_type: cn.u8_at(1),
        field: Field::new(cn.u8_at(2), cn.u32_at(4), cn.u8_at(3), cn.u32_at(8)),
        conversion,
        invalid_bit: (flags & CN_INVALIDATION_VALID != 0).then(|| cn.u32_at(16)),
        all_invalid: flags & CN_ALL_INVALID != 0,
        members,
        data_link: cn.link(5),
    }
}

impl Channel {
    /// Whether the record's invalidation bit marks this sample invalid.
    #[inline]
    pub(crate) fn invalid(&self, record: &[u8], data_bytes: usize) -> bool {
        if self.all_invalid {
            return true;
        }
        let Some(bit) = self.invalid_bit else {
            return false;
        };
        let at = data_bytes.saturating_add((bit / 8) as usize);
        record.get(at).is_some_and(|b| b & (1 << (bit % 8)) != 0)
    }

    /// The physical value of a numeric channel in `record`.
    #[inline]
    pub(crate) fn value(&self, record: &[u8]) -> Option<f64> {
        self.field.number(record).map(|x| self.conversion.apply(x))
    }
}
