//! Building every channel: the analysis clock from the corner pots, the pots prepared
//! and differentiated on every core, the optional channels on the slow clock, roll.

use super::prepare::prepare_samples;
use super::source::{find_index, mapped, Samples, Source};
use super::{
    ChannelQuality, Channels, Clock, CornerSeries, DriverChannels, HeaveSeries, SignalError,
    Signals, SlowChannels,
};
use crate::dsp;
use crate::settings::Settings;
use rayon::prelude::*;
use shocklog_ingest::table::median_interval_ns;
use shocklog_ingest::{SignalData, SignalTable};
use shocklog_vehicle::channels::{Channel, ChannelMap};
use shocklog_vehicle::{AxleId, CornerId, PerAxle, PerCorner, Vehicle};
use std::collections::HashMap;

/// The slow clock's target rate, Hz: the analysis clock is decimated by the whole factor
/// that brings it nearest this from above.
pub const SLOW_RATE_HZ: f64 = 200.0;

/// Builds every channel from the decoded log, per the vehicle's channel map and the
/// settings, consuming the table: each signal's samples are freed once its channel is on
/// its clock, so the decoded log and the channels are never both held whole.
pub fn build(
    table: SignalTable,
    vehicle: &Vehicle,
    settings: &Settings,
) -> Result<Signals, SignalError> {
    // A signal is handed over when the last role mapping it is prepared.
    let mut uses: HashMap<String, usize> = HashMap::new();
    if let Some(map) = &vehicle.channels {
        for channel in mapped(map) {
            *uses.entry(channel.signal.clone()).or_default() += 1;
        }
    }
    let names = table.non_empty().map(|s| s.name.clone()).collect();
    let log_start_ns = table.span_ns().map(|s| s.0);
    let mut table = table;
    // Signals no role maps are never read: free them before the channels are built
    // (their names stay for the messages about missing channels).
    for signal in &mut table.signals {
        if !uses.contains_key(&signal.name) {
            signal.time_ns = Vec::new();
            signal.values = Vec::new();
        }
    }
    build_inner(
        &mut Source {
            table,
            uses,
            names,
            log_start_ns,
        },
        vehicle,
        settings,
    )
}

/// The block means of `value(i)` over the analysis-clock samples of each slow sample,
/// NaN where a block holds an invalid sample.
pub(crate) fn block_means(len: usize, factor: usize, value: impl Fn(usize) -> f64) -> Vec<f64> {
    (0..len.div_ceil(factor))
        .map(|j| {
            let (a, b) = (j * factor, ((j + 1) * factor).min(len));
            (a..b).map(&value).sum::<f64>() / (b - a) as f64
        })
        .collect()
}

fn build_inner(
    source: &mut Source,
    vehicle: &Vehicle,
    settings: &Settings,
) -> Result<Signals, SignalError> {
    let table = &source.table;
    let map: &ChannelMap = vehicle.channels.as_ref().ok_or(SignalError::NoChannelMap)?;
    let pots = [&map.pots.fl, &map.pots.fr, &map.pots.rl, &map.pots.rr];
    let mut spans = Vec::new();
    let mut pot_rates = Vec::new();
    let names = source.names();
    for (corner, channel) in CornerId::ALL.into_iter().zip(pots) {
        let role = format!("pots.{}", corner.as_str().to_lowercase());
        let signal = &table.signals[find_index(table, &names, &role, channel)?];
        spans.push((signal.time_ns[0], signal.time_ns[signal.len() - 1]));
        pot_rates.push(median_interval_ns(&signal.time_ns));
    }
    let start = spans.iter().map(|s| s.0).max().unwrap_or(0);
    let end = spans.iter().map(|s| s.1).min().unwrap_or(0);
    if end <= start {
        return Err(SignalError::NoOverlap);
    }
    let log_start_ns = source.log_start_ns.unwrap_or(start);
    let rate_hz = settings.rate_hz.unwrap_or_else(|| {
        let median = pot_rates.iter().copied().max().unwrap_or(2_000_000).max(1);
        (1e9 / median as f64).round()
    });
    let step_ns = 1e9 / rate_hz;
    let span_samples = (end - start) as f64 / step_ns;
    // The clock may not outgrow the pots: a timestamp jump (a logger clock starting at
    // 1970, then set) would otherwise ask for a grid of billions of samples.
    let most_pot_samples = pots
        .iter()
        .filter_map(|c| table.get(&c.signal))
        .map(SignalData::len)
        .max()
        .unwrap_or(0);
    let limit = (4 * most_pot_samples).max(1024) as f64 * (1e9 / step_ns)
        / (1e9 / pot_rates.iter().copied().max().unwrap_or(1).max(1) as f64);
    if span_samples > limit.max(1024.0) {
        return Err(SignalError::Span {
            span_s: (end - start) as f64 * 1e-9,
            samples: most_pot_samples,
        });
    }
    let len = span_samples.floor() as usize + 1;
    let clock = Clock {
        start_ns: start,
        step_ns,
        len,
    };
    let factor = ((rate_hz / SLOW_RATE_HZ).floor() as usize).max(1);
    let slow_clock = Clock {
        start_ns: start + ((factor - 1) as f64 * step_ns / 2.0 + 0.5) as i64,
        step_ns: step_ns * factor as f64,
        len: len.div_ceil(factor),
    };

    let filter = settings.velocity_filter.resolve(rate_hz)?;
    let coefficients = &filter.coefficients;

    // The pots: handed over in order (the first missing one is the error), then
    // prepared and differentiated on every core.
    let mut pot_jobs: Vec<(String, &Channel, Samples<'_>)> = Vec::new();
    for (corner, channel) in CornerId::ALL.into_iter().zip(pots) {
        let role = format!("pots.{}", corner.as_str().to_lowercase());
        let samples = source.take(&role, channel)?;
        pot_jobs.push((role, channel, samples));
    }
    let mut unmapped_heave = Vec::new();
    let mut heave_axles = Vec::new();
    for (axle, channel) in [
        (AxleId::Front, &map.pots.heave_front),
        (AxleId::Rear, &map.pots.heave_rear),
    ] {
        // Only where the car (as set up for this session) has a heave damper.
        let (Some(channel), Some(_)) = (channel, &vehicle.axle(axle).heave_damper) else {
            if vehicle.axle(axle).heave_damper.is_some() {
                unmapped_heave.push(axle);
            }
            continue;
        };
        let role = format!("pots.heave_{}", axle.as_str());
        let samples = source.take(&role, channel)?;
        pot_jobs.push((role, channel, samples));
        heave_axles.push(axle);
    }
    let prepared: Vec<(Vec<f64>, Vec<f64>, ChannelQuality)> = pot_jobs
        .into_par_iter()
        .map(|(role, channel, samples)| {
            let (damper_mm, q, mut damper_velocity_mm_s) =
                prepare_samples(&role, channel, samples, &clock, log_start_ns, true);
            // Into the source samples' buffer, already paged in.
            dsp::convolve_centred_into(
                &damper_mm,
                coefficients,
                rate_hz,
                &mut damper_velocity_mm_s,
            );
            damper_velocity_mm_s.shrink_to_fit();
            (damper_mm, damper_velocity_mm_s, q)
        })
        .collect();
    let mut quality = Vec::new();
    let mut corners = Vec::new();
    let mut heave = Vec::new();
    for (k, (damper_mm, damper_velocity_mm_s, q)) in prepared.into_iter().enumerate() {
        quality.push(q);
        if let Some(&corner) = CornerId::ALL.get(k) {
            corners.push(CornerSeries::new(
                corner.as_str(),
                damper_mm,
                damper_velocity_mm_s,
                vehicle
                    .axle(corner.axle())
                    .corner
                    .damper_motion_ratio
                    .clone(),
            ));
        } else if let Some(&axle) = heave_axles.get(k - CornerId::ALL.len()) {
            heave.push(HeaveSeries {
                axle,
                damper_mm,
                damper_velocity_mm_s,
            });
        }
    }
    // The first four prepared channels are the corners, in `CornerId::ALL` order: four
    // corner jobs were queued above (a missing pot returned early), so this holds.
    let corners: [CornerSeries; 4] = corners.try_into().map_err(|_| SignalError::NoOverlap)?;
    let corners = PerCorner::from_array(corners);
    for axle in unmapped_heave {
        quality.push(ChannelQuality {
            role: format!("pots.heave_{}", axle.as_str()),
            warnings: vec![format!(
                "the {} axle has a heave damper but `[channels.pots] heave_{}` is not mapped: its heave mode cannot be computed",
                axle.as_str(),
                axle.as_str()
            )],
            ..ChannelQuality::default()
        });
    }
    let mut optional =
        |role: &str, channel: &Option<Channel>| -> Result<Option<Vec<f64>>, SignalError> {
            let Some(channel) = channel else {
                return Ok(None);
            };
            // A channel logged faster than the slow clock is resampled on the analysis
            // clock and block-averaged, as roll is: no aliasing, and a_y and roll see
            // the same filter in the roll fit.
            let source_rate = source
                .table
                .get(&channel.signal)
                .map_or(0.0, SignalData::rate_hz);
            let prepared = if source_rate > 1.05 * slow_clock.rate_hz() && factor > 1 {
                source
                    .prepare(role, channel, &clock, log_start_ns, false)
                    .map(|(full, mut q)| {
                        let slow = block_means(len, factor, |i| full[i]);
                        q.invalid_resampled = slow.iter().filter(|v| v.is_nan()).count();
                        (slow, q)
                    })
            } else {
                source.prepare(role, channel, &slow_clock, log_start_ns, false)
            };
            // An optional channel the log lacks is left out with a warning; the analysis
            // works from the pots and a_y alone.
            match prepared {
                Ok((values, q)) => {
                    quality.push(q);
                    Ok(Some(values))
                }
                Err(SignalError::TooShort { samples, .. }) if role != "lateral_acceleration" => {
                    quality.push(ChannelQuality {
                        role: role.to_owned(),
                        signal: channel.signal.clone(),
                        samples,
                        warnings: vec![format!("only {samples} samples; left out")],
                        ..ChannelQuality::default()
                    });
                    Ok(None)
                }
                Err(SignalError::Missing { hint, .. }) if role != "lateral_acceleration" => {
                    quality.push(ChannelQuality {
                        role: role.to_owned(),
                        signal: channel.signal.clone(),
                        warnings: vec![format!("not in the log{hint}; left out")],
                        ..ChannelQuality::default()
                    });
                    Ok(None)
                }
                Err(error) => Err(error),
            }
        };
    let lateral_m_s2 = optional("lateral_acceleration", &map.lateral_acceleration)?;
    let longitudinal_m_s2 = optional("longitudinal_acceleration", &map.longitudinal_acceleration)?;
    let speed_kmh = optional("speed", &map.speed)?;
    let brake_bar = optional("brake_pressure", &map.brake_pressure)?;
    let steering_deg = optional("steering_angle", &map.steering_angle)?;
    let yaw_rate_deg_s = optional("yaw_rate", &map.yaw_rate)?;
    let vertical_m_s2 = optional("vertical_acceleration", &map.vertical_acceleration)?;
    // a_y = r v, for the roll fit and gradient (the accelerometer's vibration biases a
    // least-squares fit that takes it as exact).
    let lateral_kinematic_m_s2 = yaw_rate_deg_s
        .as_ref()
        .zip(speed_kmh.as_ref())
        .map(|(yaw, speed)| kinematic_lateral_m_s2(yaw, speed, settings.conditions.standstill_kmh));
    let roll_deg = PerAxle::from_fn(|axle| {
        let to_deg = 180.0 / std::f64::consts::PI / (vehicle.axle(axle).track_m * 1000.0);
        let [l, r] = CornerId::of_axle(axle).map(|c| &corners[c]);
        block_means(len, factor, |i| (l.wheel_mm(i) - r.wheel_mm(i)) * to_deg)
    });
    let channels = Channels {
        rate_hz,
        start_ns: start,
        len,
        corners,
        heave,
        track_mm: PerAxle::from_fn(|axle| vehicle.axle(axle).track_m * 1000.0),
        wheelbase_mm: vehicle.wheelbase_m * 1000.0,
        slow: SlowChannels {
            factor,
            rate_hz: slow_clock.rate_hz(),
            len: slow_clock.len,
            lateral_m_s2,
            lateral_kinematic_m_s2,
            vertical_m_s2,
            roll_deg,
        },
        quality,
        filter: filter.report,
    };
    Ok(Signals {
        channels,
        driver: DriverChannels {
            longitudinal_m_s2,
            speed_kmh,
            brake_bar,
            steering_deg,
            yaw_rate_deg_s,
        },
    })
}

/// `a_y = r v` from the yaw rate less its reading at rest (a gyro's bias, which `v`
/// would scale into a false a_y) and the speed, m/s^2. The reading at rest is the mean
/// yaw rate where the car stands: speed below `standstill_kmh`, the conditions' standing
/// rule where speed is logged (as it is here). Without a standstill, no zero is taken off.
pub(crate) fn kinematic_lateral_m_s2(
    yaw_rate_deg_s: &[f64],
    speed_kmh: &[f64],
    standstill_kmh: f64,
) -> Vec<f64> {
    let (sum, count) = yaw_rate_deg_s
        .iter()
        .zip(speed_kmh)
        .filter(|(r, v)| r.is_finite() && v.is_finite() && **v < standstill_kmh)
        .fold((0.0, 0usize), |(sum, count), (r, _)| (sum + r, count + 1));
    let zero_deg_s = if count > 0 { sum / count as f64 } else { 0.0 };
    yaw_rate_deg_s
        .iter()
        .zip(speed_kmh)
        .map(|(r, v)| (r - zero_deg_s).to_radians() * v / 3.6)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::kinematic_lateral_m_s2;

    #[test]
    fn the_gyro_reading_at_rest_is_taken_off_the_kinematic_lateral_acceleration() {
        // A 0.2 deg/s bias: standing 0-2 samples, then 0.5 rad/s at 36 km/h (10 m/s).
        let bias = 0.2;
        let yaw = [bias, bias, bias, 0.5_f64.to_degrees() + bias, bias];
        let speed = [0.0, 1.0, 0.0, 36.0, 36.0];
        let a_y = kinematic_lateral_m_s2(&yaw, &speed, 5.0);
        assert!((a_y[3] - 5.0).abs() < 1e-9, "{a_y:?}");
        assert!(a_y[4].abs() < 1e-9, "{a_y:?}");
        // Never standing: nothing to zero with, the reading is taken as it is.
        let a_y = kinematic_lateral_m_s2(&yaw[3..], &speed[3..], 5.0);
        assert!((a_y[1] - bias.to_radians() * 10.0).abs() < 1e-9, "{a_y:?}");
    }
}
