//! What reading a CSV found beyond the line counts every reader keeps.

/// Which program wrote the CSV, from its first row.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CsvDialect {
    /// `"Format","MoTeC CSV File"`.
    Motec,
    /// `"Format","AiM CSV File"`.
    Aim,
    /// Anything else: a header row, maybe a units row, then data.
    #[default]
    Plain,
}

impl CsvDialect {
    /// The name shown to users: `MoTeC i2 CSV export`, ...
    pub fn as_str(self) -> &'static str {
        match self {
            CsvDialect::Motec => "MoTeC i2 CSV export",
            CsvDialect::Aim => "AiM Race Studio CSV export",
            CsvDialect::Plain => "plain CSV",
        }
    }
}

/// What reading a CSV found, beyond the line counts of [`crate::IngestStats`]. Line
/// numbers are 1-based file lines; examples are (line, what was wrong).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct CsvStats {
    /// Which program wrote it.
    pub dialect: CsvDialect,
    /// The field delimiter as text (`,`, `;`, `\t`).
    pub delimiter: String,
    /// Commas in numbers read as decimal points (delimiter `;` or tab).
    pub decimal_comma: bool,
    /// The header row; 0 when there was none.
    pub header_line: u64,
    /// The units row, when there is one.
    pub units_line: Option<u64>,
    /// The time column's name, without its unit.
    pub time_column: String,
    /// `s`, `ms`, `us` or `ns`.
    pub time_unit: String,
    /// Rows read as data (with a time).
    pub data_rows: u64,
    /// Blank lines (and rows of empty cells) skipped.
    pub blank_lines: u64,
    /// Rows before the header, as key -> value (MoTeC / AiM metadata).
    pub metadata: Vec<(String, String)>,
    /// Columns with no number at all: skipped.
    pub text_columns: Vec<String>,
    /// Rows whose field count differs from the header's: kept with the fields they have.
    pub ragged_rows: u64,
    /// The first ragged rows.
    pub ragged_examples: Vec<(u64, String)>,
    /// Cells of numeric columns that are not numbers: skipped.
    pub non_numeric_cells: u64,
    /// The first of them, with their column and text.
    pub non_numeric_examples: Vec<(u64, String)>,
    /// Rows with the same time as the row before.
    pub duplicate_times: u64,
    /// The first of them.
    pub duplicate_time_examples: Vec<(u64, String)>,
    /// Rows with an earlier time than the row before.
    pub backwards_times: u64,
    /// The first of them.
    pub backwards_time_examples: Vec<(u64, String)>,
}
