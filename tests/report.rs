//! The session's description and its tables at the process boundary: MCAP metadata and
//! a CSV preamble end up in summary.json (`info`) and escaped on the page, and
//! `analyse --tables csv` writes tables that read back to summary.json's values.

mod common;
use common::{export_wide_csv, repo, shocklog, stderr, stdout, temp_dir};

use serde_json::Value;
use shocklog_ingest::dbc::Dbc;
use shocklog_ingest::mcap::writer::{LogWriter, WriterSettings};
use std::collections::BTreeMap;
use std::path::Path;

const MARKUP: &str = "<b>Ring</b> & \"Co\"";
const MARKUP_ESCAPED: &str = "&lt;b&gt;Ring&lt;/b&gt; &amp; &quot;Co&quot;";

fn json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// The sample session's frames in an MCAP with its DBC attached and a metadata record
/// describing the session (markup in the venue).
fn described_mcap(path: &Path) {
    let log = repo("logs/autocross.log");
    let dbc_bytes = std::fs::read(log.with_extension("dbc")).unwrap();
    let dbc = Dbc::from_bytes(&dbc_bytes, "autocross.dbc").unwrap();
    let mut writer = LogWriter::new(
        std::io::Cursor::new(Vec::new()),
        &WriterSettings::default(),
        Some((&dbc, "autocross.dbc", &dbc_bytes)),
    )
    .unwrap();
    let entries = [
        ("venue", MARKUP),
        ("driver", "A. Driver"),
        ("event", "FS Test Day"),
        ("start_time", "2026-06-14T10:32:05+02:00"),
        ("device", "logger 7"),
    ];
    writer
        .metadata(
            "session",
            entries
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect::<BTreeMap<_, _>>(),
        )
        .unwrap();
    shocklog_ingest::read_frames(&log, &Default::default(), &mut |frame| {
        writer.frame(frame).unwrap()
    })
    .unwrap();
    std::fs::write(path, writer.finish().unwrap().into_inner()).unwrap();
}

#[test]
fn mcap_metadata_reaches_the_summary_the_page_and_the_terminal_escaped() {
    let dir = temp_dir("report", "mcap-info");
    let mcap = dir.join("described.mcap");
    described_mcap(&mcap);
    let out = dir.join("reports");
    let output = shocklog(&[
        "analyse",
        mcap.to_str().unwrap(),
        "--clicks",
        "corner=3/4,heave=5/6",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let info = &json(&out.join("described/summary.json"))["info"];
    assert_eq!(info["venue"], MARKUP);
    assert_eq!(info["driver"], "A. Driver");
    assert_eq!(info["event"], "FS Test Day");
    assert_eq!(info["device"], "logger 7");
    assert_eq!(info["start_time"], "2026-06-14T10:32:05+02:00");
    assert_eq!(info["start_time_source"], "log");
    assert_eq!(info["clicks_source"], "--clicks");
    assert_eq!(info["tool_version"], env!("CARGO_PKG_VERSION"));
    let page = std::fs::read_to_string(out.join("described/index.html")).unwrap();
    assert!(!page.contains("<b>Ring"), "the venue's markup is text");
    assert!(
        page.contains(&format!("<tr><td>venue</td><td>{MARKUP_ESCAPED}</td></tr>")),
        "{page}"
    );
    assert!(page.contains("<tr><td>recorded</td><td>2026-06-14T10:32:05+02:00</td></tr>"));
    assert!(page.contains(&format!(
        "<p class=\"when\">2026-06-14T10:32:05+02:00 &middot; {MARKUP_ESCAPED} &middot; A. Driver &middot; FS Test Day</p>"
    )));
    assert!(page.contains("(from --clicks)</td>"), "{page}");
    // The epoch log clock is not shown as seconds.
    assert!(!page.contains("1765432"), "no raw epoch time on the page");
    let text = stdout(&output);
    assert!(
        text.contains("  recorded 2026-06-14T10:32:05+02:00; venue <b>Ring</b> & \"Co\"; driver A. Driver; event FS Test Day; device logger 7\n"),
        "{text}"
    );
    assert!(text.contains(
        "  clicks front: corner C3/R4, heave C5/R6; rear: corner C3/R4, heave C5/R6 (from --clicks); shocklog "
    ));
}

/// The sample session exported as a wide CSV with a MoTeC-style preamble in front.
fn described_csv(dir: &Path) -> std::path::PathBuf {
    let wide = dir.join("wide.csv");
    let exported = export_wide_csv(&wide);
    let preamble = format!(
        "\"Venue\",\"{}\"\n\"Driver\",\"B. Driver\"\n\"Log Date\",\"14/06/2026\"\n\"Log Time\",\"10:32:05\"\n\n",
        MARKUP.replace('"', "\"\"")
    );
    let csv = dir.join("described.csv");
    std::fs::write(&csv, preamble + &exported).unwrap();
    csv
}

/// A CSV file as rows of cells (no quoted delimiters in these tables' cells).
fn rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.split("\r\n").filter(|l| !l.is_empty());
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect();
    (header, rows)
}

fn number(cell: &str) -> Option<f64> {
    (!cell.is_empty()).then(|| cell.parse().unwrap())
}

#[test]
fn a_csv_preamble_describes_the_session_and_the_tables_read_back_to_the_summary() {
    let dir = temp_dir("report", "csv-info");
    let csv = described_csv(&dir);
    let out = dir.join("reports");
    let output = shocklog(&[
        "analyse",
        csv.to_str().unwrap(),
        "--tables",
        "csv",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let session = out.join("described");
    let summary = json(&session.join("summary.json"));
    let info = &summary["info"];
    assert_eq!(info["venue"], MARKUP);
    assert_eq!(info["driver"], "B. Driver");
    // MoTeC's day-first date and its time of day, local (the preamble gives no offset).
    assert_eq!(info["start_time"], "2026-06-14T10:32:05");
    assert_eq!(info["start_time_source"], "log");
    assert!(info["clicks_source"]
        .as_str()
        .unwrap()
        .starts_with("the vehicle file, "));
    let page = std::fs::read_to_string(session.join("index.html")).unwrap();
    assert!(!page.contains("<b>Ring") && page.contains(MARKUP_ESCAPED));

    // histograms.csv: a column per damper and condition, a row per bin.
    let histograms = summary["histograms"].as_array().unwrap();
    let (header, bins) = rows(&session.join("histograms.csv"));
    assert_eq!(header.len(), 2 + histograms.len());
    let first = &histograms[0]["histogram"];
    let bin = first["bin_mm_s"].as_f64().unwrap();
    let centre = first["first_centre_mm_s"].as_f64().unwrap();
    assert_eq!(bins.len(), first["percent"].as_array().unwrap().len());
    // 5 mm/s bins over +-250 mm/s: the first from -252.5 to -247.5.
    assert_eq!((bin, centre), (5.0, -250.0));
    assert_eq!(number(&bins[0][0]), Some(-252.5));
    assert_eq!(number(&bins[0][1]), Some(-247.5));
    for (column, h) in histograms.iter().enumerate() {
        assert_eq!(
            header[2 + column],
            format!(
                "{} {}",
                h["damper"].as_str().unwrap(),
                h["condition"].as_str().unwrap()
            )
        );
        for (k, percent) in h["histogram"]["percent"]
            .as_array()
            .unwrap()
            .iter()
            .enumerate()
        {
            assert_eq!(
                number(&bins[k][2 + column]),
                percent.as_f64(),
                "{column} {k}"
            );
        }
    }

    // shares.csv: a row per damper and condition.
    let (header, shares) = rows(&session.join("shares.csv"));
    assert_eq!(shares.len(), histograms.len());
    let at = |name: &str| header.iter().position(|h| h == name).unwrap();
    for (row, h) in shares.iter().zip(histograms) {
        assert_eq!(row[at("damper")], h["damper"].as_str().unwrap());
        assert_eq!(row[at("condition")], h["condition"].as_str().unwrap());
        let s = &h["histogram"]["shares"];
        for share in ["low_speed_bump", "high_speed_rebound"] {
            for (part, key) in [("percent", "percent"), ("low", "low"), ("high", "high")] {
                assert_eq!(
                    number(&row[at(&format!("{share}_{part}"))]),
                    s[share][key].as_f64(),
                    "{share} {part}"
                );
            }
        }
        assert_eq!(
            number(&row[at("mean_bump_mm_s")]),
            h["histogram"]["moments"]["mean_bump_mm_s"].as_f64()
        );
    }

    // damping.csv: a row per axle, mode, direction and condition; the `all` rows'
    // verdicts are the headline verdicts.
    let (header, damping) = rows(&session.join("damping.csv"));
    let at = |name: &str| header.iter().position(|h| h == name).unwrap();
    let mut compared = 0;
    for e in summary["effective"].as_array().unwrap() {
        let condition = e["condition"].as_str().unwrap();
        for (axle, modes) in e["axles"].as_object().unwrap() {
            for (mode, key) in [("ride", "heave"), ("roll", "roll")] {
                for direction in ["compression", "rebound", "both"] {
                    let Some(zeta) = modes[key][direction]["zeta"].as_f64() else {
                        continue;
                    };
                    let row = damping
                        .iter()
                        .find(|r| {
                            r[at("axle")] == *axle
                                && r[at("mode")] == mode
                                && r[at("direction")] == direction
                                && r[at("condition")] == condition
                        })
                        .unwrap_or_else(|| panic!("{axle} {mode} {direction} {condition}"));
                    assert_eq!(number(&row[at("zeta")]), Some(zeta));
                    let interval = &modes["intervals"][key][direction];
                    assert_eq!(number(&row[at("low")]), interval[0].as_f64());
                    assert_eq!(number(&row[at("high")]), interval[1].as_f64());
                    assert_eq!(number(&row[at("band_min")]), Some(0.65));
                    assert_eq!(number(&row[at("band_max")]), Some(0.70));
                    compared += 1;
                }
            }
        }
    }
    assert_eq!(compared, damping.len(), "every row is one of the summary's");
    for line in summary["verdicts"].as_array().unwrap() {
        let figure = line["figure"].as_str().unwrap();
        // `front ride damping, rebound`, `rear roll damping` (both directions).
        let Some((axle, rest)) = figure.split_once(' ') else {
            continue;
        };
        let Some((mode, direction)) = rest
            .strip_suffix(" damping")
            .map(|m| (m, "both"))
            .or_else(|| rest.split_once(" damping, "))
        else {
            continue;
        };
        let row = damping
            .iter()
            .find(|r| {
                r[at("axle")] == axle
                    && r[at("mode")] == mode
                    && r[at("direction")] == direction
                    && r[at("condition")] == "all"
            })
            .unwrap_or_else(|| panic!("{figure}"));
        assert_eq!(
            row[at("verdict")],
            line["verdict"].as_str().unwrap(),
            "{figure}"
        );
    }
}
