//! What a vehicle file may hold: bounds on everything a file controls, each generous
//! enough for any real car and refused above with a message naming the bound
//! (`docs/vehicle.md`, "Limits").

/// Bytes of a vehicle TOML. A car is a few kilobytes; the TOML parser holds about 90
/// bytes per byte of a number array, so this keeps a parse under 50 MB.
pub const MAX_TOML_BYTES: u64 = 512 * 1024;

/// Bytes of a dyno CSV (parsed line by line into the table, a few bytes per value).
pub const MAX_DYNO_CSV_BYTES: u64 = 16 * 1024 * 1024;

/// Setpoints per direction of one damper model. Clickers have a few dozen positions.
pub const MAX_SETPOINTS_PER_DIRECTION: usize = 256;

/// Tabulated piston velocities of one damper model. Dyno tables have a handful to a few
/// hundred; a raw trace should be resampled.
pub const MAX_VELOCITY_POINTS: usize = 1_000;

/// Cells of the design's damping grid: compression setpoints x rebound setpoints x
/// velocities of a damper (the roll table), and corner x heave setpoints x velocities
/// per direction (the total-ride table): 128 x 128 clicks at 4 velocities, 40 x 40 at
/// 40, or 8 x 8 at 1,000. `analyse` holds the design and its text, about 700 bytes per
/// cell at this limit (at 262,144 cells a 0.5 MB dyno file took 197 MB).
pub const MAX_DESIGN_GRID_CELLS: u64 = 65_536;

/// Bytes of a clicks spec (`--clicks`, a `.clicks` sidecar, MCAP metadata):
/// `front.corner=3/4,front.heave=5/6,rear.corner=4/3,rear.heave=none` is 64.
pub const MAX_CLICKS_SPEC_BYTES: usize = 1024;

/// Coefficients of a calibration polynomial (degree 15), evaluated per sample.
pub const MAX_POLYNOMIAL_COEFFICIENTS: usize = 16;

/// A damper's low/high-speed knee, mm/s (`knee_mm_s`, the vehicle file's and
/// `[analysis]`'s). Knees sit at 25-100 mm/s; a damper moves at a few hundred mm/s.
pub const MAX_KNEE_MM_S: f64 = 1_000.0;

/// The design grid of `a` x `b` setpoints at `velocities`, widened (no overflow).
pub(crate) fn grid_cells(a: usize, b: usize, velocities: usize) -> u64 {
    (a as u64)
        .saturating_mul(b as u64)
        .saturating_mul(velocities as u64)
}
