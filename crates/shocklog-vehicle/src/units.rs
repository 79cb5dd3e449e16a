//! Unit conversions. Everything inside the program is SI (m, kg, s, N, rad); engineers
//! type and read mm, mm/s, N/mm, lb/in and degrees, so conversions live here, once.

use std::f64::consts::PI;

/// Standard gravity, m/s^2 (the paper's value).
pub const G: f64 = 9.81;

/// One pound-force per inch in newtons per metre (4.4482216152605 N / 0.0254 m).
pub(crate) const LB_PER_IN_IN_N_PER_M: f64 = 4.448_221_615_260_5 / 0.0254;

/// Millimetres to metres.
pub(crate) fn mm(value_mm: f64) -> f64 {
    value_mm / 1000.0
}

/// Newton-metres per degree to newton-metres per radian.
pub fn nm_per_deg_to_nm_per_rad(value: f64) -> f64 {
    value * 180.0 / PI
}

/// Newtons per metre to newtons per millimetre.
pub(crate) fn n_per_m_to_n_per_mm(value: f64) -> f64 {
    value / 1000.0
}

/// Newtons per metre to pounds per inch.
pub(crate) fn n_per_m_to_lb_per_in(value: f64) -> f64 {
    value / LB_PER_IN_IN_N_PER_M
}

/// Parses a spring or tyre rate written with its unit, such as `200 lb/in`, `35 N/mm`,
/// `35000 N/m` or `35 kN/m`, into newtons per metre.
///
/// Returns a message saying what was expected when the text is not of that form.
pub(crate) fn parse_rate_n_per_m(text: &str) -> Result<f64, String> {
    let trimmed = text.trim();
    // The unit starts at the first letter that is not a float exponent (`3.5e4 N/m`).
    let bytes = trimmed.as_bytes();
    let split = (0..bytes.len())
        .find(|&i| {
            let c = bytes[i];
            let exponent = (c == b'e' || c == b'E')
                && i > 0
                && bytes[i - 1].is_ascii_digit()
                && bytes
                    .get(i + 1)
                    .is_some_and(|n| n.is_ascii_digit() || *n == b'-' || *n == b'+');
            c.is_ascii_alphabetic() && !exponent
        })
        .ok_or_else(|| {
            format!("`{trimmed}` has no unit; expected e.g. `200 lb/in` or `35 N/mm`")
        })?;
    let (number, unit) = trimmed.split_at(split);
    let value: f64 = number.trim().parse().map_err(|_| {
        format!(
            "`{trimmed}`: `{}` is not a number; expected e.g. `200 lb/in`",
            number.trim()
        )
    })?;
    let factor = match unit.trim().to_ascii_lowercase().replace(' ', "").as_str() {
        "lb/in" | "lbf/in" | "lbs/in" => LB_PER_IN_IN_N_PER_M,
        "n/mm" | "kn/m" => 1000.0,
        "n/m" => 1.0,
        other => {
            return Err(format!(
                "`{trimmed}`: unknown unit `{other}`; expected `lb/in`, `N/mm`, `kN/m` or `N/m`"
            ))
        }
    };
    Ok(value * factor)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pound_per_inch_matches_the_catalogue_factor() {
        // damping.md: 1 lb/in = 0.175127 N/mm.
        assert!((n_per_m_to_n_per_mm(LB_PER_IN_IN_N_PER_M) - 0.175127).abs() < 1e-6);
    }

    #[test]
    fn rates_parse_with_their_units() {
        assert!((parse_rate_n_per_m("200 lb/in").unwrap() - 35_025.37).abs() < 0.01);
        assert_eq!(parse_rate_n_per_m("35 N/mm").unwrap(), 35_000.0);
        assert_eq!(parse_rate_n_per_m("35kN/m").unwrap(), 35_000.0);
        assert_eq!(parse_rate_n_per_m(" 900 N/m ").unwrap(), 900.0);
        assert_eq!(parse_rate_n_per_m("3.5e4 N/m").unwrap(), 35_000.0);
    }

    #[test]
    fn rates_without_a_known_unit_are_refused() {
        assert!(parse_rate_n_per_m("200").unwrap_err().contains("no unit"));
        assert!(parse_rate_n_per_m("200 stone/ft")
            .unwrap_err()
            .contains("unknown unit"));
        assert!(parse_rate_n_per_m("abc N/mm").is_err());
    }
}
