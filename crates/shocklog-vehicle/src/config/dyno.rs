//! The dyno CSV layout `direction,setpoint,v25,v50,...`.

use crate::damper::Direction;
use crate::file::shown;
use crate::limits::{
    grid_cells, MAX_DESIGN_GRID_CELLS, MAX_SETPOINTS_PER_DIRECTION, MAX_VELOCITY_POINTS,
};

pub(crate) type DynoRows = (Vec<f64>, Vec<(Direction, u32, Vec<f64>)>);

/// Parses the dyno CSV layout `direction,setpoint,v25,v50,...` (velocity in mm/s in the
/// header); `#` lines and blank lines are skipped. Errors carry the 1-based line. The
/// limits of [`crate::limits`] are enforced as the lines come, so a table past them is
/// refused at the line that crosses them, before it is held.
pub(crate) fn parse_dyno_csv(text: &str) -> Result<DynoRows, (usize, String)> {
    let mut velocities: Option<Vec<f64>> = None;
    let mut rows = Vec::new();
    let mut per_direction = [0usize; 2];
    for (index, line) in text.lines().enumerate() {
        let number = index + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        // Counted before the fields are collected: a line is at most one table row.
        let field_count = line.bytes().filter(|&b| b == b',').count() + 1;
        let Some(velocities) = &velocities else {
            velocities = Some(parse_header(line, field_count).map_err(|m| (number, m))?);
            continue;
        };
        if field_count != velocities.len() + 2 {
            return Err((
                number,
                format!(
                    "expected {} fields, found {field_count}",
                    velocities.len() + 2
                ),
            ));
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let direction = match fields[0].to_ascii_lowercase().as_str() {
            "compression" | "bump" => Direction::Compression,
            "rebound" => Direction::Rebound,
            _ => {
                return Err((
                    number,
                    format!(
                        "direction `{}`: expected `compression` or `rebound`",
                        shown(fields[0])
                    ),
                ))
            }
        };
        let seen = &mut per_direction[usize::from(direction == Direction::Rebound)];
        *seen += 1;
        check_rows(direction, *seen, velocities.len()).map_err(|m| (number, m))?;
        let setpoint: u32 = fields[1].parse().map_err(|_| {
            (
                number,
                format!("setpoint `{}`: expected a whole number", shown(fields[1])),
            )
        })?;
        let values: Result<Vec<f64>, _> = fields[2..]
            .iter()
            .map(|f| {
                f.parse::<f64>()
                    .map_err(|_| (number, format!("`{}` is not a number", shown(f))))
            })
            .collect();
        rows.push((direction, setpoint, values?));
    }
    let velocities =
        velocities.ok_or((1, "no header line `direction,setpoint,v25,...`".to_owned()))?;
    Ok((velocities, rows))
}

/// The header `direction,setpoint,v25,v50,...`: its velocities, mm/s.
fn parse_header(line: &str, field_count: usize) -> Result<Vec<f64>, String> {
    let mut fields = line.split(',').map(str::trim);
    let named =
        |field: Option<&str>, name: &str| field.is_some_and(|f| f.eq_ignore_ascii_case(name));
    if field_count < 4 || !named(fields.next(), "direction") || !named(fields.next(), "setpoint") {
        return Err(format!(
            "expected the header `direction,setpoint,v25,v50,...`, found `{}`",
            shown(line)
        ));
    }
    if field_count - 2 > MAX_VELOCITY_POINTS {
        return Err(format!(
            "{} velocity points: a dyno table has at most {MAX_VELOCITY_POINTS} \
             (resample the curves)",
            field_count - 2
        ));
    }
    fields
        .map(|f| {
            f.strip_prefix(['v', 'V'])
                .and_then(|v| v.parse::<f64>().ok())
                .ok_or_else(|| {
                    format!(
                        "header column `{}`: expected `v<mm/s>`, e.g. `v25`",
                        shown(f)
                    )
                })
        })
        .collect()
}

/// The `seen`-th row of a direction against the setpoint limit and (the other direction
/// having at least one row) the design grid's, so what is held stays bounded.
fn check_rows(direction: Direction, seen: usize, velocities: usize) -> Result<(), String> {
    if seen > MAX_SETPOINTS_PER_DIRECTION {
        return Err(format!(
            "{direction} row {seen}: a dyno table has at most \
             {MAX_SETPOINTS_PER_DIRECTION} {direction} setpoints"
        ));
    }
    if grid_cells(seen, 1, velocities) > MAX_DESIGN_GRID_CELLS {
        return Err(format!(
            "{seen} {direction} setpoints x {velocities} velocities: the design grid has at \
             most {MAX_DESIGN_GRID_CELLS} cells (fewer setpoints or velocities)"
        ));
    }
    Ok(())
}
