//! `shocklog design`: the paper's procedure for the vehicle, as tables or JSON.

use super::{DesignArgs, Outcome};
use anyhow::Context as _;
use shocklog_output::terminal::{escape_json, Escaped};
pub use shocklog_report::table::fmt_num;
use shocklog_vehicle::design::{self, Design};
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
    let f = &result.axles.front;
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

    s += &shocklog_report::design_tables::render_text(&shocklog_report::design_tables::parts(
        result,
        only_velocity,
    ));
    s
}

fn join(items: impl Iterator<Item = String>) -> String {
    items.collect::<Vec<_>>().join(", ")
}
