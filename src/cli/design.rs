//! `shocklog design`: the paper's procedure for the vehicle, as tables or JSON.

use super::{DesignArgs, Outcome};
use anyhow::Context as _;
use shocklog_output::terminal::{escape_json, Escaped};
use shocklog_report::table::Table;
use shocklog_vehicle::design::{self, AxleDesign, Design, SpringChoice};
use shocklog_vehicle::Direction;
use std::collections::{BTreeMap, HashMap};
use std::io::Write;

pub fn run(args: &DesignArgs, out: &mut dyn Write) -> anyhow::Result<Outcome> {
    let vehicle = super::load_vehicle(args.vehicle.as_deref())?;
    let result = design::design(&vehicle);
    if args.json {
        // serde leaves C1 controls raw in strings (the vehicle's name); escaped, the
        // value is the same.
        let text = serde_json::to_string(&result).context("writing JSON")?;
        writeln!(out, "{}", escape_json(&text))?;
        return Ok(Outcome::Ok);
    }
    let velocities = &result.axles.front.velocities_mm_s;
    if let Some(v) = args.velocity {
        if !velocities.iter().any(|t| (t - v).abs() < 1e-9) {
            anyhow::bail!(
                "--velocity {v}: not a tabulated velocity; the damper table has {} mm/s",
                join(velocities.iter().map(|v| fmt_num(*v, 0)))
            );
        }
    }
    let origin = match &args.vehicle {
        Some(path) => path.display().to_string(),
        None => shocklog_vehicle::DEFAULT_VEHICLE_ORIGIN.to_owned(),
    };
    out.write_all(render(&result, &origin, args.velocity).as_bytes())?;
    Ok(Outcome::Ok)
}

/// The whole terminal report; `only_velocity` limits the grid tables to one velocity.
pub fn render(result: &Design, origin: &str, only_velocity: Option<f64>) -> String {
    let mut s = String::new();
    let (f, r) = (&result.axles.front, &result.axles.rear);
    s += &format!(
        "shocklog design: {}\nvehicle file: {}\n\n",
        Escaped(&result.vehicle),
        Escaped(origin)
    );

    s += "Recommended clicks\n";
    for (_, axle) in result.axles.iter() {
        let layouts = [
            (
                "without heave damper:",
                Some(&axle.recommended.without_heave_damper),
            ),
            (
                "with heave damper:   ",
                axle.recommended.with_heave_damper.as_ref(),
            ),
        ];
        for (label, layout) in layouts {
            let Some(layout) = layout else { continue };
            s += &format!("  {label} {}\n", layout.statement);
            for why in &layout.out_of_band {
                s += &format!("    {why}\n");
            }
        }
    }
    s += &format!(
        "  (one setting per axle and layout at {} mm/s: all three figures nearest the band together, \
         then the fewest clicks from the vehicle file's; rebound damping above compression on every damper)\n\n",
        fmt_num(f.selection_velocity_mm_s, 0)
    );

    s += "Ride, per corner\n";
    let mut t = Table::new(["", "unit", "front", "rear"], 2);
    let both =
        |t: &mut Table, name: &str, unit: &str, get: &dyn Fn(&AxleDesign) -> f64, digits: usize| {
            t.row([
                name.to_owned(),
                unit.to_owned(),
                fmt_num(get(f), digits),
                fmt_num(get(r), digits),
            ]);
        };
    both(
        &mut t,
        "sprung mass per axle",
        "kg",
        &|a| a.sprung_mass_kg,
        1,
    );
    both(
        &mut t,
        "ride frequency target",
        "Hz",
        &|a| a.ride_frequency_target_hz,
        2,
    );
    both(&mut t, "wheel rate", "N/mm", &|a| a.wheel_rate_n_per_mm, 2);
    both(
        &mut t,
        "critical damping",
        "N*s/m",
        &|a| a.critical_damping_ns_per_m,
        1,
    );
    both(
        &mut t,
        "corner damper motion ratio",
        "-",
        &|a| a.corner_damper_motion_ratio,
        3,
    );
    if f.heave_damper_motion_ratio.is_some() || r.heave_damper_motion_ratio.is_some() {
        both(
            &mut t,
            "heave damper motion ratio",
            "-",
            &|a| a.heave_damper_motion_ratio.unwrap_or(f64::NAN),
            3,
        );
    }
    both(
        &mut t,
        "installed wheel rate",
        "N/mm",
        &|a| a.springs.installed_wheel_rate_n_per_mm,
        2,
    );
    both(
        &mut t,
        "installed ride frequency",
        "Hz",
        &|a| a.springs.installed_ride_frequency_hz,
        2,
    );
    s += &t.render(2);
    s += "\n";

    s += "Springs\n";
    let mut t = Table::new(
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
    s += &t.render(2);
    if result.axles.iter().any(|(_, a)| a.springs.heave.is_some()) {
        s += "  heave spring: K_w = K_s1/MR1^2 + K_s3/(2 MR3^2); it takes the wheel rate the corner springs leave.\n";
    }
    s += "\n";

    s += "Roll stiffness (steady state)\n";
    let rs = (&f.roll_stiffness, &r.roll_stiffness);
    s += &format!(
        "  whole car for {} deg/g: {} N*m/deg\n",
        fmt_num(rs.0.roll_gradient_target_deg_per_g, 2),
        fmt_num(rs.0.car_total_required_nm_per_deg, 1)
    );
    let mut t = Table::new(["", "unit", "front", "rear"], 2);
    let roll = |t: &mut Table,
                name: &str,
                get: &dyn Fn(&design::RollStiffness) -> f64,
                digits: usize,
                unit: &str| {
        t.row([
            name.to_owned(),
            unit.to_owned(),
            fmt_num(get(rs.0), digits),
            fmt_num(get(rs.1), digits),
        ]);
    };
    roll(
        &mut t,
        "lateral load transfer share",
        &|x| x.lateral_transfer_share * 100.0,
        1,
        "%",
    );
    roll(
        &mut t,
        "axle, with tyres",
        &|x| x.axle_required_nm_per_deg,
        1,
        "N*m/deg",
    );
    roll(&mut t, "tyres", &|x| x.tyres_nm_per_deg, 1, "N*m/deg");
    roll(
        &mut t,
        "tyre-free required",
        &|x| x.tyre_free_required_nm_per_deg,
        1,
        "N*m/deg",
    );
    roll(
        &mut t,
        "corner springs",
        &|x| x.springs_nm_per_deg,
        1,
        "N*m/deg",
    );
    roll(
        &mut t,
        "anti-roll bar required",
        &|x| x.anti_roll_bar_required_nm_per_deg,
        1,
        "N*m/deg",
    );
    roll(
        &mut t,
        "tyre-free in use",
        &|x| x.tyre_free_used_nm_per_deg,
        1,
        "N*m/deg",
    );
    t.row([
        "  (source)".to_owned(),
        String::new(),
        rs.0.tyre_free_used_source.to_owned(),
        rs.1.tyre_free_used_source.to_owned(),
    ]);
    both(
        &mut t,
        "critical roll damping",
        "N*m*s/rad",
        &|a| a.critical_roll_damping_nms_per_rad,
        2,
    );
    both(
        &mut t,
        "roll motion ratio",
        "-",
        &|a| a.roll_motion_ratio,
        3,
    );
    s += &t.render(2);
    for (id, axle) in result.axles.iter() {
        if (axle.roll_motion_ratio - axle.corner_damper_motion_ratio).abs() > 1e-9 {
            s += &format!(
                "  note: {} roll damping uses roll motion ratio {} ({}), not the corner damper's {}; \
                 1.0 reproduces the paper's roll tables.\n",
                id.as_str(),
                fmt_num(axle.roll_motion_ratio, 3),
                axle.roll_motion_ratio_source,
                fmt_num(axle.corner_damper_motion_ratio, 3)
            );
        }
    }
    s += "\n";

    for (id, axle) in result.axles.iter() {
        s += &ride_tables(id.as_str(), axle);
        s += &grid_tables(id.as_str(), axle, only_velocity);
    }
    s += "Current clicks (vehicle file)\n";
    for (id, axle) in result.axles.iter() {
        let c = &axle.current;
        let heave = c
            .heave
            .map(|h| format!(", heave C{}/R{}", h.compression, h.rebound))
            .unwrap_or_default();
        s += &format!(
            "  {}: corner C{}/R{}{heave}: ride {} / {}, roll {} at {} mm/s\n",
            id.as_str(),
            c.corner.compression,
            c.corner.rebound,
            fmt_num(c.ride_compression_ratio, 3),
            fmt_num(c.ride_rebound_ratio, 3),
            fmt_num(c.roll_ratio, 3),
            fmt_num(axle.selection_velocity_mm_s, 0)
        );
    }
    s
}

fn spring_row(t: &mut Table, kind: &str, axle: &str, c: &SpringChoice) {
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

/// Corner and heave ride-ratio tables: setpoint rows, velocity columns, both directions.
fn ride_tables(axle_name: &str, axle: &AxleDesign) -> String {
    let mut s = String::new();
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
        let rows: Vec<_> = axle
            .ride_ratio
            .iter()
            .filter(|r| r.damper == kind)
            .collect();
        if rows.is_empty() {
            continue;
        }
        let formula = match kind {
            design::DamperKind::Corner => "zeta = C/(MR^2 Cc)",
            design::DamperKind::Heave => "zeta3 = C3/(MR3^2 Cc)",
        };
        s += &format!(
            "Ride damping ratio, {axle_name} {label} ({formula}, MR {}, Cc {} N*s/m)\n",
            fmt_num(mr, 3),
            fmt_num(axle.critical_damping_ns_per_m, 1)
        );
        let mut header = vec!["direction".to_owned(), "click".to_owned()];
        header.extend(
            axle.velocities_mm_s
                .iter()
                .map(|v| format!("{} mm/s", fmt_num(*v, 0))),
        );
        let mut t = Table::new(header, 1);
        // One pass to index the cells (a lookup per cell was quadratic in the table).
        let mut by_setpoint: BTreeMap<(Direction, u32), HashMap<u64, f64>> = BTreeMap::new();
        for r in &rows {
            by_setpoint
                .entry((r.direction, r.setpoint))
                .or_default()
                .entry(r.velocity_mm_s.to_bits())
                .or_insert(r.ratio);
        }
        for ((direction, setpoint), ratios) in &by_setpoint {
            let mut row = vec![direction.to_string(), setpoint.to_string()];
            row.extend(axle.velocities_mm_s.iter().map(|v| {
                ratios
                    .get(&v.to_bits())
                    .map_or("-".into(), |r| fmt_num(*r, 3))
            }));
            t.row(row);
        }
        s += &t.render(2);
        s += "\n";
    }
    s
}

/// Total-ride (corner x heave, per direction) and roll (compression x rebound) grids.
fn grid_tables(axle_name: &str, axle: &AxleDesign, only_velocity: Option<f64>) -> String {
    let mut s = String::new();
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
    for &v in &velocities {
        for direction in Direction::BOTH {
            let Some(cells) = total.get(&(direction, v.to_bits())) else {
                continue;
            };
            s += &format!(
                "Total ride ratio zeta + zeta3/2, {axle_name}, {direction}, {} mm/s (rows: corner click, columns: heave click)\n",
                fmt_num(v, 0)
            );
            s += &grid(cells, "corner\\heave");
            s += "\n";
        }
        let cells = roll.get(&v.to_bits()).map_or(&[][..], Vec::as_slice);
        s += &format!(
            "Roll damping ratio, {axle_name}, {} mm/s, roll MR {} (rows: compression click, columns: rebound click)\n",
            fmt_num(v, 0),
            fmt_num(axle.roll_motion_ratio, 3)
        );
        s += &grid(cells, "comp\\reb");
        s += "\n";
    }
    s
}

fn grid(cells: &[(u32, u32, f64)], corner_label: &str) -> String {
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
    let mut t = Table::new(header, 1);
    for &row in &rows {
        let mut line = vec![row.to_string()];
        line.extend(columns.iter().map(|&column| {
            by_pair
                .get(&(row, column))
                .map_or("-".into(), |r| fmt_num(*r, 3))
        }));
        t.row(line);
    }
    t.render(2)
}

/// A number with fixed decimals; NaN as `-`.
pub fn fmt_num(value: f64, digits: usize) -> String {
    if value.is_finite() {
        format!("{value:.digits$}")
    } else {
        "-".to_owned()
    }
}

fn join(items: impl Iterator<Item = String>) -> String {
    items.collect::<Vec<_>>().join(", ")
}
