//! The diagnostic codes: one variant per class of error or finding. The text form
//! (`bad-value`) is stable: it is what `error[bad-value]` shows, what `check --json` writes and
//! what the docs' error tables list, so a variant may be renamed only with its `strum` text kept.

use serde::Serialize;
use strum::{EnumIter, EnumString, IntoStaticStr};

#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, EnumIter, EnumString, IntoStaticStr, Serialize,
)]
#[strum(serialize_all = "kebab-case")]
#[serde(into = "&'static str")]
/// The class of a diagnostic: what kind of mistake, independent of where it is.
pub enum Code {
    // The parser.
    /// A character no token starts with (`$`, a control character).
    UnexpectedChar,
    /// A `"` string with no closing quote on its line.
    UnterminatedString,
    /// A number that does not parse or overflows (`10x`, `1e999`).
    BadNumber,
    /// A line whose tokens do not form a statement: a missing `<-`, a stray `end`, a second
    /// label, a bad `include` or `subcircuit` line.
    Syntax,
    /// Most lines of the file fail to parse: it is not a patch (the first few errors follow).
    NotAPatch,

    // The compiler: names.
    /// An element kind (or subcircuit) that does not exist, with a did-you-mean.
    UnknownKind,
    /// An input, `control=`, `record` source or `check` key naming nothing declared.
    UnknownName,
    /// A setting the element (or directive, or subcircuit) does not have.
    UnknownSetting,
    /// A `machine` line naming no built-in machine.
    UnknownMachine,
    /// A machine profile file that is missing or invalid (the message has its line:col).
    BadProfile,
    /// An ID, setting, channel, directive or subcircuit given twice.
    Duplicate,
    /// An ID of the wrong form for its kind (`summer Q01`).
    BadId,

    // The compiler: settings and inputs.
    /// A required setting, parameter or mapping not given.
    MissingSetting,
    /// An element that needs an input with none patched in.
    MissingInput,
    /// More inputs than the element (or subcircuit port) takes.
    TooManyInputs,
    /// An input gain the machine lacks, or a gain where none is allowed.
    BadGain,
    /// A value of the wrong type or meaning (`amplitude=big`, `method=rk45`, `op=-2`).
    BadValue,
    /// A number outside its range on this machine (`pot Q15 1.5`, `ic=150` on the 231R), or a
    /// pot expression that gives a setting outside 0..1.
    OutOfRange,
    /// An expression naming no parameter (with a did-you-mean), or a parameter declared
    /// only below the line that uses it.
    UnknownParam,
    /// An expression that cannot be evaluated: a division by zero, a result that is not a
    /// finite number (`sqrt(-1)`, `ln(0)`), an unknown function or a wrong argument count.
    BadExpression,
    /// A `dfg` table that is not a function the machine can set up: x not increasing, y of
    /// another length, a breakpoint beyond the reference, too many segments.
    BadTable,
    /// A `control=` that names something other than a comparator.
    BadControl,
    /// A limiter whose `hi` is not above its `lo`.
    BadLimits,
    /// A file with no computing elements.
    EmptyPatch,
    /// An algebraic loop with no unique solution or through a nonlinear element (an error);
    /// from `check`, a loop with no integrator in it (a warning).
    AlgebraicLoop,
    /// The patch's own timing `run` would refuse: its `dt` longer than the run, than its
    /// shortest OP segment, or than half a transport delay.
    BadTiming,

    // Subcircuits and includes.
    /// A subcircuit that contains itself, or nesting deeper than the limit.
    SubcircuitRecursion,
    /// Subcircuit instances that expand to more elements than the limit.
    ExpansionLimit,
    /// An `include` found nowhere or unreadable.
    MissingFile,
    /// A file that includes itself, directly or through others.
    IncludeCycle,
    /// Includes nested deeper than the limit.
    IncludeDepth,

    // `analog check` findings.
    /// A `check` line's value differs from the static check by more than its `tol`.
    CheckMismatch,
    /// More of a unit than the machine has.
    OverCapacity,
    /// A channel's stated peak maps beyond the reference through its scale.
    ScaleRange,
    /// An amplifier already beyond the overload level at the static check.
    StaticOverload,
    /// An element whose output goes nowhere (a warning).
    Unused,
    /// An amplifier all of whose inputs are 0 V because of pots set to 0 (a warning).
    DeadInput,
    /// A pot at exactly 0 that silences one of several paths (a warning).
    PotZero,
    /// A pot at exactly 1 that passes its input unchanged (a warning).
    PotOne,
    /// An initial condition at ± the reference (a warning).
    IcAtReference,
    /// A pot setting written with more digits than the machine's dials hold: set to the
    /// dial's digits (a warning; `--exact-pots` keeps every digit).
    PotDigits,
    /// `analog scale` cannot give an element the scale factor its neighbours need (a
    /// multiplier's derived scale, a fixed function generator, an element in another file).
    Unscalable,
}

impl Code {
    /// The stable text form: `bad-value`.
    pub fn as_str(self) -> &'static str {
        self.into()
    }
}

impl std::fmt::Display for Code {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::Code;
    use std::collections::HashSet;
    use strum::IntoEnumIterator;

    /// The codes a doc's tables list: the first column, `` | `code` | ``, of rows that look
    /// like codes (lowercase words joined by `-`).
    fn listed(doc: &str) -> HashSet<&str> {
        doc.lines()
            .filter_map(|l| l.strip_prefix("| `")?.split_once("` |"))
            .map(|(code, _)| code)
            .filter(|c| c.bytes().all(|b| b.is_ascii_lowercase() || b == b'-'))
            .collect()
    }

    #[test]
    fn texts_are_unique_and_round_trip() {
        let texts: Vec<&str> = Code::iter().map(Code::as_str).collect();
        assert_eq!(texts.iter().collect::<HashSet<_>>().len(), texts.len());
        for c in Code::iter() {
            assert_eq!(c.as_str().parse::<Code>(), Ok(c));
            assert_eq!(c.to_string(), c.as_str());
            assert_eq!(serde_json::to_string(&c).unwrap(), format!("\"{c}\""));
        }
        // Spot checks of the text form against the docs' spelling.
        assert_eq!(Code::BadValue.as_str(), "bad-value");
        assert_eq!(Code::NotAPatch.as_str(), "not-a-patch");
        assert_eq!(Code::IcAtReference.as_str(), "ic-at-reference");
        assert!("bad_value".parse::<Code>().is_err());
    }

    #[test]
    fn the_docs_list_every_code_and_only_codes() {
        let language = listed(include_str!("../docs/patch-language.md"));
        let check = listed(include_str!("../docs/check.md"));
        let documented: HashSet<&str> = language.union(&check).copied().collect();
        for c in Code::iter() {
            assert!(
                documented.contains(c.as_str()),
                "`{c}` is in no error table"
            );
        }
        // Every row of the two error tables is a code (the element table is another table).
        for code in check.iter() {
            assert!(code.parse::<Code>().is_ok(), "docs/check.md lists `{code}`");
        }
        let errors = include_str!("../docs/patch-language.md")
            .split_once("## Errors")
            .expect("docs/patch-language.md has an Errors section")
            .1;
        for code in listed(errors) {
            assert!(
                code.parse::<Code>().is_ok(),
                "docs/patch-language.md lists `{code}`"
            );
        }
    }
}
