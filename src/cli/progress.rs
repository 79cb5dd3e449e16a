//! Progress on a terminal (indicatif), nothing when stderr is not a terminal. What a bar
//! says is escaped: it names the log or the session, which come from a file name.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use shocklog_output::terminal::escape;
use std::io::IsTerminal as _;

/// A byte-count progress bar for reading `total` bytes of `what`.
pub fn bytes(total: u64, what: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() || total < 8 * 1024 * 1024 {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template(
        "{msg} [{bar:30}] {bytes}/{total_bytes} {bytes_per_sec} eta {eta}",
    )
    .map(|s| s.progress_chars("=> "))
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar.set_message(escape(what).into_owned());
    bar
}

/// A bar over `total` named stages of `what` (the message names the stage); hidden when
/// stderr is not a terminal or `long` is false (short work needs no bar).
pub fn stages(total: u64, what: &str, long: bool) -> ProgressBar {
    if !long || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {msg} {elapsed}")
        .map(|s| s.progress_chars("=> "))
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar.set_prefix(escape(what).into_owned());
    bar
}

/// A spinner with the elapsed time for one long step of `what` (an analysis); hidden when
/// stderr is not a terminal or `long` is false.
pub fn spinner(what: &str, long: bool) -> ProgressBar {
    if !long || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template("{spinner} {msg} {elapsed}")
        .unwrap_or_else(|_| ProgressStyle::default_spinner());
    bar.set_style(style);
    bar.set_message(escape(what).into_owned());
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    bar
}
