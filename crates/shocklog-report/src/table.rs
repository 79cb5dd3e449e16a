//! Aligned plain-text tables for the terminal: a header row, right-aligned numbers,
//! left-aligned text, two spaces between columns.

use std::fmt::Write as _;

/// A number with fixed decimals; NaN and infinities as `-`.
pub fn fmt_num(value: f64, digits: usize) -> String {
    if value.is_finite() {
        format!("{value:.digits$}")
    } else {
        "-".to_owned()
    }
}

/// A plain-text table: a header row and rows of cells, rendered with aligned columns.
#[derive(Default)]
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
    /// Columns left-aligned (text); the rest are right-aligned (numbers).
    left: Vec<bool>,
}

impl Table {
    /// A table whose first `text_columns` columns are text.
    pub fn new<S: Into<String>>(header: impl IntoIterator<Item = S>, text_columns: usize) -> Table {
        let header: Vec<String> = header.into_iter().map(Into::into).collect();
        let left = (0..header.len()).map(|i| i < text_columns).collect();
        Table {
            header,
            rows: Vec::new(),
            left,
        }
    }

    /// The same table with column `column` (from 0) left-aligned as text too: a text
    /// column after the numbers.
    pub fn text_column(mut self, column: usize) -> Table {
        if let Some(left) = self.left.get_mut(column) {
            *left = true;
        }
        self
    }

    /// Adds a row of cells (a row may be shorter or longer than the header).
    pub fn row<S: Into<String>>(&mut self, cells: impl IntoIterator<Item = S>) {
        self.rows.push(cells.into_iter().map(Into::into).collect());
    }

    /// Renders with `indent` spaces before every line.
    pub fn render(&self, indent: usize) -> String {
        let columns = self
            .rows
            .iter()
            .map(Vec::len)
            .chain([self.header.len()])
            .max()
            .unwrap_or(0);
        let mut widths = vec![0; columns];
        for row in std::iter::once(&self.header).chain(&self.rows) {
            for (i, cell) in row.iter().enumerate() {
                widths[i] = widths[i].max(cell.chars().count());
            }
        }
        let mut text = String::new();
        for row in std::iter::once(&self.header).chain(&self.rows) {
            let mut line = " ".repeat(indent);
            for (i, cell) in row.iter().enumerate() {
                if i > 0 {
                    line.push_str("  ");
                }
                let pad = widths[i] - cell.chars().count();
                if self.left.get(i).copied().unwrap_or(false) {
                    line.push_str(cell);
                    line.push_str(&" ".repeat(pad));
                } else {
                    line.push_str(&" ".repeat(pad));
                    line.push_str(cell);
                }
            }
            let _ = writeln!(text, "{}", line.trim_end());
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_align() {
        let mut t = Table::new(["name", "value"], 1);
        t.row(["a", "1.5"]);
        t.row(["longer", "10.25"]);
        assert_eq!(t.render(0), "name    value\na         1.5\nlonger  10.25\n");
    }

    #[test]
    fn a_text_column_after_the_numbers_is_left_aligned() {
        let mut t = Table::new(["name", "value", "verdict"], 1).text_column(2);
        t.row(["a", "1.5", "better"]);
        t.row(["longer", "10.25", "no change"]);
        assert_eq!(
            t.render(0),
            "name    value  verdict\na         1.5  better\nlonger  10.25  no change\n"
        );
    }
}
