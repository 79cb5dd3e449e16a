//! polars tables built from the signal table, where `export` writes CSV or Parquet:
//! the long form `time_s, signal, value` and the wide form on a uniform clock. polars
//! lives here, at the edge that writes tables, and nowhere in the library crates.

use polars::prelude::*;
use shocklog_ingest::table::{format_seconds, resample_linear};
use shocklog_ingest::SignalTable;

/// The time columns of a table from the log's integer nanoseconds.
pub(crate) type TimeColumns = fn(&[i64]) -> Vec<Column>;

/// A long-form batch with the given time columns.
pub(crate) fn long_frame(
    time: Vec<Column>,
    names: &[&str],
    values: &[f64],
) -> PolarsResult<DataFrame> {
    let mut columns = time;
    columns.push(Column::new("signal".into(), names));
    columns.push(Column::new("value".into(), values));
    DataFrame::new(names.len(), columns)
}

/// Parquet's time: `time_ns`, the log time exactly (Int64 nanoseconds, as read), then
/// `time_s` as f64 seconds for plotting tools (at epoch scale an f64 resolves about
/// 0.2 us, so two samples 50 ns apart can share a `time_s`, never a `time_ns`).
pub(crate) fn time_columns_parquet(time_ns: &[i64]) -> Vec<Column> {
    let seconds: Vec<f64> = time_ns.iter().map(|&t| t as f64 * 1e-9).collect();
    vec![
        Column::new("time_ns".into(), time_ns),
        Column::new("time_s".into(), seconds),
    ]
}

/// CSV's time: `time_s` as exact decimal text from the integer nanoseconds: six
/// decimals, nine where the log has sub-microsecond digits (text loses nothing, so a
/// spreadsheet gets one time column).
pub(crate) fn time_columns_text(time_ns: &[i64]) -> Vec<Column> {
    let text: Vec<String> = time_ns.iter().map(|&t| format_seconds(t)).collect();
    vec![Column::new("time_s".into(), text)]
}

/// A wide table resampled on a uniform clock at `rate_hz` from the first to the last
/// sample: `time_s` and one column per non-empty signal, linearly interpolated; null
/// before a signal starts, after it ends, and inside gaps longer than five of its
/// median sample intervals (a gap is not papered over).
pub(crate) fn wide_frame(
    table: &SignalTable,
    rate_hz: f64,
    time: TimeColumns,
) -> PolarsResult<DataFrame> {
    let grid = table
        .wide_grid(rate_hz)
        .map_err(|message| PolarsError::ComputeError(message.into()))?;
    let mut columns = time(&grid);
    for signal in table.non_empty() {
        let resampled = resample_linear(&signal.time_ns, &signal.values, &grid);
        let name = if signal.unit.is_empty() {
            signal.name.clone()
        } else {
            format!("{} [{}]", signal.name, signal.unit)
        };
        columns.push(Column::new(name.into(), resampled));
    }
    DataFrame::new(grid.len(), columns)
}

#[cfg(test)]
mod tests {
    use super::*;
    use shocklog_ingest::SignalData;

    fn table() -> SignalTable {
        let mut a = SignalData::new("M.A", "mm");
        let mut b = SignalData::new("M.B", "");
        for i in 0..5 {
            a.push(i * 10_000_000, i as f64);
            b.push(i * 10_000_000 + 5_000_000, 10.0 * i as f64);
        }
        SignalTable {
            signals: vec![a, b],
        }
    }

    #[test]
    fn long_form_is_in_time_order_with_the_three_columns() {
        let mut frame: Option<DataFrame> = None;
        table()
            .long_batches(3, |times, names, values| {
                let batch = long_frame(time_columns_parquet(times), names, values)?;
                match &mut frame {
                    Some(frame) => {
                        frame.vstack_mut(&batch)?;
                    }
                    None => frame = Some(batch),
                }
                Ok::<(), PolarsError>(())
            })
            .unwrap();
        let df = frame.unwrap();
        assert_eq!(
            df.get_column_names(),
            ["time_ns", "time_s", "signal", "value"]
        );
        let exact: Vec<i64> = df
            .column("time_ns")
            .unwrap()
            .i64()
            .unwrap()
            .into_no_null_iter()
            .collect();
        assert_eq!(exact[..3], [0, 5_000_000, 10_000_000]);
        assert_eq!(df.height(), 10);
        let times: Vec<f64> = df
            .column("time_s")
            .unwrap()
            .f64()
            .unwrap()
            .into_no_null_iter()
            .collect();
        assert!(times.windows(2).all(|w| w[0] <= w[1]));
        let signal = df
            .column("signal")
            .unwrap()
            .str()
            .unwrap()
            .get(1)
            .unwrap()
            .to_owned();
        assert_eq!(signal, "M.B");
    }

    #[test]
    fn wide_resampling_interpolates_and_leaves_gaps_null() {
        let df = wide_frame(&table(), 200.0, time_columns_parquet).unwrap();
        // 0..45 ms at 5 ms: 10 rows.
        assert_eq!(df.height(), 10);
        let a = df.column("M.A [mm]").unwrap().f64().unwrap();
        assert_eq!(a.get(1), Some(0.5));
        assert_eq!(a.get(9), None, "after the last sample of A");
        let b = df.column("M.B").unwrap().f64().unwrap();
        assert_eq!(b.get(0), None, "before the first sample of B");
        assert_eq!(b.get(2), Some(5.0));
    }
}
