//! Reports: the PNG plots and the self-contained HTML page of a session
//! (`DIR/<session>/index.html` beside `summary.json`), and the before/after comparison
//! of two sessions (`shocklog compare`). See `docs/report.md`. The report computes
//! nothing physical: it draws the `Summary` and the `Traces` of
//! `shocklog_analysis::Analysis`.

#![warn(missing_docs)]
#![warn(unreachable_pub)]

pub mod compare;
pub(crate) mod html;
mod page;
pub(crate) mod plots;
pub mod season;
pub mod table;

pub use page::ReportError;
use page::{draw, file_stem, write_page};
use shocklog_analysis::conditions::ConditionKey;
use shocklog_analysis::Analysis;
use std::path::{Path, PathBuf};

/// What a session's report is made from.
pub struct SessionReport<'a> {
    /// The session's analysis: its summary and traces.
    pub analysis: &'a Analysis,
    /// Where the vehicle came from (its file, or the built-in default), shown on the page.
    pub vehicle_origin: &'a str,
    /// The design procedure as text (`shocklog design`), shown in the design section.
    pub design_text: &'a str,
}

/// Whether a file in a session or compare folder is one the report (or `analyse`, its
/// `summary.json`) writes: the page, the summary and the plots, by their names (a
/// user's `setup-sheet.png` is not ours). A later run replaces
/// these; anything else a user put in the folder is kept (see
/// `shocklog_output::files::StagedFolder::commit_keeping`).
pub fn is_report_file(name: &str) -> bool {
    matches!(
        name,
        "index.html"
            | "summary.json"
            | "damping.png"
            | "dyno.png"
            | "traces.png"
            | "roll-gradient.png"
            | "roll-fit.png"
    ) || (name.starts_with("histograms") && name.ends_with(".png"))
}

/// Writes the plots and `index.html` of a session into `dir` (which exists); `step` is
/// told each stage (a progress bar). Returns the page's path.
pub fn write_session(
    dir: &Path,
    report: &SessionReport<'_>,
    step: &mut dyn FnMut(&str),
) -> Result<PathBuf, ReportError> {
    let s = &report.analysis.summary;
    let traces = &report.analysis.traces;
    let y_max = plots::histogram_scale(&[s]);
    let mut body = html::open(&format!("shocklog: {}", s.session));
    body += &format!(
        "<h1>{}</h1>\n<p>{} &middot; {:.1} s &middot; {}</p>\n",
        html::escape(&s.session),
        html::escape(&s.vehicle),
        s.duration_s,
        html::escape(&s.log)
    );
    body += &html::verdict_section(s);
    body += &html::roll_section(s);
    body += "<section id=\"evidence\">\n<h2>Evidence</h2>\n";

    step("plotting effective damping");
    let f = draw(dir, "damping.png", |p| plots::damping(p, s, None))?;
    body += "<h3>Effective damping against the target band</h3>\n";
    body += &html::figure(&f, "effective damping ratio per axle, mode and condition", "Energy-equivalent damping ratio per axle, mode and condition (dyno curves at the session's clicks), compression and rebound, with 90 % block-bootstrap intervals; the green band is the target.");

    step("plotting histograms");
    body += "<h3>Damper velocity histograms</h3>\n";
    let f = draw(dir, "histograms-all.png", |p| {
        plots::histograms(p, s, None, ConditionKey::All, y_max)
    })?;
    body += &html::figure(&f, "damper velocity histograms, all conditions", "Damper velocity histograms, whole session: per axle the left and right corners overlaid, the heave damper beside; the same velocity axis and scale on every panel, condition and page. Samples beyond the range count in the end bins. Legend: the low-/high-speed (LS/HS) bump and rebound shares of time; dashed lines: the knee.");
    body += &html::four_way_table(s, ConditionKey::All);
    let conditions: Vec<ConditionKey> = s
        .histograms
        .iter()
        .map(|h| h.condition)
        .filter(|c| *c != ConditionKey::All)
        .fold(Vec::new(), |mut v, c| {
            if !v.contains(&c) {
                v.push(c);
            }
            v
        });
    for condition in &conditions {
        let name = format!("histograms-{}.png", file_stem(condition.as_str()));
        let f = draw(dir, &name, |p| {
            plots::histograms(p, s, None, *condition, y_max)
        })?;
        body += &format!(
            "<details><summary>{}</summary>\n{}</details>\n",
            html::escape(condition.as_str()),
            html::figure(
                &f,
                &format!("damper velocity histograms, {condition}"),
                &format!("Damper velocity histograms in {condition}, same axes as above.")
            ) + &html::four_way_table(s, *condition)
        );
    }
    body += "<details><summary>shares with intervals, every damper and condition</summary>\n";
    body += &html::shares_table(s);
    body += "</details>\n";

    step("plotting dyno curves");
    let f = draw(dir, "dyno.png", |p| plots::dyno(p, s, traces))?;
    body += "<h3>Dyno curves at the session's clicks</h3>\n";
    body += &html::figure(&f, "damper force against velocity with the measured velocity distribution", "Damper force against velocity at the session's clicks (dashed: the end of the dyno table, beyond it the last segment is extended), with the measured velocity distribution of the axle's corner dampers (grey, right axis).");

    step("plotting traces");
    let f = draw(dir, "traces.png", |p| plots::traces(p, s, traces))?;
    body += "<h3>Damper traces</h3>\n";
    body += &html::figure(&f, "damper velocity and travel against time", "Damper velocity and travel against log time (minimum to maximum per pixel column), conditions shaded:");
    body += &html::condition_key();

    step("plotting roll");
    let f = draw(dir, "roll-gradient.png", |p| {
        plots::roll_gradient(p, s, traces)
    })?;
    body += "<h3>Roll against lateral acceleration</h3>\n";
    body += &html::figure(&f, "roll angle against lateral acceleration", "Suspension roll against lateral acceleration (decimated samples), the gradient fitted over steady cornering (red) and the target gradient (green, dashed), both through the data's centre.");
    let f = draw(dir, "roll-fit.png", |p| plots::identification(p, s, traces))?;
    body += "<h3>Roll identified from motion</h3>\n";
    body += &html::figure(&f, "roll identification fit", "The low-passed measured roll and the fitted second-order model driven by the measured lateral acceleration, over the longest fitted stretch (at most 20 s).");
    body += "</section>\n";

    step("writing the page");
    body += "<section id=\"design\">\n<h2>Design tables</h2>\n<p>The design procedure for this vehicle (<code>shocklog design</code>).</p>\n<pre>";
    body += &html::escape(report.design_text);
    body += "</pre>\n</section>\n";
    body += &html::metadata_section(s, report.vehicle_origin);
    body += html::close();
    let path = dir.join("index.html");
    write_page(&path, &body)?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use shocklog_ingest::dbc::Dbc;
    use shocklog_vehicle::{Vehicle, DEFAULT_DYNO_CSV};

    const EVIL: &str = "<script>alert(1)</script>\"quotes'";

    /// A shipped sample session analysed for the report, with the car as fitted.
    fn sample(stem: &str, vehicle: &Vehicle) -> Analysis {
        let log = PathBuf::from(format!(
            "{}/../../logs/{stem}.log",
            env!("CARGO_MANIFEST_DIR")
        ));
        let dbc = Dbc::load(&log.with_extension("dbc")).unwrap();
        let options = shocklog_ingest::ReadOptions {
            dbc: Some(&dbc),
            ..shocklog_ingest::ReadOptions::default()
        };
        let ingest = shocklog_ingest::read(&log, &options).unwrap();
        let session = shocklog_analysis::SessionInfo {
            name: stem,
            ingest: &ingest.stats,
        };
        let settings = shocklog_analysis::Settings::for_vehicle(vehicle);
        shocklog_analysis::analyse_table(ingest.table, vehicle, &settings, &session).unwrap()
    }

    fn no_heave_car() -> Vehicle {
        let base = shocklog_vehicle::default_vehicle().unwrap();
        shocklog_vehicle::ClicksOverride::parse("corner=5/6,heave=none")
            .unwrap()
            .apply(&base)
            .unwrap()
    }

    /// Width and height from a PNG's signature and IHDR chunk.
    fn png_size(path: &Path) -> (u32, u32) {
        let bytes = std::fs::read(path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
        assert_eq!(&bytes[12..16], b"IHDR");
        let be =
            |k: usize| u32::from_be_bytes([bytes[k], bytes[k + 1], bytes[k + 2], bytes[k + 3]]);
        (be(16), be(20))
    }

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("shocklog-report-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn every_user_string_is_escaped_and_the_plots_are_pngs() {
        // A vehicle file whose name and a signal name carry markup and both quotes.
        let toml = shocklog_vehicle::DEFAULT_VEHICLE_TOML.replace(
            "name = \"FS2019 (paper)\"",
            "name = \"<script>alert(1)</script>\\\"quotes'\"",
        );
        assert_ne!(
            toml,
            shocklog_vehicle::DEFAULT_VEHICLE_TOML,
            "the name line was replaced"
        );
        let vehicle =
            shocklog_vehicle::parse_str(&toml, EVIL, &|_| Ok(DEFAULT_DYNO_CSV.to_owned())).unwrap();
        assert_eq!(vehicle.name, EVIL);
        let mut analysis = sample("autocross", &vehicle);
        let summary = &mut analysis.summary;
        summary.channels[0].signal = EVIL.to_owned();
        summary.warnings.push(format!("{EVIL} warning"));
        summary.log = format!("logs/{EVIL}.log");
        summary.session = EVIL.to_owned();
        let dir = scratch("escape");
        let report = SessionReport {
            analysis: &analysis,
            vehicle_origin: EVIL,
            design_text: &format!("shocklog design: {EVIL}"),
        };
        let mut stages = Vec::new();
        let page = write_session(&dir, &report, &mut |s| stages.push(s.to_owned())).unwrap();
        let html = std::fs::read_to_string(&page).unwrap();
        assert!(
            !html.contains("<script"),
            "no raw script tag from the inputs"
        );
        assert!(!html.contains("quotes'"), "single quotes escaped too");
        assert!(html.contains("&lt;script&gt;alert(1)&lt;/script&gt;&quot;quotes&#39;"));
        // Vehicle name, signal, warning, log path, session and origin: each shows escaped.
        assert!(
            html.matches("&lt;script&gt;").count() >= 6,
            "{}",
            html.matches("&lt;script&gt;").count()
        );
        assert_eq!(stages.len(), 6, "{stages:?}");
        // The verdict comes before the evidence, the evidence before the design tables.
        let at = |needle: &str| html.find(needle).unwrap_or_else(|| panic!("{needle}"));
        assert!(
            at("id=\"verdict\"") < at("id=\"evidence\"")
                && at("id=\"evidence\"") < at("id=\"design\"")
        );
        let images: Vec<&str> = html
            .split("<img src=\"")
            .skip(1)
            .filter_map(|s| s.split('"').next())
            .collect();
        // One histogram page per condition present (corner phases once per side, the
        // standstill its own) and `all`: 11, plus damping, dyno, traces, roll gradient
        // and fit.
        assert_eq!(images.len(), 16, "{images:?}");
        // A four-way table under each of the 11 histogram figures.
        assert_eq!(html.matches("<th>high-speed rebound</th>").count(), 11);
        assert!(html.contains("<th>avg rebound mm/s</th>"));
        for image in images {
            assert!(
                !image.contains('/') && image.ends_with(".png"),
                "relative, beside the page: {image}"
            );
            let (w, h) = png_size(&dir.join(image));
            assert_eq!(w, 1200, "{image}");
            // The roll fit of a roll not identified is a one-line placeholder (390 px).
            let least = if image == "roll-fit.png" { 300 } else { 500 };
            assert!((least..=2000).contains(&h), "{image}: {h}");
        }
        assert!(
            !html.contains("http://") && !html.contains("https://"),
            "no network resource"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn compare_finds_the_roll_damping_change_outside_the_noise() {
        let with_heave = shocklog_vehicle::default_vehicle().unwrap();
        let a = sample("autocross", &with_heave).summary;
        let b = sample("autocross-no-heave", &no_heave_car()).summary;
        let differences = compare::damping_differences(&a, &b);
        let roll = differences
            .iter()
            .find(|d| d.condition == ConditionKey::All && d.figure == "front roll compression")
            .unwrap();
        // Heave dampers carry no roll: corner C3/R4 gives about 0.72, corner C5/R6 about
        // 1.94 on the sample sessions' kerbed track (the paper's 0.69 against 2.2 at
        // 25 mm/s; the truth over both directions is 0.76 and 1.85).
        assert!((roll.a - 0.72).abs() < 0.05, "{roll:?}");
        assert!((roll.b - 1.94).abs() < 0.1, "{roll:?}");
        assert!(!roll.inside_noise, "{roll:?}");
        let [lo, hi] = roll.a_interval.unwrap();
        assert!(lo < roll.a && roll.a < hi && hi - lo < 0.12, "{roll:?}");
        // The same session against itself: every difference inside the noise.
        assert!(compare::damping_differences(&a, &a)
            .iter()
            .all(|d| d.inside_noise));
        let dir = scratch("compare");
        let page = compare::write_compare(&dir, &a, &b, compare::Basis::Measured).unwrap();
        let html = std::fs::read_to_string(page).unwrap();
        // Front roll compression 0.72 (0.02 over the band) -> 1.94 (1.24 over).
        assert!(
            html.contains(
                "<td>front roll compression</td><td class=\"num\">0.72</td>"
            ) && html.contains("<td class=\"num\">0.02 -&gt; 1.24</td><td>worse</td><td>outside the noise</td>"),
            "{html}"
        );
        assert!(html.contains("<strong>Measured: two sessions&#39; data</strong>"));
        assert!(!html.contains("prediction"), "two sessions' data: {html}");
        // The whole session and one overlay per condition both sessions have: 11.
        let images = html.matches("<img src=\"histograms-").count();
        assert_eq!(images, 11, "{html}");
        assert_eq!(png_size(&dir.join("histograms-all.png")).0, 1200);
        assert_eq!(png_size(&dir.join("histograms-slalom.png")).0, 1200);
        assert_eq!(png_size(&dir.join("damping.png")).0, 1200);
        let text = compare::render_text(&a, &b, compare::Basis::Measured);
        assert!(text.contains("front roll compression"), "{text}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The same log at A's own recommendation: B's figures are A's velocities through
    /// the dyno curves at the recommended clicks, so the prediction is exact.
    #[test]
    fn the_same_data_at_the_recommendation_reproduces_the_prediction() {
        let car = shocklog_vehicle::default_vehicle().unwrap();
        let a = sample("autocross", &car).summary;
        let spec = shocklog_vehicle::ClicksOverride::parse(&a.setup.clicks).unwrap();
        let b = sample("autocross", &spec.apply(&car).unwrap()).summary;
        let checks = compare::prediction_checks(&a, &b);
        assert_eq!(
            checks.len(),
            2,
            "both axles at A's recommendation: {checks:?}"
        );
        for (check, (_, setup)) in checks.iter().zip(a.setup.axles()) {
            assert_eq!(check.rows.len(), setup.figures.len(), "{check:?}");
            for (row, figure) in check.rows.iter().zip(&setup.figures) {
                assert_eq!(row.predicted, figure.predicted);
                assert!(
                    (row.measured - row.predicted).abs() < 1e-6,
                    "{} {}: {row:?}",
                    check.axle,
                    row.figure
                );
                assert_eq!(row.in_band, figure.in_band, "{row:?}");
            }
        }
        let text = compare::render_text(&a, &b, compare::Basis::SameData);
        assert!(text.contains("same data at other clicks: a prediction through the dyno curves, not a measurement"), "{text}");
        assert!(!text.contains("outside the noise"), "{text}");
        // Front ride rebound 0.88 (0.18 over the band) predicted 0.72, 0.02 over it (the
        // recommendation keeps rebound damping above compression).
        assert!(
            text.lines().any(|l| l.starts_with("  front ride rebound")
                && l.contains("0.18 -> 0.02")
                && l.contains("predicted better")),
            "{text}"
        );
    }
}
