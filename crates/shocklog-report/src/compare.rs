//! Two sessions side by side (before and after a click change): overlaid histograms,
//! shares with intervals, the change in effective damping, and whether each difference
//! is inside the noise: a difference is "inside the noise" when the two 90 % bootstrap
//! intervals overlap.

use crate::page::{draw, file_stem, write_page, ReportError};
use crate::{html, plots};
use shocklog_analysis::conditions::ConditionKey;
use shocklog_analysis::histogram::Share;
use shocklog_analysis::Summary;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One figure in both sessions.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Difference {
    /// What the figure is, e.g. `front roll compression` or `FL compression share %`.
    pub(crate) figure: String,
    /// The condition it is taken in.
    pub(crate) condition: ConditionKey,
    /// Its value in session A (a damping ratio zeta, or a share in percent).
    pub(crate) a: f64,
    /// Its value in session B.
    pub(crate) b: f64,
    /// A's 90 % block-bootstrap interval, where there is one.
    pub(crate) a_interval: Option<[f64; 2]>,
    /// B's 90 % block-bootstrap interval, where there is one.
    pub(crate) b_interval: Option<[f64; 2]>,
    /// The intervals overlap (or one is missing): the change is not shown to be real.
    pub(crate) inside_noise: bool,
}

impl Difference {
    fn new(
        figure: String,
        condition: ConditionKey,
        a: (f64, Option<[f64; 2]>),
        b: (f64, Option<[f64; 2]>),
    ) -> Difference {
        let inside_noise = match (a.1, b.1) {
            (Some([alo, ahi]), Some([blo, bhi])) => alo <= bhi && blo <= ahi,
            _ => true,
        };
        Difference {
            figure,
            condition,
            a: a.0,
            b: b.0,
            a_interval: a.1,
            b_interval: b.1,
            inside_noise,
        }
    }

    /// `inside the noise` or `outside the noise`.
    pub(crate) fn note(&self) -> &'static str {
        if self.inside_noise {
            "inside the noise"
        } else {
            "outside the noise"
        }
    }
}

fn share_pair(s: &Share) -> (f64, Option<[f64; 2]>) {
    (s.percent, Some([s.low, s.high]))
}

/// Effective ride and roll damping per axle, mode, direction and condition present in
/// both sessions.
pub(crate) fn damping_differences(a: &Summary, b: &Summary) -> Vec<Difference> {
    let mut out = Vec::new();
    for ea in &a.effective {
        let Some(eb) = b.effective.iter().find(|e| e.condition == ea.condition) else {
            continue;
        };
        for (id, ma) in ea.axles.iter() {
            let axle = id.as_str();
            let mb = &eb.axles[id];
            for (mode, (va, ia), (vb, ib)) in [
                (
                    "ride",
                    (ma.heave, ma.intervals.heave),
                    (mb.heave, mb.intervals.heave),
                ),
                (
                    "roll",
                    (ma.roll, ma.intervals.roll),
                    (mb.roll, mb.intervals.roll),
                ),
            ] {
                for (direction, xa, xb, ja, jb) in [
                    (
                        "compression",
                        va.compression,
                        vb.compression,
                        ia.compression,
                        ib.compression,
                    ),
                    ("rebound", va.rebound, vb.rebound, ia.rebound, ib.rebound),
                ] {
                    if let (Some(xa), Some(xb)) = (xa, xb) {
                        out.push(Difference::new(
                            format!("{axle} {mode} {direction}"),
                            ea.condition,
                            (xa.zeta, ja),
                            (xb.zeta, jb),
                        ));
                    }
                }
            }
        }
    }
    out
}

/// Compression and high-speed shares per damper, condition `all`.
pub(crate) fn share_differences(a: &Summary, b: &Summary) -> Vec<Difference> {
    let mut out = Vec::new();
    for ha in a
        .histograms
        .iter()
        .filter(|h| h.condition == ConditionKey::All)
    {
        let Some(hb) = b
            .histograms
            .iter()
            .find(|h| h.condition == ConditionKey::All && h.damper == ha.damper)
        else {
            continue;
        };
        let (sa, sb) = (&ha.histogram.shares, &hb.histogram.shares);
        out.push(Difference::new(
            format!("{} compression share %", ha.damper),
            ConditionKey::All,
            share_pair(&sa.compression),
            share_pair(&sb.compression),
        ));
        out.push(Difference::new(
            format!("{} high-speed share %", ha.damper),
            ConditionKey::All,
            share_pair(&sa.high_speed),
            share_pair(&sb.high_speed),
        ));
    }
    out
}

fn interval(i: Option<[f64; 2]>) -> String {
    i.map_or("-".to_owned(), |[lo, hi]| format!("{lo:.2}-{hi:.2}"))
}

fn rows(differences: &[Difference]) -> Vec<Vec<String>> {
    differences
        .iter()
        .map(|d| {
            vec![
                d.figure.clone(),
                d.condition.to_string(),
                format!("{:.2}", d.a),
                interval(d.a_interval),
                format!("{:.2}", d.b),
                interval(d.b_interval),
                format!("{:+.2}", d.b - d.a),
                d.note().to_owned(),
            ]
        })
        .collect()
}

const HEADER: [&str; 8] = [
    "figure",
    "condition",
    "A",
    "A 90 %",
    "B",
    "B 90 %",
    "B - A",
    "note",
];

/// The folder name of a comparison: `compare-A-vs-B`.
pub fn folder_name(a: &Summary, b: &Summary) -> String {
    file_stem(&format!("compare-{}-vs-{}", a.session, b.session))
}

/// Writes `dir/index.html` and its plots; returns the page.
pub fn write_compare(dir: &Path, a: &Summary, b: &Summary) -> Result<PathBuf, ReportError> {
    let y_max = plots::histogram_scale(&[a, b]);
    let damping = damping_differences(a, b);
    let shares = share_differences(a, b);
    let mut body = html::open(&format!("shocklog compare: {} vs {}", a.session, b.session));
    let _ = write!(
        body,
        "<h1>{} (A) against {} (B)</h1>\n<p>A: {} &middot; B: {}</p>\n",
        html::escape(&a.session),
        html::escape(&b.session),
        html::escape(&a.log),
        html::escape(&b.log)
    );
    body += "<section id=\"verdict\" class=\"verdict\">\n<h2>What changed</h2>\n<ul>\n";
    let clicks = |s: &Summary| -> String {
        s.clicks
            .iter()
            .map(|(axle, c)| {
                let axle = axle.as_str();
                let heave = c.heave.map_or("no heave".to_owned(), |h| {
                    format!("heave C{}/R{}", h.compression, h.rebound)
                });
                format!(
                    "{axle} corner C{}/R{}, {heave}",
                    c.corner.compression, c.corner.rebound
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    };
    let _ = writeln!(body, "<li>clicks A: {}</li>", html::escape(&clicks(a)));
    let _ = writeln!(body, "<li>clicks B: {}</li>", html::escape(&clicks(b)));
    for d in damping.iter().filter(|d| d.condition == ConditionKey::All) {
        let _ = writeln!(
            body,
            "<li class=\"{}\">{} damping {:.2} -&gt; {:.2} ({:+.2}): {}</li>",
            if d.inside_noise { "noise" } else { "" },
            html::escape(&d.figure),
            d.a,
            d.b,
            d.b - d.a,
            d.note()
        );
    }
    body += "</ul>\n<p>A difference is <em>inside the noise</em> when the two 90 % block-bootstrap intervals overlap.</p>\n</section>\n";
    body += "<section id=\"evidence\">\n<h2>Evidence</h2>\n";
    let f = draw(dir, "damping.png", |p| plots::damping(p, a, Some(b)))?;
    body += &html::figure(&f, "effective damping of A and B", "Effective damping ratio per axle, mode and condition: A blue, B red, with 90 % intervals; green: target band.");
    let f = draw(dir, "histograms.png", |p| {
        plots::histograms(p, a, Some(b), ConditionKey::All, y_max)
    })?;
    body += &html::figure(
        &f,
        "damper velocity histograms of A and B",
        "Damper velocity histograms, whole sessions: A filled, B red outline, one scale.",
    );
    body += "<h3>Effective damping</h3>\n";
    body += &html::table(&HEADER, &rows(&damping));
    body += "<h3>Histogram shares (all conditions)</h3>\n";
    body += &html::table(&HEADER, &rows(&shares));
    body += "</section>\n";
    body += html::close();
    let path = dir.join("index.html");
    write_page(&path, &body)?;
    Ok(path)
}

/// The short table `compare` prints: damping per axle, mode and direction over the whole
/// sessions, with the noise note.
pub fn render_text(a: &Summary, b: &Summary) -> String {
    let mut t = crate::table::Table::new(["figure", "A", "B", "B - A", "note"], 1);
    for d in damping_differences(a, b)
        .iter()
        .filter(|d| d.condition == ConditionKey::All)
    {
        t.row([
            d.figure.clone(),
            format!("{:.2}", d.a),
            format!("{:.2}", d.b),
            format!("{:+.2}", d.b - d.a),
            d.note().to_owned(),
        ]);
    }
    format!(
        "compare {} (A) with {} (B): effective damping, all conditions\n{}",
        // Session names come from file names: escaped whole for the terminal.
        shocklog_output::terminal::Escaped(&a.session),
        shocklog_output::terminal::Escaped(&b.session),
        t.render(2)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlapping_intervals_are_inside_the_noise() {
        let d = Difference::new(
            "x".into(),
            ConditionKey::All,
            (0.60, Some([0.55, 0.65])),
            (0.66, Some([0.62, 0.70])),
        );
        assert!(d.inside_noise);
        let d = Difference::new(
            "x".into(),
            ConditionKey::All,
            (0.60, Some([0.55, 0.65])),
            (2.10, Some([1.9, 2.3])),
        );
        assert!(!d.inside_noise);
        assert_eq!(d.note(), "outside the noise");
        let d = Difference::new(
            "x".into(),
            ConditionKey::All,
            (0.60, None),
            (2.10, Some([1.9, 2.3])),
        );
        assert!(
            d.inside_noise,
            "without an interval nothing is shown to be real"
        );
    }
}
