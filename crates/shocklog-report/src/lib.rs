//! Reports: the PNG plots and the self-contained HTML page of a session
//! (`DIR/<session>/index.html` beside `summary.json`), and the before/after comparison
//! of two sessions (`shocklog compare`). See `docs/report.md`. The report computes
//! nothing physical: it draws the `Summary` and the `Traces` of
//! `shocklog_analysis::Analysis`.

#![warn(missing_docs)]
#![warn(unreachable_pub)]

pub mod compare;
pub mod csv_tables;
pub mod design_tables;
pub(crate) mod html;
mod page;
pub(crate) mod plots;
pub mod season;
pub mod table;

pub use html::{clicks_text, described};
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
    /// The design procedure for the vehicle (`shocklog design`), shown as tables in the
    /// design section.
    pub design: &'a shocklog_vehicle::design::Design,
}

/// Whether a file in a session or compare folder is one the report (or `analyse`, its
/// `summary.json`) writes: the page, the summary and the plots, by their names (a
/// user's `setup-sheet.png` or `traces-notes.png` is not ours; `analyse --tables csv`'s
/// `histograms.csv`, `shares.csv` and `damping.csv` are, so a rerun without the flag
/// leaves no stale table beside a new summary). A later run replaces
/// these; anything else a user put in the folder is kept (see
/// `shocklog_output::files::StagedFolder::commit_keeping`).
pub fn is_report_file(name: &str) -> bool {
    matches!(
        name,
        "index.html"
            | "summary.json"
            | "damping.png"
            | "dyno.png"
            | "roll-gradient.png"
            | "roll-fit.png"
            | "spectra.png"
            | "speed_bars.png"
            | "histograms.csv"
            | "shares.csv"
            | "damping.csv"
    ) || (name.starts_with("histograms") && name.ends_with(".png"))
        || matches!(name, "traces.png" | "traces-window.png")
        || name
            .strip_prefix("traces-lap-")
            .and_then(|n| n.strip_suffix(".png"))
            .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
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
    body += &html::page_head(s);
    body += &html::verdict_section(s);
    body += &html::laps_section(s);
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
    step("plotting speed bars");
    let f = draw(dir, "speed_bars.png", |p| plots::speed_bars(p, s))?;
    body += "<h3>Low- and high-speed shares per corner</h3>\n";
    body += &html::figure(&f, "low- and high-speed bump and rebound shares per corner and condition", "Share of time in low-speed (LS) and high-speed (HS) bump and rebound per corner and condition (the histograms' four-way shares at each damper's knee): left corner's bar beside the right's, one scale on every panel.");
    body += "<details><summary>shares with intervals, every damper and condition</summary>\n";
    body += &html::shares_table(s);
    body += "</details>\n";

    step("plotting dyno curves");
    let f = draw(dir, "dyno.png", |p| plots::dyno(p, traces))?;
    body += "<h3>Dyno curves: every click</h3>\n";
    body += &html::figure(&f, "damper force against velocity for every click, the session's and the recommended clicks highlighted", "Damper force against velocity for every click of each damper's dyno table (grey; compression right, rebound left), as the analysis models it: straight between the tabulated velocities, the last segment extended past the table's end (dashed). Blue: the session's clicks; red: the setup's recommendation; shaded: the damper velocities of 98 % of the session (1st to 99th percentile, the wider of an axle's two corners).");

    step("plotting traces");
    let t0 = traces.start_s;
    let f = draw(dir, "traces.png", |p| {
        plots::traces(p, s, &traces.session, t0, &traces.laps_s)
    })?;
    body += "<h3>Traces</h3>\n";
    let caption = "Per damper its travel and velocity (each kind on one scale), then lateral and longitudinal acceleration, speed, brake and steering where the vehicle maps them, on one time axis: the minimum to the maximum per pixel column, so no spike is lost; the conditions shaded, laps dashed.";
    body += &html::figure(
        &f,
        "damper travel and velocity, and the driver channels, against time",
        caption,
    );
    if let Some(window) = &traces.window {
        let f = draw(dir, "traces-window.png", |p| {
            plots::traces(p, s, window, t0, &traces.laps_s)
        })?;
        let (a, b) = (window.start_s - t0, window.end_s - t0);
        body += &format!("<h3>Traces, {a:.2} to {b:.2} s (<code>--window</code>)</h3>\n");
        body += &html::figure(&f, "the traces over the window, at full detail", caption);
    }
    // One figure per lap, once the analysis finds laps (issue 16 fills `laps`).
    for (k, lap) in traces.laps.iter().enumerate() {
        let f = draw(dir, &format!("traces-lap-{}.png", k + 1), |p| {
            plots::traces(p, s, lap, t0, &traces.laps_s)
        })?;
        body += &format!("<details><summary>lap {}</summary>\n", k + 1);
        body += &html::figure(&f, &format!("the traces over lap {}", k + 1), caption);
        body += "</details>\n";
    }
    body += &html::condition_key();

    step("plotting spectra");
    let f = draw(dir, "spectra.png", |p| plots::spectra(p, traces))?;
    body += "<h3>Frequency content</h3>\n";
    body += &html::figure(&f, "power spectral density of body and wheel motion", "Power spectral density (Welch, Hann window, half-overlapping segments) of the body's heave, roll and pitch and of each wheel's travel (from the pots), log axes over 0.3-50 Hz. Marks: the design's ride frequency (green), the roll frequency identified from motion (purple, where identified) and wheel hop (grey, the corner's unsprung mass on tyre and wheel rate); front thick, rear thin. Below: the body/wheel transmissibility per axle where both motions are measured.");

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
    body += &html::design_section(report.design, report.vehicle_origin);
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
        sample_with(
            stem,
            vehicle,
            shocklog_analysis::Settings::for_vehicle(vehicle),
        )
    }

    /// [`sample`] with its analysis settings.
    fn sample_with(
        stem: &str,
        vehicle: &Vehicle,
        settings: shocklog_analysis::Settings,
    ) -> Analysis {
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
            log_info: &ingest.info,
            clicks_source: "the vehicle file",
        };
        shocklog_analysis::analyse_table(ingest.table, vehicle, &settings, &session).unwrap()
    }

    fn no_heave_car() -> Vehicle {
        let base = shocklog_vehicle::default_vehicle().unwrap();
        shocklog_vehicle::ClicksOverride::parse("corner=5/6,heave=none")
            .unwrap()
            .apply(&base)
            .unwrap()
    }

    /// Width and height from a PNG's signature and IHDR chunk, once the whole image
    /// decodes to those dimensions.
    fn png_size(path: &Path) -> (u32, u32) {
        let decoded = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let bytes = std::fs::read(path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
        assert_eq!(&bytes[12..16], b"IHDR");
        let be =
            |k: usize| u32::from_be_bytes([bytes[k], bytes[k + 1], bytes[k + 2], bytes[k + 3]]);
        let size = (be(16), be(20));
        assert_eq!(
            (decoded.width(), decoded.height()),
            size,
            "{}",
            path.display()
        );
        size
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
        // What a log says of its session: in the heading's line and the session table.
        summary.info.log.venue = Some(EVIL.to_owned());
        summary
            .info
            .log
            .extra
            .push((EVIL.to_owned(), EVIL.to_owned()));
        let dir = scratch("escape");
        let report = SessionReport {
            analysis: &analysis,
            vehicle_origin: EVIL,
            design: &shocklog_vehicle::design::design(&vehicle),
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
        // Vehicle name, signal, warning, log path, session and origin, the venue (twice)
        // and a further pair of the log's (key and value): each shows escaped.
        assert!(
            html.matches("&lt;script&gt;").count() >= 10,
            "{}",
            html.matches("&lt;script&gt;").count()
        );
        assert_eq!(stages.len(), 8, "{stages:?}");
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
        // and fit, spectra and speed bars.
        assert_eq!(images.len(), 18, "{images:?}");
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
    fn spectra_and_speed_bars_draw_the_analysis_values() {
        let car = shocklog_vehicle::default_vehicle().unwrap();
        let analysis = sample("autocross", &car);
        let s = &analysis.summary;
        // Speed bars: the summary's four-way shares, `all` first, one scale over all.
        let (rows, top) = plots::bars::bar_rows(s);
        let fl_all = s
            .histograms
            .iter()
            .find(|h| h.condition == ConditionKey::All && h.damper == "FL")
            .unwrap();
        assert_eq!(rows[0].condition, ConditionKey::All);
        assert_eq!(
            rows[0].axles[0][0],
            Some(plots::bars::four_shares(&fl_all.histogram.shares))
        );
        let conditions = s.histograms.iter().filter(|h| h.damper == "FL").count();
        assert_eq!(rows.len(), conditions, "one row per condition");
        let every: Vec<f64> = rows
            .iter()
            .flat_map(|r| r.axles.iter().flatten().flatten().flatten().copied())
            .collect();
        assert_eq!(every.len(), rows.len() * 4 * 4, "four corners, four shares");
        let highest = every.iter().copied().fold(0.0, f64::max);
        assert!((top - 1.15 * highest).abs() < 1e-9, "{top} {highest}");
        for row in &rows {
            for shares in row.axles.iter().flatten().flatten() {
                let sum: f64 = shares.iter().sum();
                assert!((sum - 100.0).abs() < 0.5, "{:?}: {shares:?}", row.condition);
            }
        }
        // Spectra: the marks by hand (fs2019.toml): wheel hop front
        // sqrt((90.27 + 200 lb/in / 1.10^2 + 450 lb/in / (2 * 1.04^2)) N/mm / 11 kg) / 2 pi.
        let spectra = &analysis.traces.spectra;
        let mark = |kind, axle| {
            spectra
                .marks
                .iter()
                .find(|m| m.kind == kind && m.axle == axle)
                .map(|m| m.hz)
        };
        use shocklog_analysis::spectra::MarkKind;
        use shocklog_vehicle::AxleId;
        assert!((mark(MarkKind::WheelHop, AxleId::Front).unwrap() - 18.93).abs() < 0.01);
        assert!((mark(MarkKind::WheelHop, AxleId::Rear).unwrap() - 19.24).abs() < 0.01);
        assert_eq!(mark(MarkKind::Ride, AxleId::Front), Some(5.0));
        assert_eq!(mark(MarkKind::Ride, AxleId::Rear), Some(4.7));
        assert_eq!(
            mark(MarkKind::RollIdentified, AxleId::Front),
            s.identification.front.natural_frequency_hz
        );
        assert_eq!(
            spectra.segment_samples, 1024,
            "200 Hz slow clock, 0.25 Hz aimed at"
        );
        assert_eq!((spectra.body.len(), spectra.wheels.len()), (3, 4));
        assert_eq!(s.spectra.len(), 7);
        let dir = scratch("spectra");
        plots::spectra(&dir.join("spectra.png"), &analysis.traces).unwrap();
        plots::speed_bars(&dir.join("speed_bars.png"), s).unwrap();
        // Two rows of spectra (380 px), the transmissibility curves (330: the paper car
        // maps the IMU's vertical acceleration), the legend (40).
        assert_eq!(spectra.transmissibility.len(), 2);
        assert!(spectra.transmissibility_reason.is_none());
        assert_eq!(png_size(&dir.join("spectra.png")), (1200, 1130));
        assert_eq!(
            png_size(&dir.join("speed_bars.png")),
            (1200, 120 * rows.len() as u32 + 40)
        );
    }

    #[test]
    fn a_window_and_laps_get_their_own_trace_figures_at_full_detail() {
        let car = shocklog_vehicle::default_vehicle().unwrap();
        let mut settings = shocklog_analysis::Settings::for_vehicle(&car);
        let window = shocklog_analysis::traces::TimeWindow::parse("20:22").unwrap();
        settings.traces.window = Some(window);
        let mut analysis = sample_with("autocross", &car, settings);
        let traces = &mut analysis.traces;
        let panels = traces.window.clone().unwrap();
        let rate = analysis.summary.rate_hz;
        // 2 s of every pot at the analysis rate: one column per sample up to the plot's
        // 1200 columns.
        let samples = (2.0 * rate).round() as usize;
        let columns = panels.damper_velocity_mm_s[0].columns.len();
        assert!(
            columns.abs_diff(samples.min(1200)) <= samples.div_ceil(1200) + 1,
            "{columns} columns for {samples} samples"
        );
        assert!((panels.start_s - traces.start_s - 20.0).abs() < 1e-9);
        // Issue 16 fills the laps; a stand-in lap gives its own folded figure.
        traces.laps_s = vec![panels.start_s, panels.end_s];
        traces.laps = vec![panels];
        let dir = scratch("window");
        let report = SessionReport {
            analysis: &analysis,
            vehicle_origin: "built-in",
            design: &shocklog_vehicle::design::design(&car),
        };
        let page = write_session(&dir, &report, &mut |_| {}).unwrap();
        let html = std::fs::read_to_string(&page).unwrap();
        for (image, heights) in [
            ("traces.png", 1500..1900),
            ("traces-window.png", 1500..1900),
            ("traces-lap-1.png", 1500..1900),
            ("dyno.png", 1000..1100),
        ] {
            assert!(html.contains(&format!("<img src=\"{image}\"")), "{image}");
            let (w, h) = png_size(&dir.join(image));
            assert!(w == 1200 && heights.contains(&h), "{image}: {w}x{h}");
            assert!(is_report_file(image), "{image}");
        }
        // A user's own traces notes are kept on a rerun; only the names written are ours.
        for theirs in ["traces-notes.png", "traces-lap-.png", "traces-lap-2b.png"] {
            assert!(!is_report_file(theirs), "{theirs}");
        }
        assert!(html.contains("<summary>lap 1</summary>"));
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
