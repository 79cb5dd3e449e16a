//! The self-contained HTML pages: inline CSS, images beside the page referenced by
//! relative name, no script and no network resource. Every string that comes from a
//! log, a vehicle file, a path or a signal name goes through [`escape`].

use shocklog_analysis::conditions::{Condition, ConditionKey};
use shocklog_analysis::histogram::Share;
use shocklog_analysis::Summary;
use shocklog_vehicle::Verdict;
use std::fmt::Write as _;

/// HTML-escapes text for element content and quoted attribute values.
pub(crate) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// Screen and print: readable from a phone's width up (every table its own scroll box,
/// text wraps, images scale), and on paper each figure and table whole on a page, the
/// folded parts open, no navigation.
const STYLE: &str = "
body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;margin:0;color:#1d1d1f;background:#fafafa;line-height:1.45;overflow-wrap:break-word}
code{overflow-wrap:anywhere}
main{max-width:1100px;margin:0 auto;padding:12px 16px 48px}
h1{font-size:1.5rem;margin:.6em 0 .2em}h2{font-size:1.25rem;margin-top:1.6em;border-bottom:1px solid #ddd}
h3{font-size:1.05rem;margin-bottom:.3em}
nav{font-size:.9rem;margin:.2em 0 .6em}nav a{margin-right:.9em;color:#0b57a4}
.when{color:#444;margin:.2em 0}
img{display:block;max-width:100%;width:100%;height:auto;border:1px solid #e3e3e3;background:#fff}
figure{margin:12px 0 20px}figcaption{font-size:.92rem;color:#444}
.verdict li{margin:.35em 0;font-size:1.05rem}
.over{color:#a40000}.under{color:#8a4b00}.ok{color:#1d6b2f}
table{display:block;max-width:100%;overflow-x:auto;border-collapse:collapse;font-size:.9rem;margin:6px 0 12px}
.table{max-width:100%;overflow-x:auto}.table table{display:table}
td,th{border:1px solid #ddd;padding:3px 8px;text-align:left;vertical-align:top}th{background:#f0f0f0}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
.caption{font-size:.92rem;color:#444;margin:.8em 0 .2em}
details{margin:.3em 0}summary{cursor:pointer}
pre{overflow-x:auto;font-size:.78rem;background:#fff;border:1px solid #e3e3e3;padding:8px}
.key span{display:inline-block;padding:0 8px;margin:2px 4px 2px 0;border:1px solid #ccc;font-size:.85rem}
.noise{color:#666}.meta td:first-child{font-weight:600}
@media (max-width:820px){main{padding:8px 10px 32px}table{font-size:.82rem}td,th{padding:2px 5px}}
@media print{
nav{display:none}
body{background:#fff;font-size:10pt}main{max-width:none;padding:0}
figure,table,.table,tr{break-inside:avoid}h2,h3,.caption{break-after:avoid}
details::details-content{content-visibility:visible;display:block}
details>summary{list-style:none;font-weight:600}
img{border:none;max-height:24cm;object-fit:contain}
a{color:inherit;text-decoration:none}
}
";

/// The document head and opening of `main`.
pub(crate) fn open(title: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<main>\n",
        escape(title)
    )
}

/// The end of the page.
pub(crate) fn close() -> &'static str {
    "</main>\n</body>\n</html>\n"
}

/// A figure: an image file beside the page, its alternative text and caption; the image
/// links to itself so a phone can open it at full size.
pub(crate) fn figure(file: &str, alt: &str, caption: &str) -> String {
    format!(
        "<figure><a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\" loading=\"eager\"></a><figcaption>{2}</figcaption></figure>\n",
        escape(file),
        escape(alt),
        escape(caption)
    )
}

/// A table from a header and rows of (already plain) cells, every cell escaped; cells
/// that parse as numbers are right-aligned.
pub(crate) fn table<S: AsRef<str>>(header: &[&str], rows: &[Vec<S>]) -> String {
    let mut s = String::from("<div class=\"table\"><table><tr>");
    for h in header {
        let _ = write!(s, "<th>{}</th>", escape(h));
    }
    s += "</tr>\n";
    for row in rows {
        s += "<tr>";
        for cell in row {
            let cell = cell.as_ref();
            // A number, with its unit or interval at most (`12.5 %`, `52.1 % (50.3-54.0)`):
            // a sentence that starts with one is text, and wraps.
            let mut words = cell.trim_end_matches(" %").split_whitespace();
            let numeric =
                words.next().is_some_and(|w| w.parse::<f64>().is_ok()) && words.count() <= 2;
            let class = if numeric { " class=\"num\"" } else { "" };
            let _ = write!(s, "<td{class}>{}</td>", escape(cell));
        }
        s += "</tr>\n";
    }
    s + "</table></div>\n"
}

fn verdict_class(verdict: Verdict) -> &'static str {
    match verdict {
        Verdict::Above => "over",
        Verdict::Below => "under",
        Verdict::Inside => "ok",
        Verdict::Unknown | Verdict::InsufficientData => "",
    }
}

/// Per axle the session's clicks in words: `front: corner C3/R4, heave C5/R6`.
pub fn clicks_text(summary: &Summary) -> Vec<String> {
    summary
        .clicks
        .iter()
        .map(|(axle, c)| {
            let heave = c.heave.map_or("no heave damper".to_owned(), |h| {
                format!("heave C{}/R{}", h.compression, h.rebound)
            });
            format!(
                "{}: corner C{}/R{}, {heave}",
                axle.as_str(),
                c.corner.compression,
                c.corner.rebound
            )
        })
        .collect()
}

/// The verdict section: the recommended setup first (one line per axle, what to turn),
/// its before/after table of every figure, why a figure stays out, then every figure
/// against its target.
pub(crate) fn verdict_section(summary: &Summary) -> String {
    let mut s = String::from("<section id=\"verdict\" class=\"verdict\">\n<h2>Verdict</h2>\n");
    let setup = &summary.setup;
    if setup.axles().next().is_none() {
        s += "<p>No setup recommended: no axle's ride or roll damping could be computed.</p>\n";
    } else {
        s += "<ul class=\"setup\">\n";
        for (_, axle) in setup.axles() {
            let class = if axle.figures.iter().all(|f| !f.evidenced) {
                ""
            } else if axle.reaches_band {
                "ok"
            } else {
                "over"
            };
            let _ = writeln!(
                s,
                "<li class=\"{class}\"><strong>{}</strong></li>",
                escape(&axle.text)
            );
        }
        s += "</ul>\n";
        let _ = writeln!(
            s,
            "<p>To rerun at the recommended clicks: <code>--clicks {}</code></p>",
            escape(&setup.clicks)
        );
        let band = format!(
            "{:.2}-{:.2}",
            summary.targets.damping_ratio_min, summary.targets.damping_ratio_max
        );
        s += "<table class=\"setup\"><thead><tr><th>axle</th><th>figure</th><th>now</th><th>recommended</th><th>band</th></tr></thead><tbody>\n";
        for (id, axle) in setup.axles() {
            for f in &axle.figures {
                let name = f.id().name();
                let (class, place) = if !f.evidenced {
                    ("", "too little data: predicted only")
                } else if f.in_band {
                    ("ok", "in")
                } else {
                    ("over", "out")
                };
                let _ = writeln!(
                    s,
                    "<tr class=\"{class}\"><td>{id}</td><td>{name}</td><td>{:.2}</td><td>{:.2}</td><td>{place} ({band})</td></tr>",
                    f.current, f.predicted
                );
            }
        }
        s += "</tbody></table>\n";
        let reasons: Vec<&String> = setup.axles().flat_map(|(_, a)| &a.out_of_band).collect();
        if !reasons.is_empty() {
            s += "<ul>\n";
            for why in reasons {
                let _ = writeln!(s, "<li>{}</li>", escape(why));
            }
            s += "</ul>\n";
        }
        let error = setup
            .axles()
            .map(|(_, a)| a.expected_error)
            .fold(0.0, f64::max);
        let _ = writeln!(
            s,
            "<p>One setting per axle, searched over all its clickers against all its figures at once: the figures nearest the band together, then the fewest clicks from the session's. Predicted from this session's measured damper velocities through the dyno curves at the other clicks (energy-equivalent damping, all conditions); velocities change a little when the damping does, and a session re-run at the recommended clicks measures within {error:.2} of the prediction (simulated, docs/analysis.md). Figures with too little data for a verdict are predicted but not aimed at.</p>"
        );
    }
    s += "<details><summary>every figure against its target</summary>\n<ul>\n";
    for line in &summary.verdicts {
        let _ = writeln!(
            s,
            "<li class=\"{}\">{}</li>",
            verdict_class(line.verdict),
            escape(&line.text)
        );
    }
    s += "</ul>\n</details>\n</section>\n";
    s
}

/// The roll panel: per axle the energy-equivalent, the identified (with its interval)
/// and the design roll damping side by side, and one sentence each on what it measures.
pub(crate) fn roll_section(summary: &Summary) -> String {
    let mut s = String::from(
        "<section id=\"roll\">\n<h2>Roll damping: three figures</h2>\n<table class=\"roll\"><thead><tr><th>axle</th><th>energy-equivalent (90 %)</th><th>identified from motion (90 %)</th><th>design</th></tr></thead><tbody>\n",
    );
    let value = |z: Option<f64>, interval: Option<[f64; 2]>| match (z, interval) {
        (Some(z), Some([lo, hi])) => format!("{z:.2} ({lo:.2}-{hi:.2})"),
        (Some(z), None) => format!("{z:.2}"),
        _ => "-".to_owned(),
    };
    for (id, r) in summary.roll.iter() {
        let identified = match (&r.identified, &r.identified_reason) {
            (Some(_), _) => value(r.identified, r.identified_interval),
            (None, Some(reason)) => format!("not identifiable: {}", escape(reason)),
            _ => "not identifiable".to_owned(),
        };
        let _ = writeln!(
            s,
            "<tr><td>{id}</td><td>{}</td><td>{identified}</td><td>{:.2} at {:.0} mm/s</td></tr>",
            value(r.energy_equivalent, r.energy_equivalent_interval),
            r.design,
            r.design_velocity_mm_s
        );
    }
    s += "</tbody></table>\n";
    for (id, r) in summary.roll.iter() {
        let _ = writeln!(s, "<p><strong>{id}</strong></p>\n<ul>");
        for sentence in &r.explained {
            let _ = writeln!(s, "<li>{}</li>", escape(sentence));
        }
        s += "</ul>\n";
    }
    s += "</section>\n";
    s
}

/// `52.1 % (50.3-54.0)`.
pub(crate) fn share(share: &Share) -> String {
    format!(
        "{:.1} % ({:.1}-{:.1})",
        share.percent, share.low, share.high
    )
}

/// Shares per damper and condition, with their intervals.
pub(crate) fn shares_table(summary: &Summary) -> String {
    let rows: Vec<Vec<String>> = summary
        .histograms
        .iter()
        .map(|h| {
            let s = &h.histogram.shares;
            vec![
                h.damper.clone(),
                h.condition.to_string(),
                format!("{:.1}", h.histogram.duration_s),
                share(&s.compression),
                share(&s.rebound),
                share(&s.low_speed),
                share(&s.high_speed),
                format!("{:.0}", h.histogram.moments.rms_mm_s),
            ]
        })
        .collect();
    table(
        &[
            "damper",
            "condition",
            "s",
            "compression",
            "rebound",
            "low speed",
            "high speed",
            "rms mm/s",
        ],
        &rows,
    )
}

/// An average velocity, mm/s, signed (`-` without samples in that direction).
fn mean_velocity(mm_s: Option<f64>) -> String {
    mm_s.map_or("-".to_owned(), |v| format!("{v:+.1}"))
}

/// The four-way table of one condition, a row per damper: the low- and high-speed bump
/// and rebound shares of time with their intervals, and the average bump and rebound
/// velocity (MoTeC i2's histogram table).
pub(crate) fn four_way_table(summary: &Summary, condition: ConditionKey) -> String {
    let rows: Vec<Vec<String>> = summary
        .histograms
        .iter()
        .filter(|h| h.condition == condition)
        .map(|h| {
            let (s, m) = (&h.histogram.shares, &h.histogram.moments);
            vec![
                h.damper.clone(),
                format!("{:.0}", h.histogram.knee_mm_s),
                share(&s.low_speed_bump),
                share(&s.high_speed_bump),
                share(&s.low_speed_rebound),
                share(&s.high_speed_rebound),
                mean_velocity(m.mean_bump_mm_s),
                mean_velocity(m.mean_rebound_mm_s),
            ]
        })
        .collect();
    table(
        &[
            "damper",
            "knee mm/s",
            "low-speed bump",
            "high-speed bump",
            "low-speed rebound",
            "high-speed rebound",
            "avg bump mm/s",
            "avg rebound mm/s",
        ],
        &rows,
    )
}

/// Colour key of the condition shading.
pub(crate) fn condition_key() -> String {
    let mut s = String::from("<p class=\"key\">");
    for c in Condition::ALL {
        let plotters::style::RGBColor(r, g, b) = super::plots::condition_colour(c);
        let _ = write!(
            s,
            "<span style=\"background:rgb({r},{g},{b})\">{}</span>",
            c.as_str()
        );
    }
    s + "</p>\n"
}

/// Session metadata: log, duration, channels and their rates, filter, data lost,
/// warnings.
pub(crate) fn metadata_section(summary: &Summary, vehicle_origin: &str) -> String {
    let mut s = String::from("<section id=\"session\" class=\"meta\">\n<h2>Session</h2>\n");
    let clicks = clicks_text(summary);
    let f = &summary.filter;
    let lost = &summary.data_lost;
    let mut rows: Vec<Vec<String>> = vec![
        vec!["log".into(), summary.log.clone()],
        vec![
            "format".into(),
            summary.log_format.unwrap_or("unknown").to_owned(),
        ],
        vec![
            "vehicle".into(),
            format!("{} ({vehicle_origin})", summary.vehicle),
        ],
    ];
    rows.extend(described(summary));
    rows.extend([
        vec!["analysed".into(), analysed_span(summary)],
        vec![
            "clicks".into(),
            format!("{} (from {})", clicks.join("; "), summary.info.clicks_source),
        ],
        vec![
            "velocity filter".into(),
            format!(
                "{} order {}, {} samples ({:.0} ms), -3 dB at {:.0} Hz",
                f.kind, f.order, f.window_samples, f.window_ms, f.cutoff_hz
            ),
        ],
        vec!["conditions from".into(), summary.conditions.source.clone()],
        vec![
            "data lost".into(),
            format!(
                "{} unreadable lines ({} malformed), {} unknown-ID, {} error, {} dropped frames, {} short-frame signals, {} invalid corner samples, {} unlabelled samples",
                lost.unreadable_lines,
                lost.malformed_lines,
                lost.unknown_id_frames,
                lost.error_frames,
                lost.dropped_frames,
                lost.short_frame_signals,
                lost.invalid_corner_samples,
                lost.unlabelled_samples
            ),
        ],
        vec![
            "analysed by".into(),
            format!("shocklog {}", summary.info.tool_version),
        ],
    ]);
    s += &table(&["", ""], &rows);
    if !lost.malformed_examples.is_empty() {
        s += "<p>First unreadable lines:</p>\n<ul>\n";
        for (line, reason) in lost.malformed_examples.iter().take(5) {
            let _ = writeln!(s, "<li>line {line}: {}</li>", escape(reason));
        }
        s += "</ul>\n";
    }
    s += "<h3>Channels used</h3>\n";
    let rows: Vec<Vec<String>> = summary
        .channels
        .iter()
        .map(|q| {
            vec![
                q.role.clone(),
                q.signal.clone(),
                q.samples.to_string(),
                format!("{:.1}", q.rate_hz),
                q.gaps.to_string(),
                q.nan_samples.to_string(),
                q.clipped_samples.to_string(),
                q.invalid_resampled.to_string(),
            ]
        })
        .collect();
    s += &table(
        &[
            "role",
            "signal",
            "samples",
            "rate Hz",
            "gaps",
            "NaN",
            "clipped",
            "invalid on clock",
        ],
        &rows,
    );
    s += "<h3>Warnings</h3>\n";
    if summary.warnings.is_empty() {
        s += "<p>none</p>\n";
    } else {
        s += "<ul>\n";
        for w in &summary.warnings {
            let _ = writeln!(s, "<li>{}</li>", escape(w));
        }
        s += "</ul>\n";
    }
    s + "</section>\n"
}

/// The session's start in words: `2025-12-11T05:48:20Z (UTC, from the log's
/// timestamps)`, or the log's own stamp; `None` where the log tells no date.
pub(crate) fn start_time(summary: &Summary) -> Option<String> {
    let info = &summary.info;
    let start = info.log.start_time.as_deref()?;
    Some(match info.start_time_source {
        Some("timestamps") => format!("{start} (UTC, from the log's timestamps)"),
        _ => start.to_owned(),
    })
}

/// The analysed span: `60.0 s at 500 Hz`, with where it starts in the log's clock when
/// that clock counts from the log's start (an epoch clock's start is the date above).
pub(crate) fn analysed_span(summary: &Summary) -> String {
    let span = format!("{:.1} s at {:.0} Hz", summary.duration_s, summary.rate_hz);
    if summary.log_clock_is_epoch() {
        span
    } else {
        format!("{span}, from {:.2} s into the log", summary.start_s)
    }
}

/// What the log says of the session, as label/value rows: start time, venue, driver,
/// vehicle, event, session, comment, device, then the log's further pairs.
pub fn described(summary: &Summary) -> Vec<Vec<String>> {
    let info = &summary.info.log;
    let mut rows = Vec::new();
    if let Some(start) = start_time(summary) {
        rows.push(vec!["recorded".to_owned(), start]);
    }
    let fields = [
        ("venue", &info.venue),
        ("driver", &info.driver),
        ("vehicle (log)", &info.vehicle),
        ("event", &info.event),
        ("session", &info.session),
        ("comment", &info.comment),
        ("device", &info.device),
    ];
    for (label, value) in fields {
        if let Some(value) = value {
            rows.push(vec![label.to_owned(), value.clone()]);
        }
    }
    for (key, value) in &info.extra {
        rows.push(vec![format!("log: {key}"), value.clone()]);
    }
    rows
}

/// The page's heading: the session, a line of when, where and who, and links to the
/// sections (left out in print).
pub(crate) fn page_head(summary: &Summary) -> String {
    let info = &summary.info.log;
    let mut when: Vec<String> = Vec::new();
    when.extend(info.start_time.clone());
    when.extend(info.venue.clone());
    when.extend(info.driver.clone());
    when.extend(info.event.clone());
    when.extend(info.session.clone());
    let mut s = format!(
        "<h1>{}</h1>\n<p>{} &middot; {:.1} s &middot; {}</p>\n",
        escape(&summary.session),
        escape(&summary.vehicle),
        summary.duration_s,
        escape(&summary.log)
    );
    if !when.is_empty() {
        let when: Vec<String> = when.iter().map(|w| escape(w)).collect();
        let _ = writeln!(s, "<p class=\"when\">{}</p>", when.join(" &middot; "));
    }
    s += "<nav><a href=\"#verdict\">verdict</a><a href=\"#roll\">roll</a><a href=\"#evidence\">evidence</a><a href=\"#design\">design</a><a href=\"#session\">session</a></nav>\n";
    s
}

/// The laps: how they were timed, which the figures are of, and per lap its time and
/// its own ride and roll damping and high-speed shares; empty without laps.
pub(crate) fn laps_section(summary: &Summary) -> String {
    let Some(timing) = &summary.lap_timing else {
        return String::new();
    };
    let analysed: Vec<String> = timing.analysed.iter().map(u32::to_string).collect();
    let mut s = String::from("<section id=\"laps\">\n<h2>Laps</h2>\n");
    let _ = writeln!(
        s,
        "<p>Timed from the {}{}; {} laps, fastest {}. Every figure on this page is of laps {} ({}).</p>",
        escape(timing.source),
        timing
            .signal
            .as_deref()
            .map_or(String::new(), |signal| format!(" <code>{}</code>", escape(signal))),
        summary.laps.len(),
        timing.fastest.map_or("none timed".to_owned(), |n| format!("lap {n}")),
        escape(&analysed.join(", ")),
        escape(&timing.selection)
    );
    let z = |x: Option<f64>| x.map_or("-".to_owned(), |z| format!("{z:.2}"));
    let high = |lap: &shocklog_analysis::laps::LapSummary, names: [&str; 2]| {
        let each: Vec<f64> = lap
            .shares
            .iter()
            .filter(|sh| names.contains(&sh.damper.as_str()))
            .map(|sh| sh.high_speed_bump + sh.high_speed_rebound)
            .collect();
        if each.is_empty() {
            "-".to_owned()
        } else {
            format!("{:.1}", each.iter().sum::<f64>() / each.len() as f64)
        }
    };
    let rows: Vec<Vec<String>> = summary
        .laps
        .iter()
        .map(|lap| {
            let kind = if lap.lap.out_lap {
                "out-lap"
            } else if lap.lap.in_lap {
                "in-lap"
            } else if timing.fastest == Some(lap.lap.number) {
                "fastest"
            } else {
                ""
            };
            let axles = lap.axles.unwrap_or_default();
            vec![
                lap.lap.number.to_string(),
                format!("{:.2}", lap.lap.time_s),
                kind.to_owned(),
                if lap.analysed { "yes" } else { "no" }.to_owned(),
                z(axles.front.ride_compression),
                z(axles.front.ride_rebound),
                z(axles.front.roll),
                high(lap, ["FL", "FR"]),
                z(axles.rear.ride_compression),
                z(axles.rear.ride_rebound),
                z(axles.rear.roll),
                high(lap, ["RL", "RR"]),
            ]
        })
        .collect();
    s += &table(
        &[
            "lap",
            "time s",
            "",
            "in figures",
            "F ride C",
            "F ride R",
            "F roll",
            "F HS %",
            "R ride C",
            "R ride R",
            "R roll",
            "R HS %",
        ],
        &rows,
    );
    s += "<p class=\"caption\">Each lap analysed alone: its effective ride (compression, rebound) and roll damping ratios, and the share of time its corner dampers spent above the knee (high-speed bump plus rebound, mean of left and right).</p>\n</section>\n";
    s
}

/// A design table: its caption, then the table (every cell escaped).
fn grid(t: &crate::design_tables::Grid) -> String {
    let mut s = String::new();
    if let Some(caption) = &t.caption {
        let _ = writeln!(s, "<p class=\"caption\">{}</p>", escape(caption));
    }
    let header: Vec<&str> = t.header.iter().map(String::as_str).collect();
    s + &table(&header, &t.rows)
}

/// The design section: the recommended clicks of each axle and layout as a table on
/// top, with the sentence of each, then every part of the procedure as tables, folded.
pub(crate) fn design_section(
    design: &shocklog_vehicle::design::Design,
    vehicle_origin: &str,
) -> String {
    use crate::design_tables;
    let mut s = format!(
        "<section id=\"design\">\n<h2>Design tables</h2>\n<p>The paper's design procedure for this vehicle (<code>shocklog design</code>; vehicle file {}).</p>\n<h3>Recommended clicks</h3>\n",
        escape(vehicle_origin)
    );
    s += &grid(&design_tables::recommended(design));
    s += "<ul>\n";
    for (_, axle) in design.axles.iter() {
        let r = &axle.recommended;
        for layout in std::iter::once(&r.without_heave_damper).chain(&r.with_heave_damper) {
            let _ = writeln!(s, "<li>{}", escape(&layout.statement));
            if !layout.out_of_band.is_empty() {
                s += "<ul>";
                for why in &layout.out_of_band {
                    let _ = write!(s, "<li>{}</li>", escape(why));
                }
                s += "</ul>";
            }
            s += "</li>\n";
        }
    }
    let _ = writeln!(
        s,
        "</ul>\n<p>One setting per axle and layout at {:.0} mm/s: all three figures nearest the band together, then the fewest clicks from the vehicle file's; rebound damping above compression on every damper.</p>",
        design.axles.front.selection_velocity_mm_s
    );
    for part in design_tables::parts(design, None) {
        let _ = writeln!(s, "<details><summary>{}</summary>", escape(&part.title));
        for line in &part.lines {
            let _ = writeln!(s, "<p>{}</p>", escape(line));
        }
        for t in &part.tables {
            s += &grid(t);
        }
        for note in &part.notes {
            let _ = writeln!(s, "<p>{}</p>", escape(note));
        }
        s += "</details>\n";
    }
    s + "</section>\n"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escape_neutralises_markup_and_both_quotes() {
        assert_eq!(
            escape("<script>alert(1)</script>\"quotes'&"),
            "&lt;script&gt;alert(1)&lt;/script&gt;&quot;quotes&#39;&amp;"
        );
        assert_eq!(escape("FL pot 0-100 mm"), "FL pot 0-100 mm");
    }

    #[test]
    fn tables_escape_every_cell_and_align_numbers() {
        let t = table(&["a<b"], &[vec!["<i>x</i>"], vec!["12.5 %"]]);
        assert!(t.contains("<th>a&lt;b</th>"), "{t}");
        assert!(t.contains("<td>&lt;i&gt;x&lt;/i&gt;</td>"), "{t}");
        assert!(t.contains("<td class=\"num\">12.5 %</td>"), "{t}");
    }

    #[test]
    fn the_design_section_is_tables_of_the_papers_numbers_folded_per_part() {
        let car = shocklog_vehicle::default_vehicle().unwrap();
        let design = shocklog_vehicle::design::design(&car);
        let html = design_section(&design, "<vehicles/fs2019.toml>");
        assert!(!html.contains("<pre"), "tables, not preformatted text");
        assert!(html.contains("vehicle file &lt;vehicles/fs2019.toml&gt;"));
        // The recommended clicks first, before any folded part: the joint search's
        // setting with the heave damper (design/tests.rs works it by hand).
        let recommended = "<tr><td>front</td><td>with heave damper</td><td>C3/R4</td><td>C5/R6</td><td class=\"num\">0.567</td><td class=\"num\">0.809</td><td class=\"num\">0.688</td><td>no</td></tr>";
        assert!(html.contains(recommended), "{html}");
        assert!(html.find(recommended) < html.find("<details>"));
        // The wheel rates and critical damping (ride and roll) of the paper's car, as
        // computed (the paper rounds: 57.4 and 63.1 N/mm, 3652.1 and 4274.6 N*s/m,
        // 1227.07 and 1256.6 N*m*s/rad).
        for row in [
            "<tr><td>wheel rate</td><td>N/mm</td><td class=\"num\">57.34</td><td class=\"num\">63.14</td></tr>",
            "<tr><td>critical damping</td><td>N*s/m</td><td class=\"num\">3650.5</td><td class=\"num\">4276.1</td></tr>",
            "<tr><td>critical roll damping</td><td>N*m*s/rad</td><td class=\"num\">1227.07</td><td class=\"num\">1256.65</td></tr>",
        ] {
            assert!(html.contains(row), "{row}");
        }
        // The front roll grid at 25 mm/s: compression click 3, rebound click 4 is the
        // paper's 0.688, in the fourth column (clicks from 1); 4/6 its 1.859.
        let grid = html
            .split("<p class=\"caption\">Roll damping ratio, front, 25 mm/s")
            .nth(1)
            .unwrap();
        let row = grid.split("<tr><td class=\"num\">3</td>").nth(1).unwrap();
        let cells: Vec<&str> = row
            .split("</tr>")
            .next()
            .unwrap()
            .split("<td class=\"num\">")
            .skip(1)
            .map(|c| c.trim_end_matches("</td>"))
            .collect();
        assert_eq!(cells[4 - 1], "0.688", "{cells:?}");
        let row = grid.split("<tr><td class=\"num\">4</td>").nth(1).unwrap();
        assert!(row.starts_with("<td class=\"num\">0.713</td>"), "{row}");
        assert!(row.contains("<td class=\"num\">1.859</td><td class=\"num\">4.533</td></tr>"));
        // One fold per part: ride, springs, roll stiffness, per axle the ratio tables
        // and grids, the current clicks.
        assert_eq!(html.matches("<details>").count(), 8);
        assert!(html.contains("<summary>Total ride and roll ratio grids, rear</summary>"));
    }
}
