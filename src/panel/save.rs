//! Saving the panel's pot settings back into the patch file: only the settings' text
//! changes (each value's source span replaced), so comments and layout stay byte for byte.

use crate::parser::{self, Statement, Value};

/// What a save changed: the new text and, per pot rewritten, its ID and the text it replaced.
#[derive(Debug, PartialEq)]
pub struct Rewrite {
    /// The patch text with the new settings.
    pub text: String,
    /// `(pot ID, old text, new text)` for every value replaced, in file order.
    pub changed: Vec<(String, String, String)>,
}

/// A setting as the machine's dial shows it: four digits.
pub fn dial(v: f64) -> String {
    format!("{v:.4}")
}

/// Replaces the written setting of each pot of `settings` (top-level `pot` lines) whose
/// value differs from it. A setting written as anything but a plain number (a subcircuit
/// parameter, an expression) is replaced by the number. A pot of `settings` that has no
/// line of its own in `text`, or no written setting, is an error naming it: nothing is
/// written then.
pub fn rewrite(text: &str, settings: &[(String, f64)]) -> Result<Rewrite, String> {
    let (patch, _) = parser::parse(text);
    // (start, end, id, new text), in file order.
    let mut edits: Vec<(usize, usize, String, String)> = Vec::new();
    for (id, v) in settings {
        let decl = patch.statements.iter().find_map(|s| match s {
            Statement::Element(d) if d.kind.node == "pot" && d.id.node == *id => Some(d),
            _ => None,
        });
        let Some(decl) = decl else {
            return Err(format!(
                "pot {id} has no line of its own in the patch file (is it inside a subcircuit or an included file?)"
            ));
        };
        let arg = decl.args.iter().rev().find(|a| match &a.key {
            None => true,
            Some(k) => k.node == "setting",
        });
        let Some(arg) = arg else {
            return Err(format!("pot {id}'s line has no setting to replace"));
        };
        if matches!(arg.value.node, Value::Number(n) if n == *v) {
            continue;
        }
        let span = arg.value.span;
        edits.push((span.start, span.end, id.clone(), dial(*v)));
    }
    edits.sort_by_key(|e| e.0);
    let mut out = String::with_capacity(text.len());
    let mut at = 0;
    let mut changed = Vec::new();
    for (start, end, id, new) in edits {
        out.push_str(&text[at..start]);
        out.push_str(&new);
        changed.push((id, text[start..end].to_string(), new));
        at = end;
    }
    out.push_str(&text[at..]);
    Ok(Rewrite { text: out, changed })
}

#[cfg(test)]
mod tests {
    use super::*;

    const PATCH: &str = "title \"t\"\n# a comment 0.5\npot Q01 \"gain\"   0.2500 <- +REF   # keep me\npot Q02 setting=0.1 <- Q01\nintegrator A01 <- Q02\n";

    #[test]
    fn only_the_values_change() {
        let r = rewrite(PATCH, &[("Q01".into(), 0.5), ("Q02".into(), 0.1)]).unwrap();
        assert_eq!(
            r.text,
            PATCH.replace("0.2500 <-", "0.5000 <-"),
            "Q02 was already 0.1 and keeps its text"
        );
        assert_eq!(
            r.changed,
            vec![("Q01".into(), "0.2500".into(), "0.5000".into())]
        );
        let r = rewrite(PATCH, &[("Q02".into(), 0.75)]).unwrap();
        assert_eq!(r.text, PATCH.replace("setting=0.1", "setting=0.7500"));
    }

    #[test]
    fn an_unknown_pot_writes_nothing() {
        let e = rewrite(PATCH, &[("Q01".into(), 0.5), ("Q09".into(), 0.5)]).unwrap_err();
        assert!(e.contains("Q09"), "{e}");
    }
}
