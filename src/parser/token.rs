//! The lexer: one line of patch text into tokens (nom), each with its span.

use super::expr::{self, Expr};
use crate::code::Code;
use crate::diagnostic::Diagnostic;
use crate::span::Span;
use nom::branch::alt;
use nom::bytes::complete::{tag, take_while, take_while1};
use nom::character::complete::{char, digit1, one_of};
use nom::combinator::{opt, recognize};
use nom::{IResult, Parser};

#[derive(Clone, Debug, PartialEq)]
pub enum Tok {
    Word(String),
    Number(f64),
    Text(String),
    /// `$k`: a subcircuit parameter (the name without the `$`).
    Param(String),
    Eq,
    Arrow,
    /// `->` before a subcircuit's outputs.
    Yields,
    Comma,
    Star,
    /// `[` and `]` around a list of numbers (a function generator's table).
    Open,
    Close,
    /// An arithmetic expression that is neither one number nor one word (`0.5*K_M`,
    /// `sqrt(K_M)`, `(K_M / 900)`); a word such as `K_M/900` stays a [`Tok::Word`].
    Expr(Expr),
}

impl Tok {
    pub fn describe(&self) -> String {
        match self {
            Tok::Word(w) => format!("`{w}`"),
            Tok::Number(n) => format!("the number {n}"),
            Tok::Text(t) => format!("\"{t}\""),
            Tok::Param(p) => format!("`${p}`"),
            Tok::Eq => "`=`".into(),
            Tok::Arrow => "`<-`".into(),
            Tok::Yields => "`->`".into(),
            Tok::Comma => "`,`".into(),
            Tok::Star => "`*`".into(),
            Tok::Open => "`[`".into(),
            Tok::Close => "`]`".into(),
            Tok::Expr(_) => "an expression".into(),
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    pub tok: Tok,
    pub span: Span,
}

fn is_word_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_'
}

fn is_word_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '/' | '^' | '%' | '-')
}

/// `A22`, `xdd_g`, `in/s`, and the reference terminals `+REF` / `-REF`.
fn word(i: &str) -> IResult<&str, &str> {
    recognize((
        opt(one_of("+-")),
        take_while1(is_word_start),
        take_while(is_word_char),
    ))
    .parse(i)
}

// `digit0` misreports a match that ends the input in nom 8, hence `opt(digit1)`.
fn number(i: &str) -> IResult<&str, &str> {
    recognize((
        opt(one_of("+-")),
        alt((
            recognize((digit1, opt((char('.'), opt(digit1))))),
            recognize((char('.'), digit1)),
        )),
        opt((one_of("eE"), opt(one_of("+-")), digit1)),
    ))
    .parse(i)
}

fn punct(i: &str) -> IResult<&str, &str> {
    alt((
        tag("<-"),
        tag("->"),
        tag("="),
        tag(","),
        tag("*"),
        tag("["),
        tag("]"),
    ))
    .parse(i)
}

/// The characters of an expression outside parentheses.
fn is_expr_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '+' | '-' | '*' | '/' | '^' | '(' | ')')
}

/// The length of the expression that may start `s`: expression characters, and inside
/// parentheses also spaces and commas (`(K_M / 900)`, `min(a, b)`); 0 if there is none.
fn expr_extent(s: &str) -> usize {
    let mut depth = 0usize;
    let mut end = s.len();
    for (i, c) in s.char_indices() {
        match c {
            '(' => depth += 1,
            ')' if depth == 0 => {
                end = i;
                break;
            }
            ')' => depth -= 1,
            ' ' | '\t' | ',' if depth > 0 => {}
            c if is_expr_char(c) => {}
            _ => {
                end = i;
                break;
            }
        }
    }
    // An unclosed `(` ran on over spaces: they are not part of it.
    s[..end].trim_end().len()
}

/// An expression token at the start of `rest`, if one is there: a run that is not one
/// number or one word and holds an operator or a parenthesis (`10x` stays a bad number).
fn expression(rest: &str, start: usize) -> Option<Result<(Tok, usize), Diagnostic>> {
    let len = expr_extent(rest);
    let text = &rest[..len];
    let whole = |r: IResult<&str, &str>| r.is_ok_and(|(_, m)| m.len() == len);
    if len == 0
        || rest.starts_with("->")
        || whole(word(rest))
        || whole(number(rest))
        || !text.contains(['+', '-', '*', '/', '^', '(', ')'])
    {
        return None;
    }
    Some(expr::parse(text, Span::new(start, start)).map(|e| (Tok::Expr(e), len)))
}

/// Tokenises `line`, which starts at byte `base` of the file. Stops at a `#` comment.
///
/// Values may be expressions before the line's `<-` and right after a `=` (a record line's
/// `scale=`); elsewhere after `<-` `Q06*10` is a source and its gain.
pub fn lex(line: &str, base: usize) -> Result<Vec<Token>, Diagnostic> {
    let mut out: Vec<Token> = Vec::new();
    let mut rest = line;
    loop {
        rest = rest.trim_start_matches([' ', '\t', '\r']);
        let start = base + (line.len() - rest.len());
        let Some(c) = rest.chars().next() else { break };
        if c == '#' {
            break;
        }
        let sources =
            out.iter().any(|t| t.tok == Tok::Arrow) && out.last().is_none_or(|t| t.tok != Tok::Eq);
        // A `param` line's value runs to its meaning or its comment, spaces and all.
        let declared = matches!(out.as_slice(), [Token { tok: Tok::Word(k), .. }, _, Token { tok: Tok::Eq, .. }] if k == super::ast::PARAM);
        let expression = if sources {
            None
        } else if declared && c != '"' {
            let len = rest.find(['"', '#']).unwrap_or(rest.len());
            let text = rest[..len].trim_end();
            let plain = |r: IResult<&str, &str>| r.is_ok_and(|(_, m)| m.len() == text.len());
            (!plain(word(text)) && !plain(number(text))).then(|| {
                expr::parse(text, Span::new(start, start)).map(|e| (Tok::Expr(e), text.len()))
            })
        } else {
            expression(rest, start)
        };
        let (tok, len) = if let Some(e) = expression {
            e?
        } else if c == '"' {
            match rest[1..].find('"') {
                Some(close) => (Tok::Text(rest[1..1 + close].to_string()), close + 2),
                None => return Err(Diagnostic::error(
                    Code::UnterminatedString,
                    Span::new(start, base + line.len()),
                    "this text has no closing quote",
                )
                .with_hint(
                    "labels are written between double quotes on one line: \"payload velocity\"",
                )),
            }
        } else if let Some(p) = rest.strip_prefix('$').and_then(|r| word(r).ok()) {
            let name = p.1;
            if name.starts_with(['+', '-']) {
                let span = Span::new(start, start + 1);
                return Err(Diagnostic::error(
                    Code::UnexpectedChar,
                    span,
                    "unexpected character `$`",
                )
                .with_hint("a subcircuit parameter is written `$name`"));
            }
            (Tok::Param(name.to_string()), name.len() + 1)
        } else if let Ok((_, w)) = word(rest) {
            (Tok::Word(w.to_string()), w.len())
        } else if let Ok((_, n)) = number(rest) {
            // A number glued to letters (`10x`, `1.5e`) is one bad token, not two good ones.
            let glued = rest[n.len()..]
                .chars()
                .next()
                .is_some_and(|c| is_word_char(c) && c != '-');
            let len = if glued {
                n.len()
                    + rest[n.len()..]
                        .find(|c: char| !is_word_char(c))
                        .unwrap_or(rest.len() - n.len())
            } else {
                n.len()
            };
            let span = Span::new(start, start + len);
            if glued {
                return Err(Diagnostic::error(
                    Code::BadNumber,
                    span,
                    format!("`{}` is not a number", &rest[..len]),
                )
                .with_hint("numbers are written like 0.0231, -50 or 1e-4"));
            }
            match n.parse::<f64>() {
                Ok(v) if v.is_finite() => (Tok::Number(v), n.len()),
                _ => {
                    return Err(Diagnostic::error(
                        Code::BadNumber,
                        span,
                        format!("`{n}` is too large to represent"),
                    ))
                }
            }
        } else if let Ok((_, p)) = punct(rest) {
            let tok = match p {
                "<-" => Tok::Arrow,
                "->" => Tok::Yields,
                "=" => Tok::Eq,
                "," => Tok::Comma,
                "[" => Tok::Open,
                "]" => Tok::Close,
                _ => Tok::Star,
            };
            (tok, p.len())
        } else {
            let span = Span::new(start, start + c.len_utf8());
            return Err(Diagnostic::error(
                Code::UnexpectedChar,
                span,
                format!("unexpected character `{}`", c.escape_default()),
            )
            .with_hint("a patch line is `kind ID [\"label\"] [key=value]... [<- SOURCE[*GAIN]...]`; comments start with #"));
        };
        out.push(Token {
            tok,
            span: Span::new(start, start + len),
        });
        rest = &rest[len..];
    }
    Ok(out)
}
