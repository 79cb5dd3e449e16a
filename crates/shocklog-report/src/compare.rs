//! Two sessions side by side (before and after a click change): per figure of the
//! setup (each axle's ride compression, ride rebound and roll) the distance to the target
//! band in A and in B and a plain verdict (better, worse, no change); when B was run at
//! A's recommendation, A's prediction against B's measurement; overlaid histograms per
//! condition, shares with intervals, and the change in effective damping. A difference is
//! "inside the noise" when the two 90 % bootstrap intervals overlap. When A and B are the
//! same data at other clicks ([`Basis::SameData`]) B is a prediction, and says so.

use crate::page::{draw, file_stem, write_page, ReportError};
use crate::{html, plots};
use shocklog_analysis::conditions::ConditionKey;
use shocklog_analysis::histogram::Share;
use shocklog_analysis::suggest::{AxleSetup, FigureDirection, FigureId, Mode};
use shocklog_analysis::summary::{ModeEffective, Targets};
use shocklog_analysis::Summary;
use shocklog_vehicle::AxleId;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What B is against A.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Basis {
    /// Two sessions' data: B's figures are measured.
    Measured,
    /// The same data (the same log bytes, DBC and vehicle) at other clicks: B's figures
    /// are A's damper velocities through the dyno curves at B's clicks, a prediction.
    SameData,
}

/// What the comparison is, in one line: the headline of the page and the terminal.
pub fn headline(a: &Summary, b: &Summary, basis: Basis) -> &'static str {
    match basis {
        Basis::Measured => "measured: two sessions' data",
        Basis::SameData if a.clicks == b.clicks => {
            "same data at the same clicks: nothing changed, nothing to compare"
        }
        Basis::SameData => {
            "same data at other clicks: a prediction through the dyno curves, not a measurement"
        }
    }
}

/// The least change of a figure's distance to the band that counts as a change: a
/// hundredth or two is what a re-run of the same car measures differently.
pub(crate) const LEAST_CHANGE: f64 = 0.02;

/// Whether B is nearer the band than A.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Effect {
    /// B is nearer the band.
    Better,
    /// B is further from the band.
    Worse,
    /// The difference is not shown (or too small to matter).
    Unchanged,
}

/// Why a [`Effect`] is what it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Reason {
    /// The two 90 % intervals overlap: inside the noise.
    IntervalsOverlap,
    /// A session has no interval for the figure: nothing is shown to be real.
    NoInterval,
    /// The distance to the band moved by less than [`LEAST_CHANGE`].
    UnderLeastChange,
    /// The intervals are apart and the distance moved by at least [`LEAST_CHANGE`].
    IntervalsApart,
}

impl Effect {
    /// `better`, `worse`, `no change`; prefixed `predicted` for the same data.
    pub(crate) fn word(self, basis: Basis) -> &'static str {
        match (basis, self) {
            (Basis::Measured, Effect::Better) => "better",
            (Basis::Measured, Effect::Worse) => "worse",
            (Basis::Measured, Effect::Unchanged) => "no change",
            (Basis::SameData, Effect::Better) => "predicted better",
            (Basis::SameData, Effect::Worse) => "predicted worse",
            (Basis::SameData, Effect::Unchanged) => "predicted no change",
        }
    }
}

impl Reason {
    /// The reason in words; of the same data never "outside the noise" (the two figures
    /// come from the same samples).
    pub(crate) fn words(self, basis: Basis) -> &'static str {
        match (self, basis) {
            (Reason::IntervalsOverlap, _) => "90 % intervals overlap",
            (Reason::NoInterval, _) => "no 90 % interval",
            (Reason::UnderLeastChange, _) => "distance moves under 0.02",
            (Reason::IntervalsApart, Basis::Measured) => "outside the noise",
            (Reason::IntervalsApart, Basis::SameData) => "intervals apart",
        }
    }
}

/// `Some(true)` when both intervals are there and overlap, `None` without one of them.
fn overlap(a: Option<[f64; 2]>, b: Option<[f64; 2]>) -> Option<bool> {
    let ([alo, ahi], [blo, bhi]) = (a?, b?);
    Some(alo <= bhi && blo <= ahi)
}

/// How far a damping ratio lies outside the session's target band (0 inside).
pub(crate) fn distance_to_band(zeta: f64, targets: &Targets) -> f64 {
    (targets.damping_ratio_min - zeta)
        .max(zeta - targets.damping_ratio_max)
        .max(0.0)
}

/// The change of one figure from its distances to the band and its intervals.
fn classify(
    a_distance: f64,
    b_distance: f64,
    a_interval: Option<[f64; 2]>,
    b_interval: Option<[f64; 2]>,
) -> (Effect, Reason) {
    match overlap(a_interval, b_interval) {
        None => (Effect::Unchanged, Reason::NoInterval),
        Some(true) => (Effect::Unchanged, Reason::IntervalsOverlap),
        Some(false) if (b_distance - a_distance).abs() < LEAST_CHANGE => {
            (Effect::Unchanged, Reason::UnderLeastChange)
        }
        Some(false) if b_distance < a_distance => (Effect::Better, Reason::IntervalsApart),
        Some(false) => (Effect::Worse, Reason::IntervalsApart),
    }
}

/// One setup figure of an axle in both sessions, with its distance to the band.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FigureChange {
    /// The axle.
    pub(crate) axle: AxleId,
    /// Ride or roll, and the direction.
    pub(crate) figure: FigureId,
    /// The damping ratio in A (condition `all`).
    pub(crate) a: f64,
    /// The damping ratio in B.
    pub(crate) b: f64,
    /// A's 90 % interval.
    pub(crate) a_interval: Option<[f64; 2]>,
    /// B's 90 % interval.
    pub(crate) b_interval: Option<[f64; 2]>,
    /// A's distance to A's target band.
    pub(crate) a_distance: f64,
    /// B's distance to B's target band.
    pub(crate) b_distance: f64,
    /// Better, worse or no change.
    pub(crate) change: Effect,
    /// Why.
    pub(crate) reason: Reason,
}

impl FigureChange {
    /// `front ride compression`, `rear roll`.
    pub(crate) fn name(&self) -> String {
        format!("{} {}", self.axle, self.figure.name())
    }
}

/// A session's setup of an axle.
fn axle_setup(s: &Summary, axle: AxleId) -> Option<&AxleSetup> {
    s.setup.axles().find(|(id, _)| *id == axle).map(|(_, a)| a)
}

/// The setup's figures of an axle: ride compression and rebound, and roll as one figure
/// unless either session splits it into compression and rebound.
fn figure_ids(a: &Summary, b: &Summary, axle: AxleId) -> Vec<FigureId> {
    use FigureDirection::{Both, Compression, Rebound};
    let splits_roll = |s: &Summary| {
        axle_setup(s, axle).is_some_and(|setup| {
            setup
                .figures
                .iter()
                .any(|f| f.mode == Mode::Roll && f.direction != Both)
        })
    };
    let id = |mode, direction| FigureId { mode, direction };
    let mut ids = vec![id(Mode::Ride, Compression), id(Mode::Ride, Rebound)];
    if splits_roll(a) || splits_roll(b) {
        ids.extend([id(Mode::Roll, Compression), id(Mode::Roll, Rebound)]);
    } else {
        ids.push(id(Mode::Roll, Both));
    }
    ids
}

/// The figure's damping ratio and interval in an axle's modes.
fn figure_value(m: &ModeEffective, figure: FigureId) -> Option<(f64, Option<[f64; 2]>)> {
    let (by, intervals) = match figure.mode {
        Mode::Ride => (&m.heave, &m.intervals.heave),
        Mode::Roll => (&m.roll, &m.intervals.roll),
    };
    let (value, interval) = match figure.direction {
        FigureDirection::Compression => (by.compression, intervals.compression),
        FigureDirection::Rebound => (by.rebound, intervals.rebound),
        FigureDirection::Both => (by.both, intervals.both),
    };
    value.map(|v| (v.zeta, interval))
}

/// A session's axle modes over the whole session (condition `all`).
fn whole_session(s: &Summary, axle: AxleId) -> Option<&ModeEffective> {
    s.effective
        .iter()
        .find(|e| e.condition == ConditionKey::All)
        .map(|e| &e.axles[axle])
}

/// Per axle and setup figure present in both sessions, the distance to the band in A and
/// B and whether B is better.
pub(crate) fn figure_changes(a: &Summary, b: &Summary) -> Vec<FigureChange> {
    let mut out = Vec::new();
    for axle in AxleId::BOTH {
        let (Some(ma), Some(mb)) = (whole_session(a, axle), whole_session(b, axle)) else {
            continue;
        };
        for figure in figure_ids(a, b, axle) {
            let (Some((va, ia)), Some((vb, ib))) =
                (figure_value(ma, figure), figure_value(mb, figure))
            else {
                continue;
            };
            let (a_distance, b_distance) = (
                distance_to_band(va, &a.targets),
                distance_to_band(vb, &b.targets),
            );
            let (change, reason) = classify(a_distance, b_distance, ia, ib);
            out.push(FigureChange {
                axle,
                figure,
                a: va,
                b: vb,
                a_interval: ia,
                b_interval: ib,
                a_distance,
                b_distance,
                change,
                reason,
            });
        }
    }
    out
}

/// One figure of A's prediction at its recommendation against B's figure at those clicks.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct PredictionRow {
    /// `ride compression`, `roll`.
    pub(crate) figure: String,
    /// A's predicted damping ratio at its recommended clicks.
    pub(crate) predicted: f64,
    /// B's damping ratio (B runs at those clicks).
    pub(crate) measured: f64,
    /// Whether B's figure is inside B's target band.
    pub(crate) in_band: bool,
}

/// An axle whose clicks in B are A's recommendation.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct AxlePrediction {
    /// The axle.
    pub(crate) axle: AxleId,
    /// A's recommendation as `--clicks` takes it.
    pub(crate) clicks: String,
    /// How far a re-measured figure is expected to lie from its prediction.
    pub(crate) expected_error: f64,
    /// Every figure of A's setup that B has.
    pub(crate) rows: Vec<PredictionRow>,
}

/// Per axle where B's clicks are A's recommendation, A's predicted figures against B's.
pub(crate) fn prediction_checks(a: &Summary, b: &Summary) -> Vec<AxlePrediction> {
    let mut out = Vec::new();
    for axle in AxleId::BOTH {
        let (Some(sa), Some(sb), Some(mb)) = (
            axle_setup(a, axle),
            axle_setup(b, axle),
            whole_session(b, axle),
        ) else {
            continue;
        };
        if sa.recommended != sb.current {
            continue;
        }
        let rows = sa
            .figures
            .iter()
            .filter_map(|f| {
                let id = f.id();
                let (measured, _) = figure_value(mb, id)?;
                Some(PredictionRow {
                    figure: id.name(),
                    predicted: f.predicted,
                    measured,
                    in_band: distance_to_band(measured, &b.targets) == 0.0,
                })
            })
            .collect();
        out.push(AxlePrediction {
            axle,
            clicks: sa.clicks.clone(),
            expected_error: sa.expected_error,
            rows,
        });
    }
    out
}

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
        let inside_noise = overlap(a.1, b.1).unwrap_or(true);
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
    /// Of the same data (B a prediction), `predicted`.
    pub(crate) fn note(&self, basis: Basis) -> &'static str {
        match (basis, self.inside_noise) {
            (Basis::SameData, _) => "predicted",
            (Basis::Measured, true) => "inside the noise",
            (Basis::Measured, false) => "outside the noise",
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

fn rows(differences: &[Difference], basis: Basis) -> Vec<Vec<String>> {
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
                d.note(basis).to_owned(),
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

const CHANGE_HEADER: [&str; 8] = [
    "figure",
    "A",
    "A 90 %",
    "B",
    "B 90 %",
    "to band A -> B",
    "verdict",
    "why",
];

/// `0.18 -> 0.00`: the distances to the band.
fn distances(c: &FigureChange) -> String {
    format!("{:.2} -> {:.2}", c.a_distance, c.b_distance)
}

fn change_rows(changes: &[FigureChange], basis: Basis) -> Vec<Vec<String>> {
    changes
        .iter()
        .map(|c| {
            vec![
                c.name(),
                format!("{:.2}", c.a),
                interval(c.a_interval),
                format!("{:.2}", c.b),
                interval(c.b_interval),
                distances(c),
                c.change.word(basis).to_owned(),
                c.reason.words(basis).to_owned(),
            ]
        })
        .collect()
}

const PREDICTION_HEADER: [&str; 5] = ["figure", "A predicted", "B measured", "B - A", "B in band"];

/// A difference with its sign to three decimals; a rounding residue reads `+0.000`, not
/// `-0.000`.
fn signed(difference: f64) -> String {
    let text = format!("{difference:+.3}");
    if text == "-0.000" {
        "+0.000".to_owned()
    } else {
        text
    }
}

fn prediction_rows(p: &AxlePrediction) -> Vec<Vec<String>> {
    p.rows
        .iter()
        .map(|r| {
            vec![
                r.figure.clone(),
                format!("{:.3}", r.predicted),
                format!("{:.3}", r.measured),
                signed(r.measured - r.predicted),
                if r.in_band { "yes" } else { "no" }.to_owned(),
            ]
        })
        .collect()
}

/// `front at A's recommendation (front.corner=1/5,front.heave=6/2)`, and what B's
/// figures are on this basis.
fn prediction_title(p: &AxlePrediction, basis: Basis) -> String {
    let what = match basis {
        Basis::Measured => format!(
            "A predicted, B measured (expected within {:.2})",
            p.expected_error
        ),
        Basis::SameData => {
            "A predicted, B the same data at those clicks (so equal: this checks the arithmetic, not the closed loop)".to_owned()
        }
    };
    format!("{} at A's recommendation ({}): {what}", p.axle, p.clicks)
}

/// The count of better, worse and unchanged figures, e.g. `2 better, 4 worse, 3 no change`.
fn tally(changes: &[FigureChange], basis: Basis) -> String {
    [Effect::Better, Effect::Worse, Effect::Unchanged]
        .into_iter()
        .map(|k| {
            let n = changes.iter().filter(|c| c.change == k).count();
            format!("{n} {}", k.word(basis))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The folder name of a comparison: `compare-A-vs-B`.
pub fn folder_name(a: &Summary, b: &Summary) -> String {
    file_stem(&format!("compare-{}-vs-{}", a.session, b.session))
}

/// The conditions other than `all` with histograms in both sessions, in A's order.
fn shared_conditions(a: &Summary, b: &Summary) -> Vec<ConditionKey> {
    let mut out = Vec::new();
    for h in &a.histograms {
        let c = h.condition;
        if c != ConditionKey::All
            && !out.contains(&c)
            && b.histograms.iter().any(|hb| hb.condition == c)
        {
            out.push(c);
        }
    }
    out
}

/// The verdict section: the clicks, per setup figure the distance to the band and the
/// verdict, and A's prediction against B where B ran at A's recommendation.
fn verdict_section(a: &Summary, b: &Summary, basis: Basis) -> String {
    let changes = figure_changes(a, b);
    let mut body =
        String::from("<section id=\"verdict\" class=\"verdict\">\n<h2>Did it help?</h2>\n<ul>\n");
    let _ = writeln!(
        body,
        "<li>clicks A: {}</li>",
        html::escape(&html::clicks_text(a).join("; "))
    );
    let _ = writeln!(
        body,
        "<li>clicks B: {}</li>",
        html::escape(&html::clicks_text(b).join("; "))
    );
    let _ = writeln!(
        body,
        "<li>{}</li>\n</ul>",
        html::escape(&tally(&changes, basis))
    );
    body += &html::table(&CHANGE_HEADER, &change_rows(&changes, basis));
    body += "<p>Each figure of the setup (condition <code>all</code>; roll as one figure unless either session splits it) with its distance to the target band in A and in B. <em>No change</em> when the two 90 % block-bootstrap intervals overlap (or one is missing), or when the distance moves by less than 0.02.";
    if basis == Basis::SameData {
        body += " A and B are the same data: B's figures are A's damper velocities through the dyno curves at B's clicks, so every difference is predicted. The car moves differently at other clicks; re-measure to know.";
    }
    body += "</p>\n";
    for p in prediction_checks(a, b) {
        let _ = writeln!(
            body,
            "<h3>{}</h3>",
            html::escape(&prediction_title(&p, basis))
        );
        body += &html::table(&PREDICTION_HEADER, &prediction_rows(&p));
    }
    body + "</section>\n"
}

/// Writes `dir/index.html` and its plots; returns the page. `basis` says whether B is
/// measured or the same data at other clicks (a prediction).
pub fn write_compare(
    dir: &Path,
    a: &Summary,
    b: &Summary,
    basis: Basis,
) -> Result<PathBuf, ReportError> {
    let y_max = plots::histogram_scale(&[a, b]);
    let damping = damping_differences(a, b);
    let shares = share_differences(a, b);
    let mut body = html::open(&format!("shocklog compare: {} vs {}", a.session, b.session));
    let _ = write!(
        body,
        "<h1>{} (A) against {} (B)</h1>\n<p class=\"headline\"><strong>{}</strong></p>\n<p>A: {} &middot; B: {}</p>\n",
        html::escape(&a.session),
        html::escape(&b.session),
        html::escape(&capitalised(headline(a, b, basis))),
        html::escape(&a.log),
        html::escape(&b.log)
    );
    body += &verdict_section(a, b, basis);
    body += "<section id=\"evidence\">\n<h2>Evidence</h2>\n";
    let f = draw(dir, "damping.png", |p| plots::damping(p, a, Some(b)))?;
    body += &html::figure(&f, "effective damping of A and B", "Effective damping ratio per axle, mode and condition: A blue, B red, with 90 % intervals; green: target band.");
    let f = draw(dir, "histograms-all.png", |p| {
        plots::histograms(p, a, Some(b), ConditionKey::All, y_max)
    })?;
    body += &html::figure(
        &f,
        "damper velocity histograms of A and B",
        "Damper velocity histograms, whole sessions: A filled, B as a dark outline with a white halo in the damper's colour (visible over A's bars and the knee lines), one scale.",
    );
    for condition in shared_conditions(a, b) {
        let name = format!("histograms-{}.png", file_stem(condition.as_str()));
        let f = draw(dir, &name, |p| {
            plots::histograms(p, a, Some(b), condition, y_max)
        })?;
        let _ = writeln!(
            body,
            "<details><summary>{}</summary>\n{}</details>",
            html::escape(condition.as_str()),
            html::figure(
                &f,
                &format!("damper velocity histograms of A and B, {condition}"),
                &format!("Damper velocity histograms in {condition}, A filled, B outlined, same axes as above.")
            )
        );
    }
    body += "<h3>Effective damping</h3>\n";
    body += &html::table(&HEADER, &rows(&damping, basis));
    body += "<h3>Histogram shares (all conditions)</h3>\n";
    body += &html::table(&HEADER, &rows(&shares, basis));
    body += "</section>\n";
    body += html::close();
    let path = dir.join("index.html");
    write_page(&path, &body)?;
    Ok(path)
}

/// The text with its first letter in capitals.
fn capitalised(text: &str) -> String {
    let mut chars = text.chars();
    chars
        .next()
        .map_or_else(String::new, |c| c.to_uppercase().chain(chars).collect())
}

/// What `compare` prints: the headline (measured, or the same data: a prediction), per
/// setup figure the distance to the band A -> B with its verdict, and A's prediction
/// against B where B ran at A's recommendation.
pub fn render_text(a: &Summary, b: &Summary, basis: Basis) -> String {
    let changes = figure_changes(a, b);
    let mut t =
        crate::table::Table::new(["figure", "A", "B", "to band A -> B", "verdict", "why"], 1)
            .text_column(4)
            .text_column(5);
    for c in &changes {
        t.row([
            c.name(),
            format!("{:.2}", c.a),
            format!("{:.2}", c.b),
            distances(c),
            c.change.word(basis).to_owned(),
            c.reason.words(basis).to_owned(),
        ]);
    }
    let mut out = format!(
        "compare {} (A) with {} (B): {}\n  setup figures, all conditions: {}\n{}",
        // Session names come from file names: escaped whole for the terminal.
        shocklog_output::terminal::Escaped(&a.session),
        shocklog_output::terminal::Escaped(&b.session),
        headline(a, b, basis),
        tally(&changes, basis),
        t.render(2)
    );
    for p in prediction_checks(a, b) {
        let mut t = crate::table::Table::new(PREDICTION_HEADER, 1).text_column(4);
        for row in prediction_rows(&p) {
            t.row(row);
        }
        let _ = write!(out, "  {}\n{}", prediction_title(&p, basis), t.render(2));
    }
    out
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
        assert_eq!(d.note(Basis::Measured), "outside the noise");
        assert_eq!(d.note(Basis::SameData), "predicted");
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

    fn targets() -> Targets {
        Targets {
            damping_ratio_min: 0.65,
            damping_ratio_max: 0.70,
            roll_gradient_deg_per_g: 0.7,
            roll_gradient_suspension_deg_per_g: shocklog_vehicle::PerAxle {
                front: 0.42,
                rear: 0.44,
            },
        }
    }

    #[test]
    fn the_distance_to_the_band_is_zero_inside_and_the_gap_outside() {
        let t = targets();
        assert_eq!(distance_to_band(0.67, &t), 0.0);
        assert!((distance_to_band(0.88, &t) - 0.18).abs() < 1e-12);
        assert!((distance_to_band(0.60, &t) - 0.05).abs() < 1e-12);
    }

    #[test]
    fn a_change_needs_apart_intervals_and_two_hundredths() {
        // Intervals apart, distance 0.18 -> 0.00: better; the other way: worse.
        let (a, b) = (Some([0.86, 0.89]), Some([0.64, 0.67]));
        assert_eq!(
            classify(0.18, 0.0, a, b),
            (Effect::Better, Reason::IntervalsApart)
        );
        assert_eq!(
            classify(0.0, 0.18, b, a),
            (Effect::Worse, Reason::IntervalsApart)
        );
        // Apart, but the distance moves 0.015: no change.
        assert_eq!(
            classify(0.10, 0.085, a, b),
            (Effect::Unchanged, Reason::UnderLeastChange)
        );
        // Overlapping intervals: no change however far the distance moves.
        assert_eq!(
            classify(0.18, 0.0, Some([0.6, 0.9]), b),
            (Effect::Unchanged, Reason::IntervalsOverlap)
        );
        assert_eq!(
            classify(0.18, 0.0, None, b),
            (Effect::Unchanged, Reason::NoInterval)
        );
        assert_eq!(Effect::Better.word(Basis::SameData), "predicted better");
        assert_eq!(
            Reason::IntervalsApart.words(Basis::SameData),
            "intervals apart"
        );
        assert_eq!(signed(-1e-12), "+0.000");
        assert_eq!(signed(-0.0123), "-0.012");
    }
}
