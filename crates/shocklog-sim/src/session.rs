//! One simulated session: the integration loop, the sensors sampling it onto the bus, and
//! the truth accumulated from the same states.

use super::can::{self, CanFrame};
use super::model::{AxleModel, Loads, State};
use super::rng::{Rng, Stream};
use super::scenario::{Condition, Script, Segment};
use super::truth::{self, ConditionSums, Normalisation, Truth};
use super::{
    axle_model, modal, model, road, ClicksOverride, Session, SimError, SimSettings,
    ACCEL_BIAS_M_S2, ACCEL_NOISE_M_S2_RMS, CORNER_POT_OFFSET_MM, DEFAULT_WHEELBASE_M,
    DROP_PROBABILITY, GYRO_BIAS_DEG_S, GYRO_NOISE_DEG_S_RMS, HEAVE_POT_OFFSET_MM,
    INTEGRATION_RATE_HZ, JITTER_US_MAX, POT_NOISE_MM_RMS, START_EPOCH_S, VEHICLE_RATE_HZ,
};
use shocklog_vehicle::design::{self, AxleDesign, Design};
use shocklog_vehicle::units::G;
use shocklog_vehicle::{AxleId, PerAxle, Vehicle};
use std::collections::BTreeMap;

/// Simulates a session of the vehicle (with `settings.clicks` applied).
pub fn simulate(vehicle: &Vehicle, settings: &SimSettings) -> Result<Session, SimError> {
    settings.validate()?;
    let vehicle = if settings.clicks == ClicksOverride::default() {
        vehicle.clone()
    } else {
        settings.clicks.apply(vehicle)?
    };
    let design = design::design(&vehicle);
    let axles = [
        axle_model(&vehicle, AxleId::Front, &design)?,
        axle_model(&vehicle, AxleId::Rear, &design)?,
    ];
    let car = Car::new(&vehicle);
    let script = Script::new(
        settings.scenario,
        settings.duration_s,
        settings.seed,
        car.wheelbase_m,
    );
    let road = road::Road::generate(
        -car.wheelbase_m - 1.0,
        script.max_speed_m_s() * settings.duration_s + car.wheelbase_m + 2.0,
        settings.road,
        &mut Rng::new(settings.seed, Stream::Road),
    );
    let mut recorder = Recorder::new(settings, &axles, script.segments());
    integrate(
        &axles,
        &car,
        &script,
        &road,
        settings.duration_s,
        &mut recorder,
    )?;

    let layout = recorder.layout;
    let Recorder {
        bus,
        sums,
        gradient,
        ..
    } = recorder;
    let mut frames = bus.frames;
    frames.sort_by_key(|f| (f.timestamp_ns, f.id));
    let channels = channels(&axles, layout);
    let dbc = can::dbc_text(
        layout,
        settings.pot_rate_hz,
        settings.imu_rate_hz,
        VEHICLE_RATE_HZ,
        &pot_notes(&channels),
    );
    let truth = Truth {
        vehicle: vehicle.name.clone(),
        scenario: settings.scenario,
        seed: settings.seed,
        duration_s: settings.duration_s,
        start_time_s: START_EPOCH_S as f64,
        clicks: per_axle(|id| truth::AxleClicks {
            corner: vehicle.axle(id).corner.clicks,
            heave: vehicle.axle(id).heave_damper.as_ref().map(|h| h.clicks),
        }),
        pot_rate_hz: settings.pot_rate_hz,
        imu_rate_hz: settings.imu_rate_hz,
        vehicle_rate_hz: VEHICLE_RATE_HZ,
        integration_rate_hz: INTEGRATION_RATE_HZ,
        road: settings.road,
        segments: script
            .segments()
            .iter()
            .map(|s| truth::TruthSegment {
                start_s: START_EPOCH_S as f64 + s.start_s,
                end_s: START_EPOCH_S as f64 + s.end_s,
                condition: s.condition,
            })
            .collect(),
        effective: effective(&sums, &axles, &design, settings.pot_rate_hz),
        modal: modal_truth(&sums, &axles),
        roll_gradient_deg_per_g: per_axle(|id| {
            let i = id as usize;
            let (static_body, static_suspension) = static_roll_per_g_deg(&axles[i]);
            let slope = |(xy, xx): (f64, f64)| (xx > 0.0).then(|| xy / xx);
            truth::RollGradient {
                apex_body: slope(gradient[i][0]),
                apex_suspension: slope(gradient[i][1]),
                static_body,
                static_suspension,
            }
        }),
        channels,
        sensors: truth::SensorNoise {
            pot_noise_mm_rms: POT_NOISE_MM_RMS,
            pot_adc_bits: 12,
            accel_noise_m_s2_rms: ACCEL_NOISE_M_S2_RMS,
            accel_bias_m_s2: ACCEL_BIAS_M_S2,
            gyro_noise_deg_s_rms: GYRO_NOISE_DEG_S_RMS,
            gyro_bias_deg_s: GYRO_BIAS_DEG_S,
            timestamp_jitter_us_max: JITTER_US_MAX,
            drop_probability: DROP_PROBABILITY,
            frames_written: frames.len() as u64,
            frames_dropped: bus.dropped,
        },
        model: per_axle(|id| parameters(&axles[id as usize], axle_design(&design, id))),
    };
    Ok(Session {
        frames,
        dbc,
        truth,
        vehicle,
    })
}

fn per_axle<T>(mut f: impl FnMut(AxleId) -> T) -> PerAxle<T> {
    PerAxle {
        front: f(AxleId::Front),
        rear: f(AxleId::Rear),
    }
}

fn axle_design(design: &Design, id: AxleId) -> &AxleDesign {
    match id {
        AxleId::Front => &design.axles.front,
        AxleId::Rear => &design.axles.rear,
    }
}

/// Whole-car quantities the two axles share.
struct Car {
    wheelbase_m: f64,
    /// Vertical force on each axle's body per m/s^2 of longitudinal acceleration:
    /// `m h_CG / L`.
    pitch_n_per_m_s2: f64,
    /// Weight of the front axle when interpolating to the CG (its static load share).
    front_weight: f64,
}

impl Car {
    fn new(vehicle: &Vehicle) -> Car {
        let wheelbase_m = vehicle.wheelbase_m.unwrap_or(DEFAULT_WHEELBASE_M);
        let mass = vehicle.total_mass_kg();
        Car {
            wheelbase_m,
            pitch_n_per_m_s2: mass * vehicle.cg_height_m / wheelbase_m,
            front_weight: (vehicle.front.sprung_mass_kg + vehicle.front.unsprung_mass_kg) / mass,
        }
    }
}

/// The loads on both axles at a time and distance travelled (front axle).
fn loads_at(
    axles: &[AxleModel; 2],
    car: &Car,
    script: &Script,
    road: &road::Road,
    t_s: f64,
    distance_m: f64,
) -> [Loads; 2] {
    let (a_x, a_y) = script.accelerations_m_s2(t_s);
    let pitch = car.pitch_n_per_m_s2 * a_x;
    [0, 1].map(|i| {
        let x = if i == 0 {
            distance_m
        } else {
            distance_m - car.wheelbase_m
        };
        let (left, right) = road.heights_m(x);
        Loads {
            road_left_m: left,
            road_right_m: right,
            roll_moment_nm: axles[i].sprung_mass_kg * a_y * axles[i].roll_arm_m,
            // Braking (a_x < 0) pushes the front down and lifts the rear.
            heave_force_n: if i == 0 { pitch } else { -pitch },
        }
    })
}

/// The fixed-step loop: samples the state at every step the recorder asks for, then
/// advances both axles by one RK4 step.
fn integrate(
    axles: &[AxleModel; 2],
    car: &Car,
    script: &Script,
    road: &road::Road,
    duration_s: f64,
    recorder: &mut Recorder,
) -> Result<(), SimError> {
    let dt = 1.0 / INTEGRATION_RATE_HZ;
    let steps = (duration_s * INTEGRATION_RATE_HZ).round() as u64;
    // Start in static equilibrium on the road under each axle.
    let mut states: [State; 2] = [0, 1].map(|i| {
        let x = if i == 0 { 0.0 } else { -car.wheelbase_m };
        let (l, r) = road.heights_m(x);
        [
            0.5 * (l + r),
            (l - r) / axles[i].track_m,
            l,
            r,
            0.0,
            0.0,
            0.0,
            0.0,
        ]
    });
    let mut distance_m = 0.0;
    for step in 0..=steps {
        let t = step as f64 * dt;
        let loads = loads_at(axles, car, script, road, t, distance_m);
        recorder.sample(step, axles, &states, &loads, car, script);
        if step == steps {
            break;
        }
        // Distance at the middle and end of the step from the speed (Simpson's rule).
        let (v0, v_mid, v1) = (
            script.speed_m_s(t),
            script.speed_m_s(t + 0.5 * dt),
            script.speed_m_s(t + dt),
        );
        let distance_mid = distance_m + dt * (5.0 * v0 + 8.0 * v_mid - v1) / 24.0;
        let distance_end = distance_m + dt * (v0 + 4.0 * v_mid + v1) / 6.0;
        let loads_mid = loads_at(axles, car, script, road, t + 0.5 * dt, distance_mid);
        let loads_end = loads_at(axles, car, script, road, t + dt, distance_end);
        for i in 0..2 {
            axles[i].rk4_step(
                &mut states[i],
                dt,
                [&loads[i], &loads_mid[i], &loads_end[i]],
            );
        }
        if !states.iter().flatten().all(|x| x.is_finite()) {
            return Err(SimError::Unstable { time_s: t + dt });
        }
        distance_m = distance_end;
    }
    Ok(())
}

/// A sampling schedule: sample `j` at nominal time `j / rate`, taken at the nearest step.
struct Schedule {
    rate_hz: f64,
    next: u64,
}

impl Schedule {
    fn new(rate_hz: f64) -> Schedule {
        Schedule { rate_hz, next: 0 }
    }

    /// The nominal time (µs from t = 0) of the next sample when it is due at `step`.
    fn due(&mut self, step: u64) -> Option<u64> {
        let due_step = (self.next as f64 / self.rate_hz * INTEGRATION_RATE_HZ).round() as u64;
        if due_step == step {
            let us = (self.next as f64 * 1e6 / self.rate_hz).round() as u64;
            self.next += 1;
            Some(us)
        } else {
            None
        }
    }
}

/// Puts frames on the bus: jitter, drops, counts.
struct Bus {
    rng: Rng,
    frames: Vec<CanFrame>,
    dropped: u64,
}

impl Bus {
    fn send(&mut self, nominal_us: u64, id: u16, (data, len): ([u8; 8], u8)) {
        let jitter_us = (self.rng.uniform() * f64::from(JITTER_US_MAX)) as u64;
        if self.rng.uniform() < DROP_PROBABILITY {
            self.dropped += 1;
            return;
        }
        self.frames.push(CanFrame {
            timestamp_ns: (START_EPOCH_S * 1_000_000 + nominal_us + jitter_us) * 1000,
            id,
            len,
            data,
        });
    }
}

/// Corner pot signals, `[axle][side]`.
const CORNER_SIGNALS: [[&str; 2]; 2] = [["pot_fl", "pot_fr"], ["pot_rl", "pot_rr"]];
const HEAVE_SIGNALS: [&str; 2] = ["pot_heave_front", "pot_heave_rear"];

/// A pot reading in ADC counts: 12 bits over the stroke, saturated.
fn pot_counts(displacement_mm: f64) -> u16 {
    (displacement_mm / can::POT_MM_PER_COUNT)
        .round()
        .clamp(0.0, f64::from(can::POT_ADC_COUNTS - 1)) as u16
}

/// The sensors and the truth, fed the state at every step.
struct Recorder {
    layout: can::Layout,
    bus: Bus,
    pot_rng: Rng,
    imu_rng: Rng,
    pots: Schedule,
    imu: Schedule,
    vehicle: Schedule,
    segments: Vec<Segment>,
    segment_cursor: usize,
    /// Per condition (`Condition as usize`) and, last, all samples.
    sums: [ConditionSums; Condition::ALL.len() + 1],
    /// Roll over steady apexes: `(sum(angle a), sum(a^2))`, `[axle][body, suspension]`,
    /// angle in deg, a in g.
    gradient: [[(f64, f64); 2]; 2],
}

const ALL: usize = Condition::ALL.len();

impl Recorder {
    fn new(settings: &SimSettings, axles: &[AxleModel; 2], segments: &[Segment]) -> Recorder {
        let frames_expected = settings.duration_s
            * (2.0 * settings.pot_rate_hz + 2.0 * settings.imu_rate_hz + VEHICLE_RATE_HZ);
        Recorder {
            layout: can::Layout {
                heave_front: axles[0].heave_damper.is_some(),
                heave_rear: axles[1].heave_damper.is_some(),
            },
            bus: Bus {
                rng: Rng::new(settings.seed, Stream::Timing),
                frames: Vec::with_capacity(frames_expected as usize + 16),
                dropped: 0,
            },
            pot_rng: Rng::new(settings.seed, Stream::PotNoise),
            imu_rng: Rng::new(settings.seed, Stream::ImuNoise),
            pots: Schedule::new(settings.pot_rate_hz),
            imu: Schedule::new(settings.imu_rate_hz),
            vehicle: Schedule::new(VEHICLE_RATE_HZ),
            segments: segments.to_vec(),
            segment_cursor: 0,
            sums: [ConditionSums::default(); ALL + 1],
            gradient: [[(0.0, 0.0); 2]; 2],
        }
    }

    fn sample(
        &mut self,
        step: u64,
        axles: &[AxleModel; 2],
        states: &[State; 2],
        loads: &[Loads; 2],
        car: &Car,
        script: &Script,
    ) {
        while let Some(nominal_us) = self.pots.due(step) {
            self.pots_and_truth(nominal_us, axles, states, script);
        }
        while let Some(nominal_us) = self.imu.due(step) {
            self.imu_frames(nominal_us, axles, states, loads, car, script);
        }
        while let Some(nominal_us) = self.vehicle.due(step) {
            let drive = script.drive(nominal_us as f64 * 1e-6);
            let words = [
                can::raw_u16(drive.speed_m_s * 3.6, can::SPEED_FACTOR_KMH),
                can::raw_i16(drive.steering_deg, can::STEERING_FACTOR_DEG) as u16,
                can::raw_u16(drive.brake_pressure_bar, can::BRAKE_FACTOR_BAR),
                can::raw_u16(drive.throttle_pct, can::THROTTLE_FACTOR_PCT),
            ];
            self.bus
                .send(nominal_us, can::VEHICLE_ID, can::le_words(&words));
        }
    }

    fn segment_at(&mut self, t_s: f64) -> Option<Segment> {
        while self.segment_cursor + 1 < self.segments.len()
            && self.segments[self.segment_cursor].end_s <= t_s
        {
            self.segment_cursor += 1;
        }
        self.segments.get(self.segment_cursor).copied()
    }

    fn pots_and_truth(
        &mut self,
        nominal_us: u64,
        axles: &[AxleModel; 2],
        states: &[State; 2],
        script: &Script,
    ) {
        let t_s = nominal_us as f64 * 1e-6;
        let segment = self.segment_at(t_s);
        let mut corner_words = [0u16; 4];
        let mut heave_words = Vec::with_capacity(2);
        for (i, axle) in axles.iter().enumerate() {
            let s = axle.suspension(&states[i]);
            let mr = axle.corner_damper_motion_ratio;
            for side in 0..2 {
                let mm = s.travel_m[side] / mr * 1000.0
                    + CORNER_POT_OFFSET_MM
                    + POT_NOISE_MM_RMS * self.pot_rng.normal();
                corner_words[2 * i + side] = pot_counts(mm);
            }
            if let Some(heave) = &axle.heave_damper {
                let s_h = 0.5 * (s.travel_m[0] + s.travel_m[1]);
                let mm = s_h / heave.motion_ratio * 1000.0
                    + HEAVE_POT_OFFSET_MM
                    + POT_NOISE_MM_RMS * self.pot_rng.normal();
                heave_words.push(pot_counts(mm));
            }
            self.accumulate(i, axle, &s, segment.map(|s| s.condition));
            if let Some(seg) = segment.filter(|seg| seg.condition == Condition::Apex) {
                // Steady part only: each apex less its first second.
                if t_s >= seg.start_s + 1.0 {
                    let a_g = script.accelerations_m_s2(t_s).1 / G;
                    let body_deg = states[i][1].to_degrees();
                    let suspension_deg =
                        ((s.travel_m[1] - s.travel_m[0]) / axle.track_m).to_degrees();
                    for (k, angle) in [body_deg, suspension_deg].into_iter().enumerate() {
                        self.gradient[i][k].0 += angle * a_g;
                        self.gradient[i][k].1 += a_g * a_g;
                    }
                }
            }
        }
        self.bus
            .send(nominal_us, can::SHOCK_POTS_ID, can::le_words(&corner_words));
        if !heave_words.is_empty() {
            self.bus
                .send(nominal_us, can::HEAVE_POTS_ID, can::le_words(&heave_words));
        }
    }

    /// The truth's sums: true damper velocities and forces (damping.md, "Effective
    /// damping measured from a log").
    fn accumulate(
        &mut self,
        i: usize,
        axle: &AxleModel,
        s: &model::Suspension,
        condition: Option<Condition>,
    ) {
        let mr = axle.corner_damper_motion_ratio;
        let heave_mr = axle.heave_damper.as_ref().map(|h| h.motion_ratio);
        let v_w = s.travel_velocity_m_s;
        let f_w = [s.damper_force_n[0] / mr, s.damper_force_n[1] / mr];
        let f3_w = heave_mr.map_or(0.0, |m| s.heave_damper_force_n / m);
        let v_h = 0.5 * (v_w[0] + v_w[1]);
        let roll_rate = (v_w[0] - v_w[1]) / axle.track_m;
        let moment = (f_w[0] - f_w[1]) * 0.5 * axle.track_m;
        for index in [condition.map(|c| c as usize), Some(ALL)]
            .into_iter()
            .flatten()
        {
            let c = &mut self.sums[index];
            if i == 0 {
                c.samples += 1;
            }
            for side in 0..2 {
                truth::add_damper(
                    &mut c.corners[i][side],
                    s.damper_force_n[side],
                    s.damper_velocity_m_s[side],
                );
            }
            if heave_mr.is_some() {
                truth::add_damper(
                    &mut c.heave_dampers[i],
                    s.heave_damper_force_n,
                    s.heave_damper_velocity_m_s,
                );
            }
            c.heave_mode[i].add(f_w[0] + f_w[1] + f3_w, v_h);
            c.roll_mode[i].add(moment, roll_rate);
        }
    }

    fn imu_frames(
        &mut self,
        nominal_us: u64,
        axles: &[AxleModel; 2],
        states: &[State; 2],
        loads: &[Loads; 2],
        car: &Car,
        script: &Script,
    ) {
        let drive = script.drive(nominal_us as f64 * 1e-6);
        let heave_accel = [0, 1].map(|i| axles[i].accelerations(&states[i], &loads[i])[0]);
        let w = car.front_weight;
        let vertical = w * heave_accel[0] + (1.0 - w) * heave_accel[1];
        let roll_rate = w * states[0][5] + (1.0 - w) * states[1][5];
        let rng = &mut self.imu_rng;
        let mut noisy = |value: f64, bias: f64, sd: f64| value + bias + sd * rng.normal();
        let ax = noisy(drive.a_x_m_s2, ACCEL_BIAS_M_S2[0], ACCEL_NOISE_M_S2_RMS);
        let ay = noisy(drive.a_y_m_s2, ACCEL_BIAS_M_S2[1], ACCEL_NOISE_M_S2_RMS);
        let az = noisy(G + vertical, ACCEL_BIAS_M_S2[2], ACCEL_NOISE_M_S2_RMS);
        let yaw = noisy(
            drive.yaw_rate_rad_s.to_degrees(),
            GYRO_BIAS_DEG_S[0],
            GYRO_NOISE_DEG_S_RMS,
        );
        let roll = noisy(
            roll_rate.to_degrees(),
            GYRO_BIAS_DEG_S[1],
            GYRO_NOISE_DEG_S_RMS,
        );
        let words = [ax, ay, az].map(|a| can::raw_i16(a, can::ACCEL_FACTOR) as u16);
        self.bus
            .send(nominal_us, can::IMU_ACCEL_ID, can::le_words(&words));
        let mut gyro = [0u8; 8];
        // Yaw rate big-endian (Motorola), roll rate little-endian.
        gyro[0..2].copy_from_slice(&can::raw_i16(yaw, can::GYRO_FACTOR).to_be_bytes());
        gyro[2..4].copy_from_slice(&can::raw_i16(roll, can::GYRO_FACTOR).to_le_bytes());
        self.bus.send(nominal_us, can::IMU_GYRO_ID, (gyro, 4));
    }
}

fn effective(
    sums: &[ConditionSums; ALL + 1],
    axles: &[AxleModel; 2],
    design: &Design,
    pot_rate_hz: f64,
) -> BTreeMap<String, truth::ConditionEffective> {
    let norms = [AxleId::Front, AxleId::Rear].map(|id| {
        let axle = &axles[id as usize];
        Normalisation {
            corner_motion_ratio: axle.corner_damper_motion_ratio,
            heave_motion_ratio: axle.heave_damper.as_ref().map(|h| h.motion_ratio),
            critical_ns_per_m: axle_design(design, id).critical_damping_ns_per_m,
            critical_roll_nms_per_rad: axle_design(design, id).critical_roll_damping_nms_per_rad,
        }
    });
    let mut out = BTreeMap::new();
    for condition in Condition::ALL {
        let s = &sums[condition as usize];
        if s.samples > 0 {
            out.insert(
                condition.as_str().to_owned(),
                s.effective(&norms, pot_rate_hz),
            );
        }
    }
    out.insert("all".to_owned(), sums[ALL].effective(&norms, pot_rate_hz));
    out
}

/// Modes with the dampers linearised at their energy-equivalent coefficients (both
/// directions pooled) over the slalom, or over everything without a slalom.
fn modal_truth(
    sums: &[ConditionSums; ALL + 1],
    axles: &[AxleModel; 2],
) -> PerAxle<truth::ModalTruth> {
    let slalom = Condition::Slalom as usize;
    let (index, over) = if sums[slalom].samples > 0 {
        (slalom, "slalom")
    } else {
        (ALL, "all")
    };
    let s = &sums[index];
    per_axle(|id| {
        let i = id as usize;
        let pooled = |dampers: &[&truth::DamperSums]| {
            let (fv, v2) = dampers
                .iter()
                .flat_map(|d| d.iter())
                .fold((0.0, 0.0), |(fv, v2), x| (fv + x.fv, v2 + x.v2));
            if v2 > 0.0 {
                fv / v2
            } else {
                0.0
            }
        };
        let corner = pooled(&[&s.corners[i][0], &s.corners[i][1]]);
        let heave = axles[i]
            .heave_damper
            .as_ref()
            .map(|_| pooled(&[&s.heave_dampers[i]]));
        let modes = modal::axle_modes(
            &axles[i],
            modal::LinearDampers {
                corner_ns_per_m: corner,
                heave_ns_per_m: heave.unwrap_or(0.0),
            },
        );
        truth::ModalTruth {
            modes,
            linearised_over: over.to_owned(),
            corner_damper_ns_per_m: corner,
            heave_damper_ns_per_m: heave,
        }
    })
}

fn channels(axles: &[AxleModel; 2], layout: can::Layout) -> truth::Channels {
    let pot = |message: &str, id: u16, signal: &str, motion_ratio: f64, offset_mm: f64| {
        truth::PotChannel {
            message: message.to_owned(),
            id,
            signal: signal.to_owned(),
            motion_ratio,
            offset_mm,
            stroke_mm: can::POT_STROKE_MM,
            mm_per_count: can::POT_MM_PER_COUNT,
        }
    };
    let corner_pots = truth::Corners::from_fn(|a, side| {
        pot(
            "SHOCK_POTS",
            can::SHOCK_POTS_ID,
            CORNER_SIGNALS[a][side],
            axles[a].corner_damper_motion_ratio,
            CORNER_POT_OFFSET_MM,
        )
    });
    let heave = |i: usize, fitted: bool| {
        axles[i].heave_damper.as_ref().filter(|_| fitted).map(|h| {
            pot(
                "HEAVE_POTS",
                can::HEAVE_POTS_ID,
                HEAVE_SIGNALS[i],
                h.motion_ratio,
                HEAVE_POT_OFFSET_MM,
            )
        })
    };
    let signals = [
        ("accel_longitudinal", "IMU_ACCEL.imu_ax"),
        ("accel_lateral", "IMU_ACCEL.imu_ay"),
        ("accel_vertical", "IMU_ACCEL.imu_az"),
        ("yaw_rate", "IMU_GYRO.imu_yaw_rate"),
        ("roll_rate", "IMU_GYRO.imu_roll_rate"),
        ("speed", "VEHICLE.speed"),
        ("steering_angle", "VEHICLE.steering_angle"),
        ("brake_pressure", "VEHICLE.brake_pressure"),
        ("throttle", "VEHICLE.throttle"),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_owned(), v.to_owned()))
    .collect();
    truth::Channels {
        corner_pots,
        heave_pots: PerAxle {
            front: heave(0, layout.heave_front),
            rear: heave(1, layout.heave_rear),
        },
        signals,
    }
}

fn pot_notes(channels: &truth::Channels) -> Vec<can::PotNote> {
    let mut notes = Vec::new();
    for (name, channel) in channels.corner_pots.iter() {
        notes.push(can::PotNote {
            signal: channel.signal.clone(),
            text: format!(
                "{name} corner damper travel + {} mm (compression increases); damper motion ratio {}",
                channel.offset_mm, channel.motion_ratio
            ),
        });
    }
    for (axle, channel) in [
        ("front", &channels.heave_pots.front),
        ("rear", &channels.heave_pots.rear),
    ] {
        if let Some(channel) = channel {
            notes.push(can::PotNote {
                signal: channel.signal.clone(),
                text: format!(
                    "{axle} heave damper travel + {} mm (compression increases); motion ratio {}",
                    channel.offset_mm, channel.motion_ratio
                ),
            });
        }
    }
    notes
}

fn parameters(a: &AxleModel, axle_design: &AxleDesign) -> truth::AxleParameters {
    truth::AxleParameters {
        sprung_mass_kg: a.sprung_mass_kg,
        corner_unsprung_mass_kg: a.corner_unsprung_mass_kg,
        roll_inertia_kg_m2: a.roll_inertia_kg_m2,
        track_m: a.track_m,
        corner_wheel_rate_n_per_m: a.corner_wheel_rate_n_per_m,
        heave_spring_rate_at_wheels_n_per_m: a.heave_spring_rate_n_per_m,
        anti_roll_bar_nm_per_rad: a.anti_roll_bar_nm_per_rad,
        tyre_rate_n_per_m: a.tyre_rate_n_per_m,
        roll_arm_m: a.roll_arm_m,
        corner_damper_motion_ratio: a.corner_damper_motion_ratio,
        heave_damper_motion_ratio: a.heave_damper.as_ref().map(|h| h.motion_ratio),
        critical_damping_ns_per_m: axle_design.critical_damping_ns_per_m,
        critical_roll_damping_nms_per_rad: axle_design.critical_roll_damping_nms_per_rad,
    }
}

/// Static roll per g of the linear axle model, deg/g: (body to road, suspension).
pub(crate) fn static_roll_per_g_deg(axle: &AxleModel) -> (f64, f64) {
    // Roll half at rest: [T^2/2 k_d, -T k_d; -T/2 k_d, k_d + k_t] [phi; w] = [M; 0].
    let t = axle.track_m;
    let k_d = axle.corner_wheel_rate_n_per_m + 2.0 * axle.anti_roll_bar_nm_per_rad / (t * t);
    let k_t = axle.tyre_rate_n_per_m;
    let moment = axle.sprung_mass_kg * G * axle.roll_arm_m;
    let (a, b, c, d) = (0.5 * t * t * k_d, -t * k_d, -0.5 * t * k_d, k_d + k_t);
    let det = a * d - b * c;
    let phi = d * moment / det;
    let w = -c * moment / det;
    // Suspension roll (s_r - s_l)/T = -2 (w - phi T/2) / T.
    let suspension = -2.0 * (w - 0.5 * phi * t) / t;
    (phi.to_degrees(), suspension.to_degrees())
}
