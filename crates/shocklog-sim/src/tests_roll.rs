//! Roll identification truth (issue 14, item 2): the second-order model fitted to the
//! linearised roll half's a_y -> suspension roll frequency response, checked against the
//! integrator and against closed forms; and the analysis's identification measured
//! against it on simulated sessions.

use super::car::axle_model;
use super::modal::{self, roll_frequency_response, ROLL_FIT_BAND_HZ};
use super::model::{AxleModel, DamperLaw, Loads, State};
use super::timing::INTEGRATION_RATE_HZ;
use shocklog_vehicle::default_vehicle;
use shocklog_vehicle::{design, AxleId};
use std::f64::consts::PI;

fn axle(id: AxleId) -> AxleModel {
    let car = default_vehicle().unwrap();
    axle_model(&car, id, &design::design(&car)).unwrap()
}

fn linear(axle: &mut AxleModel, c: f64) {
    axle.corner_damper = DamperLaw::Linear {
        compression_ns_per_m: c,
        rebound_ns_per_m: c,
    };
}

fn modes(axle: &AxleModel, c: f64) -> modal::AxleModes {
    modal::axle_modes(
        axle,
        modal::LinearDampers {
            corner_ns_per_m: c,
            heave_ns_per_m: 0.0,
        },
    )
}

#[test]
fn the_frequency_response_is_what_the_integrator_does() {
    // A 2 Hz and a 6 Hz roll moment on the linear axle: amplitude and phase of the
    // suspension roll after the transient, against the 2x2 solve.
    let mut a = axle(AxleId::Front);
    let c = 1100.0;
    linear(&mut a, c);
    let mr = a.corner_damper_motion_ratio;
    for f in [2.0, 6.0] {
        let moment = 100.0;
        let dt = 1.0 / INTEGRATION_RATE_HZ;
        let mut x: State = [0.0; 8];
        let (mut sin_sum, mut cos_sum, mut n) = (0.0, 0.0, 0usize);
        let steps = (4.0 * INTEGRATION_RATE_HZ) as usize;
        let load = |t: f64| Loads {
            roll_moment_nm: moment * (2.0 * PI * f * t).sin(),
            ..Loads::default()
        };
        for k in 0..steps {
            let t = k as f64 * dt;
            let l = [load(t), load(t + 0.5 * dt), load(t + dt)];
            a.rk4_step(&mut x, dt, [&l[0], &l[1], &l[2]]);
            let t1 = t + dt;
            if t1 >= 2.0 {
                let s = a.suspension(&x).travel_m;
                let roll = (s[1] - s[0]) / a.track_m;
                sin_sum += roll * (2.0 * PI * f * t1).sin();
                cos_sum += roll * (2.0 * PI * f * t1).cos();
                n += 1;
            }
        }
        // roll = A sin(wt + p) -> sin_sum ~ n A/2 cos p, cos_sum ~ n A/2 sin p.
        let measured = nalgebra::Complex::new(sin_sum, cos_sum) * (2.0 / n as f64) / moment;
        let want = roll_frequency_response(&a, c / (mr * mr), f);
        assert!(
            (measured - want).norm() / want.norm() < 0.01,
            "{f} Hz: {measured} vs {want}"
        );
    }
}

#[test]
fn with_rigid_tyres_and_light_wheels_the_fit_is_the_textbook_half_car() {
    let mut a = axle(AxleId::Front);
    a.tyre_rate_n_per_m = 1e11;
    a.corner_unsprung_mass_kg = 1e-3;
    for c in [500.0, 1500.0, 4000.0] {
        let m = modes(&a, c);
        let (want, got) = (m.roll_rigid_tyres, m.roll_frequency_response_fit);
        assert!(
            (got.zeta / want.zeta - 1.0).abs() < 1e-4,
            "{got:?} {want:?}"
        );
        assert!(
            (got.natural_frequency_hz / want.natural_frequency_hz - 1.0).abs() < 1e-4,
            "{got:?} {want:?}"
        );
    }
}

#[test]
fn the_truth_is_the_low_frequency_system_not_the_eigenmodes() {
    // The paper car front at 1400 N*s/m per corner damper reproduces the figures
    // from another simulator of the same car: eigen-modes 0.12 at 9.6 Hz (body) and
    // 0.88 at 18 Hz (wheels), the low-frequency equivalent 0.57 at about 9 Hz. The band
    // fit (0.2-3 Hz) is 0.55 at 9.2 Hz: within 5 % of the s^2 expansion, its limit for a
    // band shrinking to zero.
    let a = axle(AxleId::Front);
    let c = 1400.0;
    let m = modes(&a, c);
    let fit = m.roll_frequency_response_fit;
    eprintln!(
        "c {c}: fit {fit:?}, low-frequency {:?}, eigen {:?} / {:?}",
        m.roll_suspension_low_frequency, m.roll, m.roll_wheel_hop
    );
    assert!((0.5..0.65).contains(&fit.zeta), "{fit:?}");
    assert!((8.5..9.8).contains(&fit.natural_frequency_hz), "{fit:?}");
    assert!((m.roll.zeta - 0.115).abs() < 0.01, "{:?}", m.roll);
    assert!(
        (m.roll.natural_frequency_hz - 9.6).abs() < 0.1,
        "{:?}",
        m.roll
    );
    assert!(
        (m.roll_wheel_hop.zeta - 0.89).abs() < 0.02,
        "{:?}",
        m.roll_wheel_hop
    );
    assert!((m.roll_suspension_low_frequency.zeta - 0.57).abs() < 0.01);
    assert!(m.roll_wheel_hop.zeta > fit.zeta, "{:?}", m.roll_wheel_hop);
    let low = m.roll_suspension_low_frequency;
    assert!((fit.zeta / low.zeta - 1.0).abs() < 0.05, "{fit:?} {low:?}");
    assert!(ROLL_FIT_BAND_HZ.1 < fit.natural_frequency_hz / 2.5);
}

#[path = "../examples/common/analysed.rs"]
mod common;

/// A simulated session decoded from its frames and analysed as `shocklog analyse` does.
fn analysed(session: &crate::Session) -> shocklog_analysis::Summary {
    let mut log = Vec::new();
    crate::write_candump(&session.frames, &mut log).unwrap();
    common::analysed(log, &session.dbc, &session.vehicle)
}

#[test]
fn road_excited_non_linear_roll_is_within_15_percent_or_not_identifiable() {
    use crate::{simulate, ClicksOverride, RoadSettings, ScenarioKind, SimSettings};
    use shocklog_analysis::identify::FitStatus;
    let car = default_vehicle().unwrap();
    let (mut identified, mut refused) = (0, 0);
    for (road, smooth) in [
        (RoadSettings::SMOOTH_TRACK, true),
        (RoadSettings::TRACK, false),
    ] {
        for scenario in [ScenarioKind::Slalom, ScenarioKind::Autocross] {
            for seed in 1..=2 {
                for clicks in [
                    ClicksOverride::default(),
                    ClicksOverride::parse("corner=5/6,heave=none").unwrap(),
                ] {
                    let mut settings = SimSettings::new(scenario);
                    settings.seed = seed;
                    settings.clicks = clicks;
                    settings.road = road;
                    // An exact `a_y = r v`: the identification's machinery, apart from
                    // the sideslip rate (which makes it refuse: the next tests).
                    settings.sideslip_lag_s = 0.0;
                    let session = simulate(&car, &settings).unwrap();
                    let summary = analysed(&session);
                    for id in [AxleId::Front, AxleId::Rear] {
                        let truth = session.truth.modal[id].modes.roll_frequency_response_fit;
                        let fit = &summary.identification[id];
                        match fit.status {
                            FitStatus::Identified => {
                                identified += usize::from(smooth);
                                let zeta = fit.zeta.unwrap();
                                assert!(
                                    (zeta / truth.zeta - 1.0).abs() <= 0.15,
                                    "{scenario:?} seed {seed} {id:?}: {zeta} vs {truth:?}: {fit:?}"
                                );
                                let [lo, hi] = fit.interval.unwrap();
                                assert!(lo <= zeta && zeta <= hi, "{fit:?}");
                            }
                            FitStatus::NotIdentifiable => {
                                refused += usize::from(smooth);
                                assert!(fit.reason.is_some(), "{fit:?}");
                            }
                        }
                    }
                }
            }
        }
    }
    // On the smooth track the heave-damper car is identified on most sessions and the
    // no-heave car's over-damped roll never is; on the kerbed track (issue 14, item 6)
    // whatever is identified is right.
    assert!(identified >= 4, "{identified} identified, {refused} not");
    assert!(refused >= 8, "{identified} identified, {refused} not");
}

#[test]
fn a_linear_car_on_a_flat_road_is_identified_close_to_its_truth() {
    // Symmetric linear dampers, no road, a yaw rate of exactly a_y / v: the car is linear
    // but for tyre lift-off, and the identification meets the band-fitted truth within
    // 7 % (measured 0.3-5 %).
    use crate::{simulate, RoadSettings, ScenarioKind, SimSettings};
    use shocklog_analysis::identify::FitStatus;
    let car = common::linear_vehicle(&default_vehicle().unwrap());
    for seed in 1..=2 {
        let mut settings = SimSettings::new(ScenarioKind::Slalom);
        settings.seed = seed;
        settings.road = RoadSettings::FLAT;
        settings.sideslip_lag_s = 0.0;
        let session = simulate(&car, &settings).unwrap();
        let summary = analysed(&session);
        for id in [AxleId::Front, AxleId::Rear] {
            let truth = session.truth.modal[id].modes.roll_frequency_response_fit;
            let fit = &summary.identification[id];
            assert_eq!(
                fit.status,
                FitStatus::Identified,
                "seed {seed} {id:?}: {fit:?}"
            );
            let zeta = fit.zeta.unwrap();
            assert!(
                (zeta / truth.zeta - 1.0).abs() < 0.07,
                "seed {seed} {id:?}: {zeta} vs {truth:?}"
            );
            let f_n = fit.natural_frequency_hz.unwrap();
            assert!(
                (f_n / truth.natural_frequency_hz - 1.0).abs() < 0.07,
                "seed {seed} {id:?}: {f_n} Hz vs {truth:?}"
            );
        }
    }
}

#[test]
fn the_sideslip_rate_or_the_accelerometer_vibration_makes_it_refuse_never_misread() {
    // The linear car on a flat road with the yaw rate trailing a_y / v by the default
    // sideslip lag (0.06 s). Roll damping shows as a phase of about 2 zeta f / f_n, 0.04
    // rad at the slalom's 0.45 Hz; the lag puts 0.17 rad between the kinematic a_y and
    // the true one, so the fit of the kinematic input has no stable (positive-damping)
    // solution; the accelerometer's 2 g of vibration above 2 Hz biases H1 at the top of
    // the band (errors in the input), and its fit is refused too. Measured with
    // `accuracy_roll` (docs/analysis.md): no figure either way, never a wrong one.
    use crate::{simulate, RoadSettings, ScenarioKind, SimSettings};
    use shocklog_analysis::identify::FitStatus;
    let car = common::linear_vehicle(&default_vehicle().unwrap());
    let mut settings = SimSettings::new(ScenarioKind::Slalom);
    settings.road = RoadSettings::FLAT;
    let session = simulate(&car, &settings).unwrap();
    let mut accelerometer = session.vehicle.clone();
    accelerometer.channels.as_mut().unwrap().yaw_rate = None;
    for vehicle in [&session.vehicle, &accelerometer] {
        let mut log = Vec::new();
        crate::write_candump(&session.frames, &mut log).unwrap();
        let summary = common::analysed(log, &session.dbc, vehicle);
        for id in [AxleId::Front, AxleId::Rear] {
            let fit = &summary.identification[id];
            assert_eq!(fit.status, FitStatus::NotIdentifiable, "{id:?}: {fit:?}");
            assert!(fit.reason.is_some(), "{fit:?}");
        }
    }
}
