//! Writes MCAP: shocklog's raw-frame channel and, with a DBC, each message's decoded
//! signals as a JSON channel (a `jsonschema` schema per message, units in a `unit`
//! keyword), chunked (zstd by default), indexed, with the DBC and other files attached.
//! Foxglove opens the result and plots the JSON channels; shocklog reads the raw channel
//! back through the attached DBC. Used by `export -o X.mcap`, `simulate` and `capture`.

use super::codec::{self, DECODED_FROM, RAW_ENCODING};
use crate::dbc::Dbc;
use crate::frame::{Bus, Frame, FrameKind};
use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};
use std::io::{Seek, Write};

/// Why an MCAP could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The `mcap` writer failed (I/O, most often).
    #[error("writing MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    /// A frame timestamped before 1970 (ns): MCAP log times are unsigned.
    #[error("frame at {0} ns: MCAP log times cannot be negative")]
    NegativeTime(i64),
}

/// How the file is chunked.
#[derive(Clone, Debug)]
pub struct WriterSettings {
    /// `None` writes uncompressed chunks.
    pub compression: Option<mcap::Compression>,
    /// Bytes of records per chunk before it is closed.
    pub chunk_bytes: u64,
    /// The bus of frames that name none, in the raw channel's topic `/can/BUS`; its
    /// channel is declared up front. Empty: no channel up front, each bus's channel
    /// declared with its first frame (frames that name no bus then go to `/can/can0`).
    /// Frames that name a bus always go to that bus's channel.
    pub bus: String,
}

impl Default for WriterSettings {
    fn default() -> Self {
        WriterSettings {
            compression: Some(mcap::Compression::Zstd),
            chunk_bytes: 1 << 20,
            bus: "can0".into(),
        }
    }
}

/// The raw-frame channel of one bus.
struct RawChannel {
    id: u16,
    sequence: u32,
    topic: String,
}

/// The JSON channel of one DBC message.
struct MessageChannel {
    id: u16,
    sequence: u32,
}

/// The bus frames go to when neither they nor the settings name one.
const DEFAULT_BUS: &str = "can0";

/// A streaming MCAP writer of CAN frames.
pub struct LogWriter<'d, W: Write + Seek> {
    out: mcap::Writer<W>,
    /// The bus of frames that name none.
    default_bus: Bus,
    /// The raw-frame channel of each bus: one per bus, `/can/BUS`.
    raw_channels: HashMap<Bus, RawChannel>,
    /// The bus of the last frame written (a new JSON channel names its raw topic).
    raw_bus: Bus,
    dbc: Option<&'d Dbc>,
    channels: HashMap<u32, MessageChannel>,
    payload: Vec<u8>,
    values: Vec<(usize, f64)>,
    /// Frames written so far.
    pub frames: u64,
}

impl<'d, W: Write + Seek> LogWriter<'d, W> {
    /// Starts a file; with `dbc` (and its text) the DBC is attached and every decoded
    /// message also goes to its JSON channel.
    pub fn new(
        out: W,
        settings: &WriterSettings,
        dbc: Option<(&'d Dbc, &str, &[u8])>,
    ) -> Result<Self, WriteError> {
        let options = mcap::WriteOptions::new()
            .compression(settings.compression)
            .chunk_size(Some(settings.chunk_bytes))
            .profile("")
            .library(format!(
                "shocklog {} ({})",
                env!("CARGO_PKG_VERSION"),
                mcap::LIBRARY_IDENTIFIER
            ));
        let out = options.create(out)?;
        let named = Bus::new(settings.bus.as_bytes()).filter(|b| !b.is_empty());
        let default_bus = named
            .or_else(|| Bus::new(DEFAULT_BUS.as_bytes()))
            .unwrap_or_default();
        let mut writer = LogWriter {
            out,
            default_bus,
            raw_channels: HashMap::new(),
            raw_bus: default_bus,
            dbc: None,
            channels: HashMap::new(),
            payload: Vec::with_capacity(128),
            values: Vec::new(),
            frames: 0,
        };
        if named.is_some() {
            writer.declare_raw(default_bus)?;
        }
        if let Some((dbc, name, text)) = dbc {
            writer.dbc = Some(dbc);
            writer.attach(name, "application/x-dbc", text)?;
        }
        Ok(writer)
    }

    /// Declares the raw-frame channel `/can/BUS` of `bus`.
    fn declare_raw(&mut self, bus: Bus) -> Result<(), WriteError> {
        let topic = format!("/can/{}", bus.as_str());
        let id = self
            .out
            .add_channel(0, &topic, RAW_ENCODING, &BTreeMap::new())?;
        self.raw_channels.insert(
            bus,
            RawChannel {
                id,
                sequence: 0,
                topic,
            },
        );
        Ok(())
    }

    /// The channel id and next sequence number of `bus`'s raw channel (declared on its
    /// first frame).
    fn next_raw(&mut self, bus: Bus) -> Result<(u16, u32), WriteError> {
        if !self.raw_channels.contains_key(&bus) {
            self.declare_raw(bus)?;
        }
        self.raw_bus = bus;
        Ok(match self.raw_channels.get_mut(&bus) {
            Some(channel) => {
                let taken = (channel.id, channel.sequence);
                channel.sequence = channel.sequence.wrapping_add(1);
                taken
            }
            // declare_raw inserted it.
            None => (0, 0),
        })
    }

    /// Attaches a file (vehicle TOML, dyno CSV, ...).
    pub fn attach(&mut self, name: &str, media_type: &str, data: &[u8]) -> Result<(), WriteError> {
        self.out.attach(&mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: name.to_owned(),
            media_type: media_type.to_owned(),
            data: Cow::Borrowed(data),
        })?;
        Ok(())
    }

    /// Writes a metadata record.
    pub fn metadata(
        &mut self,
        name: &str,
        entries: BTreeMap<String, String>,
    ) -> Result<(), WriteError> {
        self.out.write_metadata(&mcap::records::Metadata {
            name: name.to_owned(),
            metadata: entries,
        })?;
        Ok(())
    }

    /// Writes one frame: raw, then decoded when the DBC knows its ID.
    pub fn frame(&mut self, frame: &Frame) -> Result<(), WriteError> {
        let log_time = u64::try_from(frame.timestamp_ns)
            .map_err(|_| WriteError::NegativeTime(frame.timestamp_ns))?;
        let bus = if frame.bus.is_empty() {
            self.default_bus
        } else {
            frame.bus
        };
        let (channel_id, sequence) = self.next_raw(bus)?;
        self.payload.clear();
        codec::encode_raw(frame, &mut self.payload);
        self.out.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id,
                sequence,
                log_time,
                publish_time: log_time,
            },
            &self.payload,
        )?;
        self.frames += 1;
        self.values.clear();
        if frame.kind == FrameKind::Data {
            self.decoded(frame, log_time)?;
        }
        Ok(())
    }

    fn decoded(&mut self, frame: &Frame, log_time: u64) -> Result<(), WriteError> {
        let Some(dbc) = self.dbc else {
            return Ok(());
        };
        let key = frame.key();
        let values = &mut self.values;
        if dbc
            .decode(key, frame.payload(), |index, value| {
                values.push((index, value))
            })
            .is_none()
        {
            return Ok(());
        }
        if !self.channels.contains_key(&key) {
            let channel = self.json_channel(dbc, key)?;
            self.channels.insert(key, channel);
        }
        self.payload.clear();
        self.payload.push(b'{');
        for (n, &(index, value)) in self.values.iter().enumerate() {
            if n > 0 {
                self.payload.push(b',');
            }
            let name = &dbc.signals[index].signal;
            // Names and finite numbers cannot fail to serialise; NaN becomes null.
            let _ = serde_json::to_writer(&mut self.payload, name);
            self.payload.push(b':');
            let _ = serde_json::to_writer(&mut self.payload, &value);
        }
        self.payload.push(b'}');
        let Some(channel) = self.channels.get_mut(&key) else {
            return Ok(());
        };
        self.out.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: channel.id,
                sequence: channel.sequence,
                log_time,
                publish_time: log_time,
            },
            &self.payload,
        )?;
        channel.sequence = channel.sequence.wrapping_add(1);
        Ok(())
    }

    /// The channel `/MESSAGE` with a JSON schema listing the message's signals.
    fn json_channel(&mut self, dbc: &Dbc, key: u32) -> Result<MessageChannel, WriteError> {
        let message = dbc
            .message_names
            .get(&key)
            .cloned()
            .unwrap_or_else(|| format!("ID_{}", crate::frame::format_key(key)));
        let mut properties = serde_json::Map::new();
        for signal in dbc.signals.iter().filter(|s| s.key == key) {
            let mut property = serde_json::Map::new();
            property.insert("type".into(), "number".into());
            if !signal.unit.is_empty() {
                property.insert("unit".into(), signal.unit.clone().into());
                property.insert(
                    "description".into(),
                    format!("unit: {}", signal.unit).into(),
                );
            }
            properties.insert(signal.signal.clone(), property.into());
        }
        let schema = serde_json::json!({
            "type": "object",
            "title": message,
            "properties": properties,
        });
        let schema_bytes = serde_json::to_vec(&schema).unwrap_or_default();
        let schema_id = self.out.add_schema(&message, "jsonschema", &schema_bytes)?;
        let raw_topic = self
            .raw_channels
            .get(&self.raw_bus)
            .map(|c| c.topic.clone())
            .unwrap_or_default();
        let metadata = BTreeMap::from([(DECODED_FROM.to_owned(), raw_topic)]);
        let id = self
            .out
            .add_channel(schema_id, &format!("/{message}"), "json", &metadata)?;
        Ok(MessageChannel { id, sequence: 0 })
    }

    /// The signals decoded from the last frame written: (DBC signal index, value). The
    /// live view reads them instead of decoding every frame a second time.
    pub fn decoded_values(&self) -> &[(usize, f64)] {
        &self.values
    }

    /// Closes the open chunk, so a crash from here on loses nothing written so far.
    pub fn end_chunk(&mut self) -> Result<(), WriteError> {
        self.out.flush()?;
        Ok(())
    }

    /// The output as it stands, without the summary and footer: what a crash leaves
    /// (the closed chunks and whatever of the open one reached the output).
    pub fn abandon(self) -> W {
        self.out.into_inner()
    }

    /// Writes the summary and footer; returns the output.
    pub fn finish(mut self) -> Result<W, WriteError> {
        self.out.finish()?;
        Ok(self.out.into_inner())
    }
}
