//! The log formats shocklog reads, told from a file's content, never its name.

use crate::asc::AscParser;
use crate::candump::{parse_log_line, parse_stdout_line, Record, StdoutRecord};
use crate::csv::looks_like_csv;
use crate::motec::looks_like_ld;
use crate::trc::TrcParser;

/// Bytes of a file's start that detection looks at.
pub(crate) const DETECT_BYTES: usize = 64 * 1024;

/// A log format, told from the file's content. Each has one reader; the crate's
/// `read` functions dispatch on it, and [`crate::OpenLog::open`] tells a file's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LogFormat {
    /// `candump -l` / `-L`: `(1436509053.850870) can0 123#DEADBEEF`.
    CandumpLog,
    /// candump's default stdout format: `  can0  123   [4]  DE AD BE EF`.
    CandumpStdout,
    /// Vector ASC.
    Asc,
    /// PEAK PCAN-View / PCAN-Explorer trace, file versions 1.0 to 2.1 ([`crate::trc`]).
    Trc,
    /// Vector BLF, CAN frames in zlib log containers ([`crate::blf`]).
    Blf,
    /// MCAP: shocklog's raw-frame channel, ROS 2 CAN frames, JSON channels.
    Mcap,
    /// ASAM MDF 4 (`.mf4`): CAN bus logging and value channels ([`crate::mdf4`]).
    Mdf4,
    /// CSV: MoTeC i2 / AiM exports or plain, one column per signal ([`crate::csv`]).
    Csv,
    /// MoTeC `.ld`, one signal per channel ([`crate::motec`]).
    MotecLd,
}

impl LogFormat {
    /// The name shown to users: `candump log`, `MCAP`, ...
    pub fn as_str(self) -> &'static str {
        match self {
            LogFormat::CandumpLog => "candump log",
            LogFormat::CandumpStdout => "candump stdout",
            LogFormat::Asc => "Vector ASC",
            LogFormat::Trc => "PEAK TRC",
            LogFormat::Blf => "Vector BLF",
            LogFormat::Mcap => "MCAP",
            LogFormat::Mdf4 => "MDF4",
            LogFormat::Csv => "CSV",
            LogFormat::MotecLd => "MoTeC ld",
        }
    }

    /// Whether the log holds CAN frames (decoded through a DBC, exported to MCAP,
    /// replayed); a CSV's columns and a MoTeC log's channels are signals already.
    pub fn carries_frames(self) -> bool {
        !matches!(self, LogFormat::Csv | LogFormat::MotecLd)
    }

    /// What a log of this format has for signals, for messages: `columns`, `channels`.
    pub fn signals_are(self) -> &'static str {
        match self {
            LogFormat::Csv => "columns",
            LogFormat::MotecLd | LogFormat::Mcap => "channels",
            _ => "decoded frames",
        }
    }

    /// Tells the format from a file's first bytes (64 KiB are plenty); `Err` says what
    /// they looked like instead.
    pub fn detect(head: &[u8]) -> Result<LogFormat, String> {
        if head.starts_with(b"\x89MCAP") {
            return Ok(LogFormat::Mcap);
        }
        if looks_like_ld(head) {
            return Ok(LogFormat::MotecLd);
        }
        if head.starts_with(b"LOGG") {
            return Ok(LogFormat::Blf);
        }
        if crate::mdf4::detect(head) {
            return Ok(LogFormat::Mdf4);
        }
        if head.is_empty() {
            return Err("it is empty".into());
        }
        let mut binary = 0usize;
        for line in head.split(|&b| b == b'\n').take(200) {
            let text = line.trim_ascii();
            if text.is_empty() || text.starts_with(b"#") {
                continue;
            }
            if text
                .iter()
                .any(|&b| b == 0 || (b < 0x20 && b != b'\t' && b != b'\r'))
            {
                binary += 1;
                continue;
            }
            let lower = text.to_ascii_lowercase();
            if [";$fileversion", ";$starttime", ";$columns"]
                .iter()
                .any(|p| lower.starts_with(p.as_bytes()))
            {
                return Ok(LogFormat::Trc);
            }
            // Version 1.0 has no header: its lines start `N)`.
            if text
                .split(u8::is_ascii_whitespace)
                .next()
                .is_some_and(|n| n.ends_with(b")"))
                && matches!(TrcParser::default().parse_line(text), Record::Frame(_))
            {
                return Ok(LogFormat::Trc);
            }
            if [
                "date ",
                "base ",
                "begin triggerblock",
                "// version",
                "internal events",
                "no internal events",
            ]
            .iter()
            .any(|p| lower.starts_with(p.as_bytes()))
            {
                return Ok(LogFormat::Asc);
            }
            if matches!(parse_log_line(text), Record::Frame(_)) {
                return Ok(LogFormat::CandumpLog);
            }
            if matches!(parse_stdout_line(text), StdoutRecord::Frame { .. }) {
                return Ok(LogFormat::CandumpStdout);
            }
            if matches!(AscParser::default().parse_line(text), Record::Frame(_)) {
                return Ok(LogFormat::Asc);
            }
        }
        // No CAN frame anywhere: CSV, when it looks like delimited text.
        if looks_like_csv(head) {
            return Ok(LogFormat::Csv);
        }
        Err(if binary > 0 {
            "it looks binary and has no recognisable line".into()
        } else {
            "no line in its first kilobytes is a CAN frame in a known format".into()
        })
    }
}
