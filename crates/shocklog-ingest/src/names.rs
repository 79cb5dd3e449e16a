//! Closest names for "did you mean" hints (signals, channels, keys).

/// Edit distance (Levenshtein, over characters), case-insensitive.
fn distance(a: &str, b: &str) -> usize {
    strsim::levenshtein(&a.to_lowercase(), &b.to_lowercase())
}

/// A signal name without the ID that tells apart messages (or MCAP channels) sharing
/// a name: `M[0x101].a` -> `M.a`, `a[ch 3].b.c` -> `a.b.c`; other names as they are.
pub fn unqualified(name: &str) -> std::borrow::Cow<'_, str> {
    let Some(open) = qualifier_at(name) else {
        return name.into();
    };
    match name[open..].find(']') {
        Some(close) => format!("{}{}", &name[..open], &name[open + close + 1..]).into(),
        None => name.into(),
    }
}

/// Where a name's qualifier (`[0x101]`, `[ch 3]`) starts.
fn qualifier_at(name: &str) -> Option<usize> {
    name.find("[0x").or_else(|| name.find("[ch "))
}

/// The candidates `name` could mean when it names a message that several share: those
/// whose [`unqualified`] form is `name` (`M.a` -> `M[0x101].a`, `M[0x102].a`). Empty
/// when `name` is itself a candidate.
pub fn ambiguous<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut found = Vec::new();
    for candidate in candidates {
        if candidate == name {
            return Vec::new();
        }
        if qualifier_at(candidate).is_some() && unqualified(candidate) == name {
            found.push(candidate);
        }
    }
    found
}

/// ` (did you mean `A` or `B`?)`: every qualified name `name` could mean, else the
/// closest known name; empty when there is none.
pub fn did_you_mean<'a>(name: &str, candidates: impl Iterator<Item = &'a str> + Clone) -> String {
    let mut names = ambiguous(name, candidates.clone());
    if names.is_empty() {
        names = closest(name, candidates).into_iter().take(1).collect();
    }
    if names.is_empty() {
        return String::new();
    }
    let quoted: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
    format!(" (did you mean {}?)", quoted.join(" or "))
}

/// Up to three candidates closest to `name`, nearest first; only those within a third
/// of the longer name's length, or containing it. A qualified name (`M[0x101].a`) is
/// compared without its ID.
pub fn closest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let lower = name.to_lowercase();
    let mut scored: Vec<(usize, &str)> = candidates
        .filter_map(|candidate| {
            let distance = distance(name, &unqualified(candidate));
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

    #[test]
    fn a_name_shared_by_messages_lists_every_qualified_one() {
        let known = ["M[0x101].a", "M[0x102].a", "M[0x101].b", "N.a"];
        assert_eq!(unqualified("M[0x101].a"), "M.a");
        assert_eq!(unqualified("N.a"), "N.a");
        assert_eq!(unqualified("a[ch 3].b.c"), "a.b.c");
        assert_eq!(
            ambiguous("M.a", known.iter().copied()),
            ["M[0x101].a", "M[0x102].a"]
        );
        assert!(ambiguous("N.a", known.iter().copied()).is_empty());
        assert_eq!(
            did_you_mean("M.a", known.iter().copied()),
            " (did you mean `M[0x101].a` or `M[0x102].a`?)"
        );
        assert_eq!(
            did_you_mean("N.x", known.iter().copied()),
            " (did you mean `N.a`?)"
        );
    }
}
