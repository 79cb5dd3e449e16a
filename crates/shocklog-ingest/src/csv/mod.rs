//! CSV logs: MoTeC i2 and AiM Race Studio exports and plain CSV with a time column, read
//! into the same [`SignalTable`](crate::SignalTable) as the CAN logs (one signal per
//! numeric column, named by its header, with its unit).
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
//! skipped, not errors); empty cells are missing samples (`NaN` and `inf` are values, as
//! export writes them); times lie within 2^32 s of zero; duplicate and
//! backwards times are counted and kept (the analysis drops backwards samples per
//! channel); rows without a readable time are malformed lines; overlong lines are
//! skipped by the line reader. Memory: the first lines (at most 1000, or 8 MiB) are held
//! until the layout is known, then rows stream into the columns; samples taking over 4x
//! the input's size plus 100 MiB (a table of one-character cells) are refused.
//!
//! The jobs, one module each: `layout` finds delimiter, header, units and time column
//! among the first lines, `tokens` splits rows and reads cells, `columns` fills the
//! signals, `stats` holds what was found and `error` what stops a read; the reader here
//! holds the first lines until the layout is known and then streams rows.

mod columns;
mod error;
mod layout;
mod stats;
mod tokens;

pub use error::CsvError;
pub(crate) use layout::looks_like_csv;
pub use stats::{CsvDialect, CsvStats};

use crate::lines::{for_each_line, Line, MAX_LINE_BYTES};
use crate::stats::{Ingest, IngestStats};
use columns::Columns;
use layout::{add_metadata, dialect_of, find_layout, sniff_delimiter, LOOKAHEAD_ROWS, SNIFF_LINES};
use std::io::BufRead;
use tokens::Fields;

/// Lines held before the layout (delimiter, header, units, time column) must be known.
const PREAMBLE_LINES: usize = 1000;
/// Bytes held before the layout must be known (long lines reach it before the count).
const PREAMBLE_BYTES: usize = 8 << 20;

/// How to read a CSV: what the flags say; `None` means detect.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CsvOptions {
    /// `--delimiter`: one ASCII byte.
    pub delimiter: Option<u8>,
    /// `--time-column`: a header name (matched case-insensitively, with or without its
    /// `[unit]`).
    pub time_column: Option<String>,
}

/// Reads a whole CSV from `reader` (of `size_bytes`, where known). `progress(bytes_read)`
/// is called now and then.
pub(crate) fn read<R: BufRead>(
    reader: R,
    options: &CsvOptions,
    size_bytes: Option<u64>,
    progress: &mut dyn FnMut(u64),
) -> Result<Ingest, CsvError> {
    let mut csv = CsvReader::new(options.clone());
    csv.size_bytes = size_bytes;
    for_each_line(reader, progress, |number, bytes_before, line| {
        csv.bytes_read = bytes_before;
        match line {
            Line::Text(text) => csv.push_line(number, text)?,
            Line::Overlong(length) => csv.push_overlong(number, length),
        }
        Ok::<(), CsvError>(())
    })?;
    csv.finish()
}

/// The sans-IO reader: lines in (with their 1-based numbers), a table out.
struct CsvReader {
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
    /// The first line over the length limit before the layout was known: (line, bytes).
    overlong_before_layout: Option<(u64, u64)>,
    /// The input's size, where known, and the bytes before the current line.
    size_bytes: Option<u64>,
    bytes_read: u64,
}

/// Bytes a sample takes in the table: its time and its value.
const SAMPLE_BYTES: u64 = 16;
/// The samples of a CSV may take 4 times its size plus this many bytes (the rule every
/// reader keeps, in MiB): a table of one-character cells would take 8 times.
const MEMORY_SLACK_BYTES: u64 = 100 << 20;
/// Data rows after which the columns are sized from the input's size.
const RESERVE_AFTER_ROWS: u64 = 1024;

impl CsvReader {
    fn new(options: CsvOptions) -> CsvReader {
        CsvReader {
            options,
            stats: IngestStats::default(),
            csv: CsvStats::default(),
            pending: Vec::new(),
            pending_non_blank: 0,
            pending_bytes: 0,
            next_attempt: SNIFF_LINES + LOOKAHEAD_ROWS,
            columns: None,
            fields: Fields::default(),
            overlong_before_layout: None,
            size_bytes: None,
            bytes_read: 0,
        }
    }

    /// One line (without its line ending).
    fn push_line(&mut self, number: u64, text: &[u8]) -> Result<(), CsvError> {
        self.stats.lines = number;
        // Spreadsheet programs start UTF-8 files with a byte-order mark.
        let text = match number {
            1 => text.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(text),
            _ => text,
        };
        if self.columns.is_some() {
            return self.data_line(number, text);
        }
        if !text.trim_ascii().is_empty() {
            self.pending_non_blank += 1;
        }
        self.pending_bytes += text.len();
        self.pending.push((number, text.to_vec()));
        if self.pending_non_blank >= self.next_attempt || self.preamble_full() {
            self.next_attempt += LOOKAHEAD_ROWS;
            self.try_layout(false).map_err(|e| self.layout_error(e))?;
        }
        Ok(())
    }

    /// A layout error, or the overlong line that most likely caused it.
    fn layout_error(&self, error: CsvError) -> CsvError {
        match (self.overlong_before_layout, &error) {
            (
                Some((line, length)),
                CsvError::NoHeader { .. }
                | CsvError::NoLayout { .. }
                | CsvError::NoTimeColumn { .. }
                | CsvError::NoSuchTimeColumn { .. },
            ) => CsvError::LineTooLong {
                line,
                length,
                limit: MAX_LINE_BYTES,
            },
            _ => error,
        }
    }

    fn preamble_full(&self) -> bool {
        self.pending.len() >= PREAMBLE_LINES || self.pending_bytes >= PREAMBLE_BYTES
    }

    /// A line over the line reader's limit, skipped.
    fn push_overlong(&mut self, number: u64, length: u64) {
        self.stats.lines = number;
        self.stats.overlong(number, length);
        if self.columns.is_none() && self.overlong_before_layout.is_none() {
            self.overlong_before_layout = Some((number, length));
        }
    }

    /// The table and the counts.
    fn finish(mut self) -> Result<Ingest, CsvError> {
        if self.columns.is_none() {
            self.try_layout(true).map_err(|e| self.layout_error(e))?;
        }
        let Some(columns) = self.columns.take() else {
            // `try_layout(true)` either lays out or fails; an input of blank lines only.
            return Err(self.layout_error(CsvError::NoLayout {
                lines: self.pending.len(),
            }));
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
        let info = session_info(&self.csv.metadata);
        self.stats.csv = Some(self.csv);
        Ok(Ingest {
            table,
            stats: self.stats,
            info,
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
        let Some(found) = find_layout(
            &rows,
            self.options.time_column.as_deref(),
            decimal_comma,
            give_up,
            at_end,
        )?
        else {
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
            self.data_line(*number, text)?;
        }
        Ok(())
    }

    fn data_line(&mut self, number: u64, text: &[u8]) -> Result<(), CsvError> {
        let Some(columns) = self.columns.as_mut() else {
            return Ok(());
        };
        let complete = self.fields.split(text, columns.delimiter);
        let fields = &self.fields;
        if (0..fields.len()).all(|i| fields.get(i).is_empty()) {
            self.csv.blank_lines += 1;
            return Ok(());
        }
        if !complete {
            self.stats.malformed(
                number,
                "a quoted field is not closed on this line (fields with line breaks are not supported)",
            );
            return Ok(());
        }
        columns.row(number, fields, &mut self.stats, &mut self.csv);
        self.bound_memory(number)
    }

    /// Keeps the samples within 4 times the input's size plus 100 MB: checked at every
    /// row, and once, early, against the whole file's estimate, when the columns are
    /// sized for it (so they do not grow by doubling past the bound either).
    fn bound_memory(&mut self, number: u64) -> Result<(), CsvError> {
        let Some(columns) = self.columns.as_mut() else {
            return Ok(());
        };
        let read = self.bytes_read.max(1);
        let input = self.size_bytes.unwrap_or(0).max(read);
        let limit = input.saturating_mul(4).saturating_add(MEMORY_SLACK_BYTES);
        let mut needed = columns.samples.saturating_mul(SAMPLE_BYTES);
        let sizing = self.csv.data_rows == RESERVE_AFTER_ROWS && self.size_bytes.is_some();
        let factor = input as f64 / read as f64;
        if sizing {
            needed = needed.max((needed as f64 * factor) as u64);
        }
        if needed > limit {
            return Err(CsvError::TooManySamples {
                line: number,
                needed_mb: needed >> 20,
                limit_mb: limit >> 20,
            });
        }
        if sizing {
            columns.reserve_for(factor);
        }
        Ok(())
    }
}

/// The session's description from a preamble's key/value rows: its date and time of
/// day (`Log Date` + `Log Time` in MoTeC's, `Date` + `Time` in AiM's) as one local ISO
/// 8601 start time, every other pair through [`SessionInfo::set`](crate::SessionInfo::set)
/// (`Venue`, `Driver`, `Vehicle`, `Session`, ...). A date that does not read as one is
/// kept as its pair.
fn session_info(metadata: &[(String, String)]) -> crate::SessionInfo {
    let normal = |key: &str| -> String {
        key.chars()
            .filter(|c| c.is_ascii_alphanumeric())
            .flat_map(|c| c.to_lowercase())
            .collect()
    };
    let find = |names: [&str; 2]| {
        metadata
            .iter()
            .position(|(k, _)| names.contains(&normal(k).as_str()))
    };
    let date = find(["logdate", "date"]);
    let time = find(["logtime", "time"]);
    let start = date.and_then(|d| {
        crate::civil::local_iso8601(&metadata[d].1, time.map(|t| metadata[t].1.as_str()))
    });
    let mut info = crate::SessionInfo::default();
    let mut used = Vec::new();
    if let Some(start) = &start {
        info.set("start_time", start);
        used.extend(date);
        used.extend(time);
    }
    for (k, (key, value)) in metadata.iter().enumerate() {
        if used.contains(&k) {
            continue;
        }
        if Some(k) == date {
            // Not a date this reader knows: the pair as it is, not a start time.
            info.extra.push((key.clone(), value.clone()));
        } else {
            // AiM's names for two of the fields.
            let key = match normal(key).as_str() {
                "racer" => "driver",
                "championship" => "event",
                // MoTeC's `Start Time` is seconds into the log, not a time of day.
                "starttime" | "start" | "datetime" => {
                    info.extra.push((key.clone(), value.clone()));
                    continue;
                }
                _ => key,
            };
            info.set(key, value);
        }
    }
    info
}

#[cfg(test)]
mod tests;
