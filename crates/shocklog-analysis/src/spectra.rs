//! Frequency content of the session: Welch power spectral densities of the body's
//! modal motion (heave, roll, pitch) and of each wheel's travel, the frequencies the
//! report marks on them (ride, identified roll, wheel hop), and the H1 transmissibility
//! estimator for a body/wheel pair.
//!
//! Method (`docs/analysis.md`, "Spectra"): the signals are taken on the slow clock
//! (block means of the analysis clock, about 200 Hz: four times the 50 Hz shown),
//! cut into Hann-windowed segments overlapping by half, each segment's mean removed; a
//! segment holding an invalid (NaN) sample is left out. The segment length is the power
//! of two nearest `rate / 0.25 Hz`, halved until at least eight segments fit the session.
//! The density is one-sided, unit^2/Hz, scaled by the window's power (`fs * sum w^2`):
//! a white noise of variance `s^2` reads `s^2 / (fs/2)`, a sine of amplitude `A`
//! integrates to its mean square `A^2/2` over its peak.

use crate::identify::RollIdentification;
use crate::signals::{block_means, Channels};
use realfft::num_complex::Complex;
use realfft::{RealFftPlanner, RealToComplex};
use serde::Serialize;
use shocklog_vehicle::design::Design;
use shocklog_vehicle::{AxleId, CornerId, PerAxle, Vehicle};
use std::f64::consts::PI;
use std::sync::Arc;

/// Highest frequency kept and shown, Hz.
pub const MAX_SHOWN_HZ: f64 = 50.0;
/// Lowest frequency shown, Hz: below it the travel is the driver's (cornering, braking),
/// not the suspension's.
pub const MIN_SHOWN_HZ: f64 = 0.3;
/// The frequency resolution aimed at, Hz.
pub const TARGET_RESOLUTION_HZ: f64 = 0.25;
/// Fewest segments averaged: with fewer the estimate's spread (about `1/sqrt(K)` of the
/// density) hides the peaks.
pub const MIN_SEGMENTS: usize = 8;
/// Lowest frequency of the peak summary.json gives, Hz: below it the travel follows the
/// driver (cornering and braking at 0.3-1 Hz outweigh every suspension mode).
pub const PEAK_MIN_HZ: f64 = 2.0;
/// Shortest segment, samples.
pub const MIN_SEGMENT_SAMPLES: usize = 64;
/// Longest segment, samples (a bound whatever the rate says).
pub const MAX_SEGMENT_SAMPLES: usize = 1 << 16;

/// The Welch segment length for `len` samples at `rate_hz`: the power of two nearest
/// `rate_hz / 0.25 Hz`, halved until [`MIN_SEGMENTS`] half-overlapping segments fit in
/// `len`; `None` when that is below [`MIN_SEGMENT_SAMPLES`] (or the rate is not finite).
pub fn segment_samples(rate_hz: f64, len: usize) -> Option<usize> {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return None;
    }
    let ideal = (rate_hz / TARGET_RESOLUTION_HZ).log2().round();
    let mut n = 2f64.powf(ideal.clamp(6.0, 16.0)) as usize;
    n = n.clamp(MIN_SEGMENT_SAMPLES, MAX_SEGMENT_SAMPLES);
    // K half-overlapping segments of n need (K + 1) n / 2 samples.
    while n >= MIN_SEGMENT_SAMPLES && (MIN_SEGMENTS + 1) * n / 2 > len {
        n /= 2;
    }
    (n >= MIN_SEGMENT_SAMPLES).then_some(n)
}

/// A Welch estimator for one segment length and rate: the FFT plan, the Hann window and
/// the density scale.
pub struct Welch {
    fft: Arc<dyn RealToComplex<f64>>,
    window: Vec<f64>,
    rate_hz: f64,
    /// `1 / (fs * sum w^2)`: the density scale of one segment's `|X|^2`.
    scale: f64,
}

/// Auto and cross spectra of an input and an output over the same Welch segments.
#[derive(Clone, Debug, Default)]
pub struct CrossSpectra {
    /// One-sided density of the input, per bin (bin `k` at `k * resolution`).
    pub input: Vec<f64>,
    /// One-sided density of the output.
    pub output: Vec<f64>,
    /// One-sided cross density `conj(X) Y` (input to output).
    pub cross: Vec<Complex<f64>>,
    /// Segments averaged.
    pub segments: usize,
}

impl CrossSpectra {
    /// `|H1| = |Pxy| / Pxx` per bin (NaN where the input has no power).
    pub fn gain(&self) -> Vec<f64> {
        self.cross
            .iter()
            .zip(&self.input)
            .map(|(c, &p)| if p > 0.0 { c.norm() / p } else { f64::NAN })
            .collect()
    }

    /// Magnitude-squared coherence `|Pxy|^2 / (Pxx Pyy)` per bin.
    pub fn coherence(&self) -> Vec<f64> {
        self.cross
            .iter()
            .zip(self.input.iter().zip(&self.output))
            .map(|(c, (&pi, &po))| {
                if pi > 0.0 && po > 0.0 {
                    c.norm_sqr() / (pi * po)
                } else {
                    f64::NAN
                }
            })
            .collect()
    }
}

impl Welch {
    /// An estimator with segments of `segment_samples` at `rate_hz`.
    ///
    /// # Panics
    /// If `segment_samples` is below 2.
    pub fn new(segment_samples: usize, rate_hz: f64) -> Welch {
        assert!(segment_samples >= 2, "a Welch segment needs two samples");
        let n = segment_samples;
        // The periodic Hann window (the DFT-even one Welch's method uses).
        let window: Vec<f64> = (0..n)
            .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / n as f64).cos())
            .collect();
        let power: f64 = window.iter().map(|w| w * w).sum();
        Welch {
            fft: RealFftPlanner::<f64>::new().plan_fft_forward(n),
            window,
            rate_hz,
            scale: 1.0 / (rate_hz * power),
        }
    }

    /// Samples per segment.
    pub fn segment_samples(&self) -> usize {
        self.window.len()
    }

    /// The bin spacing, Hz.
    pub fn resolution_hz(&self) -> f64 {
        self.rate_hz / self.window.len() as f64
    }

    /// Bins of the one-sided spectrum: `0 ..= n/2`.
    pub fn bins(&self) -> usize {
        self.window.len() / 2 + 1
    }

    /// The start of every half-overlapping segment of `len` samples in which each of
    /// `signals` is finite throughout.
    fn segment_starts(&self, len: usize, signals: &[&[f64]]) -> Vec<usize> {
        let n = self.window.len();
        // invalid[i]: NaN samples before i, over all signals.
        let mut invalid = Vec::with_capacity(len + 1);
        invalid.push(0usize);
        for i in 0..len {
            let bad = signals
                .iter()
                .any(|s| !s.get(i).is_some_and(|v| v.is_finite()));
            invalid.push(invalid[i] + usize::from(bad));
        }
        let hop = (n / 2).max(1);
        (0..)
            .map(|k| k * hop)
            .take_while(|start| start + n <= len)
            .filter(|&start| invalid[start + n] == invalid[start])
            .collect()
    }

    /// One segment's spectrum: mean removed, windowed, transformed.
    fn transform(&self, x: &[f64], buffer: &mut [f64], out: &mut [Complex<f64>]) {
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        for ((b, v), w) in buffer.iter_mut().zip(x).zip(&self.window) {
            *b = (v - mean) * w;
        }
        // The lengths are the plan's, so the transform cannot fail.
        let _ = self.fft.process(buffer, out);
    }

    /// Factor of bin `k` in the one-sided density: 2 but at DC and at Nyquist.
    fn one_sided(&self, k: usize) -> f64 {
        let n = self.window.len();
        if k == 0 || (n % 2 == 0 && k == n / 2) {
            1.0
        } else {
            2.0
        }
    }

    /// The one-sided density of `x` per bin (unit^2/Hz) and the segments averaged;
    /// `None` when no segment is free of invalid samples.
    pub fn density(&self, x: &[f64]) -> Option<(Vec<f64>, usize)> {
        let starts = self.segment_starts(x.len(), &[x]);
        if starts.is_empty() {
            return None;
        }
        let n = self.window.len();
        let mut buffer = vec![0.0; n];
        let mut spectrum = self.fft.make_output_vec();
        let mut sum = vec![0.0; self.bins()];
        for &start in &starts {
            self.transform(&x[start..start + n], &mut buffer, &mut spectrum);
            for (s, c) in sum.iter_mut().zip(&spectrum) {
                *s += c.norm_sqr();
            }
        }
        let k_segments = starts.len() as f64;
        for (k, s) in sum.iter_mut().enumerate() {
            *s *= self.one_sided(k) * self.scale / k_segments;
        }
        Some((sum, starts.len()))
    }

    /// Input, output and cross densities over the segments where both are valid (the
    /// same segments for all three, as H1 needs); `None` without such a segment.
    pub fn cross(&self, input: &[f64], output: &[f64]) -> Option<CrossSpectra> {
        let len = input.len().min(output.len());
        let starts = self.segment_starts(len, &[input, output]);
        if starts.is_empty() {
            return None;
        }
        let n = self.window.len();
        let mut buffer = vec![0.0; n];
        let (mut x, mut y) = (self.fft.make_output_vec(), self.fft.make_output_vec());
        let bins = self.bins();
        let mut out = CrossSpectra {
            input: vec![0.0; bins],
            output: vec![0.0; bins],
            cross: vec![Complex::new(0.0, 0.0); bins],
            segments: starts.len(),
        };
        for &start in &starts {
            self.transform(&input[start..start + n], &mut buffer, &mut x);
            self.transform(&output[start..start + n], &mut buffer, &mut y);
            for k in 0..bins {
                out.input[k] += x[k].norm_sqr();
                out.output[k] += y[k].norm_sqr();
                out.cross[k] += x[k].conj() * y[k];
            }
        }
        let k_segments = starts.len() as f64;
        for k in 0..bins {
            let f = self.one_sided(k) * self.scale / k_segments;
            out.input[k] *= f;
            out.output[k] *= f;
            out.cross[k] *= f;
        }
        Some(out)
    }
}

/// The frequency of the highest density in `lo_hz..=hi_hz`, refined between bins by a
/// parabola through the logarithms of the peak bin and its neighbours (a Hann peak is
/// close to a Gaussian there); `None` without a positive density in the band.
pub fn peak_hz(density: &[f64], resolution_hz: f64, lo_hz: f64, hi_hz: f64) -> Option<f64> {
    let first = (lo_hz / resolution_hz).ceil().max(1.0) as usize;
    let last = ((hi_hz / resolution_hz).floor() as usize).min(density.len().checked_sub(1)?);
    let k = (first..=last)
        .filter(|&k| density[k].is_finite() && density[k] > 0.0)
        .max_by(|&a, &b| density[a].total_cmp(&density[b]))?;
    let offset = match (density.get(k.wrapping_sub(1)), density.get(k + 1)) {
        (Some(&a), Some(&c)) if k > 0 && a > 0.0 && c > 0.0 => {
            let (a, b, c) = (a.ln(), density[k].ln(), c.ln());
            let curvature = a - 2.0 * b + c;
            if curvature < 0.0 {
                (0.5 * (a - c) / curvature).clamp(-0.5, 0.5)
            } else {
                0.0
            }
        }
        _ => 0.0,
    };
    Some((k as f64 + offset) * resolution_hz)
}

/// The integral of `density` over `lo_hz..=hi_hz` (whole bins), unit^2: a band's mean
/// square.
pub fn band_power(density: &[f64], resolution_hz: f64, lo_hz: f64, hi_hz: f64) -> f64 {
    let first = (lo_hz / resolution_hz).round().max(0.0) as usize;
    let last = (hi_hz / resolution_hz).round() as usize;
    density
        .iter()
        .enumerate()
        .filter(|(k, _)| (first..=last).contains(k))
        .map(|(_, p)| p * resolution_hz)
        .sum()
}

/// What a spectrum is of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpectrumOf {
    /// Body heave: the mean of the four wheel travels, mm.
    BodyHeave,
    /// Body roll: the mean of the axles' suspension roll, deg.
    BodyRoll,
    /// Body pitch: `(heave_front - heave_rear) / wheelbase`, deg.
    BodyPitch,
    /// One wheel's travel (at the wheel, through its motion ratio), mm.
    Wheel(CornerId),
}

impl SpectrumOf {
    /// The name shown: `body heave`, `FL wheel`.
    pub fn name(self) -> String {
        match self {
            SpectrumOf::BodyHeave => "body heave".to_owned(),
            SpectrumOf::BodyRoll => "body roll".to_owned(),
            SpectrumOf::BodyPitch => "body pitch".to_owned(),
            SpectrumOf::Wheel(c) => format!("{} wheel", c.as_str()),
        }
    }

    /// The signal's unit (the density's is its square per Hz).
    pub fn unit(self) -> &'static str {
        match self {
            SpectrumOf::BodyHeave | SpectrumOf::Wheel(_) => "mm",
            SpectrumOf::BodyRoll | SpectrumOf::BodyPitch => "deg",
        }
    }
}

/// One signal's power spectral density.
#[derive(Clone, Debug)]
pub struct Psd {
    /// The signal.
    pub of: SpectrumOf,
    /// One-sided density per bin of [`Spectra::frequency_hz`], unit^2/Hz.
    pub density: Vec<f64>,
    /// Segments averaged.
    pub segments: usize,
}

/// An axle's body/wheel transmissibility `|H1|` and coherence per bin.
#[derive(Clone, Debug)]
pub struct Transmissibility {
    /// The axle.
    pub axle: AxleId,
    /// `|Pxy| / Pxx`, body over wheel motion.
    pub gain: Vec<f64>,
    /// Magnitude-squared coherence.
    pub coherence: Vec<f64>,
}

/// What a frequency mark is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MarkKind {
    /// The design's ride frequency target.
    Ride,
    /// The roll natural frequency identified from the session's motion.
    RollIdentified,
    /// Wheel hop `sqrt((K_tyre + K_w) / m_u) / 2 pi`, a corner's unsprung mass on the
    /// tyre and the installed wheel rate.
    WheelHop,
}

/// A frequency the report marks on the spectra.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FrequencyMark {
    /// What it is.
    pub kind: MarkKind,
    /// The axle it belongs to.
    pub axle: AxleId,
    /// The frequency, Hz.
    pub hz: f64,
}

/// The session's spectra, for the report.
#[derive(Clone, Debug, Default)]
pub struct Spectra {
    /// The rate the spectra are taken at (the slow clock), Hz.
    pub rate_hz: f64,
    /// Samples per Welch segment.
    pub segment_samples: usize,
    /// Frequency of each bin kept, Hz: `0, df, 2 df, ..` up to [`MAX_SHOWN_HZ`] or the
    /// Nyquist frequency.
    pub frequency_hz: Vec<f64>,
    /// Body heave, roll and pitch, where any segment is valid.
    pub body: Vec<Psd>,
    /// Each wheel's travel, FL to RR, where any segment is valid.
    pub wheels: Vec<Psd>,
    /// Per axle the body/wheel transmissibility where both motions are measured.
    pub transmissibility: Vec<Transmissibility>,
    /// Why there is no transmissibility, where there is none.
    pub transmissibility_reason: Option<String>,
    /// Ride, roll and wheel-hop frequencies to mark, front first.
    pub marks: Vec<FrequencyMark>,
    /// Why there are no spectra, where there are none.
    pub reason: Option<String>,
}

impl Spectra {
    /// The bin spacing, Hz (0 without spectra).
    pub fn resolution_hz(&self) -> f64 {
        self.frequency_hz.get(1).copied().unwrap_or(0.0)
    }

    /// Every spectrum, body first.
    pub fn all(&self) -> impl Iterator<Item = &Psd> {
        self.body.iter().chain(&self.wheels)
    }

    /// Each spectrum's peak over the shown band: the compact form summary.json keeps.
    pub fn peaks(&self) -> Vec<SpectralPeak> {
        let df = self.resolution_hz();
        self.all()
            .map(|p| SpectralPeak {
                signal: p.of.name(),
                unit: p.of.unit(),
                peak_hz: peak_hz(&p.density, df, PEAK_MIN_HZ, MAX_SHOWN_HZ),
                rms: band_power(&p.density, df, MIN_SHOWN_HZ, MAX_SHOWN_HZ).sqrt(),
                segments: p.segments,
            })
            .collect()
    }
}

/// A spectrum in brief (summary.json's `spectra`).
#[derive(Clone, Debug, Serialize)]
pub struct SpectralPeak {
    /// `body heave`, `body roll`, `body pitch`, `FL wheel` .. `RR wheel`.
    pub signal: String,
    /// The signal's unit.
    pub unit: &'static str,
    /// The frequency of the highest density between 2 and 50 Hz (below 2 Hz the driver's
    /// inputs dominate), Hz.
    pub peak_hz: Option<f64>,
    /// The rms over 0.3-50 Hz (the square root of the density's integral), unit.
    pub rms: f64,
    /// Welch segments averaged.
    pub segments: usize,
}

/// The frequencies marked: per axle the design's ride frequency, the identified roll
/// frequency where identified, and wheel hop.
fn marks(
    vehicle: &Vehicle,
    design: &Design,
    identification: &PerAxle<RollIdentification>,
) -> Vec<FrequencyMark> {
    let mut out = Vec::new();
    for id in AxleId::BOTH {
        let axle = vehicle.axle(id);
        let d = &design.axles[id];
        let mut push = |kind, hz: f64| {
            if hz.is_finite() && hz > 0.0 {
                out.push(FrequencyMark { kind, axle: id, hz });
            }
        };
        push(MarkKind::Ride, d.ride_frequency_target_hz);
        if let Some(hz) = identification[id].natural_frequency_hz {
            push(MarkKind::RollIdentified, hz);
        }
        let wheel_rate_n_per_m = d.springs.installed_wheel_rate_n_per_mm * 1000.0;
        let corner_unsprung_kg = axle.unsprung_mass_kg / 2.0;
        push(
            MarkKind::WheelHop,
            ((axle.tyre_rate_n_per_m + wheel_rate_n_per_m) / corner_unsprung_kg).sqrt()
                / (2.0 * PI),
        );
    }
    out
}

/// The wheel's vertical acceleration, m/s^2 up, on the slow clock: the body's at the IMU
/// plus the second derivative of the axle's mean wheel travel (mm, compression: the
/// wheel moving up towards the body), a central second difference (its gain is within
/// 1 % of the exact second derivative up to a twentieth of the rate, 3 % at a tenth).
/// The IMU's acceleration stands for the body's at either axle: pitch is not taken off,
/// so the transmissibility is that of the body at the IMU over each axle's wheels.
/// NaN at both ends and wherever a neighbour is invalid.
fn wheel_acceleration(body_m_s2: &[f64], travel_mm: &[f64], rate_hz: f64) -> Vec<f64> {
    let n = body_m_s2.len().min(travel_mm.len());
    let scale = rate_hz * rate_hz * 1e-3;
    (0..n)
        .map(|i| {
            if i == 0 || i + 1 >= n {
                return f64::NAN;
            }
            let second = (travel_mm[i + 1] - 2.0 * travel_mm[i] + travel_mm[i - 1]) * scale;
            body_m_s2[i] + second
        })
        .collect()
}

/// The session's spectra from its channels (on the slow clock), and the marks from the
/// car, its design and the roll identified.
pub(crate) fn session_spectra(
    ch: &Channels,
    vehicle: &Vehicle,
    design: &Design,
    identification: &PerAxle<RollIdentification>,
) -> Spectra {
    let rate_hz = ch.slow.rate_hz;
    let mut spectra = Spectra {
        rate_hz,
        marks: marks(vehicle, design, identification),
        transmissibility_reason: ch.slow.vertical_m_s2.is_none().then(|| {
            "the pots measure each wheel's travel relative to the body, not the body's or the wheel's own vertical motion; map the IMU's vertical acceleration (`[channels] vertical_acceleration`) for it".to_owned()
        }),
        ..Spectra::default()
    };
    let Some(n) = segment_samples(rate_hz, ch.slow.len) else {
        spectra.reason = Some(format!(
            "{} samples at {rate_hz:.0} Hz hold fewer than {MIN_SEGMENTS} half-overlapping segments of {MIN_SEGMENT_SAMPLES}",
            ch.slow.len
        ));
        return spectra;
    };
    let welch = Welch::new(n, rate_hz);
    let df = welch.resolution_hz();
    let kept = welch.bins().min((MAX_SHOWN_HZ / df).floor() as usize + 1);
    spectra.segment_samples = n;
    spectra.frequency_hz = (0..kept).map(|k| k as f64 * df).collect();
    let (len, factor) = (ch.len, ch.slow.factor);
    let c = &ch.corners;
    let heave_mm = block_means(len, factor, |i| {
        0.25 * (c.fl.wheel_mm(i) + c.fr.wheel_mm(i) + c.rl.wheel_mm(i) + c.rr.wheel_mm(i))
    });
    let (front, rear) = (
        ch.slow.roll_deg(AxleId::Front),
        ch.slow.roll_deg(AxleId::Rear),
    );
    let roll_deg: Vec<f64> = front.iter().zip(rear).map(|(f, r)| 0.5 * (f + r)).collect();
    let to_deg = 180.0 / PI / ch.wheelbase_mm;
    let pitch_deg = block_means(len, factor, |i| {
        let front = 0.5 * (c.fl.wheel_mm(i) + c.fr.wheel_mm(i));
        let rear = 0.5 * (c.rl.wheel_mm(i) + c.rr.wheel_mm(i));
        (front - rear) * to_deg
    });
    let psd = |of: SpectrumOf, x: &[f64]| {
        welch.density(x).map(|(mut density, segments)| {
            density.truncate(kept);
            Psd {
                of,
                density,
                segments,
            }
        })
    };
    spectra.body = [
        (SpectrumOf::BodyHeave, heave_mm),
        (SpectrumOf::BodyRoll, roll_deg),
        (SpectrumOf::BodyPitch, pitch_deg),
    ]
    .into_iter()
    .filter_map(|(of, x)| psd(of, &x))
    .collect();
    spectra.wheels = CornerId::ALL
        .into_iter()
        .filter_map(|id| {
            let corner = &c[id];
            let travel = block_means(len, factor, |i| corner.wheel_mm(i));
            psd(SpectrumOf::Wheel(id), &travel)
        })
        .collect();
    if let Some(body_m_s2) = ch.slow.vertical_m_s2.as_deref() {
        spectra.transmissibility = AxleId::BOTH
            .into_iter()
            .filter_map(|axle| {
                let (l, r) = ch.axle_corners(axle);
                let travel_mm = block_means(len, factor, |i| 0.5 * (l.wheel_mm(i) + r.wheel_mm(i)));
                let wheel_m_s2 = wheel_acceleration(body_m_s2, &travel_mm, rate_hz);
                let h = welch.cross(&wheel_m_s2, body_m_s2)?;
                let (mut gain, mut coherence) = (h.gain(), h.coherence());
                gain.truncate(kept);
                coherence.truncate(kept);
                Some(Transmissibility {
                    axle,
                    gain,
                    coherence,
                })
            })
            .collect();
        if spectra.transmissibility.is_empty() {
            spectra.transmissibility_reason = Some(format!(
                "no stretch of {n} samples ({:.1} s) with valid pots and vertical acceleration",
                n as f64 / rate_hz
            ));
        }
    }
    if spectra.body.is_empty() && spectra.wheels.is_empty() {
        spectra.reason = Some(format!(
            "no stretch of {n} samples ({:.1} s) without an invalid pot sample",
            n as f64 / rate_hz
        ));
    }
    spectra
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seeded normal generator (splitmix64 and Box-Muller): the tests' white noise.
    struct Normal(u64);

    impl Normal {
        fn uniform(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }

        fn sample(&mut self) -> f64 {
            let (u, v) = (self.uniform(), self.uniform());
            (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
        }
    }

    #[test]
    fn the_segment_length_follows_the_rate_and_the_session() {
        // 200 Hz / 0.25 Hz = 800 -> 1024 (nearer than 512); 100 Hz: 400 -> 512.
        assert_eq!(segment_samples(200.0, 12_000), Some(1024));
        assert_eq!(segment_samples(100.0, 100_000), Some(512));
        // 1000 Hz: 4000 -> 4096.
        assert_eq!(segment_samples(1000.0, 1_000_000), Some(4096));
        // 10 s at 200 Hz (2000 samples): 9 * 1024 / 2 = 4608 > 2000, 9 * 256 / 2 = 1152.
        assert_eq!(segment_samples(200.0, 2000), Some(256));
        // Too short for eight segments of 64 (288 samples).
        assert_eq!(segment_samples(200.0, 287), None);
        assert_eq!(segment_samples(200.0, 288), Some(64));
        assert_eq!(segment_samples(f64::NAN, 10_000), None);
        assert_eq!(segment_samples(1e12, 10), None);
    }

    #[test]
    fn a_sine_peaks_at_its_frequency_with_its_mean_square() {
        let (rate, amplitude, f) = (200.0, 2.0, 3.3);
        let x: Vec<f64> = (0..12_000)
            .map(|i| amplitude * (2.0 * PI * f * i as f64 / rate + 0.4).sin())
            .collect();
        let welch = Welch::new(segment_samples(rate, x.len()).unwrap(), rate);
        let (density, segments) = welch.density(&x).unwrap();
        assert_eq!(segments, 22, "(12000 - 1024) / 512 + 1");
        let df = welch.resolution_hz();
        let peak = peak_hz(&density, df, 0.3, 50.0).unwrap();
        assert!((peak - f).abs() / f < 0.02, "peak {peak} Hz");
        // Off the bin grid (3.3 / 0.195 = 16.9 bins): the lobe spreads over bins 15-19.
        let power = band_power(&density, df, f - 6.0 * df, f + 6.0 * df);
        let mean_square = amplitude * amplitude / 2.0;
        assert!(
            (power - mean_square).abs() / mean_square < 0.02,
            "{power} against {mean_square}"
        );
        // And nothing far from it (Hann side lobes fall fast).
        assert!(band_power(&density, df, 10.0, 100.0) < 1e-4 * mean_square);
    }

    #[test]
    fn white_noise_reads_its_variance_over_half_the_rate() {
        let (rate, sigma) = (200.0, 1.5);
        let mut normal = Normal(18);
        let x: Vec<f64> = (0..40_000).map(|_| sigma * normal.sample()).collect();
        let welch = Welch::new(segment_samples(rate, x.len()).unwrap(), rate);
        let (density, _) = welch.density(&x).unwrap();
        let df = welch.resolution_hz();
        let band: Vec<f64> = density
            .iter()
            .enumerate()
            .filter(|(k, _)| (0.3..=50.0).contains(&(*k as f64 * df)))
            .map(|(_, p)| *p)
            .collect();
        let level = band.iter().sum::<f64>() / band.len() as f64;
        let expected = sigma * sigma / (rate / 2.0);
        assert!(
            (level - expected).abs() / expected < 0.05,
            "{level} against {expected}"
        );
        // The whole one-sided density integrates to the variance.
        let total = band_power(&density, df, 0.0, rate / 2.0);
        assert!(
            (total - sigma * sigma).abs() / (sigma * sigma) < 0.05,
            "{total}"
        );
    }

    #[test]
    fn a_segment_with_an_invalid_sample_is_left_out() {
        let rate = 200.0;
        let mut x: Vec<f64> = (0..4608).map(|i| (i as f64 * 0.3).sin()).collect();
        // Segments of 1024 hop by 512: sample 600 sits in the first two.
        x[600] = f64::NAN;
        let welch = Welch::new(1024, rate);
        let (density, segments) = welch.density(&x).unwrap();
        assert_eq!(segments, 8 - 2);
        assert!(density.iter().all(|p| p.is_finite()));
        assert!(welch.density(&[f64::NAN; 2048]).is_none());
    }

    #[test]
    fn the_transmissibility_of_a_first_order_filter_is_its_gain() {
        // y[i] = a y[i-1] + (1 - a) x[i]: |H(f)| = (1 - a) / |1 - a e^(-j w)|.
        let (rate, a) = (200.0, 0.8);
        let mut normal = Normal(7);
        let x: Vec<f64> = (0..40_000).map(|_| normal.sample()).collect();
        let mut y = Vec::with_capacity(x.len());
        let mut state = 0.0;
        for v in &x {
            state = a * state + (1.0 - a) * v;
            y.push(state);
        }
        let welch = Welch::new(1024, rate);
        let spectra = welch.cross(&x, &y).unwrap();
        let gain = spectra.gain();
        let coherence = spectra.coherence();
        let df = welch.resolution_hz();
        for f in [1.0, 5.0, 12.0, 30.0] {
            let k = (f / df).round() as usize;
            let w = 2.0 * PI * k as f64 * df / rate;
            let exact = (1.0 - a) / Complex::new(1.0 - a * w.cos(), a * w.sin()).norm();
            assert!(
                (gain[k] - exact).abs() / exact < 0.03,
                "{f} Hz: {} against {exact}",
                gain[k]
            );
            assert!(coherence[k] > 0.95, "{f} Hz: coherence {}", coherence[k]);
        }
        // The auto spectra agree with the single-signal estimate.
        let (alone, _) = welch.density(&y).unwrap();
        assert!((alone[40] - spectra.output[40]).abs() < 1e-12 * alone[40].max(1.0));
    }

    #[test]
    fn the_body_over_wheel_transmissibility_comes_from_the_imu_and_the_travel() {
        // A wheel moving as noise band-limited by a moving sum, the body following at
        // half its motion: the travel is the other half, the body's acceleration the
        // second difference of its motion. |H| is 0.5 wherever the wheel moves.
        let rate = 200.0;
        let mut noise = Normal(7);
        let raw: Vec<f64> = (0..40_000).map(|_| noise.sample()).collect();
        let wheel_m: Vec<f64> = raw
            .windows(8)
            .map(|w| w.iter().sum::<f64>() * 1e-3)
            .collect();
        let body_m: Vec<f64> = wheel_m.iter().map(|w| 0.5 * w).collect();
        let travel_mm: Vec<f64> = wheel_m
            .iter()
            .zip(&body_m)
            .map(|(w, b)| (w - b) * 1e3)
            .collect();
        let second = |x: &[f64], i: usize| (x[i + 1] - 2.0 * x[i] + x[i - 1]) * rate * rate;
        let body_m_s2: Vec<f64> = (0..body_m.len())
            .map(|i| {
                if i == 0 || i + 1 == body_m.len() {
                    f64::NAN
                } else {
                    second(&body_m, i)
                }
            })
            .collect();
        let wheel_m_s2 = wheel_acceleration(&body_m_s2, &travel_mm, rate);
        for (i, a) in wheel_m_s2
            .iter()
            .enumerate()
            .take(wheel_m.len() - 1)
            .skip(1)
        {
            assert!((a - second(&wheel_m, i)).abs() < 1e-9);
        }
        assert!(wheel_m_s2[0].is_nan() && wheel_m_s2[wheel_m.len() - 1].is_nan());
        let welch = Welch::new(512, rate);
        let h = welch
            .cross(
                &wheel_m_s2[1..wheel_m.len() - 1],
                &body_m_s2[1..wheel_m.len() - 1],
            )
            .unwrap();
        let df = welch.resolution_hz();
        for (k, (g, c)) in h.gain().iter().zip(h.coherence()).enumerate() {
            let f = k as f64 * df;
            if (1.0..20.0).contains(&f) {
                assert!((g - 0.5).abs() < 1e-6, "{f} Hz: {g}");
                assert!(c > 0.999, "{f} Hz: coherence {c}");
            }
        }
    }

    #[test]
    fn no_positive_density_has_no_peak() {
        assert_eq!(peak_hz(&[0.0; 10], 1.0, 0.0, 9.0), None);
        assert_eq!(peak_hz(&[], 1.0, 0.0, 9.0), None);
        // The band past the spectrum's end is cut to it.
        assert_eq!(peak_hz(&[0.0, 1.0, 4.0, 1.0], 1.0, 0.0, 50.0), Some(2.0));
    }
}
