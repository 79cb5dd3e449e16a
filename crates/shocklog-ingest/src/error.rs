//! Why a log could not be read at all (damage short of that is counted in the stats).

use crate::csv::CsvError;
use crate::dbc::DbcError;

/// A log that could not be read at all. Each names the log (its path, or `<input>` for
/// logs read from memory).
#[derive(Debug, thiserror::Error)]
pub enum IngestError {
    /// The file could not be opened or read.
    #[error("cannot read `{path}`")]
    Read {
        /// The log.
        path: String,
        /// What the OS said.
        #[source]
        source: std::io::Error,
    },
    /// The file has no bytes.
    #[error("`{path}` is empty")]
    Empty {
        /// The log.
        path: String,
    },
    /// No known format matches the file's first bytes.
    #[error("cannot tell the format of `{path}`: {reason}; expected a candump log (`(1436509053.850870) can0 123#DEADBEEF`), candump stdout output, a Vector ASC or BLF file, a PEAK TRC file (`;$FILEVERSION=2.1`), an MDF4 file (`MDF     4.10`), a MoTeC `.ld` file or a CSV with a header row")]
    UnknownFormat {
        /// The log.
        path: String,
        /// What the first bytes looked like instead.
        reason: String,
    },
    /// The DBC could not be read or compiled.
    #[error(transparent)]
    Dbc(#[from] DbcError),
    /// A CSV log whose layout (header, time column) could not be made out.
    #[error("cannot read `{path}` as CSV")]
    Csv {
        /// The log.
        path: String,
        /// What was missing.
        #[source]
        source: CsvError,
    },
}
