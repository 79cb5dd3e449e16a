//! The layout of a CSV, found among its first lines: delimiter, dialect, metadata,
//! header, units row, time column, first data row.

use super::error::CsvError;
use super::stats::CsvDialect;
use super::tokens::{is_time_name, names_match, parse_cell, Cell};

/// Non-blank lines looked at to choose the delimiter.
pub(super) const SNIFF_LINES: usize = 40;
/// Data rows looked at before the layout is decided (enough to check a fallback time
/// column is increasing).
pub(super) const LOOKAHEAD_ROWS: usize = 64;
/// Longest metadata value kept (characters).
const MAX_METADATA_VALUE: usize = 200;
/// Most metadata entries kept.
const MAX_METADATA: usize = 100;

/// Where things are among the held rows (indices into them).
pub(super) struct Layout {
    /// The header row.
    pub(super) header: usize,
    /// The units row, if any.
    pub(super) units: Option<usize>,
    /// The first data row (or the number of rows when there is none).
    pub(super) data: usize,
    /// The time column.
    pub(super) time: usize,
}

/// Finds header, units, time column and the first data row; `None` when more lines are
/// needed.
pub(super) fn find_layout(
    rows: &[(u64, Vec<String>, bool)],
    time_column: Option<&str>,
    decimal_comma: bool,
    give_up: bool,
    at_end: bool,
) -> Result<Option<Layout>, CsvError> {
    let numeric = |cell: &str| matches!(parse_cell(cell, decimal_comma), Cell::Number(_));
    let non_blank = |cells: &[String]| cells.iter().any(|c| !c.is_empty());
    let named_time = |cells: &[String]| match time_column {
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
    if let Some(asked) = time_column {
        if time.is_none() {
            return Err(CsvError::NoSuchTimeColumn {
                header_line: rows[header].0,
                asked: asked.to_owned(),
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

pub(super) fn dialect_of(rows: &[(u64, Vec<String>, bool)]) -> CsvDialect {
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
pub(super) fn add_metadata(metadata: &mut Vec<(String, String)>, cells: &[String]) {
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
pub(super) fn sniff_delimiter(lines: &[(u64, Vec<u8>)]) -> u8 {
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

/// Whether the first bytes of a file look like CSV text: no binary bytes and a first
/// non-blank line split by `,`, `;` or tab (or a MoTeC / AiM format row).
pub(crate) fn looks_like_csv(head: &[u8]) -> bool {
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
