//! Where a channel's samples come from: the decoded log, owned, each signal handed over
//! without a copy once no other role maps it.

use super::prepare::prepare_samples;
use super::{ChannelQuality, Clock, SignalError};
use shocklog_ingest::SignalTable;
use shocklog_vehicle::channels::{Channel, ChannelMap};
use std::borrow::Cow;
use std::collections::HashMap;

/// The signal a channel maps; the error lists `names` (the log's signals with samples)
/// and the closest of them.
pub(super) fn find_index(
    table: &SignalTable,
    names: &[&str],
    role: &str,
    channel: &Channel,
) -> Result<usize, SignalError> {
    if let Some(index) = table
        .signals
        .iter()
        .position(|s| s.name == channel.signal && !s.is_empty())
    {
        return Ok(index);
    }
    let closest = shocklog_ingest::names::closest(&channel.signal, names.iter().copied());
    // A name several DBC messages share is qualified by ID: never pick one silently.
    let shared = shocklog_ingest::names::did_you_mean(&channel.signal, names.iter().copied());
    let ambiguous =
        !shocklog_ingest::names::ambiguous(&channel.signal, names.iter().copied()).is_empty();
    Err(SignalError::Missing {
        role: role.to_owned(),
        signal: channel.signal.clone(),
        hint: if ambiguous {
            format!(": several messages share the name{shared}")
        } else if closest.is_empty() {
            String::new()
        } else {
            format!(
                " (closest: {})",
                closest
                    .iter()
                    .map(|c| format!("`{c}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        },
        available: if names.is_empty() {
            "no decoded signals".to_owned()
        } else {
            names.join(", ")
        },
    })
}

/// Every channel the map names (pots, then the optional ones).
pub(super) fn mapped(map: &ChannelMap) -> impl Iterator<Item = &Channel> {
    [&map.pots.fl, &map.pots.fr, &map.pots.rl, &map.pots.rr]
        .into_iter()
        .chain(
            [
                &map.pots.heave_front,
                &map.pots.heave_rear,
                &map.lateral_acceleration,
                &map.longitudinal_acceleration,
                &map.speed,
                &map.brake_pressure,
                &map.steering_angle,
                &map.yaw_rate,
                &map.vertical_acceleration,
            ]
            .into_iter()
            .flatten(),
        )
}

/// The decoded log the channels are taken from, owned: a signal's samples are handed
/// over (no copy) once no other role maps it.
pub(super) struct Source {
    /// The table; a signal handed over is left empty.
    pub(super) table: SignalTable,
    /// Roles left to take each signal.
    pub(super) uses: HashMap<String, usize>,
    /// The names of the signals with samples (before any was handed over).
    pub(super) names: Vec<String>,
    /// The log's first timestamp, ns (before any signal was handed over).
    pub(super) log_start_ns: Option<i64>,
}

impl Source {
    /// The log's signals with samples (before any was handed over).
    pub(super) fn names(&self) -> Vec<&str> {
        self.names.iter().map(String::as_str).collect()
    }

    /// A channel's samples, handed over (no copy) when no other role needs them.
    pub(super) fn take(
        &mut self,
        role: &str,
        channel: &Channel,
    ) -> Result<Samples<'static>, SignalError> {
        let index = find_index(&self.table, &self.names(), role, channel)?;
        let samples = self.table.signals[index].len();
        if samples < 16 {
            return Err(SignalError::TooShort {
                role: role.to_owned(),
                signal: channel.signal.clone(),
                samples,
                minimum: 16,
            });
        }
        let left = self.uses.entry(channel.signal.clone()).or_insert(1);
        *left = left.saturating_sub(1);
        let signal = &mut self.table.signals[index];
        let (times, values) = if *left == 0 {
            (
                std::mem::take(&mut signal.time_ns),
                std::mem::take(&mut signal.values),
            )
        } else {
            (signal.time_ns.clone(), signal.values.clone())
        };
        Ok(Samples {
            times: Cow::Owned(times),
            values: Cow::Owned(values),
        })
    }

    /// [`Self::take`]s a channel and prepares it on `clock`.
    pub(super) fn prepare(
        &mut self,
        role: &str,
        channel: &Channel,
        clock: &Clock,
        log_start_ns: i64,
        is_pot: bool,
    ) -> Result<(Vec<f64>, ChannelQuality), SignalError> {
        let samples = self.take(role, channel)?;
        let (values, quality, _) =
            prepare_samples(role, channel, samples, clock, log_start_ns, is_pot);
        Ok((values, quality))
    }
}

/// One signal's samples as handed to [`prepare_samples`].
pub(super) struct Samples<'a> {
    pub(super) times: Cow<'a, [i64]>,
    pub(super) values: Cow<'a, [f64]>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use shocklog_ingest::SignalData;
    use shocklog_vehicle::channels::{Calibration, Zero};

    fn channel(signal: &str) -> Channel {
        Channel {
            signal: signal.to_owned(),
            calibration: Calibration::Linear {
                gain: 1.0,
                offset: 0.0,
            },
            zero: Zero::None,
        }
    }

    /// Issue 13 item 5: two DBC messages `M` give `M[0x101].a` and `M[0x102].a`; the
    /// vehicle's `[channels]` takes either by its qualified name, and `M.a` is an error
    /// asking which, never one picked silently.
    #[test]
    fn a_channel_naming_a_shared_message_asks_which_one() {
        let mut table = SignalTable::default();
        for name in ["M[0x101].a", "M[0x102].a"] {
            let mut signal = SignalData::new(name, "mm");
            signal.push(0, 1.0);
            table.signals.push(signal);
        }
        let names = ["M[0x101].a", "M[0x102].a"];
        assert_eq!(
            find_index(&table, &names, "pots.fl", &channel("M[0x102].a")).unwrap(),
            1
        );
        let error = find_index(&table, &names, "pots.fl", &channel("M.a"))
            .unwrap_err()
            .to_string();
        assert!(
            error.contains(
                "several messages share the name (did you mean `M[0x101].a` or `M[0x102].a`?)"
            ),
            "{error}"
        );
    }
}
