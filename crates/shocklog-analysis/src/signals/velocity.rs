//! The damper velocity filter: a Savitzky-Golay derivative chosen from the pot rate
//! (or as configured), resolved once per session into coefficients and the report of
//! what was applied (`summary.filter`). The choice and its noise trade-off are in
//! docs/analysis.md ("Damper velocity").

use super::{FilterReport, SignalError};
use crate::dsp;
use serde::Serialize;

/// Polynomial order of the filter chosen from the pot rate: order 6 keeps the
/// derivative flat (within 0.5 %) to 20 Hz with a window long enough to hold the noise
/// down, where order 2 must be so short (or so attenuating) that either the noise floor
/// or the loss of wheel hop biases the velocities (docs/analysis.md, "Damper velocity").
pub const AUTO_ORDER: usize = 6;
/// Window of the filter chosen from the pot rate, s: about 38 ms puts the -3 dB point
/// near 50 Hz at every rate from 200 Hz up, well above wheel hop (12-20 Hz).
pub const AUTO_WINDOW_S: f64 = 0.038;
/// Fewest samples of the chosen window: seven is the least an order-6 fit takes.
pub const AUTO_MIN_SAMPLES: usize = 7;
/// Below this pot rate a warning says what the velocities lose, Hz.
pub const LOW_RATE_HZ: f64 = 200.0;
/// What low pot rates miss, measured in the simulator (`accuracy_velocity` example:
/// autocross, 120 s, its default track, seeds 1-3, pot noise 0-0.02 mm, worst corner):
/// per pot rate, Hz, the share of the true damper-velocity variance the velocities miss
/// (`1 - rms^2 / rms_true^2`, %) and how far low the share above 50 mm/s reads (%), each
/// as the range over the seeds and noises (docs/analysis.md, "Damper velocity").
pub const LOW_RATE_MEASURED: [(f64, [f64; 2], f64); 3] = [
    (77.0, [3.7, 6.0], 8.8),
    (100.0, [1.4, 3.7], 5.0),
    (150.0, [0.0, 0.8], 1.9),
];
/// The wheel-hop band of an FS car, Hz (damping.md): where a filter must pass.
pub const WHEEL_HOP_HZ: [f64; 2] = [12.0, 20.0];

/// Velocity from position: a Savitzky-Golay derivative.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum VelocityFilter {
    /// Order [`AUTO_ORDER`] over about [`AUTO_WINDOW_S`] at the analysis (pot) rate, at
    /// least [`AUTO_MIN_SAMPLES`] samples: the default.
    #[default]
    FromPotRate,
    /// As `[analysis.velocity_filter]` says.
    Configured {
        /// Window length in ms (rounded to an odd number of samples at the analysis rate).
        window_ms: f64,
        /// Polynomial order, 1 to 8 (the derivative of orders 1 and 2 is the same).
        order: usize,
    },
}

/// Where the applied filter came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FilterSource {
    /// Chosen from the pot rate (no `window_ms` or `order` configured).
    ChosenFromPotRate,
    /// `[analysis.velocity_filter]` as configured.
    Configured,
}

/// The filter resolved for one analysis rate: coefficients (unit spacing; scale by the
/// rate) and the report.
#[derive(Clone, Debug)]
pub(crate) struct ResolvedFilter {
    pub(crate) coefficients: Vec<f64>,
    pub(crate) report: FilterReport,
}

impl VelocityFilter {
    /// The window (samples, odd) and order at `rate_hz`.
    fn window_and_order(&self, rate_hz: f64) -> (usize, usize) {
        match *self {
            VelocityFilter::FromPotRate => {
                let n = ((AUTO_WINDOW_S * rate_hz).round() as usize) | 1;
                (n.max(AUTO_MIN_SAMPLES), AUTO_ORDER)
            }
            // At least the samples the order needs (the rounding warning then says
            // what was used).
            VelocityFilter::Configured { window_ms, order } => (
                (((window_ms * 1e-3 * rate_hz).round() as usize) | 1).max((order + 1) | 1),
                order,
            ),
        }
    }

    /// The coefficients and the report at the analysis rate `rate_hz`, with warnings
    /// when a configured window becomes a different length in samples and when the rate
    /// is under [`LOW_RATE_HZ`].
    pub(crate) fn resolve(&self, rate_hz: f64) -> Result<ResolvedFilter, SignalError> {
        let (window_samples, order) = self.window_and_order(rate_hz);
        let coefficients = dsp::savitzky_golay_coefficients(window_samples / 2, order, 1).ok_or(
            SignalError::Filter {
                window: window_samples,
                order,
            },
        )?;
        let cutoff_hz = dsp::derivative_cutoff_hz(&coefficients, rate_hz);
        let window_ms = window_samples as f64 / rate_hz * 1000.0;
        let noise_gain = coefficients.iter().map(|c| c * c).sum::<f64>().sqrt() * rate_hz;
        let gain_at_20_hz = if WHEEL_HOP_HZ[1] < rate_hz / 2.0 {
            dsp::derivative_gain(&coefficients, rate_hz, WHEEL_HOP_HZ[1])
        } else {
            0.0
        };
        let mut warnings = Vec::new();
        let (source, configured_window_ms) = match *self {
            VelocityFilter::FromPotRate => (FilterSource::ChosenFromPotRate, None),
            VelocityFilter::Configured {
                window_ms: asked, ..
            } => {
                // The window is a whole, odd number of samples: say when that is not the
                // length asked for (more than 1 % or 0.05 ms off).
                if (window_ms - asked).abs() > (0.01 * asked).max(0.05) {
                    warnings.push(format!(
                        "the velocity filter's window of `{asked}` ms is {window_samples} samples at {rate_hz:.0} Hz, \
                         so {window_ms:.1} ms was used (-3 dB at {cutoff_hz:.0} Hz)"
                    ));
                }
                (FilterSource::Configured, Some(asked))
            }
        };
        if rate_hz < LOW_RATE_HZ {
            warnings.push(low_rate_warning(rate_hz, cutoff_hz, gain_at_20_hz));
        }
        Ok(ResolvedFilter {
            report: FilterReport {
                kind: "savitzky_golay",
                order,
                window_samples,
                window_ms,
                cutoff_hz,
                effect: format!(
                    "velocity content above about {cutoff_hz:.0} Hz is attenuated (pot noise and wheel hop beyond it); \
                     at 20 Hz the filter passes {:.1} %; pot noise of 0.01 mm rms reads as {:.2} mm/s rms",
                    100.0 * gain_at_20_hz,
                    0.01 * noise_gain
                ),
                source,
                configured_window_ms,
                gain_at_20_hz,
                noise_gain_mm_s_per_mm: noise_gain,
                warnings,
            },
            coefficients,
        })
    }
}

/// What a pot rate under [`LOW_RATE_HZ`] loses, in words.
fn low_rate_warning(rate_hz: f64, cutoff_hz: f64, gain_at_20_hz: f64) -> String {
    let nyquist = rate_hz / 2.0;
    let [hop_low, hop_high] = WHEEL_HOP_HZ;
    let band = if nyquist <= hop_low {
        format!("wheel hop ({hop_low:.0}-{hop_high:.0} Hz) is above the Nyquist frequency ({nyquist:.0} Hz) and is lost or aliased")
    } else if nyquist <= hop_high {
        format!("wheel hop ({hop_low:.0}-{hop_high:.0} Hz) reaches past the Nyquist frequency ({nyquist:.0} Hz): its upper part is lost or aliased")
    } else {
        format!(
            "wheel hop ({hop_low:.0}-{hop_high:.0} Hz) is passed at {:.0} % at {hop_high:.0} Hz",
            100.0 * gain_at_20_hz
        )
    };
    let measured: Vec<String> = LOW_RATE_MEASURED
        .iter()
        .map(|(rate, [low, high], share)| {
            let missed = if *low <= 0.0 {
                format!("under {:.0} %", high.ceil())
            } else {
                format!("{low:.1}-{high:.1} %")
            };
            format!("{rate:.0} Hz {missed} (share above 50 mm/s up to {share:.0} % low)")
        })
        .collect();
    format!(
        "the pots are sampled at {rate_hz:.0} Hz, under {LOW_RATE_HZ:.0} Hz: damper velocities above about \
         {cutoff_hz:.0} Hz are attenuated and {band}; on an FS car wheel hop and kerb strikes carry much of the \
         velocity above the knee, so the rms, the high-speed share and the damping at speed read low. \
         Measured in the simulator on its default track, the velocities miss this share of the true \
         damper-velocity variance: {}; a rougher track loses more (docs/analysis.md, \"Damper velocity\"). \
         Log the pots at 500 Hz or more",
        measured.join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_8_differentiates_its_polynomials_exactly_at_every_window() {
        // The normal equations of the highest configurable order stay well conditioned
        // from the shortest window to a long one.
        let p = |x: f64| {
            (0..=8)
                .map(|k| (k as f64 + 1.0) * 0.1 * x.powi(k))
                .sum::<f64>()
        };
        let dp = |x: f64| {
            (1..=8)
                .map(|k| (k as f64 + 1.0) * 0.1 * k as f64 * x.powi(k - 1))
                .sum::<f64>()
        };
        for half in [4usize, 10, 100] {
            let c = dsp::savitzky_golay_coefficients(half, 8, 1).unwrap();
            // Samples 0.01 apart around x = 0.3 (unit spacing: scale by 1 / 0.01).
            let h = 0.01 / half as f64 * 4.0;
            let estimate: f64 = c
                .iter()
                .enumerate()
                .map(|(k, w)| w * p(0.3 + (k as f64 - half as f64) * h))
                .sum::<f64>()
                / h;
            let exact = dp(0.3);
            assert!(
                ((estimate - exact) / exact).abs() < 1e-9,
                "{half}: {estimate} vs {exact}"
            );
        }
    }

    #[test]
    fn the_configured_window_alone_is_the_default_filter() {
        for rate in [200.0, 500.0, 1000.0] {
            let auto = VelocityFilter::FromPotRate.window_and_order(rate);
            let window_only = VelocityFilter::Configured {
                window_ms: AUTO_WINDOW_S * 1000.0,
                order: AUTO_ORDER,
            }
            .window_and_order(rate);
            assert_eq!(auto, window_only, "{rate} Hz");
        }
        // A window too short for the order takes the samples the order needs.
        let short = VelocityFilter::Configured {
            window_ms: 2.0,
            order: 8,
        };
        assert_eq!(short.window_and_order(500.0), (9, 8));
        assert!(short.resolve(500.0).is_ok());
    }
}
