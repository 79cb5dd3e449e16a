//! A BLF writer for benches and tests: frames as `CAN_MESSAGE`, `CAN_FD_MESSAGE` and
//! `CAN_ERROR_EXT` objects (header version 1, 1 ns times from the start) in log
//! containers, as python-can's `BLFWriter` lays them out. Not a product feature: the
//! reader's reference is python-can's writer (`scripts/compare_blf.py`).

use super::{
    CAN_ERROR_EXT, CAN_FD_MESSAGE, CAN_MESSAGE, EXTENDED_ID, FD_BRS, FD_EDL, FD_ESI, LOG_CONTAINER,
    REMOTE_FLAG,
};
use crate::frame::{Frame, FrameKind};
use std::io::{Seek, SeekFrom, Write};

/// The file header as written: 144 bytes.
const FILE_HEADER_BYTES: usize = 144;
/// python-can's first time that is an epoch time (1990): earlier starts are written as
/// no start time, the frames' times as they are.
const EPOCH_FROM_S: i64 = 631_152_000;

/// An object of `kind` with a header of `version` (1 or 2), time flags and time, padded
/// to `size % 4` bytes.
pub(crate) fn object(kind: u32, version: u16, flags: u32, time: u64, body: &[u8]) -> Vec<u8> {
    let header: u16 = if version == 2 { 40 } else { 32 };
    let size = u32::from(header) + body.len() as u32;
    let mut out = Vec::with_capacity(size as usize + 3);
    out.extend_from_slice(b"LOBJ");
    out.extend_from_slice(&header.to_le_bytes());
    out.extend_from_slice(&version.to_le_bytes());
    out.extend_from_slice(&size.to_le_bytes());
    out.extend_from_slice(&kind.to_le_bytes());
    out.extend_from_slice(&flags.to_le_bytes());
    // v1: client index, object version; v2: time status, reserved, object version.
    out.extend_from_slice(&[0; 4]);
    out.extend_from_slice(&time.to_le_bytes());
    if version == 2 {
        out.extend_from_slice(&0u64.to_le_bytes()); // the original time
    }
    out.extend_from_slice(body);
    out.resize(out.len() + size as usize % 4, 0);
    out
}

/// A log container object holding `data` (zlib-compressed when `compress`), padded.
pub(crate) fn container(data: &[u8], compress: bool) -> Vec<u8> {
    let stored = if compress {
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::new(6));
        // Writes into memory cannot fail.
        let _ = z.write_all(data);
        z.finish().unwrap_or_default()
    } else {
        data.to_vec()
    };
    let size = 32 + stored.len() as u32;
    let mut out = Vec::with_capacity(size as usize + 3);
    out.extend_from_slice(b"LOBJ");
    out.extend_from_slice(&16u16.to_le_bytes());
    out.extend_from_slice(&1u16.to_le_bytes());
    out.extend_from_slice(&size.to_le_bytes());
    out.extend_from_slice(&LOG_CONTAINER.to_le_bytes());
    out.extend_from_slice(&(if compress { 2u16 } else { 0 }).to_le_bytes());
    out.extend_from_slice(&[0; 6]);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(&[0; 4]);
    out.extend_from_slice(&stored);
    out.resize(out.len() + size as usize % 4, 0);
    out
}

/// The 144-byte file header: python-can's application number (5), the file size, the
/// object count and the start as a `SYSTEMTIME` (zero for none).
pub(crate) fn file_header(file_bytes: u64, objects: u32, start: [u16; 8]) -> Vec<u8> {
    let mut header = vec![0u8; FILE_HEADER_BYTES];
    header[..4].copy_from_slice(b"LOGG");
    header[4..8].copy_from_slice(&(FILE_HEADER_BYTES as u32).to_le_bytes());
    header[8] = 5;
    header[12..16].copy_from_slice(&[2, 6, 8, 1]);
    header[16..24].copy_from_slice(&file_bytes.to_le_bytes());
    header[32..36].copy_from_slice(&objects.to_le_bytes());
    for (i, field) in start.iter().enumerate() {
        header[40 + 2 * i..42 + 2 * i].copy_from_slice(&field.to_le_bytes());
    }
    header
}

/// Epoch ms as a `SYSTEMTIME` (UTC): year, month, weekday, day, h, min, s, ms.
fn system_time(epoch_ms: i64) -> [u16; 8] {
    let days = epoch_ms.div_euclid(86_400_000);
    let ms_of_day = epoch_ms.rem_euclid(86_400_000);
    let (year, month, day) = crate::civil::civil_from_days(days);
    let weekday = (days + 4).rem_euclid(7); // 1970-01-01 was a Thursday
    [
        year as u16,
        month as u16,
        weekday as u16,
        day as u16,
        (ms_of_day / 3_600_000) as u16,
        (ms_of_day / 60_000 % 60) as u16,
        (ms_of_day / 1000 % 60) as u16,
        (ms_of_day % 1000) as u16,
    ]
}

/// The object body of a frame and its type.
pub(crate) fn frame_object(frame: &Frame, time_ns: u64) -> Vec<u8> {
    let channel: u16 = frame
        .bus
        .as_str()
        .strip_prefix("CAN")
        .and_then(|n| n.parse().ok())
        .unwrap_or(1);
    let id = if frame.extended {
        frame.id | EXTENDED_ID
    } else {
        frame.id
    };
    let mut body = Vec::with_capacity(84);
    body.extend_from_slice(&channel.to_le_bytes());
    let kind = match frame.kind {
        FrameKind::Error => {
            body.extend_from_slice(&[0; 14]); // length, flags, ECC, position, DLC, frame length
            body.extend_from_slice(&id.to_le_bytes());
            body.extend_from_slice(&[0; 12]); // extended flags, reserved, data
            CAN_ERROR_EXT
        }
        _ if frame.fd => {
            let dlc = [0u8, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64]
                .iter()
                .position(|&n| n >= frame.len)
                .unwrap_or(15) as u8;
            let fd_flags = FD_EDL
                | if frame.fd_flags & 1 != 0 { FD_BRS } else { 0 }
                | if frame.fd_flags & 2 != 0 { FD_ESI } else { 0 };
            body.extend_from_slice(&[0, dlc]);
            body.extend_from_slice(&id.to_le_bytes());
            body.extend_from_slice(&[0, 0, 0, 0, 0, fd_flags, frame.len, 0, 0, 0, 0, 0]);
            body.extend_from_slice(&frame.data);
            CAN_FD_MESSAGE
        }
        _ => {
            let remote = frame.kind == FrameKind::Remote;
            let dlc = if frame.len8_dlc > 8 {
                frame.len8_dlc
            } else {
                frame.len
            };
            body.extend_from_slice(&[if remote { REMOTE_FLAG } else { 0 }, dlc]);
            body.extend_from_slice(&id.to_le_bytes());
            body.extend_from_slice(&frame.data[..8]);
            CAN_MESSAGE
        }
    };
    object(kind, 1, 2, time_ns, &body)
}

/// Writes frames into a BLF: containers of `container_bytes` uncompressed (python-can
/// writes 128 KiB), zlib when `compress`; the header last, by seeking back.
pub struct BlfWriter<W: Write + Seek> {
    out: W,
    buffer: Vec<u8>,
    container_bytes: usize,
    compress: bool,
    /// The start (the first frame's time to the millisecond, epoch ns), once known;
    /// 0 for times before 1990 (no start time).
    start_ns: Option<i64>,
    objects: u32,
    file_bytes: u64,
}

impl<W: Write + Seek> BlfWriter<W> {
    /// A writer into `out`, leaving room for the header.
    pub fn new(mut out: W, container_bytes: usize, compress: bool) -> std::io::Result<Self> {
        out.write_all(&[0; FILE_HEADER_BYTES])?;
        Ok(BlfWriter {
            out,
            buffer: Vec::new(),
            container_bytes: container_bytes.max(64),
            compress,
            start_ns: None,
            objects: 0,
            file_bytes: FILE_HEADER_BYTES as u64,
        })
    }

    /// Writes a frame (its time must not be before the first frame's millisecond).
    pub fn frame(&mut self, frame: &Frame) -> std::io::Result<()> {
        let start = *self.start_ns.get_or_insert_with(|| {
            if frame.timestamp_ns < EPOCH_FROM_S * 1_000_000_000 {
                0
            } else {
                frame.timestamp_ns.div_euclid(1_000_000) * 1_000_000
            }
        });
        let time = u64::try_from(frame.timestamp_ns - start).unwrap_or(0);
        self.buffer.extend_from_slice(&frame_object(frame, time));
        self.objects += 1;
        while self.buffer.len() >= self.container_bytes {
            self.flush(self.container_bytes)?;
        }
        Ok(())
    }

    fn flush(&mut self, bytes: usize) -> std::io::Result<()> {
        let bytes = bytes.min(self.buffer.len());
        if bytes == 0 {
            return Ok(());
        }
        let stored = container(&self.buffer[..bytes], self.compress);
        self.out.write_all(&stored)?;
        self.file_bytes += stored.len() as u64;
        self.buffer.drain(..bytes);
        Ok(())
    }

    /// Writes what is buffered and the header; the output back.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.flush(self.buffer.len())?;
        let start = match self.start_ns {
            Some(ns) if ns > 0 => system_time(ns / 1_000_000),
            _ => [0; 8],
        };
        self.out.seek(SeekFrom::Start(0))?;
        self.out
            .write_all(&file_header(self.file_bytes, self.objects, start))?;
        self.out.seek(SeekFrom::End(0))?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn system_times_are_civil_utc() {
        // 1765432100 s is 2025-12-11 05:48:20 UTC, a Thursday (Python's datetime).
        assert_eq!(
            system_time(1_765_432_100_250),
            [2025, 12, 4, 11, 5, 48, 20, 250]
        );
        assert_eq!(system_time(0), [1970, 1, 4, 1, 0, 0, 0, 0]);
        // 2000-02-29 12:00:00, a Tuesday.
        assert_eq!(system_time(951_825_600_000), [2000, 2, 2, 29, 12, 0, 0, 0]);
    }
}
