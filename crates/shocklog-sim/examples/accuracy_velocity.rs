//! Damper velocity from the pots against the simulator's truth (issue 14, items 1 and
//! 5): for pot rates 77 Hz to 2 kHz and pot noise 0 to 0.02 mm rms, the bias of the rms,
//! the 95th percentile of |v|, the share above 50 mm/s and above 100 mm/s (the default
//! knee: the damper's highest tabulated velocity), and the share of the true damper
//! velocity variance the log misses (`1 - rms^2 / rms_true^2`), per corner, for the
//! default filter (chosen from the pot rate) and for the old default (Savitzky-Golay
//! order 2 over 25 ms). The tables in docs/analysis.md ("Damper velocity") are its
//! output. The truth is `damper_velocity.all` (standing left out), so the standstill the
//! session starts with is left out of the measured velocities too.
//!
//! `cargo run -p shocklog-sim --example accuracy_velocity [-- --duration S --seed N --road track|smooth|rough --rates 77,100,150]`

use shocklog_analysis::signals::{self, VelocityFilter};
use shocklog_analysis::Settings;
use shocklog_sim::{simulate, RoadSettings, ScenarioKind, SimSettings};
use shocklog_vehicle::{default_vehicle, CornerId};

/// The filters compared: the default and the old default.
const FILTERS: [(&str, VelocityFilter); 2] = [
    ("default", VelocityFilter::FromPotRate),
    (
        "SG2 25 ms",
        VelocityFilter::Configured {
            window_ms: 25.0,
            order: 2,
        },
    ),
];

/// Relative error of `got` against `want`, percent.
fn bias(got: f64, want: f64) -> f64 {
    100.0 * (got / want - 1.0)
}

/// rms, p95 of |v|, percent above 50 mm/s and above 100 mm/s of the finite velocities.
fn stats(v: &[f64]) -> (f64, f64, f64, f64) {
    let mut speeds: Vec<f64> = v
        .iter()
        .filter(|x| x.is_finite())
        .map(|x| x.abs())
        .collect();
    let n = speeds.len().max(1) as f64;
    let rms = (speeds.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
    let above = 100.0 * speeds.iter().filter(|&&x| x > 50.0).count() as f64 / n;
    let above_100 = 100.0 * speeds.iter().filter(|&&x| x > 100.0).count() as f64 / n;
    speeds.sort_by(f64::total_cmp);
    let p95 = speeds
        .get(((0.95 * n).ceil() as usize).saturating_sub(1))
        .copied()
        .unwrap_or(f64::NAN);
    (rms, p95, above, above_100)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut duration_s = 120.0;
    let mut seed = 1;
    let mut road = RoadSettings::TRACK;
    let mut rates = vec![200.0, 500.0, 1000.0, 2000.0];
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let value = args.next().ok_or("a value after each flag")?;
        match arg.as_str() {
            "--duration" => duration_s = value.parse()?,
            "--seed" => seed = value.parse()?,
            "--rates" => rates = value.split(',').map(str::parse).collect::<Result<_, _>>()?,
            "--road" => {
                road = match value.as_str() {
                    "track" => RoadSettings::TRACK,
                    "smooth" => RoadSettings::SMOOTH_TRACK,
                    "rough" => RoadSettings::ROUGH_TRACK,
                    _ => {
                        return Err(
                            format!("--road {value}: expected track, smooth or rough").into()
                        )
                    }
                }
            }
            _ => return Err(format!("unknown flag `{arg}`").into()),
        }
    }
    let vehicle = default_vehicle()?;
    println!(
        "autocross, {duration_s} s, seed {seed}: bias against the true damper velocity, percent \
         (worst corner by magnitude; per corner FL FR RL RR in brackets)"
    );
    println!(
        "{:>6} {:>9} {:>10} {:>6} {:>6} {:>9} {:>8} {:>8} {:>8} {:>8} {:>9}  per-corner rms / share bias",
        "rate", "noise_mm", "filter", "win", "-3dB", "floor", "rms", "p95", ">50", ">100", "var_lost"
    );
    for &rate in &rates {
        for noise in [0.0, 0.005, 0.01, 0.02] {
            let mut settings = SimSettings::new(ScenarioKind::Autocross);
            settings.duration_s = duration_s;
            settings.seed = seed;
            settings.pot_rate_hz = rate;
            settings.pot_noise_mm_rms = noise;
            settings.road = road;
            let session = simulate(&vehicle, &settings)?;
            let truth = &session.truth.damper_velocity["all"];
            let mut log = Vec::new();
            shocklog_sim::write_candump(&session.frames, &mut log)?;
            let dbc = shocklog_ingest::dbc::Dbc::from_bytes(session.dbc.as_bytes(), "sim.dbc")?;
            for (name, filter) in FILTERS {
                let ingest = shocklog_ingest::read_from(
                    log.as_slice(),
                    shocklog_ingest::LogFormat::CandumpLog,
                    &shocklog_ingest::ReadOptions {
                        dbc: Some(&dbc),
                        ..Default::default()
                    },
                    None,
                )?;
                let mut analysis = Settings::for_vehicle(&session.vehicle);
                analysis.velocity_filter = filter;
                let built = signals::build(ingest.table, &session.vehicle, &analysis)?;
                let ch = &built.channels;
                // The truth's `all` leaves out the standstill the session starts with.
                let standing_s: f64 = session
                    .truth
                    .segments
                    .iter()
                    .filter(|s| s.condition == shocklog_analysis::Condition::Standing)
                    .map(|s| s.end_s - s.start_s)
                    .sum();
                let skip = ((standing_s * ch.rate_hz).round() as usize).min(ch.len);
                let mut worst = [0.0f64; 5];
                let mut per_corner = Vec::new();
                for corner in CornerId::ALL {
                    let (rms, p95, above, above_100) =
                        stats(&ch.corners[corner].damper_velocity_mm_s[skip..]);
                    let t = &truth.corners[corner];
                    let b = [
                        bias(rms, t.rms_mm_s),
                        bias(p95, t.p95_abs_mm_s),
                        bias(above, t.percent_above_50_mm_s),
                        bias(above_100, t.percent_above_100_mm_s),
                        100.0 * (1.0 - (rms / t.rms_mm_s).powi(2)),
                    ];
                    for (w, b) in worst.iter_mut().zip(b) {
                        if b.abs() > w.abs() {
                            *w = b;
                        }
                    }
                    per_corner.push(format!("{:+.1}/{:+.1}", b[0], b[2]));
                }
                let f = &ch.filter;
                println!(
                    "{rate:>6.0} {noise:>9.3} {name:>10} {:>6} {:>6.0} {:>9.2} {:>+8.2} {:>+8.2} {:>+8.2} {:>+8.2} {:>9.1}  [{}]",
                    format!("{}/{:.0}ms", f.window_samples, f.window_ms),
                    f.cutoff_hz,
                    noise * f.noise_gain_mm_s_per_mm,
                    worst[0],
                    worst[1],
                    worst[2],
                    worst[3],
                    worst[4],
                    per_corner.join(" ")
                );
            }
        }
    }
    let mut settings = SimSettings::new(ScenarioKind::Autocross);
    settings.duration_s = duration_s;
    settings.seed = seed;
    settings.road = road;
    let session = simulate(&vehicle, &settings)?;
    let t = &session.truth.damper_velocity["all"];
    println!(
        "truth at 500 Hz: rms {} mm/s; above 50 mm/s {} %; above 100 mm/s {} %",
        CornerId::ALL
            .map(|c| format!("{}={:.1}", c.as_str(), t.corners[c].rms_mm_s))
            .join(" "),
        CornerId::ALL
            .map(|c| format!("{}={:.2}", c.as_str(), t.corners[c].percent_above_50_mm_s))
            .join(" "),
        CornerId::ALL
            .map(|c| format!("{}={:.2}", c.as_str(), t.corners[c].percent_above_100_mm_s))
            .join(" ")
    );
    Ok(())
}
