//! Roll damping from motion alone: the axle's suspension roll identified as a second-
//! order response to lateral acceleration, `phi'' + 2 zeta w_n phi' + w_n^2 phi = b a_y`,
//! in the frequency domain, and the steady roll gradient.
//!
//! Method (issue 14, item 2; docs/analysis.md, "Roll from motion"): the frequency
//! response from a_y to roll by Welch cross-spectra (H1 = S_xy / S_xx, Hann-windowed,
//! detrended segments, half overlapping) over the band a driver's a_y excites; the
//! second-order model fitted to it by weighted linear least squares (equation error
//! `H (w_n^2 + 2 zeta w_n s) - b = -s^2 H`, each frequency weighted by the inverse
//! variance of H1 from its coherence). The road moves roll without a_y: H1 is unbiased
//! by that (it only lowers the coherence), where a time-domain equation-error fit is
//! not. The 90 % interval of zeta comes from a moving-block bootstrap over the Welch
//! segments; the figure is `identified` only when that interval is narrow. The fit
//! quality (`fit_r_squared`) is reported, never used to decide.

use crate::dsp::{self, least_squares};
use nalgebra::Complex;
use serde::Serialize;
use shocklog_vehicle::units::G;
use std::f64::consts::PI;

/// Whether the roll fit gave a figure to act on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum FitStatus {
    /// The fit passed its checks; `zeta` and `natural_frequency_hz` are set.
    #[serde(rename = "identified")]
    Identified,
    /// Not enough excitation or a failed check; `reason` says which.
    #[serde(rename = "not identifiable")]
    NotIdentifiable,
}

/// An axle's roll damping identified from motion: the fitted second-order roll response
/// to lateral acceleration.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RollIdentification {
    /// Identified, or not identifiable (with the reason).
    pub status: FitStatus,
    /// Why the fit is not identifiable, in words; `None` when identified.
    pub reason: Option<String>,
    /// Damping ratio zeta of the fitted roll mode; `None` when no stable fit was found
    /// (set, with its interval, when the interval is too wide to call it identified).
    pub zeta: Option<f64>,
    /// 90 % interval of `zeta` `[low, high]`: moving-block bootstrap over the Welch
    /// segments, its spread about the median widened by the Student-t factor for the
    /// number of independent blocks and set about `zeta`; `None` without a fit.
    pub interval: Option<[f64; 2]>,
    /// Natural frequency f_n of the fitted roll mode, Hz.
    pub natural_frequency_hz: Option<f64>,
    /// 90 % interval of `natural_frequency_hz`, likewise, Hz.
    pub natural_frequency_interval_hz: Option<[f64; 2]>,
    /// Suspension roll per g of lateral acceleration from the fit (`b / w_n^2`), deg/g,
    /// magnitude.
    pub roll_gradient_deg_per_g: Option<f64>,
    /// Share of the (low-passed) roll variance the fitted model reproduces when driven by
    /// a_y over the data: how much of the roll a_y explains, not whether zeta is right
    /// (the road's roll lowers it; a stiffness-dominated response keeps it high).
    pub fit_r_squared: Option<f64>,
    /// The frequencies the model was fitted over (excited, coherent bins), Hz.
    pub band_hz: Option<[f64; 2]>,
    /// Welch segments averaged, and their length, s.
    pub spectral_segments: usize,
    /// Length of one Welch segment, s.
    pub segment_s: f64,
    /// Mean coherence of a_y and roll over the fitted bins (1: roll all from a_y).
    pub coherence: Option<f64>,
    /// Usable data fitted over (roll and a_y valid), s.
    pub duration_s: f64,
    /// Lateral acceleration rms over that data, g: the excitation.
    pub lateral_rms_g: f64,
    /// The data fitted over, in words.
    pub segments: &'static str,
    /// The fitted equation and the sample runs it was fitted over, for the report's fit
    /// plot (not in summary.json).
    #[serde(skip)]
    pub(crate) model: Option<FitModel>,
}

/// `phi'' + a1 phi' + a0 phi = b a_y + c` as fitted, with the runs used.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FitModel {
    pub(crate) two_zeta_w: f64,
    pub(crate) w2: f64,
    pub(crate) b: f64,
    pub(crate) c: f64,
    pub(crate) runs: Vec<(usize, usize)>,
}

/// Bins either side a bin's a_y power is compared with (`min_local_share`).
const LOCAL_BINS: usize = 3;

/// The settings of the identification.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FitSettings {
    pub(crate) rate_hz: f64,
    /// Length of each of the two moving averages of the low-pass the fit plot and
    /// `fit_r_squared` use, s.
    pub(crate) prefilter_s: f64,
    /// Length of one Welch segment, s (frequency resolution is its inverse).
    pub(crate) segment_s: f64,
    /// The band fitted, Hz: driver inputs put a_y in it; the simulator's truth is fitted
    /// over the same band.
    pub(crate) band_hz: (f64, f64),
    /// A bin is fitted only at this coherence or above.
    pub(crate) min_coherence: f64,
    /// ... and with at least this share of the strongest bin's a_y power,
    pub(crate) min_input_share: f64,
    /// ... and of the strongest within [`LOCAL_BINS`] either side: a bin whose a_y is
    /// leakage from a line further away carries that line's response, not its own, and
    /// would bend the fitted curve (slaloms are periodic: line spectra).
    pub(crate) min_local_share: f64,
    pub(crate) min_duration_s: f64,
    pub(crate) min_lateral_rms_g: f64,
    /// Fewest Welch segments.
    pub(crate) min_segments: usize,
    /// Fewest bins fitted.
    pub(crate) min_bins: usize,
    /// Bootstrap resamples for the interval.
    pub(crate) resamples: usize,
    /// Identified only when the whole 90 % interval lies within this share of zeta on
    /// either side (the interval is skewed: its half width alone let a +16 % estimate
    /// through with the truth just outside its longer side).
    pub(crate) max_relative_half_width: f64,
    /// Identified only when the interval stays below this zeta: near and above critical
    /// damping the inertia term of the response at driver frequencies is small beside the
    /// damping term, so zeta and f_n hardly separate (measured: over-damped roll, truth
    /// 1.3-1.6, read up to 22 % off with intervals narrow enough to pass).
    pub(crate) max_zeta: f64,
}

impl FitSettings {
    pub(crate) fn new(rate_hz: f64) -> FitSettings {
        FitSettings {
            rate_hz,
            prefilter_s: 0.2,
            segment_s: 8.0,
            band_hz: (0.2, 3.0),
            min_coherence: 0.5,
            min_input_share: 1e-4,
            min_local_share: 0.05,
            min_duration_s: 3.0,
            min_lateral_rms_g: 0.15,
            min_segments: 4,
            min_bins: 4,
            resamples: 400,
            max_relative_half_width: 0.15,
            max_zeta: 0.7,
        }
    }
}

fn not_identifiable(
    reason: String,
    duration_s: f64,
    lateral_rms_g: f64,
    segments: &'static str,
) -> RollIdentification {
    RollIdentification {
        status: FitStatus::NotIdentifiable,
        reason: Some(reason),
        zeta: None,
        interval: None,
        natural_frequency_hz: None,
        natural_frequency_interval_hz: None,
        roll_gradient_deg_per_g: None,
        fit_r_squared: None,
        band_hz: None,
        spectral_segments: 0,
        segment_s: 0.0,
        coherence: None,
        duration_s,
        lateral_rms_g,
        segments,
        model: None,
    }
}

/// The Fourier coefficients of one Welch segment at the fitted bins.
struct SegmentSpectrum {
    input: Vec<(f64, f64)>,
    output: Vec<(f64, f64)>,
}

/// Summed spectra over a set of segments, per bin: `S_xx`, `S_yy`, `S_xy` (re, im).
#[derive(Clone, Default)]
struct Spectra {
    xx: Vec<f64>,
    yy: Vec<f64>,
    xy: Vec<(f64, f64)>,
    count: usize,
}

impl Spectra {
    fn new(bins: usize) -> Spectra {
        Spectra {
            xx: vec![0.0; bins],
            yy: vec![0.0; bins],
            xy: vec![(0.0, 0.0); bins],
            count: 0,
        }
    }

    fn add(&mut self, s: &SegmentSpectrum) {
        for (k, (&(xr, xi), &(yr, yi))) in s.input.iter().zip(&s.output).enumerate() {
            self.xx[k] += xr * xr + xi * xi;
            self.yy[k] += yr * yr + yi * yi;
            // conj(X) Y
            self.xy[k].0 += xr * yr + xi * yi;
            self.xy[k].1 += xr * yi - xi * yr;
        }
        self.count += 1;
    }
}

/// One fit of the second-order model to averaged spectra.
#[derive(Clone, Copy, Debug)]
struct SpectralFit {
    w2: f64,
    two_zeta_w: f64,
    b: f64,
    band_hz: [f64; 2],
    coherence: f64,
}

impl SpectralFit {
    fn zeta(&self) -> f64 {
        self.two_zeta_w / (2.0 * self.w2.sqrt())
    }
    fn natural_frequency_hz(&self) -> f64 {
        self.w2.sqrt() / (2.0 * PI)
    }
}

/// Fits `b / (s^2 + a1 s + a0)` to H1 over the bins that are excited and coherent;
/// `None` under `min_bins` such bins or for an unstable fit.
fn fit_spectra(sp: &Spectra, freqs_hz: &[f64], s: &FitSettings) -> Option<SpectralFit> {
    let strongest = sp.xx.iter().copied().fold(0.0, f64::max);
    if strongest <= 0.0 {
        return None;
    }
    let (mut used, mut coherence_sum) = (0usize, 0.0);
    let mut points: Vec<(f64, Complex<f64>, f64)> = Vec::new();
    let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
    for k in 0..freqs_hz.len() {
        let (xx, yy, (cr, ci)) = (sp.xx[k], sp.yy[k], sp.xy[k]);
        let local = sp.xx[k.saturating_sub(LOCAL_BINS)..(k + LOCAL_BINS + 1).min(sp.xx.len())]
            .iter()
            .copied()
            .fold(0.0, f64::max);
        if xx < s.min_input_share * strongest || xx < s.min_local_share * local || yy <= 0.0 {
            continue;
        }
        let coherence = ((cr * cr + ci * ci) / (xx * yy)).min(0.999);
        if coherence < s.min_coherence {
            continue;
        }
        // The frequency the bin's response belongs to: the a_y-power centroid of it and
        // its neighbours. A line between two bins leaks into both, and each then carries
        // the line's response; taken at the bin frequency that bends the fitted curve.
        let near = k.saturating_sub(1)..(k + 2).min(sp.xx.len());
        let power: f64 = sp.xx[near.clone()].iter().sum();
        let f = near.map(|j| sp.xx[j] * freqs_hz[j]).sum::<f64>() / power;
        let (hr, hi_) = (cr / xx, ci / xx);
        let h2 = hr * hr + hi_ * hi_;
        // var(H1) ~ (1 - coh) / (2 n coh) |H|^2; the equation error scales with H.
        let weight = sp.count as f64 * coherence / ((1.0 - coherence) * h2);
        points.push((2.0 * PI * f, Complex::new(hr, hi_), weight));
        used += 1;
        coherence_sum += coherence;
        lo = lo.min(f);
        hi = hi.max(f);
    }
    if used < s.min_bins {
        return None;
    }
    let (w2, two_zeta_w, b) = fit_second_order_response(&points)?;
    (w2 > 0.0 && two_zeta_w > 0.0 && b.is_finite()).then_some(SpectralFit {
        w2,
        two_zeta_w,
        b,
        band_hz: [lo, hi],
        coherence: coherence_sum / used as f64,
    })
}

/// Fits `b / (a0 - w^2 + j a1 w)` to a frequency response given as `(w rad/s, H,
/// weight)` points: `(a0, a1, b)` = `(w_n^2, 2 zeta w_n, b)`, minimising the weighted
/// output error `sum weight |H - model|^2` from the weighted equation-error solution
/// (`H a0 + j w H a1 - b = w^2 H`). With `weight = 1 / |H|^2` every frequency counts by
/// its relative error: the identification's weight (the inverse variance of H1, which
/// is `|H|^2` times a function of the coherence). The simulator's truth is fitted with
/// this same function, so truth and identification differ by the data only. `None` for
/// a singular or non-finite fit.
pub fn fit_second_order_response(points: &[(f64, Complex<f64>, f64)]) -> Option<(f64, f64, f64)> {
    let mut normal = nalgebra::Matrix3::<f64>::zeros();
    let mut rhs = nalgebra::Vector3::<f64>::zeros();
    for &(w, h, weight) in points {
        // H a0 + (j w H) a1 - b = w^2 H, real and imaginary parts.
        let rows = [
            ([h.re, -w * h.im, -1.0], w * w * h.re),
            ([h.im, w * h.re, 0.0], w * w * h.im),
        ];
        for (row, target) in rows {
            let row = nalgebra::Vector3::from(row);
            normal += weight * row * row.transpose();
            rhs += weight * target * row;
        }
    }
    let x = normal.lu().solve(&rhs)?;
    output_error_fit(points, (x[0], x[1], x[2]))
}

/// Refines a fit of `b / (a0 - w^2 + j a1 w)` to `points` (`(w, H, weight)`) by
/// minimising the output error `sum weight |H - model|^2` (Gauss-Newton with step
/// halving, from the equation-error solution). The equation error has the noisy H among
/// its regressors, which biases it towards less damping when a_y explains only part of the
/// roll; the output error does not.
fn output_error_fit(
    points: &[(f64, Complex<f64>, f64)],
    start: (f64, f64, f64),
) -> Option<(f64, f64, f64)> {
    let cost = |p: &nalgebra::Vector3<f64>| -> f64 {
        points
            .iter()
            .map(|&(w, h, weight)| {
                let model = p[2] / Complex::new(p[0] - w * w, p[1] * w);
                weight * (h - model).norm_sqr()
            })
            .sum()
    };
    let mut p = nalgebra::Vector3::new(start.0, start.1, start.2);
    let mut current = cost(&p);
    for _ in 0..50 {
        let mut normal = nalgebra::Matrix3::<f64>::zeros();
        let mut rhs = nalgebra::Vector3::<f64>::zeros();
        for &(w, h, weight) in points {
            let a = Complex::new(p[0] - w * w, p[1] * w);
            let model = p[2] / a;
            let residual = h - model;
            // d model / d (a0, a1, b)
            let d = [-model / a, -model * Complex::new(0.0, w) / a, 1.0 / a];
            for part in [|z: Complex<f64>| z.re, |z: Complex<f64>| z.im] {
                let row = nalgebra::Vector3::new(part(d[0]), part(d[1]), part(d[2]));
                normal += weight * row * row.transpose();
                rhs += weight * part(residual) * row;
            }
        }
        let Some(step) = normal.lu().solve(&rhs) else {
            break;
        };
        let mut scale = 1.0;
        let mut improved = false;
        for _ in 0..20 {
            let candidate = p + scale * step;
            let c = cost(&candidate);
            if c.is_finite() && c <= current {
                let done = (current - c) <= 1e-12 * current.max(f64::MIN_POSITIVE);
                p = candidate;
                current = c;
                improved = !done;
                break;
            }
            scale *= 0.5;
        }
        if !improved {
            break;
        }
    }
    p.iter()
        .all(|v| v.is_finite())
        .then_some((p[0], p[1], p[2]))
}

/// The Hann window and the DFT's twiddles of one segment length at the bins wanted,
/// computed once for every segment of a session (the same values as computing them per
/// segment: the sines and cosines are most of the identification's time otherwise).
struct SegmentDft {
    window: Vec<f64>,
    /// Per bin, `(sin, cos)` of `-2 pi m i / n` for each sample `i`.
    twiddles: Vec<Vec<(f64, f64)>>,
}

impl SegmentDft {
    fn new(n: usize, bins: &[usize]) -> SegmentDft {
        let nf = n as f64;
        SegmentDft {
            window: (0..n)
                .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / nf).cos())
                .collect(),
            twiddles: bins
                .iter()
                .map(|&m| {
                    let step = -2.0 * PI * m as f64 / nf;
                    (0..n).map(|i| (step * i as f64).sin_cos()).collect()
                })
                .collect(),
        }
    }

    /// Hann-windowed, linearly detrended DFT of `x` (as long as the window) at the bins.
    fn transform(&self, x: &[f64]) -> Vec<(f64, f64)> {
        let n = x.len();
        debug_assert_eq!(n, self.window.len());
        let nf = n as f64;
        let mean_t = (nf - 1.0) / 2.0;
        let mean = x.iter().sum::<f64>() / nf;
        let (mut sxt, mut stt) = (0.0, 0.0);
        for (i, v) in x.iter().enumerate() {
            let t = i as f64 - mean_t;
            sxt += t * (v - mean);
            stt += t * t;
        }
        let slope = if stt > 0.0 { sxt / stt } else { 0.0 };
        let detrended: Vec<f64> = x
            .iter()
            .zip(&self.window)
            .enumerate()
            .map(|(i, (v, window))| (v - mean - slope * (i as f64 - mean_t)) * window)
            .collect();
        self.twiddles
            .iter()
            .map(|twiddles| {
                let (mut re, mut im) = (0.0, 0.0);
                for (v, (sin, cos)) in detrended.iter().zip(twiddles) {
                    re += v * cos;
                    im += v * sin;
                }
                (re, im)
            })
            .collect()
    }
}

/// A small deterministic generator for the bootstrap (xorshift64*).
struct Draws(u64);

impl Draws {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) % n as u64) as usize
    }
}

/// The one-sided 95 % quantile of Student's t with `df` degrees of freedom (a table to 2,
/// the Cornish-Fisher expansion beyond: within 0.3 % from 3 on).
fn student_t_95(df: usize) -> f64 {
    let z: f64 = 1.644_854;
    match df {
        0 | 1 => 6.314,
        2 => 2.920,
        _ => {
            let n = df as f64;
            z + (z.powi(3) + z) / (4.0 * n)
                + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * n * n)
        }
    }
}

/// The `q` quantile of sorted values (linear between neighbours).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (i, frac) = (pos.floor() as usize, pos.fract());
    let next = sorted[(i + 1).min(sorted.len() - 1)];
    sorted[i] + frac * (next - sorted[i])
}

/// Half-overlapping Welch segments of `n_seg` samples within each stretch, transformed at
/// `bins`.
fn welch_segments(
    roll_deg: &[f64],
    lateral_m_s2: &[f64],
    stretches: &[(usize, usize)],
    n_seg: usize,
    bins: &[usize],
) -> Vec<SegmentSpectrum> {
    let hop = (n_seg / 2).max(1);
    let mut spectra = Vec::new();
    let dft = SegmentDft::new(n_seg, bins);
    for &(a, b) in stretches {
        let mut start = a;
        while n_seg >= 8 && start + n_seg <= b {
            spectra.push(SegmentSpectrum {
                input: dft.transform(&lateral_m_s2[start..start + n_seg]),
                output: dft.transform(&roll_deg[start..start + n_seg]),
            });
            start += hop;
        }
    }
    spectra
}

/// The 90 % intervals of zeta and f_n, and the share of resamples without a stable fit.
struct Bootstrap {
    zeta: Option<[f64; 2]>,
    natural_frequency_hz: Option<[f64; 2]>,
    failed_share: f64,
}

/// Moving-block bootstrap over the segments (blocks of two neighbouring, overlapping
/// segments). Half-overlapping segments make about half as many independent blocks, and a
/// percentile bootstrap over few blocks is too narrow: its spread about the median is
/// widened by the Student-t factor for that many blocks and set about the full-data fit.
fn bootstrap(
    spectra: &[SegmentSpectrum],
    freqs_hz: &[f64],
    fit: &SpectralFit,
    s: &FitSettings,
) -> Bootstrap {
    let block = 2.min(spectra.len());
    let starts = spectra.len() + 1 - block;
    let mut draws = Draws(0x9e37_79b9_7f4a_7c15);
    let (mut zetas, mut freqs, mut failed) = (Vec::new(), Vec::new(), 0usize);
    for _ in 0..s.resamples {
        let mut resampled = Spectra::new(freqs_hz.len());
        while resampled.count < spectra.len() {
            let first = draws.below(starts);
            for sp in &spectra[first..first + block] {
                resampled.add(sp);
            }
        }
        match fit_spectra(&resampled, freqs_hz, s) {
            Some(f) => {
                zetas.push(f.zeta());
                freqs.push(f.natural_frequency_hz());
            }
            None => failed += 1,
        }
    }
    zetas.sort_by(f64::total_cmp);
    freqs.sort_by(f64::total_cmp);
    let blocks = (spectra.len() / 2).max(2);
    let widen = student_t_95(blocks - 1) / 1.644_854 * (blocks as f64 / (blocks - 1) as f64).sqrt();
    let interval = |v: &[f64], centre: f64| {
        (v.len() >= 2).then(|| {
            let median = quantile(v, 0.5);
            [
                (centre - widen * (median - quantile(v, 0.05))).max(0.0),
                centre + widen * (quantile(v, 0.95) - median),
            ]
        })
    };
    Bootstrap {
        zeta: interval(&zetas, fit.zeta()),
        natural_frequency_hz: interval(&freqs, fit.natural_frequency_hz()),
        failed_share: failed as f64 / s.resamples.max(1) as f64,
    }
}

/// The constant `c` of `phi'' + a1 phi' + a0 phi = b a_y + c` that matches the means of
/// roll and a_y over the stretches (the spectra are detrended and do not give it).
fn offset(
    roll_deg: &[f64],
    lateral_m_s2: &[f64],
    stretches: &[(usize, usize)],
    fit: &SpectralFit,
) -> f64 {
    let (mut roll, mut lateral, mut n) = (0.0, 0.0, 0usize);
    for &(a, b) in stretches {
        roll += roll_deg[a..b].iter().sum::<f64>();
        lateral += lateral_m_s2[a..b].iter().sum::<f64>();
        n += b - a;
    }
    let n = n.max(1) as f64;
    fit.w2 * roll / n - fit.b * lateral / n
}

/// Identifies the roll response over the sample `runs` (index ranges). `roll_deg` and
/// `lateral_m_s2` share one clock; NaN samples end the usable stretch around them.
pub(crate) fn identify_roll(
    roll_deg: &[f64],
    lateral_m_s2: &[f64],
    runs: &[(usize, usize)],
    segments: &'static str,
    s: &FitSettings,
) -> RollIdentification {
    // Contiguous stretches where both signals are valid.
    let stretches = finite_runs(roll_deg, lateral_m_s2, runs);
    let samples: usize = stretches.iter().map(|(a, b)| b - a).sum();
    let duration_s = samples as f64 / s.rate_hz;
    let lateral_rms_g = {
        let values = stretches.iter().flat_map(|&(a, b)| &lateral_m_s2[a..b]);
        let n = samples.max(1) as f64;
        let mean = values.clone().sum::<f64>() / n;
        (values.map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt() / G
    };
    if duration_s < s.min_duration_s {
        return not_identifiable(
            format!(
                "only {duration_s:.1} s of usable data (need {:.0} s)",
                s.min_duration_s
            ),
            duration_s,
            lateral_rms_g,
            segments,
        );
    }
    if lateral_rms_g < s.min_lateral_rms_g {
        return not_identifiable(
            format!(
                "lateral excitation too weak: {lateral_rms_g:.2} g rms (need {:.2} g)",
                s.min_lateral_rms_g
            ),
            duration_s,
            lateral_rms_g,
            segments,
        );
    }
    let n_seg = (s.segment_s * s.rate_hz).round() as usize;
    let segment_s = n_seg as f64 / s.rate_hz;
    let bins: Vec<usize> = (1..n_seg / 2)
        .filter(|&m| {
            let f = m as f64 / segment_s;
            f >= s.band_hz.0 && f <= s.band_hz.1
        })
        .collect();
    let freqs_hz: Vec<f64> = bins.iter().map(|&m| m as f64 / segment_s).collect();
    let spectra = welch_segments(roll_deg, lateral_m_s2, &stretches, n_seg, &bins);
    if spectra.len() < s.min_segments || bins.is_empty() {
        return not_identifiable(
            format!(
                "only {} spectral segments of {segment_s:.0} s in {duration_s:.1} s of usable data (need {})",
                spectra.len(),
                s.min_segments
            ),
            duration_s,
            lateral_rms_g,
            segments,
        );
    }
    let mut all = Spectra::new(bins.len());
    spectra.iter().for_each(|sp| all.add(sp));
    let Some(fit) = fit_spectra(&all, &freqs_hz, s) else {
        return not_identifiable(
            format!(
                "fewer than {} frequencies in {:.1}-{:.1} Hz where a_y explains the roll (coherence {:.1}), or no stable second-order fit there",
                s.min_bins, s.band_hz.0, s.band_hz.1, s.min_coherence
            ),
            duration_s,
            lateral_rms_g,
            segments,
        );
    };
    let zeta = fit.zeta();
    let bootstrap = bootstrap(&spectra, &freqs_hz, &fit, s);
    let zeta_interval = bootstrap.zeta;
    let fn_interval = bootstrap.natural_frequency_hz;
    let c = offset(roll_deg, lateral_m_s2, &stretches, &fit);
    let (phi_low, ay_low) = prefiltered(roll_deg, lateral_m_s2, s);
    let fit_runs = finite_runs(&phi_low, &ay_low, &stretches);
    let r_squared = simulated_r_squared(
        &phi_low,
        &ay_low,
        &fit_runs,
        fit.two_zeta_w,
        fit.w2,
        fit.b,
        c,
        s.rate_hz,
    );
    let failed_share = bootstrap.failed_share;
    let reason = match zeta_interval {
        _ if failed_share > 0.05 => Some(format!(
            "{:.0} % of the bootstrap resamples give no stable fit: the excitation does not pin the roll mode down",
            100.0 * failed_share
        )),
        Some([_, hi]) if hi >= s.max_zeta || zeta >= s.max_zeta => Some(format!(
            "the 90 % interval reaches zeta {hi:.2}, at or above {:.1}: the roll is heavily damped, and its response to driver inputs hardly separates damping from frequency",
            s.max_zeta
        )),
        Some([lo, hi]) if (zeta - lo).max(hi - zeta) > s.max_relative_half_width * zeta => {
            Some(format!(
            "the 90 % interval of zeta, {lo:.2}-{hi:.2}, reaches beyond +-{:.0} % of {zeta:.2}: a_y does not excite the roll mode enough, against what the road adds, to tell its damping",
            100.0 * s.max_relative_half_width
        ))
        }
        Some(_) => None,
        None => Some("no bootstrap interval".into()),
    };
    RollIdentification {
        status: if reason.is_none() {
            FitStatus::Identified
        } else {
            FitStatus::NotIdentifiable
        },
        reason,
        zeta: Some(zeta),
        interval: zeta_interval,
        natural_frequency_hz: Some(fit.natural_frequency_hz()),
        natural_frequency_interval_hz: fn_interval,
        roll_gradient_deg_per_g: Some((fit.b / fit.w2 * G).abs()),
        fit_r_squared: Some(r_squared),
        band_hz: Some(fit.band_hz),
        spectral_segments: spectra.len(),
        segment_s,
        coherence: Some(fit.coherence),
        duration_s,
        lateral_rms_g,
        segments,
        model: Some(FitModel {
            two_zeta_w: fit.two_zeta_w,
            w2: fit.w2,
            b: fit.b,
            c,
            runs: fit_runs,
        }),
    }
}

/// Roll and a_y through the fit's zero-phase low-pass (the same for both).
pub(crate) fn prefiltered(
    roll_deg: &[f64],
    lateral_m_s2: &[f64],
    s: &FitSettings,
) -> (Vec<f64>, Vec<f64>) {
    let prefilter = ((s.prefilter_s * s.rate_hz).round() as usize).max(1) | 1;
    let smooth = |x: &[f64]| dsp::moving_average(&dsp::moving_average(x, prefilter), prefilter);
    (smooth(roll_deg), smooth(lateral_m_s2))
}

/// The fitted model's roll over one run `a..e` of the prefiltered signals, driven by a_y
/// from the measured state at `a` (RK4), deg; empty for a run under 3 samples.
pub(crate) fn model_response(
    phi: &[f64],
    ay: &[f64],
    (a, e): (usize, usize),
    m: &FitModel,
    rate_hz: f64,
) -> Vec<f64> {
    let mut out = Vec::with_capacity(e.saturating_sub(a));
    if e < a + 3 || e > phi.len() || e > ay.len() {
        return out;
    }
    let dt = 1.0 / rate_hz;
    let mut x = phi[a];
    let mut v = (phi[a + 1] - phi[a]) * rate_hz;
    for i in a..e {
        out.push(x);
        let next = (i + 1).min(e - 1);
        let force = |k: f64| m.b * (ay[i] + k * (ay[next] - ay[i])) + m.c;
        let accel = |x: f64, v: f64, k: f64| force(k) - m.two_zeta_w * v - m.w2 * x;
        let (k1x, k1v) = (v, accel(x, v, 0.0));
        let (k2x, k2v) = (
            v + 0.5 * dt * k1v,
            accel(x + 0.5 * dt * k1x, v + 0.5 * dt * k1v, 0.5),
        );
        let (k3x, k3v) = (
            v + 0.5 * dt * k2v,
            accel(x + 0.5 * dt * k2x, v + 0.5 * dt * k2v, 0.5),
        );
        let (k4x, k4v) = (v + dt * k3v, accel(x + dt * k3x, v + dt * k3v, 1.0));
        x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    }
    out
}

/// Drives the fitted model with the low-passed a_y over each run of the low-passed
/// signals (RK4, starting from the measured state) and returns the share of the
/// low-passed roll variance it reproduces.
#[allow(clippy::too_many_arguments)]
fn simulated_r_squared(
    phi: &[f64],
    ay: &[f64],
    runs: &[(usize, usize)],
    two_zeta_w: f64,
    w2: f64,
    b: f64,
    c: f64,
    rate_hz: f64,
) -> f64 {
    let (mut residual, mut total, mut count, mut sum) = (0.0, 0.0, 0usize, 0.0);
    for &(a, e) in runs {
        for &p in &phi[a..e] {
            sum += p;
            count += 1;
        }
    }
    if count == 0 {
        return 0.0;
    }
    let mean = sum / count as f64;
    let model = FitModel {
        two_zeta_w,
        w2,
        b,
        c,
        runs: Vec::new(),
    };
    for &(a, e) in runs {
        if e - a < 3 {
            continue;
        }
        let response = model_response(phi, ay, (a, e), &model, rate_hz);
        for (i, x) in (a..e).zip(response) {
            residual += (phi[i] - x).powi(2);
            total += (phi[i] - mean).powi(2);
        }
    }
    if total > 0.0 {
        1.0 - residual / total
    } else {
        0.0
    }
}

/// The parts of `runs` where both signals are finite (the low-pass leaves NaN at edges).
pub(crate) fn finite_runs(x: &[f64], y: &[f64], runs: &[(usize, usize)]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for &(a, b) in runs {
        let b = b.min(x.len()).min(y.len());
        let mut start: Option<usize> = None;
        for i in a..b {
            if x[i].is_finite() && y[i].is_finite() {
                start.get_or_insert(i);
            } else if let Some(st) = start.take() {
                out.push((st, i));
            }
        }
        if let Some(st) = start {
            out.push((st, b));
        }
    }
    out
}

/// Steady roll gradient: the slope of roll against a_y over the runs (least squares with
/// an intercept), deg/g magnitude, with the samples used (of the signals' clock at
/// `rate_hz`); `None` under 0.1 s of samples or without 0.3 g of lateral acceleration.
pub(crate) fn steady_gradient(
    roll_deg: &[f64],
    lateral_m_s2: &[f64],
    runs: &[(usize, usize)],
    rate_hz: f64,
) -> Option<(f64, usize)> {
    let mut x = Vec::new();
    let mut y = Vec::new();
    for &(a, b) in runs {
        for i in a..b {
            if roll_deg[i].is_finite() && lateral_m_s2[i].is_finite() {
                x.push(lateral_m_s2[i] / G);
                y.push(roll_deg[i]);
            }
        }
    }
    let ones = vec![1.0; x.len()];
    let spread = x.iter().map(|v| v.abs()).fold(0.0, f64::max);
    if (x.len() as f64) < 0.1 * rate_hz || x.len() < 3 || spread < 0.3 {
        return None;
    }
    let (solution, _) = least_squares(&[&x, &ones], &y)?;
    Some((solution[0].abs(), x.len()))
}

#[cfg(test)]
#[path = "identify_tests.rs"]
mod tests;
