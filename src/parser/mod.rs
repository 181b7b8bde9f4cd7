//! Patch text → AST. Owns nom; knows the statement shapes, not the element kinds.
//!
//! The language is line-oriented, so every line is parsed on its own and a bad line
//! costs only itself: all errors of a file are collected. The only block structure is a
//! subcircuit definition, `subcircuit ...` to `end`, whose lines become its body.

pub mod ast;
pub mod expr;
mod statement;
mod token;

pub use ast::*;

use crate::code::Code;
use crate::diagnostic::Diagnostic;
use statement::Line;

const BODY: &str = "a subcircuit body holds element lines (and instances of other subcircuits); \
                    `title`, `machine`, `run`, directives and `record` lines go at the top level";

/// Parses a whole patch. Returns the statements that parsed and the errors of the rest.
pub fn parse(text: &str) -> (Patch, Vec<Diagnostic>) {
    let mut patch = Patch::default();
    let mut errors = Vec::new();
    let mut open: Option<Definition> = None;
    // Inside a definition whose header failed: its lines up to `end` are dropped, so that
    // neither they nor the `end` are reported again as misplaced.
    let mut broken = false;
    let mut base = 0;
    for line in text.split('\n') {
        let parsed = token::lex(line, base).and_then(|toks| statement::parse_line(&toks));
        if broken {
            match parsed {
                Ok(Some(Line::End(_))) => broken = false,
                Err(d) => errors.push(d),
                _ => {}
            }
            base += line.len() + 1;
            continue;
        }
        match parsed {
            Ok(Some(Line::Header(def))) => {
                if let Some(prev) = open.replace(def) {
                    errors.push(unterminated(&prev, "before the next `subcircuit`"));
                    patch.definitions.push(prev);
                }
            }
            Ok(Some(Line::End(span))) => match open.take() {
                Some(def) => patch.definitions.push(def),
                None => errors.push(
                    Diagnostic::error(Code::Syntax, span, "`end` without a `subcircuit` to end")
                        .with_hint("`end` closes a subcircuit definition"),
                ),
            },
            Ok(Some(Line::Statement(stmt))) => match (&mut open, stmt) {
                (None, stmt) => patch.statements.push(stmt),
                (Some(def), Statement::Element(decl)) if decl.kind.node != RECORD => {
                    def.body.push(decl)
                }
                (Some(def), stmt) => errors.push(
                    Diagnostic::error(
                        Code::Syntax,
                        statement_span(&stmt),
                        format!("this line cannot be inside subcircuit `{}`", def.name.node),
                    )
                    .with_label(def.span, "the definition starts here")
                    .with_hint(if matches!(&stmt, Statement::Element(_)) {
                        "record an instance's output at the top level: `record y <- L1`"
                    } else {
                        BODY
                    }),
                ),
            },
            Ok(None) => {}
            Err(d) => {
                let word = line.split_whitespace().next();
                broken = word == Some("subcircuit") && open.is_none();
                errors.push(d);
            }
        }
        base += line.len() + 1;
    }
    if let Some(def) = open {
        errors.push(unterminated(&def, "at the end of the file"));
        patch.definitions.push(def);
    }
    (patch, errors)
}

fn unterminated(def: &Definition, where_: &str) -> Diagnostic {
    Diagnostic::error(
        Code::Syntax,
        def.span,
        format!("subcircuit `{}` has no `end` {where_}", def.name.node),
    )
    .with_hint("close the definition with a line `end`")
}

fn statement_span(stmt: &Statement) -> crate::span::Span {
    match stmt {
        Statement::Title { span, .. }
        | Statement::Machine { span, .. }
        | Statement::Run { span, .. } => *span,
        Statement::Directive(d) => d.span,
        Statement::Element(e) => e.span,
    }
}
