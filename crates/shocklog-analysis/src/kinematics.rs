//! The kinematics every per-sample pass of an axle shares: damper velocities, motion
//! ratios, heave and roll rates at one analysis-clock sample.

use crate::signals::Channels;
use shocklog_vehicle::{AxleId, Vehicle};

/// One analysis-clock sample of an axle as the mode formulas see it (m/s, rad/s).
#[derive(Clone, Copy, Debug)]
pub(crate) struct AxleSample {
    pub(crate) index: usize,
    pub(crate) damper_left_m_s: f64,
    pub(crate) damper_right_m_s: f64,
    /// Wheel over damper velocity at this sample (a motion-ratio table), the static ratio
    /// where the damper stands still.
    pub(crate) motion_ratio_left: f64,
    pub(crate) motion_ratio_right: f64,
    /// Suspension roll rate `(v_wl - v_wr)/T`.
    pub(crate) roll_rate_rad_s: f64,
    /// Heave velocity `(v_wl + v_wr)/2`.
    pub(crate) heave_velocity_m_s: f64,
    /// The heave damper's velocity where one is fitted and its pot is valid.
    pub(crate) heave_damper_m_s: Option<f64>,
    /// False where the axle has a heave damper without a valid pot value: the heave mode
    /// cannot be computed there (roll still can: the heave damper does not move in roll).
    pub(crate) heave_valid: bool,
}

/// Calls `f` for every sample of `runs` where both corner dampers of the axle are valid:
/// the kinematics the effective damping and the click search share.
pub(crate) fn axle_samples(
    ch: &Channels,
    vehicle: &Vehicle,
    id: AxleId,
    runs: &[(usize, usize)],
    mut f: impl FnMut(&AxleSample),
) {
    let axle = vehicle.axle(id);
    let track = axle.track_m;
    let (l, r) = ch.axle_corners(id);
    let heave = ch.heave.iter().find(|h| h.axle == id);
    let has_heave_damper = axle.heave_damper.is_some();
    for &(a, b) in runs {
        for i in a..b {
            let (vl, vr) = (
                l.damper_velocity_mm_s[i] * 1e-3,
                r.damper_velocity_mm_s[i] * 1e-3,
            );
            if !(vl.is_finite() && vr.is_finite()) {
                continue;
            }
            let (mr_l, mr_r) = (l.motion_ratio_at(i), r.motion_ratio_at(i));
            let (vwl, vwr) = (vl * mr_l, vr * mr_r);
            let heave_damper_m_s = if has_heave_damper {
                heave
                    .map(|series| series.damper_velocity_mm_s[i] * 1e-3)
                    .filter(|v| v.is_finite())
            } else {
                None
            };
            f(&AxleSample {
                index: i,
                damper_left_m_s: vl,
                damper_right_m_s: vr,
                motion_ratio_left: mr_l,
                motion_ratio_right: mr_r,
                roll_rate_rad_s: (vwl - vwr) / track,
                heave_velocity_m_s: 0.5 * (vwl + vwr),
                heave_damper_m_s,
                heave_valid: !has_heave_damper || heave_damper_m_s.is_some(),
            });
        }
    }
}
