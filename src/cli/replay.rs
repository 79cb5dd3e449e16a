//! `shocklog replay LOG --iface vcan0 [--speed X]`: plays a candump, ASC or MCAP log onto
//! a SocketCAN interface with its original timing, X times faster (0: as fast as the
//! interface takes them).

use super::log_input;
use super::Outcome;
use anyhow::Context as _;
use shocklog_capture::socket::SocketCanSender;
use shocklog_output::terminal::Escaped;
use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};

#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The log: candump, Vector ASC, PEAK TRC or MCAP.
    pub log: PathBuf,
    /// The SocketCAN interface to send on.
    #[arg(long, value_name = "IFACE")]
    pub iface: String,
    /// Time scale: 1 the original timing, 2 twice as fast, 0 as fast as possible.
    #[arg(
        long,
        value_name = "X",
        default_value_t = 1.0,
        value_parser = speed,
        allow_hyphen_values = true
    )]
    pub speed: f64,
}

fn speed(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!(
            "`{text}`: expected a speed of 0 (as fast as possible) or more"
        )),
    }
}

pub fn run(args: &ReplayArgs, out: &mut dyn Write) -> anyhow::Result<Outcome> {
    // The log first: a missing or unreadable one is named before the bus is opened.
    // Opened once: a log from a pipe or a FIFO cannot be opened twice.
    let log = shocklog_ingest::OpenLog::open(&args.log)?;
    if !log.format().carries_frames() {
        anyhow::bail!(
            "`{}` is a {}: replay sends CAN frames, and it has none",
            super::shown(&args.log),
            log.format().as_str()
        );
    }
    let mut sender = SocketCanSender::open(&args.iface)?;
    let started = Instant::now();
    let mut first_ns: Option<i64> = None;
    let mut sent = 0u64;
    let mut failure: Option<std::io::Error> = None;
    let options = shocklog_ingest::ReadOptions::default();
    let stats = log.read_frames(&options, &mut |frame| {
        if failure.is_some() {
            return;
        }
        let first = *first_ns.get_or_insert(frame.timestamp_ns);
        if args.speed > 0.0 {
            let due = Duration::from_secs_f64(
                (frame.timestamp_ns.saturating_sub(first).max(0) as f64 * 1e-9) / args.speed,
            );
            if let Some(wait) = due.checked_sub(started.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        match sender.send(frame) {
            Ok(()) => sent += 1,
            Err(error) => failure = Some(error),
        }
    })?;
    if let Some(error) = failure {
        return Err(error)
            .with_context(|| format!("sending on `{}` after {sent} frames", args.iface));
    }
    writeln!(
        out,
        "{}\t{sent} frames sent on {}\t{:.2} s",
        super::shown(&args.log),
        Escaped(&args.iface),
        started.elapsed().as_secs_f64()
    )?;
    Ok(log_input::report_losses(&stats))
}
