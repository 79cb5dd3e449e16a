//! Physics and session tests: free decays against the damping ratio, roll against the
//! heave damper, determinism, and the frames decoded back.

use super::can;
use super::car::axle_model;
use super::modal::{self, static_roll_per_g_deg};
use super::model::{AxleModel, DamperLaw, HeaveDamperModel, Loads, State};
use super::scenario::{self, Condition};
use super::timing::{INTEGRATION_RATE_HZ, START_EPOCH_S};
use super::*;
use shocklog_vehicle::default_vehicle;
use shocklog_vehicle::units::G;
use shocklog_vehicle::AxleId;
use shocklog_vehicle::{design, Clicks};
use std::f64::consts::PI;

fn front_axle() -> AxleModel {
    let car = default_vehicle().unwrap();
    axle_model(&car, AxleId::Front, &design::design(&car)).unwrap()
}

/// Runs an axle from a state with constant loads, returning every state.
fn run(axle: &AxleModel, mut x: State, loads: impl Fn(f64) -> Loads, seconds: f64) -> Vec<State> {
    let dt = 1.0 / INTEGRATION_RATE_HZ;
    let steps = (seconds * INTEGRATION_RATE_HZ) as usize;
    let mut out = Vec::with_capacity(steps + 1);
    out.push(x);
    for k in 0..steps {
        let t = k as f64 * dt;
        let l = [loads(t), loads(t + 0.5 * dt), loads(t + dt)];
        axle.rk4_step(&mut x, dt, [&l[0], &l[1], &l[2]]);
        out.push(x);
    }
    out
}

/// Positive peaks (local maxima above zero) of a signal: (index, value).
fn peaks(signal: &[f64]) -> Vec<(usize, f64)> {
    (1..signal.len() - 1)
        .filter(|&i| signal[i] > 0.0 && signal[i] > signal[i - 1] && signal[i] >= signal[i + 1])
        .map(|i| (i, signal[i]))
        .collect()
}

/// Damping ratio and damped frequency (Hz) from the logarithmic decrement of peaks
/// `first ..= first + n`.
fn decrement(signal: &[f64], first: usize, n: usize) -> (f64, f64) {
    let p = peaks(signal);
    assert!(p.len() > first + n, "only {} peaks", p.len());
    let delta = (p[first].1 / p[first + n].1).ln() / n as f64;
    let period_s = (p[first + n].0 - p[first].0) as f64 / INTEGRATION_RATE_HZ / n as f64;
    (
        delta / (4.0 * PI * PI + delta * delta).sqrt(),
        1.0 / period_s,
    )
}

/// Linear dampers giving a total heave ratio `zeta` (half from the corners, half from
/// the heave damper) for tyre-free heave stiffness.
fn linear_heave_dampers(axle: &mut AxleModel, zeta: f64) -> f64 {
    let k_h = 2.0 * axle.corner_wheel_rate_n_per_m + axle.heave_spring_rate_n_per_m;
    let c_total = zeta * 2.0 * (k_h * axle.sprung_mass_kg).sqrt();
    let mr = axle.corner_damper_motion_ratio;
    let c = 0.25 * c_total * mr * mr;
    axle.corner_damper = DamperLaw::Linear {
        compression_ns_per_m: c,
        rebound_ns_per_m: c,
    };
    let mr3 = axle.heave_damper.as_ref().unwrap().motion_ratio;
    let c3 = 0.5 * c_total * mr3 * mr3;
    axle.heave_damper = Some(HeaveDamperModel {
        motion_ratio: mr3,
        law: DamperLaw::Linear {
            compression_ns_per_m: c3,
            rebound_ns_per_m: c3,
        },
    });
    k_h
}

#[test]
fn the_axle_rests_in_equilibrium_and_settles_under_a_steady_load() {
    let axle = front_axle();
    // At rest on a flat road nothing moves.
    let states = run(&axle, [0.0; 8], |_| Loads::default(), 0.5);
    assert!(states.iter().flatten().all(|x| *x == 0.0));
    // A steady downward load (braking) settles at F / K with the tyres in series.
    let force = -400.0;
    let states = run(
        &axle,
        [0.0; 8],
        |_| Loads {
            heave_force_n: force,
            ..Loads::default()
        },
        3.0,
    );
    let k_h = 2.0 * axle.corner_wheel_rate_n_per_m + axle.heave_spring_rate_n_per_m;
    let k_series = 1.0 / (1.0 / k_h + 1.0 / (2.0 * axle.tyre_rate_n_per_m));
    let last = states.last().unwrap();
    assert!(
        (last[0] / (force / k_series) - 1.0).abs() < 1e-3,
        "{last:?}"
    );
    let s = axle.suspension(last);
    assert!((s.travel_m[0] / (-force / k_h) - 1.0).abs() < 1e-3, "{s:?}");
    assert!(last[1].abs() < 1e-12 && last[4].abs() < 1e-6);
}

#[test]
fn a_heave_step_on_stiff_tyres_decays_with_the_predicted_decrement() {
    let mut axle = front_axle();
    axle.tyre_rate_n_per_m = 1e8;
    let k_h = linear_heave_dampers(&mut axle, 0.12);
    let x0 = [0.01, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let states = run(&axle, x0, |_| Loads::default(), 2.0);
    let z: Vec<f64> = states.iter().map(|x| x[0]).collect();
    let (zeta, f_d) = decrement(&z, 0, 4);
    assert!((zeta / 0.12 - 1.0).abs() < 0.03, "zeta {zeta}");
    let f_n = f_d / (1.0 - zeta * zeta).sqrt();
    let want = (k_h / axle.sprung_mass_kg).sqrt() / (2.0 * PI);
    assert!((f_n / want - 1.0).abs() < 0.01, "{f_n} Hz vs {want} Hz");
}

#[test]
fn heave_frequency_includes_the_tyres_in_series_and_matches_the_modes() {
    let mut axle = front_axle();
    let k_h = linear_heave_dampers(&mut axle, 0.08);
    let c = match axle.corner_damper {
        DamperLaw::Linear {
            compression_ns_per_m,
            ..
        } => compression_ns_per_m,
        DamperLaw::Table(_) => unreachable!(),
    };
    let c3 = match &axle.heave_damper.as_ref().unwrap().law {
        DamperLaw::Linear {
            compression_ns_per_m,
            ..
        } => *compression_ns_per_m,
        DamperLaw::Table(_) => unreachable!(),
    };
    // Release from the static deflection under an upward force on the body.
    let force = 500.0;
    let two_k_t = 2.0 * axle.tyre_rate_n_per_m;
    let u = force / two_k_t;
    let z0 = u + force / k_h;
    let states = run(
        &axle,
        [z0, 0.0, u, u, 0.0, 0.0, 0.0, 0.0],
        |_| Loads::default(),
        3.0,
    );
    let z: Vec<f64> = states.iter().map(|x| x[0]).collect();
    let (zeta, f_d) = decrement(&z, 1, 4);
    let f_n = f_d / (1.0 - zeta * zeta).sqrt();
    let k_series = 1.0 / (1.0 / k_h + 1.0 / two_k_t);
    let series = (k_series / axle.sprung_mass_kg).sqrt() / (2.0 * PI);
    assert!(
        (f_n / series - 1.0).abs() < 0.04,
        "{f_n} Hz vs sqrt(K/m) {series} Hz"
    );
    let modes = modal::axle_modes(
        &axle,
        modal::LinearDampers {
            corner_ns_per_m: c,
            heave_ns_per_m: c3,
        },
    );
    assert!(
        (f_n / modes.heave.natural_frequency_hz - 1.0).abs() < 0.01,
        "{f_n} Hz vs modal {:?}",
        modes.heave
    );
    assert!(
        (zeta / modes.heave.zeta - 1.0).abs() < 0.05,
        "{zeta} vs modal {:?}",
        modes.heave
    );
}

/// Peak corner damper velocity, heave damper velocity (m/s) and roll (rad) under a
/// 1.5 Hz roll moment of 1.2 g.
fn roll_only(axle: &AxleModel) -> (f64, f64, f64) {
    let moment = axle.sprung_mass_kg * 1.2 * G * axle.roll_arm_m;
    let states = run(
        axle,
        [0.0; 8],
        |t| Loads {
            roll_moment_nm: moment * (2.0 * PI * 1.5 * t).sin(),
            ..Loads::default()
        },
        2.0,
    );
    let (mut corner, mut heave, mut roll) = (0.0_f64, 0.0_f64, 0.0_f64);
    for x in &states {
        let s = axle.suspension(x);
        corner = corner.max(s.damper_velocity_m_s[0].abs());
        heave = heave.max(s.heave_damper_velocity_m_s.abs());
        roll = roll.max(x[1].abs());
    }
    (corner, heave, roll)
}

#[test]
fn pure_roll_moves_the_corner_dampers_and_not_the_heave_damper() {
    // Symmetric corner dampers: the mean travel, so the heave damper, stays at rest.
    let mut axle = front_axle();
    assert!(axle.heave_damper.is_some());
    axle.corner_damper = DamperLaw::Linear {
        compression_ns_per_m: 1100.0,
        rebound_ns_per_m: 1100.0,
    };
    let (corner, heave, roll) = roll_only(&axle);
    assert!(corner > 0.02, "corner dampers reach {corner} m/s");
    assert!(heave < 1e-9, "heave damper {heave} m/s");
    assert!(roll.to_degrees() > 0.3, "roll {} deg", roll.to_degrees());
    // The dyno dampers are stiffer in rebound than in compression: in roll that jacks
    // the body a little, so the heave damper moves, but an order of magnitude less.
    let (corner, heave, _) = roll_only(&front_axle());
    assert!(
        heave > 1e-5 && heave < 0.1 * corner,
        "{heave} vs {corner} m/s"
    );
}

#[test]
fn the_static_roll_of_the_model_is_its_stiffness() {
    // Tyre-free: phi = M / K_roll; the suspension roll is that with stiff tyres.
    let mut axle = front_axle();
    axle.tyre_rate_n_per_m = 1e12;
    let (body, suspension) = static_roll_per_g_deg(&axle);
    let k_roll = design::roll_stiffness_nm_per_rad(axle.corner_wheel_rate_n_per_m, axle.track_m)
        + axle.anti_roll_bar_nm_per_rad;
    let want = (axle.sprung_mass_kg * G * axle.roll_arm_m / k_roll).to_degrees();
    assert!((body / want - 1.0).abs() < 1e-6, "{body} vs {want}");
    assert!((suspension / want - 1.0).abs() < 1e-6);
    // The front bar is the paper's: 804.14 - 393.16 N*m/deg less the 200 lb/in springs.
    assert!(axle.anti_roll_bar_nm_per_rad > 0.0);
}

fn short(kind: ScenarioKind, seed: u64) -> Session {
    let mut settings = SimSettings::new(kind);
    settings.duration_s = 4.0;
    settings.seed = seed;
    simulate(&default_vehicle().unwrap(), &settings).unwrap()
}

fn bytes(session: &Session) -> Vec<u8> {
    let mut out = Vec::new();
    write_candump(&session.frames, &mut out).unwrap();
    out.extend_from_slice(session.dbc.as_bytes());
    out.extend(serde_json::to_vec(&session.truth).unwrap());
    out
}

#[test]
fn the_same_seed_gives_the_same_bytes_and_another_seed_others() {
    let a = bytes(&short(ScenarioKind::Slalom, 7));
    let b = bytes(&short(ScenarioKind::Slalom, 7));
    let c = bytes(&short(ScenarioKind::Slalom, 8));
    assert!(a == b, "same seed, different output");
    assert!(a != c, "different seeds, same output");
}

#[test]
fn frames_are_in_time_order_at_their_rates_with_few_drops() {
    let session = short(ScenarioKind::Corner, 1);
    let frames = &session.frames;
    assert!(frames
        .windows(2)
        .all(|w| w[0].timestamp_ns <= w[1].timestamp_ns));
    let count = |id: u16| frames.iter().filter(|f| f.id == id).count();
    // 4 s at 500 Hz (+1 for t = 0), less drops.
    for (id, rate) in [
        (can::SHOCK_POTS_ID, 500.0),
        (can::HEAVE_POTS_ID, 500.0),
        (can::IMU_ACCEL_ID, 200.0),
        (can::IMU_GYRO_ID, 200.0),
        (can::VEHICLE_ID, 50.0),
    ] {
        let want = (4.0 * rate) as usize + 1;
        let got = count(id);
        assert!(got <= want && got + 5 >= want, "{id:#x}: {got} of {want}");
    }
    let start_ns = START_EPOCH_S * 1_000_000_000;
    assert!(frames[0].timestamp_ns >= start_ns && frames[0].timestamp_ns < start_ns + 100_000);
    // Per-id order: jitter never swaps two frames of one message.
    for id in [can::SHOCK_POTS_ID, can::IMU_GYRO_ID] {
        let times: Vec<u64> = frames
            .iter()
            .filter(|f| f.id == id)
            .map(|f| f.timestamp_ns)
            .collect();
        assert!(times.windows(2).all(|w| w[1] > w[0] + 1_000_000));
    }
    let truth = &session.truth;
    assert_eq!(
        truth.sensors.frames_written + truth.sensors.frames_dropped,
        (4 * 500 + 1) * 2 + (4 * 200 + 1) * 2 + 4 * 50 + 1
    );
}

/// Decoded corner pots of a session: (time s, [FL, FR, RL, RR] wheel travel m).
fn wheel_travel(session: &Session) -> Vec<(f64, [f64; 4])> {
    let c = &session.truth.channels.corner_pots;
    let channels = [&c.fl, &c.fr, &c.rl, &c.rr];
    session
        .frames
        .iter()
        .filter(|f| f.id == can::SHOCK_POTS_ID)
        .map(|f| {
            let mut travel = [0.0; 4];
            for (i, ch) in channels.iter().enumerate() {
                let raw = u16::from_le_bytes([f.data[2 * i], f.data[2 * i + 1]]);
                travel[i] =
                    (f64::from(raw) * ch.mm_per_count - ch.offset_mm) * ch.motion_ratio / 1000.0;
            }
            (f.time_s(), travel)
        })
        .collect()
}

#[test]
fn decoded_pots_and_imu_show_the_corner() {
    let mut settings = SimSettings::new(ScenarioKind::Corner);
    settings.road = RoadSettings::FLAT;
    let session = simulate(&default_vehicle().unwrap(), &settings).unwrap();
    let truth = &session.truth;
    let apex = truth
        .segments
        .iter()
        .find(|s| s.condition.is_apex())
        .unwrap();
    let mid = 0.5 * (apex.start_s + apex.end_s);
    // Left turn: the body rolls right, the right corners compress.
    let (_, travel) = wheel_travel(&session)
        .into_iter()
        .find(|(t, _)| *t >= mid)
        .unwrap();
    let roll_deg = ((travel[1] - travel[0]) / 1.25).to_degrees();
    let want = truth.roll_gradient_deg_per_g.front.apex_suspension.unwrap() * 1.4;
    assert!((roll_deg - want).abs() < 0.03, "{roll_deg} deg vs {want}");
    assert!(travel[1] > 0.0 && travel[0] < 0.0, "{travel:?}");
    // The static model and the simulated apex agree.
    let g = &truth.roll_gradient_deg_per_g.front;
    assert!(
        (g.apex_suspension.unwrap() / g.static_suspension - 1.0).abs() < 0.02,
        "{g:?}"
    );
    assert!(
        (g.apex_body.unwrap() / g.static_body - 1.0).abs() < 0.02,
        "{g:?}"
    );
    // IMU: a big-endian yaw rate near a_y / v, lateral acceleration near 1.4 g.
    let frame = session
        .frames
        .iter()
        .find(|f| f.id == can::IMU_GYRO_ID && f.time_s() >= mid)
        .unwrap();
    let yaw = f64::from(i16::from_be_bytes([frame.data[0], frame.data[1]])) * can::GYRO_FACTOR;
    let want = (1.4 * G / 12.5_f64).to_degrees();
    assert!((yaw - want).abs() < 1.0, "{yaw} deg/s vs {want}");
    // The accelerometer is noisy (chassis vibration) and tilted: its mean over the
    // steady apex, less the tilt's share of gravity, within 3 sigma of the noise.
    let steady: Vec<f64> = session
        .frames
        .iter()
        .filter(|f| f.id == can::IMU_ACCEL_ID)
        .filter(|f| f.time_s() >= apex.start_s + 0.5 && f.time_s() <= apex.end_s - 0.5)
        .map(|f| f64::from(i16::from_le_bytes([f.data[2], f.data[3]])) * can::ACCEL_FACTOR)
        .collect();
    let mean = steady.iter().sum::<f64>() / steady.len() as f64;
    let tilt = truth.sensors.imu_tilt_deg[1].to_radians().sin() * G;
    let sigma = truth.sensors.accel_vibration_m_s2_rms / (steady.len() as f64).sqrt();
    assert!(
        (mean - tilt - 1.4 * G).abs() < 3.0 * sigma + 0.01 * G,
        "{mean} m/s^2 ({} samples)",
        steady.len()
    );
}

#[test]
fn without_heave_dampers_roll_is_over_damped_as_the_paper_finds() {
    // The paper's contradiction (damping.md, design step 5): corner setpoints chosen for
    // ride without a heave damper put roll far above the 0.65-0.70 target; with the heave
    // layout the corners are chosen from the roll target. Measured over the slalom (the
    // condition the roll ratio is about, clear of the standstill and the launch) of the
    // default 45 s session: about 20 s of slalom on the kerbed track, at 1.15 g.
    let roll_in_slalom = |clicks: ClicksOverride| {
        let mut settings = SimSettings::new(ScenarioKind::Slalom);
        settings.clicks = clicks;
        let session = simulate(&default_vehicle().unwrap(), &settings).unwrap();
        let slalom = &session.truth.effective["slalom"];
        assert!(
            slalom.duration_s > 20.0,
            "{} s of slalom",
            slalom.duration_s
        );
        let zeta = slalom.axles.front.roll.zeta.unwrap();
        (session, zeta)
    };
    let (session, roll) = roll_in_slalom(ClicksOverride::parse("corner=5/6,heave=none").unwrap());
    assert!(session.frames.iter().all(|f| f.id != can::HEAVE_POTS_ID));
    assert!(!session.dbc.contains("HEAVE_POTS"));
    let truth = &session.truth;
    assert_eq!(truth.clicks.front.heave, None);
    assert!(truth.effective["slalom"].heave_dampers.front.is_none());
    let (_, roll_with) = roll_in_slalom(ClicksOverride::default());
    eprintln!("front roll ratio in the slalom: no heave {roll}, heave layout {roll_with}");
    // Without heave dampers: more than twice the target's top (the paper: 1.9-2.6 for the
    // front from the dyno tables; measured 1.88, the energy-equivalent ratio at the
    // slalom's damper velocities). With them: within 0.1 of the 0.65-0.70 band (measured
    // 0.65), as far as the clicker steps and the kerbs' velocities move it.
    assert!(roll > 1.5, "no-heave roll ratio {roll}");
    assert!(
        roll_with > 0.55 && roll_with < 0.8,
        "heave layout roll ratio {roll_with}"
    );
    assert!(roll > 2.0 * roll_with, "{roll} vs {roll_with}");
}

#[test]
fn clicks_specs_parse_and_bad_ones_name_the_value_and_choices() {
    // The older form sets both axles (the vehicle crate tests the per-axle keys).
    let o = ClicksOverride::parse("corner=5/6,heave=none").unwrap();
    for id in AxleId::BOTH {
        assert_eq!(
            o.axles[id].corner,
            Some(Clicks {
                compression: 5,
                rebound: 6
            })
        );
        assert_eq!(o.axles[id].heave, HeaveOverride::Remove);
    }
    let o = ClicksOverride::parse("corner=3/4, rear.heave=5/6").unwrap();
    assert_eq!(o.axles.front.heave, HeaveOverride::Keep);
    assert_eq!(
        o.axles.rear.heave,
        HeaveOverride::Set(Clicks {
            compression: 5,
            rebound: 6
        })
    );
    for (spec, needle) in [
        ("corner", "key=value"),
        ("corner=5", "compression/rebound"),
        ("wing=5/6", "`corner`, `heave`, `front.corner`"),
        ("", "nothing to set"),
        ("corner=a/6", "`a/6`"),
    ] {
        let message = ClicksOverride::parse(spec).unwrap_err().to_string();
        assert!(message.contains(needle), "{spec}: {message}");
    }
    let car = default_vehicle().unwrap();
    let message = ClicksOverride::parse("corner=9/4")
        .unwrap()
        .apply(&car)
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("setpoint 9") && message.contains("1, 2, 3"),
        "{message}"
    );
    let no_heave = ClicksOverride::parse("heave=none")
        .unwrap()
        .apply(&car)
        .unwrap();
    let message = ClicksOverride::parse("heave=5/6")
        .unwrap()
        .apply(&no_heave)
        .unwrap_err()
        .to_string();
    assert!(message.contains("no front heave damper"), "{message}");
    // The heave spring stays when the heave damper goes.
    assert!(no_heave.front.heave_spring.is_some());
}

#[test]
fn bad_settings_are_errors_not_panics() {
    let car = default_vehicle().unwrap();
    for (duration, pot, imu) in [
        (-1.0, 500.0, 200.0),
        (f64::NAN, 500.0, 200.0),
        (1e9, 500.0, 200.0),
        (1.0, 0.0, 200.0),
        (1.0, 500.0, 9000.0),
    ] {
        let mut s = SimSettings::new(ScenarioKind::Slalom);
        s.duration_s = duration;
        s.pot_rate_hz = pot;
        s.imu_rate_hz = imu;
        assert!(simulate(&car, &s).is_err());
    }
    // Odd but valid rates work.
    let mut s = SimSettings::new(ScenarioKind::Corner);
    s.duration_s = 0.5;
    s.pot_rate_hz = 333.0;
    s.imu_rate_hz = 5000.0;
    let session = simulate(&car, &s).unwrap();
    assert!(session.frames.len() > 100);
}

/// Solves a small dense system by Gaussian elimination with partial pivoting.
#[allow(clippy::needless_range_loop)] // row and column indices read as the algebra
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap();
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            for k in col..n {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x
}

/// Moving average over `w` samples (odd), same length, edges shortened.
fn smooth(x: &[f64], w: usize) -> Vec<f64> {
    let h = w / 2;
    (0..x.len())
        .map(|i| {
            let (lo, hi) = (i.saturating_sub(h), (i + h + 1).min(x.len()));
            x[lo..hi].iter().sum::<f64>() / (hi - lo) as f64
        })
        .collect()
}

/// Least-squares fit of `phi'' + 2 zeta w phi' + w^2 phi = b a_y + c` to the front
/// suspension roll from the decoded pots over the slalom: (zeta, f_n Hz, gradient deg/g).
/// The lateral acceleration is the decoded yaw rate times the slalom's constant speed:
/// the accelerometer carries about 2 g rms of chassis vibration, which would bias a
/// least-squares fit of this kind (errors in the regressor).
fn fit_front_roll(session: &Session, w: usize) -> (f64, f64, f64) {
    let travel = wheel_travel(session);
    let accel: Vec<(f64, f64)> = session
        .frames
        .iter()
        .filter(|f| f.id == can::IMU_GYRO_ID)
        .map(|f| {
            let raw = i16::from_be_bytes([f.data[0], f.data[1]]);
            let yaw_rad_s = (f64::from(raw) * can::GYRO_FACTOR).to_radians();
            (f.time_s(), yaw_rad_s * scenario::SLALOM_SPEED_M_S)
        })
        .collect();
    let slalom = session
        .truth
        .segments
        .iter()
        .find(|s| s.condition == Condition::Slalom)
        .copied()
        .unwrap();
    let dt = 1.0 / session.truth.pot_rate_hz;
    let phi: Vec<f64> = travel.iter().map(|(_, s)| (s[1] - s[0]) / 1.25).collect();
    let phi = smooth(&smooth(&phi, w), w);
    let mut j = 0;
    let a_y: Vec<f64> = travel
        .iter()
        .map(|(t, _)| {
            while j + 2 < accel.len() && accel[j + 1].0 <= *t {
                j += 1;
            }
            // Linear interpolation: holding the last IMU sample would lag a_y by half an
            // IMU period, which biases the damping term.
            let ((t0, a0), (t1, a1)) = (accel[j], accel[j + 1]);
            a0 + (a1 - a0) * ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
        })
        .collect();
    let a_y = smooth(&smooth(&a_y, w), w);
    let mut ata = vec![vec![0.0; 4]; 4];
    let mut atb = vec![0.0; 4];
    for i in 1..phi.len() - 1 {
        let t = travel[i].0;
        if t < slalom.start_s + 0.5 || t > slalom.end_s {
            continue;
        }
        let d1 = (phi[i + 1] - phi[i - 1]) / (2.0 * dt);
        let d2 = (phi[i + 1] - 2.0 * phi[i] + phi[i - 1]) / (dt * dt);
        let row = [d1, phi[i], a_y[i], 1.0];
        for r in 0..4 {
            for c in 0..4 {
                ata[r][c] += row[r] * row[c];
            }
            atb[r] += row[r] * d2;
        }
    }
    let x = solve(ata, atb);
    let w2 = -x[1];
    let wn = w2.abs().sqrt();
    (
        -x[0] / (2.0 * wn),
        wn / (2.0 * PI),
        (x[2] / w2 * G).to_degrees(),
    )
}

#[test]
fn the_pots_roll_is_identified_as_the_low_frequency_second_order_system() {
    // What the analysis will do: pots and IMU decoded from the frames, the same low-pass
    // on both (two 0.2 s moving averages: the road's roll input is above it), a_y
    // interpolated linearly, least squares over the slalom. On the smooth track only: on
    // the kerbed track this time-domain fit reads zeta far low (issue 14, item 2), which
    // is why the analysis identifies roll from the frequency response (tests_roll.rs).
    let mut settings = SimSettings::new(ScenarioKind::Slalom);
    settings.road = RoadSettings::SMOOTH_TRACK;
    // The fit takes a_y = r v as exact: no sideslip rate.
    settings.sideslip_lag_s = 0.0;
    let session = simulate(&default_vehicle().unwrap(), &settings).unwrap();
    let (zeta, f_n, gradient) = fit_front_roll(&session, 101);
    let truth = &session.truth;
    let want = truth.modal.front.modes.roll_suspension_low_frequency;
    assert!(
        (zeta / want.zeta - 1.0).abs() < 0.1,
        "zeta {zeta} vs {want:?}"
    );
    assert!(
        (f_n / want.natural_frequency_hz - 1.0).abs() < 0.1,
        "f_n {f_n} vs {want:?}"
    );
    let static_gradient = truth.roll_gradient_deg_per_g.front.static_suspension;
    assert!(
        (gradient / static_gradient - 1.0).abs() < 0.02,
        "{gradient} vs {static_gradient}"
    );
    // The low-frequency system is not the 4-DOF eigenmode (tyre compliance and the
    // unsprung masses take most of the damping out of the body mode).
    assert!(truth.modal.front.modes.roll.zeta < 0.5 * want.zeta);
}

#[test]
fn the_low_frequency_roll_model_is_what_an_exact_fit_finds() {
    // Noise-free states, linear dampers: the fit meets the s^2 expansion within 3 %.
    let mut axle = front_axle();
    let c = 1100.0;
    axle.corner_damper = DamperLaw::Linear {
        compression_ns_per_m: c,
        rebound_ns_per_m: c,
    };
    let script = scenario::Script::new(ScenarioKind::Slalom, 30.0, 1, 1.575);
    let arm = axle.sprung_mass_kg * axle.roll_arm_m;
    let states = run(
        &axle,
        [0.0; 8],
        |t| Loads {
            roll_moment_nm: arm * script.accelerations_m_s2(t).1,
            ..Loads::default()
        },
        26.0,
    );
    let dt = 1.0 / INTEGRATION_RATE_HZ;
    let theta: Vec<f64> = states
        .iter()
        .map(|x| {
            let s = axle.suspension(x);
            (s.travel_m[1] - s.travel_m[0]) / axle.track_m
        })
        .collect();
    let mut ata = vec![vec![0.0; 3]; 3];
    let mut atb = vec![0.0; 3];
    for i in (5 * 5000)..theta.len() - 1 {
        let d1 = (theta[i + 1] - theta[i - 1]) / (2.0 * dt);
        let d2 = (theta[i + 1] - 2.0 * theta[i] + theta[i - 1]) / (dt * dt);
        let row = [d1, theta[i], script.accelerations_m_s2(i as f64 * dt).1];
        for r in 0..3 {
            for k in 0..3 {
                ata[r][k] += row[r] * row[k];
            }
            atb[r] += row[r] * d2;
        }
    }
    let x = solve(ata, atb);
    let w_n = (-x[1]).sqrt();
    let zeta = -x[0] / (2.0 * w_n);
    let modes = modal::axle_modes(
        &axle,
        modal::LinearDampers {
            corner_ns_per_m: c,
            heave_ns_per_m: 0.0,
        },
    );
    let want = modes.roll_suspension_low_frequency;
    assert!((zeta / want.zeta - 1.0).abs() < 0.03, "{zeta} vs {want:?}");
    let f_n = w_n / (2.0 * PI);
    assert!(
        (f_n / want.natural_frequency_hz - 1.0).abs() < 0.03,
        "{f_n} vs {want:?}"
    );
}

#[test]
fn a_diverging_integration_is_an_error_not_garbage() {
    // A tyre far too stiff for the 5 kHz step: the wheel mode is unstable in RK4.
    let mut car = default_vehicle().unwrap();
    car.front.tyre_rate_n_per_m = 1e11;
    let mut settings = SimSettings::new(ScenarioKind::Corner);
    settings.duration_s = 1.0;
    let message = simulate(&car, &settings).unwrap_err().to_string();
    assert!(message.contains("diverged"), "{message}");
}
