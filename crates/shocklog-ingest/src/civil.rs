//! Calendar dates without a time-zone database: epoch seconds to a UTC ISO 8601 stamp,
//! and the date and time of day a log's header gives (MoTeC `14/06/2026` + `10:32:05`,
//! AiM `Monday, May 5, 2025` + `10:00 AM`, ISO `2026-06-14`) to a local ISO 8601 stamp
//! without offset. The proleptic Gregorian calendar through the days-from-civil
//! algorithm (H. Hinnant, "chrono-Compatible Low-Level Date Algorithms"); no dependency
//! for the few lines it takes.

/// Days from 1970-01-01 to `year-month-day` (month 1-12, day 1-31), negative before.
pub fn days_from_civil(year: i64, month: u32, day: u32) -> i64 {
    let y = if month <= 2 { year - 1 } else { year };
    let era = y.div_euclid(400);
    let year_of_era = y - era * 400;
    let m = i64::from(month);
    let day_of_year = (153 * (if m > 2 { m - 3 } else { m + 9 }) + 2) / 5 + i64::from(day) - 1;
    let day_of_era = year_of_era * 365 + year_of_era / 4 - year_of_era / 100 + day_of_year;
    era * 146_097 + day_of_era - 719_468
}

/// The date `days` after 1970-01-01: (year, month 1-12, day 1-31).
pub fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let day_of_era = z - era * 146_097;
    let year_of_era =
        (day_of_era - day_of_era / 1460 + day_of_era / 36_524 - day_of_era / 146_096) / 365;
    let day_of_year = day_of_era - (365 * year_of_era + year_of_era / 4 - year_of_era / 100);
    let mp = (5 * day_of_year + 2) / 153;
    let day = (day_of_year - (153 * mp + 2) / 5 + 1) as u32;
    let month = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let year = year_of_era + era * 400 + i64::from(month <= 2);
    (year, month, day)
}

/// Earliest epoch time read as a wall-clock date (2000-01-01), s: log times before it
/// count from the log's own start (a CSV's `0.000`), not from 1970.
pub const EARLIEST_EPOCH_S: f64 = 946_684_800.0;
/// Latest epoch time read as a date (2200-01-01), s.
pub const LATEST_EPOCH_S: f64 = 7_258_118_400.0;

/// `2025-12-11T05:48:20Z` (whole seconds, or milliseconds where there are any) for a
/// time in s since the Unix epoch; `None` outside 2000-2200, where a log's time is not
/// a wall-clock time.
pub fn utc_iso8601(epoch_s: f64) -> Option<String> {
    if !(EARLIEST_EPOCH_S..LATEST_EPOCH_S).contains(&epoch_s) {
        return None;
    }
    let ms = (epoch_s * 1000.0).round() as i64;
    let (secs, millis) = (ms.div_euclid(1000), ms.rem_euclid(1000));
    let (days, of_day) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let (y, mo, d) = civil_from_days(days);
    let (h, mi, s) = (of_day / 3600, of_day / 60 % 60, of_day % 60);
    let fraction = if millis == 0 {
        String::new()
    } else {
        format!(".{millis:03}")
    };
    Some(format!(
        "{y:04}-{mo:02}-{d:02}T{h:02}:{mi:02}:{s:02}{fraction}Z"
    ))
}

const MONTHS: [&str; 12] = [
    "jan", "feb", "mar", "apr", "may", "jun", "jul", "aug", "sep", "oct", "nov", "dec",
];

/// A header's date: `YYYY-MM-DD`, `DD/MM/YYYY` or `DD.MM.YYYY` (MoTeC writes the day
/// first), or `[Weekday,] Month D, YYYY` (AiM). `None` for anything else or a day the
/// month does not have.
pub fn parse_date(text: &str) -> Option<(i64, u32, u32)> {
    let text = text.trim();
    let numbers: Vec<&str> = text.split(['-', '/', '.']).map(str::trim).collect();
    let (y, m, d) = if let [a, b, c] = numbers[..] {
        let (a, b, c): (i64, u32, u32) = (a.parse().ok()?, b.parse().ok()?, c.parse().ok()?);
        if text.contains('-') {
            (a, b, c)
        } else {
            // D/M/Y: the first two parsed as day and month, the year last.
            (i64::from(c), b, u32::try_from(a).ok()?)
        }
    } else {
        // `Monday, May 5, 2025` or `May 5, 2025`.
        let words: Vec<&str> = text.split([',', ' ']).filter(|w| !w.is_empty()).collect();
        let month_at = words.iter().position(|w| month_of(w).is_some())?;
        let month = month_of(words[month_at])?;
        let day: u32 = words.get(month_at + 1)?.parse().ok()?;
        let year: i64 = words.get(month_at + 2)?.parse().ok()?;
        (year, month, day)
    };
    let valid =
        (1..=12).contains(&m) && (1000..=9999).contains(&y) && d >= 1 && d <= days_in_month(y, m);
    valid.then_some((y, m, d))
}

fn month_of(word: &str) -> Option<u32> {
    let lower = word.to_ascii_lowercase();
    let prefix = lower.get(..3)?;
    MONTHS
        .iter()
        .position(|m| *m == prefix)
        .map(|k| k as u32 + 1)
}

fn days_in_month(year: i64, month: u32) -> u32 {
    let next = if month == 12 {
        days_from_civil(year + 1, 1, 1)
    } else {
        days_from_civil(year, month + 1, 1)
    };
    (next - days_from_civil(year, month, 1)) as u32
}

/// A time of day: `HH:MM[:SS[.fff]]`, optionally `AM`/`PM`; (hour, minute, second).
pub fn parse_time_of_day(text: &str) -> Option<(u32, u32, u32)> {
    let text = text.trim().to_ascii_lowercase();
    let (clock, half) = if let Some(c) = text.strip_suffix("am") {
        (c.trim(), Some(false))
    } else if let Some(c) = text.strip_suffix("pm") {
        (c.trim(), Some(true))
    } else {
        (text.as_str(), None)
    };
    let parts: Vec<&str> = clock.split(':').collect();
    if !(2..=3).contains(&parts.len()) {
        return None;
    }
    let mut hour: u32 = parts[0].parse().ok()?;
    let minute: u32 = parts[1].parse().ok()?;
    let second: u32 = match parts.get(2) {
        Some(s) => s.split('.').next()?.parse().ok()?,
        None => 0,
    };
    if let Some(pm) = half {
        if !(1..=12).contains(&hour) {
            return None;
        }
        hour = hour % 12 + if pm { 12 } else { 0 };
    }
    (hour < 24 && minute < 60 && second < 61).then_some((hour, minute, second))
}

/// A header's date and time of day as local ISO 8601 without offset
/// (`2026-06-14T10:32:05`), or the date alone without a readable time.
pub fn local_iso8601(date: &str, time_of_day: Option<&str>) -> Option<String> {
    let (y, m, d) = parse_date(date)?;
    Some(match time_of_day.and_then(parse_time_of_day) {
        Some((h, mi, s)) => format!("{y:04}-{m:02}-{d:02}T{h:02}:{mi:02}:{s:02}"),
        None => format!("{y:04}-{m:02}-{d:02}"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn days_and_dates_round_trip_across_eras_and_leap_days() {
        assert_eq!(days_from_civil(1970, 1, 1), 0);
        assert_eq!(days_from_civil(2000, 3, 1), 11_017);
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        for days in (-800_000..800_000).step_by(997) {
            let (y, m, d) = civil_from_days(days);
            assert_eq!(days_from_civil(y, m, d), days);
        }
    }

    #[test]
    fn epoch_seconds_become_utc_stamps() {
        // The sample sessions' candump times: 1765432100 s is 2025-12-11 05:48:20 UTC
        // (20433 days after 1970-01-01, 20900 s into the day).
        assert_eq!(
            utc_iso8601(1_765_432_100.0).as_deref(),
            Some("2025-12-11T05:48:20Z")
        );
        assert_eq!(
            utc_iso8601(1_765_432_100.25).as_deref(),
            Some("2025-12-11T05:48:20.250Z")
        );
        // A log clock from zero is no date.
        assert_eq!(utc_iso8601(60.0), None);
        assert_eq!(utc_iso8601(f64::NAN), None);
    }

    #[test]
    fn header_dates_and_times_become_local_stamps() {
        assert_eq!(
            local_iso8601("14/06/2026", Some("10:32:05")).as_deref(),
            Some("2026-06-14T10:32:05")
        );
        assert_eq!(
            local_iso8601("Monday, May 5, 2025", Some("10:00 AM")).as_deref(),
            Some("2025-05-05T10:00:00")
        );
        assert_eq!(
            local_iso8601("2025-05-05", Some("12:15 am")).as_deref(),
            Some("2025-05-05T00:15:00")
        );
        assert_eq!(
            local_iso8601("5.5.2025", Some("1:05 PM")).as_deref(),
            Some("2025-05-05T13:05:00")
        );
        assert_eq!(local_iso8601("29/02/2025", None), None, "not a leap year");
        assert_eq!(local_iso8601("yesterday", None), None);
        assert_eq!(
            local_iso8601("29/02/2024", Some("noon")).as_deref(),
            Some("2024-02-29")
        );
    }
}
