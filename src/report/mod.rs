//! Reports: the PNG plots and the self-contained HTML page of a session
//! (`DIR/<session>/index.html` beside `summary.json`), and the before/after comparison
//! of two sessions (`shocklog compare`). See `docs/report.md`.

pub mod compare;
pub mod html;
pub mod plots;
pub mod series;

use crate::analysis::Summary;
use crate::vehicle::Vehicle;
use series::ReportSeries;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("drawing `{file}`: {message}")]
    Plot { file: PathBuf, message: String },
    #[error("writing `{file}`: {source}")]
    Write {
        file: PathBuf,
        source: std::io::Error,
    },
}

/// What a session's report is made from.
pub struct SessionReport<'a> {
    pub summary: &'a Summary,
    pub series: &'a ReportSeries,
    pub vehicle: &'a Vehicle,
    /// Where the vehicle came from (its file, or the built-in default), shown on the page.
    pub vehicle_origin: &'a str,
    /// The design procedure as text (`shocklog design`), shown in the design section.
    pub design_text: &'a str,
}

/// A file-name-safe form of a condition or session name.
fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' })
        .collect()
}

/// Draws one plot into `dir`, naming the file in any error.
pub(crate) fn draw(
    dir: &Path,
    file: &str,
    plot: impl FnOnce(&Path) -> Result<(), Box<dyn std::error::Error>>,
) -> Result<String, ReportError> {
    let path = dir.join(file);
    plot(&path).map_err(|e| ReportError::Plot {
        file: path.clone(),
        message: e.to_string(),
    })?;
    Ok(file.to_owned())
}

pub(crate) fn write_page(path: &Path, page: &str) -> Result<(), ReportError> {
    std::fs::write(path, page).map_err(|source| ReportError::Write {
        file: path.to_path_buf(),
        source,
    })
}

/// Writes the plots and `index.html` of a session into `dir` (which exists); `step` is
/// told each stage (a progress bar). Returns the page's path.
pub fn write_session(
    dir: &Path,
    report: &SessionReport<'_>,
    step: &mut dyn FnMut(&str),
) -> Result<PathBuf, ReportError> {
    let s = report.summary;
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
    body += "<section id=\"evidence\">\n<h2>Evidence</h2>\n";

    step("plotting effective damping");
    let f = draw(dir, "damping.png", |p| plots::damping(p, s, None))?;
    body += "<h3>Effective damping against the target band</h3>\n";
    body += &html::figure(&f, "effective damping ratio per axle, mode and condition", "Energy-equivalent damping ratio per axle, mode and condition (dyno curves at the session's clicks), compression and rebound, with 90 % block-bootstrap intervals; the green band is the target.");

    step("plotting histograms");
    body += "<h3>Damper velocity histograms</h3>\n";
    let f = draw(dir, "histograms-all.png", |p| plots::histograms(p, s, None, "all", y_max))?;
    body += &html::figure(&f, "damper velocity histograms, all conditions", "Damper velocity histograms, whole session, one scale for every panel and condition. C/R: compression and rebound share of time with the 90 % interval; |v| > knee: the high-speed share (vertical lines: the knee).");
    let conditions: Vec<String> = s
        .histograms
        .iter()
        .map(|h| h.condition.clone())
        .filter(|c| c != "all")
        .fold(Vec::new(), |mut v, c| {
            if !v.contains(&c) {
                v.push(c);
            }
            v
        });
    for condition in &conditions {
        let name = format!("histograms-{}.png", file_stem(condition));
        let f = draw(dir, &name, |p| plots::histograms(p, s, None, condition, y_max))?;
        body += &format!(
            "<details><summary>{}</summary>\n{}</details>\n",
            html::escape(condition),
            html::figure(&f, &format!("damper velocity histograms, {condition}"), &format!("Damper velocity histograms in {condition}, same scale as above."))
        );
    }
    body += "<details><summary>shares with intervals, every damper and condition</summary>\n";
    body += &html::shares_table(s);
    body += "</details>\n";

    step("plotting dyno curves");
    let f = draw(dir, "dyno.png", |p| plots::dyno(p, s, report.vehicle))?;
    body += "<h3>Dyno curves at the session's clicks</h3>\n";
    body += &html::figure(&f, "damper force against velocity with the measured velocity distribution", "Damper force against velocity at the session's clicks (dashed: the end of the dyno table, beyond it the last segment is extended), with the measured velocity distribution of the axle's corner dampers (grey, right axis).");

    step("plotting traces");
    let f = draw(dir, "traces.png", |p| plots::traces(p, s, report.series))?;
    body += "<h3>Damper traces</h3>\n";
    body += &html::figure(&f, "damper velocity and travel against time", "Damper velocity and travel against log time (minimum to maximum per pixel column), conditions shaded:");
    body += &html::condition_key();

    step("plotting roll");
    let f = draw(dir, "roll-gradient.png", |p| plots::roll_gradient(p, s, report.series))?;
    body += "<h3>Roll against lateral acceleration</h3>\n";
    body += &html::figure(&f, "roll angle against lateral acceleration", "Suspension roll against lateral acceleration (decimated samples), the gradient fitted over steady cornering (red) and the target gradient (green, dashed), both through the data's centre.");
    let f = draw(dir, "roll-fit.png", |p| plots::identification(p, s, report.series))?;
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
