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

use cli::{is_usage, Cli, EXIT_ERROR, EXIT_USAGE};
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
        Err(error) if is_usage(&error) => {
            diag!("error: {error:#}");
            ExitCode::from(EXIT_USAGE)
        }
        Err(error) => {
            diag!("error: {error:#}");
            ExitCode::from(EXIT_ERROR)
        }
    }
}

/// A clap message (usage error on stderr, help or version on stdout), escaped: a usage
/// error quotes the value given, which may be a file name from a glob. (clap is built
/// without colour, so the rendered text is all there is.) A closed pipe is ignored.
fn print_clap(error: &clap::Error) {
    let text = error.render().to_string();
    let text = shocklog_output::terminal::escape_message(&text);
    let _ = if error.use_stderr() {
        std::io::stderr().write_all(text.as_bytes())
    } else {
        std::io::stdout().write_all(text.as_bytes())
    };
}

/// A reader that closed the pipe (`shocklog design | head`) is not an error.
fn is_broken_pipe(error: &anyhow::Error) -> bool {
    error.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
