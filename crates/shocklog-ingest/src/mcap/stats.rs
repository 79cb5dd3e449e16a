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
    /// Damage to the file: each with what it cost; the first [`DAMAGE_PER_KIND`] of
    /// each kind.
    pub damage: Vec<Damage>,
    /// Damage past the first [`DAMAGE_PER_KIND`] of its kind: counted, not listed.
    pub more_damage: Vec<MoreDamage>,
    /// Messages whose payload could not be decoded (each channel also counts its own).
    pub bad_payloads: u64,
    /// The first of them: which message, near which log time, what was wrong.
    pub bad_payload_examples: Vec<String>,
    /// Messages on skipped channels (unknown schema or encoding).
    pub skipped_messages: u64,
    /// JSON signals renamed `prefix[ch ID].field` because another channel or the DBC
    /// had their name: one warning each, the first [`DAMAGE_PER_KIND`] listed.
    pub renamed_signals: Vec<String>,
    /// Renamed JSON signals past those listed.
    pub more_renamed_signals: u64,
}

/// Damage listed per kind; the rest of a kind is counted in one line.
pub const DAMAGE_PER_KIND: usize = 10;

impl McapStats {
    /// Messages lost to damage, where known.
    pub fn lost_messages(&self) -> Option<u64> {
        match self.expected_messages {
            Some(expected) => Some(expected.saturating_sub(self.messages)),
            None => self
                .damage
                .iter()
                .map(|d| d.lost_messages)
                .chain(self.more_damage.iter().map(|m| m.lost_messages))
                .try_fold(0u64, |sum, lost| lost.map(|n| sum.saturating_add(n))),
        }
    }

    /// Records damage: listed while its kind has fewer than [`DAMAGE_PER_KIND`],
    /// counted in [`McapStats::more_damage`] after that.
    pub(crate) fn add_damage(&mut self, damage: Damage) {
        let listed = self.damage.iter().filter(|d| d.kind == damage.kind).count();
        if listed < DAMAGE_PER_KIND {
            self.damage.push(damage);
            return;
        }
        match self.more_damage.iter_mut().find(|m| m.kind == damage.kind) {
            Some(more) => {
                more.count += 1;
                more.lost_messages = more
                    .lost_messages
                    .zip(damage.lost_messages)
                    .map(|(a, b)| a.saturating_add(b));
            }
            None => self.more_damage.push(MoreDamage {
                kind: damage.kind,
                count: 1,
                lost_messages: damage.lost_messages,
            }),
        }
    }

    /// One line per listed damage, then one per kind for the rest (`and 999990 more
    /// chunks with bad CRCs`).
    pub fn damage_lines(&self) -> Vec<String> {
        let mut lines: Vec<String> = self.damage.iter().map(Damage::describe).collect();
        lines.extend(self.more_damage_lines());
        lines
    }

    /// One line per kind of damage past the listed ones.
    pub fn more_damage_lines(&self) -> Vec<String> {
        self.more_damage
            .iter()
            .map(|more| {
                let mut line = format!("and {} more {}", more.count, more.kind.plural());
                if let Some(n) = more.lost_messages {
                    line += &format!("; {n} messages lost in them");
                }
                line
            })
            .collect()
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

/// What kind of damage: repeated damage of one kind is summarised in one line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DamageKind {
    /// Not an MCAP file, or the file ends early (a cut).
    Cut,
    /// A record whose length runs past the file or over the record limit.
    Framing,
    /// A chunk whose CRC does not match its records.
    ChunkCrc,
    /// A chunk that cannot be decompressed or split into records.
    Chunk,
    /// The summary section or the message count.
    Summary,
    /// A record that does not parse (schema, channel, metadata, attachment).
    Record,
    /// Something over one of the reader's limits (schemas, channels, JSON fields).
    Limit,
}

impl DamageKind {
    /// What many of them are called, for the summary line.
    pub fn plural(self) -> &'static str {
        match self {
            DamageKind::Cut => "cuts",
            DamageKind::Framing => "records with a bad length",
            DamageKind::ChunkCrc => "chunks with bad CRCs",
            DamageKind::Chunk => "damaged chunks",
            DamageKind::Summary => "summary problems",
            DamageKind::Record => "unreadable records",
            DamageKind::Limit => "records over a limit",
        }
    }
}

/// Damage of one kind past the first [`DAMAGE_PER_KIND`]: how much, what it cost.
#[derive(Clone, Debug, Serialize)]
pub struct MoreDamage {
    /// Its kind.
    pub kind: DamageKind,
    /// How many more.
    pub count: u64,
    /// Messages lost in them, where every one of them knows.
    pub lost_messages: Option<u64>,
}

/// One place an MCAP file is damaged, and what it cost.
#[derive(Clone, Debug, Serialize)]
pub struct Damage {
    /// Its kind.
    pub kind: DamageKind,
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
