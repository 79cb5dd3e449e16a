//! Closest names for "did you mean" hints (signals, channels, keys).

/// Edit distance (Levenshtein) over characters, case-insensitive.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.to_lowercase().chars().collect();
    let b: Vec<char> = b.to_lowercase().chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    let mut current = vec![0; b.len() + 1];
    for (i, ca) in a.iter().enumerate() {
        current[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let substitution = previous[j] + usize::from(ca != cb);
            current[j + 1] = substitution.min(previous[j + 1] + 1).min(current[j] + 1);
        }
        std::mem::swap(&mut previous, &mut current);
    }
    previous[b.len()]
}

/// Up to three candidates closest to `name`, nearest first; only those within a third
/// of the longer name's length, or containing it.
pub fn closest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let lower = name.to_lowercase();
    let mut scored: Vec<(usize, &str)> = candidates
        .filter_map(|candidate| {
            let distance = edit_distance(name, candidate);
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
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("Pots.FL", "pots.fl"), 0);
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
