//! A synthetic bus for benchmarks and large tests: a realistic DBC (four damper pots at
//! 1 kHz, an IMU at 500 Hz, twenty unrelated ECU messages at 100 Hz) and a candump log of
//! any length over it, deterministic for a seed. Not physics: `sim` makes sessions with
//! known damping; this only makes volume.

use std::fmt::Write as _;
use std::io::{self, Write};

/// The DBC of the synthetic bus.
pub fn bench_dbc() -> String {
    let mut dbc = String::from("VERSION \"\"\n\nNS_ :\n\nBS_:\n\nBU_: LOGGER IMU ECU\n\n");
    dbc += "BO_ 256 SHOCK_POTS: 8 LOGGER\n";
    for (i, corner) in ["FL", "FR", "RL", "RR"].iter().enumerate() {
        let _ = writeln!(
            dbc,
            " SG_ {corner} : {}|16@1+ (0.001,0) [0|65.535] \"mm\" Vector__XXX",
            i * 16
        );
    }
    dbc += "\nBO_ 512 IMU_ACCEL: 6 IMU\n";
    dbc += " SG_ AX : 0|16@1- (0.001,0) [-32.768|32.767] \"m/s^2\" Vector__XXX\n";
    dbc += " SG_ AY : 16|16@1- (0.001,0) [-32.768|32.767] \"m/s^2\" Vector__XXX\n";
    dbc += " SG_ AZ : 32|16@1- (0.001,0) [-32.768|32.767] \"m/s^2\" Vector__XXX\n";
    dbc += "\nBO_ 513 IMU_GYRO: 6 IMU\n";
    dbc += " SG_ YAW_RATE : 7|16@0- (0.01,0) [-327.68|327.67] \"deg/s\" Vector__XXX\n";
    dbc += " SG_ ROLL_RATE : 23|16@0- (0.01,0) [-327.68|327.67] \"deg/s\" Vector__XXX\n";
    dbc += " SG_ PITCH_RATE : 39|16@0- (0.01,0) [-327.68|327.67] \"deg/s\" Vector__XXX\n";
    for i in 0..20 {
        let _ = write!(
            dbc,
            "\nBO_ {} ECU_{i:02}: 8 ECU\n \
             SG_ A : 0|16@1+ (0.1,0) [0|6553.5] \"\" Vector__XXX\n \
             SG_ B : 16|12@1- (0.5,-10) [-1034|1013.5] \"degC\" Vector__XXX\n \
             SG_ C : 28|4@1+ (1,0) [0|15] \"\" Vector__XXX\n \
             SG_ D : 32|32@1+ (1,0) [0|4294967295] \"\" Vector__XXX\n",
            0x300 + i
        );
    }
    dbc
}

/// xorshift64*: small, fast, deterministic.
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    pub(crate) fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
}

fn hex(line: &mut Vec<u8>, bytes: &[u8]) {
    const DIGITS: &[u8; 16] = b"0123456789ABCDEF";
    for &b in bytes {
        line.push(DIGITS[usize::from(b >> 4)]);
        line.push(DIGITS[usize::from(b & 15)]);
    }
}

/// Writes `frames` frames of the synthetic bus as a `candump -l` log starting at
/// `start_s` (epoch seconds). Returns the number of bytes written.
pub fn write_bench_log(
    out: &mut impl Write,
    frames: u64,
    seed: u64,
    start_s: u64,
) -> io::Result<u64> {
    let mut rng = Rng(seed.max(1));
    let mut line = Vec::with_capacity(64);
    let mut written = 0u64;
    // Per 1 ms tick: one pot frame, one IMU frame (accel and gyro alternate), and two
    // of the twenty ECU messages (each at 100 Hz).
    let mut tick = 0u64;
    let mut emitted = 0u64;
    while emitted < frames {
        let t_us = tick * 1000;
        let frame = |line: &mut Vec<u8>, offset_us: u64, id: u16, data: &[u8]| {
            line.clear();
            let t = start_s * 1_000_000 + t_us + offset_us;
            let _ = write!(
                line,
                "({}.{:06}) can0 {id:03X}#",
                t / 1_000_000,
                t % 1_000_000
            );
            hex(line, data);
            line.push(b'\n');
        };
        let phase = tick as f64 * 1e-3;
        let mut pots = [0u8; 8];
        for corner in 0..4 {
            let mm = 25.0
                + 8.0 * (phase * (1.3 + corner as f64 * 0.2)).sin()
                + (rng.next() % 100) as f64 * 0.001;
            let raw = (mm * 1000.0) as u16;
            pots[corner * 2..corner * 2 + 2].copy_from_slice(&raw.to_le_bytes());
        }
        let mut imu = [0u8; 6];
        for axis in 0..3 {
            let value =
                ((phase * (0.5 + axis as f64)).sin() * 12_000.0) as i16 + (rng.next() % 64) as i16;
            imu[axis * 2..axis * 2 + 2].copy_from_slice(&value.to_le_bytes());
        }
        let imu_id = if tick % 2 == 0 { 0x200 } else { 0x201 };
        let mut ecu = [0u8; 8];
        ecu.copy_from_slice(&rng.next().to_le_bytes());
        for (offset, id, data) in [
            (0u64, 0x100u16, &pots[..]),
            (150, imu_id, &imu[..]),
            (400, 0x300 + (tick % 10) as u16 * 2, &ecu[..]),
            (700, 0x301 + (tick % 10) as u16 * 2, &ecu[..]),
        ] {
            if emitted == frames {
                break;
            }
            frame(&mut line, offset, id, data);
            out.write_all(&line)?;
            written += line.len() as u64;
            emitted += 1;
        }
        tick += 1;
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{dbc::Dbc, read_from, LogFormat, ReadOptions};

    #[test]
    fn the_synthetic_bus_decodes_with_its_dbc_at_the_stated_rates() {
        let dbc = Dbc::from_bytes(bench_dbc().as_bytes(), "bench.dbc").unwrap();
        let mut log = Vec::new();
        write_bench_log(&mut log, 40_000, 7, 1_765_432_100).unwrap();
        let options = ReadOptions {
            dbc: Some(&dbc),
            ..ReadOptions::default()
        };
        let ingest = read_from(&log[..], LogFormat::CandumpLog, &options, None).unwrap();
        let s = &ingest.stats;
        assert_eq!(
            (s.frames, s.malformed_lines, s.unknown_id_frames),
            (40_000, 0, 0)
        );
        // 40 000 frames = 10 s of bus.
        let pots = ingest.table.get("SHOCK_POTS.FL").unwrap();
        assert_eq!(pots.len(), 10_000);
        assert!((pots.rate_hz() - 1000.0).abs() < 0.01);
        assert!((ingest.table.get("IMU_GYRO.YAW_RATE").unwrap().rate_hz() - 500.0).abs() < 0.01);
        assert!((ingest.table.get("ECU_07.B").unwrap().rate_hz() - 100.0).abs() < 0.01);
        let (lo, hi) = pots.min_max().unwrap();
        assert!(lo > 16.0 && hi < 34.0, "pots within 25 +- 8 mm: {lo}..{hi}");
        // Deterministic for a seed.
        let mut again = Vec::new();
        write_bench_log(&mut again, 40_000, 7, 1_765_432_100).unwrap();
        assert_eq!(log, again);
    }
}
