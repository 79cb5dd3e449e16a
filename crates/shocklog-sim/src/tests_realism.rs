//! The simulator as hard as a real car (issue 14 item 6): kerbs in the road, tyres that
//! lift off, and damper velocity distributions like a real Formula Student car's.

use super::car::axle_model;
use super::model::{Loads, State};
use super::rng::{Rng, Stream};
use super::road::{Kerb, KerbSettings, KerbSide, Road, RoadSettings};
use super::timing::INTEGRATION_RATE_HZ;
use super::*;
use shocklog_vehicle::{default_vehicle, design, AxleId};

/// A road of kerbs only (no roughness).
fn kerbs_only(per_km: f64) -> RoadSettings {
    RoadSettings {
        kerbs: KerbSettings {
            per_km,
            ..RoadSettings::TRACK.kerbs
        },
        ..RoadSettings::FLAT
    }
}

#[test]
fn kerbs_are_placed_as_configured_and_the_profile_has_them_on_their_side() {
    let settings = kerbs_only(8.0);
    let road = Road::generate(-3.0, 100_000.0, settings, &mut Rng::new(3, Stream::Road));
    // Poisson: 8 per km over 100 km (less the first 15 m), sd about 28.
    let n = road.kerbs.len() as f64;
    assert!((n - 800.0).abs() < 120.0, "{n} kerbs");
    let two_sided = road
        .kerbs
        .iter()
        .filter(|k| k.side == KerbSide::Both)
        .count() as f64;
    assert!(
        (two_sided / n - 1.0 / 3.0).abs() < 0.06,
        "{two_sided} of {n}"
    );
    let left = road
        .kerbs
        .iter()
        .filter(|k| k.side == KerbSide::Left)
        .count() as f64;
    assert!((left / (n - two_sided) - 0.5).abs() < 0.07, "{left}");
    assert!(road.kerbs[0].start_m >= 15.0);
    for pair in road.kerbs.windows(2) {
        assert!(
            pair[1].start_m >= pair[0].start_m + pair[0].length_m,
            "{pair:?}"
        );
    }
    for (i, kerb) in road.kerbs.iter().enumerate().skip(1).take(300) {
        let (previous, next) = (&road.kerbs[i - 1], &road.kerbs[i + 1]);
        if previous.start_m + previous.length_m > kerb.start_m - 0.3
            || next.start_m < kerb.start_m + kerb.length_m + 0.3
        {
            continue; // Too close to a neighbour to see the road beside it.
        }
        assert!((0.015..=0.040).contains(&kerb.height_m), "{kerb:?}");
        assert!((0.3..=1.5).contains(&kerb.length_m), "{kerb:?}");
        // Top: the kerb's height (the 0.1 m contact patch, a trailing average, rounds a
        // 0.3 m bump's crest by 8 %), on its side only; nothing 0.2 m before or after it.
        let (l, r) = (0..=(kerb.length_m / 0.01) as usize + 10)
            .map(|i| road.heights_m(kerb.start_m + i as f64 * 0.01))
            .fold((0.0, 0.0), |(l, r), (a, b)| {
                (f64::max(l, a), f64::max(r, b))
            });
        let (on, off) = match kerb.side {
            KerbSide::Left => (vec![l], vec![r]),
            KerbSide::Right => (vec![r], vec![l]),
            KerbSide::Both => (vec![l, r], vec![]),
        };
        for h in on {
            assert!(h <= kerb.height_m * 1.0001, "{h} on {kerb:?}");
            assert!(h >= kerb.height_m * 0.9, "{h} on {kerb:?}");
        }
        for h in off {
            assert!(h.abs() < 1e-9, "{h} beside {kerb:?}");
        }
        for x in [kerb.start_m - 0.2, kerb.start_m + kerb.length_m + 0.2] {
            let (l, r) = road.heights_m(x);
            assert!(
                l.abs() < 1e-9 && r.abs() < 1e-9,
                "{x}: {l} {r} near {kerb:?}"
            );
        }
    }
}

#[test]
fn a_kerb_has_no_step_and_ramps_of_the_stated_length() {
    for (length_m, ramp_m) in [(0.3, 0.15), (0.8, 0.32), (1.5, 0.5)] {
        let kerb = Kerb {
            start_m: 0.0,
            length_m,
            height_m: 0.04,
            side: KerbSide::Both,
        };
        // Steepest slope of a half-cosine ramp: pi h / (2 ramp).
        let want = std::f64::consts::PI * 0.04 / (2.0 * ramp_m);
        let dx = 1e-4;
        let slope = (0..(length_m / dx) as usize)
            .map(|i| {
                let x = i as f64 * dx;
                (kerb.height_at(x + dx) - kerb.height_at(x)).abs() / dx
            })
            .fold(0.0, f64::max);
        assert!(
            (slope / want - 1.0).abs() < 0.01,
            "{length_m}: {slope} vs {want}"
        );
        assert_eq!(kerb.height_at(-1e-9), 0.0);
        assert!(kerb.height_at(1e-6) < 1e-6);
        assert!((kerb.height_at(0.5 * length_m) - 0.04).abs() < 1e-12);
        assert!((kerb.height_at(ramp_m) - 0.04).abs() < 1e-12);
    }
}

#[test]
fn kerbs_do_not_change_the_roughness_of_a_seed() {
    let with = Road::generate(
        -3.0,
        2000.0,
        RoadSettings::TRACK,
        &mut Rng::new(9, Stream::Road),
    );
    let without = Road::generate(
        -3.0,
        2000.0,
        RoadSettings {
            kerbs: KerbSettings::NONE,
            ..RoadSettings::TRACK
        },
        &mut Rng::new(9, Stream::Road),
    );
    assert!(!with.kerbs.is_empty() && without.kerbs.is_empty());
    // Away from the kerbs the two profiles are the same.
    let near_a_kerb = |x: f64| {
        with.kerbs
            .iter()
            .any(|k| x > k.start_m - 0.2 && x < k.start_m + k.length_m + 0.2)
    };
    let mut compared = 0;
    for i in 0..100_000 {
        let x = i as f64 * 0.02;
        if near_a_kerb(x) {
            continue;
        }
        // Equal to a nanometre: the contact patch's running sum carries the rounding of
        // a kerb's large values past it.
        let (w, o) = (with.heights_m(x), without.heights_m(x));
        assert!(
            (w.0 - o.0).abs() < 1e-9 && (w.1 - o.1).abs() < 1e-9,
            "{x}: {w:?} {o:?}"
        );
        compared += 1;
    }
    assert!(compared > 95_000);
}

/// The front axle driven over one left kerb (0.5 m long) at `speed_m_s`: every step's
/// state and loads, at the simulator's integration rate.
fn over_a_kerb(height_m: f64, speed_m_s: f64) -> (model::AxleModel, Vec<(State, Loads)>) {
    over_a_kerb_at(height_m, 0.5, speed_m_s, INTEGRATION_RATE_HZ)
}

/// The same over a kerb of `length_m`, integrated at `rate_hz`.
fn over_a_kerb_at(
    height_m: f64,
    length_m: f64,
    speed_m_s: f64,
    rate_hz: f64,
) -> (model::AxleModel, Vec<(State, Loads)>) {
    let car = default_vehicle().unwrap();
    let axle = axle_model(&car, AxleId::Front, &design::design(&car)).unwrap();
    let kerb = Kerb {
        start_m: 2.0,
        length_m,
        height_m,
        side: KerbSide::Left,
    };
    let loads = |t: f64| Loads {
        road_left_m: kerb.height_at(speed_m_s * t - kerb.start_m),
        ..Loads::default()
    };
    let dt = 1.0 / rate_hz;
    let mut x: State = [0.0; 8];
    let mut out = Vec::new();
    for k in 0..(1.5 * rate_hz) as usize {
        let t = k as f64 * dt;
        out.push((x, loads(t)));
        let l = [loads(t), loads(t + 0.5 * dt), loads(t + dt)];
        axle.rk4_step(&mut x, dt, [&l[0], &l[1], &l[2]]);
    }
    (axle, out)
}

#[test]
fn a_tyre_over_a_kerb_lifts_off_and_lands_without_pulling() {
    let (axle, run) = over_a_kerb(0.035, 20.0);
    let static_load = axle.static_tyre_load_n;
    let (mut airborne, mut peak_velocity) = (0, 0.0_f64);
    for (x, loads) in &run {
        let tyre = axle.tyre_forces_n(x, loads);
        // Never a pull: the total load (static + change) is never below zero.
        assert!(tyre[0] >= -static_load - 1e-9, "{tyre:?}");
        let linear = axle.tyre_rate_n_per_m * (loads.road_left_m - x[2]);
        if linear < -static_load {
            airborne += 1;
            assert_eq!(tyre[0], -static_load);
        } else {
            assert_eq!(tyre[0], linear);
        }
        peak_velocity = peak_velocity.max(axle.suspension(x).damper_velocity_m_s[0].abs());
    }
    // 35 mm at 20 m/s throws the wheel: airborne for a few ms at least, and a strike
    // far into the damper's high-speed range.
    assert!(airborne >= 10, "{airborne} steps off the road");
    assert!(peak_velocity > 0.15, "{peak_velocity} m/s");
    // Landed and settled again.
    let (last, _) = run.last().unwrap();
    assert!(last.iter().all(|v| v.abs() < 1e-3), "{last:?}");
    // A low kerb driven slowly keeps the tyre on the road: the model is linear there.
    let (axle, run) = over_a_kerb(0.015, 3.0);
    assert!(run.iter().all(|(x, loads)| {
        let linear = axle.tyre_rate_n_per_m * (loads.road_left_m - x[2]);
        axle.tyre_forces_n(x, loads)[0] == linear
    }));
}

/// rms, max and share above 100 mm/s of one corner's true damper velocities, mm/s and %.
fn distribution(velocities_m_s: &[f64]) -> (f64, f64, f64) {
    let n = velocities_m_s.len() as f64;
    let rms = (velocities_m_s.iter().map(|v| v * v).sum::<f64>() / n).sqrt() * 1000.0;
    let max = velocities_m_s.iter().map(|v| v.abs()).fold(0.0, f64::max) * 1000.0;
    let above = velocities_m_s.iter().filter(|v| v.abs() > 0.1).count() as f64 / n * 100.0;
    (rms, max, above)
}

fn true_velocities(scenario: ScenarioKind, road: RoadSettings) -> TrueDamperVelocities {
    let mut settings = SimSettings::new(scenario);
    settings.road = road;
    true_damper_velocities(&default_vehicle().unwrap(), &settings).unwrap()
}

#[test]
fn the_default_track_gives_damper_velocities_like_a_real_car() {
    assert_eq!(
        SimSettings::new(ScenarioKind::Slalom).road,
        RoadSettings::TRACK
    );
    for scenario in [ScenarioKind::Slalom, ScenarioKind::Autocross] {
        let truth = true_velocities(scenario, RoadSettings::TRACK);
        assert_eq!(truth.rate_hz, 500.0);
        let mut airborne = 0.0;
        for (corner, v) in truth.corners_m_s.iter() {
            let expected = SimSettings::new(scenario).duration_s * 500.0;
            assert!((v.len() as f64 - expected).abs() <= 1.0, "{}", v.len());
            let (rms, max, above_100) = distribution(v);
            // A real FS car: rms 25-50 mm/s at 500 Hz, kerb strikes past 150 mm/s.
            assert!(
                (25.0..=50.0).contains(&rms),
                "{scenario:?} {corner:?} rms {rms}"
            );
            assert!(max > 150.0, "{scenario:?} {corner:?} max {max}");
            assert!(
                (0.3..5.0).contains(&above_100),
                "{scenario:?} {corner:?} {above_100} % above 100 mm/s"
            );
            airborne += truth.airborne_share[corner];
        }
        // Some kerb strike throws a wheel, but the tyres stay on the road almost always.
        assert!(airborne > 0.0 && airborne < 0.04, "{scenario:?} {airborne}");
    }
}

#[test]
fn the_tails_are_the_kerbs_and_the_smooth_track_is_the_old_one() {
    let no_kerbs = RoadSettings {
        kerbs: KerbSettings::NONE,
        ..RoadSettings::TRACK
    };
    let with = true_velocities(ScenarioKind::Autocross, RoadSettings::TRACK);
    let without = true_velocities(ScenarioKind::Autocross, no_kerbs);
    let smooth = true_velocities(ScenarioKind::Autocross, RoadSettings::SMOOTH_TRACK);
    for (corner, v) in with.corners_m_s.iter() {
        let (rms_with, max_with, above_with) = distribution(v);
        let (rms_without, max_without, above_without) = distribution(&without.corners_m_s[corner]);
        assert!(
            max_without < 150.0 && max_with > 2.0 * max_without,
            "{corner:?}"
        );
        assert!(above_with > 3.0 * above_without, "{corner:?}");
        assert!(rms_with > rms_without, "{corner:?}");
        assert_eq!(without.airborne_share[corner], 0.0);
        // The smooth track: the road of the sample sessions before issue 14.
        let (rms, max, _) = distribution(&smooth.corners_m_s[corner]);
        assert!(
            (8.0..16.0).contains(&rms) && max < 100.0,
            "{corner:?} {rms} {max}"
        );
        assert_eq!(smooth.airborne_share[corner], 0.0);
    }
}

#[test]
fn the_rear_wheels_meet_the_road_a_wheelbase_after_the_front() {
    // The slalom runs at 13 m/s: the rear left damper repeats the front left's road
    // input L / v later (the responses differ, the road is the same).
    let truth = true_velocities(ScenarioKind::Slalom, RoadSettings::TRACK);
    let (front, rear) = (&truth.corners_m_s.fl, &truth.corners_m_s.rl);
    let correlation = |lag: usize| -> f64 {
        let n = front.len() - lag;
        let dot: f64 = (0..n).map(|i| front[i] * rear[i + lag]).sum();
        let ff: f64 = front[..n].iter().map(|v| v * v).sum();
        let rr: f64 = rear[lag..].iter().map(|v| v * v).sum();
        dot / (ff * rr).sqrt()
    };
    let (best_lag, best) = (0..200)
        .map(|lag| (lag, correlation(lag)))
        .fold((0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
    let wheelbase_m = default_vehicle().unwrap().wheelbase_m;
    let want_s = wheelbase_m / 13.0;
    let got_s = best_lag as f64 / truth.rate_hz;
    assert!(
        (got_s - want_s).abs() < 0.006,
        "lag {got_s} s vs {want_s} s"
    );
    assert!(
        best > 0.4 && correlation(0) < 0.5 * best,
        "{best} {}",
        correlation(0)
    );
}

#[test]
fn the_steepest_kerb_at_top_speed_is_resolved_by_the_5_khz_step() {
    // The shortest kerb (0.3 m: 0.15 m ramps), the highest (40 mm), at 25 m/s, with the
    // raw profile (no contact-patch smoothing): 5 kHz against 40 kHz, sample for sample.
    let (axle, coarse) = over_a_kerb_at(0.04, 0.3, 25.0, INTEGRATION_RATE_HZ);
    let (_, fine) = over_a_kerb_at(0.04, 0.3, 25.0, 8.0 * INTEGRATION_RATE_HZ);
    let velocity = |x: &State| axle.suspension(x).damper_velocity_m_s[0];
    let (mut peak, mut worst, mut sum_sq, mut sum_sq_error) = (0.0_f64, 0.0_f64, 0.0, 0.0);
    for (k, (x, _)) in coarse.iter().enumerate() {
        let (v, v_fine) = (velocity(x), velocity(&fine[8 * k].0));
        peak = peak.max(v_fine.abs());
        worst = worst.max((v - v_fine).abs());
        sum_sq += v_fine * v_fine;
        sum_sq_error += (v - v_fine).powi(2);
    }
    assert!(peak > 0.3, "{peak} m/s");
    assert!(worst < 5e-4 * peak, "{worst} against a peak of {peak}");
    assert!(sum_sq_error < 1e-8 * sum_sq, "{sum_sq_error} vs {sum_sq}");
}
