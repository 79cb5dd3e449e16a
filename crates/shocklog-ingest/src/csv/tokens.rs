//! Rows split into fields and cells read as numbers, times and names with units.

/// A row split into fields, reusing its buffers from row to row.
#[derive(Default)]
pub(super) struct Fields {
    text: String,
    ends: Vec<(usize, usize)>,
}

impl Fields {
    /// Splits `line`: fields trimmed of spaces, quotes removed and `""` unescaped; false
    /// when a quote is left open (the field then runs to the end of the line).
    pub(super) fn split(&mut self, line: &[u8], delimiter: u8) -> bool {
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

    pub(super) fn len(&self) -> usize {
        self.ends.len()
    }

    pub(super) fn get(&self, index: usize) -> &str {
        self.ends
            .get(index)
            .map_or("", |&(start, end)| &self.text[start..end])
    }
}

/// A cell read as a number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Cell {
    /// Empty: no sample.
    Missing,
    /// A number, `inf`, `-inf` and `NaN` among them: export writes samples so.
    Number(f64),
    Text,
}

pub(super) fn parse_cell(cell: &str, decimal_comma: bool) -> Cell {
    let cell = cell.trim();
    if cell.is_empty() {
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
        // `1e400` overflows to infinity: not a value anyone wrote, so not a number. Only
        // the words (`inf`, `-inf`, `infinity`) are infinite values.
        Some(v) if v.is_infinite() && !is_infinity_word(cell) => Cell::Text,
        Some(v) => Cell::Number(v),
        None => Cell::Text,
    }
}

/// `inf` or `infinity`, signed or not, in any case: how an infinite value is written.
fn is_infinity_word(cell: &str) -> bool {
    let word = cell.trim_start_matches(['+', '-']);
    word.eq_ignore_ascii_case("inf") || word.eq_ignore_ascii_case("infinity")
}

/// Why a time cell is not a time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum TimeError {
    /// Not a decimal number.
    NotNumber,
    /// A number at or beyond [`MAX_TIME_S`] seconds either side of zero.
    OutOfRange,
}

/// Times must lie within this many seconds of zero (2^32 s, as for CAN logs): two of
/// them then differ by less than an i64 of nanoseconds can hold.
pub(super) const MAX_TIME_S: i128 = 1 << 32;

/// Seconds (times `scale_ns` ns per unit) as exact integer nanoseconds: decimal digits are
/// read as integers so `1765432100.000005` keeps its microsecond; exponents go through
/// f64. Within [`MAX_TIME_S`] of zero, else [`TimeError::OutOfRange`].
pub(super) fn parse_time_ns(
    cell: &str,
    scale_ns: i64,
    decimal_comma: bool,
) -> Result<i64, TimeError> {
    let limit_ns = MAX_TIME_S * 1_000_000_000;
    let within = |ns: i128| {
        if ns.abs() < limit_ns {
            i64::try_from(ns).map_err(|_| TimeError::OutOfRange)
        } else {
            Err(TimeError::OutOfRange)
        }
    };
    let text = cell.trim();
    if text.contains(['e', 'E']) {
        // An exponent too large for an f64 (`1e400`) is a number out of range here,
        // though not a value in a signal column.
        let v = match parse_cell(text, decimal_comma) {
            Cell::Number(v) => v,
            _ if text
                .replace(',', ".")
                .parse::<f64>()
                .is_ok_and(f64::is_infinite) =>
            {
                return Err(TimeError::OutOfRange)
            }
            _ => return Err(TimeError::NotNumber),
        };
        if v.is_nan() {
            return Err(TimeError::NotNumber);
        }
        let ns = (v * scale_ns as f64).round();
        // Inside the bound an f64 converts exactly enough; outside (inf too) it is refused.
        return if ns.abs() < limit_ns as f64 {
            within(ns as i128)
        } else {
            Err(TimeError::OutOfRange)
        };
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
        return Err(TimeError::NotNumber);
    }
    // Whole units stop counting once past the bound: the i128 never overflows.
    let mut units: i128 = 0;
    for b in whole.bytes() {
        units = units * 10 + i128::from(b - b'0');
        if units > limit_ns {
            return Err(TimeError::OutOfRange);
        }
    }
    let mut ns = units * i128::from(scale_ns);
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
    within(if negative { -ns } else { ns })
}

/// Splits a header name from a unit in it: `pot_fl [mm]` and `pot_fl (mm)` give
/// (`pot_fl`, `mm`).
pub(super) fn split_unit(name: &str) -> (&str, Option<&str>) {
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

pub(super) fn is_time_name(cell: &str) -> bool {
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

pub(super) fn names_match(cell: &str, asked: &str) -> bool {
    cell.trim().eq_ignore_ascii_case(asked.trim())
        || split_unit(cell).0.eq_ignore_ascii_case(asked.trim())
}

/// ns per unit of a time unit, and its canonical name.
pub(super) fn time_scale(unit: &str) -> Option<(i64, &'static str)> {
    match unit.trim().to_ascii_lowercase().as_str() {
        "" | "s" | "sec" | "secs" | "second" | "seconds" => Some((1_000_000_000, "s")),
        "ms" | "msec" => Some((1_000_000, "ms")),
        "us" | "µs" | "μs" | "usec" => Some((1_000, "us")),
        "ns" => Some((1, "ns")),
        _ => None,
    }
}

/// A cell for a message: at most 40 characters.
pub(super) fn clip(cell: &str) -> String {
    if cell.chars().count() > 40 {
        format!("{}...", cell.chars().take(40).collect::<String>())
    } else {
        cell.to_owned()
    }
}
