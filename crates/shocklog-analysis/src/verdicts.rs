//! The verdicts: each headline figure against the vehicle's targets, in words, and only
//! from enough evidence. Every figure states what it rests on ([`Evidence`]: seconds,
//! samples, interval); a figure short of its kind's [`EvidenceRule`], or whose interval is
//! wider than the target band, gets `insufficient_data` instead of a verdict.
//! Thresholds: docs/analysis.md, "Verdicts and evidence".

use crate::conditions::ConditionKey;
use crate::identify::{FitStatus, RollIdentification};
use crate::suggest::{FigureDirection, FigureId, Mode};
use crate::summary::{
    ConditionEffective, RollBasis, RollGradient, RollGradientTarget, VerdictLine,
};
use serde::Serialize;
use shocklog_vehicle::design::RollStiffness;
use shocklog_vehicle::{PerAxle, Vehicle, Verdict};

/// What a figure rests on.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Evidence {
    /// Time the figure was computed over, s.
    pub seconds: f64,
    /// Samples it was computed from (on its own clock).
    pub samples: usize,
    /// Its interval (`[low, high]`, the figure's units) where one is computed.
    pub interval: Option<[f64; 2]>,
}

/// The least evidence a kind of figure needs for a verdict.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvidenceRule {
    /// Fewest seconds.
    pub min_seconds: f64,
    /// Fewest samples.
    pub min_samples: usize,
    /// Whether the figure must carry an interval (a figure of this kind without one,
    /// e.g. a bootstrap with too few blocks, gets no verdict).
    pub needs_interval: bool,
    /// Whether an interval wider than the band still gives a verdict when it lies wholly
    /// outside the band: the direction is then certain (an engineer acts on "over-damped"
    /// when even the interval's near end is over), only its amount is not.
    pub outside_band_suffices: bool,
}

/// Effective damping of a mode and direction: 5 s of its motion (ten bootstrap blocks
/// of half a second), 1000 samples, and an interval.
pub const EFFECTIVE_DAMPING: EvidenceRule = EvidenceRule {
    min_seconds: 5.0,
    min_samples: 1000,
    needs_interval: true,
    outside_band_suffices: true,
};
/// Roll identified from motion: 10 s of fitted data (a few slalom periods), 1000
/// slow-clock samples, and its 90 % interval no wider than the target band.
pub const IDENTIFIED_ROLL: EvidenceRule = EvidenceRule {
    min_seconds: 10.0,
    min_samples: 1000,
    needs_interval: true,
    outside_band_suffices: false,
};
/// Steady-cornering roll gradient: 2 s of steady apex, 200 slow-clock samples (issue 14
/// measured a "within target" from 33 samples, 0.4 s).
pub const ROLL_GRADIENT: EvidenceRule = EvidenceRule {
    min_seconds: 2.0,
    min_samples: 200,
    needs_interval: false,
    outside_band_suffices: false,
};

impl EvidenceRule {
    /// Why `evidence` is not enough for a verdict on a target band `[min, max]` (its
    /// units), or `None` when it is.
    pub fn shortfall(&self, evidence: &Evidence, band: Option<[f64; 2]>) -> Option<String> {
        let mut short = Vec::new();
        // A NaN duration is never enough.
        if evidence.seconds.is_nan() || evidence.seconds < self.min_seconds {
            short.push(format!(
                "{:.1} s of data, {:.0} s needed",
                evidence.seconds, self.min_seconds
            ));
        }
        if evidence.samples < self.min_samples {
            short.push(format!(
                "{} samples, {} needed",
                evidence.samples, self.min_samples
            ));
        }
        match (evidence.interval, band) {
            (Some([low, high]), Some([min, max]))
                if (high - low).is_nan()
                    || (high - low > max - min
                        && !(self.outside_band_suffices && (low > max || high < min))) =>
            {
                short.push(format!(
                    "interval {low:.2}-{high:.2} is wider than the target band ({:.2})",
                    max - min
                ))
            }
            (None, _) if self.needs_interval => short.push("no interval".to_owned()),
            _ => {}
        }
        (!short.is_empty()).then(|| short.join(", "))
    }
}

/// The verdict on one effective-damping figure of any condition (a mode and direction
/// of an axle): `insufficient_data` short of [`EFFECTIVE_DAMPING`]'s evidence (`rate_hz`
/// the analysis clock's, on which `value.samples` count), else where its zeta lies
/// against `band` (`[min, max]`). The headline verdicts of `all` are the same rule.
pub fn effective_verdict(
    value: &crate::effective::Equivalent,
    interval: Option<[f64; 2]>,
    rate_hz: f64,
    band: [f64; 2],
) -> Verdict {
    let evidence = Evidence {
        seconds: value.samples as f64 / rate_hz,
        samples: value.samples,
        interval,
    };
    if EFFECTIVE_DAMPING.shortfall(&evidence, Some(band)).is_some() {
        Verdict::InsufficientData
    } else if !value.zeta.is_finite() {
        Verdict::Unknown
    } else if value.zeta < band[0] {
        Verdict::Below
    } else if value.zeta > band[1] {
        Verdict::Above
    } else {
        Verdict::Inside
    }
}

fn verdict_line(
    vehicle: &Vehicle,
    figure: String,
    value: f64,
    rule: &EvidenceRule,
    evidence: Evidence,
) -> VerdictLine {
    let t = &vehicle.targets;
    let band = [t.damping_ratio_min, t.damping_ratio_max];
    let target = format!("{:.2}-{:.2}", t.damping_ratio_min, t.damping_ratio_max);
    if let Some(short) = rule.shortfall(&evidence, Some(band)) {
        return insufficient(figure, value, target, short, evidence);
    }
    let verdict = t.verdict(value);
    let by = t.distance(value);
    let words = match verdict {
        Verdict::Inside => "on target".to_owned(),
        Verdict::Above => format!("over-damped by {by:.2}"),
        Verdict::Below => format!("under-damped by {by:.2}"),
        Verdict::Unknown | Verdict::InsufficientData => "could not be computed".to_owned(),
    };
    VerdictLine {
        text: format!("{figure} {value:.2}, target {target}: {words}"),
        figure,
        value,
        target,
        verdict,
        by,
        evidence,
    }
}

/// The line of a figure with too little behind it.
fn insufficient(
    figure: String,
    value: f64,
    target: String,
    short: String,
    evidence: Evidence,
) -> VerdictLine {
    VerdictLine {
        text: format!(
            "{figure} {value:.2}, target {target}: insufficient data ({short}); no verdict"
        ),
        figure,
        value,
        target,
        verdict: Verdict::InsufficientData,
        by: 0.0,
        evidence,
    }
}

/// One axle's damping figure of `all`: which it is, its name, zeta and evidence.
pub(crate) struct DampingFigure {
    pub(crate) id: FigureId,
    name: String,
    zeta: f64,
    evidence: Evidence,
}

/// Whether an axle's roll damping is two figures: compression and rebound intervals
/// that do not overlap (the car makes them differ beyond what the session can tell).
/// Otherwise one roll figure, both directions together: in roll one side's damper is in
/// compression while the other's is in rebound, so the two directions carry the same
/// forces on a symmetric car.
pub(crate) fn roll_split(modes: &crate::summary::ModeEffective) -> bool {
    match (
        modes.intervals.roll.compression,
        modes.intervals.roll.rebound,
    ) {
        (Some([cl, ch]), Some([rl, rh])) => ch < rl || rh < cl,
        _ => false,
    }
}

/// Per axle, the damping figures of `all` in the click search's order: ride
/// compression, ride rebound, then roll (one figure, or compression and rebound where
/// [`roll_split`]); figures not computed are left out.
pub(crate) fn damping_figures(
    effective: &[ConditionEffective],
    rate_hz: f64,
) -> PerAxle<Vec<DampingFigure>> {
    use FigureDirection::{Both, Compression, Rebound};
    let all = effective.iter().find(|e| e.condition == ConditionKey::All);
    PerAxle::from_fn(|axle_id| {
        let Some(modes) = all.map(|all| &all.axles[axle_id]) else {
            return Vec::new();
        };
        let axle = axle_id.as_str();
        let figure = |mode: Mode, direction: FigureDirection, value: Option<_>, interval| {
            value.map(|value: crate::effective::Equivalent| {
                let id = FigureId { mode, direction };
                DampingFigure {
                    id,
                    name: match direction {
                        Both => format!("{axle} {mode} damping"),
                        d => format!("{axle} {mode} damping, {}", d.as_str()),
                    },
                    zeta: value.zeta,
                    evidence: Evidence {
                        seconds: value.samples as f64 / rate_hz,
                        samples: value.samples,
                        interval,
                    },
                }
            })
        };
        let (heave, roll) = (&modes.intervals.heave, &modes.intervals.roll);
        let mut out = vec![
            figure(
                Mode::Ride,
                Compression,
                modes.heave.compression,
                heave.compression,
            ),
            figure(Mode::Ride, Rebound, modes.heave.rebound, heave.rebound),
        ];
        if roll_split(modes) {
            out.push(figure(
                Mode::Roll,
                Compression,
                modes.roll.compression,
                roll.compression,
            ));
            out.push(figure(
                Mode::Roll,
                Rebound,
                modes.roll.rebound,
                roll.rebound,
            ));
        } else {
            out.push(figure(Mode::Roll, Both, modes.roll.both, roll.both));
        }
        out.into_iter().flatten().collect()
    })
}

/// Per axle, the damping figures (see [`damping_figures`]) that rest on the evidence a
/// verdict needs: a figure with insufficient data is not off the band, and is predicted
/// by the click search but not aimed at.
pub(crate) fn damping_evidenced(
    vehicle: &Vehicle,
    effective: &[ConditionEffective],
    rate_hz: f64,
) -> PerAxle<Vec<FigureId>> {
    let t = &vehicle.targets;
    let band = [t.damping_ratio_min, t.damping_ratio_max];
    let figures = damping_figures(effective, rate_hz);
    PerAxle::from_fn(|id| {
        figures[id]
            .iter()
            .filter(|f| {
                EFFECTIVE_DAMPING
                    .shortfall(&f.evidence, Some(band))
                    .is_none()
            })
            .map(|f| f.id)
            .collect()
    })
}

pub(crate) fn verdicts(
    vehicle: &Vehicle,
    effective: &[ConditionEffective],
    identification: &PerAxle<RollIdentification>,
    roll_gradient: &PerAxle<Option<RollGradient>>,
    rate_hz: f64,
    slow_rate_hz: f64,
) -> Vec<VerdictLine> {
    let mut lines = Vec::new();
    if !effective.iter().any(|e| e.condition == ConditionKey::All) {
        return lines;
    }
    for (_, figures) in damping_figures(effective, rate_hz).iter() {
        for f in figures {
            lines.push(verdict_line(
                vehicle,
                f.name.clone(),
                f.zeta,
                &EFFECTIVE_DAMPING,
                f.evidence,
            ));
        }
    }
    for (axle, fit) in identification.iter() {
        let axle = axle.as_str();
        // The interval is the identification's 90 % one: wider than the target band,
        // or none, and the line says insufficient data instead of a verdict.
        if let Some(zeta) = fit.zeta.filter(|_| fit.status == FitStatus::Identified) {
            let evidence = Evidence {
                seconds: fit.duration_s,
                samples: (fit.duration_s * slow_rate_hz).round() as usize,
                interval: fit.interval,
            };
            lines.push(verdict_line(
                vehicle,
                format!("{axle} roll damping identified from motion"),
                zeta,
                &IDENTIFIED_ROLL,
                evidence,
            ));
        }
    }
    for (axle, gradient) in roll_gradient.iter() {
        let axle = axle.as_str();
        if let Some(g) = gradient {
            lines.push(gradient_line(axle, g, slow_rate_hz));
        }
    }
    lines
}

/// An axle's roll-gradient target on the pots' basis: the whole-car target times the
/// suspension's share of the roll (the design's tyre and tyre-free roll stiffness in
/// series, damping.md "Roll stiffness").
pub(crate) fn suspension_roll_target(
    vehicle: &Vehicle,
    roll_stiffness: &RollStiffness,
) -> RollGradientTarget {
    let whole_car = vehicle.targets.roll_gradient_deg_per_g;
    let share = roll_stiffness.suspension_share_of_roll();
    RollGradientTarget {
        deg_per_g: whole_car * share,
        basis: RollBasis::SuspensionOnly,
        whole_car_deg_per_g: whole_car,
        tyres_deg_per_g: whole_car * (1.0 - share),
        suspension_share: share,
    }
}

/// The suspension roll gradient against its one-sided suspension-only target (the pots
/// do not see the tyres' deflection, so neither does the target).
fn gradient_line(axle: &str, g: &RollGradient, slow_rate_hz: f64) -> VerdictLine {
    let t = &g.target;
    let target = t.deg_per_g;
    let figure = format!("{axle} suspension roll gradient");
    let target_words = format!("<= {target:.2} deg/g (suspension only)");
    let evidence = Evidence {
        seconds: g.samples as f64 / slow_rate_hz,
        samples: g.samples,
        interval: None,
    };
    if let Some(short) = ROLL_GRADIENT.shortfall(&evidence, None) {
        return insufficient(figure, g.deg_per_g, target_words, short, evidence);
    }
    // The tyres alone roll more than the whole-car target allows (the tyre-free
    // stiffness it needs is negative): no suspension-only target exists.
    if !(t.suspension_share > 0.0 && t.suspension_share <= 1.0 && target.is_finite()) {
        return VerdictLine {
            text: format!(
                "{figure} {:.2} deg/g: no suspension-only target: the tyres alone roll \
                 more than the {:.2} deg/g whole-car target allows (suspension share \
                 {:.2}); no verdict",
                g.deg_per_g, t.whole_car_deg_per_g, t.suspension_share
            ),
            figure,
            value: g.deg_per_g,
            target: format!(
                "<= {:.2} deg/g (whole car, unreachable)",
                t.whole_car_deg_per_g
            ),
            verdict: Verdict::Unknown,
            by: 0.0,
            evidence,
        };
    }
    let (verdict, by) = if g.deg_per_g > target {
        (Verdict::Above, g.deg_per_g - target)
    } else {
        (Verdict::Inside, 0.0)
    };
    VerdictLine {
        text: format!(
            "{figure} {:.2} deg/g {} {target:.2} deg/g suspension-only target \
             ({:.2} deg/g whole car, tyres {:.2}): {}",
            g.deg_per_g,
            if by > 0.0 { ">" } else { "<=" },
            t.whole_car_deg_per_g,
            t.tyres_deg_per_g,
            if by > 0.0 {
                format!("too soft in roll by {by:.2} deg/g")
            } else {
                "within target".to_owned()
            }
        ),
        figure,
        value: g.deg_per_g,
        target: target_words,
        verdict,
        by,
        evidence,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn evidence(seconds: f64, samples: usize, interval: Option<[f64; 2]>) -> Evidence {
        Evidence {
            seconds,
            samples,
            interval,
        }
    }

    #[test]
    fn an_unreachable_suspension_target_gives_no_verdict() {
        // A share of -0.38 (the tyres roll more than the whole-car target allows): the
        // target would be negative and every session "too soft".
        let g = RollGradient {
            deg_per_g: 0.37,
            samples: 1000,
            source: "apex (steady cornering)",
            target: RollGradientTarget {
                deg_per_g: 0.2 * -0.38,
                basis: RollBasis::SuspensionOnly,
                whole_car_deg_per_g: 0.2,
                tyres_deg_per_g: 0.2 * 1.38,
                suspension_share: -0.38,
            },
            whole_car_deg_per_g: 0.37 / -0.38,
        };
        let line = gradient_line("front", &g, 200.0);
        assert_eq!(line.verdict, Verdict::Unknown, "{}", line.text);
        assert!(
            line.text.contains("no suspension-only target"),
            "{}",
            line.text
        );
    }

    #[test]
    fn thin_evidence_is_named_and_enough_passes() {
        let band = Some([0.55, 0.75]);
        let ok = evidence(30.0, 15_000, Some([0.60, 0.70]));
        assert_eq!(EFFECTIVE_DAMPING.shortfall(&ok, band), None);
        let short = EFFECTIVE_DAMPING
            .shortfall(&evidence(0.4, 33, Some([0.2, 0.9])), band)
            .unwrap();
        assert!(
            short.contains("0.4 s of data")
                && short.contains("33 samples")
                && short.contains("wider than the target band"),
            "{short}"
        );
        assert!(EFFECTIVE_DAMPING
            .shortfall(&evidence(30.0, 15_000, None), band)
            .unwrap()
            .contains("no interval"));
        // The roll gradient of issue 14: 33 apex samples, 0.4 s.
        assert!(ROLL_GRADIENT
            .shortfall(&evidence(0.4, 33, None), None)
            .is_some());
        assert_eq!(
            ROLL_GRADIENT.shortfall(&evidence(3.0, 600, None), None),
            None
        );
        // Wider than the band but wholly above it: the direction is certain for effective
        // damping (the paper's no-heave roll, 1.90-1.96 against 0.65-0.70), not for the
        // identified roll, whose rule is the literal one.
        let above = evidence(60.0, 30_000, Some([1.90, 1.96]));
        let paper = Some([0.65, 0.70]);
        assert_eq!(EFFECTIVE_DAMPING.shortfall(&above, paper), None);
        assert!(IDENTIFIED_ROLL.shortfall(&above, paper).is_some());
        // Wider than the band and reaching into it: no verdict.
        assert!(EFFECTIVE_DAMPING
            .shortfall(&evidence(60.0, 30_000, Some([0.68, 0.77])), paper)
            .is_some());
        // A NaN duration is never enough.
        assert!(IDENTIFIED_ROLL
            .shortfall(&evidence(f64::NAN, 5000, None), None)
            .is_some());
    }

    #[test]
    fn the_roll_gradient_is_compared_with_a_suspension_only_target() {
        // fs2019-car.md, front: tyre-free roll stiffness 804.14 N*m/deg in series with
        // tyres 1230.83 N*m/deg. The suspension takes 1230.83 / 2034.97 = 0.60484 of the
        // roll: of the whole-car 0.70 deg/g, 0.42339 suspension and 0.27661 tyres. Rear:
        // tyres (pi/180) 90270 N/m 1.22^2 / 2 = 1172.49, tyre-free 693.2:
        // 0.7 * 1172.49 / 1865.69 = 0.43992.
        let vehicle = shocklog_vehicle::default_vehicle().unwrap();
        let design = shocklog_vehicle::design::design(&vehicle);
        let front = suspension_roll_target(&vehicle, &design.axles.front.roll_stiffness);
        let rear = suspension_roll_target(&vehicle, &design.axles.rear.roll_stiffness);
        let close = |got: f64, want: f64| ((got - want) / want).abs() < 1e-3;
        assert!(close(front.deg_per_g, 0.42339), "{front:?}");
        assert!(close(front.tyres_deg_per_g, 0.27661), "{front:?}");
        assert!(close(front.suspension_share, 0.60484), "{front:?}");
        assert_eq!(front.whole_car_deg_per_g, 0.7);
        assert_eq!(front.basis, RollBasis::SuspensionOnly);
        assert!(close(rear.deg_per_g, 0.43992), "{rear:?}");
        let gradient = |deg_per_g: f64| RollGradient {
            deg_per_g,
            samples: 600,
            source: "apex (steady cornering)",
            target: front,
            whole_car_deg_per_g: deg_per_g / front.suspension_share,
        };
        // 600 samples at 200 Hz: 3 s, enough for a verdict.
        let line = gradient_line("front", &gradient(0.37), 200.0);
        assert_eq!(
            line.text,
            "front suspension roll gradient 0.37 deg/g <= 0.42 deg/g suspension-only target \
             (0.70 deg/g whole car, tyres 0.28): within target"
        );
        assert_eq!(line.target, "<= 0.42 deg/g (suspension only)");
        assert_eq!(line.verdict, Verdict::Inside);
        // 0.50 deg/g passed the whole-car 0.70 before; on one basis it is 0.0766 over.
        let line = gradient_line("front", &gradient(0.50), 200.0);
        assert_eq!(line.verdict, Verdict::Above);
        assert!((line.by - (0.50 - 0.42339)).abs() < 5e-4, "{}", line.by);
        assert_eq!(
            line.text,
            "front suspension roll gradient 0.50 deg/g > 0.42 deg/g suspension-only target \
             (0.70 deg/g whole car, tyres 0.28): too soft in roll by 0.08 deg/g"
        );
        // Whole car: 0.37 / 0.60484 = 0.6117 deg/g.
        assert!(close(gradient(0.37).whole_car_deg_per_g, 0.6117));
    }
}
