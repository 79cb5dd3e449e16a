//! Closest names for "did you mean" hints (signals, channels, keys).

/// Edit distance (Levenshtein, over characters), case-insensitive.
fn distance(a: &str, b: &str) -> usize {
    strsim::levenshtein(&a.to_lowercase(), &b.to_lowercase())
}

/// Up to three candidates closest to `name`, nearest first; only those within a third
/// of the longer name's length, or containing it.
pub fn closest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let lower = name.to_lowercase();
    let mut scored: Vec<(usize, &str)> = candidates
        .filter_map(|candidate| {
            let distance = distance(name, candidate);
            let contains = candidate.to_lowercase().contains(&lower)
                || lower.contains(&candidate.to_lowercase());
            let limit = name.chars().count().max(candidate.chars().count()) / 3 + 1;
            (distance <= limit || contains)
                .then_some((if contains { 0 } else { distance }, candidate))
        })
        .collect();
    scored.sort();
    scored.into_iter().take(3).map(|(_, c)| c).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(distance("kitten", "sitting"), 3);
        assert_eq!(distance("", "abc"), 3);
        assert_eq!(distance("Pots.FL", "pots.fl"), 0);
        assert_eq!(distance("Dämpfer", "dampfer"), 1, "characters, not bytes");
    }

    #[test]
    fn closest_names_come_first() {
        let known = ["SHOCK_POTS.FL", "SHOCK_POTS.FR", "IMU.AY", "VEHICLE.SPEED"];
        assert_eq!(
            closest("SHOCK_POTS.FK", known.iter().copied())[0],
            "SHOCK_POTS.FL"
        );
        assert_eq!(
            closest("SPEED", known.iter().copied()),
            vec!["VEHICLE.SPEED"]
        );
        assert!(closest("zzzzzzzz", known.iter().copied()).is_empty());
    }
}
