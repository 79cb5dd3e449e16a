//! The live view at the bench: frames/s, drops and bus errors, and per corner the pot
//! position, the damper velocity and a damper-velocity histogram that builds up while the
//! car is pushed, swept or shaken.

use crate::CaptureReport;
use shocklog_ingest::dbc::Dbc;
use shocklog_ingest::frame::{Frame, FrameKind};
use shocklog_vehicle::channels::{Calibration, ChannelMap};

/// Histogram bins: 25 mm/s wide over +/-250 mm/s, the outer bins catching the rest.
const BIN_MM_S: f64 = 25.0;
const BINS: usize = 20;
/// Velocity from the position change over at least this long (pot noise).
const VELOCITY_SPAN_NS: i64 = 20_000_000;

/// One mapped damper pot.
struct Pot {
    name: &'static str,
    signal: usize,
    calibration: Calibration,
    position_mm: Option<f64>,
    anchor: Option<(i64, f64)>,
    velocity_mm_s: Option<f64>,
    histogram: [u64; BINS],
}

/// Live statistics over the capture.
pub struct LiveView<'d> {
    dbc: Option<&'d Dbc>,
    pots: Vec<Pot>,
    /// Start of the second being counted, ns since the Unix epoch.
    window_start_ns: Option<i64>,
    window_frames: u64,
    /// Frames per second over the last whole second of log time.
    pub(crate) frames_per_s: f64,
    scratch: Vec<(usize, f64)>,
}

impl<'d> LiveView<'d> {
    /// Without a DBC and a channel map only the bus figures are shown.
    pub fn new(dbc: Option<&'d Dbc>, map: Option<&ChannelMap>) -> LiveView<'d> {
        let mut pots = Vec::new();
        if let (Some(dbc), Some(map)) = (dbc, map) {
            let mapped = [
                ("FL", Some(&map.pots.fl)),
                ("FR", Some(&map.pots.fr)),
                ("RL", Some(&map.pots.rl)),
                ("RR", Some(&map.pots.rr)),
                ("heave F", map.pots.heave_front.as_ref()),
                ("heave R", map.pots.heave_rear.as_ref()),
            ];
            for (name, channel) in mapped {
                let Some(channel) = channel else { continue };
                if let Some(signal) = dbc.signals.iter().position(|s| s.name == channel.signal) {
                    pots.push(Pot {
                        name,
                        signal,
                        calibration: channel.calibration.clone(),
                        position_mm: None,
                        anchor: None,
                        velocity_mm_s: None,
                        histogram: [0; BINS],
                    });
                }
            }
        }
        LiveView {
            dbc,
            pots,
            window_start_ns: None,
            window_frames: 0,
            frames_per_s: 0.0,
            scratch: Vec::new(),
        }
    }

    /// Takes one frame into the statistics, decoding it (the capture has the MCAP writer
    /// decode instead, once for both).
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) fn frame(&mut self, frame: &Frame) {
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.clear();
        if let (Some(dbc), FrameKind::Data, false) = (self.dbc, frame.kind, self.pots.is_empty()) {
            dbc.decode(frame.key(), frame.payload(), |index, value| {
                scratch.push((index, value))
            });
        }
        self.frame_decoded(frame, &scratch);
        self.scratch = scratch;
    }

    /// Takes one frame and the signals already decoded from it (DBC signal index,
    /// value) into the statistics.
    pub fn frame_decoded(&mut self, frame: &Frame, decoded: &[(usize, f64)]) {
        let start = *self.window_start_ns.get_or_insert(frame.timestamp_ns);
        self.window_frames += 1;
        let span = frame.timestamp_ns - start;
        if span >= 1_000_000_000 {
            self.frames_per_s = self.window_frames as f64 / (span as f64 * 1e-9);
            self.window_start_ns = Some(frame.timestamp_ns);
            self.window_frames = 0;
        }
        for &(index, raw) in decoded {
            for pot in self.pots.iter_mut().filter(|p| p.signal == index) {
                let x = pot.calibration.apply(raw);
                if !x.is_finite() {
                    continue;
                }
                pot.position_mm = Some(x);
                let t = frame.timestamp_ns;
                match pot.anchor {
                    Some((t0, x0)) if t - t0 >= VELOCITY_SPAN_NS => {
                        let v = (x - x0) / ((t - t0) as f64 * 1e-9);
                        pot.velocity_mm_s = Some(v);
                        let bin = ((v / BIN_MM_S).floor() + (BINS / 2) as f64)
                            .clamp(0.0, (BINS - 1) as f64)
                            as usize;
                        pot.histogram[bin] += 1;
                        pot.anchor = Some((t, x));
                    }
                    Some(_) => {}
                    None => pot.anchor = Some((t, x)),
                }
            }
        }
    }

    /// The view as text lines.
    pub fn render(&self, report: &CaptureReport) -> String {
        let drops = report
            .kernel_drops
            .map_or("n/a".to_owned(), |d| d.to_string());
        let mut text = format!(
            "{} frames  {:.0} frames/s  kernel drops {drops}  error frames {}\n",
            report.frames, self.frames_per_s, report.error_frames
        );
        if self.pots.is_empty() {
            text +=
                "(no pot channels: give --dbc and a vehicle with a [channels] map to see them)\n";
            return text;
        }
        const LEVELS: [char; 9] = [' ', '▁', '▂', '▃', '▄', '▅', '▆', '▇', '█'];
        text += &format!(
            "{:<8} {:>9} {:>11}  velocity histogram -250..+250 mm/s (rebound | compression)\n",
            "pot", "mm", "mm/s"
        );
        for pot in &self.pots {
            let peak = pot.histogram.iter().copied().max().unwrap_or(0).max(1);
            let bars: String = pot
                .histogram
                .iter()
                .enumerate()
                .map(|(i, &n)| {
                    let level = LEVELS[((n * 8).div_ceil(peak)) as usize];
                    if i == BINS / 2 {
                        format!("|{level}")
                    } else {
                        level.to_string()
                    }
                })
                .collect();
            text += &format!(
                "{:<8} {:>9} {:>11}  {bars}\n",
                pot.name,
                pot.position_mm
                    .map_or("-".to_owned(), |x| format!("{x:.2}")),
                pot.velocity_mm_s
                    .map_or("-".to_owned(), |v| format!("{v:.0}")),
            );
        }
        text
    }

    /// Histogram counts of a pot, for tests.
    #[cfg(test)]
    pub(crate) fn histogram(&self, pot: &str) -> Option<&[u64]> {
        self.pots
            .iter()
            .find(|p| p.name == pot)
            .map(|p| &p.histogram[..])
    }
}
