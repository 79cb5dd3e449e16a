//! Why a CSV cannot be made into a table at all.

/// A CSV that cannot be made into a table at all (line numbers are 1-based).
#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    /// Reading failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// Data came before any row naming the columns.
    #[error("no header row before the first data row (line {first_data_line}); expected a row naming the columns, e.g. `Time,pot_fl,pot_fr`")]
    NoHeader {
        /// The first row whose first cell is a number.
        first_data_line: u64,
    },
    /// The first lines held no header followed by data.
    #[error("no header and data rows in the first {lines} lines; expected a row naming the columns with a time column (`Time`, `time_s`, `timestamp`, ...), then data rows")]
    NoLayout {
        /// How many lines were looked at.
        lines: usize,
    },
    /// A line before the layout was found is over the line reader's limit: most likely
    /// the header, whose absence the other layout errors would wrongly report.
    #[error("line {line} is {length} bytes long, over the {limit}-byte limit on a line, and was skipped; no header and data rows were found without it (a header with that many columns is not read)")]
    LineTooLong {
        /// The first overlong line.
        line: u64,
        /// Its length, bytes.
        length: u64,
        /// The limit, bytes.
        limit: usize,
    },
    /// The samples would take more memory than the bound every reader keeps.
    #[error("by line {line} the CSV's samples would take about {needed_mb} MiB (16 bytes each: a time and a value), over the bound of 4x its size plus 100 MiB ({limit_mb} MiB); its cells are too short for their number (`1,1,1,...`) to be read")]
    TooManySamples {
        /// The line at which the bound was passed (or the estimate made).
        line: u64,
        /// The memory needed (or estimated for the whole file), MiB.
        needed_mb: u64,
        /// The bound, MiB.
        limit_mb: u64,
    },
    /// `--time-column` names no column of the header.
    #[error("the header on line {header_line} has no column `{asked}`; columns: {}", columns.join(", "))]
    NoSuchTimeColumn {
        /// The header row.
        header_line: u64,
        /// The name asked for.
        asked: String,
        /// The header's columns, quoted, for the message.
        columns: Vec<String>,
    },
    /// No column is named as a time and the first is not increasing numbers.
    #[error("no time column: the header on line {header_line} names none (`Time`, `time_s`, `Time [s]`, `timestamp`, ...) and its first column `{first}` is not increasing numbers\nhint: give `--time-column NAME`; columns: {}", columns.join(", "))]
    NoTimeColumn {
        /// The header row.
        header_line: u64,
        /// The first column's name.
        first: String,
        /// The header's columns, quoted, for the message.
        columns: Vec<String>,
    },
    /// The time column's unit is not a unit of time shocklog reads.
    #[error("time column `{column}` has unit `{unit}`; expected s, ms, us or ns")]
    TimeUnit {
        /// The time column's name.
        column: String,
        /// Its unit as written.
        unit: String,
    },
}
