//! Message payloads of the CAN channels shocklog reads from MCAP: its own raw-frame
//! channel (written by `export`, `simulate` and `capture`; specified in
//! `docs/mcap.md`), and the ROS 2 messages `can_msgs/msg/Frame` and
//! `ros2_socketcan_msgs/msg/FdFrame` in CDR.

use crate::frame::{Frame, FrameKind};

/// The message encoding of shocklog's raw-frame channel.
pub(crate) const RAW_ENCODING: &str = "shocklog.can_frame";
/// Channel metadata key naming the raw channel a JSON channel was decoded from.
pub(crate) const DECODED_FROM: &str = "shocklog.decoded_from";

/// SocketCAN's `can_id` flag bits, used as is in the raw-frame payload.
const EFF_FLAG: u32 = 0x8000_0000;
const RTR_FLAG: u32 = 0x4000_0000;
const ERR_FLAG: u32 = 0x2000_0000;
const EFF_MASK: u32 = 0x1FFF_FFFF;
const SFF_MASK: u32 = 0x7FF;

/// Raw-frame flags byte.
const FLAG_FD: u8 = 1;
const FLAG_BRS: u8 = 2;
const FLAG_ESI: u8 = 4;
/// candump's flag digit beyond BRS and ESI (`CANFD_FDF` 4, and 8), kept as they came.
const FLAG_CANDUMP_4: u8 = 8;
const FLAG_CANDUMP_8: u8 = 16;

/// Bytes before the data in a raw-frame payload.
const RAW_HEADER_BYTES: usize = 8;

/// Appends a frame's raw-frame payload: `u32 can_id` (little-endian, SocketCAN flag
/// bits: 31 extended, 30 remote, 29 error), `u8 flags` (1 FD, 2 BRS, 4 ESI, 8 and 16
/// candump's flag bits 4 and 8), `u8 len`, `u8 len8_dlc`, `u8 reserved = 0`, then `len`
/// data bytes (an error frame's too; none for a remote request).
pub(crate) fn encode_raw(frame: &Frame, out: &mut Vec<u8>) {
    // An error frame's ID is its error class, up to 29 bits (CAN_ERR_MASK).
    let wide = frame.extended || frame.kind == FrameKind::Error;
    let mut can_id = frame.id & if wide { EFF_MASK } else { SFF_MASK };
    if frame.extended {
        can_id |= EFF_FLAG;
    }
    match frame.kind {
        FrameKind::Data => {}
        FrameKind::Remote => can_id |= RTR_FLAG,
        FrameKind::Error => can_id |= ERR_FLAG,
    }
    let mut flags = 0;
    if frame.fd {
        flags |= FLAG_FD;
        if frame.fd_flags & 1 != 0 {
            flags |= FLAG_BRS;
        }
        if frame.fd_flags & 2 != 0 {
            flags |= FLAG_ESI;
        }
        if frame.fd_flags & 4 != 0 {
            flags |= FLAG_CANDUMP_4;
        }
        if frame.fd_flags & 8 != 0 {
            flags |= FLAG_CANDUMP_8;
        }
    }
    out.extend_from_slice(&can_id.to_le_bytes());
    out.extend_from_slice(&[flags, frame.len, frame.len8_dlc, 0]);
    // Remote frames carry a requested length but no data.
    if frame.kind != FrameKind::Remote {
        out.extend_from_slice(frame.payload());
    }
}

/// Reads a raw-frame payload; `Err` says what is wrong with it.
#[inline]
pub(crate) fn decode_raw(payload: &[u8], timestamp_ns: i64) -> Result<Frame, &'static str> {
    let Some((header, data)) = payload.split_first_chunk::<RAW_HEADER_BYTES>() else {
        return Err("raw frame shorter than its 8-byte header");
    };
    let can_id = u32::from_le_bytes([header[0], header[1], header[2], header[3]]);
    let (flags, len, len8_dlc) = (header[4], header[5], header[6]);
    let extended = can_id & EFF_FLAG != 0;
    let wide = extended || can_id & ERR_FLAG != 0;
    let mut frame = Frame::new(
        timestamp_ns,
        can_id & if wide { EFF_MASK } else { SFF_MASK },
        extended,
    );
    frame.fd = flags & FLAG_FD != 0;
    frame.fd_flags = u8::from(flags & FLAG_BRS != 0)
        | (u8::from(flags & FLAG_ESI != 0) << 1)
        | (u8::from(flags & FLAG_CANDUMP_4 != 0) << 2)
        | (u8::from(flags & FLAG_CANDUMP_8 != 0) << 3);
    frame.len8_dlc = len8_dlc;
    frame.kind = if can_id & ERR_FLAG != 0 {
        FrameKind::Error
    } else if can_id & RTR_FLAG != 0 {
        FrameKind::Remote
    } else {
        FrameKind::Data
    };
    let limit = if frame.fd { 64 } else { 8 };
    if usize::from(len) > limit {
        return Err("raw frame length over 8 (classic) or 64 (FD) bytes");
    }
    frame.len = len;
    if frame.kind != FrameKind::Remote {
        if data.len() != usize::from(len) {
            return Err("raw frame data size differs from its length byte");
        }
        frame.data[..data.len()].copy_from_slice(data);
    }
    Ok(frame)
}

/// A CDR reader: encapsulation header, then fields aligned to their size, counted from
/// the end of the header.
struct Cdr<'a> {
    body: &'a [u8],
    at: usize,
    little: bool,
}

impl<'a> Cdr<'a> {
    fn new(payload: &'a [u8]) -> Result<Cdr<'a>, &'static str> {
        let Some((header, body)) = payload.split_first_chunk::<4>() else {
            return Err("CDR payload shorter than its encapsulation header");
        };
        let little = match header[1] {
            0x00 | 0x02 => false,
            0x01 | 0x03 => true,
            _ => return Err("unknown CDR encapsulation kind"),
        };
        Ok(Cdr {
            body,
            at: 0,
            little,
        })
    }

    fn take(&mut self, n: usize, align: usize) -> Result<&'a [u8], &'static str> {
        let start = self.at.next_multiple_of(align);
        let end = start.checked_add(n).ok_or("CDR length overflow")?;
        let bytes = self.body.get(start..end).ok_or("CDR payload cut short")?;
        self.at = end;
        Ok(bytes)
    }

    fn u8(&mut self) -> Result<u8, &'static str> {
        Ok(self.take(1, 1)?[0])
    }

    fn u32(&mut self) -> Result<u32, &'static str> {
        let b = self.take(4, 4)?;
        let b = [b[0], b[1], b[2], b[3]];
        Ok(if self.little {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        })
    }

    /// `std_msgs/Header`: the stamp in ns (None when zero), the frame_id skipped.
    fn header_stamp(&mut self) -> Result<Option<i64>, &'static str> {
        let sec = self.u32()? as i32;
        let nanosec = self.u32()?;
        let frame_id_len = self.u32()? as usize;
        self.take(frame_id_len, 1)?;
        if sec == 0 && nanosec == 0 {
            return Ok(None);
        }
        Ok(i64::from(sec)
            .checked_mul(1_000_000_000)
            .and_then(|ns| ns.checked_add(i64::from(nanosec))))
    }
}

/// Which ROS 2 CAN message a channel carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum RosFrame {
    /// `can_msgs/msg/Frame`: header, `uint32 id`, `bool is_rtr, is_extended, is_error`,
    /// `uint8 dlc`, `uint8[8] data`.
    Classic,
    /// `ros2_socketcan_msgs/msg/FdFrame`: header, `uint32 id`, `bool is_extended,
    /// is_error`, `uint8 len`, `uint8[<=64] data`.
    Fd,
}

impl RosFrame {
    /// The frame type of a ROS 2 schema name, if it is a CAN frame.
    pub(crate) fn from_schema(name: &str) -> Option<RosFrame> {
        match name {
            "can_msgs/msg/Frame" | "can_msgs/Frame" => Some(RosFrame::Classic),
            "ros2_socketcan_msgs/msg/FdFrame" | "ros2_socketcan_msgs/FdFrame" => Some(RosFrame::Fd),
            _ => None,
        }
    }

    /// Decodes a CDR payload; the header stamp is the frame time when set, else
    /// `log_time_ns`.
    pub(crate) fn decode(self, payload: &[u8], log_time_ns: i64) -> Result<Frame, &'static str> {
        let mut cdr = Cdr::new(payload)?;
        let stamp = cdr.header_stamp()?.unwrap_or(log_time_ns);
        let id = cdr.u32()?;
        let (remote, extended, error) = match self {
            RosFrame::Classic => (cdr.u8()? != 0, cdr.u8()? != 0, cdr.u8()? != 0),
            RosFrame::Fd => (false, cdr.u8()? != 0, cdr.u8()? != 0),
        };
        let mut frame = Frame::new(
            stamp,
            id & if extended { EFF_MASK } else { SFF_MASK },
            extended,
        );
        frame.kind = if error {
            FrameKind::Error
        } else if remote {
            FrameKind::Remote
        } else {
            FrameKind::Data
        };
        match self {
            RosFrame::Classic => {
                let dlc = cdr.u8()?;
                let data = cdr.take(8, 1)?;
                if dlc > 8 {
                    return Err("can_msgs/Frame dlc over 8");
                }
                frame.len = dlc;
                frame.data[..8].copy_from_slice(data);
                frame.data[usize::from(dlc)..8].fill(0);
            }
            RosFrame::Fd => {
                frame.fd = true;
                let len = cdr.u8()?;
                let count = cdr.u32()? as usize;
                if count > 64 {
                    return Err("FdFrame data over 64 bytes");
                }
                let data = cdr.take(count, 1)?;
                let len = usize::from(len).min(count);
                frame.len = len as u8;
                frame.data[..len].copy_from_slice(&data[..len]);
            }
        }
        Ok(frame)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A `can_msgs/msg/Frame` in little-endian CDR, as rosbag2 writes it.
    pub fn ros_classic(sec: i32, nanosec: u32, id: u32, extended: bool, data: &[u8]) -> Vec<u8> {
        let mut b = vec![0x00, 0x01, 0x00, 0x00];
        b.extend_from_slice(&sec.to_le_bytes());
        b.extend_from_slice(&nanosec.to_le_bytes());
        b.extend_from_slice(&5u32.to_le_bytes());
        b.extend_from_slice(b"can0\0");
        while (b.len() - 4) % 4 != 0 {
            b.push(0);
        }
        b.extend_from_slice(&id.to_le_bytes());
        b.extend_from_slice(&[0, u8::from(extended), 0, data.len() as u8]);
        let mut padded = [0u8; 8];
        padded[..data.len()].copy_from_slice(data);
        b.extend_from_slice(&padded);
        b
    }

    /// A `ros2_socketcan_msgs/msg/FdFrame` in big-endian CDR.
    pub fn ros_fd_be(id: u32, data: &[u8]) -> Vec<u8> {
        let mut b = vec![0x00, 0x00, 0x00, 0x00];
        b.extend_from_slice(&7i32.to_be_bytes());
        b.extend_from_slice(&500u32.to_be_bytes());
        b.extend_from_slice(&1u32.to_be_bytes());
        b.push(0);
        while (b.len() - 4) % 4 != 0 {
            b.push(0);
        }
        b.extend_from_slice(&id.to_be_bytes());
        b.extend_from_slice(&[1, 0, data.len() as u8]);
        while (b.len() - 4) % 4 != 0 {
            b.push(0);
        }
        b.extend_from_slice(&(data.len() as u32).to_be_bytes());
        b.extend_from_slice(data);
        b
    }

    #[test]
    fn raw_frames_round_trip_every_kind() {
        let mut classic = Frame::new(5, 0x123, false);
        classic.len = 3;
        classic.data[..3].copy_from_slice(&[1, 2, 3]);
        let mut fd = Frame::new(6, 0x1ABC_DEF0, true);
        fd.fd = true;
        fd.fd_flags = 3;
        fd.len = 64;
        fd.data = [0x5A; 64];
        let mut remote = Frame::new(7, 0x7FF, false);
        remote.kind = FrameKind::Remote;
        remote.len = 8;
        let mut dlc = Frame::new(8, 0x10, false);
        dlc.len = 8;
        dlc.len8_dlc = 0xF;
        // Issue 13 item 3: an error frame keeps its data and its whole error class.
        let mut error = Frame::new(9, 0x0100_0004, false);
        error.kind = FrameKind::Error;
        error.len = 8;
        error.data[..8].copy_from_slice(&[0, 4, 0, 0, 0, 0, 0, 0]);
        let mut fdf = Frame::new(10, 0x12, false);
        fdf.fd = true;
        fdf.fd_flags = 0xF;
        fdf.len = 1;
        for frame in [classic, fd, remote, dlc, error, fdf] {
            let mut payload = Vec::new();
            encode_raw(&frame, &mut payload);
            assert_eq!(decode_raw(&payload, frame.timestamp_ns), Ok(frame));
        }
        assert!(decode_raw(&[1, 2, 3], 0).is_err());
        assert!(decode_raw(&[0x23, 1, 0, 0, 0, 9, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9], 0).is_err());
        assert!(decode_raw(&[0x23, 1, 0, 0, 0, 2, 0, 0, 1], 0).is_err());
    }

    #[test]
    fn ros2_frames_decode_in_both_byte_orders() {
        let payload = ros_classic(1, 250_000_000, 0x1234_5678, true, &[0xAA, 0xBB]);
        let frame = RosFrame::Classic.decode(&payload, 99).unwrap();
        assert_eq!(frame.timestamp_ns, 1_250_000_000);
        assert_eq!(
            (frame.id, frame.extended, frame.len),
            (0x1234_5678, true, 2)
        );
        assert_eq!(frame.payload(), &[0xAA, 0xBB]);
        let payload = ros_fd_be(0x0AB, &[9; 12]);
        let frame = RosFrame::Fd.decode(&payload, 99).unwrap();
        assert_eq!(frame.timestamp_ns, 7_000_000_500);
        assert_eq!(
            (frame.id, frame.extended, frame.fd, frame.len),
            (0x0AB, true, true, 12)
        );
        for cut in 0..payload.len() {
            assert!(
                RosFrame::Fd.decode(&payload[..cut], 0).is_err(),
                "cut at {cut}"
            );
        }
    }
}
