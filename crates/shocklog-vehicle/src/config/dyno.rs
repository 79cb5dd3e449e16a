//! The dyno CSV layout `direction,setpoint,v25,v50,...`.

use crate::damper::Direction;

pub(crate) type DynoRows = (Vec<f64>, Vec<(Direction, u32, Vec<f64>)>);

/// Parses the dyno CSV layout `direction,setpoint,v25,v50,...` (velocity in mm/s in the
/// header); `#` lines and blank lines are skipped. Errors carry the 1-based line.
pub(crate) fn parse_dyno_csv(text: &str) -> Result<DynoRows, (usize, String)> {
    let mut velocities: Option<Vec<f64>> = None;
    let mut rows = Vec::new();
    for (index, line) in text.lines().enumerate() {
        let number = index + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let Some(velocities) = &velocities else {
            if fields.len() < 4
                || !fields[0].eq_ignore_ascii_case("direction")
                || !fields[1].eq_ignore_ascii_case("setpoint")
            {
                return Err((
                    number,
                    format!("expected the header `direction,setpoint,v25,v50,...`, found `{line}`"),
                ));
            }
            let parsed: Result<Vec<f64>, _> = fields[2..]
                .iter()
                .map(|f| {
                    f.strip_prefix(['v', 'V'])
                        .and_then(|v| v.parse::<f64>().ok())
                        .ok_or_else(|| {
                            (
                                number,
                                format!("header column `{f}`: expected `v<mm/s>`, e.g. `v25`"),
                            )
                        })
                })
                .collect();
            velocities = Some(parsed?);
            continue;
        };
        if fields.len() != velocities.len() + 2 {
            return Err((
                number,
                format!(
                    "expected {} fields, found {}",
                    velocities.len() + 2,
                    fields.len()
                ),
            ));
        }
        let direction = match fields[0].to_ascii_lowercase().as_str() {
            "compression" | "bump" => Direction::Compression,
            "rebound" => Direction::Rebound,
            other => {
                return Err((
                    number,
                    format!("direction `{other}`: expected `compression` or `rebound`"),
                ))
            }
        };
        let setpoint: u32 = fields[1].parse().map_err(|_| {
            (
                number,
                format!("setpoint `{}`: expected a whole number", fields[1]),
            )
        })?;
        let values: Result<Vec<f64>, _> = fields[2..]
            .iter()
            .map(|f| {
                f.parse::<f64>()
                    .map_err(|_| (number, format!("`{f}` is not a number")))
            })
            .collect();
        rows.push((direction, setpoint, values?));
    }
    let velocities =
        velocities.ok_or((1, "no header line `direction,setpoint,v25,...`".to_owned()))?;
    Ok((velocities, rows))
}
