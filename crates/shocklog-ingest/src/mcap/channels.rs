//! Channels and their messages: raw CAN frames and ROS 2 frames to the sink, JSON
//! numeric fields to signals, everything else counted as skipped.

use super::codec::{self, RosFrame};
use super::json::{schema_units, visit_numbers, JsonChannel, Units};
use super::reader::{NameOwner, Reader};
use super::records::{shown_name, MAX_CHANNELS, MAX_JSON_BYTES, MAX_JSON_SIGNALS, MAX_TOPIC_BYTES};
use super::stats::{ChannelStats, DamageKind, DAMAGE_PER_KIND};
use crate::frame::Bus;
use crate::stats::EXAMPLES;
use crate::table::{format_seconds, SignalData};
use std::collections::HashMap;
use std::io::{Read, Seek};
use std::sync::Arc;

/// How a channel's messages are read.
#[derive(Debug)]
pub(super) enum ChannelKind {
    /// shocklog's raw-frame encoding, on the bus its topic names.
    Raw(Bus),
    /// ROS 2 CAN frames in CDR.
    Ros(RosFrame),
    /// JSON: numeric fields become signals.
    Json(JsonChannel),
    /// Anything else: messages counted only.
    Skipped,
}

/// The bus of a raw-frame channel: its topic's last part (`/can/vcan0` -> `vcan0`);
/// none when that is longer than a bus name can be.
fn topic_bus(topic: &str) -> Bus {
    let name = topic.rsplit('/').next().unwrap_or_default();
    Bus::new(name.as_bytes()).unwrap_or_default()
}

impl<R: Read + Seek> Reader<'_, '_, R> {
    /// Counts a message whose payload could not be read, keeping the first reasons.
    fn bad_payload(&mut self, slot: Option<usize>, reason: &str) {
        self.stats.bad_payloads += 1;
        if let Some(channel) = slot.and_then(|s| self.stats.channels.get_mut(s)) {
            channel.bad_payloads += 1;
        }
        if self.stats.bad_payload_examples.len() < EXAMPLES {
            let at = self.last_log_time.map_or("start".to_owned(), |t| {
                format!("{} s", format_seconds(t as i64))
            });
            self.stats.bad_payload_examples.push(format!(
                "message {} (near {at}): {reason}",
                self.stats.messages
            ));
        }
    }

    /// Declares a channel (once: chunks and the summary repeat them) and decides how
    /// its messages are read.
    pub(super) fn channel(&mut self, at: u64, c: mcap::records::Channel) {
        if self.channel_slot.contains_key(&c.id) || self.unread_channels.contains(&c.id) {
            return;
        }
        let over = if c.topic.len() > MAX_TOPIC_BYTES {
            Some(format!(
                "its topic of {} bytes is over the {MAX_TOPIC_BYTES}-byte limit",
                c.topic.len()
            ))
        } else if self.stats.channels.len() >= MAX_CHANNELS {
            Some(format!("the file has more than {MAX_CHANNELS} channels"))
        } else {
            None
        };
        if let Some(why) = over {
            self.unread_channels.insert(c.id);
            let what = format!("channel {}: {why}; its messages are skipped", c.id);
            self.damage(at, DamageKind::Limit, what, None, None, None);
            return;
        }
        // The schema's name is shared, not copied: thousands of channels may point at
        // one schema with a name of megabytes.
        let (schema_name, schema_shown, is_jsonschema) = match self.schemas.get(&c.schema_id) {
            Some(s) => (s.name.clone(), s.shown.clone(), s.encoding == "jsonschema"),
            None => (Arc::from(""), Arc::from(""), false),
        };
        let derived = c.metadata.contains_key(codec::DECODED_FROM);
        let (kind, read_as) = if c.message_encoding == codec::RAW_ENCODING {
            (
                ChannelKind::Raw(topic_bus(&c.topic)),
                "raw CAN frames".to_owned(),
            )
        } else if c.message_encoding == "cdr" {
            match RosFrame::from_schema(&schema_name) {
                Some(ros) => (
                    ChannelKind::Ros(ros),
                    format!("ROS 2 {schema_shown} frames"),
                ),
                None => (
                    ChannelKind::Skipped,
                    format!("skipped: CDR schema `{schema_shown}` is not a CAN frame"),
                ),
            }
        } else if c.message_encoding == "json" {
            if derived && self.sink.has_dbc() {
                (
                    ChannelKind::Skipped,
                    "skipped: decoded copy of raw frames that are decoded with the DBC".to_owned(),
                )
            } else {
                let units = if is_jsonschema {
                    self.schema_units(at, c.schema_id)
                } else {
                    Arc::new(Units::new())
                };
                let prefix = c.topic.trim_start_matches('/').replace('/', ".");
                (
                    ChannelKind::Json(JsonChannel {
                        prefix,
                        id: c.id,
                        units,
                        signals: HashMap::new(),
                        over_limit: false,
                    }),
                    "JSON numeric fields".to_owned(),
                )
            }
        } else {
            (
                ChannelKind::Skipped,
                format!(
                    "skipped: message encoding `{}` is not read",
                    shown_name(&c.message_encoding)
                ),
            )
        };
        let skipped = matches!(kind, ChannelKind::Skipped);
        let slot = self.stats.channels.len();
        self.channel_slot.insert(c.id, slot);
        self.stats.channels.push(ChannelStats {
            id: c.id,
            topic: shown_name(&c.topic),
            message_encoding: shown_name(&c.message_encoding),
            schema: schema_shown.to_string(),
            read_as,
            skipped,
            messages: 0,
            bad_payloads: 0,
        });
        self.kinds.push(Some(kind));
    }

    /// The units of schema `id` (a `jsonschema`), parsed on first use and shared by
    /// every channel of the schema: its data is parsed once, then dropped. Data over
    /// [`MAX_JSON_BYTES`] is not parsed (the parsed value takes tens of times its text):
    /// damage of kind `Limit`, the channels read without units.
    fn schema_units(&mut self, at: u64, id: u16) -> Arc<Units> {
        let Some(schema) = self.schemas.get_mut(&id) else {
            return Arc::new(Units::new());
        };
        if let Some(units) = &schema.units {
            return units.clone();
        }
        let data = std::mem::take(&mut schema.data);
        let over = data.len() > MAX_JSON_BYTES;
        let units = Arc::new(if over {
            Units::new()
        } else {
            schema_units(&data)
        });
        schema.units = Some(units.clone());
        if over {
            let what = format!(
                "schema {id}: its JSON schema of {} bytes is over the {MAX_JSON_BYTES}-byte limit; its channels are read without units",
                data.len()
            );
            self.damage(at, DamageKind::Limit, what, Some(0), None, None);
        }
        units
    }

    /// The DBC's signal names, so that a JSON field never makes a second series of the
    /// same name (added once, before the first JSON signal).
    fn know_dbc_names(&mut self) {
        if self.dbc_names_known {
            return;
        }
        self.dbc_names_known = true;
        if !self.sink.has_dbc() {
            return;
        }
        for (index, signal) in self.sink.table.signals.iter().enumerate() {
            let owner = NameOwner {
                index,
                channel: None,
            };
            self.signal_names
                .entry(signal.name.clone())
                .or_insert(owner);
        }
    }

    /// One message record: its channel's kind says where the payload goes.
    #[inline]
    pub(super) fn message(&mut self, body: &[u8]) {
        self.stats.messages += 1;
        let Some((header, data)) = body.split_first_chunk::<22>() else {
            self.bad_payload(None, "message record shorter than its header");
            return;
        };
        let channel_id = u16::from_le_bytes([header[0], header[1]]);
        let log_time = u64::from_le_bytes(header[6..14].try_into().unwrap_or_default());
        self.last_log_time = Some(log_time);
        let Some(&slot) = self.channel_slot.get(&channel_id) else {
            if self.unread_channels.contains(&channel_id) {
                self.stats.skipped_messages += 1;
            } else {
                self.bad_payload(None, "message on a channel never declared");
            }
            return;
        };
        self.stats.channels[slot].messages += 1;
        let Ok(time_ns) = i64::try_from(log_time) else {
            self.bad_payload(Some(slot), "log time past the year 2262");
            return;
        };
        let mut kind = self.kinds[slot].take();
        match &mut kind {
            Some(ChannelKind::Raw(bus)) => match codec::decode_raw(data, time_ns) {
                Ok(mut frame) => {
                    frame.bus = *bus;
                    self.sink.frame(&frame)
                }
                Err(reason) => self.bad_payload(Some(slot), reason),
            },
            Some(ChannelKind::Ros(ros)) => match ros.decode(data, time_ns) {
                Ok(frame) => self.sink.frame(&frame),
                Err(reason) => self.bad_payload(Some(slot), reason),
            },
            Some(ChannelKind::Json(json)) => self.json(slot, json, data, time_ns),
            Some(ChannelKind::Skipped) | None => self.stats.skipped_messages += 1,
        }
        self.kinds[slot] = kind;
    }

    /// A JSON payload's numbers, each to its signal (made on first sight).
    fn json(&mut self, slot: usize, channel: &mut JsonChannel, data: &[u8], time_ns: i64) {
        if data.len() > MAX_JSON_BYTES {
            let reason = format!(
                "JSON payload of {} bytes, over the {MAX_JSON_BYTES}-byte limit",
                data.len()
            );
            self.bad_payload(Some(slot), &reason);
            return;
        }
        let value: serde_json::Value = match serde_json::from_slice(data) {
            Ok(v) => v,
            Err(_) => {
                self.bad_payload(Some(slot), "JSON payload does not parse");
                return;
            }
        };
        self.know_dbc_names();
        let mut path = String::new();
        let mut names = JsonNames {
            signals: &mut self.sink.table.signals,
            owners: &mut self.signal_names,
            made: &mut self.json_signals,
            stats: &mut self.stats,
        };
        let mut dropped = false;
        visit_numbers(&value, &mut path, 0, &mut |field, number| {
            let index = match channel.signals.get(field) {
                Some(&i) => i,
                None => {
                    let Some(i) = names.make(channel, slot, field) else {
                        dropped = true;
                        return;
                    };
                    channel.signals.insert(field.to_owned(), i);
                    i
                }
            };
            names.signals[index].push(time_ns, number);
        });
        if dropped && !channel.over_limit {
            channel.over_limit = true;
            let what = format!(
                "channel `{}`: JSON fields past the {MAX_JSON_SIGNALS}-signal limit are not read",
                self.stats.channels[slot].topic
            );
            let (offset, from) = (self.record_at, self.last_log_time);
            self.damage(offset, DamageKind::Limit, what, None, from, None);
        }
    }
}

/// What a JSON field's new signal is checked against and added to.
struct JsonNames<'r> {
    signals: &'r mut Vec<SignalData>,
    owners: &'r mut HashMap<String, NameOwner>,
    /// JSON signals made so far.
    made: &'r mut usize,
    stats: &'r mut super::stats::McapStats,
}

impl JsonNames<'_> {
    /// The signal of `field` on `channel` (at `slot`): `prefix.field`, or, when another
    /// channel or the DBC has that name, `prefix[ch ID].field` with a warning. `None`
    /// past [`MAX_JSON_SIGNALS`].
    fn make(&mut self, channel: &JsonChannel, slot: usize, field: &str) -> Option<usize> {
        let plain = format!("{}.{field}", channel.prefix);
        let taken_by = match self.owners.get(&plain) {
            // Two fields of one channel can make one name (`a.b` and `a` {"b"}): one
            // series, as within a JSON document.
            Some(owner) if owner.channel == Some(channel.id) => return Some(owner.index),
            Some(owner) => Some(owner.channel),
            None => None,
        };
        if *self.made >= MAX_JSON_SIGNALS {
            return None;
        }
        let name = match taken_by {
            None => plain,
            Some(other) => {
                let name = self.qualified(channel, field);
                self.warn(channel, slot, field, &plain, other, &name);
                name
            }
        };
        let unit = channel.units.get(field).cloned().unwrap_or_default();
        self.signals.push(SignalData::new(name.clone(), unit));
        let index = self.signals.len() - 1;
        let owner = NameOwner {
            index,
            channel: Some(channel.id),
        };
        self.owners.insert(name, owner);
        *self.made += 1;
        Some(index)
    }

    /// `prefix[ch ID].field`, the form of the DBC's `MESSAGE[0xID].SIGNAL`; numbered
    /// (`prefix[ch ID 2].field`) in the odd case that a field spelt that too.
    fn qualified(&self, channel: &JsonChannel, field: &str) -> String {
        let prefix = &channel.prefix;
        let id = channel.id;
        let mut name = format!("{prefix}[ch {id}].{field}");
        let mut n = 2u64;
        while self.owners.contains_key(&name) {
            name = format!("{prefix}[ch {id} {n}].{field}");
            n += 1;
        }
        name
    }

    /// One warning per name taken, the first [`DAMAGE_PER_KIND`] listed.
    fn warn(
        &mut self,
        channel: &JsonChannel,
        slot: usize,
        field: &str,
        plain: &str,
        other: Option<u16>,
        name: &str,
    ) {
        if self.stats.renamed_signals.len() >= DAMAGE_PER_KIND {
            self.stats.more_renamed_signals += 1;
            return;
        }
        let topic = &self.stats.channels[slot].topic;
        let owner = match other {
            Some(id) => format!("channel {id}"),
            None => "the DBC".to_owned(),
        };
        self.stats.renamed_signals.push(format!(
            "channel {} `{topic}`: JSON field `{}` would make signal `{}`, a name {owner} already has; it is named `{}`",
            channel.id,
            shown_name(field),
            shown_name(plain),
            shown_name(name)
        ));
    }
}
