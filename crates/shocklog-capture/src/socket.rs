//! SocketCAN: a CAN_RAW socket (the `socketcan` crate opens and configures it) read with
//! `recvmsg` for the kernel's receive timestamp (SO_TIMESTAMPNS) and drop counter
//! (SO_RXQ_OVFL), classic and FD frames both; and a sender for `replay`.

use crate::{FrameSource, Received};
use nix::errno::Errno;
use nix::sys::socket::{recvmsg, setsockopt, sockopt, ControlMessageOwned, MsgFlags};
use shocklog_ingest::frame::{Frame, FrameKind};
use socketcan::{CanFdSocket, CanFilter, Socket, SocketOptions};
use std::io::IoSliceMut;
use std::os::fd::AsRawFd;
use std::time::Duration;

const CAN_MTU: usize = 16;
const CANFD_MTU: usize = 72;
const EFF_FLAG: u32 = 0x8000_0000;
const RTR_FLAG: u32 = 0x4000_0000;
const ERR_FLAG: u32 = 0x2000_0000;
/// CAN error classes counted as errors from the controller (all of them).
const CAN_ERR_MASK: u32 = 0x1FFF_FFFF;

/// Why a CAN socket could not be opened; messages carry the command that would help.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// No network interface of that name.
    #[error("no CAN interface `{iface}` (see `ip -details link show`)\nhint: for a virtual bus: `ip link add dev {iface} type vcan && ip link set up {iface}`")]
    Missing {
        /// The interface asked for.
        iface: String,
    },
    /// The interface exists but is not up.
    #[error("the interface `{iface}` is down\nhint: `ip link set {iface} up type can bitrate 500000` (or `ip link set up {iface}` for vcan)")]
    Down {
        /// The interface asked for.
        iface: String,
    },
    /// The kernel refuses AF_CAN sockets (modules not loaded). The OS error is in the
    /// message, before the hint, and so not a `source` too: a chain printed whole
    /// (`{:#}`) would say it twice.
    #[error("this kernel has no SocketCAN (opening an AF_CAN socket failed: {os_error})\nhint: load the modules: `modprobe can can-raw` (and `vcan` for a virtual bus)")]
    NoSocketCan {
        /// What opening the socket reported.
        os_error: std::io::Error,
    },
    /// Any other failure opening or configuring the socket (the OS error is the source,
    /// which a chain prints after this).
    #[error("opening `{iface}`")]
    Io {
        /// The interface asked for.
        iface: String,
        /// What the system call reported.
        #[source]
        source: std::io::Error,
    },
}

/// How the socket is set up.
#[derive(Clone, Debug)]
pub struct SocketSettings {
    /// Accept only these (id, mask) pairs (SocketCAN filter semantics); all when empty.
    pub filters: Vec<(u32, u32)>,
    /// Receive buffer asked for, bytes (SO_RCVBUFFORCE when permitted, else SO_RCVBUF).
    pub receive_buffer: usize,
    /// Longest one receive waits before reporting the bus idle.
    pub poll: Duration,
}

/// A receiving CAN socket.
pub struct SocketCanSource {
    socket: CanFdSocket,
    iface: String,
    drops: Option<u64>,
    control: Vec<u8>,
    /// Receive buffer the kernel granted, bytes.
    pub receive_buffer: usize,
}

fn check_interface(iface: &str) -> Result<(), OpenError> {
    let sys = std::path::Path::new("/sys/class/net").join(iface);
    if !sys.exists() {
        return Err(OpenError::Missing {
            iface: iface.to_owned(),
        });
    }
    // IFF_UP is bit 0 of the interface flags.
    if let Ok(flags) = std::fs::read_to_string(sys.join("flags")) {
        let flags = u32::from_str_radix(flags.trim().trim_start_matches("0x"), 16).unwrap_or(1);
        if flags & 1 == 0 {
            return Err(OpenError::Down {
                iface: iface.to_owned(),
            });
        }
    }
    Ok(())
}

fn open_socket(iface: &str) -> Result<CanFdSocket, OpenError> {
    CanFdSocket::open(iface).map_err(|source| match source.raw_os_error() {
        Some(libc::EAFNOSUPPORT) | Some(libc::EPROTONOSUPPORT) => {
            OpenError::NoSocketCan { os_error: source }
        }
        Some(libc::ENODEV) => OpenError::Missing {
            iface: iface.to_owned(),
        },
        _ => OpenError::Io {
            iface: iface.to_owned(),
            source,
        },
    })
}

impl SocketCanSource {
    /// Opens a CAN_RAW socket on `iface` for classic and FD frames, with the filters,
    /// error frames, receive buffer, kernel timestamps and drop counter set up.
    pub fn open(iface: &str, settings: &SocketSettings) -> Result<SocketCanSource, OpenError> {
        let socket = open_socket(iface)?;
        check_interface(iface)?;
        let io = |source| OpenError::Io {
            iface: iface.to_owned(),
            source,
        };
        if !settings.filters.is_empty() {
            let filters: Vec<CanFilter> = settings
                .filters
                .iter()
                .map(|&(id, mask)| CanFilter::new(id, mask))
                .collect();
            socket.set_filters(&filters).map_err(io)?;
        }
        socket.set_error_filter(CAN_ERR_MASK).map_err(io)?;
        let size = i32::try_from(settings.receive_buffer).unwrap_or(i32::MAX);
        // SO_RCVBUFFORCE needs CAP_NET_ADMIN; without it the kernel caps SO_RCVBUF at
        // rmem_max.
        if socket
            .set_socket_option_int(libc::SOL_SOCKET, libc::SO_RCVBUFFORCE, size)
            .is_err()
        {
            socket
                .set_socket_option_int(libc::SOL_SOCKET, libc::SO_RCVBUF, size)
                .map_err(io)?;
        }
        let granted = socket
            .get_socket_option_int(libc::SOL_SOCKET, libc::SO_RCVBUF)
            .map_err(io)?;
        setsockopt(&socket, sockopt::RxqOvfl, &1).map_err(|e| io(e.into()))?;
        setsockopt(&socket, sockopt::ReceiveTimestampns, &true).map_err(|e| io(e.into()))?;
        socket.set_read_timeout(settings.poll).map_err(io)?;
        Ok(SocketCanSource {
            socket,
            iface: iface.to_owned(),
            drops: Some(0),
            control: nix::cmsg_space!(nix::sys::time::TimeSpec, u32),
            receive_buffer: usize::try_from(granted).unwrap_or(0),
        })
    }
}

/// A frame from the bytes of a `can_frame` (16) or `canfd_frame` (72).
fn frame_from_bytes(bytes: &[u8], timestamp_ns: i64) -> Option<Frame> {
    let fd = match bytes.len() {
        CAN_MTU => false,
        CANFD_MTU => true,
        _ => return None,
    };
    let can_id = u32::from_ne_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]);
    let extended = can_id & EFF_FLAG != 0;
    let id = can_id & if extended { 0x1FFF_FFFF } else { 0x7FF };
    let mut frame = Frame::new(timestamp_ns, id, extended);
    let len = bytes[4].min(if fd { 64 } else { 8 });
    frame.len = len;
    frame.fd = fd;
    if fd {
        // canfd_frame.flags: CANFD_BRS = 1, CANFD_ESI = 2.
        frame.fd_flags = bytes[5] & 3;
    } else if bytes[7] > 8 && len == 8 {
        frame.len8_dlc = bytes[7];
    }
    frame.kind = if can_id & ERR_FLAG != 0 {
        // Error frames carry the error class in the ID and 8 data bytes; shown (and
        // read back from candump files) as standard frames.
        frame.extended = false;
        frame.id = can_id & CAN_ERR_MASK;
        FrameKind::Error
    } else if can_id & RTR_FLAG != 0 {
        FrameKind::Remote
    } else {
        FrameKind::Data
    };
    let n = usize::from(len);
    frame.data[..n].copy_from_slice(&bytes[8..8 + n]);
    Some(frame)
}

/// The `can_frame` / `canfd_frame` bytes of a frame, for writing.
fn frame_to_bytes(frame: &Frame, out: &mut Vec<u8>) {
    out.clear();
    let mut can_id = frame.id & if frame.extended { 0x1FFF_FFFF } else { 0x7FF };
    if frame.extended {
        can_id |= EFF_FLAG;
    }
    match frame.kind {
        FrameKind::Remote => can_id |= RTR_FLAG,
        FrameKind::Error => can_id = (frame.id & CAN_ERR_MASK) | ERR_FLAG,
        FrameKind::Data => {}
    }
    out.extend_from_slice(&can_id.to_ne_bytes());
    if frame.fd {
        out.extend_from_slice(&[frame.len.min(64), frame.fd_flags & 3, 0, 0]);
        out.extend_from_slice(&frame.data[..64]);
    } else {
        out.extend_from_slice(&[frame.len.min(8), 0, 0, frame.len8_dlc]);
        out.extend_from_slice(&frame.data[..8]);
    }
}

impl FrameSource for SocketCanSource {
    fn receive(&mut self, _timeout: Duration) -> std::io::Result<Received> {
        let mut buffer = [0u8; CANFD_MTU];
        let (bytes, stamp, drops) = {
            let mut iov = [IoSliceMut::new(&mut buffer)];
            let message = match recvmsg::<()>(
                self.socket.as_raw_fd(),
                &mut iov,
                Some(&mut self.control),
                MsgFlags::empty(),
            ) {
                Ok(message) => message,
                Err(Errno::EAGAIN | Errno::EINTR) => return Ok(Received::Idle),
                Err(Errno::ENETDOWN | Errno::ENODEV | Errno::ENXIO) => {
                    return Ok(Received::Closed(format!(
                        "the interface `{}` went down or away",
                        self.iface
                    )))
                }
                Err(error) => return Err(error.into()),
            };
            let mut stamp = None;
            let mut drops = None;
            if let Ok(messages) = message.cmsgs() {
                for control in messages {
                    match control {
                        ControlMessageOwned::ScmTimestampns(ts) => {
                            stamp = Some(ts.tv_sec() * 1_000_000_000 + ts.tv_nsec())
                        }
                        ControlMessageOwned::RxqOvfl(n) => drops = Some(u64::from(n)),
                        _ => {}
                    }
                }
            }
            (message.bytes, stamp, drops)
        };
        if let Some(n) = drops {
            self.drops = Some(n);
        }
        let timestamp_ns = stamp.unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
        });
        Ok(
            match frame_from_bytes(&buffer[..bytes.min(CANFD_MTU)], timestamp_ns) {
                Some(frame) => Received::Frame(frame),
                // Not a CAN frame size: nothing the kernel sends on CAN_RAW.
                None => Received::Idle,
            },
        )
    }

    fn kernel_drops(&self) -> Option<u64> {
        self.drops
    }
}

/// A sending CAN socket (classic and FD).
pub struct SocketCanSender {
    socket: CanFdSocket,
    bytes: Vec<u8>,
}

impl SocketCanSender {
    /// Opens a CAN_RAW socket on `iface` for sending classic and FD frames.
    pub fn open(iface: &str) -> Result<SocketCanSender, OpenError> {
        let socket = open_socket(iface)?;
        check_interface(iface)?;
        Ok(SocketCanSender {
            socket,
            bytes: Vec::with_capacity(CANFD_MTU),
        })
    }

    /// Sends one frame, waiting while the interface's transmit queue is full (ENOBUFS),
    /// as `cangen -p` does, so nothing is dropped on the sending side.
    pub fn send(&mut self, frame: &Frame) -> std::io::Result<()> {
        use std::io::Write as _;
        frame_to_bytes(frame, &mut self.bytes);
        loop {
            match self.socket.as_raw_socket().write(&self.bytes) {
                Ok(n) if n == self.bytes.len() => return Ok(()),
                Ok(_) => return Err(std::io::Error::other("short write of a CAN frame")),
                Err(e) if e.raw_os_error() == Some(libc::ENOBUFS) => {
                    std::thread::sleep(Duration::from_micros(200))
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_frame_bytes_round_trip() {
        let mut classic = Frame::new(5, 0x123, false);
        classic.len = 3;
        classic.data[..3].copy_from_slice(&[1, 2, 3]);
        let mut fd = Frame::new(6, 0x1234_5678, true);
        fd.fd = true;
        fd.fd_flags = 1;
        fd.len = 48;
        fd.data[..48].copy_from_slice(&[9; 48]);
        let mut remote = Frame::new(7, 0x10, false);
        remote.kind = FrameKind::Remote;
        remote.len = 2;
        let mut bytes = Vec::new();
        for frame in [classic, fd, remote] {
            frame_to_bytes(&frame, &mut bytes);
            assert_eq!(frame_from_bytes(&bytes, frame.timestamp_ns), Some(frame));
        }
        assert_eq!(frame_from_bytes(&[0; 20], 0), None);
    }

    /// `error` and each of its sources after `: `, as anyhow's `{:#}` prints it in `main`.
    fn chain(error: &dyn std::error::Error) -> String {
        let mut text = error.to_string();
        let mut source = error.source();
        while let Some(cause) = source {
            text += &format!(": {cause}");
            source = cause.source();
        }
        text
    }

    /// Regression (issue 13): "address family not supported" was printed twice, once
    /// in the message and once as its source.
    #[test]
    fn open_errors_say_the_os_error_once() {
        let no_can = OpenError::NoSocketCan {
            os_error: std::io::Error::from_raw_os_error(libc::EAFNOSUPPORT),
        };
        let os = std::io::Error::from_raw_os_error(libc::EAFNOSUPPORT).to_string();
        let text = chain(&no_can);
        assert_eq!(text.matches(&os).count(), 1, "{text}");
        assert!(text.contains("modprobe can can-raw"), "{text}");
        let io = OpenError::Io {
            iface: "can0".into(),
            source: std::io::Error::from_raw_os_error(libc::EPERM),
        };
        let os = std::io::Error::from_raw_os_error(libc::EPERM).to_string();
        let text = chain(&io);
        assert_eq!(text.matches(&os).count(), 1, "{text}");
        assert!(text.starts_with("opening `can0`: "), "{text}");
    }

    #[test]
    fn a_missing_interface_is_named() {
        let error = check_interface("shocklog-no-such-can9").unwrap_err();
        assert!(error.to_string().contains("`shocklog-no-such-can9`"));
    }
}
