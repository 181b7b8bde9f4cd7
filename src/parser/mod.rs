//! Patch text → AST. Owns nom; knows the statement shapes, not the element kinds.
//!
//! The language is line-oriented, so every line is parsed on its own and a bad line
//! costs only itself: all errors of a file are collected.

pub mod ast;
mod statement;
mod token;

pub use ast::*;

use crate::diagnostic::Diagnostic;

/// Parses a whole patch. Returns the statements that parsed and the errors of the rest.
pub fn parse(text: &str) -> (Patch, Vec<Diagnostic>) {
    let mut patch = Patch::default();
    let mut errors = Vec::new();
    let mut base = 0;
    for line in text.split('\n') {
        match token::lex(line, base).and_then(|toks| statement::parse_line(&toks)) {
            Ok(Some(stmt)) => patch.statements.push(stmt),
            Ok(None) => {}
            Err(d) => errors.push(d),
        }
        base += line.len() + 1;
    }
    (patch, errors)
}
