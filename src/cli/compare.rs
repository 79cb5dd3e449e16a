//! `shocklog compare A B [--out DIR]`: two session logs (before and after a click
//! change) analysed and set side by side in `DIR/compare-A-vs-B/index.html`, with a short
//! table of the effective damping change on stdout.

use super::analyse::{analyse_session, Session};
use super::Outcome;
use anyhow::Context as _;
use std::io::Write;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// The session before the change (a candump or ASC log, as `analyse` takes).
    #[arg(value_name = "A")]
    pub a: PathBuf,
    /// The session after the change.
    #[arg(value_name = "B")]
    pub b: PathBuf,
    /// Vehicle description (TOML); default: the built-in paper car.
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
    /// DBC for both logs; default: `LOG-STEM.dbc` beside each.
    #[arg(long, value_name = "FILE")]
    pub dbc: Option<PathBuf>,
    /// Clicks fitted in A (`corner=5/6,heave=none`); default: `A-STEM.clicks`, else the
    /// vehicle file's.
    #[arg(long, value_name = "SPEC")]
    pub clicks_a: Option<String>,
    /// Clicks fitted in B; default: `B-STEM.clicks`, else the vehicle file's.
    #[arg(long, value_name = "SPEC")]
    pub clicks_b: Option<String>,
    /// Output folder: the page goes to `DIR/compare-A-vs-B/`.
    #[arg(long, value_name = "DIR", default_value = "reports")]
    pub out: PathBuf,
}

pub fn run(args: &CompareArgs, out: &mut dyn Write) -> anyhow::Result<Outcome> {
    let analyse = |log: &PathBuf, clicks: Option<&str>| -> anyhow::Result<Session> {
        analyse_session(
            log,
            args.vehicle.as_deref(),
            args.dbc.as_deref(),
            clicks,
            &Default::default(),
        )
        .with_context(|| format!("analysing `{}`", log.display()))
    };
    // The two sessions at once: two cores.
    let (a, b) = std::thread::scope(|scope| {
        let a = scope.spawn(|| analyse(&args.a, args.clicks_a.as_deref()));
        let b = analyse(&args.b, args.clicks_b.as_deref());
        let a = a
            .join()
            .unwrap_or_else(|_| Err(anyhow::anyhow!("the analysis thread panicked")));
        (a, b)
    });
    let (a, b) = (a?, b?);
    let dir = args.out.join(shocklog_report::compare::folder_name(
        &a.summary, &b.summary,
    ));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating `{}`", dir.display()))?;
    let page = shocklog_report::compare::write_compare(&dir, &a.summary, &b.summary)?;
    out.write_all(shocklog_report::compare::render_text(&a.summary, &b.summary).as_bytes())?;
    writeln!(out, "  report: {}", page.display())?;
    Ok(
        if a.outcome == Outcome::PartialInput || b.outcome == Outcome::PartialInput {
            Outcome::PartialInput
        } else {
            Outcome::Ok
        },
    )
}
