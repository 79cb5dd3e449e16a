//! What an MCAP file held and what could not be read: channels, attachments,
//! metadata, damage with what it cost.

use crate::table::format_seconds;
use serde::Serialize;
use std::collections::BTreeMap;

/// What an MCAP file held and what could not be read.
#[derive(Clone, Debug, Default, Serialize)]
pub struct McapStats {
    /// Message records read, on every channel.
    pub messages: u64,
    /// From the summary's statistics record, when the file has one.
    pub expected_messages: Option<u64>,
    /// Chunk records read.
    pub chunks: u64,
    /// The chunk compressions met (`zstd`, `lz4`; empty for uncompressed).
    pub compressions: Vec<String>,
    /// The summary section: `present`, `absent`, `footer only` or `damaged`.
    pub summary: &'static str,
    /// The header's profile (`ros2`, or empty).
    pub profile: String,
    /// The header's library: what wrote the file.
    pub library: String,
    /// Every channel, in the order declared.
    pub channels: Vec<ChannelStats>,
    /// Every attachment (the small useful ones with their content).
    pub attachments: Vec<AttachmentInfo>,
    /// Every metadata record.
    pub metadata: Vec<MetadataInfo>,
    /// Damage to the file: each with what it cost.
    pub damage: Vec<Damage>,
    /// Messages whose payload could not be decoded (each channel also counts its own).
    pub bad_payloads: u64,
    /// The first of them: which message, near which log time, what was wrong.
    pub bad_payload_examples: Vec<String>,
    /// Messages on skipped channels (unknown schema or encoding).
    pub skipped_messages: u64,
}

impl McapStats {
    /// Messages lost to damage, where known.
    pub fn lost_messages(&self) -> Option<u64> {
        match self.expected_messages {
            Some(expected) => Some(expected.saturating_sub(self.messages)),
            None => self
                .damage
                .iter()
                .map(|d| d.lost_messages)
                .try_fold(0u64, |sum, lost| lost.map(|n| sum + n)),
        }
    }

    /// Whether part of the file could not be read (exit code 3).
    pub fn is_damaged(&self) -> bool {
        !self.damage.is_empty() || self.bad_payloads > 0
    }
}

/// One channel of an MCAP file and how it was read.
#[derive(Clone, Debug, Serialize)]
pub struct ChannelStats {
    /// The channel id.
    pub id: u16,
    /// Its topic (`/can/can0`, `/POTS`).
    pub topic: String,
    /// Its message encoding (`shocklog.can_frame`, `cdr`, `json`).
    pub message_encoding: String,
    /// Its schema's name (empty when it has none).
    pub schema: String,
    /// How it is read: `raw frames`, `ROS 2 can_msgs/Frame`, `JSON`, or why it is skipped.
    pub read_as: String,
    /// Not read (its messages are counted only).
    pub skipped: bool,
    /// Messages on it.
    pub messages: u64,
    /// Those whose payload could not be decoded.
    pub bad_payloads: u64,
}

/// An attachment of an MCAP file.
#[derive(Clone, Debug, Serialize)]
pub struct AttachmentInfo {
    /// Its file name.
    pub name: String,
    /// Its media type (`application/x-dbc`, ...).
    pub media_type: String,
    /// Its size, bytes.
    pub bytes: u64,
    /// Its log time, ns.
    pub log_time_ns: u64,
    /// The content, for small attachments (DBC, vehicle, dyno CSV).
    #[serde(skip)]
    pub data: Option<Vec<u8>>,
}

/// A metadata record of an MCAP file.
#[derive(Clone, Debug, Serialize)]
pub struct MetadataInfo {
    /// The record's name (`shocklog` for what shocklog wrote).
    pub name: String,
    /// Its key -> value entries.
    pub entries: BTreeMap<String, String>,
}

/// One place an MCAP file is damaged, and what it cost.
#[derive(Clone, Debug, Serialize)]
pub struct Damage {
    /// File offset of the damaged record, bytes.
    pub offset: u64,
    /// What is wrong there and what was done about it.
    pub what: String,
    /// Messages lost here, where known (a CRC-failed chunk can still be counted).
    pub lost_messages: Option<u64>,
    /// Start of the log time range lost, ns, where known.
    pub lost_from_ns: Option<u64>,
    /// End of the log time range lost, ns, where known.
    pub lost_to_ns: Option<u64>,
}

impl Damage {
    /// One line for a warning.
    pub fn describe(&self) -> String {
        let mut s = format!("byte {}: {}", self.offset, self.what);
        if let Some(n) = self.lost_messages {
            s += &format!("; {n} messages lost");
        }
        match (self.lost_from_ns, self.lost_to_ns) {
            (Some(a), Some(b)) => {
                s += &format!(
                    " (log time {} to {} s)",
                    format_seconds(a as i64),
                    format_seconds(b as i64)
                )
            }
            (Some(a), None) => s += &format!(" (log time from {} s on)", format_seconds(a as i64)),
            _ => {}
        }
        s
    }
}

/// The attached file shocklog should use for `extension` (`.dbc`, `.toml`), if any.
pub fn attached<'s>(stats: &'s McapStats, extension: &str) -> Option<(&'s str, &'s [u8])> {
    stats
        .attachments
        .iter()
        .find(|a| a.name.to_ascii_lowercase().ends_with(extension) && a.data.is_some())
        .and_then(|a| Some((a.name.as_str(), a.data.as_deref()?)))
}
