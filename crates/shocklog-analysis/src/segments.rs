//! Conditions as the per-sample passes see them: a label per analysis-clock sample and
//! the sample runs of a condition.

use crate::conditions::{Condition, ConditionKey, Segment};
use crate::histogram;
use crate::signals::Channels;

/// Every analysis-clock sample's label for [`histogram::histograms_by_label`]: its
/// condition's place in `conditions` less one (`conditions[0]` is `all`), or
/// [`histogram::UNLABELLED`].
pub(crate) fn sample_labels(
    ch: &Channels,
    slow: &[Option<Condition>],
    conditions: &[ConditionKey],
) -> Vec<u8> {
    let mut place = [histogram::UNLABELLED; Condition::ALL.len()];
    for (k, key) in conditions.iter().enumerate() {
        if let (Some(c), Some(label)) = (key.condition(), k.checked_sub(1)) {
            place[c as usize] = u8::try_from(label).unwrap_or(histogram::UNLABELLED);
        }
    }
    let mut labels = Vec::with_capacity(ch.len);
    for j in 0..ch.slow.len {
        let label = slow
            .get(j)
            .copied()
            .flatten()
            .map_or(histogram::UNLABELLED, |c| place[c as usize]);
        let (a, b) = ch.slow_block(j);
        labels.extend(std::iter::repeat_n(label, b - a));
    }
    labels.resize(ch.len, histogram::UNLABELLED);
    labels
}

/// The sample runs of `condition` (`None`: the whole session).
pub(crate) fn condition_runs(
    segments: &[Segment],
    condition: Option<Condition>,
    len: usize,
) -> Vec<(usize, usize)> {
    match condition {
        None => vec![(0, len)],
        Some(c) => segments
            .iter()
            .filter(|s| s.condition == c)
            .map(|s| (s.start, s.end))
            .collect(),
    }
}

/// The label (as [`sample_labels`] gives it) of the samples left out of `all`: standing,
/// where the pots read noise, not damper motion (`standing` keeps its own figures).
pub(crate) fn label_outside_all(conditions: &[ConditionKey]) -> Option<u8> {
    let k = conditions
        .iter()
        .position(|k| *k == ConditionKey::Only(Condition::Standing))?;
    u8::try_from(k.checked_sub(1)?).ok()
}
