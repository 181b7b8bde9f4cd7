//! Whether a file that failed to parse is a patch at all. A CSV trace or a log given as a
//! patch fails on every line; one `not-a-patch` error that says what the file looks like
//! (and its first few errors, so no reason is lost) replaces thousands of them.

use crate::code::Code;
use crate::diagnostic::Diagnostic;

/// Content lines looked at: when all of them fail, or half of all lines do, and at least
/// this many failed, the file is not a patch.
const WINDOW: usize = 10;

/// Errors kept after the `not-a-patch` one, so the reason of the first lines is still seen.
const KEPT: usize = 3;

/// Replaces `errors` (the parse errors of `text`, in order, spans into `text`) by one
/// `not-a-patch` error and the first few of them, when most lines of `text` failed.
pub fn sniff(name: &str, text: &str, errors: &mut Vec<Diagnostic>) {
    if errors.len() < WINDOW {
        return;
    }
    // Line of each error, by offset (the errors come in file order).
    let starts: Vec<usize> = std::iter::once(0)
        .chain(text.match_indices('\n').map(|(i, _)| i + 1))
        .collect();
    let line_of = |at: usize| starts.partition_point(|&s| s <= at) - 1;
    let mut bad: Vec<usize> = errors.iter().map(|d| line_of(d.span.start)).collect();
    bad.dedup();
    let content: Vec<usize> = text
        .split('\n')
        .enumerate()
        .filter(|(_, l)| {
            let l = l.trim();
            !l.is_empty() && !l.starts_with('#')
        })
        .map(|(i, _)| i)
        .collect();
    // Lines that start like patch lines make a patch with errors, every one of them worth
    // reporting (a render shows the first few and counts the rest).
    if 2 * content
        .iter()
        .filter(|&&i| patch_like(text, &starts, i))
        .count()
        >= content.len()
    {
        return;
    }
    let first_all_bad = content.len() >= WINDOW
        && content[..WINDOW]
            .iter()
            .all(|l| bad.binary_search(l).is_ok());
    if bad.len() < WINDOW || !(first_all_bad || 2 * bad.len() >= content.len()) {
        return;
    }
    let lines: Vec<&str> = content
        .iter()
        .take(WINDOW)
        .map(|&i| text.split('\n').nth(i).unwrap_or(""))
        .collect();
    let hint = looks_like(&lines);
    // The first failing line, whole: the file is at fault, not one character of it.
    let first = errors[0].span;
    let line = line_of(first.start);
    let end = starts.get(line + 1).map_or(text.len(), |&e| e - 1);
    let at = crate::span::Span {
        start: starts[line],
        end: end.max(starts[line]),
        file: first.file,
    };
    let total = errors.len();
    let message = format!(
        "`{name}` does not look like a patch: {} of its {} lines fail to parse ({} errors; the first {KEPT} follow)",
        crate::diagnostic::thousands(bad.len()),
        crate::diagnostic::thousands(content.len()),
        crate::diagnostic::thousands(total),
    );
    errors.truncate(KEPT);
    errors.insert(
        0,
        Diagnostic::error(Code::NotAPatch, at, message).with_hint(hint),
    );
}

/// Words a patch line starts with, beyond the element kinds and the subcircuits the file
/// defines.
const STATEMENTS: &[&str] = &[
    crate::parser::RECORD,
    "title",
    "machine",
    "run",
    "include",
    "check",
    "modes",
    "repop",
    "subcircuit",
    "end",
];

/// Whether line `i` starts with a word a patch line starts with.
fn patch_like(text: &str, starts: &[usize], i: usize) -> bool {
    let end = starts.get(i + 1).map_or(text.len(), |&e| e - 1);
    let Some(word) = text[starts[i]..end].split_whitespace().next() else {
        return false;
    };
    STATEMENTS.contains(&word)
        || crate::elements::SPECS.iter().any(|s| s.keyword == word)
        || text
            .lines()
            .filter_map(|l| l.trim_start().strip_prefix("subcircuit "))
            .any(|rest| rest.split_whitespace().next() == Some(word))
}

/// What the first content lines look like, as a hint.
fn looks_like(lines: &[&str]) -> String {
    let commas: Vec<usize> = lines.iter().map(|l| l.matches(',').count()).collect();
    let csv = commas[0] > 0
        && commas.iter().all(|&c| c == commas[0])
        && !lines.iter().any(|l| l.contains("<-"));
    let chars: usize = lines.iter().map(|l| l.chars().count()).sum();
    let odd = lines
        .iter()
        .flat_map(|l| l.chars())
        .filter(|c| (c.is_control() && *c != '\t' && *c != '\r') || *c == '\u{fffd}')
        .count();
    if csv {
        "this looks like a CSV file (comma-separated columns), not a patch; a trace CSV is \
         a golden file to compare a run with, and `analog run` takes the patch that made it"
            .into()
    } else if 10 * odd > chars {
        "this looks like binary data, not a patch; a patch is a text file of element lines".into()
    } else {
        "a patch line is `kind ID [\"label\"] [key=value]... [<- SOURCE[*GAIN]...]`; \
         is this the right file?"
            .into()
    }
}
