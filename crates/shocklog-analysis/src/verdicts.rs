//! The verdicts: each headline figure against the vehicle's targets, in words.

use crate::conditions::ConditionKey;
use crate::identify::{FitStatus, RollIdentification};
use crate::summary::{ConditionEffective, RollGradient, VerdictLine};
use shocklog_vehicle::{PerAxle, Vehicle, Verdict};

fn verdict_line(vehicle: &Vehicle, figure: String, value: f64) -> VerdictLine {
    let t = &vehicle.targets;
    let verdict = t.verdict(value);
    let by = t.distance(value);
    let words = match verdict {
        Verdict::Inside => "on target".to_owned(),
        Verdict::Above => format!("over-damped by {by:.2}"),
        Verdict::Below => format!("under-damped by {by:.2}"),
        Verdict::Unknown => "could not be computed".to_owned(),
    };
    VerdictLine {
        text: format!(
            "{figure} {value:.2}, target {:.2}-{:.2}: {words}",
            t.damping_ratio_min, t.damping_ratio_max
        ),
        figure,
        value,
        target: format!("{:.2}-{:.2}", t.damping_ratio_min, t.damping_ratio_max),
        verdict,
        by,
    }
}

pub(crate) fn verdicts(
    vehicle: &Vehicle,
    effective: &[ConditionEffective],
    identification: &PerAxle<RollIdentification>,
    roll_gradient: &PerAxle<Option<RollGradient>>,
) -> Vec<VerdictLine> {
    let mut lines = Vec::new();
    let Some(all) = effective.iter().find(|e| e.condition == ConditionKey::All) else {
        return lines;
    };
    for (axle, modes) in all.axles.iter() {
        let axle = axle.as_str();
        for (mode, by_direction) in [("ride (heave)", &modes.heave), ("roll", &modes.roll)] {
            for (direction, value) in [
                ("compression", by_direction.compression),
                ("rebound", by_direction.rebound),
            ] {
                if let Some(value) = value {
                    lines.push(verdict_line(
                        vehicle,
                        format!("{axle} {mode} damping, {direction}"),
                        value.zeta,
                    ));
                }
            }
        }
    }
    for (axle, fit) in identification.iter() {
        let axle = axle.as_str();
        // No verdict from a figure whose 90 % interval is wider than the target band.
        let band = vehicle.targets.damping_ratio_max - vehicle.targets.damping_ratio_min;
        let narrow = fit.interval.is_some_and(|[lo, hi]| hi - lo <= band);
        if let Some(zeta) = fit
            .zeta
            .filter(|_| fit.status == FitStatus::Identified && narrow)
        {
            lines.push(verdict_line(
                vehicle,
                format!("{axle} roll damping identified from motion"),
                zeta,
            ));
        }
    }
    for (axle, gradient) in roll_gradient.iter() {
        let axle = axle.as_str();
        if let Some(g) = gradient {
            let target = vehicle.targets.roll_gradient_deg_per_g;
            let (verdict, by) = if g.deg_per_g > target {
                (Verdict::Above, g.deg_per_g - target)
            } else {
                (Verdict::Inside, 0.0)
            };
            lines.push(VerdictLine {
                figure: format!("{axle} suspension roll gradient"),
                value: g.deg_per_g,
                target: format!("<= {target:.2} deg/g"),
                verdict,
                by,
                text: format!(
                    "{axle} suspension roll gradient {:.2} deg/g, target {target:.2} deg/g: {}",
                    g.deg_per_g,
                    if by > 0.0 {
                        format!("too soft in roll by {by:.2} deg/g")
                    } else {
                        "within target".to_owned()
                    }
                ),
            });
        }
    }
    lines
}
