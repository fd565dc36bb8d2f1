//! The action menu's order and names: the model's contents grouped (locomotion, gestures,
//! fighting, acrobatics, dance, other) and written one way (`turn_left` as `turn-left`, as the
//! Bandai-Namco names are), so that `walk-turn-left` and `turn-left` sit in one group.

/// The groups, in the menu's order, and the words whose presence in a content's name puts it in
/// one (the first group that matches: fighting before acrobatics, so `spinkick` is fighting).
const GROUPS: [(&str, &[&str]); 5] = [
    ("locomotion", &["walk", "run", "dash", "turn", "crawl"]),
    (
        "gestures",
        &["bow", "bye", "call", "guide", "raise", "respond", "wave"],
    ),
    ("fighting", &["kick", "punch", "slash"]),
    (
        "acrobatics",
        &["backflip", "cartwheel", "getup", "jump", "roll", "spin"],
    ),
    ("dance", &["dance"]),
];

/// How the menu writes a content: `_` as `-`.
pub fn display_name(class: &str) -> String {
    class.replace('_', "-")
}

/// The group of a content: the first group one of whose words its name contains; "other" if
/// none.
fn group_of(class: &str) -> &'static str {
    let name = display_name(class);
    GROUPS
        .iter()
        .find(|(_, keys)| keys.iter().any(|k| name.contains(k)))
        .map_or("other", |g| g.0)
}

/// The contents grouped, the groups in the menu's order ("other" last), each group's contents
/// sorted by their display names.
pub fn grouped(classes: &[String]) -> Vec<(&'static str, Vec<String>)> {
    let order: Vec<&str> = GROUPS.iter().map(|g| g.0).chain(["other"]).collect();
    order
        .into_iter()
        .filter_map(|g| {
            let mut members: Vec<String> = classes
                .iter()
                .filter(|c| group_of(c) == g)
                .cloned()
                .collect();
            members.sort_by_key(|c| display_name(c));
            (!members.is_empty()).then_some((g, members))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every content lands in one group once; turning in place walks with the walks; a name
    /// nothing knows is "other".
    #[test]
    fn contents_group_by_kind_with_one_naming() {
        let classes: Vec<String> = [
            "walk",
            "dash",
            "turn_left",
            "walk-turn-left",
            "spinkick",
            "spin",
            "bow",
            "dance-short",
            "wave-left-hand",
            "juggle",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let g = grouped(&classes);
        let names: Vec<&str> = g.iter().map(|x| x.0).collect();
        assert_eq!(
            names,
            [
                "locomotion",
                "gestures",
                "fighting",
                "acrobatics",
                "dance",
                "other"
            ]
        );
        assert_eq!(g[0].1, ["dash", "turn_left", "walk", "walk-turn-left"]);
        assert_eq!(g[2].1, ["spinkick"]);
        assert_eq!(g[3].1, ["spin"]);
        assert_eq!(g[5].1, ["juggle"]);
        let all: usize = g.iter().map(|x| x.1.len()).sum();
        assert_eq!(all, classes.len());
        assert_eq!(display_name("turn_left"), "turn-left");
    }
}
