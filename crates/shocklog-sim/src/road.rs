//! The track under the tyres: an ISO 8608-style random profile (tarmac roughness) plus
//! discrete kerbs and bumps along the distance.
//!
//! The displacement spectral density is `Gd(n) = Gd(n0) * (n/n0)^-2` (waviness 2,
//! `n0 = 0.1` cycles/m), made as integrated white noise in distance with a first-order
//! cut-off at 100 m wavelength so the profile stays stationary. Left and right share a
//! common part (`correlation` of the variance).
//!
//! Kerbs are placed as a Poisson process in distance (seeded): each one a flat top of a
//! height between half-cosine ramps (so the profile has no step the 5 kHz integration
//! could not resolve), under one track (a kerb cut at a corner) or under both (a bump or
//! a transverse joint). Overlapping kerbs take the higher of the two. A 0.1 m moving
//! average over the whole profile stands for the tyre's contact patch enveloping it. The
//! rear wheels run over the same profile, a wheelbase later.

use crate::rng::{Rng, Stream};

/// ISO 8608 reference spatial frequency, cycles/m.
const N0_CYCLES_PER_M: f64 = 0.1;
/// Long-wave cut-off, cycles/m (100 m).
const CUT_OFF_CYCLES_PER_M: f64 = 0.01;
/// Profile grid, m.
const GRID_M: f64 = 0.02;
/// Contact-patch smoothing length, samples of the grid.
const PATCH_SAMPLES: usize = 5;
/// No kerb starts before this distance (the car starts at 0 in equilibrium, possibly at
/// rest), m.
const FIRST_KERB_M: f64 = 15.0;
/// Each ramp of a kerb is this share of its length, within the bounds below.
const KERB_RAMP_SHARE: f64 = 0.4;
/// Shortest and longest ramp, m: a tyre rolls onto a kerb over at least its contact patch.
const KERB_RAMP_M: [f64; 2] = [0.15, 0.5];

/// The discrete kerbs and bumps of a track.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KerbSettings {
    /// Mean number of kerbs per km of the front axle's path (Poisson); 0 gives none.
    pub per_km: f64,
    /// Height range, mm: each kerb's height is uniform in it.
    pub height_mm: [f64; 2],
    /// Length range along the path, m (ramps included): each kerb's length is uniform in it.
    pub length_m: [f64; 2],
    /// Share of kerbs under both tracks (bumps, joints); the rest are under one track,
    /// left or right with equal probability.
    pub two_sided_share: f64,
}

impl KerbSettings {
    /// No kerbs.
    pub const NONE: KerbSettings = KerbSettings {
        per_km: 0.0,
        height_mm: [0.0, 0.0],
        length_m: [0.0, 0.0],
        two_sided_share: 0.0,
    };
}

impl Default for KerbSettings {
    fn default() -> KerbSettings {
        KerbSettings::NONE
    }
}

/// The roughness of the simulated track.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RoadSettings {
    /// `Gd(n0)` at `n0 = 0.1` cycles/m, m^3. ISO 8608 class A spans up to 32e-6 (geometric
    /// mean 16e-6), class B 32e-6 to 128e-6. Zero gives a road without roughness.
    pub displacement_psd_m3: f64,
    /// Share of the variance common to the left and right tracks (0..1).
    pub left_right_correlation: f64,
    /// Kerbs and bumps on top of the roughness (absent in older truth files: none).
    #[serde(default)]
    pub kerbs: KerbSettings,
}

impl RoadSettings {
    /// A smooth, class-A tarmac track (an eighth of the class-A mean), no kerbs: the
    /// simulator's road before issue 14 (`--road smooth`; that road was labelled 12e-6,
    /// but the generator made 1/(2 pi) of the labelled variance: this is the same road).
    pub const SMOOTH_TRACK: RoadSettings = RoadSettings {
        displacement_psd_m3: 1.9e-6,
        left_right_correlation: 0.6,
        kerbs: KerbSettings::NONE,
    };
    /// A Formula Student track as raced: tarmac (ISO 8608 class A, half its mean) and a
    /// kerb or bump every 125 m on average, 15-40 mm high, 0.3-1.5 m long, a third under
    /// both tracks (`--road track`, the default): the kerbs make the tails.
    pub const TRACK: RoadSettings = RoadSettings {
        displacement_psd_m3: 7.6e-6,
        left_right_correlation: 0.6,
        kerbs: KerbSettings {
            per_km: 8.0,
            height_mm: [15.0, 40.0],
            length_m: [0.3, 1.5],
            two_sided_share: 1.0 / 3.0,
        },
    };
    /// A rough car park or airfield: class A tarmac at its mean and a kerb or bump every
    /// 67 m on average (`--road rough`).
    pub const ROUGH_TRACK: RoadSettings = RoadSettings {
        displacement_psd_m3: 16e-6,
        left_right_correlation: 0.6,
        kerbs: KerbSettings {
            per_km: 15.0,
            height_mm: [15.0, 40.0],
            length_m: [0.3, 1.5],
            two_sided_share: 1.0 / 3.0,
        },
    };
    /// No roughness and no kerbs.
    pub const FLAT: RoadSettings = RoadSettings {
        displacement_psd_m3: 0.0,
        left_right_correlation: 0.0,
        kerbs: KerbSettings::NONE,
    };
}

impl Default for RoadSettings {
    /// The realistic track, [`RoadSettings::TRACK`].
    fn default() -> RoadSettings {
        RoadSettings::TRACK
    }
}

/// Which tracks a kerb is under.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum KerbSide {
    Left,
    Right,
    Both,
}

/// One kerb of a generated road.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Kerb {
    /// Where its first ramp starts, m (front axle path).
    pub start_m: f64,
    pub length_m: f64,
    pub height_m: f64,
    pub side: KerbSide,
}

impl Kerb {
    /// Height of the kerb at a distance from its start, m: half-cosine ramps up and down
    /// around a flat top; zero outside.
    pub(crate) fn height_at(&self, along_m: f64) -> f64 {
        if !(0.0..=self.length_m).contains(&along_m) {
            return 0.0;
        }
        let ramp = (KERB_RAMP_SHARE * self.length_m).clamp(KERB_RAMP_M[0], KERB_RAMP_M[1]);
        let ramp = ramp.min(0.5 * self.length_m);
        let from_edge = along_m.min(self.length_m - along_m);
        if from_edge >= ramp {
            self.height_m
        } else {
            0.5 * self.height_m * (1.0 - (std::f64::consts::PI * from_edge / ramp).cos())
        }
    }
}

/// Kerbs from `FIRST_KERB_M` to `end_m`, drawn from their own generator.
fn place_kerbs(settings: &KerbSettings, end_m: f64, rng: &mut Rng) -> Vec<Kerb> {
    let mut kerbs = Vec::new();
    if !(settings.per_km.is_finite() && settings.per_km > 0.0) {
        return kerbs;
    }
    let mean_gap_m = 1000.0 / settings.per_km;
    let between = |range: [f64; 2], u: f64| {
        let (lo, hi) = (range[0].min(range[1]), range[0].max(range[1]));
        lo + (hi - lo) * u
    };
    let mut at = FIRST_KERB_M;
    loop {
        // Exponential gaps: a Poisson process along the path.
        at += -mean_gap_m * (1.0 - rng.uniform()).ln();
        if at >= end_m {
            break;
        }
        let height_m = between(settings.height_mm, rng.uniform()).max(0.0) * 1e-3;
        let length_m = between(settings.length_m, rng.uniform()).max(2.0 * GRID_M);
        let side_draw = rng.uniform();
        let side = if side_draw < settings.two_sided_share {
            KerbSide::Both
        } else if rng.uniform() < 0.5 {
            KerbSide::Left
        } else {
            KerbSide::Right
        };
        kerbs.push(Kerb {
            start_m: at,
            length_m,
            height_m,
            side,
        });
        at += length_m;
    }
    kerbs
}

/// A generated profile, left and right, from `start_m` on.
#[derive(Clone, Debug)]
pub(crate) struct Road {
    start_m: f64,
    left_m: Vec<f32>,
    right_m: Vec<f32>,
    /// The kerbs in the profile, in distance order (the tests look at them).
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) kerbs: Vec<Kerb>,
}

impl Road {
    /// A profile covering distances `start_m ..= start_m + length_m`.
    ///
    /// The roughness draws from `rng` in distance order, so a longer road starts with the
    /// same profile. Kerbs draw from their own generator, seeded by the number `rng` would
    /// give next without taking it: the roughness is the same with and without kerbs, and
    /// a road without them is the road of before kerbs existed.
    pub(crate) fn generate(
        start_m: f64,
        length_m: f64,
        settings: RoadSettings,
        rng: &mut Rng,
    ) -> Road {
        let n = (length_m.max(0.0) / GRID_M).ceil() as usize + PATCH_SAMPLES + 2;
        let kerbs = if settings.kerbs.per_km > 0.0 {
            let mut kerb_rng = Rng::new(rng.clone().next_u64(), Stream::Road);
            place_kerbs(
                &settings.kerbs,
                start_m + (n - PATCH_SAMPLES) as f64 * GRID_M,
                &mut kerb_rng,
            )
        } else {
            Vec::new()
        };
        // The kerb layer, left and right: the highest kerb at each grid point.
        let mut kerb_layer: [Vec<f64>; 2] = [vec![0.0; n], vec![0.0; n]];
        for kerb in &kerbs {
            let first = ((kerb.start_m - start_m) / GRID_M).floor().max(0.0) as usize;
            let last = (((kerb.start_m + kerb.length_m - start_m) / GRID_M).ceil() as usize)
                .min(n.saturating_sub(1));
            let sides: &[usize] = match kerb.side {
                KerbSide::Left => &[0],
                KerbSide::Right => &[1],
                KerbSide::Both => &[0, 1],
            };
            if first > last {
                continue;
            }
            let heights: Vec<f64> = (first..=last)
                .map(|i| kerb.height_at(start_m + i as f64 * GRID_M - kerb.start_m))
                .collect();
            for &side in sides {
                for (cell, h) in kerb_layer[side][first..=last].iter_mut().zip(&heights) {
                    *cell = cell.max(*h);
                }
            }
        }
        let [mut left, mut right] = roughness(n, &settings, rng);
        for (raw, layer) in [(&mut left, &kerb_layer[0]), (&mut right, &kerb_layer[1])] {
            for (r, k) in raw.iter_mut().zip(layer) {
                *r += k;
            }
        }
        Road {
            start_m,
            left_m: moving_average(&left),
            right_m: moving_average(&right),
            kerbs,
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

/// The random roughness on `n` grid points, left and right, m.
fn roughness(n: usize, settings: &RoadSettings, rng: &mut Rng) -> [Vec<f64>; 2] {
    if settings.displacement_psd_m3 <= 0.0 || !settings.displacement_psd_m3.is_finite() {
        return [vec![0.0; n], vec![0.0; n]];
    }
    // A random walk of increment variance q^2 dx has the one-sided PSD q^2 / (2 pi^2 n^2)
    // in cycles/m (its structure function q^2 L equals 2 int G(n) (1 - cos 2 pi n L) dn).
    let q2 =
        2.0 * std::f64::consts::PI.powi(2) * settings.displacement_psd_m3 * N0_CYCLES_PER_M.powi(2);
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
    let mut left = Vec::with_capacity(n);
    let mut right = Vec::with_capacity(n);
    for _ in 0..n {
        for s in &mut state {
            *s = decay * *s + step_sd * rng.normal();
        }
        left.push(common_w * state[0] + own_w * state[1]);
        right.push(common_w * state[0] + own_w * state[2]);
    }
    [left, right]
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
    use super::*;

    /// Mean-square of the first difference over a short lag: for a random walk it is
    /// q^2 * lag, independent of the cut-off; checks the amplitude against Gd(n0).
    #[test]
    fn the_profile_has_the_iso_amplitude_and_correlation() {
        let settings = RoadSettings {
            displacement_psd_m3: 16e-6,
            left_right_correlation: 0.6,
            kerbs: KerbSettings::NONE,
        };
        let mut rng = Rng::new(5, Stream::Road);
        let road = Road::generate(0.0, 20_000.0, settings, &mut rng);
        let lag = 50; // 1 m
        let n = road.left_m.len() - lag;
        let d2: f64 = (0..n)
            .map(|i| f64::from(road.left_m[i + lag] - road.left_m[i]).powi(2))
            .sum::<f64>()
            / n as f64;
        // D(L) = 2 int Gd(n0) n0^2 / n^2 (1 - cos 2 pi n L) dn = 2 pi^2 Gd(n0) n0^2 L.
        let q2 = 2.0 * std::f64::consts::PI.powi(2) * 16e-6 * 0.01;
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
