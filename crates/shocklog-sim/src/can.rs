//! The CAN side of a simulated session: frames, the message layout, the DBC that
//! describes it, and the candump `-l` text.
//!
//! | id | message | signals |
//! |---|---|---|
//! | 0x100 | `SHOCK_POTS` | `pot_fl`, `pot_fr`, `pot_rl`, `pot_rr`: 4 x u16 LE, ADC counts, 75/4096 mm |
//! | 0x101 | `HEAVE_POTS` | `pot_heave_front`, `pot_heave_rear` (those fitted), as above |
//! | 0x110 | `IMU_ACCEL` | `imu_ax`, `imu_ay`, `imu_az`: i16 LE, 0.001 m/s^2 |
//! | 0x111 | `IMU_GYRO` | `imu_yaw_rate`: i16 **big-endian**, 0.01 deg/s; `imu_roll_rate`: i16 LE |
//! | 0x120 | `VEHICLE` | `speed`: u16 0.01 km/h; `steering_angle`: i16 0.1 deg; `brake_pressure`: u16 0.01 bar; `throttle`: u16 0.1 % |

use shocklog_vehicle::PerAxle;
use std::fmt::Write as _;
use std::io::Write;

/// One CAN frame of a session (classic CAN, standard 11-bit id).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CanFrame {
    /// Absolute time, ns since the Unix epoch (a whole number of microseconds).
    pub timestamp_ns: u64,
    /// Standard identifier (11 bits).
    pub id: u16,
    /// Data length, 0..=8.
    pub len: u8,
    /// Data bytes; those past `len` are zero.
    pub data: [u8; 8],
}

impl CanFrame {
    /// The data bytes.
    pub(crate) fn payload(&self) -> &[u8] {
        &self.data[..usize::from(self.len.min(8))]
    }

    /// Absolute time in seconds since the epoch.
    #[cfg(test)]
    pub(crate) fn time_s(&self) -> f64 {
        self.timestamp_ns as f64 * 1e-9
    }
}

/// `SHOCK_POTS`: the four corner pots.
pub(crate) const SHOCK_POTS_ID: u16 = 0x100;
/// `HEAVE_POTS`: the heave damper pots fitted.
pub(crate) const HEAVE_POTS_ID: u16 = 0x101;
/// `IMU_ACCEL`: ax, ay, az.
pub(crate) const IMU_ACCEL_ID: u16 = 0x110;
/// `IMU_GYRO`: yaw rate (big-endian), roll rate.
pub(crate) const IMU_GYRO_ID: u16 = 0x111;
/// `VEHICLE`: speed, steering, brake pressure, throttle.
pub(crate) const VEHICLE_ID: u16 = 0x120;

/// The DBC name of a message the simulator sends (`?` for any other ID).
pub(crate) fn message_name(id: u16) -> &'static str {
    match id {
        SHOCK_POTS_ID => "SHOCK_POTS",
        HEAVE_POTS_ID => "HEAVE_POTS",
        IMU_ACCEL_ID => "IMU_ACCEL",
        IMU_GYRO_ID => "IMU_GYRO",
        VEHICLE_ID => "VEHICLE",
        _ => "?",
    }
}

/// Pot stroke, mm: the 12-bit ADC spans it.
pub(crate) const POT_STROKE_MM: f64 = 75.0;
/// Counts of the pot ADC (12 bits).
pub(crate) const POT_ADC_COUNTS: u16 = 4096;
/// One ADC count in mm (exact in decimal: 75/4096).
pub(crate) const POT_MM_PER_COUNT: f64 = POT_STROKE_MM / POT_ADC_COUNTS as f64;
/// IMU acceleration factor, m/s^2 per bit.
pub(crate) const ACCEL_FACTOR: f64 = 0.001;
/// IMU rate factor, deg/s per bit.
pub(crate) const GYRO_FACTOR: f64 = 0.01;
/// `VEHICLE` speed factor, km/h per bit.
pub(crate) const SPEED_FACTOR_KMH: f64 = 0.01;
/// `VEHICLE` steering-wheel angle factor, deg per bit.
pub(crate) const STEERING_FACTOR_DEG: f64 = 0.1;
/// `VEHICLE` brake pressure factor, bar per bit.
pub(crate) const BRAKE_FACTOR_BAR: f64 = 0.01;
/// `VEHICLE` throttle factor, % per bit.
pub(crate) const THROTTLE_FACTOR_PCT: f64 = 0.1;

/// Corner pot signals, `[axle][side]`.
pub(crate) const CORNER_SIGNALS: PerAxle<[&str; 2]> = PerAxle {
    front: ["pot_fl", "pot_fr"],
    rear: ["pot_rl", "pot_rr"],
};
/// Heave pot signals, `[axle]`.
pub(crate) const HEAVE_SIGNALS: PerAxle<&str> = PerAxle {
    front: "pot_heave_front",
    rear: "pot_heave_rear",
};

/// Raw value of a physical value at a factor, rounded and saturated to i16.
pub(crate) fn raw_i16(value: f64, factor: f64) -> i16 {
    (value / factor)
        .round()
        .clamp(f64::from(i16::MIN), f64::from(i16::MAX)) as i16
}

/// Raw value saturated to u16.
pub(crate) fn raw_u16(value: f64, factor: f64) -> u16 {
    (value / factor).round().clamp(0.0, f64::from(u16::MAX)) as u16
}

/// Little-endian 16-bit words from byte 0 on.
pub(crate) fn le_words(words: &[u16]) -> ([u8; 8], u8) {
    let mut data = [0u8; 8];
    for (i, w) in words.iter().take(4).enumerate() {
        data[2 * i..2 * i + 2].copy_from_slice(&w.to_le_bytes());
    }
    (data, (2 * words.len().min(4)) as u8)
}

/// Which heave pots the session carries (front, rear).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Layout {
    pub heave_front: bool,
    pub heave_rear: bool,
}

impl Layout {
    pub(crate) fn heave_pot_signals(&self) -> Vec<&'static str> {
        let mut names = Vec::new();
        if self.heave_front {
            names.push("pot_heave_front");
        }
        if self.heave_rear {
            names.push("pot_heave_rear");
        }
        names
    }
}

/// What the DBC comments say about each pot.
pub(crate) struct PotNote {
    pub signal: String,
    pub text: String,
}

/// The DBC describing the session's frames (cycle times as `GenMsgCycleTime`, ms).
pub(crate) fn dbc_text(
    layout: Layout,
    pot_rate_hz: f64,
    imu_rate_hz: f64,
    vehicle_rate_hz: f64,
    notes: &[PotNote],
) -> String {
    let mut s = String::new();
    s += "VERSION \"shocklog simulate\"\n\nNS_ :\n\tCM_\n\tBA_DEF_\n\tBA_\n\nBS_:\n\nBU_: SIM LOGGER\n\n";
    let pot = |name: &str, start: u32| {
        format!(
            " SG_ {name} : {start}|16@1+ ({POT_MM_PER_COUNT},0) [0|{POT_STROKE_MM}] \"mm\" LOGGER\n"
        )
    };
    let _ = writeln!(s, "BO_ {} SHOCK_POTS: 8 SIM", SHOCK_POTS_ID);
    for (i, name) in ["pot_fl", "pot_fr", "pot_rl", "pot_rr"].iter().enumerate() {
        s += &pot(name, 16 * i as u32);
    }
    s += "\n";
    let heave = layout.heave_pot_signals();
    if !heave.is_empty() {
        let _ = writeln!(
            s,
            "BO_ {} HEAVE_POTS: {} SIM",
            HEAVE_POTS_ID,
            2 * heave.len()
        );
        for (i, name) in heave.iter().enumerate() {
            s += &pot(name, 16 * i as u32);
        }
        s += "\n";
    }
    let _ = writeln!(s, "BO_ {} IMU_ACCEL: 6 SIM", IMU_ACCEL_ID);
    for (i, name) in ["imu_ax", "imu_ay", "imu_az"].iter().enumerate() {
        let _ = writeln!(
            s,
            " SG_ {name} : {}|16@1- ({ACCEL_FACTOR},0) [-32.768|32.767] \"m/s^2\" LOGGER",
            16 * i
        );
    }
    s += "\n";
    let _ = writeln!(s, "BO_ {} IMU_GYRO: 4 SIM", IMU_GYRO_ID);
    let _ = writeln!(
        s,
        " SG_ imu_yaw_rate : 7|16@0- ({GYRO_FACTOR},0) [-327.68|327.67] \"deg/s\" LOGGER"
    );
    let _ = writeln!(
        s,
        " SG_ imu_roll_rate : 16|16@1- ({GYRO_FACTOR},0) [-327.68|327.67] \"deg/s\" LOGGER"
    );
    s += "\n";
    let _ = writeln!(s, "BO_ {} VEHICLE: 8 SIM", VEHICLE_ID);
    let _ = writeln!(
        s,
        " SG_ speed : 0|16@1+ ({SPEED_FACTOR_KMH},0) [0|655.35] \"km/h\" LOGGER"
    );
    let _ = writeln!(
        s,
        " SG_ steering_angle : 16|16@1- ({STEERING_FACTOR_DEG},0) [-3276.8|3276.7] \"deg\" LOGGER"
    );
    let _ = writeln!(
        s,
        " SG_ brake_pressure : 32|16@1+ ({BRAKE_FACTOR_BAR},0) [0|655.35] \"bar\" LOGGER"
    );
    let _ = writeln!(
        s,
        " SG_ throttle : 48|16@1+ ({THROTTLE_FACTOR_PCT},0) [0|100] \"%\" LOGGER"
    );
    s += "\n";
    s += "CM_ \"Simulated session written by shocklog simulate; see docs/simulate.md.\";\n";
    for note in notes {
        let id = if note.signal.starts_with("pot_heave") {
            HEAVE_POTS_ID
        } else {
            SHOCK_POTS_ID
        };
        let _ = writeln!(s, "CM_ SG_ {id} {} \"{}\";", note.signal, note.text);
    }
    let comments = [
        (
            IMU_ACCEL_ID,
            "imu_ax",
            "Longitudinal acceleration, forward positive (ISO 8855).",
        ),
        (
            IMU_ACCEL_ID,
            "imu_ay",
            "Lateral acceleration, left positive.",
        ),
        (
            IMU_ACCEL_ID,
            "imu_az",
            "Vertical specific force, up positive (+9.81 at rest).",
        ),
        (
            IMU_GYRO_ID,
            "imu_yaw_rate",
            "Yaw rate, turning left positive; Motorola byte order.",
        ),
        (
            IMU_GYRO_ID,
            "imu_roll_rate",
            "Roll rate, left side rising positive.",
        ),
        (
            VEHICLE_ID,
            "steering_angle",
            "Steering-wheel angle, left positive.",
        ),
    ];
    for (id, signal, text) in comments {
        let _ = writeln!(s, "CM_ SG_ {id} {signal} \"{text}\";");
    }
    s += "\nBA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 65535;\nBA_DEF_DEF_ \"GenMsgCycleTime\" 0;\n";
    let cycle = |rate: f64| (1000.0 / rate).round().max(1.0) as u32;
    let mut messages = vec![(SHOCK_POTS_ID, pot_rate_hz)];
    if !heave.is_empty() {
        messages.push((HEAVE_POTS_ID, pot_rate_hz));
    }
    messages.extend([
        (IMU_ACCEL_ID, imu_rate_hz),
        (IMU_GYRO_ID, imu_rate_hz),
        (VEHICLE_ID, vehicle_rate_hz),
    ]);
    for (id, rate) in messages {
        let _ = writeln!(s, "BA_ \"GenMsgCycleTime\" BO_ {id} {};", cycle(rate));
    }
    s
}

/// Writes frames as `candump -l` lines: `(1765432100.123456) can0 100#0011223344556677`.
pub fn write_candump(frames: &[CanFrame], out: &mut dyn Write) -> std::io::Result<()> {
    let mut line = String::with_capacity(48);
    for frame in frames {
        line.clear();
        let us = frame.timestamp_ns / 1000;
        let _ = write!(
            line,
            "({}.{:06}) can0 {:03X}#",
            us / 1_000_000,
            us % 1_000_000,
            frame.id
        );
        for byte in frame.payload() {
            let _ = write!(line, "{byte:02X}");
        }
        line.push('\n');
        out.write_all(line.as_bytes())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candump_lines_have_the_log_format() {
        let frame = CanFrame {
            timestamp_ns: 1_765_432_100_123_456_000,
            id: 0x100,
            len: 8,
            data: [0x00, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77],
        };
        let short = CanFrame {
            timestamp_ns: 1_765_432_100_000_007_000,
            id: 0x7,
            len: 2,
            data: [0xAB, 0xCD, 0, 0, 0, 0, 0, 0],
        };
        let mut out = Vec::new();
        write_candump(&[frame, short], &mut out).unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "(1765432100.123456) can0 100#0011223344556677\n(1765432100.000007) can0 007#ABCD\n"
        );
    }

    #[test]
    fn raw_values_round_and_saturate() {
        assert_eq!(raw_i16(-1.2345, 0.001), -1235);
        assert_eq!(raw_i16(1e9, 0.001), i16::MAX);
        assert_eq!(raw_u16(-3.0, 0.01), 0);
        let (data, len) = le_words(&[0x1234, 0xABCD]);
        assert_eq!(len, 4);
        assert_eq!(&data[..4], &[0x34, 0x12, 0xCD, 0xAB]);
    }

    #[test]
    fn the_dbc_declares_every_message_and_a_motorola_signal() {
        let dbc = dbc_text(
            Layout {
                heave_front: true,
                heave_rear: false,
            },
            500.0,
            200.0,
            50.0,
            &[],
        );
        assert!(dbc.contains("BO_ 256 SHOCK_POTS: 8 SIM"));
        assert!(dbc.contains("BO_ 257 HEAVE_POTS: 2 SIM"));
        assert!(!dbc.contains("pot_heave_rear"));
        assert!(dbc.contains("imu_yaw_rate : 7|16@0-"));
        assert!(dbc.contains("(0.018310546875,0)"));
        assert!(dbc.contains("BA_ \"GenMsgCycleTime\" BO_ 256 2;"));
    }
}
