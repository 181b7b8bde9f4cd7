//! "Did you mean …?" for misspelt names. A hint only suggests a name of the same kind as the
//! one written: an amplifier for `A..`, a pot for `Q..`/`P..`, a unit of the same letter for
//! other numbered IDs (`C01`, `F01`), a dotted key (`A06.rate`, `x.peak`) for a dotted key.

/// What a name's spelling says it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Shape {
    /// `A` and digits.
    Amplifier,
    /// `P` or `Q` and digits (the two pot banks are one kind).
    Pot,
    /// Another letter and digits: `C01`, `F01`, `S01`.
    Numbered(char),
    /// Anything else: a word, a channel name, a keyword; it could be a misspelling of any.
    Word,
}

fn shape(name: &str) -> (Shape, bool) {
    let (base, dotted) = match name.split_once('.') {
        Some((b, _)) => (b, true),
        None => (name, false),
    };
    let mut chars = base.chars();
    let first = chars.next().map(|c| c.to_ascii_uppercase());
    let rest = chars.as_str();
    let numbered = !rest.is_empty() && rest.bytes().all(|b| b.is_ascii_digit());
    let s = match first {
        Some('A') if numbered => Shape::Amplifier,
        Some('P' | 'Q') if numbered => Shape::Pot,
        Some(c) if numbered && c.is_ascii_alphabetic() => Shape::Numbered(c),
        _ => Shape::Word,
    };
    (s, dotted)
}

/// Whether `candidate` may be suggested for `name`: a numbered ID only gets IDs of its kind,
/// and a dotted key only dotted keys (a misspelt word may be anything).
fn same_kind(name: (Shape, bool), candidate: &str) -> bool {
    let (s, dotted) = shape(candidate);
    dotted == name.1 && (name.0 == Shape::Word || s == name.0)
}

/// The candidate closest to `name`, if it is close enough to be a likely typo and of the
/// same kind.
pub fn closest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let lower = name.to_ascii_lowercase();
    let kind = shape(name);
    candidates
        .into_iter()
        .filter(|c| same_kind(kind, c))
        .map(|c| (strsim::osa_distance(&lower, &c.to_ascii_lowercase()), c))
        .filter(|&(d, c)| d <= (c.len().max(name.len()) / 3).max(1))
        .min_by_key(|&(d, c)| (d, c))
        .map(|(_, c)| c)
}

pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<String> {
    closest(name, candidates).map(|c| format!("did you mean `{c}`?"))
}

#[cfg(test)]
mod tests {
    use super::closest;

    #[test]
    fn hints_keep_to_the_kind_of_the_name() {
        let names = ["A01", "Q02", "C01", "F01", "A06.rate", "x.peak", "xdd_g"];
        assert_eq!(closest("Q01", names), Some("Q02"));
        assert_eq!(closest("P02", names), Some("Q02"));
        assert_eq!(closest("A02", names), Some("A01"));
        assert_eq!(closest("C02", names), Some("C01"));
        assert_eq!(closest("Q01", ["A01", "C01"]), None);
        assert_eq!(closest("A0l", names), Some("A01"));
        assert_eq!(closest("A06.rat", names), Some("A06.rate"));
        assert_eq!(closest("A06", ["A06.rate", "A07"]), Some("A07"));
        assert_eq!(closest("xdd_h", names), Some("xdd_g"));
    }
}
