//! The `shocklog` binary: parse arguments, run, map the outcome to an exit code.

use clap::Parser as _;

/// `eprintln!` for every diagnostic (errors, warnings, notes, what was written): the
/// whole text with the control characters of any string from input inside escaped, its
/// own line breaks kept (`shocklog_output::terminal::escape_message`). A string escaped
/// where the message was put together is not escaped again: escaped text holds none.
macro_rules! diag {
    ($($arg:tt)*) => {
        eprintln!(
            "{}",
            shocklog_output::terminal::escape_message(&format!($($arg)*))
        )
    };
}

mod cli;

use cli::{Cli, EXIT_ERROR, EXIT_USAGE};
use std::io::Write as _;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(error) => {
            // --help and --version are not errors; clap knows which is which.
            let code = if error.use_stderr() { EXIT_USAGE } else { 0 };
            print_clap(&error);
            return ExitCode::from(code);
        }
    };
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let result = cli::run(cli, &mut out).and_then(|outcome| {
        out.flush()?;
        Ok(outcome)
    });
    match result {
        Ok(outcome) => ExitCode::from(outcome.exit_code()),
        Err(error) if is_broken_pipe(&error) => ExitCode::SUCCESS,
        Err(error) => {
            diag!("error: {error:#}");
            ExitCode::from(EXIT_ERROR)
        }
    }
}

/// A clap message (usage error, help, version). A usage error quotes the value given,
/// which may be a file name from a glob: with a control character in it, the message is
/// printed plain (without clap's colours) and escaped.
fn print_clap(error: &clap::Error) {
    let plain = error.render().to_string();
    match shocklog_output::terminal::escape_message(&plain) {
        std::borrow::Cow::Borrowed(_) => {
            let _ = error.print();
        }
        std::borrow::Cow::Owned(escaped) if error.use_stderr() => eprint!("{escaped}"),
        std::borrow::Cow::Owned(escaped) => print!("{escaped}"),
    }
}

/// A reader that closed the pipe (`shocklog design | head`) is not an error.
fn is_broken_pipe(error: &anyhow::Error) -> bool {
    error.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
