//! What is wrong with a DBC file: unreadable, too large, a syntax error. (A bad signal
//! is a warning, not an error: see `compile`.)

/// DBC files larger than this are refused, bytes. A real one is well under a few
/// megabytes (a whole car's); at 16 MiB can-dbc parses in about 2 s and the compiled
/// file takes about 10 times its size (a 59 MB file took 6 s, past the 5 s the readers
/// allow themselves).
pub(super) const MAX_DBC_BYTES: u64 = 16 * 1024 * 1024;

/// A DBC that cannot be used, naming the file (and the line, where known).
#[derive(Debug, thiserror::Error)]
pub enum DbcError {
    /// The file could not be read.
    #[error("cannot read DBC `{path}`")]
    Read {
        /// The DBC file.
        path: String,
        /// What the OS said.
        #[source]
        source: std::io::Error,
    },
    /// The file is over the size limit.
    #[error("DBC `{path}` is {size} bytes; the limit is {MAX_DBC_BYTES}")]
    TooLarge {
        /// The DBC file.
        path: String,
        /// Its size, bytes.
        size: u64,
    },
    /// The text is not DBC syntax.
    #[error("DBC `{origin}`{}: syntax error: {message}", line_suffix(*line))]
    Syntax {
        /// Where the DBC came from.
        origin: String,
        /// 1-based line of the error, where the parser says.
        line: Option<usize>,
        /// The parser's message, on one line.
        message: String,
    },
}

/// ` line N`, or nothing when the line is not known.
fn line_suffix(line: Option<usize>) -> String {
    line.map(|l| format!(" line {l}")).unwrap_or_default()
}
