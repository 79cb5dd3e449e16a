//! `shocklog capture --iface can0 [--dbc D] [--vehicle V] --out NAME.mcap [--candump
//! NAME.log] [--duration S] [--frames N] [--filter ID:MASK,..]`: SocketCAN into a
//! crash-safe MCAP, with a live view on a terminal.

use super::Outcome;
use anyhow::Context as _;
use shocklog_capture::live::LiveView;
use shocklog_capture::{self as capture, CaptureSettings, EndReason, Outputs, SyncedFile};
use shocklog_ingest::dbc::Dbc;
use shocklog_ingest::mcap::writer::{LogWriter, WriterSettings};
use shocklog_output::files;
use shocklog_output::terminal::{escape_message, Escaped};
use std::io::{IsTerminal as _, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

#[derive(Debug, clap::Args)]
pub struct CaptureArgs {
    /// The SocketCAN interface (`can0`, `vcan0`).
    #[arg(long, value_name = "IFACE")]
    pub iface: String,
    /// DBC: attached to the MCAP, decoded JSON channels written, pots shown live.
    #[arg(long, value_name = "FILE")]
    pub dbc: Option<PathBuf>,
    /// Vehicle file (its `[channels]` map names the pots for the live view); attached.
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
    /// The MCAP to write (chunks closed at least every second: a crash loses at most one).
    #[arg(long, value_name = "FILE.mcap")]
    pub out: PathBuf,
    /// Also write a `candump -l` text log, line by line.
    #[arg(long, value_name = "FILE.log")]
    pub candump: Option<PathBuf>,
    /// Stop after this many seconds.
    #[arg(long, value_name = "S", value_parser = positive_seconds, allow_hyphen_values = true)]
    pub duration: Option<f64>,
    /// Stop after this many frames.
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub frames: Option<u64>,
    /// Receive only these IDs: `ID` or `ID:MASK` in hex, comma separated (SocketCAN filter
    /// semantics; IDs over 7FF are extended).
    #[arg(long, value_delimiter = ',', value_name = "ID[:MASK]", value_parser = parse_filter)]
    pub filter: Vec<(u32, u32)>,
    /// Socket receive buffer, bytes (SO_RCVBUFFORCE when permitted).
    #[arg(long, value_name = "BYTES", default_value_t = 8 << 20, allow_hyphen_values = true)]
    pub receive_buffer: usize,
    /// No live view even on a terminal.
    #[arg(long)]
    pub no_live: bool,
}

fn positive_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 && s < 1e7 => Ok(s),
        _ => Err(format!("`{text}`: expected seconds above 0")),
    }
}

/// `123`, `123:7FF`, `1ABCDEF0:1FFFFFFF` (hex).
pub fn parse_filter(text: &str) -> Result<(u32, u32), String> {
    const EFF: u32 = 0x8000_0000;
    let (id, mask) = match text.split_once(':') {
        Some((id, mask)) => (id, Some(mask)),
        None => (text, None),
    };
    let hex = |s: &str| {
        u32::from_str_radix(s.trim(), 16)
            .map_err(|_| format!("`{text}`: expected hex `ID` or `ID:MASK`"))
    };
    let id = hex(id)?;
    if id > 0x1FFF_FFFF {
        return Err(format!("`{text}`: a CAN ID has at most 29 bits"));
    }
    let extended = id > 0x7FF;
    let mask = match mask {
        Some(m) => hex(m)?,
        None if extended => 0x1FFF_FFFF,
        None => 0x7FF,
    };
    // The EFF bit in both makes the filter tell standard from extended IDs.
    Ok(if extended {
        (id | EFF, mask | EFF)
    } else {
        (id, mask | EFF)
    })
}

/// Set by SIGINT and SIGTERM.
static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn request_stop(_: libc::c_int) {
    STOP.store(true, Ordering::Relaxed);
}

fn install_stop_handlers() -> anyhow::Result<()> {
    use nix::sys::signal::{sigaction, SaFlags, SigAction, SigHandler, SigSet, Signal};
    let action = SigAction::new(
        SigHandler::Handler(request_stop),
        SaFlags::empty(),
        SigSet::empty(),
    );
    for signal in [Signal::SIGINT, Signal::SIGTERM] {
        // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
        unsafe { sigaction(signal, &action) }.context("installing the Ctrl-C handler")?;
    }
    Ok(())
}

pub fn run(args: &CaptureArgs, out: &mut dyn Write) -> anyhow::Result<Outcome> {
    if args.out.extension().and_then(|e| e.to_str()) != Some("mcap") {
        anyhow::bail!(
            "`{}`: the capture is written as MCAP; name it `.mcap`",
            super::shown(&args.out)
        );
    }
    // Both outputs must be new: told before the socket opens or the MCAP is begun.
    for path in std::iter::once(&args.out).chain(args.candump.as_ref()) {
        if std::fs::symlink_metadata(path).is_ok() {
            return Err(files::Error::Exists { path: path.clone() }.into());
        }
    }
    let dbc_source = match &args.dbc {
        Some(path) => {
            let (dbc, bytes) = Dbc::load_with_bytes(path)?;
            super::log_input::warn_dbc(&dbc);
            let name = path
                .file_name()
                .map_or_else(|| "bus.dbc".into(), |n| n.to_string_lossy().into_owned());
            Some((dbc, name, bytes))
        }
        None => None,
    };
    let vehicle = super::load_vehicle(args.vehicle.as_deref())?;
    let source_settings = capture::socket::SocketSettings {
        filters: args.filter.clone(),
        receive_buffer: args.receive_buffer,
        poll: Duration::from_millis(100),
    };
    let mut source = capture::socket::SocketCanSource::open(&args.iface, &source_settings)?;
    install_stop_handlers()?;
    let shown = super::shown(&args.out).to_string();
    // Everything that can fail before the capture starts is done before its outputs
    // are created, and an output created by a step that then fails is removed: a
    // failed start leaves no file that would make the rerun refuse "exists already".
    let vehicle_attachment = match &args.vehicle {
        Some(path) => Some((
            path.file_name().map_or_else(
                || "vehicle.toml".into(),
                |n| n.to_string_lossy().into_owned(),
            ),
            super::read_again(path)?,
        )),
        None => None,
    };
    let mut created: Vec<PathBuf> = Vec::new();
    let started = (|| -> anyhow::Result<Outputs<_>> {
        let candump: Option<Box<dyn Write>> = match &args.candump {
            Some(path) => {
                let file = files::create_new_file(path)?;
                created.push(path.clone());
                Some(Box::new(std::io::LineWriter::new(file)))
            }
            None => None,
        };
        // Streamed in place (its closed chunks stay readable if the process dies), so
        // not renamed at the end: a new file, never an existing one or a symlink's
        // target.
        let file = files::create_new_file(&args.out)?;
        created.push(args.out.clone());
        let writer_settings = WriterSettings {
            bus: args.iface.clone(),
            ..WriterSettings::default()
        };
        let mut mcap = LogWriter::new(
            std::io::BufWriter::with_capacity(1 << 20, SyncedFile(file)),
            &writer_settings,
            dbc_source
                .as_ref()
                .map(|(d, n, b)| (d, n.as_str(), b.as_slice())),
        )?;
        if let Some((name, bytes)) = &vehicle_attachment {
            mcap.attach(name, "application/toml", bytes)?;
        }
        mcap.metadata(
            "shocklog",
            std::collections::BTreeMap::from([
                ("capture_iface".to_owned(), args.iface.clone()),
                (
                    "receive_buffer_bytes".to_owned(),
                    source.receive_buffer.to_string(),
                ),
            ]),
        )?;
        Ok(Outputs { mcap, candump })
    })();
    let mut outputs = match started {
        Ok(outputs) => outputs,
        Err(error) => {
            for path in &created {
                let _ = std::fs::remove_file(path);
            }
            return Err(error);
        }
    };
    let mut settings = CaptureSettings::new(&args.iface);
    settings.max_frames = args.frames;
    settings.duration = args.duration.map(Duration::from_secs_f64);
    let show_live =
        !args.no_live && std::io::stdout().is_terminal() && std::io::stderr().is_terminal();
    let mut live = LiveView::new(
        dbc_source.as_ref().map(|(d, ..)| d),
        vehicle.channels.as_ref(),
    );
    let mut last_draw = Instant::now();
    let mut drawn_lines = 0usize;
    diag!(
        "capturing `{}` into `{shown}` (receive buffer {} bytes); Ctrl-C to stop",
        Escaped(&args.iface),
        source.receive_buffer
    );
    let result = capture::run(
        &mut source,
        &mut outputs,
        &settings,
        &STOP,
        &mut |frame, decoded, report| {
            // The live statistics only feed the view: nothing to keep when it is off.
            if !show_live {
                return;
            }
            live.frame_decoded(frame, decoded);
            if last_draw.elapsed() >= Duration::from_millis(200) {
                // Signal names and units in the view come from the DBC.
                let text = escape_message(&live.render(report)).into_owned();
                // Redraw in place: up over the previous view, clear to the end.
                let mut err = std::io::stderr().lock();
                if drawn_lines > 0 {
                    let _ = write!(err, "\x1b[{drawn_lines}A\x1b[J");
                }
                let _ = err.write_all(text.as_bytes());
                drawn_lines = text.lines().count();
                last_draw = Instant::now();
            }
        },
    );
    // Finish the file whatever happened: what was captured stays readable.
    let finished = outputs
        .mcap
        .finish()
        .map_err(anyhow::Error::from)
        .and_then(|mut w| {
            w.flush()?;
            Ok(())
        });
    let report = result.with_context(|| format!("capturing from `{}`", args.iface))?;
    finished.with_context(|| format!("finishing `{shown}`"))?;
    writeln!(
        out,
        "{shown}\t{} frames\t{} error frames\t{} kernel drops\t{:.1} s\t{}",
        report.frames,
        report.error_frames,
        report
            .kernel_drops
            .map_or("n/a".to_owned(), |d| d.to_string()),
        report.wall_s,
        match &report.ended {
            EndReason::FrameCount => "frame count reached".to_owned(),
            EndReason::Duration => "duration reached".to_owned(),
            EndReason::Stopped => "stopped".to_owned(),
            EndReason::SourceClosed(why) => why.clone(),
        }
    )?;
    Ok(match report.ended {
        EndReason::SourceClosed(why) => {
            diag!("warning: the capture ended early: {why}; `{shown}` is complete up to there");
            Outcome::PartialInput
        }
        _ if report.kernel_drops.is_some_and(|d| d > 0) => {
            diag!(
                "warning: the kernel dropped {} frames (receive buffer {} bytes too small or the disk too slow)",
                report.kernel_drops.unwrap_or(0),
                source.receive_buffer
            );
            Outcome::PartialInput
        }
        _ => Outcome::Ok,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filters_parse_standard_and_extended_ids() {
        assert_eq!(parse_filter("123"), Ok((0x123, 0x8000_07FF)));
        assert_eq!(parse_filter("100:700"), Ok((0x100, 0x8000_0700)));
        assert_eq!(parse_filter("1ABCDEF0"), Ok((0x9ABC_DEF0, 0x9FFF_FFFF)));
        assert!(parse_filter("xyz").is_err());
        assert!(parse_filter("3FFFFFFF").is_err());
    }
}
