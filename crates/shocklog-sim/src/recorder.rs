//! The sensors fed the state at every step: pots, IMU and the vehicle channels sampled at
//! their rates with noise and bias, frames put on the bus late by a jitter and now and
//! then lost; and the truth's sums fed from the same samples.

use crate::can::{self, CanFrame};
use crate::car::Car;
use crate::model::{AxleModel, Loads, State};
use crate::rng::{Rng, Stream};
use crate::scenario::{Script, Segment};
use crate::settings::SimSettings;
use crate::sums::TruthSums;
use crate::timing::{INTEGRATION_RATE_HZ, START_EPOCH_S, VEHICLE_RATE_HZ};
use shocklog_vehicle::units::G;
use shocklog_vehicle::PerAxle;
use std::collections::BTreeMap;

/// Pot reading at static ride height, corner dampers, mm.
pub(crate) const CORNER_POT_OFFSET_MM: f64 = 25.0;
/// Pot reading at static ride height, heave dampers, mm.
pub(crate) const HEAVE_POT_OFFSET_MM: f64 = 30.0;
/// Accelerometer white noise (the sensor's own), m/s^2 rms.
pub(crate) const ACCEL_NOISE_M_S2_RMS: f64 = 0.05;
/// Chassis vibration on the accelerometer while driving, m/s^2 rms per axis: broadband
/// above [`VIBRATION_HIGH_PASS_HZ`] (engine, wheel hop and structure; the car's own
/// motion below is the model's). The rate of a 0.1 s-smoothed a_y then has about
/// 2.5 g/s rms, as on a real FS log.
pub(crate) const DRIVING_VIBRATION_M_S2_RMS: f64 = 2.0 * G;
/// The vibration is white noise through two first-order high-passes at this, Hz.
pub(crate) const VIBRATION_HIGH_PASS_HZ: f64 = 2.0;
/// Engine vibration at a standstill, m/s^2 rms per axis.
pub(crate) const IDLE_VIBRATION_M_S2_RMS: f64 = 0.15 * G;
/// Speed at which the driving vibration is reached (it grows with speed below), m/s.
const VIBRATION_FULL_SPEED_M_S: f64 = 10.0;
/// Static tilt of the IMU: pitched nose-up so a_x reads about -0.10 g at rest, rad.
pub(crate) const IMU_PITCH_RAD: f64 = -0.1;
/// Static roll tilt of the IMU: a_y reads about +0.02 g at rest, rad.
pub(crate) const IMU_ROLL_RAD: f64 = 0.02;
/// Gyro white noise, deg/s rms.
pub(crate) const GYRO_NOISE_DEG_S_RMS: f64 = 0.1;
/// Constant accelerometer bias (ax, ay, az), m/s^2.
pub(crate) const ACCEL_BIAS_M_S2: [f64; 3] = [0.03, -0.04, 0.05];
/// Constant gyro bias (yaw, roll), deg/s.
pub(crate) const GYRO_BIAS_DEG_S: [f64; 2] = [0.2, -0.15];
/// Frames are late by a uniform 0 .. this many microseconds.
pub(crate) const JITTER_US_MAX: u32 = 100;

/// Vibration on each accelerometer axis at a speed, m/s^2 rms: the engine's at rest,
/// growing with speed to the driving level.
pub(crate) fn vibration_m_s2_rms(speed_m_s: f64) -> f64 {
    let share = (speed_m_s / VIBRATION_FULL_SPEED_M_S).clamp(0.0, 1.0);
    IDLE_VIBRATION_M_S2_RMS.hypot(share * DRIVING_VIBRATION_M_S2_RMS)
}

/// Unit-variance band-limited noise: white noise through two first-order high-passes,
/// rescaled so its variance is one.
#[derive(Clone, Copy, Debug)]
struct Vibration {
    alpha: f64,
    gain: f64,
    input: [f64; 2],
    output: [f64; 2],
}

impl Vibration {
    fn new(rate_hz: f64) -> Vibration {
        let alpha = 1.0 / (1.0 + 2.0 * std::f64::consts::PI * VIBRATION_HIGH_PASS_HZ / rate_hz);
        // Variance of white noise through one stage: 2 / (1 + alpha) * alpha^2 (the
        // difference of two samples, fed back); two stages, found numerically below.
        let mut v = Vibration {
            alpha,
            gain: 1.0,
            input: [0.0; 2],
            output: [0.0; 2],
        };
        let mut rng = Rng::new(0, Stream::ImuNoise);
        let n = 200_000;
        let sum: f64 = (0..n).map(|_| v.next(rng.normal()).powi(2)).sum();
        v.gain = (n as f64 / sum).sqrt();
        v.input = [0.0; 2];
        v.output = [0.0; 2];
        v
    }

    fn next(&mut self, white: f64) -> f64 {
        let mut x = white;
        for stage in 0..2 {
            let y = self.alpha * (self.output[stage] + x - self.input[stage]);
            self.input[stage] = x;
            self.output[stage] = y;
            x = y;
        }
        self.gain * x
    }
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
pub(crate) struct Bus {
    rng: Rng,
    /// The frames that arrived, in the order sent (jitter may reorder their times).
    pub(crate) frames: Vec<CanFrame>,
    /// Frames lost.
    pub(crate) dropped: u64,
    /// Probability that a frame is lost.
    drop_rate: f64,
    /// Per CAN ID: (frames sent, frames lost).
    pub(crate) per_id: BTreeMap<u16, (u64, u64)>,
}

impl Bus {
    /// Sends a frame sampled at `nominal_us` from t = 0: late by the jitter, or lost.
    fn send(&mut self, nominal_us: u64, id: u16, (data, len): ([u8; 8], u8)) {
        let jitter_us = (self.rng.uniform() * f64::from(JITTER_US_MAX)) as u64;
        let counts = self.per_id.entry(id).or_default();
        counts.0 += 1;
        if self.rng.uniform() < self.drop_rate {
            self.dropped += 1;
            counts.1 += 1;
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

/// A pot reading in ADC counts: 12 bits over the stroke, saturated.
fn pot_counts(displacement_mm: f64) -> u16 {
    (displacement_mm / can::POT_MM_PER_COUNT)
        .round()
        .clamp(0.0, f64::from(can::POT_ADC_COUNTS - 1)) as u16
}

/// The sensors and the truth, fed the state at every step.
pub(crate) struct Recorder {
    /// Which heave pots the frames carry.
    pub(crate) layout: can::Layout,
    /// The frames sent so far.
    pub(crate) bus: Bus,
    pot_rng: Rng,
    /// White noise on every pot reading, mm rms.
    pot_noise_mm_rms: f64,
    imu_rng: Rng,
    /// The accelerometer vibration's high-pass states, per axis.
    vibration: [Vibration; 3],
    pots: Schedule,
    imu: Schedule,
    vehicle: Schedule,
    segments: Vec<Segment>,
    segment_cursor: usize,
    /// The truth's sums from the same samples as the pots.
    pub(crate) truth: TruthSums,
}

impl Recorder {
    /// Sensors at the settings' rates, seeded from the settings' seed.
    pub(crate) fn new(
        settings: &SimSettings,
        axles: &PerAxle<AxleModel>,
        segments: &[Segment],
    ) -> Recorder {
        let frames_expected = settings.duration_s
            * (2.0 * settings.pot_rate_hz + 2.0 * settings.imu_rate_hz + VEHICLE_RATE_HZ);
        Recorder {
            layout: can::Layout {
                heave_front: axles.front.heave_damper.is_some(),
                heave_rear: axles.rear.heave_damper.is_some(),
            },
            bus: Bus {
                rng: Rng::new(settings.seed, Stream::Timing),
                frames: Vec::with_capacity(frames_expected as usize + 16),
                dropped: 0,
                drop_rate: settings.drop_rate,
                per_id: BTreeMap::new(),
            },
            pot_rng: Rng::new(settings.seed, Stream::PotNoise),
            pot_noise_mm_rms: settings.pot_noise_mm_rms,
            imu_rng: Rng::new(settings.seed, Stream::ImuNoise),
            vibration: [Vibration::new(settings.imu_rate_hz); 3],
            pots: Schedule::new(settings.pot_rate_hz),
            imu: Schedule::new(settings.imu_rate_hz),
            vehicle: Schedule::new(VEHICLE_RATE_HZ),
            segments: segments.to_vec(),
            segment_cursor: 0,
            truth: TruthSums::new(),
        }
    }

    /// Takes every sample due at integration step `step` from the states and loads of
    /// both axles at that step.
    pub(crate) fn sample(
        &mut self,
        step: u64,
        axles: &PerAxle<AxleModel>,
        states: &PerAxle<State>,
        loads: &PerAxle<Loads>,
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

    /// The script's segment at a time; samples come in time order, so a cursor moves on.
    fn segment_at(&mut self, t_s: f64) -> Option<Segment> {
        while self.segment_cursor + 1 < self.segments.len()
            && self.segments[self.segment_cursor].end_s <= t_s
        {
            self.segment_cursor += 1;
        }
        self.segments.get(self.segment_cursor).copied()
    }

    /// One pot sample: the `SHOCK_POTS` and `HEAVE_POTS` frames, and the same instant
    /// into the truth's sums.
    fn pots_and_truth(
        &mut self,
        nominal_us: u64,
        axles: &PerAxle<AxleModel>,
        states: &PerAxle<State>,
        script: &Script,
    ) {
        let t_s = nominal_us as f64 * 1e-6;
        let segment = self.segment_at(t_s);
        let mut corner_words = PerAxle::<[u16; 2]>::default();
        let mut heave_words = Vec::with_capacity(2);
        for (id, axle) in axles.iter() {
            let s = axle.suspension(&states[id]);
            let mr = axle.corner_damper_motion_ratio;
            for side in 0..2 {
                let mm = s.travel_m[side] / mr * 1000.0
                    + CORNER_POT_OFFSET_MM
                    + self.pot_noise_mm_rms * self.pot_rng.normal();
                corner_words[id][side] = pot_counts(mm);
            }
            if let Some(heave) = &axle.heave_damper {
                let s_h = 0.5 * (s.travel_m[0] + s.travel_m[1]);
                let mm = s_h / heave.motion_ratio * 1000.0
                    + HEAVE_POT_OFFSET_MM
                    + self.pot_noise_mm_rms * self.pot_rng.normal();
                heave_words.push(pot_counts(mm));
            }
            self.truth.add(id, axle, &s, segment.map(|s| s.condition));
            if let Some(seg) = segment.filter(|seg| seg.condition.is_apex()) {
                // Steady part only: each apex less its first second.
                if t_s >= seg.start_s + 1.0 {
                    let a_g = script.accelerations_m_s2(t_s).1 / G;
                    let body_deg = states[id][1].to_degrees();
                    let suspension_deg =
                        ((s.travel_m[1] - s.travel_m[0]) / axle.track_m).to_degrees();
                    self.truth
                        .add_steady_roll(id, [body_deg, suspension_deg], a_g);
                }
            }
        }
        self.bus.send(
            nominal_us,
            can::SHOCK_POTS_ID,
            can::le_words([corner_words.front, corner_words.rear].as_flattened()),
        );
        if !heave_words.is_empty() {
            self.bus
                .send(nominal_us, can::HEAVE_POTS_ID, can::le_words(&heave_words));
        }
    }

    /// One IMU sample: the `IMU_ACCEL` and `IMU_GYRO` frames, at the CG.
    fn imu_frames(
        &mut self,
        nominal_us: u64,
        axles: &PerAxle<AxleModel>,
        states: &PerAxle<State>,
        loads: &PerAxle<Loads>,
        car: &Car,
        script: &Script,
    ) {
        let drive = script.drive(nominal_us as f64 * 1e-6);
        let heave_accel =
            PerAxle::from_fn(|id| axles[id].accelerations(&states[id], &loads[id])[0]);
        let w = car.front_weight;
        let vertical = w * heave_accel.front + (1.0 - w) * heave_accel.rear;
        let roll_rate = w * states.front[5] + (1.0 - w) * states.rear[5];
        let shake = vibration_m_s2_rms(drive.speed_m_s);
        let vibration: [f64; 3] = std::array::from_fn(|axis| {
            let white = self.imu_rng.normal();
            shake * self.vibration[axis].next(white)
        });
        let rng = &mut self.imu_rng;
        let mut noisy = |value: f64, bias: f64, sd: f64| value + bias + sd * rng.normal();
        let accel_sd = ACCEL_NOISE_M_S2_RMS;
        // The tilted sensor sees a share of gravity (and of the vertical acceleration)
        // on its horizontal axes.
        let up = G + vertical;
        let ax = noisy(
            drive.a_x_m_s2 + IMU_PITCH_RAD.sin() * up + vibration[0],
            ACCEL_BIAS_M_S2[0],
            accel_sd,
        );
        let ay = noisy(
            drive.a_y_m_s2 + IMU_ROLL_RAD.sin() * up + vibration[1],
            ACCEL_BIAS_M_S2[1],
            accel_sd,
        );
        let az = noisy(up + vibration[2], ACCEL_BIAS_M_S2[2], accel_sd);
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
