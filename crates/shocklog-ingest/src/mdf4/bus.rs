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
    bus: Option<Field>,
    id: Field,
    ide: Option<Field>,
    dlc: Option<Field>,
    data_length: Option<Field>,
    pub(crate) data: Option<DataBytes>,
    edl: Option<Field>,
    brs: Option<Field>,
    esi: Option<Field>,
    /// `can0` .. `can255`, made once.
    bus_names: Vec<Bus>,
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
        bus: number("BusChannel"),
        id: number("ID")?,
        ide: number("IDE"),
        dlc: number("DLC"),
        data_length: number("DataLength"),
        data,
        edl: number("EDL"),
        brs: number("BRS"),
        esi: number("ESI"),
        bus_names: (0..=255u8)
            .map(|n| Bus::new(format!("can{n}").as_bytes()).unwrap_or_default())
            .collect(),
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
        let get = |field: &Option<Field>| field.and_then(|f| f.raw(record));
        let raw_id = self.id.raw(record)?;
        let extended = match get(&self.ide) {
            Some(ide) => ide != 0,
            None => raw_id & 0x8000_0000 != 0,
        };
        let mut frame = Frame::new(timestamp_ns, (raw_id & 0x1FFF_FFFF) as u32, extended);
        frame.kind = self.kind;
        frame.fd = get(&self.edl).is_some_and(|e| e != 0);
        frame.fd_flags = u8::from(get(&self.brs).is_some_and(|b| b != 0))
            | (u8::from(get(&self.esi).is_some_and(|e| e != 0)) << 1);
        if let Some(n) = get(&self.bus) {
            frame.bus = self.bus_names[(n & 0xFF) as usize];
        }
        let dlc = get(&self.dlc).unwrap_or(0).min(15) as u8;
        let dlc_length = if frame.fd && dlc > 8 {
            FD_LENGTHS[usize::from(dlc - 9)]
        } else {
            dlc.min(8)
        };
        if self.kind == FrameKind::Remote {
            frame.len = dlc_length;
            return Some(Ok(frame));
        }
        let wanted = get(&self.data_length).map_or(dlc_length, |n| n.min(64) as u8);
        let bytes: &[u8] = match &self.data {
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
        let len = usize::from(wanted).min(bytes.len()).min(64);
        frame.data[..len].copy_from_slice(&bytes[..len]);
        frame.len = len as u8;
        if !frame.fd && len == 8 && dlc > 8 {
            frame.len8_dlc = dlc;
        }
        Some(Ok(frame))
    }
}

/// The bytes of the VLSD entry at `offset` (a 4-byte length, then the bytes).
pub(crate) fn vlsd_entry(stream: &[u8], offset: u64) -> Option<&[u8]> {
    let at = usize::try_from(offset).ok()?;
    let length = stream.get(at..at.checked_add(4)?)?;
    let length = u32::from_le_bytes([length[0], length[1], length[2], length[3]]) as usize;
    stream.get(at + 4..(at + 4).checked_add(length)?)
}
