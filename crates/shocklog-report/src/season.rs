//! The season page (`shocklog season`): per axle, the effective ride and roll damping of
//! every session against its date, the clicks of each session written beside its
//! points and the target band shaded; and the axle's high-speed shares over the
//! sessions. `season.html` with `season-front.png`, `season-rear.png` beside it.

use crate::html;
use crate::page::{draw, write_page, ReportError};
use crate::plots::style::{canvas, tick, PlotResult, AXIS, BAND, FONT, LABEL, TITLE};
use plotters::prelude::*;
use shocklog_vehicle::{AxleId, PerAxle};
use std::path::{Path, PathBuf};

/// One figure of one session: the ratio and its interval where known.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeasonFigure {
    /// Damping ratio.
    pub zeta: f64,
    /// Its 90 % interval.
    pub interval: Option<[f64; 2]>,
}

/// One axle of one session.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SeasonAxle {
    /// Ride damping ratio, compression.
    pub ride_compression: Option<SeasonFigure>,
    /// Ride damping ratio, rebound.
    pub ride_rebound: Option<SeasonFigure>,
    /// Roll damping ratio, both directions.
    pub roll: Option<SeasonFigure>,
    /// The clicks fitted, as `--clicks` writes them for the axle.
    pub clicks: String,
    /// High-speed bump and rebound shares of the axle's corner dampers (mean of left and
    /// right), percent.
    pub high_speed_percent: Option<[f64; 2]>,
}

/// One session of the season.
#[derive(Clone, Debug, PartialEq)]
pub struct SeasonSession {
    /// The session's name.
    pub session: String,
    /// Its start, ISO 8601, where known.
    pub start_time: Option<String>,
    /// Its start in days since 1970-01-01 UTC, for the date axis; `None`: placed after
    /// the dated sessions in the order given.
    pub day: Option<f64>,
    /// Where, where known.
    pub venue: Option<String>,
    /// Per axle.
    pub axles: PerAxle<SeasonAxle>,
}

/// What the season page shows.
pub struct SeasonPage<'a> {
    /// The sessions, in date order.
    pub sessions: &'a [SeasonSession],
    /// The target damping band.
    pub band: [f64; 2],
    /// Logs that could not be analysed, with why.
    pub failed: &'a [(String, String)],
    /// The tool's version.
    pub version: &'a str,
}

/// Whether a file in the season folder is one `season` writes.
pub fn is_season_file(name: &str) -> bool {
    matches!(
        name,
        "season.html" | "season.parquet" | "season-front.png" | "season-rear.png"
    )
}

/// The x position of each session: its day where dated, else one day after the last
/// dated one per undated session, in order.
fn positions(sessions: &[SeasonSession]) -> Vec<f64> {
    let last = sessions
        .iter()
        .filter_map(|s| s.day)
        .fold(f64::NEG_INFINITY, f64::max);
    let mut next = if last.is_finite() { last + 1.0 } else { 0.0 };
    sessions
        .iter()
        .map(|s| {
            s.day.unwrap_or_else(|| {
                next += 1.0;
                next - 1.0
            })
        })
        .collect()
}

/// `YYYY-MM-DD` of a day number (days since 1970-01-01).
fn date_of_day(day: f64) -> String {
    let (y, m, d) = shocklog_ingest::civil::civil_from_days(day.floor() as i64);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Writes the season page and its plots into `dir` (which exists); returns the page.
pub fn write_season(dir: &Path, page: &SeasonPage<'_>) -> Result<PathBuf, ReportError> {
    let mut body = html::open("shocklog: season");
    body += &format!(
        "<h1>Season</h1>\n<p>{} sessions &middot; target damping ratio {:.2}&ndash;{:.2} &middot; shocklog {}</p>\n",
        page.sessions.len(),
        page.band[0],
        page.band[1],
        html::escape(page.version)
    );
    let dated = page.sessions.iter().any(|s| s.day.is_some());
    for axle in AxleId::BOTH {
        let file = draw(dir, &format!("season-{axle}.png"), |path| {
            season_plot(path, page, axle)
        })?;
        body += &format!(
            "<section id=\"{axle}\">\n<h2>{} axle</h2>\n",
            capitalised(axle)
        );
        body += &html::figure(
            &file,
            &format!("{axle} axle damping over the season"),
            &format!(
                "Effective ride (compression, rebound) and roll damping ratio of every session{}, with its 90 % interval; the clicks fitted written above each session; the target band shaded. Below: the share of time the corner dampers spent above their knee, bump and rebound.",
                if dated { " against its date" } else { " in the order given (no session has a date)" }
            ),
        );
        body += "</section>\n";
    }
    let rows: Vec<Vec<String>> = page
        .sessions
        .iter()
        .map(|s| {
            let z =
                |f: Option<SeasonFigure>| f.map_or("-".to_owned(), |f| format!("{:.2}", f.zeta));
            vec![
                s.session.clone(),
                s.start_time.clone().unwrap_or_default(),
                s.venue.clone().unwrap_or_default(),
                s.axles.front.clicks.clone(),
                z(s.axles.front.ride_compression),
                z(s.axles.front.ride_rebound),
                z(s.axles.front.roll),
                s.axles.rear.clicks.clone(),
                z(s.axles.rear.ride_compression),
                z(s.axles.rear.ride_rebound),
                z(s.axles.rear.roll),
            ]
        })
        .collect();
    body += "<section id=\"sessions\">\n<h2>Sessions</h2>\n";
    body += &html::table(
        &[
            "session",
            "start",
            "venue",
            "front clicks",
            "F ride C",
            "F ride R",
            "F roll",
            "rear clicks",
            "R ride C",
            "R ride R",
            "R roll",
        ],
        &rows,
    );
    body += "</section>\n";
    if !page.failed.is_empty() {
        body += "<section id=\"failed\">\n<h2>Not analysed</h2>\n";
        let rows: Vec<Vec<String>> = page
            .failed
            .iter()
            .map(|(log, why)| vec![log.clone(), why.clone()])
            .collect();
        body += &html::table(&["log", "why"], &rows);
        body += "</section>\n";
    }
    body += html::close();
    let path = dir.join("season.html");
    write_page(&path, &body)?;
    Ok(path)
}

fn capitalised(axle: AxleId) -> &'static str {
    match axle {
        AxleId::Front => "Front",
        AxleId::Rear => "Rear",
    }
}

/// One axle: ratios over the season above, high-speed shares below.
fn season_plot(path: &Path, page: &SeasonPage<'_>, axle: AxleId) -> PlotResult {
    let root = canvas(path, (1200, 900))?;
    let (top, bottom) = root.split_vertically(600);
    let x = positions(page.sessions);
    let (x_min, x_max) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    let (x_min, x_max) = if x_min.is_finite() {
        (x_min - 1.0, x_max + 1.0)
    } else {
        (0.0, 1.0)
    };
    let dated = page.sessions.iter().any(|s| s.day.is_some());
    let label_x = |v: &f64| {
        if dated {
            date_of_day(*v)
        } else {
            format!("{v:.0}")
        }
    };
    let figures: Vec<(usize, &str, SeasonFigure, RGBColor, f64)> = page
        .sessions
        .iter()
        .enumerate()
        .flat_map(|(i, s)| {
            let a = &s.axles[axle];
            [
                (a.ride_compression, "ride C", RGBColor(31, 119, 180), -0.15),
                (a.ride_rebound, "ride R", RGBColor(255, 127, 14), 0.0),
                (a.roll, "roll", RGBColor(148, 103, 189), 0.15),
            ]
            .into_iter()
            .filter_map(move |(f, name, colour, dx)| f.map(|f| (i, name, f, colour, dx)))
        })
        .collect();
    let y_max = figures
        .iter()
        .map(|(_, _, f, _, _)| f.interval.map_or(f.zeta, |[_, hi]| hi.max(f.zeta)))
        .fold(page.band[1] * 1.3, f64::max)
        .min(5.0);
    let mut chart = ChartBuilder::on(&top)
        .caption(
            format!(
                "{} axle: effective damping ratio per session",
                capitalised(axle)
            ),
            (FONT, TITLE),
        )
        .margin(10)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x_min..x_max, 0.0..y_max)?;
    chart
        .configure_mesh()
        .x_label_formatter(&label_x)
        .y_label_formatter(&tick)
        .y_desc("damping ratio")
        .label_style((FONT, AXIS))
        .draw()?;
    chart.draw_series(std::iter::once(Rectangle::new(
        [(x_min, page.band[0]), (x_max, page.band[1])],
        BAND.mix(0.15).filled(),
    )))?;
    for (name, colour) in [
        ("ride C", RGBColor(31, 119, 180)),
        ("ride R", RGBColor(255, 127, 14)),
        ("roll", RGBColor(148, 103, 189)),
    ] {
        let points: Vec<(f64, f64)> = figures
            .iter()
            .filter(|f| f.1 == name)
            .map(|(i, _, f, _, dx)| (x[*i] + dx, f.zeta))
            .collect();
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 5, colour.filled())))?
            .label(name)
            .legend(move |(px, py)| Circle::new((px + 10, py), 5, colour.filled()));
    }
    chart.draw_series(figures.iter().filter_map(|(i, _, f, colour, dx)| {
        f.interval.map(|[lo, hi]| {
            PathElement::new(
                vec![(x[*i] + dx, lo), (x[*i] + dx, hi)],
                colour.stroke_width(2),
            )
        })
    }))?;
    chart.draw_series(page.sessions.iter().enumerate().map(|(i, s)| {
        Text::new(
            s.axles[axle].clicks.clone(),
            (x[i] - 0.3, y_max * 0.97),
            (FONT, LABEL).into_font().color(&BLACK),
        )
    }))?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FONT, LABEL))
        .draw()?;
    let shares: Vec<(f64, [f64; 2])> = page
        .sessions
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.axles[axle].high_speed_percent.map(|p| (x[i], p)))
        .collect();
    let share_max = shares
        .iter()
        .map(|(_, p)| p[0].max(p[1]))
        .fold(5.0, f64::max)
        * 1.15;
    let mut lower = ChartBuilder::on(&bottom)
        .caption(
            "high-speed shares (corner dampers, above the knee)",
            (FONT, LABEL),
        )
        .margin(10)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x_min..x_max, 0.0..share_max)?;
    lower
        .configure_mesh()
        .x_label_formatter(&label_x)
        .y_label_formatter(&tick)
        .y_desc("% of time")
        .label_style((FONT, AXIS))
        .draw()?;
    for (k, name, colour) in [
        (0, "high-speed bump", RGBColor(31, 119, 180)),
        (1, "high-speed rebound", RGBColor(214, 39, 40)),
    ] {
        lower
            .draw_series(LineSeries::new(
                shares.iter().map(|(x, p)| (*x, p[k])),
                colour.stroke_width(2),
            ))?
            .label(name)
            .legend(move |(px, py)| {
                PathElement::new(vec![(px, py), (px + 20, py)], colour.stroke_width(2))
            });
        lower.draw_series(
            shares
                .iter()
                .map(|(x, p)| Circle::new((*x, p[k]), 4, colour.filled())),
        )?;
    }
    lower
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FONT, LABEL))
        .draw()?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn days_print_as_civil_dates() {
        assert_eq!(date_of_day(0.0), "1970-01-01");
        // 2026-06-14 is day 20618; a leap day.
        assert_eq!(date_of_day(20618.4), "2026-06-14");
        assert_eq!(date_of_day(11016.0), "2000-02-29");
    }

    #[test]
    fn undated_sessions_follow_the_dated_ones() {
        let session = |day: Option<f64>| SeasonSession {
            session: "s".into(),
            start_time: None,
            day,
            venue: None,
            axles: PerAxle::default(),
        };
        let sessions = [
            session(Some(10.0)),
            session(None),
            session(Some(12.0)),
            session(None),
        ];
        assert_eq!(positions(&sessions), vec![10.0, 13.0, 12.0, 14.0]);
    }

    #[test]
    fn the_page_escapes_names_and_its_plots_are_pngs() {
        let dir = std::env::temp_dir().join(format!("shocklog-season-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let figure = |zeta| {
            Some(SeasonFigure {
                zeta,
                interval: Some([zeta - 0.05, zeta + 0.05]),
            })
        };
        let axle = SeasonAxle {
            ride_compression: figure(0.6),
            ride_rebound: figure(0.8),
            roll: figure(0.7),
            clicks: "C3/R4".into(),
            high_speed_percent: Some([4.0, 3.0]),
        };
        let sessions = vec![SeasonSession {
            session: "<script>".into(),
            start_time: Some("2026-06-14T10:00:00Z".into()),
            day: Some(20618.4),
            venue: Some("A & B".into()),
            axles: PerAxle {
                front: axle.clone(),
                rear: axle,
            },
        }];
        let failed = vec![("bad<.log".to_owned(), "not a log".to_owned())];
        let page = SeasonPage {
            sessions: &sessions,
            band: [0.6, 0.8],
            failed: &failed,
            version: "0.1.0",
        };
        let path = write_season(&dir, &page).unwrap();
        let html = std::fs::read_to_string(&path).unwrap();
        assert!(html.contains("&lt;script&gt;") && !html.contains("<script>"));
        assert!(html.contains("A &amp; B") && html.contains("bad&lt;.log"));
        for axle in ["front", "rear"] {
            let png = std::fs::read(dir.join(format!("season-{axle}.png"))).unwrap();
            assert!(png.starts_with(b"\x89PNG"));
            assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), 1200);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
