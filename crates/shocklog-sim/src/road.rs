//! Road roughness under the tyres: an ISO 8608-style random profile of a smooth track.
//!
//! The displacement spectral density is `Gd(n) = Gd(n0) * (n/n0)^-2` (waviness 2,
//! `n0 = 0.1` cycles/m), made as integrated white noise in distance with a first-order
//! cut-off at 100 m wavelength so the profile stays stationary. Left and right share a
//! common part (`correlation` of the variance). A 0.1 m moving average stands for the
//! tyre's contact patch. The rear wheels run over the same profile, a wheelbase later.

use crate::rng::Rng;

/// ISO 8608 reference spatial frequency, cycles/m.
const N0_CYCLES_PER_M: f64 = 0.1;
/// Long-wave cut-off, cycles/m (100 m).
const CUT_OFF_CYCLES_PER_M: f64 = 0.01;
/// Profile grid, m.
const GRID_M: f64 = 0.02;
/// Contact-patch smoothing length, samples of the grid.
const PATCH_SAMPLES: usize = 5;

/// The roughness of the simulated track.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RoadSettings {
    /// `Gd(n0)` at `n0 = 0.1` cycles/m, m^3. ISO 8608 class A spans up to 32e-6 (geometric
    /// mean 16e-6), class B 32e-6 to 128e-6. Zero gives a perfectly flat road.
    pub displacement_psd_m3: f64,
    /// Share of the variance common to the left and right tracks (0..1).
    pub left_right_correlation: f64,
}

impl RoadSettings {
    /// A smooth, class-A tarmac track (a quarter of the class-A mean).
    pub(crate) const SMOOTH_TRACK: RoadSettings = RoadSettings {
        displacement_psd_m3: 12e-6,
        left_right_correlation: 0.6,
    };
    /// No roughness at all (tests).
    #[cfg(test)]
    pub(crate) const FLAT: RoadSettings = RoadSettings {
        displacement_psd_m3: 0.0,
        left_right_correlation: 0.0,
    };
}

/// A generated profile, left and right, from `start_m` on.
#[derive(Clone, Debug)]
pub(crate) struct Road {
    start_m: f64,
    left_m: Vec<f32>,
    right_m: Vec<f32>,
}

impl Road {
    /// A profile covering distances `start_m ..= start_m + length_m`.
    pub(crate) fn generate(
        start_m: f64,
        length_m: f64,
        settings: RoadSettings,
        rng: &mut Rng,
    ) -> Road {
        let n = (length_m.max(0.0) / GRID_M).ceil() as usize + PATCH_SAMPLES + 2;
        if settings.displacement_psd_m3 <= 0.0 {
            return Road {
                start_m,
                left_m: vec![0.0; n],
                right_m: vec![0.0; n],
            };
        }
        // Random walk of increment variance q^2 dx has the one-sided PSD q^2 / (pi n^2).
        let q2 = std::f64::consts::PI * settings.displacement_psd_m3 * N0_CYCLES_PER_M.powi(2);
        let alpha = 2.0 * std::f64::consts::PI * CUT_OFF_CYCLES_PER_M;
        let decay = (-alpha * GRID_M).exp();
        let step_sd = (q2 * (1.0 - decay * decay) / (2.0 * alpha)).sqrt();
        let stationary_sd = (q2 / (2.0 * alpha)).sqrt();
        let rho = settings.left_right_correlation.clamp(0.0, 1.0);
        let (common_w, own_w) = (rho.sqrt(), (1.0 - rho).sqrt());
        let mut state = [
            stationary_sd * rng.normal(),
            stationary_sd * rng.normal(),
            stationary_sd * rng.normal(),
        ];
        let mut raw_left = Vec::with_capacity(n);
        let mut raw_right = Vec::with_capacity(n);
        for _ in 0..n {
            for s in &mut state {
                *s = decay * *s + step_sd * rng.normal();
            }
            raw_left.push(common_w * state[0] + own_w * state[1]);
            raw_right.push(common_w * state[0] + own_w * state[2]);
        }
        Road {
            start_m,
            left_m: moving_average(&raw_left),
            right_m: moving_average(&raw_right),
        }
    }

    /// Road heights (left, right) at a distance, m; linear between grid points.
    pub(crate) fn heights_m(&self, distance_m: f64) -> (f64, f64) {
        let x = ((distance_m - self.start_m) / GRID_M).max(0.0);
        let i = x as usize;
        let last = self.left_m.len().saturating_sub(2);
        let (i, frac) = if i >= last {
            (last, 0.0)
        } else {
            (i, x - i as f64)
        };
        let lerp = |p: &[f32]| {
            let (a, b) = (f64::from(p[i]), f64::from(p[i + 1]));
            a + (b - a) * frac
        };
        (lerp(&self.left_m), lerp(&self.right_m))
    }
}

fn moving_average(raw: &[f64]) -> Vec<f32> {
    let mut out = Vec::with_capacity(raw.len());
    let mut sum = 0.0;
    for (i, &x) in raw.iter().enumerate() {
        sum += x;
        if i >= PATCH_SAMPLES {
            sum -= raw[i - PATCH_SAMPLES];
        }
        let count = (i + 1).min(PATCH_SAMPLES) as f64;
        out.push((sum / count) as f32);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::rng::Stream;
    use super::*;

    /// Mean-square of the first difference over a short lag: for a random walk it is
    /// q^2 * lag, independent of the cut-off; checks the amplitude against Gd(n0).
    #[test]
    fn the_profile_has_the_iso_amplitude_and_correlation() {
        let settings = RoadSettings {
            displacement_psd_m3: 16e-6,
            left_right_correlation: 0.6,
        };
        let mut rng = Rng::new(5, Stream::Road);
        let road = Road::generate(0.0, 20_000.0, settings, &mut rng);
        let lag = 50; // 1 m
        let n = road.left_m.len() - lag;
        let d2: f64 = (0..n)
            .map(|i| f64::from(road.left_m[i + lag] - road.left_m[i]).powi(2))
            .sum::<f64>()
            / n as f64;
        let q2 = std::f64::consts::PI * 16e-6 * 0.01;
        let want = q2 * lag as f64 * GRID_M;
        assert!((d2 / want - 1.0).abs() < 0.1, "{d2} vs {want}");
        // Correlation of the increments left/right is the common share.
        let (mut lr, mut ll, mut rr) = (0.0, 0.0, 0.0);
        for i in 0..n {
            let l = f64::from(road.left_m[i + lag] - road.left_m[i]);
            let r = f64::from(road.right_m[i + lag] - road.right_m[i]);
            lr += l * r;
            ll += l * l;
            rr += r * r;
        }
        let rho = lr / (ll * rr).sqrt();
        assert!((rho - 0.6).abs() < 0.05, "{rho}");
    }

    #[test]
    fn a_flat_road_is_flat_and_lookups_past_the_end_hold() {
        let mut rng = Rng::new(5, Stream::Road);
        let road = Road::generate(-2.0, 10.0, RoadSettings::FLAT, &mut rng);
        assert_eq!(road.heights_m(3.0), (0.0, 0.0));
        let rough = Road::generate(-2.0, 10.0, RoadSettings::SMOOTH_TRACK, &mut rng);
        assert!(rough.heights_m(1e6).0.is_finite());
        assert!(rough.heights_m(-1e6).0.is_finite());
    }
}
