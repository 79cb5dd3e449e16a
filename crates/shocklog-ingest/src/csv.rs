//! CSV logs: MoTeC i2 and AiM Race Studio exports and plain CSV with a time column, read
//! into the same [`SignalTable`] as the CAN logs (one signal per numeric column, named by
//! its header, with its unit).
//!
//! Layouts, as found in public readers and writers of these exports (MoTeC writers in
//! BenergyRacing/racing-data-converter-style tools, i2 export readers, test fixtures of
//! telemetry tools; searched for this module):
//! - MoTeC i2: quoted metadata rows first, `"Format","MoTeC CSV File"`, then `"Venue"`,
//!   `"Vehicle"`, `"Driver"`, `"Device"`, `"Comment"`, `"Log Date"`, `"Log Time"`,
//!   `"Sample Rate","500.000","Hz"`, `"Duration"`, `"Range"`, `"Beacon Markers"`...; one
//!   row can hold two pairs separated by empty cells (`"Log Date","..",,,"Origin
//!   Time","0.000","s"`). Blank lines, the header `"Time","Distance",...`, the units row
//!   `"s","m",...`, blank lines, then data, often with every number quoted. Some writers
//!   start with `"MoTeC CSV File",,,` or add a row of short names or channel IDs around
//!   the header. Slower channels leave empty cells.
//! - AiM Race Studio: `"Format","AiM CSV File"`, `"Session"`, `"Vehicle"`, `"Racer"`,
//!   `"Championship"`, `"Date"`, `"Time","10:00 AM"` (a metadata row whose first cell is
//!   `Time`!), `"Sample Rate"`, `"Duration"`, `"Segment"`, `"Beacon Markers",61.2,...`
//!   (numbers after the key), `"Segment Times"`, a blank row, the header `"Time","GPS
//!   Speed",...`, the units row `"s","km/h",...`, possibly a blank row, then data; often
//!   unquoted, and with `;` and decimal commas in European locales.
//!
//! So the header is found, not assumed: the last row before the first data row that names
//! a time column (`Time`, `time_s`, `Time [s]`, `timestamp`, ..., or `--time-column`)
//! and has no number in it; a data row is one whose time cell is a number. The row right
//! after the header is its units row when it holds no number. Rows before the header are
//! metadata (key -> value, kept as notes). A plain CSV is the same without metadata; its
//! units may be in the header (`pot_fl [mm]`, `pot_fl (mm)`). Without a time name the
//! first column is the time if its first values are increasing numbers.
//!
//! Assumptions, documented in `docs/csv.md`: fields do not hold line breaks (a quote left
//! open at the end of a line makes the row unreadable); `""` inside quotes is a quote;
//! the delimiter is `,`, `;` or tab, detected from the first lines (the one that splits
//! most lines into the same number of fields) unless given; with `;` or tab a comma in a
//! number is its decimal point (`1,25` is 1.25; no thousands separators); time is in
//! seconds unless its unit (units row, header brackets, `_ms` suffix) says ms, us or ns,
//! and is read exactly into integer nanoseconds (epoch seconds keep their microseconds).
//!
//! Bad input is counted, never fatal: rows with the wrong number of fields keep the
//! fields they have (counted as ragged, with line numbers); cells that are not numbers
//! are skipped and counted (columns with no number at all are text columns, listed and
//! skipped, not errors); empty cells and `NaN` are missing samples; duplicate and
//! backwards times are counted and kept (the analysis drops backwards samples per
//! channel); rows without a readable time are malformed lines; overlong lines are
//! skipped by the line reader. Memory: the first lines (at most [`PREAMBLE_LINES`]) are
//! held until the layout is known, then rows stream into the columns.

use super::lines::{self, for_each_line, Line};
use super::{Ingest, IngestStats, LogFormat, SignalData, SignalTable, EXAMPLES};
use std::io::BufRead;

/// Lines held before the layout (delimiter, header, units, time column) must be known.
pub const PREAMBLE_LINES: usize = 1000;
/// Bytes held before the layout must be known (long lines reach it before the count).
pub const PREAMBLE_BYTES: usize = 8 << 20;
/// Non-blank lines looked at to choose the delimiter.
const SNIFF_LINES: usize = 40;
/// Data rows looked at before the layout is decided (enough to check a fallback time
/// column is increasing).
const LOOKAHEAD_ROWS: usize = 64;
/// Longest metadata value kept (characters).
const MAX_METADATA_VALUE: usize = 200;
/// Most metadata entries kept.
const MAX_METADATA: usize = 100;

/// How to read a CSV: what the flags say; `None` means detect.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CsvOptions {
    /// `--delimiter`: one ASCII byte.
    pub delimiter: Option<u8>,
    /// `--time-column`: a header name (matched case-insensitively, with or without its
    /// `[unit]`).
    pub time_column: Option<String>,
}

/// Which program wrote the CSV, from its first row.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CsvDialect {
    /// `"Format","MoTeC CSV File"`.
    Motec,
    /// `"Format","AiM CSV File"`.
    Aim,
    #[default]
    Plain,
}

impl CsvDialect {
    pub fn as_str(self) -> &'static str {
        match self {
            CsvDialect::Motec => "MoTeC i2 CSV export",
            CsvDialect::Aim => "AiM Race Studio CSV export",
            CsvDialect::Plain => "plain CSV",
        }
    }
}

/// What reading a CSV found, beyond the line counts of [`IngestStats`].
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct CsvStats {
    pub dialect: CsvDialect,
    /// The field delimiter as text (`,`, `;`, `\t`).
    pub delimiter: String,
    /// Commas in numbers read as decimal points (delimiter `;` or tab).
    pub decimal_comma: bool,
    /// 1-based file line numbers; 0 when there was none.
    pub header_line: u64,
    pub units_line: Option<u64>,
    pub time_column: String,
    /// `s`, `ms`, `us` or `ns`.
    pub time_unit: String,
    /// Rows read as data (with a time).
    pub data_rows: u64,
    pub blank_lines: u64,
    /// Rows before the header, as key -> value (MoTeC / AiM metadata).
    pub metadata: Vec<(String, String)>,
    /// Columns with no number at all: skipped.
    pub text_columns: Vec<String>,
    /// Rows whose field count differs from the header's: kept with the fields they have.
    pub ragged_rows: u64,
    /// (line, what was wrong).
    pub ragged_examples: Vec<(u64, String)>,
    /// Cells of numeric columns that are not numbers: skipped.
    pub non_numeric_cells: u64,
    pub non_numeric_examples: Vec<(u64, String)>,
    /// Rows with the same time as the row before.
    pub duplicate_times: u64,
    pub duplicate_time_examples: Vec<(u64, String)>,
    /// Rows with an earlier time than the row before.
    pub backwards_times: u64,
    pub backwards_time_examples: Vec<(u64, String)>,
}

/// A CSV that cannot be made into a table at all.
#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    #[error(transparent)]
    Io(#[from] std::io::Error),
    #[error("no header row before the first data row (line {first_data_line}); expected a row naming the columns, e.g. `Time,pot_fl,pot_fr`")]
    NoHeader { first_data_line: u64 },
    #[error("no header and data rows in the first {lines} lines; expected a row naming the columns with a time column (`Time`, `time_s`, `timestamp`, ...), then data rows")]
    NoLayout { lines: usize },
    #[error("the header on line {header_line} has no column `{asked}`; columns: {}", columns.join(", "))]
    NoSuchTimeColumn {
        header_line: u64,
        asked: String,
        columns: Vec<String>,
    },
    #[error("no time column: the header on line {header_line} names none (`Time`, `time_s`, `Time [s]`, `timestamp`, ...) and its first column `{first}` is not increasing numbers\nhint: give `--time-column NAME`; columns: {}", columns.join(", "))]
    NoTimeColumn {
        header_line: u64,
        first: String,
        columns: Vec<String>,
    },
    #[error("time column `{column}` has unit `{unit}`; expected s, ms, us or ns")]
    TimeUnit { column: String, unit: String },
}

/// Reads a whole CSV from `reader`. `progress(bytes_read)` is called now and then.
pub fn read_csv<R: BufRead>(
    reader: R,
    options: &CsvOptions,
    progress: &mut dyn FnMut(u64),
) -> Result<Ingest, CsvError> {
    let mut csv = CsvReader::new(options.clone());
    for_each_line(reader, progress, |number, _, line| {
        match line {
            Line::Text(text) => csv.push_line(number, text)?,
            Line::Overlong(length) => csv.push_overlong(number, length),
        }
        Ok::<(), CsvError>(())
    })?;
    csv.finish()
}

/// The sans-IO reader: lines in (with their 1-based numbers), a table out.
pub struct CsvReader {
    options: CsvOptions,
    stats: IngestStats,
    csv: CsvStats,
    /// Lines held until the layout is known.
    pending: Vec<(u64, Vec<u8>)>,
    pending_non_blank: usize,
    pending_bytes: usize,
    next_attempt: usize,
    columns: Option<Columns>,
    fields: Fields,
}

impl CsvReader {
    pub fn new(options: CsvOptions) -> CsvReader {
        CsvReader {
            options,
            stats: IngestStats {
                format: Some(LogFormat::Csv),
                ..IngestStats::default()
            },
            csv: CsvStats::default(),
            pending: Vec::new(),
            pending_non_blank: 0,
            pending_bytes: 0,
            next_attempt: SNIFF_LINES + LOOKAHEAD_ROWS,
            columns: None,
            fields: Fields::default(),
        }
    }

    /// One line (without its line ending).
    pub fn push_line(&mut self, number: u64, text: &[u8]) -> Result<(), CsvError> {
        self.stats.lines = number;
        // Spreadsheet programs start UTF-8 files with a byte-order mark.
        let text = match number {
            1 => text.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(text),
            _ => text,
        };
        if self.columns.is_some() {
            self.data_line(number, text);
            return Ok(());
        }
        if !text.trim_ascii().is_empty() {
            self.pending_non_blank += 1;
        }
        self.pending_bytes += text.len();
        self.pending.push((number, text.to_vec()));
        if self.pending_non_blank >= self.next_attempt || self.preamble_full() {
            self.next_attempt += LOOKAHEAD_ROWS;
            self.try_layout(false)?;
        }
        Ok(())
    }

    fn preamble_full(&self) -> bool {
        self.pending.len() >= PREAMBLE_LINES || self.pending_bytes >= PREAMBLE_BYTES
    }

    /// A line over the line reader's limit, skipped.
    pub fn push_overlong(&mut self, number: u64, length: u64) {
        self.stats.lines = number;
        self.stats.overlong_lines += 1;
        self.stats.malformed_examples_push(
            number,
            format!(
                "line of {length} bytes skipped (limit {})",
                lines::MAX_LINE_BYTES
            ),
        );
    }

    /// The table and the counts.
    pub fn finish(mut self) -> Result<Ingest, CsvError> {
        if self.columns.is_none() {
            self.try_layout(true)?;
        }
        let Some(columns) = self.columns.take() else {
            // `try_layout(true)` either lays out or fails; an input of blank lines only.
            return Err(CsvError::NoLayout {
                lines: self.pending.len(),
            });
        };
        let table = columns.finish(&mut self.csv, &mut self.stats.notes);
        self.stats.notes.insert(0, self.describe_layout());
        if self.csv.data_rows == 0 {
            self.stats
                .notes
                .push("no data rows after the header".into());
        }
        if self.csv.blank_lines > 0 {
            self.stats
                .notes
                .push(format!("{} blank lines skipped", self.csv.blank_lines));
        }
        for (key, value) in &self.csv.metadata {
            self.stats.notes.push(format!("metadata: {key} = {value}"));
        }
        self.stats.csv = Some(self.csv);
        Ok(Ingest {
            table,
            stats: self.stats,
        })
    }

    fn describe_layout(&self) -> String {
        let c = &self.csv;
        format!(
            "{}: delimiter `{}`{}, header on line {}{}, time column `{}` in {}",
            c.dialect.as_str(),
            c.delimiter,
            if c.decimal_comma {
                " with decimal commas"
            } else {
                ""
            },
            c.header_line,
            c.units_line
                .map_or(String::new(), |l| format!(", units on line {l}")),
            c.time_column,
            c.time_unit
        )
    }

    /// Decides the layout from the held lines when it can; `at_end` when no more come.
    fn try_layout(&mut self, at_end: bool) -> Result<(), CsvError> {
        let give_up = at_end || self.preamble_full();
        let delimiter = match self.options.delimiter {
            // Quotes and line ends cannot delimit; a non-ASCII byte would split characters.
            Some(d) if d.is_ascii() && !matches!(d, b'"' | b'\n' | b'\r') => d,
            _ => sniff_delimiter(&self.pending),
        };
        let decimal_comma = delimiter != b',';
        let mut rows: Vec<(u64, Vec<String>, bool)> = Vec::with_capacity(self.pending.len());
        for (number, text) in &self.pending {
            let complete = self.fields.split(text, delimiter);
            let cells = (0..self.fields.len())
                .map(|i| self.fields.get(i).to_owned())
                .collect();
            rows.push((*number, cells, complete));
        }
        let Some(found) = find_layout(&rows, &self.options, decimal_comma, give_up, at_end)? else {
            return Ok(());
        };
        self.csv.dialect = dialect_of(&rows);
        self.csv.delimiter = match delimiter {
            b'\t' => "\\t".to_owned(),
            d => (d as char).to_string(),
        };
        self.csv.decimal_comma = decimal_comma;
        self.csv.header_line = rows[found.header].0;
        self.csv.units_line = found.units.map(|u| rows[u].0);
        for (_, cells, _) in rows.iter().take(found.header) {
            add_metadata(&mut self.csv.metadata, cells);
        }
        let header = &rows[found.header].1;
        let units = found.units.map(|u| &rows[u].1);
        let columns = Columns::new(
            header,
            units,
            found.time,
            delimiter,
            decimal_comma,
            &mut self.stats.notes,
        )?;
        self.csv.time_column = columns.time_name.clone();
        self.csv.time_unit = columns.time_unit.to_owned();
        self.columns = Some(columns);
        let pending = std::mem::take(&mut self.pending);
        let structured = self.csv.dialect != CsvDialect::Plain;
        for (index, (number, text)) in pending.iter().enumerate() {
            if index <= found.header {
                continue;
            }
            if Some(index) == found.units {
                continue;
            }
            if index < found.data {
                let blank = rows[index].1.iter().all(|c| c.is_empty());
                if blank {
                    self.csv.blank_lines += 1;
                } else if structured {
                    // A row of short names or channel IDs around the header.
                    self.stats
                        .notes
                        .push(format!("line {number}: skipped before the data"));
                } else {
                    self.stats.malformed(
                        *number,
                        "neither units nor data: its time cell is not a number",
                    );
                }
                continue;
            }
            self.data_line(*number, text);
        }
        Ok(())
    }

    fn data_line(&mut self, number: u64, text: &[u8]) {
        let Some(columns) = self.columns.as_mut() else {
            return;
        };
        let complete = self.fields.split(text, columns.delimiter);
        let fields = &self.fields;
        if (0..fields.len()).all(|i| fields.get(i).is_empty()) {
            self.csv.blank_lines += 1;
            return;
        }
        if !complete {
            self.stats.malformed(
                number,
                "a quoted field is not closed on this line (fields with line breaks are not supported)",
            );
            return;
        }
        columns.row(number, fields, &mut self.stats, &mut self.csv);
    }
}

/// Where things are among the held rows (indices into them).
struct Layout {
    header: usize,
    units: Option<usize>,
    /// The first data row (or the number of rows when there is none).
    data: usize,
    time: usize,
}

/// Finds header, units, time column and the first data row; `None` when more lines are
/// needed.
fn find_layout(
    rows: &[(u64, Vec<String>, bool)],
    options: &CsvOptions,
    decimal_comma: bool,
    give_up: bool,
    at_end: bool,
) -> Result<Option<Layout>, CsvError> {
    let numeric = |cell: &str| matches!(parse_cell(cell, decimal_comma), Cell::Number(_));
    let non_blank = |cells: &[String]| cells.iter().any(|c| !c.is_empty());
    let named_time = |cells: &[String]| match &options.time_column {
        Some(asked) => cells.iter().position(|c| names_match(c, asked)),
        None => cells.iter().position(|c| is_time_name(c)),
    };
    // (index, time column or None for the fallback)
    let mut header: Option<(usize, Option<usize>)> = None;
    let mut units: Option<usize> = None;
    let mut data: Option<usize> = None;
    for (index, (_, cells, _)) in rows.iter().enumerate() {
        if !non_blank(cells) {
            continue;
        }
        let no_number = cells.iter().all(|c| !numeric(c));
        let header_like = no_number && cells.len() >= 2;
        if let Some((h, _)) = header {
            let right_after = rows[h + 1..index]
                .iter()
                .all(|(_, cells, _)| !non_blank(cells));
            if right_after && units.is_none() && no_number && named_time(cells).is_none() {
                units = Some(index);
                continue;
            }
        }
        if header_like {
            if let Some(time) = named_time(cells) {
                header = Some((index, Some(time)));
                units = None;
                continue;
            }
            if header.is_none() {
                header = Some((index, None));
                units = None;
                continue;
            }
        }
        if let Some((_, time)) = header {
            let time = time.unwrap_or(0);
            if cells.get(time).is_some_and(|c| numeric(c)) {
                data = Some(index);
                break;
            }
        } else if cells.first().is_some_and(|c| numeric(c)) {
            return Err(CsvError::NoHeader {
                first_data_line: rows[index].0,
            });
        }
    }
    // Without a time name the header is not the first header-like row (a MoTeC `Format`
    // row is one) but the last before the data, or the one before it when that last one
    // is its units row (the same number of fields, right after it).
    if let (Some((_, None)), Some(data)) = (header, data) {
        let before: Vec<usize> = (0..data).filter(|&i| non_blank(&rows[i].1)).collect();
        let header_like = |i: usize| rows[i].1.len() >= 2 && rows[i].1.iter().all(|c| !numeric(c));
        if let Some(&last) = before.iter().rev().find(|&&i| header_like(i)) {
            let previous = before.iter().rev().find(|&&i| i < last).copied();
            match previous {
                Some(p) if header_like(p) && rows[p].1.len() == rows[last].1.len() => {
                    header = Some((p, None));
                    units = Some(last);
                }
                _ => {
                    header = Some((last, None));
                    units = None;
                }
            }
        }
    }
    let Some((header, time)) = header else {
        return if give_up {
            Err(CsvError::NoLayout { lines: rows.len() })
        } else {
            Ok(None)
        };
    };
    let header_cells = &rows[header].1;
    let names = || header_cells.iter().map(|c| format!("`{c}`")).collect();
    let Some(data) = data else {
        if !give_up {
            return Ok(None);
        }
        if !at_end {
            return Err(CsvError::NoLayout { lines: rows.len() });
        }
        // A header and no data: a table of empty columns.
        return Ok(Some(Layout {
            header,
            units,
            data: rows.len(),
            time: time.unwrap_or(0),
        }));
    };
    if let Some(asked) = &options.time_column {
        if time.is_none() {
            return Err(CsvError::NoSuchTimeColumn {
                header_line: rows[header].0,
                asked: asked.clone(),
                columns: names(),
            });
        }
    }
    let time = match time {
        Some(time) => time,
        None => {
            // The first column, if its first values are increasing numbers.
            let firsts: Vec<Option<f64>> = rows[data..]
                .iter()
                .filter(|(_, cells, _)| non_blank(cells))
                .take(LOOKAHEAD_ROWS)
                .map(|(_, cells, _)| match parse_cell(&cells[0], decimal_comma) {
                    Cell::Number(v) => Some(v),
                    _ => None,
                })
                .collect();
            if firsts.len() < LOOKAHEAD_ROWS && !give_up {
                return Ok(None);
            }
            let increasing =
                firsts.iter().all(Option::is_some) && firsts.windows(2).all(|w| w[0] < w[1]);
            if !increasing {
                return Err(CsvError::NoTimeColumn {
                    header_line: rows[header].0,
                    first: header_cells.first().cloned().unwrap_or_default(),
                    columns: names(),
                });
            }
            0
        }
    };
    Ok(Some(Layout {
        header,
        units,
        data,
        time,
    }))
}

fn dialect_of(rows: &[(u64, Vec<String>, bool)]) -> CsvDialect {
    let Some((_, cells, _)) = rows
        .iter()
        .find(|(_, cells, _)| cells.iter().any(|c| !c.is_empty()))
    else {
        return CsvDialect::Plain;
    };
    let first = cells.iter().take(2).cloned().collect::<Vec<_>>().join(" ");
    let lower = first.to_ascii_lowercase();
    if lower.contains("motec csv") {
        CsvDialect::Motec
    } else if lower.contains("aim csv") {
        CsvDialect::Aim
    } else {
        CsvDialect::Plain
    }
}

/// A metadata row: pairs separated by empty cells (`"Log Date","1/2/2025",,,"Origin
/// Time","0.000","s"`), each its key and the rest joined by spaces.
fn add_metadata(metadata: &mut Vec<(String, String)>, cells: &[String]) {
    for group in cells.split(|c| c.is_empty()) {
        let Some((key, rest)) = group.split_first() else {
            continue;
        };
        if metadata.len() >= MAX_METADATA {
            return;
        }
        let value: String = rest.join(" ").chars().take(MAX_METADATA_VALUE).collect();
        metadata.push((key.chars().take(MAX_METADATA_VALUE).collect(), value));
    }
}

/// Picks the delimiter that splits the most of the first lines into the same number (at
/// least two) of fields; ties go to more fields, then to `,` `;` tab in that order.
fn sniff_delimiter(lines: &[(u64, Vec<u8>)]) -> u8 {
    let sample: Vec<&[u8]> = lines
        .iter()
        .map(|(_, text)| text.as_slice())
        .filter(|text| !text.trim_ascii().is_empty())
        .take(SNIFF_LINES)
        .collect();
    let mut best = (0usize, 0usize, b',');
    for delimiter in [b',', b';', b'\t'] {
        let mut counts: Vec<usize> = sample
            .iter()
            .map(|text| count_fields(text, delimiter))
            .filter(|&n| n >= 2)
            .collect();
        counts.sort_unstable();
        let (mut mode, mut mode_count) = (0, 0);
        for run in counts.chunk_by(|a, b| a == b) {
            if run.len() > mode_count || (run.len() == mode_count && run[0] > mode) {
                (mode, mode_count) = (run[0], run.len());
            }
        }
        if (mode_count, mode) > (best.0, best.1) {
            best = (mode_count, mode, delimiter);
        }
    }
    best.2
}

fn count_fields(text: &[u8], delimiter: u8) -> usize {
    let mut quoted = false;
    let mut count = 1;
    for &b in text {
        if b == b'"' {
            quoted = !quoted;
        } else if b == delimiter && !quoted {
            count += 1;
        }
    }
    count
}

/// A row split into fields, reusing its buffers from row to row.
#[derive(Default)]
pub struct Fields {
    text: String,
    ends: Vec<(usize, usize)>,
}

impl Fields {
    /// Splits `line`: fields trimmed of spaces, quotes removed and `""` unescaped; false
    /// when a quote is left open (the field then runs to the end of the line).
    pub fn split(&mut self, line: &[u8], delimiter: u8) -> bool {
        // Positions are byte offsets into UTF-8 text: only an ASCII byte can delimit.
        let delimiter = if delimiter.is_ascii() {
            delimiter
        } else {
            b','
        };
        self.text.clear();
        self.ends.clear();
        let line = String::from_utf8_lossy(line);
        let bytes = line.as_bytes();
        let mut complete = true;
        let mut i = 0;
        loop {
            while i < bytes.len() && bytes[i] == b' ' && delimiter != b' ' {
                i += 1;
            }
            let start = self.text.len();
            if bytes.get(i) == Some(&b'"') {
                i += 1;
                let mut closed = false;
                while i < bytes.len() {
                    if bytes[i] == b'"' {
                        if bytes.get(i + 1) == Some(&b'"') {
                            self.text.push('"');
                            i += 2;
                            continue;
                        }
                        i += 1;
                        closed = true;
                        break;
                    }
                    let run = bytes[i..]
                        .iter()
                        .position(|&b| b == b'"')
                        .map_or(bytes.len(), |p| i + p);
                    self.text.push_str(&line[i..run]);
                    i = run;
                }
                complete &= closed;
                // Anything between the closing quote and the delimiter is kept.
                let run = bytes[i..]
                    .iter()
                    .position(|&b| b == delimiter)
                    .map_or(bytes.len(), |p| i + p);
                self.text.push_str(line[i..run].trim());
                i = run;
            } else {
                let run = bytes[i..]
                    .iter()
                    .position(|&b| b == delimiter)
                    .map_or(bytes.len(), |p| i + p);
                self.text.push_str(line[i..run].trim_end());
                i = run;
            }
            self.ends.push((start, self.text.len()));
            if i >= bytes.len() {
                break;
            }
            i += 1; // the delimiter
        }
        complete
    }

    pub fn len(&self) -> usize {
        self.ends.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ends.is_empty()
    }

    pub fn get(&self, index: usize) -> &str {
        self.ends
            .get(index)
            .map_or("", |&(start, end)| &self.text[start..end])
    }
}

/// A cell read as a number.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Cell {
    /// Empty or `NaN`: no sample.
    Missing,
    Number(f64),
    Text,
}

fn parse_cell(cell: &str, decimal_comma: bool) -> Cell {
    let cell = cell.trim();
    if cell.is_empty() || cell.eq_ignore_ascii_case("nan") {
        return Cell::Missing;
    }
    let parsed = if decimal_comma && cell.contains(',') {
        if cell.contains('.') || cell.matches(',').count() > 1 {
            None
        } else {
            cell.replace(',', ".").parse::<f64>().ok()
        }
    } else {
        cell.parse::<f64>().ok()
    };
    match parsed {
        Some(v) if v.is_finite() => Cell::Number(v),
        _ => Cell::Text,
    }
}

/// Seconds (times `scale_ns` ns per unit) as exact integer nanoseconds: decimal digits are
/// read as integers so `1765432100.000005` keeps its microsecond; exponents go through
/// f64. `None` for a non-number or a time outside the i64 nanosecond range.
fn parse_time_ns(cell: &str, scale_ns: i64, decimal_comma: bool) -> Option<i64> {
    let text = cell.trim();
    if text.contains(['e', 'E']) {
        let Cell::Number(v) = parse_cell(text, decimal_comma) else {
            return None;
        };
        let ns = (v * scale_ns as f64).round();
        return (ns.abs() < 9.2e18).then_some(ns as i64);
    }
    let (negative, digits) = match text.as_bytes().first() {
        Some(b'-') => (true, &text[1..]),
        Some(b'+') => (false, &text[1..]),
        _ => (false, text),
    };
    let point = |c: char| c == '.' || (decimal_comma && c == ',');
    let (whole, fraction) = match digits.find(point) {
        Some(p) => (&digits[..p], &digits[p + 1..]),
        None => (digits, ""),
    };
    let all_digits = |s: &str| s.bytes().all(|b| b.is_ascii_digit());
    if (whole.is_empty() && fraction.is_empty()) || !all_digits(whole) || !all_digits(fraction) {
        return None;
    }
    let mut ns: i128 = 0;
    for b in whole.bytes() {
        ns = ns.checked_mul(10)?.checked_add(i128::from(b - b'0'))?;
        if ns > i128::from(i64::MAX) {
            return None;
        }
    }
    ns *= i128::from(scale_ns);
    // Beyond 18 fractional digits nothing below a nanosecond is left to read.
    let fraction = &fraction[..fraction.len().min(18)];
    if !fraction.is_empty() {
        let mut value: i128 = 0;
        for b in fraction.bytes() {
            value = value * 10 + i128::from(b - b'0');
        }
        let divisor = 10i128.pow(fraction.len() as u32);
        let scaled = value * i128::from(scale_ns);
        ns += (scaled + divisor / 2) / divisor;
    }
    let ns = if negative { -ns } else { ns };
    i64::try_from(ns).ok()
}

/// Splits a header name from a unit in it: `pot_fl [mm]` and `pot_fl (mm)` give
/// (`pot_fl`, `mm`).
fn split_unit(name: &str) -> (&str, Option<&str>) {
    let name = name.trim();
    for (open, close) in [('[', ']'), ('(', ')')] {
        if let Some(inner) = name.strip_suffix(close) {
            if let Some(p) = inner.rfind(open) {
                let base = inner[..p].trim_end();
                if !base.is_empty() {
                    return (base, Some(inner[p + 1..].trim()));
                }
            }
        }
    }
    (name, None)
}

fn is_time_name(cell: &str) -> bool {
    let base = split_unit(cell).0.to_ascii_lowercase();
    [
        "time",
        "time_s",
        "time_ms",
        "time_us",
        "time_ns",
        "timestamp",
        "timestamp_s",
        "timestamp_ms",
        "time_stamp",
    ]
    .contains(&base.as_str())
}

fn names_match(cell: &str, asked: &str) -> bool {
    cell.trim().eq_ignore_ascii_case(asked.trim())
        || split_unit(cell).0.eq_ignore_ascii_case(asked.trim())
}

/// ns per unit of a time unit, and its canonical name.
fn time_scale(unit: &str) -> Option<(i64, &'static str)> {
    match unit.trim().to_ascii_lowercase().as_str() {
        "" | "s" | "sec" | "secs" | "second" | "seconds" => Some((1_000_000_000, "s")),
        "ms" | "msec" => Some((1_000_000, "ms")),
        "us" | "µs" | "μs" | "usec" => Some((1_000, "us")),
        "ns" => Some((1, "ns")),
        _ => None,
    }
}

/// Per column: how many cells were numbers and which were not.
#[derive(Default)]
struct ColumnCounts {
    /// No header name (a trailing delimiter): dropped when it holds nothing either.
    unnamed: bool,
    numbers: u64,
    texts: u64,
    examples: Vec<(u64, String)>,
}

/// The columns being filled, once the layout is known.
struct Columns {
    delimiter: u8,
    decimal_comma: bool,
    time_index: usize,
    time_name: String,
    time_unit: &'static str,
    time_scale_ns: i64,
    header_len: usize,
    /// Per field: its signal slot (`None` for the time column).
    slots: Vec<Option<usize>>,
    signals: Vec<SignalData>,
    counts: Vec<ColumnCounts>,
    last_ns: Option<i64>,
}

impl Columns {
    fn new(
        header: &[String],
        units: Option<&Vec<String>>,
        time_index: usize,
        delimiter: u8,
        decimal_comma: bool,
        notes: &mut Vec<String>,
    ) -> Result<Columns, CsvError> {
        let unit_of = |i: usize| -> Option<String> {
            let from_row = units.and_then(|u| u.get(i)).filter(|u| !u.is_empty());
            from_row
                .cloned()
                .or_else(|| split_unit(&header[i]).1.map(str::to_owned))
        };
        let time_raw = header.get(time_index).cloned().unwrap_or_default();
        let time_name = split_unit(&time_raw).0.to_owned();
        let lower = time_name.to_ascii_lowercase();
        let suffix_unit = ["ms", "us", "ns", "s"]
            .into_iter()
            .find(|u| lower.ends_with(&format!("_{u}")));
        let unit_text = unit_of(time_index)
            .or(suffix_unit.map(str::to_owned))
            .unwrap_or_default();
        let (time_scale_ns, time_unit) =
            time_scale(&unit_text).ok_or_else(|| CsvError::TimeUnit {
                column: time_name.clone(),
                unit: unit_text.clone(),
            })?;
        let mut slots = Vec::with_capacity(header.len());
        let mut signals: Vec<SignalData> = Vec::new();
        for (i, raw) in header.iter().enumerate() {
            if i == time_index {
                slots.push(None);
                continue;
            }
            let base = split_unit(raw).0;
            let mut name = if base.is_empty() {
                format!("column {}", i + 1)
            } else {
                base.to_owned()
            };
            if signals.iter().any(|s| s.name == name) {
                let mut k = 2;
                while signals.iter().any(|s| s.name == format!("{name} ({k})")) {
                    k += 1;
                }
                let renamed = format!("{name} ({k})");
                notes.push(format!(
                    "column {} repeats the name `{name}`: read as `{renamed}`",
                    i + 1
                ));
                name = renamed;
            }
            slots.push(Some(signals.len()));
            signals.push(SignalData::new(name, unit_of(i).unwrap_or_default()));
        }
        let counts = slots
            .iter()
            .enumerate()
            .filter(|(_, slot)| slot.is_some())
            .map(|(i, _)| ColumnCounts {
                unnamed: split_unit(&header[i]).0.is_empty(),
                ..ColumnCounts::default()
            })
            .collect();
        Ok(Columns {
            delimiter,
            decimal_comma,
            time_index,
            time_name,
            time_unit,
            time_scale_ns,
            header_len: header.len(),
            slots,
            signals,
            counts,
            last_ns: None,
        })
    }

    fn row(&mut self, number: u64, fields: &Fields, stats: &mut IngestStats, csv: &mut CsvStats) {
        if fields.len() <= self.time_index {
            stats.malformed(
                number,
                format!(
                    "{} fields; the time column `{}` is field {}",
                    fields.len(),
                    self.time_name,
                    self.time_index + 1
                ),
            );
            return;
        }
        let time_cell = fields.get(self.time_index);
        if time_cell.is_empty() {
            stats.malformed(number, format!("no time in column `{}`", self.time_name));
            return;
        }
        let Some(t) = parse_time_ns(time_cell, self.time_scale_ns, self.decimal_comma) else {
            stats.malformed(
                number,
                format!(
                    "time `{}` is not a number of {} (or is out of range)",
                    clip(time_cell),
                    self.time_unit
                ),
            );
            return;
        };
        csv.data_rows += 1;
        if fields.len() != self.header_len {
            csv.ragged_rows += 1;
            if csv.ragged_examples.len() < EXAMPLES {
                csv.ragged_examples.push((
                    number,
                    format!(
                        "{} fields, the header has {}{}",
                        fields.len(),
                        self.header_len,
                        if fields.len() > self.header_len {
                            " (the extra ones are ignored)"
                        } else {
                            " (the missing ones are missing samples)"
                        }
                    ),
                ));
            }
        }
        if let Some(last) = self.last_ns {
            let seconds = super::table::format_seconds(t);
            if t == last {
                csv.duplicate_times += 1;
                if csv.duplicate_time_examples.len() < EXAMPLES {
                    csv.duplicate_time_examples
                        .push((number, format!("time {seconds} s repeats")));
                }
            } else if t < last {
                csv.backwards_times += 1;
                if csv.backwards_time_examples.len() < EXAMPLES {
                    csv.backwards_time_examples.push((
                        number,
                        format!(
                            "time {seconds} s is before the previous row's {} s",
                            super::table::format_seconds(last)
                        ),
                    ));
                }
            }
        }
        self.last_ns = Some(t);
        let width = fields.len().min(self.header_len);
        for i in 0..width {
            let Some(slot) = self.slots[i] else {
                continue;
            };
            let cell = fields.get(i);
            match parse_cell(cell, self.decimal_comma) {
                Cell::Missing => {}
                Cell::Number(v) => {
                    self.signals[slot].push(t, v);
                    self.counts[slot].numbers += 1;
                }
                Cell::Text => {
                    let counts = &mut self.counts[slot];
                    counts.texts += 1;
                    if counts.examples.len() < EXAMPLES {
                        counts.examples.push((number, clip(cell)));
                    }
                }
            }
        }
    }

    /// The table without the text columns; the non-numeric cells of the others counted.
    fn finish(self, csv: &mut CsvStats, notes: &mut Vec<String>) -> SignalTable {
        let mut examples = Vec::new();
        let mut signals = Vec::with_capacity(self.signals.len());
        for (signal, counts) in self.signals.into_iter().zip(self.counts) {
            if counts.unnamed && counts.numbers == 0 && counts.texts == 0 {
                continue;
            }
            if counts.numbers == 0 && counts.texts > 0 {
                csv.text_columns.push(signal.name);
                continue;
            }
            csv.non_numeric_cells += counts.texts;
            examples.extend(
                counts
                    .examples
                    .into_iter()
                    .map(|(line, text)| (line, format!("column `{}`: `{text}`", signal.name))),
            );
            signals.push(signal);
        }
        examples.sort_by_key(|e| e.0);
        examples.truncate(EXAMPLES);
        csv.non_numeric_examples = examples;
        if !csv.text_columns.is_empty() {
            notes.push(format!(
                "text columns skipped (no numbers in them): {}",
                csv.text_columns
                    .iter()
                    .map(|c| format!("`{c}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        SignalTable { signals }
    }
}

/// A cell for a message: at most 40 characters.
fn clip(cell: &str) -> String {
    if cell.chars().count() > 40 {
        format!("{}...", cell.chars().take(40).collect::<String>())
    } else {
        cell.to_owned()
    }
}

/// Whether the first bytes of a file look like CSV text: no binary bytes and a first
/// non-blank line split by `,`, `;` or tab (or a MoTeC / AiM format row).
pub fn looks_like_csv(head: &[u8]) -> bool {
    let mut lines = head
        .split(|&b| b == b'\n')
        .map(<[u8]>::trim_ascii)
        .filter(|l| !l.is_empty());
    let Some(first) = lines.next() else {
        return false;
    };
    let text = |l: &[u8]| {
        !l.iter()
            .any(|&b| b == 0 || (b < 0x20 && b != b'\t' && b != b'\r'))
    };
    text(first)
        && (first.contains(&b',') || first.contains(&b';') || first.contains(&b'\t'))
        && lines.take(20).all(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Ingest {
        read_with(text, &CsvOptions::default())
    }

    fn read_with(text: &str, options: &CsvOptions) -> Ingest {
        read_csv(text.as_bytes(), options, &mut |_| {}).unwrap()
    }

    fn csv(ingest: &Ingest) -> &CsvStats {
        ingest.stats.csv.as_ref().unwrap()
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    const MOTEC: &str = "\"Format\",\"MoTeC CSV File\",,,\"Workbook\",\"\"\r
\"Venue\",\"Calder Park\",,,\"Worksheet\",\"\"\r
\"Vehicle\",\"FS2019\",,,\"Vehicle Desc\",\"\"\r
\"Driver\",\"A. Driver\",,,\"Engine ID\",\"\"\r
\"Device\",\"ADL3\"\r
\"Comment\",\"\",,,\"Session\",\"Autocross 2\"\r
\"Log Date\",\"13/12/2026\",,,\"Origin Time\",\"0.000\",\"s\"\r
\"Log Time\",\"09:30:00\",,,\"Start Time\",\"0.000\",\"s\"\r
\"Sample Rate\",\"500.000\",\"Hz\",,\"End Time\",\"0.006\",\"s\"\r
\"Duration\",\"0.006\",\"s\",,\"Start Distance\",\"0\",\"m\"\r
\"Range\",\"entire outing\",,,\"End Distance\",\"0\",\"m\"\r
\"Beacon Markers\",\"\"\r
\r
\r
\"Time\",\"Distance\",\"Damper Pos FL\",\"Gear\",\"Brake Pres\"\r
\"s\",\"m\",\"mm\",\"\",\"bar\"\r
\r
\r
\"0.000\",\"0.0\",\"25.10\",\"N\",\"\"\r
\"0.002\",\"0.03\",\"25.20\",\"1\",\"3.5\"\r
\"0.004\",\"0.06\",\"25.30\",\"1\",\"\"\r
\"0.006\",\"0.09\",\"25.40\",\"2\",\"4.0\"\r
";

    #[test]
    fn motec_exports_give_metadata_units_and_missing_samples() {
        let ingest = read(MOTEC);
        let c = csv(&ingest);
        assert_eq!(c.dialect, CsvDialect::Motec);
        assert_eq!((c.header_line, c.units_line), (15, Some(16)));
        assert_eq!(
            (c.time_column.as_str(), c.time_unit.as_str()),
            ("Time", "s")
        );
        assert_eq!(c.data_rows, 4);
        assert!(c.metadata.contains(&("Venue".into(), "Calder Park".into())));
        assert!(c
            .metadata
            .contains(&("Sample Rate".into(), "500.000 Hz".into())));
        assert!(c
            .metadata
            .contains(&("Origin Time".into(), "0.000 s".into())));
        assert!(c
            .metadata
            .contains(&("Session".into(), "Autocross 2".into())));
        assert!(ingest
            .stats
            .notes
            .iter()
            .any(|n| n == "metadata: Venue = Calder Park"));
        let pos = ingest.table.get("Damper Pos FL").unwrap();
        assert_eq!(pos.unit, "mm");
        assert_eq!(pos.time_ns, vec![0, 2_000_000, 4_000_000, 6_000_000]);
        assert!(close(pos.values[3], 25.4));
        let brake = ingest.table.get("Brake Pres").unwrap();
        assert_eq!(
            brake.time_ns,
            vec![2_000_000, 6_000_000],
            "empty cells are missing"
        );
        assert_eq!(brake.unit, "bar");
        // `N` in an otherwise numeric column is one bad cell, not a text column.
        assert_eq!(c.non_numeric_cells, 1);
        assert_eq!(
            c.non_numeric_examples,
            vec![(19, "column `Gear`: `N`".to_owned())]
        );
        assert_eq!(ingest.table.get("Gear").unwrap().len(), 3);
        assert_eq!(ingest.stats.unreadable_lines(), 0);
        assert_eq!(c.blank_lines, 2, "the two after the units row");
    }

    const AIM: &str = "Format,AiM CSV File
Session,Test Session
Vehicle,FS2019
Racer,Test Driver
Championship,FS
Comment,
Date,\"Monday, May 5, 2025\"
Time,10:00 AM
Sample Rate,100
Duration,0.030
Segment,Session
Beacon Markers,0.010,0.030
Segment Times,0:00.010,0:00.020

Time,GPS Speed,LatAcc,Lap
s,km/h,g,

0.000,54.0,0.10,Out
0.010,54.5,0.20,Out
0.020,55.0,0.30,Lap 1
0.030,55.5,0.40,Lap 1
";

    #[test]
    fn aim_exports_skip_the_time_of_day_row_and_text_columns() {
        let ingest = read(AIM);
        let c = csv(&ingest);
        assert_eq!(c.dialect, CsvDialect::Aim);
        assert_eq!((c.header_line, c.units_line), (15, Some(16)));
        assert!(c.metadata.contains(&("Time".into(), "10:00 AM".into())));
        assert!(c
            .metadata
            .contains(&("Beacon Markers".into(), "0.010 0.030".into())));
        assert!(c
            .metadata
            .contains(&("Date".into(), "Monday, May 5, 2025".into())));
        assert_eq!(c.text_columns, vec!["Lap".to_owned()]);
        assert_eq!(c.non_numeric_cells, 0, "a text column is not an error");
        assert_eq!(ingest.table.signals.len(), 2);
        let speed = ingest.table.get("GPS Speed").unwrap();
        assert_eq!(speed.unit, "km/h");
        assert_eq!(speed.time_ns[3], 30_000_000);
        assert!(close(speed.values[3], 55.5));
        assert_eq!(ingest.table.get("LatAcc").unwrap().unit, "g");
        assert_eq!(ingest.stats.unreadable_lines(), 0);
    }

    #[test]
    fn semicolons_with_decimal_commas_and_units_in_the_header() {
        let text = "Zeit;pot_fl [mm];pot_fr (mm);note\n0,000;25,5;\"24,75\";a\n0,001;26;24,5;b\n";
        let ingest = read_with(
            text,
            &CsvOptions {
                delimiter: None,
                time_column: Some("zeit".into()),
            },
        );
        let c = csv(&ingest);
        assert_eq!((c.delimiter.as_str(), c.decimal_comma), (";", true));
        assert_eq!(c.units_line, None);
        let fl = ingest.table.get("pot_fl").unwrap();
        assert_eq!(fl.unit, "mm");
        assert_eq!(fl.time_ns, vec![0, 1_000_000]);
        assert_eq!(fl.values, vec![25.5, 26.0]);
        let fr = ingest.table.get("pot_fr").unwrap();
        assert_eq!((fr.unit.as_str(), fr.values[0]), ("mm", 24.75));
        assert_eq!(c.text_columns, vec!["note".to_owned()]);
        // Given as a flag, the delimiter is not sniffed.
        let tabs = "time_ms\tx\n1\t2\n2\t3\n";
        let ingest = read_with(
            tabs,
            &CsvOptions {
                delimiter: Some(b'\t'),
                time_column: None,
            },
        );
        assert_eq!(csv(&ingest).time_unit, "ms");
        assert_eq!(
            ingest.table.get("x").unwrap().time_ns,
            vec![1_000_000, 2_000_000]
        );
    }

    #[test]
    fn a_units_row_after_a_plain_header_and_ms_time() {
        let ingest = read("t,pot_fl,speed\nms,mm,km/h\n0,1,2\n2.5,1.5,3\n");
        let c = csv(&ingest);
        assert_eq!((c.units_line, c.time_unit.as_str()), (Some(2), "ms"));
        assert_eq!(c.time_column, "t", "first column, increasing: the time");
        let fl = ingest.table.get("pot_fl").unwrap();
        assert_eq!((fl.unit.as_str(), fl.time_ns[1]), ("mm", 2_500_000));
    }

    #[test]
    fn epoch_seconds_keep_their_microseconds() {
        assert_eq!(
            parse_time_ns("1765432100.000005", 1_000_000_000, false),
            Some(1_765_432_100_000_005_000)
        );
        assert_eq!(
            parse_time_ns("-0,5", 1_000_000_000, true),
            Some(-500_000_000)
        );
        assert_eq!(parse_time_ns("1e-3", 1_000_000_000, false), Some(1_000_000));
        assert_eq!(parse_time_ns("99999999999999999999", 1, false), None);
        assert_eq!(parse_time_ns("1.2.3", 1, false), None);
        assert_eq!(parse_time_ns(".", 1, false), None);
    }

    #[test]
    fn ragged_rows_bad_cells_and_bad_times_are_counted_with_line_numbers() {
        let text = "time,a,b\n\
                    0.0,1,2\n\
                    0.1,1\n\
                    0.2,1,2,3\n\
                    0.3,x,2\n\
                    ,1,2\n\
                    abc,1,2\n\
                    0.4,\"open,2\n\
                    0.5,1,2\n";
        let ingest = read(text);
        let c = csv(&ingest);
        assert_eq!(c.data_rows, 5);
        assert_eq!(c.ragged_rows, 2);
        assert_eq!(
            c.ragged_examples.iter().map(|e| e.0).collect::<Vec<_>>(),
            vec![3, 4]
        );
        assert_eq!(c.non_numeric_cells, 1);
        assert_eq!(c.non_numeric_examples[0], (5, "column `a`: `x`".to_owned()));
        let s = &ingest.stats;
        assert_eq!(s.malformed_lines, 3);
        assert_eq!(
            s.malformed_examples.iter().map(|e| e.0).collect::<Vec<_>>(),
            vec![6, 7, 8]
        );
        assert!(s.malformed_examples[2].1.contains("line breaks"));
        assert_eq!(ingest.table.get("a").unwrap().len(), 4);
        assert_eq!(ingest.table.get("b").unwrap().len(), 4, "0.1 lacks b");
    }

    #[test]
    fn duplicate_and_backwards_times_are_counted_and_kept() {
        let ingest = read("time,a\n0.0,1\n0.1,2\n0.1,3\n0.05,4\n0.2,5\n");
        let c = csv(&ingest);
        assert_eq!((c.duplicate_times, c.backwards_times), (1, 1));
        assert_eq!(c.duplicate_time_examples[0].0, 4);
        assert_eq!(c.backwards_time_examples[0].0, 5);
        assert!(c.backwards_time_examples[0].1.contains("0.050000"));
        assert_eq!(ingest.table.get("a").unwrap().len(), 5);
        assert_eq!(ingest.stats.unreadable_lines(), 0);
    }

    #[test]
    fn a_byte_order_mark_and_a_trailing_delimiter_are_not_columns() {
        let ingest = read("\u{feff}Time,a,\n0.0,1,\n0.1,2,\n");
        let c = csv(&ingest);
        assert_eq!((c.time_column.as_str(), c.ragged_rows), ("Time", 0));
        assert_eq!(ingest.table.signals.len(), 1);
        assert_eq!(ingest.table.get("a").unwrap().values, vec![1.0, 2.0]);
    }

    #[test]
    fn a_truncated_last_line_is_a_ragged_row() {
        let ingest = read("time,a,b\n0.0,1,2\n0.1,1,2\n0.2,1");
        let c = csv(&ingest);
        assert_eq!((c.data_rows, c.ragged_rows), (3, 1));
        assert_eq!(c.ragged_examples[0].0, 4);
        assert_eq!(ingest.table.get("b").unwrap().len(), 2);
    }

    #[test]
    fn empty_and_header_only_inputs() {
        assert!(matches!(
            read_csv(&b""[..], &CsvOptions::default(), &mut |_| {}),
            Err(CsvError::NoLayout { .. })
        ));
        assert!(matches!(
            read_csv(&b"1,2\n3,4\n"[..], &CsvOptions::default(), &mut |_| {}),
            Err(CsvError::NoHeader { first_data_line: 1 })
        ));
        let ingest = read("Time,pot_fl [mm]\n");
        assert_eq!(csv(&ingest).data_rows, 0);
        assert_eq!(ingest.table.signals.len(), 1);
        assert_eq!(ingest.table.get("pot_fl").unwrap().unit, "mm");
        assert!(ingest
            .stats
            .notes
            .iter()
            .any(|n| n.contains("no data rows")));
    }

    #[test]
    fn a_missing_time_column_is_a_clear_error() {
        let error = read_csv(&b"a,b\n2,1\n1,2\n"[..], &CsvOptions::default(), &mut |_| {})
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("no time column") && error.contains("`a`"),
            "{error}"
        );
        let error = read_csv(
            &b"time,b\n1,2\n"[..],
            &CsvOptions {
                delimiter: None,
                time_column: Some("stamp".into()),
            },
            &mut |_| {},
        )
        .unwrap_err()
        .to_string();
        assert!(
            error.contains("`stamp`") && error.contains("`time`"),
            "{error}"
        );
        // The header named is the one before the data, not a metadata row.
        let error = read_csv(
            MOTEC.as_bytes(),
            &CsvOptions {
                delimiter: None,
                time_column: Some("Zeit".into()),
            },
            &mut |_| {},
        )
        .unwrap_err()
        .to_string();
        assert!(
            error.contains("line 15 has no column `Zeit`") && error.contains("`Damper Pos FL`"),
            "{error}"
        );
        let error = read_csv(
            &b"Time [h],b\n1,2\n"[..],
            &CsvOptions::default(),
            &mut |_| {},
        )
        .unwrap_err()
        .to_string();
        assert!(error.contains("unit `h`"), "{error}");
    }

    #[test]
    fn a_header_without_data_in_the_first_lines_is_an_error() {
        let text = format!("Time,a\n{}", "note,x\n".repeat(PREAMBLE_LINES));
        assert!(matches!(
            read_csv(text.as_bytes(), &CsvOptions::default(), &mut |_| {}),
            Err(CsvError::NoLayout {
                lines: PREAMBLE_LINES
            })
        ));
    }

    #[test]
    fn a_megabyte_line_is_skipped_not_buffered() {
        let mut text = "time,a\n0.0,1\n".to_string();
        text += &"9,".repeat(512 * 1024);
        text += "\n0.1,2\n";
        let ingest = read(&text);
        assert_eq!(ingest.stats.overlong_lines, 1);
        assert_eq!(ingest.stats.malformed_examples[0].0, 3);
        assert_eq!(ingest.table.get("a").unwrap().len(), 2);
        assert_eq!(ingest.stats.unreadable_lines(), 1);
    }

    #[test]
    fn long_inputs_stream_past_the_layout_lookahead() {
        let mut text = "time,a\n".to_string();
        for i in 0..5000 {
            text += &format!("{}.{:03},{i}\n", i / 1000, i % 1000);
        }
        let ingest = read(&text);
        let a = ingest.table.get("a").unwrap();
        assert_eq!(a.len(), 5000);
        assert_eq!(a.time_ns[4999], 4_999_000_000);
        assert_eq!(a.values[4999], 4999.0);
        assert_eq!(ingest.stats.lines, 5001);
    }

    /// The fuzz target's checks (fuzz/fuzz_targets/csv_ingest.rs) over mutated samples
    /// with a fixed seed, so they run with the unit tests too.
    #[test]
    fn mutated_inputs_never_panic_and_counts_add_up() {
        let seeds = [MOTEC, AIM, "time;a;b\n0,0;1;2\n0,1;x\n\"q\"\"\n;;\n"];
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let alphabet = b",;\t\"\n\r .-+e0123456789aNs[]()";
        for round in 0..600 {
            let mut data = seeds[round % seeds.len()].as_bytes().to_vec();
            for _ in 0..(next() % 12) {
                let at = (next() as usize) % (data.len() + 1);
                match next() % 3 {
                    0 if at < data.len() => {
                        data.remove(at);
                    }
                    1 if at < data.len() => {
                        data[at] = alphabet[(next() as usize) % alphabet.len()];
                    }
                    _ => data.insert(at, alphabet[(next() as usize) % alphabet.len()]),
                }
            }
            for options in [
                CsvOptions::default(),
                CsvOptions {
                    delimiter: Some(b';'),
                    time_column: Some("time".into()),
                },
            ] {
                let Ok(ingest) = read_csv(&data[..], &options, &mut |_| {}) else {
                    continue;
                };
                let stats = &ingest.stats;
                let csv = stats.csv.as_ref().unwrap();
                assert!(
                    csv.data_rows + stats.malformed_lines + stats.overlong_lines <= stats.lines
                );
                assert!(csv.ragged_rows <= csv.data_rows);
                for signal in &ingest.table.signals {
                    assert_eq!(signal.time_ns.len(), signal.values.len());
                    assert!(signal.len() as u64 <= csv.data_rows);
                    assert!(signal.values.iter().all(|v| v.is_finite()));
                }
            }
        }
    }

    #[test]
    fn quoted_fields_unescape_and_delimiters_are_sniffed() {
        let mut fields = Fields::default();
        assert!(fields.split(br#" "a ""b"", c" , 2 ,"" "#, b','));
        assert_eq!(
            (fields.get(0), fields.get(1), fields.get(2)),
            ("a \"b\", c", "2", "")
        );
        assert!(!fields.split(br#"1,"open"#, b','));
        let lines = |t: &str| -> Vec<(u64, Vec<u8>)> {
            t.lines().map(|l| (0, l.as_bytes().to_vec())).collect()
        };
        assert_eq!(sniff_delimiter(&lines("a;b;c\n1,5;2;3,25\n")), b';');
        assert_eq!(sniff_delimiter(&lines("a,b\n1,2\n")), b',');
        assert_eq!(sniff_delimiter(&lines("a\tb\n1,5\t2\n")), b'\t');
        assert!(looks_like_csv(b"time,value\n1,2\n"));
        assert!(!looks_like_csv(b"\x00\x01,\n"));
    }
}
