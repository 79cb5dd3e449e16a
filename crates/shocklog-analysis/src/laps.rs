//! Laps: the times the car crosses the start/finish line, and the laps between them.
//!
//! The crossings come from whichever the log has: the beacon times of a MoTeC `.ldx`, a
//! beacon channel (a pulse, or a counter, at each crossing), a lap-number channel, or
//! GPS latitude/longitude crossing a start/finish line (given, or taken where the first
//! flying lap starts: where the car first closes a loop). [`from_crossings`] turns them
//! into [`Lap`]s as MoTeC i2 numbers them: lap 1 runs from the start of the log to the
//! first crossing (the out-lap, unless the log starts on the line), each crossing starts
//! the next, and the run from the last crossing to the end of the log is the in-lap.
//! Times are seconds from the analysis clock's start.

use serde::Serialize;
use shocklog_ingest::{SignalData, SignalTable};
use shocklog_vehicle::channels::{Channel, ChannelMap};
use std::collections::HashMap;

/// Earth radius for the local tangent plane, m (WGS-84 mean).
const EARTH_RADIUS_M: f64 = 6_371_008.8;

/// A run shorter than this before the first or after the last crossing is no lap, s:
/// the log started or stopped on the line.
const EDGE_LAP_MIN_S: f64 = 1.0;

/// Where the crossings came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LapSource {
    /// The beacon markers of a MoTeC `.ldx` beside the log.
    Ldx,
    /// A beacon channel: a pulse or a counter step at each crossing.
    Beacon,
    /// A lap-number channel: each step up starts a lap.
    LapNumber,
    /// GPS position crossing a start/finish line.
    Gps,
}

impl LapSource {
    /// How the summary and the report name it.
    pub fn as_str(self) -> &'static str {
        match self {
            LapSource::Ldx => "ldx beacons",
            LapSource::Beacon => "beacon channel",
            LapSource::LapNumber => "lap-number channel",
            LapSource::Gps => "GPS start/finish line",
        }
    }
}

/// One lap.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Lap {
    /// Lap number, from 1 (the out-lap, where there is one).
    pub number: u32,
    /// Start, s from the analysis clock's start.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// Lap time, s.
    pub time_s: f64,
    /// From the start of the log to the first crossing.
    pub out_lap: bool,
    /// From the last crossing to the end of the log.
    pub in_lap: bool,
}

impl Lap {
    /// Neither out- nor in-lap: a timed lap.
    pub fn is_flying(&self) -> bool {
        !self.out_lap && !self.in_lap
    }
}

/// The laps from sorted or unsorted crossing times over a session `[start_s, end_s]`.
/// Crossings outside the session are dropped; one less than `min_lap_s` after the last
/// kept crossing is a bounce of the same crossing and dropped too. No crossing: no laps.
pub fn from_crossings(crossings_s: &[f64], session_s: [f64; 2], min_lap_s: f64) -> Vec<Lap> {
    let [start_s, end_s] = session_s;
    let mut times: Vec<f64> = crossings_s
        .iter()
        .copied()
        .filter(|t| t.is_finite() && *t >= start_s && *t <= end_s)
        .collect();
    times.sort_by(f64::total_cmp);
    let mut kept: Vec<f64> = Vec::with_capacity(times.len());
    for t in times {
        if kept.last().is_none_or(|last| t - last >= min_lap_s) {
            kept.push(t);
        }
    }
    let (Some(&first), Some(&last)) = (kept.first(), kept.last()) else {
        return Vec::new();
    };
    let mut bounds: Vec<(f64, f64, bool, bool)> = Vec::with_capacity(kept.len() + 1);
    if first - start_s >= EDGE_LAP_MIN_S {
        bounds.push((start_s, first, true, false));
    }
    bounds.extend(kept.windows(2).map(|w| (w[0], w[1], false, false)));
    if end_s - last >= EDGE_LAP_MIN_S {
        bounds.push((last, end_s, false, true));
    }
    bounds
        .into_iter()
        .enumerate()
        .map(|(i, (start, end, out_lap, in_lap))| Lap {
            number: i as u32 + 1,
            start_s: start,
            end_s: end,
            time_s: end - start,
            out_lap,
            in_lap,
        })
        .collect()
}

/// The fastest timed lap's number.
pub fn fastest(laps: &[Lap]) -> Option<u32> {
    laps.iter()
        .filter(|l| l.is_flying())
        .min_by(|a, b| a.time_s.total_cmp(&b.time_s))
        .map(|l| l.number)
}

/// Crossings of a beacon channel: each sample whose value differs from the last valid
/// one and is not zero (a pulse's rising edge, or a counter's step; its falling edge is
/// no crossing), at the sample's time.
pub fn beacon_crossings(time_s: &[f64], values: &[f64]) -> Vec<f64> {
    let mut out = Vec::new();
    let mut last: Option<f64> = None;
    for (&t, &v) in time_s.iter().zip(values) {
        if !v.is_finite() {
            continue;
        }
        let level = v.round();
        if let Some(previous) = last {
            if level != previous && level != 0.0 {
                out.push(t);
            }
        }
        last = Some(level);
    }
    out
}

/// Crossings of a lap-number channel: each step up of its rounded value.
pub fn lap_number_crossings(time_s: &[f64], values: &[f64]) -> Vec<f64> {
    let mut out = Vec::new();
    let mut last: Option<f64> = None;
    for (&t, &v) in time_s.iter().zip(values) {
        if !v.is_finite() {
            continue;
        }
        let lap = v.round();
        if last.is_some_and(|previous| lap > previous) {
            out.push(t);
        }
        last = Some(lap);
    }
    out
}

/// A start/finish line between two points, degrees latitude/longitude (WGS-84).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartFinishLine {
    /// One end, `[latitude, longitude]`, degrees.
    pub a_deg: [f64; 2],
    /// The other end.
    pub b_deg: [f64; 2],
}

/// How the line is found where none is given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopSearch {
    /// A loop is closed when the car passes within this of a point it passed before, m.
    pub close_m: f64,
    /// ...having driven at least this far since, m.
    pub min_loop_m: f64,
    /// Half the found line's length, either side of the track, m.
    pub half_width_m: f64,
}

impl Default for LoopSearch {
    fn default() -> LoopSearch {
        LoopSearch {
            close_m: 10.0,
            min_loop_m: 200.0,
            half_width_m: 15.0,
        }
    }
}

/// GPS crossings of `line`, or of the line found where the car first closes a loop
/// (`None`: no loop closed, so no laps). Positions are projected on the tangent plane
/// at the first valid fix; a crossing counts in the direction of the first one only, so
/// a car reversing over the line does not start a lap. Returns the crossings and the
/// line used.
pub fn gps_crossings(
    time_s: &[f64],
    latitude_deg: &[f64],
    longitude_deg: &[f64],
    line: Option<StartFinishLine>,
    search: &LoopSearch,
) -> (Vec<f64>, Option<StartFinishLine>) {
    let fixes: Vec<(f64, [f64; 2], [f64; 2])> = time_s
        .iter()
        .zip(latitude_deg.iter().zip(longitude_deg))
        .filter(|(t, (lat, lon))| {
            t.is_finite()
                && lat.is_finite()
                && lon.is_finite()
                && lat.abs() <= 90.0
                && lon.abs() <= 180.0
                // A logger without a fix writes 0/0.
                && !(**lat == 0.0 && **lon == 0.0)
        })
        .map(|(&t, (&lat, &lon))| (t, [lat, lon], [0.0, 0.0]))
        .collect();
    let Some(&(_, origin, _)) = fixes.first() else {
        return (Vec::new(), line);
    };
    let plane = Plane::at(origin);
    let track: Vec<(f64, [f64; 2])> = fixes
        .iter()
        .map(|(t, deg, _)| (*t, plane.metres(*deg)))
        .collect();
    let line = match line {
        Some(line) => line,
        None => match loop_start(&track, search) {
            Some(i) => found_line(&track, i, search.half_width_m, &plane),
            None => return (Vec::new(), None),
        },
    };
    let a = plane.metres(line.a_deg);
    let b = plane.metres(line.b_deg);
    let mut crossings = Vec::new();
    let mut direction: Option<bool> = None;
    for w in track.windows(2) {
        let ((t0, p0), (t1, p1)) = (w[0], w[1]);
        let Some((along, side)) = segment_crossing(p0, p1, a, b) else {
            continue;
        };
        if *direction.get_or_insert(side) == side {
            crossings.push(t0 + along * (t1 - t0));
        }
    }
    (crossings, Some(line))
}

/// The tangent plane at a point: east and north metres.
struct Plane {
    origin_deg: [f64; 2],
    metres_per_deg_lon: f64,
}

impl Plane {
    fn at(origin_deg: [f64; 2]) -> Plane {
        let per_deg = EARTH_RADIUS_M * std::f64::consts::PI / 180.0;
        Plane {
            origin_deg,
            metres_per_deg_lon: per_deg * origin_deg[0].to_radians().cos(),
        }
    }

    fn per_deg_lat() -> f64 {
        EARTH_RADIUS_M * std::f64::consts::PI / 180.0
    }

    /// `[east, north]`, m.
    fn metres(&self, [lat, lon]: [f64; 2]) -> [f64; 2] {
        [
            (lon - self.origin_deg[1]) * self.metres_per_deg_lon,
            (lat - self.origin_deg[0]) * Plane::per_deg_lat(),
        ]
    }

    /// `[latitude, longitude]`, degrees.
    fn degrees(&self, [east, north]: [f64; 2]) -> [f64; 2] {
        let lon = if self.metres_per_deg_lon > 0.0 {
            self.origin_deg[1] + east / self.metres_per_deg_lon
        } else {
            self.origin_deg[1]
        };
        [self.origin_deg[0] + north / Plane::per_deg_lat(), lon]
    }
}

/// Where `p0 -> p1` crosses `a -> b`: the fraction along `p0 -> p1` and which way
/// (`true`: from the right of `a -> b` to its left). Touching at an end point of
/// `p0 -> p1` counts once: at `p1`, not at `p0`.
fn segment_crossing(p0: [f64; 2], p1: [f64; 2], a: [f64; 2], b: [f64; 2]) -> Option<(f64, bool)> {
    let r = [p1[0] - p0[0], p1[1] - p0[1]];
    let s = [b[0] - a[0], b[1] - a[1]];
    let denominator = cross(r, s);
    if denominator == 0.0 {
        return None;
    }
    let q = [a[0] - p0[0], a[1] - p0[1]];
    let along = cross(q, s) / denominator;
    let on_line = cross(q, r) / denominator;
    if !(along > 0.0 && along <= 1.0 && (0.0..=1.0).contains(&on_line)) {
        return None;
    }
    Some((along, cross(s, r) < 0.0))
}

fn cross(u: [f64; 2], v: [f64; 2]) -> f64 {
    u[0] * v[1] - u[1] * v[0]
}

fn distance(u: [f64; 2], v: [f64; 2]) -> f64 {
    (u[0] - v[0]).hypot(u[1] - v[1])
}

/// The first fix of the first closed loop: the earliest point the car comes back to
/// within `close_m` after driving `min_loop_m`. A grid of `close_m` cells finds the
/// earlier points near each fix, so the search is linear in the fixes.
fn loop_start(track: &[(f64, [f64; 2])], search: &LoopSearch) -> Option<usize> {
    if !(search.close_m > 0.0 && search.min_loop_m > 0.0) {
        return None;
    }
    let cell = |p: [f64; 2]| {
        (
            (p[0] / search.close_m).floor() as i64,
            (p[1] / search.close_m).floor() as i64,
        )
    };
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    let mut driven_m = Vec::with_capacity(track.len());
    let mut total = 0.0;
    for (j, &(_, p)) in track.iter().enumerate() {
        if j > 0 {
            total += distance(track[j - 1].1, p);
        }
        driven_m.push(total);
        let (cx, cy) = cell(p);
        let mut earliest: Option<usize> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for &i in grid.get(&(cx + dx, cy + dy)).into_iter().flatten() {
                    if total - driven_m[i] >= search.min_loop_m
                        && distance(track[i].1, p) <= search.close_m
                    {
                        earliest = Some(earliest.map_or(i, |e: usize| e.min(i)));
                    }
                }
            }
        }
        if earliest.is_some() {
            return earliest;
        }
        grid.entry((cx, cy)).or_default().push(j);
    }
    None
}

/// A line through fix `i`, across the heading there, `half_width_m` either side.
fn found_line(
    track: &[(f64, [f64; 2])],
    i: usize,
    half_width_m: f64,
    plane: &Plane,
) -> StartFinishLine {
    let before = track[i.saturating_sub(1)].1;
    let after = track[(i + 1).min(track.len() - 1)].1;
    let heading = [after[0] - before[0], after[1] - before[1]];
    let length = heading[0].hypot(heading[1]).max(f64::MIN_POSITIVE);
    let across = [-heading[1] / length, heading[0] / length];
    let p = track[i].1;
    StartFinishLine {
        a_deg: plane.degrees([
            p[0] - across[0] * half_width_m,
            p[1] - across[1] * half_width_m,
        ]),
        b_deg: plane.degrees([
            p[0] + across[0] * half_width_m,
            p[1] + across[1] * half_width_m,
        ]),
    }
}

/// The start/finish crossings a log gives, in its own clock.
#[derive(Clone, Debug, PartialEq)]
pub struct Crossings {
    /// Where they came from.
    pub source: LapSource,
    /// The signal(s) they came from (`None` for `.ldx` beacons).
    pub signal: Option<String>,
    /// Log time of each crossing, ns.
    pub times_ns: Vec<i64>,
    /// The GPS line used (given or found).
    pub line: Option<StartFinishLine>,
}

/// The crossings of the first source the log has, in this order: `.ldx` beacons
/// (`beacons_ns`), the vehicle's `lap_number` channel, its `lap_beacon` channel, its
/// `gps_latitude` and `gps_longitude` channels. A mapped channel the log lacks is
/// passed over (the next source is tried) and named in the returned notes.
pub fn crossings(
    table: &SignalTable,
    map: Option<&ChannelMap>,
    beacons_ns: &[i64],
    settings: &LapSettings,
) -> (Option<Crossings>, Vec<String>) {
    let mut notes = Vec::new();
    if !beacons_ns.is_empty() {
        return (
            Some(Crossings {
                source: LapSource::Ldx,
                signal: None,
                times_ns: beacons_ns.to_vec(),
                line: None,
            }),
            notes,
        );
    }
    let Some(map) = map else {
        return (None, notes);
    };
    fn find<'a>(
        table: &'a SignalTable,
        notes: &mut Vec<String>,
        role: &str,
        channel: &'a Option<Channel>,
    ) -> Option<(&'a Channel, &'a SignalData)> {
        let channel = channel.as_ref()?;
        match table.get(&channel.signal).filter(|s| !s.is_empty()) {
            Some(data) => Some((channel, data)),
            None => {
                notes.push(format!(
                    "laps: `channels.{role}` maps `{}`, which the log does not have",
                    channel.signal
                ));
                None
            }
        }
    }
    let lap_number = find(table, &mut notes, "lap_number", &map.lap_number);
    let beacon = find(table, &mut notes, "lap_beacon", &map.lap_beacon);
    let latitude = find(table, &mut notes, "gps_latitude", &map.gps_latitude);
    let longitude = find(table, &mut notes, "gps_longitude", &map.gps_longitude);
    let origin_ns = table.span_ns().map_or(0, |s| s.0);
    let seconds = |data: &SignalData| -> Vec<f64> {
        data.time_ns
            .iter()
            .map(|&t| (t - origin_ns) as f64 * 1e-9)
            .collect()
    };
    let calibrated = |channel: &Channel, data: &SignalData| -> Vec<f64> {
        data.values
            .iter()
            .map(|&v| channel.calibration.apply(v))
            .collect()
    };
    let to_ns = |times_s: Vec<f64>| -> Vec<i64> {
        times_s
            .into_iter()
            .map(|t| origin_ns + (t * 1e9).round() as i64)
            .collect()
    };
    for (source, found, crossing) in [
        (
            LapSource::LapNumber,
            lap_number,
            lap_number_crossings as fn(&[f64], &[f64]) -> Vec<f64>,
        ),
        (LapSource::Beacon, beacon, beacon_crossings),
    ] {
        if let Some((channel, data)) = found {
            let times = crossing(&seconds(data), &calibrated(channel, data));
            return (
                Some(Crossings {
                    source,
                    signal: Some(channel.signal.clone()),
                    times_ns: to_ns(times),
                    line: None,
                }),
                notes,
            );
        }
    }
    let (Some((lat_channel, lat)), Some((lon_channel, lon))) = (latitude, longitude) else {
        return (None, notes);
    };
    let time_s = seconds(lat);
    let latitude_deg = calibrated(lat_channel, lat);
    let mut longitude_deg = calibrated(lon_channel, lon);
    if lon.time_ns != lat.time_ns {
        longitude_deg = interpolate(&seconds(lon), &longitude_deg, &time_s);
    }
    let (times, line) = gps_crossings(
        &time_s,
        &latitude_deg,
        &longitude_deg,
        settings.start_finish,
        &settings.loop_search,
    );
    if line.is_none() {
        notes.push("laps: the GPS track closes no loop, so no start/finish line was found; give one as `[analysis.laps] start_finish`".into());
    }
    (
        Some(Crossings {
            source: LapSource::Gps,
            signal: Some(format!("{}, {}", lat_channel.signal, lon_channel.signal)),
            times_ns: to_ns(times),
            line,
        }),
        notes,
    )
}

/// `values` at `times` (sorted) read at each of `at`, linearly between samples, NaN
/// outside them.
fn interpolate(times: &[f64], values: &[f64], at: &[f64]) -> Vec<f64> {
    let mut k = 0;
    at.iter()
        .map(|&t| {
            while k + 1 < times.len() && times[k + 1] < t {
                k += 1;
            }
            match (times.get(k), times.get(k + 1)) {
                (Some(&t0), Some(&t1)) if t0 <= t && t <= t1 && t1 > t0 => {
                    values[k] + (values[k + 1] - values[k]) * (t - t0) / (t1 - t0)
                }
                (Some(&t0), _) if t0 == t => values[k],
                _ => f64::NAN,
            }
        })
        .collect()
}

/// How the laps were timed and which went into `all`: summary.json's `lap_timing`.
#[derive(Clone, Debug, Serialize)]
pub struct LapTiming {
    /// Where the crossings came from, in words (`beacon channel`, ...).
    pub source: &'static str,
    /// The signal(s) they came from.
    pub signal: Option<String>,
    /// The GPS start/finish line, `[[lat, lon], [lat, lon]]` degrees, where GPS timed.
    pub start_finish: Option<[[f64; 2]; 2]>,
    /// Crossings counted (after bounces were dropped).
    pub crossings: usize,
    /// The fastest timed lap.
    pub fastest: Option<u32>,
    /// The laps the session's figures (`all` and every condition) are of.
    pub analysed: Vec<u32>,
    /// Whether out- and in-laps were included by default.
    pub out_in_included: bool,
    /// Why those laps, in words.
    pub selection: String,
}

/// One lap in summary.json's `laps[]`: its timing and its own figures.
#[derive(Clone, Debug, Serialize)]
pub struct LapSummary {
    /// The lap.
    #[serde(flatten)]
    pub lap: Lap,
    /// Whether it is among the laps `all` is of.
    pub analysed: bool,
    /// Its effective damping per axle; `None` where the lap is too short to analyse.
    pub axles: Option<shocklog_vehicle::PerAxle<LapAxleFigures>>,
    /// Its four-way velocity shares per damper (all conditions but standing), percent.
    pub shares: Vec<LapShares>,
}

/// One axle's effective damping ratios over one lap (`all` of the lap).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct LapAxleFigures {
    /// Ride (heave) damping ratio, compression.
    pub ride_compression: Option<f64>,
    /// Ride damping ratio, rebound.
    pub ride_rebound: Option<f64>,
    /// Roll damping ratio, both directions.
    pub roll: Option<f64>,
}

/// One damper's four-way shares over one lap, percent.
#[derive(Clone, Debug, Serialize)]
pub struct LapShares {
    /// `FL`, `FR`, `RL`, `RR`, `heave_front`, `heave_rear`.
    pub damper: String,
    /// 0 < v <= knee.
    pub low_speed_bump: f64,
    /// v > knee.
    pub high_speed_bump: f64,
    /// -knee <= v < 0.
    pub low_speed_rebound: f64,
    /// v < -knee.
    pub high_speed_rebound: f64,
}

/// The laps `all` is of: the selection's (each must exist), else every timed lap (out-
/// and in-laps too with `include_out_in`, or where no lap is timed).
pub fn analysed(laps: &[Lap], settings: &LapSettings) -> Result<(Vec<u32>, String), String> {
    if let Some(selection) = &settings.selection {
        let missing = selection.missing(laps);
        if !missing.is_empty() {
            let listed: Vec<String> = missing.iter().map(u32::to_string).collect();
            return Err(format!(
                "--laps: the session has {} laps (1 to {}), no lap {}",
                laps.len(),
                laps.len(),
                listed.join(", ")
            ));
        }
        let numbers = laps
            .iter()
            .filter(|l| selection.contains(l.number))
            .map(|l| l.number)
            .collect();
        return Ok((numbers, "the laps selected (--laps)".into()));
    }
    let timed: Vec<u32> = laps
        .iter()
        .filter(|l| l.is_flying())
        .map(|l| l.number)
        .collect();
    if settings.include_out_in {
        Ok((
            laps.iter().map(|l| l.number).collect(),
            "every lap, out- and in-laps included".into(),
        ))
    } else if timed.is_empty() {
        Ok((
            laps.iter().map(|l| l.number).collect(),
            "every lap: none is a timed lap".into(),
        ))
    } else {
        Ok((timed, "the timed laps (out- and in-laps left out)".into()))
    }
}

/// A lap's slow-clock samples `[start, end)` at `slow_rate_hz`, of `slow_len`.
pub fn slow_range(lap: &Lap, slow_rate_hz: f64, slow_len: usize) -> (usize, usize) {
    let at = |t: f64| ((t * slow_rate_hz).round().max(0.0) as usize).min(slow_len);
    (at(lap.start_s), at(lap.end_s))
}

/// Adjacent ranges joined: laps that follow each other cut nothing between them.
pub fn joined(ranges: &[(usize, usize)]) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = Vec::with_capacity(ranges.len());
    for &(a, b) in ranges {
        match out.last_mut() {
            Some(last) if last.1 == a => last.1 = b,
            _ => out.push((a, b)),
        }
    }
    out
}

/// How laps are found and which are analysed: `[analysis.laps]` and `analyse --laps`.
#[derive(Clone, Debug, PartialEq)]
pub struct LapSettings {
    /// A crossing sooner than this after the last is a bounce of it, s.
    pub min_lap_s: f64,
    /// The GPS start/finish line; `None`: found where the car first closes a loop.
    pub start_finish: Option<StartFinishLine>,
    /// How the line is found without one.
    pub loop_search: LoopSearch,
    /// Whether out- and in-laps count in `all` (they do not by default).
    pub include_out_in: bool,
    /// The laps analysed (`--laps`); `None`: every lap (less out- and in-laps).
    pub selection: Option<LapSelection>,
}

impl Default for LapSettings {
    fn default() -> LapSettings {
        LapSettings {
            min_lap_s: 5.0,
            start_finish: None,
            loop_search: LoopSearch::default(),
            include_out_in: false,
            selection: None,
        }
    }
}

/// Which laps to analyse: `analyse --laps 2-5,7`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LapSelection {
    /// Inclusive ranges of lap numbers.
    pub ranges: Vec<(u32, u32)>,
}

impl LapSelection {
    /// Whether lap `number` is selected.
    pub fn contains(&self, number: u32) -> bool {
        self.ranges.iter().any(|&(a, b)| (a..=b).contains(&number))
    }

    /// The first few selected numbers that are not laps of `laps` (numbered from 1
    /// without gaps), for the error.
    pub fn missing(&self, laps: &[Lap]) -> Vec<u32> {
        let most = laps.len() as u32;
        let mut out: Vec<u32> = self
            .ranges
            .iter()
            .flat_map(|&(a, b)| (a.max(most.saturating_add(1))..=b).take(10))
            .collect();
        out.sort_unstable();
        out.dedup();
        out.truncate(10);
        out
    }
}

impl std::str::FromStr for LapSelection {
    type Err = String;

    /// `3`, `2-5`, `2-5,7`: lap numbers from 1, ranges inclusive.
    fn from_str(text: &str) -> Result<LapSelection, String> {
        let number = |s: &str| -> Result<u32, String> {
            match s.trim().parse::<u32>() {
                Ok(n) if n >= 1 => Ok(n),
                _ => Err(format!(
                    "`{}` is not a lap number (whole numbers from 1)",
                    s.trim()
                )),
            }
        };
        let mut ranges = Vec::new();
        for part in text.split(',') {
            let range = match part.split_once('-') {
                Some((a, b)) => (number(a)?, number(b)?),
                None => {
                    let n = number(part)?;
                    (n, n)
                }
            };
            if range.0 > range.1 {
                return Err(format!(
                    "`{}`: the first lap of a range comes first",
                    part.trim()
                ));
            }
            ranges.push(range);
        }
        Ok(LapSelection { ranges })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tolerance: f64) -> bool {
        (a - b).abs() <= tolerance
    }

    #[test]
    fn crossings_make_an_out_lap_timed_laps_and_an_in_lap() {
        // A bounce 0.2 s after the second crossing and one outside the session.
        let laps = from_crossings(&[70.0, 12.0, 70.2, 131.5, 500.0], [0.0, 150.0], 5.0);
        let times: Vec<(u32, f64, bool, bool)> = laps
            .iter()
            .map(|l| (l.number, l.time_s, l.out_lap, l.in_lap))
            .collect();
        assert_eq!(
            times,
            vec![
                (1, 12.0, true, false),
                (2, 58.0, false, false),
                (3, 61.5, false, false),
                (4, 18.5, false, true),
            ]
        );
        assert_eq!(fastest(&laps), Some(2));
        // A log that starts and stops on the line has no out- or in-lap.
        let laps = from_crossings(&[0.5, 60.0, 119.6], [0.0, 120.0], 5.0);
        assert_eq!(laps.len(), 2);
        assert!(laps.iter().all(Lap::is_flying));
        assert!(from_crossings(&[], [0.0, 10.0], 5.0).is_empty());
    }

    #[test]
    fn beacon_pulses_and_counters_cross_on_their_rising_step() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        assert_eq!(
            beacon_crossings(&t, &[0.0, 1.0, 1.0, 0.0, f64::NAN, 1.0, 0.0]),
            vec![1.0, 5.0]
        );
        assert_eq!(
            beacon_crossings(&t, &[3.0, 3.0, 4.0, 4.0, 5.0, 5.0, 5.0]),
            vec![2.0, 4.0]
        );
        assert_eq!(
            lap_number_crossings(&t, &[1.0, 1.0, 2.0, 2.0, 1.0, 3.0, 3.0]),
            vec![2.0, 5.0]
        );
    }

    /// A circuit of radius 100 m around (48.0 N, 8.0 E), entered from the pit lane
    /// along the tangent at its southernmost point, three laps at 20 m/s, 10 Hz fixes.
    fn circuit() -> (Vec<f64>, Vec<f64>, Vec<f64>, Plane) {
        let plane = Plane::at([48.0, 8.0]);
        let (radius, speed, rate) = (100.0, 20.0, 10.0);
        let mut points: Vec<[f64; 2]> = Vec::new();
        // Pit lane: 100 m west-to-east along y = -radius, ending at (0, -radius).
        for k in 0..50 {
            points.push([-100.0 + k as f64 * speed / rate, -radius]);
        }
        let lap_s = 2.0 * std::f64::consts::PI * radius / speed;
        let samples = (3.2 * lap_s * rate) as usize;
        for k in 0..samples {
            let angle = -std::f64::consts::FRAC_PI_2 + k as f64 / rate * speed / radius;
            points.push([radius * angle.cos(), radius * angle.sin()]);
        }
        let time: Vec<f64> = (0..points.len()).map(|k| k as f64 / rate).collect();
        let deg: Vec<[f64; 2]> = points.iter().map(|p| plane.degrees(*p)).collect();
        let lat = deg.iter().map(|d| d[0]).collect();
        let lon = deg.iter().map(|d| d[1]).collect();
        (time, lat, lon, plane)
    }

    #[test]
    fn gps_crossings_of_a_given_line_count_one_direction() {
        let (time, lat, lon, plane) = circuit();
        // Across the track at its easternmost point (100, 0).
        let line = StartFinishLine {
            a_deg: plane.degrees([90.0, 0.0]),
            b_deg: plane.degrees([110.0, 0.0]),
        };
        let (crossings, _) = gps_crossings(&time, &lat, &lon, Some(line), &LoopSearch::default());
        let lap_s = 2.0 * std::f64::consts::PI * 100.0 / 20.0;
        // Pit lane 5 s, then a quarter lap.
        let first = 5.0 + lap_s / 4.0;
        assert_eq!(crossings.len(), 3, "{crossings:?}");
        for (k, t) in crossings.iter().enumerate() {
            assert!(close(*t, first + k as f64 * lap_s, 0.02), "{t} vs lap {k}");
        }
        // Driven the other way round, the same line still gives one crossing per lap.
        let reversed: Vec<f64> = time
            .iter()
            .rev()
            .map(|t| time[time.len() - 1] - t)
            .collect();
        let lat_r: Vec<f64> = lat.iter().rev().copied().collect();
        let lon_r: Vec<f64> = lon.iter().rev().copied().collect();
        let (crossings, _) = gps_crossings(
            &reversed,
            &lat_r,
            &lon_r,
            Some(line),
            &LoopSearch::default(),
        );
        assert_eq!(crossings.len(), 3);
    }

    #[test]
    fn without_a_line_the_first_closed_loop_gives_it() {
        let (time, lat, lon, plane) = circuit();
        let (crossings, line) = gps_crossings(&time, &lat, &lon, None, &LoopSearch::default());
        let line = line.expect("a loop is closed");
        // The line lies across the track near where the pit lane joins it, (0, -100):
        // the pit lane runs beside the circuit, within 10 m of it from x = -44 m.
        let a = plane.metres(line.a_deg);
        let b = plane.metres(line.b_deg);
        let middle = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
        assert!(distance(middle, [0.0, -100.0]) < 50.0, "{middle:?}");
        assert!(close(distance(a, b), 30.0, 0.01));
        let lap_s = 2.0 * std::f64::consts::PI * 100.0 / 20.0;
        // The line crosses the pit lane too (as a timing line does), 2.8 s out; the first
        // lap then runs on along the pit lane, 0.08 s shorter than the circuit's.
        assert_eq!(crossings.len(), 4, "{crossings:?}");
        assert!(close(crossings[0], 2.8, 0.1), "{crossings:?}");
        assert!(
            close(crossings[1] - crossings[0], lap_s, 0.2),
            "{crossings:?}"
        );
        for w in crossings[1..].windows(2) {
            assert!(close(w[1] - w[0], lap_s, 0.05), "{crossings:?}");
        }
        let laps = from_crossings(&crossings, [0.0, *time.last().unwrap()], 5.0);
        assert!(laps[0].out_lap && laps.last().unwrap().in_lap);
        // No loop (a straight drive): no line, no laps.
        let straight: Vec<f64> = (0..600).map(|k| 8.0 + k as f64 * 1e-5).collect();
        let flat = vec![48.0; 600];
        let t: Vec<f64> = (0..600).map(|k| k as f64 * 0.1).collect();
        assert_eq!(
            gps_crossings(&t, &flat, &straight, None, &LoopSearch::default()),
            (Vec::new(), None)
        );
    }

    #[test]
    fn lap_selections_parse_and_name_what_is_wrong() {
        let selection: LapSelection = "2-5,7".parse().unwrap();
        assert_eq!(selection.ranges, vec![(2, 5), (7, 7)]);
        assert!(selection.contains(4) && selection.contains(7) && !selection.contains(6));
        assert!("5-2".parse::<LapSelection>().unwrap_err().contains("5-2"));
        assert!("0".parse::<LapSelection>().unwrap_err().contains("`0`"));
        assert!("a-3".parse::<LapSelection>().unwrap_err().contains("`a`"));
        let laps = from_crossings(&[10.0, 70.0, 130.0], [0.0, 140.0], 5.0);
        assert_eq!(laps.len(), 4);
        assert_eq!(selection.missing(&laps), vec![5, 7]);
        let wide: LapSelection = "1-4000000000".parse().unwrap();
        assert_eq!(wide.missing(&laps).len(), 10);
    }
}
