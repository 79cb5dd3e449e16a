//! Attachments: each listed; the small ones shocklog can use (DBC, vehicle TOML, dyno
//! CSV, clicks) kept, when their CRC holds.

use super::reader::Reader;
use super::records::{Cursor, MAX_ATTACHMENTS};
use super::stats::AttachmentInfo;
use super::stats::DamageKind;
use mcap::records::{op, Record};
use std::io::{Read, Seek, SeekFrom};

/// Largest attachment kept in memory (DBC, vehicle file, dyno CSV), bytes.
const MAX_KEPT_ATTACHMENT_BYTES: u64 = 16 << 20;
/// Most bytes of attachments kept in memory, all together.
const MAX_KEPT_TOTAL_BYTES: u64 = 64 << 20;

impl<R: Read + Seek> Reader<'_, '_, R> {
    /// The attachment record at file offset `at`, its body of `length` bytes next in
    /// the input: listed, and its content kept when shocklog can use it.
    pub(super) fn attachment(&mut self, at: u64, length: u64) -> std::io::Result<()> {
        // log_time, create_time, name, media_type, data length, data, crc.
        let prefix = length.min(64 * 1024);
        self.read_body(prefix)?;
        let body = &self.record;
        let mut cursor = Cursor {
            bytes: body,
            at: 16,
        };
        let log_time_ns = u64::from_le_bytes(
            body.get(..8)
                .and_then(|b| b.try_into().ok())
                .unwrap_or_default(),
        );
        let (Some(name), Some(media_type), Some(data_len)) =
            (cursor.string(), cursor.string(), cursor.u64())
        else {
            self.damage(
                at,
                DamageKind::Record,
                "unreadable attachment header",
                None,
                None,
                None,
            );
            return Ok(());
        };
        let data_at = cursor.at as u64;
        if data_at.checked_add(data_len).and_then(|e| e.checked_add(4)) != Some(length) {
            self.damage(
                at,
                DamageKind::Record,
                format!("attachment `{name}`: its data length disagrees with its record"),
                None,
                None,
                None,
            );
            return Ok(());
        }
        let listed = |a: &AttachmentInfo| a.name == name && a.log_time_ns == log_time_ns;
        if self.stats.attachments.iter().any(listed) {
            return Ok(());
        }
        if self.stats.attachments.len() >= MAX_ATTACHMENTS {
            let what = format!("more than {MAX_ATTACHMENTS} attachments: `{name}` not listed");
            self.damage(at, DamageKind::Limit, what, Some(0), None, None);
            return Ok(());
        }
        let kept: u64 = self
            .stats
            .attachments
            .iter()
            .filter_map(|a| a.data.as_ref())
            .map(|d| d.len() as u64)
            .sum();
        let mut info = AttachmentInfo {
            name,
            media_type,
            bytes: data_len,
            log_time_ns,
            data: None,
        };
        if data_len <= MAX_KEPT_ATTACHMENT_BYTES
            && kept + data_len <= MAX_KEPT_TOTAL_BYTES
            && is_kept_attachment(&info)
        {
            if prefix < length {
                self.input.seek(SeekFrom::Start(at + 9))?;
                self.read_body(length)?;
            }
            let body = std::mem::take(&mut self.record);
            match super::records::parse_record(op::ATTACHMENT, &body) {
                Ok(Record::Attachment { data, crc, .. }) => {
                    // The CRC covers every field before it.
                    let covered = &body[..body.len().saturating_sub(4)];
                    if crc != 0 && crc32fast::hash(covered) != crc {
                        self.damage(
                            at,
                            DamageKind::Record,
                            format!("attachment `{}`: CRC mismatch; not used", info.name),
                            Some(0),
                            None,
                            None,
                        );
                    } else {
                        info.data = Some(data.into_owned());
                    }
                }
                _ => self.damage(
                    at,
                    DamageKind::Record,
                    format!("attachment `{}` unreadable", info.name),
                    Some(0),
                    None,
                    None,
                ),
            }
            self.record = body;
        }
        self.stats.attachments.push(info);
        Ok(())
    }
}

/// Attachments shocklog can use: DBC, vehicle TOML, dyno CSV.
fn is_kept_attachment(info: &AttachmentInfo) -> bool {
    let name = info.name.to_ascii_lowercase();
    [".dbc", ".toml", ".csv", ".clicks"]
        .iter()
        .any(|ext| name.ends_with(ext))
}
