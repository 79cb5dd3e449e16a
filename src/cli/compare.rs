//! `shocklog compare A B [--out DIR]`: two session logs (before and after a click
//! change) analysed and set side by side in `DIR/compare-A-vs-B/index.html`, with per
//! setup figure the distance to the band A -> B and its verdict on stdout. Two logs of
//! the same bytes (and DBC) at other clicks are the same data: B is then a prediction.

use super::session;
use super::{shown, Outcome};
use anyhow::Context as _;
use shocklog_output::files::OutputFolder;
use shocklog_output::terminal::escape_message;
use shocklog_report::compare::Basis;
use std::hash::Hasher as _;
use std::io::{Read as _, Write};
use std::path::{Path, PathBuf};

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
    /// Clicks fitted in A, as `analyse --clicks` takes them
    /// (`front.corner=3/4,rear.corner=4/3,rear.heave=none`, or `corner=5/6,heave=none` for
    /// both axles); default: `A-STEM.clicks`, else the vehicle file's.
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
    // Flags once, both logs resolved, then the two sessions at once.
    let common = session::Common::resolve(
        args.vehicle.as_deref(),
        args.dbc.as_deref(),
        &Default::default(),
    )?;
    let clicks_a = session::parse_clicks(args.clicks_a.as_deref(), "--clicks-a")?;
    let clicks_b = session::parse_clicks(args.clicks_b.as_deref(), "--clicks-b")?;
    common.check_clicks(clicks_a.as_ref())?;
    common.check_clicks(clicks_b.as_ref())?;
    let plan = |log: &PathBuf, clicks: Option<&session::Clicks>| {
        session::plan(log, &common, clicks).with_context(|| format!("`{}`", shown(log)))
    };
    let plans = vec![
        plan(&args.a, clicks_a.as_ref())?,
        plan(&args.b, clicks_b.as_ref())?,
    ];
    // The vehicle is one for both (`--vehicle`, else the built-in car, else attached to
    // an MCAP log, whose bytes are hashed); the DBC is `--dbc` or beside each log.
    let same_dbc = args.dbc.is_some()
        || fingerprint_if_file(&args.a.with_extension("dbc"))?
            == fingerprint_if_file(&args.b.with_extension("dbc"))?;
    let basis = match (fingerprint_if_file(&args.a)?, fingerprint_if_file(&args.b)?) {
        (Some(a), Some(b)) if a == b && same_dbc => Basis::SameData,
        _ => Basis::Measured,
    };
    let mut results = session::run_jobs(plans, 2, |plan| {
        let log = plan.log.clone();
        session::analyse(plan).with_context(|| format!("analysing `{}`", shown(&log)))
    })
    .into_iter()
    .map(|r| r.unwrap_or_else(|| Err(anyhow::anyhow!("the analysis thread panicked"))));
    let (Some(a), Some(b)) = (results.next(), results.next()) else {
        anyhow::bail!("the comparison lost a session");
    };
    let (a, b) = (a?, b?);
    let partial = a.outcome == Outcome::PartialInput || b.outcome == Outcome::PartialInput;
    let (a, b) = (&a.analysis.summary, &b.analysis.summary);
    // The page's folder is staged and swapped into place whole, as `analyse` does.
    let mut folders = OutputFolder::new(&args.out);
    let folder = folders
        .claim(&shocklog_report::compare::folder_name(a, b))
        .folder;
    session::inputs(
        &[args.a.clone(), args.b.clone()],
        &[args.vehicle.as_deref(), args.dbc.as_deref()],
    )
    .check_folder(&folders.path_of(&folder)?)?;
    let staged = folders.stage(&folder)?;
    shocklog_report::compare::write_compare(staged.path(), a, b, basis)
        .with_context(|| super::analyse::staging_context(&staged))?;
    let page = staged.final_file("index.html")?;
    staged.commit_keeping(shocklog_report::is_report_file)?;
    // The session names in the table come from file names.
    let text = shocklog_report::compare::render_text(a, b, basis);
    out.write_all(escape_message(&text).as_bytes())?;
    writeln!(out, "  report: {}", shown(&page))?;
    Ok(if partial {
        Outcome::PartialInput
    } else {
        Outcome::Ok
    })
}

/// A regular file's length and a 64-bit hash of its bytes, read in blocks; `None` when the
/// path is no regular file (a stream can be read only once, so it is not compared).
fn fingerprint_if_file(path: &Path) -> anyhow::Result<Option<(u64, u64)>> {
    if !path.is_file() {
        return Ok(None);
    }
    let reading = || {
        format!(
            "reading `{}` to tell whether A and B are the same data",
            shown(path)
        )
    };
    let mut file = std::fs::File::open(path).with_context(reading)?;
    let mut hasher = std::hash::DefaultHasher::new();
    let mut block = vec![0u8; 1 << 16];
    let mut length = 0u64;
    loop {
        let n = file.read(&mut block).with_context(reading)?;
        if n == 0 {
            return Ok(Some((length, hasher.finish())));
        }
        hasher.write(&block[..n]);
        length += n as u64;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_bytes_give_the_same_fingerprint_and_one_byte_another() {
        let dir = std::env::temp_dir().join(format!("shocklog-fingerprint-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (a, b, c) = (dir.join("a.log"), dir.join("b.log"), dir.join("c.log"));
        let bytes: Vec<u8> = (0..200_000u32).map(|i| (i % 251) as u8).collect();
        std::fs::write(&a, &bytes).unwrap();
        std::fs::write(&b, &bytes).unwrap();
        let mut other = bytes.clone();
        other[150_000] ^= 1;
        std::fs::write(&c, &other).unwrap();
        let fa = fingerprint_if_file(&a).unwrap().unwrap();
        assert_eq!(fa.0, 200_000);
        assert_eq!(Some(fa), fingerprint_if_file(&b).unwrap());
        assert_ne!(Some(fa), fingerprint_if_file(&c).unwrap());
        assert_eq!(fingerprint_if_file(&dir.join("none.dbc")).unwrap(), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
