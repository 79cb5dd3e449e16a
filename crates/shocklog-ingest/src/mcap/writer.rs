//! Writes MCAP: shocklog's raw-frame channel and, with a DBC, each message's decoded
//! signals as a JSON channel (a `jsonschema` schema per message, units in a `unit`
//! keyword), chunked (zstd by default), indexed, with the DBC and other files attached.
//! Foxglove opens the result and plots the JSON channels; shocklog reads the raw channel
//! back through the attached DBC. Used by `export -o X.mcap`, `simulate` and `capture`.

use super::codec::{self, DECODED_FROM, RAW_ENCODING};
use crate::dbc::Dbc;
use crate::frame::{Frame, FrameKind};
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
    /// The bus, in the raw channel's topic `/can/BUS`.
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

/// The JSON channel of one DBC message.
struct MessageChannel {
    id: u16,
    sequence: u32,
}

/// A streaming MCAP writer of CAN frames.
pub struct LogWriter<'d, W: Write + Seek> {
    out: mcap::Writer<W>,
    raw_channel: u16,
    raw_sequence: u32,
    dbc: Option<&'d Dbc>,
    raw_topic: String,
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
        let mut out = options.create(out)?;
        let raw_topic = format!("/can/{}", settings.bus);
        let raw_channel = out.add_channel(0, &raw_topic, RAW_ENCODING, &BTreeMap::new())?;
        let mut writer = LogWriter {
            out,
            raw_channel,
            raw_sequence: 0,
            dbc: None,
            raw_topic,
            channels: HashMap::new(),
            payload: Vec::with_capacity(128),
            values: Vec::new(),
            frames: 0,
        };
        if let Some((dbc, name, text)) = dbc {
            writer.dbc = Some(dbc);
            writer.attach(name, "application/x-dbc", text)?;
        }
        Ok(writer)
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
        self.payload.clear();
        codec::encode_raw(frame, &mut self.payload);
        self.out.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: self.raw_channel,
                sequence: self.raw_sequence,
                log_time,
                publish_time: log_time,
            },
            &self.payload,
        )?;
        self.raw_sequence = self.raw_sequence.wrapping_add(1);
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
        let metadata = BTreeMap::from([(DECODED_FROM.to_owned(), self.raw_topic.clone())]);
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
