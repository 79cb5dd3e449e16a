//! One simulated session: the model built from the vehicle, the run, and the frames, the
//! DBC and the truth gathered from it.

use crate::can::{self, CanFrame, CORNER_SIGNALS, HEAVE_SIGNALS};
use crate::error::SimError;
use crate::model::AxleModel;
use crate::recorder::{
    Recorder, ACCEL_BIAS_M_S2, ACCEL_NOISE_M_S2_RMS, CORNER_POT_OFFSET_MM,
    DRIVING_VIBRATION_M_S2_RMS, GYRO_BIAS_DEG_S, GYRO_NOISE_DEG_S_RMS, HEAVE_POT_OFFSET_MM,
    IDLE_VIBRATION_M_S2_RMS, IMU_PITCH_RAD, IMU_ROLL_RAD, JITTER_US_MAX,
};
use crate::run::Setup;
use crate::settings::SimSettings;
use crate::timing::{INTEGRATION_RATE_HZ, START_EPOCH_S, VEHICLE_RATE_HZ};
use crate::truth::{self, Truth};
use shocklog_vehicle::design::AxleDesign;
use shocklog_vehicle::{AxleId, PerAxle, PerCorner, Vehicle};

/// A simulated session in memory.
#[derive(Clone, Debug)]
pub struct Session {
    /// Every frame, in time order: what `PREFIX.log` holds (and a later MCAP writer).
    pub frames: Vec<CanFrame>,
    /// The DBC describing the frames.
    pub dbc: String,
    /// What is known about the session: segments, damping, modes, channels.
    pub truth: Truth,
    /// The vehicle as simulated (after `--clicks`).
    pub vehicle: Vehicle,
}

/// Simulates a session of the vehicle (with `settings.clicks` applied).
pub fn simulate(vehicle: &Vehicle, settings: &SimSettings) -> Result<Session, SimError> {
    let setup = Setup::new(vehicle, settings)?;
    let mut recorder = Recorder::new(settings, &setup.axles, setup.script.segments());
    setup.run(settings.duration_s, &mut recorder)?;
    let Setup {
        vehicle,
        design,
        axles,
        script,
        ..
    } = setup;

    let Recorder {
        layout,
        bus,
        truth: sums,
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
        clicks: PerAxle::from_fn(|id| truth::AxleClicks {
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
        effective: sums.effective(&axles, &design, settings.pot_rate_hz),
        damper_velocity: sums.damper_velocity(),
        modal: sums.modal(&axles),
        roll_gradient_deg_per_g: sums.roll_gradients(&axles),
        channels,
        sensors: truth::SensorNoise {
            pot_noise_mm_rms: settings.pot_noise_mm_rms,
            pot_adc_bits: 12,
            accel_noise_m_s2_rms: ACCEL_NOISE_M_S2_RMS,
            accel_bias_m_s2: ACCEL_BIAS_M_S2,
            accel_vibration_m_s2_rms: DRIVING_VIBRATION_M_S2_RMS,
            accel_idle_vibration_m_s2_rms: IDLE_VIBRATION_M_S2_RMS,
            imu_tilt_deg: [IMU_PITCH_RAD.to_degrees(), IMU_ROLL_RAD.to_degrees()],
            gyro_noise_deg_s_rms: GYRO_NOISE_DEG_S_RMS,
            gyro_bias_deg_s: GYRO_BIAS_DEG_S,
            timestamp_jitter_us_max: JITTER_US_MAX,
            drop_probability: settings.drop_rate,
            frames_written: frames.len() as u64,
            frames_dropped: bus.dropped,
            messages: bus
                .per_id
                .iter()
                .map(|(&id, &(sent, dropped))| truth::MessageFrames {
                    id,
                    name: can::message_name(id).to_owned(),
                    written: sent - dropped,
                    dropped,
                })
                .collect(),
        },
        model: PerAxle::from_fn(|id| parameters(&axles[id], &design.axles[id])),
    };
    Ok(Session {
        frames,
        dbc,
        truth,
        vehicle,
    })
}

/// The map from DBC signals to what they measure.
fn channels(axles: &PerAxle<AxleModel>, layout: can::Layout) -> truth::Channels {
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
    let corner_pots = PerCorner::from_fn(|corner| {
        let id = corner.axle();
        pot(
            "SHOCK_POTS",
            can::SHOCK_POTS_ID,
            CORNER_SIGNALS[id][corner.side()],
            axles[id].corner_damper_motion_ratio,
            CORNER_POT_OFFSET_MM,
        )
    });
    let heave = |id: AxleId, fitted: bool| {
        axles[id].heave_damper.as_ref().filter(|_| fitted).map(|h| {
            pot(
                "HEAVE_POTS",
                can::HEAVE_POTS_ID,
                HEAVE_SIGNALS[id],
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
            front: heave(AxleId::Front, layout.heave_front),
            rear: heave(AxleId::Rear, layout.heave_rear),
        },
        signals,
    }
}

/// The DBC's comment on each pot fitted.
fn pot_notes(channels: &truth::Channels) -> Vec<can::PotNote> {
    let mut notes = Vec::new();
    for (corner, channel) in channels.corner_pots.iter() {
        let name = corner.as_str();
        notes.push(can::PotNote {
            signal: channel.signal.clone(),
            text: format!(
                "{name} corner damper travel + {} mm (compression increases); damper motion ratio {}",
                channel.offset_mm, channel.motion_ratio
            ),
        });
    }
    for (axle, channel) in channels.heave_pots.iter() {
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

/// The model's parameters of one axle, as the truth reports them.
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
