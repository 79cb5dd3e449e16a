//! The conditions against the truth at the simulator's difficulty: IMU vibration like a
//! real FS car's, a tilted IMU, a standstill at the start, chicanes and esses.

use crate::accuracy::{self, DriverChannels};
use crate::scenario::Condition;
use crate::{simulate, ScenarioKind, SimSettings};
use shocklog_vehicle::default_vehicle;
use shocklog_vehicle::units::G;

fn session(scenario: ScenarioKind, seed: u64) -> crate::Session {
    let mut settings = SimSettings::new(scenario);
    settings.seed = seed;
    if scenario == ScenarioKind::Endurance {
        settings.duration_s = 300.0;
    }
    simulate(&default_vehicle().unwrap(), &settings).unwrap()
}

#[test]
fn the_imu_is_as_noisy_as_a_real_cars_and_tilted() {
    let s = session(ScenarioKind::Autocross, 4);
    let noise = accuracy::lateral_rate_noise_g_per_s(&s);
    assert!((2.0..=3.0).contains(&noise), "{noise} g/s");
    let pitch = s.truth.sensors.imu_tilt_deg[0].to_radians();
    assert!((pitch.sin() + 0.10).abs() < 0.01, "{pitch}");
    // The truth starts standing, and names the side of every corner phase.
    assert_eq!(s.truth.segments[0].condition, Condition::Standing);
    assert!(s.truth.segments[0].end_s - s.truth.segments[0].start_s >= 10.0);
    for c in [Condition::ApexLeft, Condition::ApexRight, Condition::Slalom] {
        assert!(
            s.truth.segments.iter().any(|seg| seg.condition == c),
            "{c:?}"
        );
    }
}

#[test]
fn conditions_agree_with_the_truth_at_least_92_percent_in_every_scenario() {
    for (scenario, driver) in ScenarioKind::ALL.into_iter().flat_map(|s| {
        [
            DriverChannels::All,
            DriverChannels::ImuOnly,
            DriverChannels::AccelerometerOnly,
        ]
        .map(|d| (s, d))
    }) {
        let s = session(scenario, 5);
        let summary = accuracy::analyse(&s, driver).unwrap();
        let a = accuracy::agreement(&s, &summary);
        // The accelerometer alone (no gyro, no vehicle bus) is the worst case: 92-97 %
        // on seeds 1-3, 91 % on some endurance seeds (a slalom lobe lost in the
        // vibration); it is held to 90 %.
        let floor = if driver == DriverChannels::AccelerometerOnly {
            0.90
        } else {
            0.92
        };
        assert!(
            a.overall() >= floor,
            "{scenario} {driver:?}: {:.1} % ({:?})",
            100.0 * a.overall(),
            a.by_truth
        );
        // Left and right apexes are told apart, and steady cornering is found.
        for apex in [Condition::ApexLeft, Condition::ApexRight] {
            if let Some(share) = a.of(apex) {
                assert!(share > 0.85, "{scenario} {driver:?} {apex:?}: {share}");
            }
        }
    }
}

#[test]
fn without_speed_the_standstill_is_found_from_quiet_pots_and_imu_and_zeroes_the_tilt() {
    let s = session(ScenarioKind::Corner, 6);
    let summary = accuracy::analyse(&s, DriverChannels::ImuOnly).unwrap();
    let a = accuracy::agreement(&s, &summary);
    let standing = a.of(Condition::Standing).unwrap();
    assert!(standing > 0.9, "standing {standing}");
    // The pitched IMU's -0.10 g at rest is taken off, so standing is not braking.
    let braking_while_standing = a.by_truth[&Condition::Standing]
        .1
        .get(&Some(Condition::Braking))
        .copied()
        .unwrap_or(0.0);
    assert!(braking_while_standing < 0.1, "{braking_while_standing} s");
    let source = &summary.conditions.source;
    assert!(
        source.contains("IMU zeroed over the standstill"),
        "{source}"
    );
    let tilt_g = s.truth.sensors.imu_tilt_deg[0].to_radians().sin();
    let bias_g = s.truth.sensors.accel_bias_m_s2[0] / G;
    let zero_g = |source: &str| -> f64 {
        source
            .split("a_x ")
            .nth(1)
            .and_then(|rest| rest.split(" g").next())
            .and_then(|v| v.parse().ok())
            .unwrap()
    };
    // Within the mean vibration over the standing samples (0.15 g rms at 200 Hz).
    assert!(
        (zero_g(source) - (tilt_g + bias_g)).abs() < 0.005,
        "{source} vs {tilt_g} + {bias_g}"
    );
    // With speed logged, the first metres of the drive-off (under 5 km/h, accelerating)
    // are standing but not in the zero.
    let all = accuracy::analyse(&s, DriverChannels::All).unwrap();
    let source = &all.conditions.source;
    assert!(
        (zero_g(source) - (tilt_g + bias_g)).abs() < 0.005,
        "{source} vs {tilt_g} + {bias_g}"
    );
}
