//! `shocklog inspect LOG [--dbc D] [--json]`: what a log holds: messages and signals with
//! counts, rates, spans, gaps, ranges and units, and what could not be read.
//!
//! Every string from the log (names, topics, schemas, metadata, units, reasons quoting a
//! line) goes through [`escape`] in the text form, before the table measures it; the
//! JSON form keeps them as they are, JSON-escaped by serde.

use super::design::fmt_num;
use super::log_input::{self, LogArgs};
use super::Outcome;
use shocklog_ingest::dbc::Dbc;
use shocklog_ingest::frame::format_key;
use shocklog_ingest::table::span_ns;
use shocklog_ingest::{Ingest, OpenLog};
use shocklog_output::terminal::{escape, escape_json, escape_message, Escaped};
use shocklog_report::table::Table;
use std::io::Write;

#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    #[command(flatten)]
    pub input: LogArgs,
    /// One JSON object on stdout instead of tables.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &InspectArgs, out: &mut dyn Write) -> anyhow::Result<Outcome> {
    let log = OpenLog::open(&args.input.log)?;
    let dbc = log_input::dbc_for_log(
        &log,
        args.input.dbc.as_deref(),
        log_input::mcap_catalog(&log)?.as_ref(),
    )?
    .into_dbc();
    let ingest = log_input::read(log, dbc.as_ref(), &args.input.csv)?;
    if args.json {
        // serde leaves C1 controls raw in strings; escaped, the value is the same.
        let text = serde_json::to_string(&json(&ingest, dbc.as_ref()))?;
        writeln!(out, "{}", escape_json(&text))?;
    } else {
        // Every string from the log was escaped as it was put in; this catches any missed.
        let (text, warnings) = render(&ingest, dbc.as_ref());
        out.write_all(escape_message(&text).as_bytes())?;
        // Diagnostics on stderr, the table alone on stdout.
        for warning in warnings {
            diag!("{warning}");
        }
    }
    Ok(log_input::report_losses(&ingest.stats))
}

fn seconds(ns: i64) -> f64 {
    ns as f64 * 1e-9
}

fn json(ingest: &Ingest, dbc: Option<&Dbc>) -> serde_json::Value {
    let signals: Vec<serde_json::Value> = ingest
        .table
        .signals
        .iter()
        .map(|s| {
            let (min, max) = s.min_max().unwrap_or((f64::NAN, f64::NAN));
            serde_json::json!({
                "signal": s.name,
                "unit": s.unit,
                "samples": s.len(),
                "rate_hz": s.rate_hz(),
                "first_s": s.time_ns.first().map(|&t| seconds(t)),
                "last_s": s.time_ns.last().map(|&t| seconds(t)),
                "min": min.is_finite().then_some(min),
                "max": max.is_finite().then_some(max),
            })
        })
        .collect();
    serde_json::json!({
        "dbc": dbc.map(|d| d.origin.clone()),
        "dbc_warnings": dbc.map(|d| d.warnings.clone()).unwrap_or_default(),
        "stats": ingest.stats,
        "signals": signals,
    })
}

fn render_mcap(mcap: &shocklog_ingest::mcap::McapStats) -> String {
    let mut text = format!(
        "mcap: {} messages{}, {} chunks ({}), summary {}, written by `{}`{}\n",
        mcap.messages,
        mcap.expected_messages
            .map_or(String::new(), |n| format!(" (the summary counts {n})")),
        mcap.chunks,
        if mcap.compressions.is_empty() {
            "none".to_owned()
        } else {
            mcap.compressions
                .iter()
                .map(|c| {
                    if c.is_empty() {
                        "uncompressed".into()
                    } else {
                        escape(c)
                    }
                })
                .collect::<Vec<_>>()
                .join(", ")
        },
        mcap.summary,
        Escaped(&mcap.library),
        if mcap.profile.is_empty() {
            String::new()
        } else {
            format!(", profile `{}`", Escaped(&mcap.profile))
        }
    );
    for damage in &mcap.damage {
        text += &format!("  damage at {}\n", escape(&damage.describe()));
    }
    for line in mcap.more_damage_lines() {
        text += &format!("  {}\n", Escaped(&line));
    }
    for example in &mcap.bad_payload_examples {
        text += &format!("  undecodable: {}\n", Escaped(example));
    }
    text += "\nChannels\n";
    let mut t = Table::new(
        [
            "id", "topic", "encoding", "schema", "messages", "bad", "read as",
        ],
        4,
    );
    for c in &mcap.channels {
        t.row([
            c.id.to_string(),
            escape(&c.topic).into_owned(),
            escape(&c.message_encoding).into_owned(),
            escape(&c.schema).into_owned(),
            c.messages.to_string(),
            c.bad_payloads.to_string(),
            escape(&c.read_as).into_owned(),
        ]);
    }
    text += &t.render(2);
    if !mcap.attachments.is_empty() {
        text += "\nAttachments\n";
        let mut t = Table::new(["name", "media type", "bytes"], 2);
        for a in &mcap.attachments {
            t.row([
                escape(&a.name).into_owned(),
                escape(&a.media_type).into_owned(),
                a.bytes.to_string(),
            ]);
        }
        text += &t.render(2);
    }
    if !mcap.metadata.is_empty() {
        text += "\nMetadata\n";
        for m in &mcap.metadata {
            let entries: Vec<String> = m
                .entries
                .iter()
                .map(|(k, v)| format!("{}={}", Escaped(k), Escaped(v)))
                .collect();
            text += &format!("  {}: {}\n", Escaped(&m.name), entries.join(", "));
        }
    }
    text
}

fn render(ingest: &Ingest, dbc: Option<&Dbc>) -> (String, Vec<String>) {
    let s = &ingest.stats;
    let mut text = String::new();
    let span = match (
        s.per_id.values().map(|i| i.first_ns).min(),
        s.per_id.values().map(|i| i.last_ns).max(),
    ) {
        (Some(first), Some(last)) => format!(
            "{} s to {} s ({} s)",
            fmt_num(seconds(first), 6),
            fmt_num(seconds(last), 6),
            fmt_num(span_ns(first, last) * 1e-9, 3)
        ),
        _ => "no data frames".to_owned(),
    };
    if let Some(csv) = &s.csv {
        return (text + &render_csv(ingest, csv), Vec::new());
    }
    if let Some(ld) = &s.motec {
        return (text + &render_motec(ingest, ld), Vec::new());
    }
    text += &format!(
        "log: {} ({}), {} lines, {} frames, {span}\n",
        Escaped(&s.source),
        s.format.map_or("?", |f| f.as_str()),
        s.lines,
        s.frames
    );
    text += &format!(
        "dbc: {}\n",
        match dbc {
            Some(d) => escape(&d.origin).into_owned(),
            None if s.frames == 0 => "none (no raw CAN frames to decode)".to_owned(),
            None => "none (give --dbc or put LOG-STEM.dbc beside the log)".to_owned(),
        }
    );
    for warning in dbc.iter().flat_map(|d| &d.warnings) {
        text += &format!("  warning: {}\n", Escaped(warning));
    }
    text += &format!(
        "unreadable lines: {} malformed, {} over the length limit; error frames {}, remote frames {}, dropped by the kernel {}, frames with an ID the DBC lacks {}, signals a frame was too short for {}, timestamps going backwards {}\n",
        s.malformed_lines, s.overlong_lines, s.error_frames, s.remote_frames, s.dropped_frames, s.unknown_id_frames, s.short_frame_signals, s.backwards_timestamps
    );
    for (line, reason) in &s.malformed_examples {
        text += &format!("  line {line}: {}\n", Escaped(reason));
    }
    for note in &s.notes {
        text += &format!("note: {}\n", Escaped(note));
    }
    if let Some(mcap) = &s.mcap {
        text += &render_mcap(mcap);
    }
    for line in s.blf.iter().flat_map(|blf| blf.damage_lines()) {
        text += &format!("  BLF damage {}\n", Escaped(&line));
    }
    text += "\nMessages\n";
    let mut t = Table::new(
        [
            "id",
            "name",
            "frames",
            "rate Hz",
            "first s",
            "last s",
            "gaps",
            "longest gap ms",
            "period ms",
            "missing",
            "missing %",
        ],
        2,
    );
    let mut lossy = Vec::new();
    for (key, id) in &s.per_id {
        let name = match dbc {
            Some(d) => d
                .message_names
                .get(key)
                .map_or_else(|| "(not in DBC)".to_owned(), |n| escape(n).into_owned()),
            None => String::new(),
        };
        t.row([
            format_key(*key),
            name,
            id.count.to_string(),
            fmt_num(id.rate_hz(), 1),
            fmt_num(seconds(id.first_ns), 6),
            fmt_num(seconds(id.last_ns), 6),
            id.gaps.to_string(),
            if id.gaps > 0 {
                fmt_num(id.longest_gap_ns as f64 * 1e-6, 1)
            } else {
                "-".to_owned()
            },
            id.expected_period_ns
                .map_or("-".to_owned(), |p| fmt_num(p * 1e-6, 3)),
            id.missing_frames.to_string(),
            fmt_num(100.0 * id.missing_share(), 2),
        ]);
        // The messages the analysis warns of: those the DBC decodes (every one without
        // a DBC, when the table is all there is).
        let analysed = id.decoded || dbc.is_none();
        if analysed && id.missing_share() > shocklog_ingest::MISSING_WARN_SHARE {
            lossy.push(format!(
                "warning: message {} lost {} frames ({} %) from its period",
                format_key(*key),
                id.missing_frames,
                fmt_num(100.0 * id.missing_share(), 2)
            ));
        }
    }
    text += &t.render(2);
    // Decoded through the DBC, or an MCAP's JSON channels (signals without a DBC).
    if dbc.is_some() || !ingest.table.signals.is_empty() {
        text += &signals_table(ingest);
    }
    (text, lossy)
}

/// A CSV log: its layout, what went wrong, notes (metadata among them) and the signals.
fn render_csv(ingest: &Ingest, csv: &shocklog_ingest::csv::CsvStats) -> String {
    let s = &ingest.stats;
    let span = match ingest.table.span_ns() {
        Some((first, last)) => format!(
            "{} s to {} s ({} s)",
            fmt_num(seconds(first), 6),
            fmt_num(seconds(last), 6),
            fmt_num(span_ns(first, last) * 1e-9, 3)
        ),
        None => "no samples".to_owned(),
    };
    let mut text = format!(
        "log: {} (CSV), {} lines, {} data rows, {span}\n",
        Escaped(&s.source),
        s.lines,
        csv.data_rows
    );
    text += &format!(
        "unreadable lines: {} malformed, {} over the length limit; rows with the wrong number of fields {}, cells that are not numbers {}, repeated times {}, times going backwards {}\n",
        s.malformed_lines, s.overlong_lines, csv.ragged_rows, csv.non_numeric_cells, csv.duplicate_times, csv.backwards_times
    );
    let mut examples: Vec<&(u64, String)> = s
        .malformed_examples
        .iter()
        .chain(&csv.ragged_examples)
        .chain(&csv.non_numeric_examples)
        .chain(&csv.duplicate_time_examples)
        .chain(&csv.backwards_time_examples)
        .collect();
    examples.sort_by_key(|e| e.0);
    for (line, reason) in examples {
        text += &format!("  line {line}: {}\n", Escaped(reason));
    }
    for note in &s.notes {
        text += &format!("note: {}\n", Escaped(note));
    }
    text + &signals_table(ingest)
}

/// A MoTeC log: channels read and not, the session's description, the `.ldx`, the
/// signals.
fn render_motec(ingest: &Ingest, ld: &shocklog_ingest::motec::LdStats) -> String {
    let s = &ingest.stats;
    let types: Vec<String> = ld
        .sample_types
        .iter()
        .map(|(kind, n)| format!("{n} {}", kind.as_str()))
        .collect();
    let mut text = format!(
        "log: {} (MoTeC ld), {} of {} channels read ({}), {} samples; the header declares {}\n",
        Escaped(&s.source),
        ld.channels_read,
        ld.channels_read + ld.unread_channels,
        types.join(", "),
        ld.samples,
        ld.declared_channels
    );
    for problem in &ld.problems {
        text += &format!("  {}\n", Escaped(problem));
    }
    if ld.more_problems > 0 {
        text += &format!("  and {} more\n", ld.more_problems);
    }
    let info = &ingest.info;
    let fields = [
        ("start", &info.start_time),
        ("venue", &info.venue),
        ("driver", &info.driver),
        ("vehicle", &info.vehicle),
        ("event", &info.event),
        ("session", &info.session),
        ("comment", &info.comment),
        ("device", &info.device),
    ];
    for (key, value) in fields {
        if let Some(value) = value {
            text += &format!("{key}: {}\n", Escaped(value));
        }
    }
    for (key, value) in &info.extra {
        text += &format!("{}: {}\n", Escaped(key), Escaped(value));
    }
    let beacons: Vec<String> = info
        .beacons_ns
        .iter()
        .take(20)
        .map(|&t| fmt_num(seconds(t), 3))
        .collect();
    text += &format!(
        "ldx: {}{}\n",
        Escaped(&ld.ldx),
        if beacons.is_empty() {
            String::new()
        } else {
            format!(", beacons at {} s", beacons.join(", "))
        }
    );
    for note in &s.notes {
        text += &format!("note: {}\n", Escaped(note));
    }
    text + &signals_table(ingest)
}

fn signals_table(ingest: &Ingest) -> String {
    let mut text = "\nSignals\n".to_owned();
    {
        let mut t = Table::new(
            [
                "signal", "unit", "samples", "rate Hz", "first s", "last s", "min", "max",
            ],
            2,
        );
        for signal in &ingest.table.signals {
            let (min, max) = signal
                .min_max()
                .map_or(("-".into(), "-".into()), |(lo, hi)| {
                    (format!("{lo}"), format!("{hi}"))
                });
            t.row([
                escape(&signal.name).into_owned(),
                escape(&signal.unit).into_owned(),
                signal.len().to_string(),
                fmt_num(signal.rate_hz(), 1),
                signal
                    .time_ns
                    .first()
                    .map_or("-".into(), |&t| fmt_num(seconds(t), 6)),
                signal
                    .time_ns
                    .last()
                    .map_or("-".into(), |&t| fmt_num(seconds(t), 6)),
                min,
                max,
            ]);
        }
        text += &t.render(2);
    }
    text
}
