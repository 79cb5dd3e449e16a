//! ASAM MDF bus logging: `CAN_DataFrame`, `CAN_ErrorFrame` and `CAN_RemoteFrame`
//! channel groups (CANedge, python-can's MF4Writer, Vector) turned into [`Frame`]s.
//! A frame's parts are the composed channel's members, found by the name after the
//! last dot (`CAN_DataFrame.ID`, `.IDE`, `.DLC`, `.DataLength`, `.DataBytes`,
//! `.BusChannel`, `.EDL`, `.BRS`, `.ESI`; `.Dir` is not needed).

use super::channels::{Channel, Field, Group, CN_VLSD};
use super::Time;
use crate::frame::{Bus, Frame, FrameKind};

/// How a group's records hold CAN frames.
pub(crate) struct BusLayout {
    kind: FrameKind,
    pub(crate) time: Time,
    id: Field,
    members: Members<Field>,
    pub(crate) data: Option<DataBytes>,
    /// `can0` .. `can255`, made once.
    bus_names: Vec<Bus>,
    /// The same fields as 8-byte loads at offsets checked once, when every field lies
    /// in the group's records, is little-endian and fits one load, and the data bytes
    /// are in the record (python-can's MF4Writer and CANedge layouts).
    fast: Option<FastLayout>,
}

/// A frame's parts other than its ID and data, each where the group has it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Members<T> {
    bus: Option<T>,
    ide: Option<T>,
    dlc: Option<T>,
    data_length: Option<T>,
    edl: Option<T>,
    brs: Option<T>,
    esi: Option<T>,
}

impl<T: Copy> Members<T> {
    /// Each member through `part` (`None` where absent or where `part` gives none).
    #[inline]
    fn map<U>(&self, mut part: impl FnMut(T) -> Option<U>) -> Members<U> {
        let mut one = |member: Option<T>| member.and_then(&mut part);
        Members {
            bus: one(self.bus),
            ide: one(self.ide),
            dlc: one(self.dlc),
            data_length: one(self.data_length),
            edl: one(self.edl),
            brs: one(self.brs),
            esi: one(self.esi),
        }
    }

    /// How many members there are.
    fn count(&self) -> usize {
        let all = [self.bus, self.ide, self.dlc, self.data_length];
        all.iter()
            .chain(&[self.edl, self.brs, self.esi])
            .filter(|m| m.is_some())
            .count()
    }
}

/// A field read as one unaligned little-endian 8-byte load, shifted and masked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Word {
    at: usize,
    shift: u32,
    mask: u64,
}

impl Word {
    /// `field` as a load inside records of `record_bytes`, when it fits one.
    fn of(field: Field, record_bytes: usize) -> Option<Word> {
        if field.big_endian || !field.numeric() || record_bytes < 8 {
            return None;
        }
        if field.byte.checked_add(field.bytes)? > record_bytes {
            return None;
        }
        // The load ends at the record's end at the latest; the field is then higher in it.
        let at = field.byte.min(record_bytes - 8);
        let shift = field.shift + 8 * u32::try_from(field.byte - at).ok()?;
        if shift + field.bits > 64 {
            return None;
        }
        let mask = if field.bits >= 64 {
            u64::MAX
        } else {
            (1u64 << field.bits) - 1
        };
        Some(Word { at, shift, mask })
    }

    /// The field's raw bits; `record` is as long as the group's records.
    #[inline]
    fn read(&self, record: &[u8]) -> u64 {
        let mut bytes = [0u8; 8];
        bytes.copy_from_slice(&record[self.at..self.at + 8]);
        (u64::from_le_bytes(bytes) >> self.shift) & self.mask
    }
}

/// Every part of a frame at an offset resolved once per channel group; used for
/// records exactly `record_bytes` long (all of a sorted or unsorted fixed-size group's).
#[derive(Clone, Debug, PartialEq, Eq)]
struct FastLayout {
    record_bytes: usize,
    id: Word,
    members: Members<Word>,
    /// Where the data bytes are in the record (empty when the group has none).
    data: std::ops::Range<usize>,
}

impl FastLayout {
    /// The layout's fields as loads, when each fits one inside `record_bytes`.
    fn of(layout: &BusLayout, record_bytes: usize) -> Option<FastLayout> {
        let members = layout.members.map(|f| Word::of(f, record_bytes));
        if members.count() != layout.members.count() {
            return None;
        }
        let data = match &layout.data {
            None => 0..0,
            Some(DataBytes::Fixed(field)) => {
                let end = field.byte.checked_add((field.bits / 8) as usize)?;
                (end <= record_bytes).then_some(field.byte..end)?
            }
            Some(DataBytes::Vlsd { .. }) => return None,
        };
        Some(FastLayout {
            record_bytes,
            id: Word::of(layout.id, record_bytes)?,
            members,
            data,
        })
    }

    #[inline]
    fn parts(&self, record: &[u8]) -> Parts {
        Parts {
            raw_id: self.id.read(record),
            members: self.members.map(|w| Some(w.read(record))),
        }
    }
}

/// A frame's fields as read from its record (`None`: not in the group, or past the
/// record's end).
struct Parts {
    raw_id: u64,
    members: Members<u64>,
}

/// Where a frame's data bytes are.
pub(crate) enum DataBytes {
    /// In the record, this long at most.
    Fixed(Field),
    /// In a VLSD stream (an SD block or a VLSD channel group): the record holds the
    /// byte offset of a 4-byte length and the bytes.
    Vlsd { offset: Field, link: u64 },
}

/// A frame read only in part: its data is in a VLSD stream not yet read.
pub(crate) struct Pending;

/// The frame kind a bus group's composed channel names, and the channels it is made of.
pub(crate) fn bus_layout(group: &Group<'_>, time: Time) -> Option<BusLayout> {
    let mut layout = bus_fields(group, time)?;
    layout.fast = FastLayout::of(&layout, group.record_bytes());
    Some(layout)
}

/// The bus layout's fields, without the fast one.
fn bus_fields(group: &Group<'_>, time: Time) -> Option<BusLayout> {
    let (kind, prefix) = group.channels.iter().find_map(|c| {
        let kind = match c.name.as_str() {
            "CAN_DataFrame" => FrameKind::Data,
            "CAN_ErrorFrame" => FrameKind::Error,
            "CAN_RemoteFrame" => FrameKind::Remote,
            _ => return None,
        };
        Some((kind, c.name.clone()))
    })?;
    let structure = group.channels.iter().find(|c| c.name == prefix)?;
    // Members under the composed channel, or (some writers) beside it.
    let members: Vec<&Channel> = if structure.members.is_empty() {
        group
            .channels
            .iter()
            .filter(|c| c.name.starts_with(&prefix) && c.name.len() > prefix.len())
            .collect()
    } else {
        structure.members.iter().collect()
    };
    let member = |part: &str| {
        members
            .iter()
            .find(|c| c.name.rsplit('.').next() == Some(part))
            .copied()
    };
    let number = |part: &str| member(part).map(|c| c.field).filter(Field::numeric);
    let data = member("DataBytes").map(|c| {
        if c.cn_type == CN_VLSD {
            DataBytes::Vlsd {
                offset: c.field,
                link: c.data_link,
            }
        } else {
            DataBytes::Fixed(c.field)
        }
    });
    Some(BusLayout {
        kind,
        time,
        id: number("ID")?,
        members: Members {
            bus: number("BusChannel"),
            ide: number("IDE"),
            dlc: number("DLC"),
            data_length: number("DataLength"),
            edl: number("EDL"),
            brs: number("BRS"),
            esi: number("ESI"),
        },
        data,
        bus_names: (0..=255u8)
            .map(|n| Bus::new(format!("can{n}").as_bytes()).unwrap_or_default())
            .collect(),
        fast: None,
    })
}

/// Data lengths of CAN FD DLCs 9..15.
const FD_LENGTHS: [u8; 7] = [12, 16, 20, 24, 32, 48, 64];

impl BusLayout {
    /// The frame in `record` at `timestamp_ns`; its data bytes from `record` or, for
    /// VLSD, from `vlsd` (the stream's bytes): `Err(Pending)` when the offset lies past
    /// them, `None` when the record is too short to be a frame.
    #[inline]
    pub(crate) fn frame(
        &self,
        record: &[u8],
        timestamp_ns: i64,
        vlsd: Option<&[u8]>,
    ) -> Option<Result<Frame, Pending>> {
        if let Some(fast) = &self.fast {
            if record.len() == fast.record_bytes {
                let bytes = &record[fast.data.clone()];
                return Some(Ok(self.build(&fast.parts(record), timestamp_ns, bytes)));
            }
        }
        let parts = Parts {
            raw_id: self.id.raw(record)?,
            members: self.members.map(|f| f.raw(record)),
        };
        let bytes: &[u8] = match &self.data {
            _ if self.kind == FrameKind::Remote => &[],
            None => &[],
            Some(DataBytes::Fixed(field)) => field.slice(record).unwrap_or_default(),
            Some(DataBytes::Vlsd { offset, .. }) => {
                let at = offset.raw(record)?;
                match vlsd_entry(vlsd.unwrap_or_default(), at) {
                    Some(bytes) => bytes,
                    None => return Some(Err(Pending)),
                }
            }
        };
        Some(Ok(self.build(&parts, timestamp_ns, bytes)))
    }

    /// The frame of `parts` with data `bytes` (a remote frame's ignored).
    #[inline]
    fn build(&self, parts: &Parts, timestamp_ns: i64, bytes: &[u8]) -> Frame {
        let (raw_id, parts) = (parts.raw_id, &parts.members);
        let extended = match parts.ide {
            Some(ide) => ide != 0,
            None => raw_id & 0x8000_0000 != 0,
        };
        let mut frame = Frame::new(timestamp_ns, (raw_id & 0x1FFF_FFFF) as u32, extended);
        frame.kind = self.kind;
        frame.fd = parts.edl.is_some_and(|e| e != 0);
        frame.fd_flags = u8::from(parts.brs.is_some_and(|b| b != 0))
            | (u8::from(parts.esi.is_some_and(|e| e != 0)) << 1);
        if let Some(n) = parts.bus {
            frame.bus = self.bus_names[(n & 0xFF) as usize];
        }
        let dlc = parts.dlc.unwrap_or(0).min(15) as u8;
        let dlc_length = if frame.fd && dlc > 8 {
            FD_LENGTHS[usize::from(dlc - 9)]
        } else {
            dlc.min(8)
        };
        if self.kind == FrameKind::Remote {
            frame.len = dlc_length;
            return frame;
        }
        let wanted = parts.data_length.map_or(dlc_length, |n| n.min(64) as u8);
        let len = usize::from(wanted).min(bytes.len()).min(64);
        frame.data[..len].copy_from_slice(&bytes[..len]);
        frame.len = len as u8;
        if !frame.fd && len == 8 && dlc > 8 {
            frame.len8_dlc = dlc;
        }
        frame
    }
}

/// The bytes of the VLSD entry at `offset` (a 4-byte length, then the bytes).
pub(crate) fn vlsd_entry(stream: &[u8], offset: u64) -> Option<&[u8]> {
    let at = usize::try_from(offset).ok()?;
    let length = stream.get(at..at.checked_add(4)?)?;
    let length = u32::from_le_bytes([length[0], length[1], length[2], length[3]]) as usize;
    stream.get(at + 4..(at + 4).checked_add(length)?)
}

#[cfg(test)]
mod tests {
    use super::super::channels::{Conversion, Field, Kind};
    use super::super::Time;
    use super::*;

    /// A little-endian unsigned field of `bits` at `byte` (bit `shift` of it).
    fn field(byte: usize, shift: u32, bits: u32) -> Field {
        Field {
            byte,
            bytes: (shift + bits).div_ceil(8) as usize,
            shift,
            bits,
            kind: Kind::Unsigned,
            big_endian: false,
        }
    }

    /// python-can MF4Writer's record after its 8-byte time: BusChannel, ID (u32), IDE,
    /// DLC, DataLength, 64 data bytes, Dir, EDL, BRS, ESI: 84 bytes.
    fn mf4writer_layout() -> BusLayout {
        BusLayout {
            kind: FrameKind::Data,
            time: Time::Field(field(0, 0, 64), Conversion::Identity),
            id: field(9, 0, 32),
            members: Members {
                bus: Some(field(8, 0, 8)),
                ide: Some(field(13, 0, 8)),
                dlc: Some(field(14, 0, 8)),
                data_length: Some(field(15, 0, 8)),
                edl: Some(field(81, 0, 8)),
                brs: Some(field(82, 0, 8)),
                esi: Some(field(83, 0, 8)),
            },
            data: Some(DataBytes::Fixed(Field {
                kind: Kind::Bytes,
                ..field(16, 0, 512)
            })),
            bus_names: (0..=255u8)
                .map(|n| Bus::new(format!("can{n}").as_bytes()).unwrap_or_default())
                .collect(),
            fast: None,
        }
    }

    fn record(id: u32, ide: u8, dlc: u8, data: &[u8], fd: bool) -> Vec<u8> {
        let mut record = vec![0u8; 84];
        record[8] = 2;
        record[9..13].copy_from_slice(&id.to_le_bytes());
        record[13] = ide;
        record[14] = dlc;
        record[15] = data.len() as u8;
        record[16..16 + data.len()].copy_from_slice(data);
        record[81] = u8::from(fd);
        record[82] = u8::from(fd);
        record
    }

    #[test]
    fn the_fast_layout_reads_what_the_field_by_field_path_reads() {
        let slow = mf4writer_layout();
        let mut fast = mf4writer_layout();
        fast.fast = FastLayout::of(&fast, 84);
        let layout = fast
            .fast
            .as_ref()
            .expect("MF4Writer's layout fits 8-byte loads");
        // The last byte (ESI at 83) is read from the record's last 8 bytes, 56 bits up.
        assert_eq!(
            layout.members.esi,
            Some(Word {
                at: 76,
                shift: 56,
                mask: 0xFF
            })
        );
        assert_eq!(
            layout.id,
            Word {
                at: 9,
                shift: 0,
                mask: 0xFFFF_FFFF
            }
        );
        let fd_data: Vec<u8> = (0..64).collect();
        for record in [
            record(0x123, 0, 8, &[1, 2, 3, 4, 5, 6, 7, 8], false),
            record(0x1ABC_DEF0, 1, 3, &[9, 8, 7], false),
            record(0x7FF, 0, 15, &fd_data, true),
        ] {
            let a = fast.frame(&record, 42, None).unwrap().ok().unwrap();
            let b = slow.frame(&record, 42, None).unwrap().ok().unwrap();
            assert_eq!(a, b);
        }
        let frame = fast
            .frame(&record(0x1ABC_DEF0, 1, 3, &[9, 8, 7], false), 42, None)
            .unwrap()
            .ok()
            .unwrap();
        assert_eq!(
            (frame.id, frame.extended, frame.len),
            (0x1ABC_DEF0, true, 3)
        );
        assert_eq!(frame.data[..4], [9, 8, 7, 0]);
        assert_eq!(frame.bus, Bus::new(b"can2").unwrap());
        let frame = fast.frame(&record(0x7FF, 0, 15, &fd_data, true), 7, None);
        let frame = frame.unwrap().ok().unwrap();
        assert_eq!((frame.fd, frame.fd_flags, frame.len), (true, 1, 64));
        assert_eq!(frame.data, fd_data[..]);
    }

    #[test]
    fn a_record_of_another_length_is_read_field_by_field() {
        let mut layout = mf4writer_layout();
        layout.fast = FastLayout::of(&layout, 84);
        // 83 bytes: ESI is past the end (none), the rest read as in a whole record.
        let mut short = record(0x42, 0, 2, &[0xAB, 0xCD], true);
        short[83] = 1;
        let whole = layout.frame(&short, 0, None).unwrap().ok().unwrap();
        assert_eq!(whole.fd_flags, 3);
        let cut = layout.frame(&short[..83], 0, None).unwrap().ok().unwrap();
        assert_eq!((cut.id, cut.len, cut.fd_flags), (0x42, 2, 1));
        assert_eq!(cut.data[..2], [0xAB, 0xCD]);
        // Too short for the ID: no frame.
        assert!(layout.frame(&short[..12], 0, None).is_none());
    }

    #[test]
    fn layouts_that_do_not_fit_loads_keep_the_field_by_field_path() {
        let mut layout = mf4writer_layout();
        layout.id.big_endian = true;
        assert!(FastLayout::of(&layout, 84).is_none());
        // One member that fits no load (a big-endian ESI) keeps the whole group off it.
        let mut layout = mf4writer_layout();
        layout.members.esi = Some(Field {
            big_endian: true,
            ..field(83, 0, 8)
        });
        assert!(FastLayout::of(&layout, 84).is_none());
        // A field past the group's records.
        assert!(FastLayout::of(&mf4writer_layout(), 83).is_none());
        // A 64-bit field 4 bits up spans 9 bytes.
        let mut layout = mf4writer_layout();
        layout.id = field(0, 4, 64);
        assert!(FastLayout::of(&layout, 84).is_none());
        // VLSD data bytes.
        let mut layout = mf4writer_layout();
        layout.data = Some(DataBytes::Vlsd {
            offset: field(16, 0, 64),
            link: 1,
        });
        assert!(FastLayout::of(&layout, 84).is_none());
        // Bit fields (CANedge packs IDE, DLC in bits) fit: bit 3 of byte 13, 4 bits.
        let mut layout = mf4writer_layout();
        layout.members.dlc = Some(field(13, 3, 4));
        let fast = FastLayout::of(&layout, 84).unwrap();
        assert_eq!(
            fast.members.dlc,
            Some(Word {
                at: 13,
                shift: 3,
                mask: 0xF
            })
        );
        let mut bytes = record(0x10, 0, 0, &[1, 2, 3, 4, 5], false);
        bytes[13] = 5 << 3;
        assert_eq!(fast.members.dlc.unwrap().read(&bytes), 5);
    }
}
