//! The paper's design procedure as tables, one part per step (ride rates, springs, roll
//! stiffness, the ratio tables and grids of each axle, the current clicks), built from
//! `shocklog_vehicle::design::Design`: `shocklog design` prints them as text, the
//! session page as HTML tables folded per part. Cells are plain text; whoever renders
//! them escapes them for their medium.

use crate::table::{fmt_num, Table};
use shocklog_vehicle::design::{self, AxleDesign, Design, SpringChoice};
use shocklog_vehicle::Direction;
use std::collections::{BTreeMap, HashMap};

/// One step of the procedure: lines before its tables, the tables, notes after.
#[derive(Clone, Debug, Default)]
pub struct Part {
    /// What the step computes (`Ride, per corner`, `Springs`, ...).
    pub title: String,
    /// Sentences before the tables.
    pub lines: Vec<String>,
    /// The step's tables.
    pub tables: Vec<Grid>,
    /// Sentences after the tables.
    pub notes: Vec<String>,
}

/// One table: an optional caption, a header, rows of plain-text cells.
#[derive(Clone, Debug, Default)]
pub struct Grid {
    /// What the table shows, where a part has several.
    pub caption: Option<String>,
    /// Column names.
    pub header: Vec<String>,
    /// Rows of cells.
    pub rows: Vec<Vec<String>>,
    /// The first this many columns are text; the rest numbers.
    pub text_columns: usize,
}

impl Grid {
    fn new<S: Into<String>>(header: impl IntoIterator<Item = S>, text_columns: usize) -> Grid {
        Grid {
            caption: None,
            header: header.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
            text_columns,
        }
    }

    fn captioned(mut self, caption: String) -> Grid {
        self.caption = Some(caption);
        self
    }

    fn row<S: Into<String>>(&mut self, cells: impl IntoIterator<Item = S>) {
        self.rows.push(cells.into_iter().map(Into::into).collect());
    }

    /// The table as aligned plain text, `indent` spaces in.
    pub fn render_text(&self, indent: usize) -> String {
        let mut t = Table::new(self.header.iter().cloned(), self.text_columns);
        for row in &self.rows {
            t.row(row.iter().cloned());
        }
        t.render(indent)
    }
}

/// Every part of the procedure, in the order the paper works it; `only_velocity` limits
/// the grids of total ride and roll ratio to one tabulated velocity.
pub fn parts(result: &Design, only_velocity: Option<f64>) -> Vec<Part> {
    let mut parts = vec![ride_part(result), springs_part(result), roll_part(result)];
    for (id, axle) in result.axles.iter() {
        parts.push(ride_ratio_part(id.as_str(), axle));
        parts.push(grid_part(id.as_str(), axle, only_velocity));
    }
    parts.push(current_part(result));
    parts
}

/// A front/rear row: name, unit, both axles' values.
fn both_axles(
    t: &mut Grid,
    result: &Design,
    name: &str,
    unit: &str,
    get: &dyn Fn(&AxleDesign) -> f64,
    digits: usize,
) {
    let (f, r) = (&result.axles.front, &result.axles.rear);
    t.row([
        name.to_owned(),
        unit.to_owned(),
        fmt_num(get(f), digits),
        fmt_num(get(r), digits),
    ]);
}

fn ride_part(result: &Design) -> Part {
    let mut t = Grid::new(["", "unit", "front", "rear"], 2);
    type Get = dyn Fn(&AxleDesign) -> f64;
    let rows: [(&str, &str, &Get, usize); 5] = [
        ("sprung mass per axle", "kg", &|a| a.sprung_mass_kg, 1),
        (
            "ride frequency target",
            "Hz",
            &|a| a.ride_frequency_target_hz,
            2,
        ),
        ("wheel rate", "N/mm", &|a| a.wheel_rate_n_per_mm, 2),
        (
            "critical damping",
            "N*s/m",
            &|a| a.critical_damping_ns_per_m,
            1,
        ),
        (
            "corner damper motion ratio",
            "-",
            &|a| a.corner_damper_motion_ratio,
            3,
        ),
    ];
    for (name, unit, get, digits) in rows {
        both_axles(&mut t, result, name, unit, get, digits);
    }
    if result
        .axles
        .iter()
        .any(|(_, a)| a.heave_damper_motion_ratio.is_some())
    {
        both_axles(
            &mut t,
            result,
            "heave damper motion ratio",
            "-",
            &|a| a.heave_damper_motion_ratio.unwrap_or(f64::NAN),
            3,
        );
    }
    both_axles(
        &mut t,
        result,
        "installed wheel rate",
        "N/mm",
        &|a| a.springs.installed_wheel_rate_n_per_mm,
        2,
    );
    both_axles(
        &mut t,
        result,
        "installed ride frequency",
        "Hz",
        &|a| a.springs.installed_ride_frequency_hz,
        2,
    );
    Part {
        title: "Ride, per corner".into(),
        tables: vec![t],
        ..Part::default()
    }
}

fn springs_part(result: &Design) -> Part {
    let mut t = Grid::new(
        [
            "",
            "axle",
            "f Hz",
            "K_w N/mm",
            "MR",
            "required N/mm",
            "lb/in",
            "catalogue lb/in",
            "corrected MR",
            "installed lb/in",
        ],
        2,
    );
    for (id, axle) in result.axles.iter() {
        spring_row(&mut t, "corner", id.as_str(), &axle.springs.corner);
        if let Some(heave) = &axle.springs.heave {
            spring_row(&mut t, "heave", id.as_str(), heave);
        }
    }
    let mut notes = Vec::new();
    if result.axles.iter().any(|(_, a)| a.springs.heave.is_some()) {
        notes.push("heave spring: K_w = K_s1/MR1^2 + K_s3/(2 MR3^2); it takes the wheel rate the corner springs leave.".to_owned());
    }
    Part {
        title: "Springs".into(),
        tables: vec![t],
        notes,
        ..Part::default()
    }
}

fn spring_row(t: &mut Grid, kind: &str, axle: &str, c: &SpringChoice) {
    t.row([
        kind.to_owned(),
        axle.to_owned(),
        fmt_num(c.frequency_target_hz, 2),
        fmt_num(c.wheel_rate_n_per_mm, 2),
        fmt_num(c.motion_ratio, 3),
        fmt_num(c.required_n_per_mm, 2),
        fmt_num(c.required_lb_per_in, 1),
        c.catalogue_lb_per_in.map_or("-".into(), |v| fmt_num(v, 0)),
        c.corrected_motion_ratio
            .map_or("-".into(), |v| fmt_num(v, 3)),
        fmt_num(c.installed_lb_per_in, 0),
    ]);
}

fn roll_part(result: &Design) -> Part {
    let (f, r) = (&result.axles.front, &result.axles.rear);
    let rs = (&f.roll_stiffness, &r.roll_stiffness);
    let mut t = Grid::new(["", "unit", "front", "rear"], 2);
    type Get = dyn Fn(&design::RollStiffness) -> f64;
    let rows: [(&str, &Get, usize, &str); 7] = [
        (
            "lateral load transfer share",
            &|x| x.lateral_transfer_share * 100.0,
            1,
            "%",
        ),
        (
            "axle, with tyres",
            &|x| x.axle_required_nm_per_deg,
            1,
            "N*m/deg",
        ),
        ("tyres", &|x| x.tyres_nm_per_deg, 1, "N*m/deg"),
        (
            "tyre-free required",
            &|x| x.tyre_free_required_nm_per_deg,
            1,
            "N*m/deg",
        ),
        ("corner springs", &|x| x.springs_nm_per_deg, 1, "N*m/deg"),
        (
            "anti-roll bar required",
            &|x| x.anti_roll_bar_required_nm_per_deg,
            1,
            "N*m/deg",
        ),
        (
            "tyre-free in use",
            &|x| x.tyre_free_used_nm_per_deg,
            1,
            "N*m/deg",
        ),
    ];
    for (name, get, digits, unit) in rows {
        t.row([
            name.to_owned(),
            unit.to_owned(),
            fmt_num(get(rs.0), digits),
            fmt_num(get(rs.1), digits),
        ]);
    }
    t.row([
        "  (source)".to_owned(),
        String::new(),
        rs.0.tyre_free_used_source.to_owned(),
        rs.1.tyre_free_used_source.to_owned(),
    ]);
    both_axles(
        &mut t,
        result,
        "critical roll damping",
        "N*m*s/rad",
        &|a| a.critical_roll_damping_nms_per_rad,
        2,
    );
    both_axles(
        &mut t,
        result,
        "roll motion ratio",
        "-",
        &|a| a.roll_motion_ratio,
        3,
    );
    let notes = result
        .axles
        .iter()
        .filter(|(_, axle)| (axle.roll_motion_ratio - axle.corner_damper_motion_ratio).abs() > 1e-9)
        .map(|(id, axle)| {
            format!(
                "note: {} roll damping uses roll motion ratio {} ({}), not the corner damper's {}; \
                 1.0 reproduces the paper's roll tables.",
                id.as_str(),
                fmt_num(axle.roll_motion_ratio, 3),
                axle.roll_motion_ratio_source,
                fmt_num(axle.corner_damper_motion_ratio, 3)
            )
        })
        .collect();
    Part {
        title: "Roll stiffness (steady state)".into(),
        lines: vec![format!(
            "whole car for {} deg/g: {} N*m/deg",
            fmt_num(rs.0.roll_gradient_target_deg_per_g, 2),
            fmt_num(rs.0.car_total_required_nm_per_deg, 1)
        )],
        tables: vec![t],
        notes,
    }
}

/// Corner and heave ride-ratio tables: setpoint rows, velocity columns, both directions.
fn ride_ratio_part(axle_name: &str, axle: &AxleDesign) -> Part {
    let mut tables = Vec::new();
    for (kind, label, mr) in [
        (
            design::DamperKind::Corner,
            "corner damper",
            Some(axle.corner_damper_motion_ratio),
        ),
        (
            design::DamperKind::Heave,
            "heave damper",
            axle.heave_damper_motion_ratio,
        ),
    ] {
        let Some(mr) = mr else { continue };
        // One pass to index the cells (a lookup per cell was quadratic in the table).
        let mut by_setpoint: BTreeMap<(Direction, u32), HashMap<u64, f64>> = BTreeMap::new();
        for r in axle.ride_ratio.iter().filter(|r| r.damper == kind) {
            by_setpoint
                .entry((r.direction, r.setpoint))
                .or_default()
                .entry(r.velocity_mm_s.to_bits())
                .or_insert(r.ratio);
        }
        if by_setpoint.is_empty() {
            continue;
        }
        let formula = match kind {
            design::DamperKind::Corner => "zeta = C/(MR^2 Cc)",
            design::DamperKind::Heave => "zeta3 = C3/(MR3^2 Cc)",
        };
        let mut header = vec!["direction".to_owned(), "click".to_owned()];
        header.extend(
            axle.velocities_mm_s
                .iter()
                .map(|v| format!("{} mm/s", fmt_num(*v, 0))),
        );
        let mut t = Grid::new(header, 1).captioned(format!(
            "{label} ({formula}, MR {}, Cc {} N*s/m)",
            fmt_num(mr, 3),
            fmt_num(axle.critical_damping_ns_per_m, 1)
        ));
        for ((direction, setpoint), ratios) in &by_setpoint {
            let mut row = vec![direction.to_string(), setpoint.to_string()];
            row.extend(axle.velocities_mm_s.iter().map(|v| {
                ratios
                    .get(&v.to_bits())
                    .map_or("-".into(), |r| fmt_num(*r, 3))
            }));
            t.row(row);
        }
        tables.push(t);
    }
    Part {
        title: format!("Ride damping ratio, {axle_name}"),
        tables,
        ..Part::default()
    }
}

/// Total-ride (corner x heave, per direction) and roll (compression x rebound) grids.
fn grid_part(axle_name: &str, axle: &AxleDesign, only_velocity: Option<f64>) -> Part {
    let velocities: Vec<f64> = axle
        .velocities_mm_s
        .iter()
        .copied()
        .filter(|v| only_velocity.is_none_or(|only| (only - v).abs() < 1e-9))
        .collect();
    // The cells grouped by velocity in one pass (filtering all cells per velocity was
    // quadratic in the table).
    type Cells = Vec<(u32, u32, f64)>;
    let mut total: HashMap<(Direction, u64), Cells> = HashMap::new();
    for c in &axle.total_ride_ratio {
        total
            .entry((c.direction, c.velocity_mm_s.to_bits()))
            .or_default()
            .push((c.corner_setpoint, c.heave_setpoint, c.ratio));
    }
    let mut roll: HashMap<u64, Cells> = HashMap::new();
    for c in &axle.roll_ratio {
        roll.entry(c.velocity_mm_s.to_bits()).or_default().push((
            c.compression_setpoint,
            c.rebound_setpoint,
            c.ratio,
        ));
    }
    let mut tables = Vec::new();
    for &v in &velocities {
        for direction in Direction::BOTH {
            let Some(cells) = total.get(&(direction, v.to_bits())) else {
                continue;
            };
            tables.push(grid(cells, "corner\\heave").captioned(format!(
                "Total ride ratio zeta + zeta3/2, {axle_name}, {direction}, {} mm/s (rows: corner click, columns: heave click)",
                fmt_num(v, 0)
            )));
        }
        let cells = roll.get(&v.to_bits()).map_or(&[][..], Vec::as_slice);
        tables.push(grid(cells, "comp\\reb").captioned(format!(
            "Roll damping ratio, {axle_name}, {} mm/s, roll MR {} (rows: compression click, columns: rebound click)",
            fmt_num(v, 0),
            fmt_num(axle.roll_motion_ratio, 3)
        )));
    }
    let title = if axle.total_ride_ratio.is_empty() {
        format!("Roll ratio grids, {axle_name}")
    } else {
        format!("Total ride and roll ratio grids, {axle_name}")
    };
    Part {
        title,
        tables,
        ..Part::default()
    }
}

fn grid(cells: &[(u32, u32, f64)], corner_label: &str) -> Grid {
    let mut rows: Vec<u32> = cells.iter().map(|c| c.0).collect();
    rows.sort_unstable();
    rows.dedup();
    let mut columns: Vec<u32> = cells.iter().map(|c| c.1).collect();
    columns.sort_unstable();
    columns.dedup();
    let mut header = vec![corner_label.to_owned()];
    header.extend(columns.iter().map(u32::to_string));
    let mut by_pair: HashMap<(u32, u32), f64> = HashMap::with_capacity(cells.len());
    for &(row, column, ratio) in cells {
        by_pair.entry((row, column)).or_insert(ratio);
    }
    let mut t = Grid::new(header, 1);
    for &row in &rows {
        let mut line = vec![row.to_string()];
        line.extend(columns.iter().map(|&column| {
            by_pair
                .get(&(row, column))
                .map_or("-".into(), |r| fmt_num(*r, 3))
        }));
        t.row(line);
    }
    t
}

/// The vehicle file's clicks and what they give at the selection velocity.
fn current_part(result: &Design) -> Part {
    let mut t = Grid::new(
        [
            "axle",
            "corner",
            "heave",
            "ride compression",
            "ride rebound",
            "roll",
            "at mm/s",
        ],
        3,
    );
    for (id, axle) in result.axles.iter() {
        let c = &axle.current;
        t.row([
            id.as_str().to_owned(),
            format!("C{}/R{}", c.corner.compression, c.corner.rebound),
            c.heave.map_or("-".to_owned(), |h| {
                format!("C{}/R{}", h.compression, h.rebound)
            }),
            fmt_num(c.ride_compression_ratio, 3),
            fmt_num(c.ride_rebound_ratio, 3),
            fmt_num(c.roll_ratio, 3),
            fmt_num(axle.selection_velocity_mm_s, 0),
        ]);
    }
    Part {
        title: "Current clicks (vehicle file)".into(),
        tables: vec![t],
        ..Part::default()
    }
}

/// The recommended clicks of every axle and layout, one row each: the clicks, the three
/// figures at the selection velocity and whether all are in the band.
pub fn recommended(result: &Design) -> Grid {
    let mut t = Grid::new(
        [
            "axle",
            "layout",
            "corner",
            "heave",
            "ride compression",
            "ride rebound",
            "roll",
            "all in band",
        ],
        4,
    );
    for (id, axle) in result.axles.iter() {
        let layouts = [
            (
                "without heave damper",
                Some(&axle.recommended.without_heave_damper),
            ),
            (
                "with heave damper",
                axle.recommended.with_heave_damper.as_ref(),
            ),
        ];
        for (label, layout) in layouts {
            let Some(l) = layout else { continue };
            t.row([
                id.as_str().to_owned(),
                label.to_owned(),
                format!("C{}/R{}", l.corner.compression, l.corner.rebound),
                l.heave.map_or("-".to_owned(), |h| {
                    format!("C{}/R{}", h.compression, h.rebound)
                }),
                fmt_num(l.ride_compression_ratio, 3),
                fmt_num(l.ride_rebound_ratio, 3),
                fmt_num(l.roll_ratio, 3),
                if l.reaches_band { "yes" } else { "no" }.to_owned(),
            ]);
        }
    }
    t
}

/// Every part as plain text: the title, its lines, each table under its caption, the
/// notes, a blank line.
pub fn render_text(parts: &[Part]) -> String {
    let mut s = String::new();
    for part in parts {
        s += &part.title;
        s += "\n";
        for line in &part.lines {
            s += &format!("  {line}\n");
        }
        for table in &part.tables {
            match &table.caption {
                Some(caption) => {
                    s += &format!("  {caption}\n");
                    s += &table.render_text(4);
                }
                None => s += &table.render_text(2),
            }
        }
        for note in &part.notes {
            s += &format!("  {note}\n");
        }
        s += "\n";
    }
    s
}
