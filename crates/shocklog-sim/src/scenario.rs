//! Driving scenarios: scripted speed and lateral-acceleration histories with the true
//! condition segments, and the driver channels derived from them (yaw rate, steering,
//! brake pressure, throttle).
//!
//! A script is two keyframe lists, speed and lateral acceleration, interpolated with the
//! quintic smoothstep `10u^3 - 15u^4 + 6u^5` between keyframes. Speed is therefore C2 and
//! the longitudinal acceleration `a_x = dv/dt` C1 (zero at every speed keyframe); lateral
//! acceleration is C2. No input has a kink, so the dampers see realistic velocities.
//!
//! Signs (ISO 8855): `a_x` forward positive (braking negative), `a_y` to the left
//! positive (a left turn), yaw rate positive turning left, steering positive to the left.

use crate::rng::{Rng, Stream};
use serde::{Deserialize, Serialize};
use shocklog_vehicle::units::G;

/// The scenarios `shocklog simulate` knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ScenarioKind {
    /// Pylon slalom at about 13 m/s, pylons 12.5-17 m apart, about 1.15 g.
    Slalom,
    /// Corners after straights, alternately left and right: braking, entry, apex at
    /// 1.4 g, exit, straight.
    Corner,
    /// Autocross laps of about 65 s: straights, braking, corners, a chicane, esses
    /// (alternating corners of unequal length) and a pylon slalom.
    Autocross,
    /// Many autocross-like laps, each a little different (from the seed).
    Endurance,
}

impl ScenarioKind {
    /// Every scenario.
    #[cfg(test)]
    pub(crate) const ALL: [ScenarioKind; 4] = [
        ScenarioKind::Slalom,
        ScenarioKind::Corner,
        ScenarioKind::Autocross,
        ScenarioKind::Endurance,
    ];

    /// The name on the command line.
    pub(crate) fn as_str(self) -> &'static str {
        match self {
            ScenarioKind::Slalom => "slalom",
            ScenarioKind::Corner => "corner",
            ScenarioKind::Autocross => "autocross",
            ScenarioKind::Endurance => "endurance",
        }
    }

    /// The duration used when none is given, s.
    pub(crate) fn default_duration_s(self) -> f64 {
        match self {
            ScenarioKind::Slalom => 45.0,
            ScenarioKind::Corner => 35.0,
            ScenarioKind::Autocross => 75.0,
            ScenarioKind::Endurance => 22.0 * 60.0,
        }
    }
}

impl std::fmt::Display for ScenarioKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The driving conditions of the script are the analysis's: the truth's segments and the
/// detected ones are compared label by label.
pub(crate) use shocklog_analysis::conditions::{Condition, Side};

/// A stretch of the script in one condition, in script time (s from the start).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Segment {
    /// Start, s from the start of the script.
    pub(crate) start_s: f64,
    /// End, s from the start of the script.
    pub(crate) end_s: f64,
    /// What the car is doing.
    pub(crate) condition: Condition,
}

/// What the driver and the car do at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Drive {
    /// Forward speed, m/s.
    pub(crate) speed_m_s: f64,
    /// Longitudinal acceleration, forward positive, m/s^2.
    pub(crate) a_x_m_s2: f64,
    /// Lateral acceleration, left positive, m/s^2.
    pub(crate) a_y_m_s2: f64,
    /// Yaw rate, turning left positive, rad/s.
    pub(crate) yaw_rate_rad_s: f64,
    /// Steering-wheel angle, left positive, deg.
    pub(crate) steering_deg: f64,
    /// Brake line pressure, bar.
    pub(crate) brake_pressure_bar: f64,
    /// Throttle pedal, %.
    pub(crate) throttle_pct: f64,
}

/// Steering ratio (steering wheel over road wheel).
const STEERING_RATIO: f64 = 4.5;
/// Understeer gradient at the road wheels, deg per g.
const UNDERSTEER_DEG_PER_G: f64 = 0.5;
/// Brake line pressure per g of deceleration, bar.
const BRAKE_BAR_PER_G: f64 = 35.0;

/// Quintic smoothstep and its derivative in `u`.
fn smoothstep(u: f64) -> (f64, f64) {
    let u = u.clamp(0.0, 1.0);
    let u2 = u * u;
    (
        u2 * u * (10.0 - 15.0 * u + 6.0 * u2),
        30.0 * u2 * (1.0 - 2.0 * u + u2),
    )
}

/// A keyframed channel: value and slope at a time; held before the first and after the
/// last keyframe.
#[derive(Clone, Debug, Default)]
struct Keyframes {
    t_s: Vec<f64>,
    value: Vec<f64>,
}

impl Keyframes {
    fn push(&mut self, t_s: f64, value: f64) {
        if let Some(&last) = self.t_s.last() {
            if t_s <= last {
                // Same instant: the later value wins (keeps the list strictly increasing).
                if let Some(v) = self.value.last_mut() {
                    *v = value;
                }
                return;
            }
        }
        self.t_s.push(t_s);
        self.value.push(value);
    }

    fn last_value(&self) -> f64 {
        self.value.last().copied().unwrap_or(0.0)
    }

    /// Value and time derivative at `t_s`.
    fn at(&self, t_s: f64) -> (f64, f64) {
        let n = self.t_s.len();
        if n == 0 {
            return (0.0, 0.0);
        }
        if t_s <= self.t_s[0] {
            return (self.value[0], 0.0);
        }
        if t_s >= self.t_s[n - 1] {
            return (self.value[n - 1], 0.0);
        }
        let i = self.t_s.partition_point(|&t| t <= t_s);
        let (t0, t1) = (self.t_s[i - 1], self.t_s[i]);
        let (v0, v1) = (self.value[i - 1], self.value[i]);
        let span = t1 - t0;
        let (s, ds) = smoothstep((t_s - t0) / span);
        (v0 + (v1 - v0) * s, (v1 - v0) * ds / span)
    }
}

/// A scenario as keyframes and true segments.
#[derive(Clone, Debug)]
pub(crate) struct Script {
    speed_m_s: Keyframes,
    lateral_m_s2: Keyframes,
    segments: Vec<Segment>,
    wheelbase_m: f64,
    /// How far the yaw rate trails `a_y / v`, s ([`SIDESLIP_LAG_S`]).
    sideslip_lag_s: f64,
}

impl Script {
    /// The same script with the yaw rate trailing `a_y / v` by `lag_s` (0: exactly
    /// `a_y / v`, no sideslip rate).
    pub(crate) fn with_sideslip_lag_s(mut self, lag_s: f64) -> Script {
        self.sideslip_lag_s = lag_s;
        self
    }

    /// Builds the script of a scenario for a duration; endurance laps vary with the seed.
    /// Every session starts standing (engine running) for [`standstill_s`] and drives
    /// off to the scenario's first speed.
    pub(crate) fn new(kind: ScenarioKind, duration_s: f64, seed: u64, wheelbase_m: f64) -> Script {
        let start_speed = match kind {
            ScenarioKind::Slalom => SLALOM_SPEED_M_S,
            ScenarioKind::Corner => 22.0,
            ScenarioKind::Autocross | ScenarioKind::Endurance => LAP_START_SPEED_M_S,
        };
        let mut b = Builder::new(0.0);
        let standing = standstill_s(duration_s);
        b.stand(standing);
        // A short session launches in half its standstill, but never harder than 1 g
        // (the smoothstep's peak slope is 1.875 times the mean): a harder launch lifts
        // the front tyres off and is no Formula Student car.
        let launch_s = LAUNCH_S.min(0.5 * standing).max(1.875 * start_speed / G);
        b.drive_off(launch_s, start_speed);
        match kind {
            ScenarioKind::Slalom => slalom_session(&mut b, duration_s),
            ScenarioKind::Corner => {
                let mut sign = 1.0;
                while b.t < duration_s {
                    corner_pattern(&mut b, sign);
                    sign = -sign;
                }
            }
            ScenarioKind::Autocross => {
                while b.t < duration_s {
                    lap(&mut b, LapStyle::NOMINAL);
                }
            }
            ScenarioKind::Endurance => {
                let mut rng = Rng::new(seed, Stream::Script);
                while b.t < duration_s {
                    let style = LapStyle {
                        speed_scale: 1.0 + (0.03 * rng.normal()).clamp(-0.06, 0.06),
                        grip_scale: 1.0 + (0.03 * rng.normal()).clamp(-0.06, 0.06),
                        spacing_shift: rng.uniform() * 10.0,
                    };
                    lap(&mut b, style);
                }
            }
        }
        b.finish(duration_s, wheelbase_m)
    }

    /// The true segments, clipped to the duration, in script time.
    pub(crate) fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The highest speed of the script, m/s.
    pub(crate) fn max_speed_m_s(&self) -> f64 {
        self.speed_m_s.value.iter().copied().fold(0.0, f64::max)
    }

    /// Longitudinal and lateral acceleration at `t_s` (the model's excitation).
    pub(crate) fn accelerations_m_s2(&self, t_s: f64) -> (f64, f64) {
        (self.speed_m_s.at(t_s).1, self.lateral_m_s2.at(t_s).0)
    }

    /// Speed at `t_s`, m/s.
    pub(crate) fn speed_m_s(&self, t_s: f64) -> f64 {
        self.speed_m_s.at(t_s).0
    }

    /// Everything the driver channels show at `t_s`.
    pub(crate) fn drive(&self, t_s: f64) -> Drive {
        let (speed, a_x) = self.speed_m_s.at(t_s);
        let (a_y, _) = self.lateral_m_s2.at(t_s);
        let speed_safe = speed.max(1.0);
        // The yaw rate trails a_y / v by the sideslip lag (see [`SIDESLIP_LAG_S`]).
        let t_lag = (t_s - self.sideslip_lag_s).max(0.0);
        let yaw_rate = self.lateral_m_s2.at(t_lag).0 / self.speed_m_s.at(t_lag).0.max(1.0);
        let road_wheel_rad = self.wheelbase_m * a_y / (speed_safe * speed_safe)
            + UNDERSTEER_DEG_PER_G.to_radians() * a_y / G;
        let brake = if a_x < 0.0 {
            BRAKE_BAR_PER_G * (-a_x / G)
        } else {
            0.0
        };
        let throttle = if a_x > -0.05 * G {
            (8.0 + 0.6 * speed + 140.0 * a_x / G).clamp(0.0, 100.0)
        } else {
            0.0
        };
        Drive {
            speed_m_s: speed,
            a_x_m_s2: a_x,
            a_y_m_s2: a_y,
            yaw_rate_rad_s: yaw_rate,
            steering_deg: (STEERING_RATIO * road_wheel_rad).to_degrees(),
            brake_pressure_bar: brake,
            throttle_pct: throttle,
        }
    }
}

/// How far the yaw rate trails `a_y / v`, s: `a_y = v (r + beta')`, and the sideslip
/// rate `beta'` is not zero while a_y changes. In a linear bicycle model the sideslip
/// follows the yaw rate, `beta ~ k r` with `k = b/v - m a v / (C_r L)` (`a`, `b` the
/// front and rear axle distances from the centre of mass, `C_r` the rear cornering
/// stiffness); then `a_y / v = r + k r'`, a first-order lag of the yaw rate behind
/// `a_y / v` with time constant `k`. For an FS car at slalom and autocross speeds (8-15
/// m/s) `k` comes to 0.02-0.08 s; the simulator takes 0.06 s, as a delay (stateless;
/// its phase is that of the lag within 5 % up to 1 Hz, where driver inputs put most of
/// a_y, and 25 % more at 3 Hz, the top of the roll fit's band). The kinematic
/// `a_y = r v` an analysis forms from the gyro is thus wrong by `v beta'`, as on a car.
/// The default of [`crate::SimSettings::sideslip_lag_s`].
pub const SIDESLIP_LAG_S: f64 = 0.06;

pub(crate) const SLALOM_SPEED_M_S: f64 = 13.0;
const SLALOM_A_Y_G: f64 = 1.15;
/// Pylon spacings (m), cycled: varied so the slalom excites more than one frequency.
const SLALOM_SPACINGS_M: [f64; 10] = [15.0, 13.5, 16.5, 14.0, 17.0, 12.5, 15.5, 14.5, 16.0, 13.0];
/// Share of each half-period spent changing direction (the rest holds the peak).
const SLALOM_TRANSITION_SHARE: f64 = 0.6;
const LAP_START_SPEED_M_S: f64 = 15.0;
/// Standstill at the start of a session, s (a quarter of a short session).
const STANDSTILL_S: f64 = 12.0;
/// Time to drive off from the standstill, s.
const LAUNCH_S: f64 = 4.0;

/// The standstill at the start of a session of `duration_s`, s.
pub(crate) fn standstill_s(duration_s: f64) -> f64 {
    STANDSTILL_S.min(0.25 * duration_s)
}

/// Appends keyframes and segments as the script advances.
struct Builder {
    t: f64,
    speed: Keyframes,
    lateral: Keyframes,
    segments: Vec<Segment>,
}

impl Builder {
    fn new(speed_m_s: f64) -> Builder {
        let mut b = Builder {
            t: 0.0,
            speed: Keyframes::default(),
            lateral: Keyframes::default(),
            segments: Vec::new(),
        };
        b.speed.push(0.0, speed_m_s);
        b.lateral.push(0.0, 0.0);
        b
    }

    fn segment(&mut self, duration_s: f64, condition: Condition) {
        if duration_s <= 0.0 {
            return;
        }
        let start_s = self.t;
        self.t += duration_s;
        match self.segments.last_mut() {
            Some(last) if last.condition == condition && last.end_s == start_s => {
                last.end_s = self.t;
            }
            _ => self.segments.push(Segment {
                start_s,
                end_s: self.t,
                condition,
            }),
        }
    }

    /// The car stands still (speed zero, engine running).
    fn stand(&mut self, duration_s: f64) {
        self.speed.push(self.t, 0.0);
        self.lateral.push(self.t, 0.0);
        self.segment(duration_s, Condition::Standing);
        self.speed.push(self.t, 0.0);
        self.lateral.push(self.t, 0.0);
    }

    /// Drives off from a standstill to a speed, straight: `straight` with the speed
    /// below `standstill_kmh` (5 km/h) counted as still standing, as a speed channel
    /// would tell it.
    fn drive_off(&mut self, duration_s: f64, speed_end_m_s: f64) {
        // The smoothstep reaches 5 km/h at u = 0.27 for 15 m/s.
        let u = (0..2000)
            .map(|k| f64::from(k) / 2000.0)
            .find(|&u| smoothstep(u).0 * speed_end_m_s >= 5.0 / 3.6)
            .unwrap_or(0.0);
        self.lateral.push(self.t, 0.0);
        self.segment(u * duration_s, Condition::Standing);
        self.segment((1.0 - u) * duration_s, Condition::Straight);
        self.speed.push(self.t, speed_end_m_s);
        self.lateral.push(self.t, 0.0);
    }

    /// Straight: lateral acceleration stays at zero; speed reaches `speed_end` at the end,
    /// interpolated from the last speed keyframe (so an exit's acceleration carries on).
    fn straight(&mut self, duration_s: f64, speed_end_m_s: f64) {
        self.lateral.push(self.t, 0.0);
        self.segment(duration_s, Condition::Straight);
        self.speed.push(self.t, speed_end_m_s);
        self.lateral.push(self.t, 0.0);
    }

    /// Straight-line braking to a speed.
    fn brake(&mut self, duration_s: f64, speed_end_m_s: f64) {
        self.speed.push(self.t, self.speed.last_value());
        self.lateral.push(self.t, 0.0);
        self.segment(duration_s, Condition::Braking);
        self.speed.push(self.t, speed_end_m_s);
        self.lateral.push(self.t, 0.0);
    }

    /// Braking, turn-in while the braking fades, steady apex, exit. `sign` +1 turns left.
    /// The speed after the exit is set by the next element (the exit accelerates).
    #[allow(clippy::too_many_arguments)]
    fn corner(
        &mut self,
        sign: f64,
        apex_speed_m_s: f64,
        apex_g: f64,
        braking_s: f64,
        entry_s: f64,
        apex_s: f64,
        exit_s: f64,
    ) {
        // Braking starts from a speed keyframe now, so the deceleration bell spans braking
        // and entry and peaks at turn-in.
        self.speed.push(self.t, self.speed.last_value());
        self.lateral.push(self.t, 0.0);
        self.segment(braking_s, Condition::Braking);
        self.lateral.push(self.t, 0.0);
        let side = Side::of_lateral(sign);
        self.segment(entry_s, Condition::entry(side));
        self.speed.push(self.t, apex_speed_m_s);
        self.lateral.push(self.t, sign * apex_g * G);
        self.segment(apex_s, Condition::apex(side));
        self.speed.push(self.t, apex_speed_m_s);
        self.lateral.push(self.t, sign * apex_g * G);
        self.segment(exit_s, Condition::exit(side));
        self.lateral.push(self.t, 0.0);
    }

    /// A pylon slalom at the current speed through `gates` pylons.
    fn slalom(&mut self, gates: usize, peak_g: f64, spacing_offset: usize, spacing_shift_m: f64) {
        let speed = self.speed.last_value();
        self.speed.push(self.t, speed);
        self.lateral.push(self.t, 0.0);
        let mut sign = 1.0;
        for gate in 0..gates {
            let spacing = SLALOM_SPACINGS_M[(gate + spacing_offset) % SLALOM_SPACINGS_M.len()]
                + spacing_shift_m * if gate % 2 == 0 { 0.1 } else { -0.1 };
            let half_period = spacing / speed;
            let transition = SLALOM_TRANSITION_SHARE * half_period;
            let start = self.t;
            self.lateral.push(start + transition, sign * peak_g * G);
            self.lateral.push(start + half_period, sign * peak_g * G);
            self.segment(half_period, Condition::Slalom);
            sign = -sign;
        }
        // Straighten up.
        let spacing = SLALOM_SPACINGS_M[spacing_offset % SLALOM_SPACINGS_M.len()];
        let out = SLALOM_TRANSITION_SHARE * spacing / speed;
        self.segment(out, Condition::Slalom);
        self.lateral.push(self.t, 0.0);
        self.speed.push(self.t, speed);
    }

    fn finish(mut self, duration_s: f64, wheelbase_m: f64) -> Script {
        self.segments.retain(|s| s.start_s < duration_s);
        if let Some(last) = self.segments.last_mut() {
            last.end_s = last.end_s.min(duration_s);
        }
        Script {
            speed_m_s: self.speed,
            lateral_m_s2: self.lateral,
            segments: self.segments,
            wheelbase_m,
            sideslip_lag_s: SIDESLIP_LAG_S,
        }
    }
}

fn slalom_session(b: &mut Builder, duration_s: f64) {
    let lead_s = 3.0_f64.min(duration_s / 4.0);
    b.straight(lead_s, SLALOM_SPEED_M_S);
    // Gates that fit before the lead-out straight; at least two.
    let mut gates = 0;
    let mut t = b.t;
    loop {
        let spacing = SLALOM_SPACINGS_M[gates % SLALOM_SPACINGS_M.len()];
        let next = t + spacing / SLALOM_SPEED_M_S;
        if next + 0.6 * 15.0 / SLALOM_SPEED_M_S > duration_s - lead_s && gates >= 2 {
            break;
        }
        t = next;
        gates += 1;
    }
    b.slalom(gates, SLALOM_A_Y_G, 0, 0.0);
    b.straight((duration_s - b.t).max(lead_s), SLALOM_SPEED_M_S);
}

/// The `corner` scenario's 20 s: straight, one corner, accelerate away, straight.
fn corner_pattern(b: &mut Builder, sign: f64) {
    b.straight(3.0, 22.0);
    b.corner(sign, 12.5, 1.4, 0.8, 0.8, 3.0, 1.4);
    b.straight(4.0, 20.0);
    b.straight(3.0, 22.0);
    b.straight(4.0, 22.0);
}

/// How one lap differs from the nominal one.
#[derive(Clone, Copy, Debug)]
struct LapStyle {
    speed_scale: f64,
    grip_scale: f64,
    spacing_shift: f64,
}

impl LapStyle {
    const NOMINAL: LapStyle = LapStyle {
        speed_scale: 1.0,
        grip_scale: 1.0,
        spacing_shift: 0.0,
    };
}

/// An autocross lap of about 65 s, starting and ending at 15 m/s.
fn lap(b: &mut Builder, style: LapStyle) {
    let v = |speed: f64| speed * style.speed_scale;
    let g = |a: f64| a * style.grip_scale;
    b.straight(3.0, v(24.0));
    b.corner(1.0, v(12.5), g(1.35), 0.8, 0.8, 2.2, 1.3);
    b.straight(3.5, v(21.0));
    b.corner(-1.0, v(15.0), g(1.3), 0.5, 0.6, 1.6, 1.1);
    b.straight(3.0, v(19.0));
    b.brake(1.2, SLALOM_SPEED_M_S * style.speed_scale);
    b.slalom(6, g(SLALOM_A_Y_G), 3, style.spacing_shift);
    b.straight(3.0, v(23.0));
    b.corner(-1.0, v(11.0), g(1.4), 0.9, 0.8, 2.6, 1.3);
    b.straight(3.0, v(21.0));
    // A chicane: left then right with no straight between; two lobes, no slalom.
    b.corner(1.0, v(14.0), g(1.2), 0.7, 0.6, 0.6, 0.6);
    b.corner(-1.0, v(14.0), g(1.2), 0.0, 0.6, 0.7, 0.7);
    b.straight(2.8, v(22.0));
    b.corner(-1.0, v(16.5), g(1.2), 0.5, 0.8, 2.5, 1.2);
    b.straight(3.0, v(22.0));
    // Esses: alternating corners of unequal length, one into the next.
    b.corner(1.0, v(15.0), g(1.3), 0.6, 0.7, 1.4, 0.8);
    b.corner(-1.0, v(14.0), g(1.25), 0.0, 0.7, 0.6, 0.7);
    b.corner(1.0, v(13.0), g(1.35), 0.0, 0.8, 1.8, 1.0);
    b.straight(2.5, LAP_START_SPEED_M_S);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn covers(script: &Script, duration_s: f64) {
        let segments = script.segments();
        assert!((segments[0].start_s).abs() < 1e-12);
        for pair in segments.windows(2) {
            assert!((pair[0].end_s - pair[1].start_s).abs() < 1e-9, "{pair:?}");
        }
        let last = segments.last().unwrap();
        assert!((last.end_s - duration_s).abs() < 1e-9, "{last:?}");
    }

    #[test]
    fn scripts_cover_their_duration_with_segments() {
        for kind in ScenarioKind::ALL {
            let duration = kind.default_duration_s().min(300.0);
            covers(&Script::new(kind, duration, 1, 1.575), duration);
        }
    }

    #[test]
    fn speeds_and_accelerations_stay_plausible() {
        for kind in ScenarioKind::ALL {
            let duration = kind.default_duration_s().min(300.0);
            let script = Script::new(kind, duration, 3, 1.575);
            // Driving from the end of the drive-off on.
            let mut t = standstill_s(duration) + LAUNCH_S;
            while t < duration {
                let d = script.drive(t);
                assert!(d.speed_m_s > 8.0 && d.speed_m_s < 30.0, "{kind} {t}: {d:?}");
                assert!(d.a_x_m_s2.abs() < 1.6 * G, "{kind} {t}: {d:?}");
                assert!(d.a_y_m_s2.abs() < 1.5 * G, "{kind} {t}: {d:?}");
                assert!(d.steering_deg.abs() < 90.0, "{kind} {t}: {d:?}");
                t += 0.01;
            }
        }
    }

    #[test]
    fn the_autocross_lap_lasts_about_65_s_and_mixes_conditions() {
        let mut b = Builder::new(LAP_START_SPEED_M_S);
        lap(&mut b, LapStyle::NOMINAL);
        assert!((b.t - 63.0).abs() < 3.0, "lap {} s", b.t);
        for condition in Condition::ALL {
            if condition == Condition::Standing {
                continue;
            }
            assert!(
                b.segments.iter().any(|s| s.condition == condition),
                "{condition:?}"
            );
        }
    }

    #[test]
    fn the_slalom_peaks_near_its_target_and_alternates() {
        let script = Script::new(ScenarioKind::Slalom, 45.0, 1, 1.575);
        let slalom: Vec<&Segment> = script
            .segments()
            .iter()
            .filter(|s| s.condition == Condition::Slalom)
            .collect();
        assert_eq!(slalom.len(), 1);
        let (start, end) = (slalom[0].start_s, slalom[0].end_s);
        assert!(end - start > 20.0, "{start}..{end}");
        let peak = (0..3000)
            .map(|i| start + (end - start) * i as f64 / 3000.0)
            .map(|t| script.drive(t).a_y_m_s2.abs() / G)
            .fold(0.0, f64::max);
        assert!((peak - SLALOM_A_Y_G).abs() < 0.01, "{peak}");
    }

    #[test]
    fn the_corner_brakes_into_the_entry_and_holds_the_apex() {
        let script = Script::new(ScenarioKind::Corner, 20.0, 1, 1.575);
        let find = |c: Condition| *script.segments().iter().find(|s| s.condition == c).unwrap();
        let braking = find(Condition::Braking);
        let entry = find(Condition::CornerEntryLeft);
        let apex = find(Condition::ApexLeft);
        let mid = script.drive(0.5 * (apex.start_s + apex.end_s));
        assert!((mid.a_y_m_s2 / G - 1.4).abs() < 1e-9);
        assert!(mid.a_x_m_s2.abs() < 1e-9);
        // Peak braking at turn-in, well over 1 g; yaw rate = a_y / v at a steady apex
        // (the sideslip lag long past).
        let turn_in = script.drive(braking.end_s);
        assert!(turn_in.a_x_m_s2 < -G, "{turn_in:?}");
        assert!(turn_in.brake_pressure_bar > 30.0);
        let e = script.drive(0.5 * (entry.start_s + entry.end_s));
        assert!(e.a_y_m_s2 > 0.3 * G && e.a_x_m_s2 < -0.3 * G, "{e:?}");
        assert!((mid.yaw_rate_rad_s - mid.a_y_m_s2 / mid.speed_m_s).abs() < 1e-12);
        assert!(mid.steering_deg > 10.0, "{mid:?}");
    }
}
