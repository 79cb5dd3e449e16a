//! The signal columns of a CSV being filled row by row, once its layout is known.

use super::error::CsvError;
use super::stats::CsvStats;
use super::tokens::{
    clip, parse_cell, parse_time_ns, split_unit, time_scale, Cell, Fields, TimeError, MAX_TIME_S,
};
use crate::stats::{IngestStats, EXAMPLES};
use crate::table::{format_seconds, SignalData, SignalTable};
use std::collections::{HashMap, HashSet};

/// Per column: how many cells were numbers and which were not.
#[derive(Default)]
struct ColumnCounts {
    /// No header name (a trailing delimiter): dropped when it holds nothing either.
    unnamed: bool,
    numbers: u64,
    texts: u64,
    examples: Vec<(u64, String)>,
}

/// Signal names handed out so far, so that a repeated header name becomes `NAME (2)`,
/// `NAME (3)`, ...: a set and a next number per name, linear in the columns however many
/// repeat (a scan per candidate would be cubic).
#[derive(Default)]
struct UniqueNames {
    taken: HashSet<String>,
    /// Per repeated name, the next number to try.
    next: HashMap<String, u64>,
    /// The first renamings: (column, name, read as).
    examples: Vec<(usize, String, String)>,
    renamed: usize,
}

impl UniqueNames {
    /// `name` if free, else the first free `name (k)`, k from 2; `column` is 1-based.
    fn claim(&mut self, column: usize, name: String) -> String {
        if self.taken.insert(name.clone()) {
            return name;
        }
        let k = self.next.entry(name.clone()).or_insert(2);
        let renamed = loop {
            let candidate = format!("{name} ({k})");
            *k += 1;
            if !self.taken.contains(&candidate) {
                break candidate;
            }
        };
        self.taken.insert(renamed.clone());
        self.renamed += 1;
        if self.examples.len() < EXAMPLES {
            self.examples.push((column, name, renamed.clone()));
        }
        renamed
    }

    /// One note per renaming, for the first few, and one for the rest.
    fn note(self, notes: &mut Vec<String>) {
        for (column, name, renamed) in &self.examples {
            notes.push(format!(
                "column {column} repeats the name `{name}`: read as `{renamed}`"
            ));
        }
        if self.renamed > self.examples.len() {
            notes.push(format!(
                "{} more columns repeat a name and were numbered the same way",
                self.renamed - self.examples.len()
            ));
        }
    }
}

/// The columns being filled, once the layout is known.
pub(super) struct Columns {
    /// The field delimiter byte.
    pub(super) delimiter: u8,
    decimal_comma: bool,
    time_index: usize,
    /// The time column's name, without its unit.
    pub(super) time_name: String,
    /// `s`, `ms`, `us` or `ns`.
    pub(super) time_unit: &'static str,
    time_scale_ns: i64,
    header_len: usize,
    /// Per field: its signal slot (`None` for the time column).
    slots: Vec<Option<usize>>,
    signals: Vec<SignalData>,
    counts: Vec<ColumnCounts>,
    last_ns: Option<i64>,
    /// Samples stored, over all columns.
    pub(super) samples: u64,
}

impl Columns {
    pub(super) fn new(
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
        let mut names = UniqueNames::default();
        for (i, raw) in header.iter().enumerate() {
            if i == time_index {
                slots.push(None);
                continue;
            }
            let base = split_unit(raw).0;
            let name = if base.is_empty() {
                format!("column {}", i + 1)
            } else {
                base.to_owned()
            };
            let name = names.claim(i + 1, name);
            slots.push(Some(signals.len()));
            signals.push(SignalData::new(name, unit_of(i).unwrap_or_default()));
        }
        names.note(notes);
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
            samples: 0,
        })
    }

    pub(super) fn row(
        &mut self,
        number: u64,
        fields: &Fields,
        stats: &mut IngestStats,
        csv: &mut CsvStats,
    ) {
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
        let t = match parse_time_ns(time_cell, self.time_scale_ns, self.decimal_comma) {
            Ok(t) => t,
            Err(error) => {
                let why = match error {
                    TimeError::NotNumber => format!("is not a number of {}", self.time_unit),
                    TimeError::OutOfRange => format!(
                        "{} is at or beyond ±{MAX_TIME_S} s (2^32 s), the most a log may span either side of zero",
                        self.time_unit
                    ),
                };
                stats.malformed(number, format!("time `{}` {why}", clip(time_cell)));
                return;
            }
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
            let seconds = format_seconds(t);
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
                            format_seconds(last)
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
                    self.samples += 1;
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

    /// Reserves every column for `factor` times the samples it has (plus a twentieth),
    /// once the input's size says how many rows are to come.
    pub(super) fn reserve_for(&mut self, factor: f64) {
        let factor = factor.max(1.0) * 1.05;
        for signal in &mut self.signals {
            let more = ((signal.len() as f64 * factor) as usize).saturating_sub(signal.len());
            signal.time_ns.reserve(more);
            signal.values.reserve(more);
        }
    }

    /// The table without the text columns; the non-numeric cells of the others counted.
    pub(super) fn finish(self, csv: &mut CsvStats, notes: &mut Vec<String>) -> SignalTable {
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
