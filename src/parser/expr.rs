//! Arithmetic expressions over numbers and parameters (nom): `0.5*K_M`, `sqrt(K_M)/30`,
//! `-(X0 + 1)/TAU`. Parsed here, evaluated by `compiler::params` at compile time.
//!
//! Precedence, loosest first: `+ -`, then `* /`, then unary `-`/`+`, then `^` (right
//! associative, so `-2^2` is −4 and `2^3^2` is 2^9); calls `f(a, b)` and parentheses bind
//! tightest. Every node keeps its span, so an error points at the part that failed.

use crate::code::Code;
use crate::diagnostic::Diagnostic;
use crate::span::Span;
use nom::branch::alt;
use nom::bytes::complete::{take_while, take_while1};
use nom::character::complete::{char, digit1, multispace0, one_of};
use nom::combinator::{opt, recognize};
use nom::multi::separated_list1;
use nom::sequence::{delimited, preceded};
use nom::{IResult, Parser};

/// The functions an expression may call, with their number of arguments (`None`: two or more).
pub const FUNCTIONS: &[(&str, Option<usize>)] = &[
    ("sqrt", Some(1)),
    ("exp", Some(1)),
    ("ln", Some(1)),
    ("log10", Some(1)),
    ("sin", Some(1)),
    ("cos", Some(1)),
    ("abs", Some(1)),
    ("min", None),
    ("max", None),
];

/// The constants an expression may name.
pub const CONSTANTS: &[(&str, f64)] = &[("pi", std::f64::consts::PI)];

/// A binary operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Op {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// `^`
    Pow,
}

/// One node of an expression.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A number as written.
    Num(f64),
    /// A parameter or a constant (`K_M`, `pi`).
    Name(String),
    /// `-x`
    Neg(Box<Expr>),
    /// `a op b`
    Bin(Op, Box<Expr>, Box<Expr>),
    /// `f(a, ...)`: the function's name and its arguments.
    Call(String, Vec<Expr>),
}

/// An expression node and where it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    /// What it is.
    pub kind: ExprKind,
    /// Where it is written (the whole node, operands included).
    pub span: Span,
}

impl Expr {
    /// Every name the expression uses (parameters and constants), with its span, in order.
    pub fn names(&self) -> Vec<(&str, Span)> {
        let mut out = Vec::new();
        self.visit(&mut |e| {
            if let ExprKind::Name(n) = &e.kind {
                out.push((n.as_str(), e.span));
            }
        });
        out
    }

    /// Whether the expression is more than one number or one name.
    pub fn is_compound(&self) -> bool {
        !matches!(self.kind, ExprKind::Num(_) | ExprKind::Name(_))
    }

    fn visit<'a>(&'a self, f: &mut impl FnMut(&'a Expr)) {
        f(self);
        match &self.kind {
            ExprKind::Num(_) | ExprKind::Name(_) => {}
            ExprKind::Neg(x) => x.visit(f),
            ExprKind::Bin(_, a, b) => {
                a.visit(f);
                b.visit(f);
            }
            ExprKind::Call(_, args) => args.iter().for_each(|a| a.visit(f)),
        }
    }

    /// Moves every span into file `file`.
    pub fn refile(&mut self, file: crate::span::FileId) {
        self.span.file = file;
        match &mut self.kind {
            ExprKind::Num(_) | ExprKind::Name(_) => {}
            ExprKind::Neg(x) => x.refile(file),
            ExprKind::Bin(_, a, b) => {
                a.refile(file);
                b.refile(file);
            }
            ExprKind::Call(_, args) => args.iter_mut().for_each(|a| a.refile(file)),
        }
    }
}

/// Parses `text`, written at `at` (its start and file), as one whole expression.
pub fn parse(text: &str, at: Span) -> Result<Expr, Diagnostic> {
    let p = Grammar { text, at };
    let whole = Span {
        start: at.start,
        end: at.start + text.len(),
        file: at.file,
    };
    let parsed = delimited(multispace0, |i| p.sum(i), multispace0).parse(text);
    match parsed {
        Ok(("", e)) => Ok(e),
        Ok((rest, _)) => {
            let start = p.offset(rest);
            Err(Diagnostic::error(
                Code::Syntax,
                Span {
                    start,
                    end: start + rest.chars().next().map_or(0, char::len_utf8),
                    file: at.file,
                },
                format!(
                    "the expression `{text}` cannot go on with `{}`",
                    rest.chars().next().unwrap_or(' ')
                ),
            )
            .with_label(whole, "in this expression")
            .with_hint(HINT))
        }
        Err(_) if text.matches('(').count() > text.matches(')').count() => Err(Diagnostic::error(
            Code::Syntax,
            whole,
            format!("`{text}` has no closing parenthesis"),
        )
        .with_hint(HINT)),
        Err(_) => Err(Diagnostic::error(
            Code::Syntax,
            whole,
            format!("`{text}` is not an expression"),
        )
        .with_hint(HINT)),
    }
}

const HINT: &str = "an expression is numbers and parameters with + - * / ^ and parentheses, \
                    and sqrt exp ln log10 sin cos abs min max, e.g. 0.5*K_M/900 or sqrt(K_M)";

/// The parser state: the text and where it starts, to give every node its span.
struct Grammar<'t> {
    text: &'t str,
    at: Span,
}

type R<'a> = IResult<&'a str, Expr>;

fn ws<'a, O>(
    inner: impl Parser<&'a str, Output = O, Error = nom::error::Error<&'a str>>,
) -> impl Parser<&'a str, Output = O, Error = nom::error::Error<&'a str>> {
    delimited(multispace0, inner, multispace0)
}

fn ident(i: &str) -> IResult<&str, &str> {
    recognize((
        take_while1(|c: char| c.is_ascii_alphabetic() || c == '_'),
        take_while(|c: char| c.is_ascii_alphanumeric() || c == '_'),
    ))
    .parse(i)
}

// `digit0` misreports a match that ends the input in nom 8, hence `opt(digit1)`.
fn number(i: &str) -> IResult<&str, &str> {
    recognize((
        alt((
            recognize((digit1, opt((char('.'), opt(digit1))))),
            recognize((char('.'), digit1)),
        )),
        opt((one_of("eE"), opt(one_of("+-")), digit1)),
    ))
    .parse(i)
}

impl<'t> Grammar<'t> {
    /// The byte offset in the file of a suffix of the text.
    fn offset(&self, rest: &str) -> usize {
        self.at.start + (self.text.len() - rest.len())
    }

    fn span(&self, from: &str, to: &str) -> Span {
        Span {
            start: self.offset(from),
            end: self.offset(to),
            file: self.at.file,
        }
    }

    fn join(&self, a: &Expr, b: &Expr) -> Span {
        a.span.to(b.span)
    }

    /// `term (('+' | '-') term)*`
    fn sum<'a>(&self, i: &'a str) -> R<'a> {
        self.left_assoc(i, "+-", Self::product, |c| {
            if c == '+' {
                Op::Add
            } else {
                Op::Sub
            }
        })
    }

    /// `unary (('*' | '/') unary)*`
    fn product<'a>(&self, i: &'a str) -> R<'a> {
        self.left_assoc(i, "*/", Self::unary, |c| {
            if c == '*' {
                Op::Mul
            } else {
                Op::Div
            }
        })
    }

    /// `next (op next)*`, folded to the left: the one shape of both binary levels.
    fn left_assoc<'a>(
        &self,
        i: &'a str,
        ops: &str,
        next: fn(&Self, &'a str) -> R<'a>,
        op: fn(char) -> Op,
    ) -> R<'a> {
        let (mut i, mut acc) = next(self, i)?;
        while let Ok((rest, c)) = ws(one_of(ops)).parse(i) {
            let (rest, rhs) = next(self, rest)?;
            let span = self.join(&acc, &rhs);
            acc = Expr {
                kind: ExprKind::Bin(op(c), Box::new(acc), Box::new(rhs)),
                span,
            };
            i = rest;
        }
        Ok((i, acc))
    }

    /// `'-' unary | '+' unary | power`
    fn unary<'a>(&self, i: &'a str) -> R<'a> {
        let (j, _) = multispace0(i)?;
        if let Ok((rest, c)) = one_of::<_, _, nom::error::Error<&str>>("+-").parse(j) {
            let (rest, x) = self.unary(rest)?;
            let span = self.span(j, rest).to(x.span);
            let kind = if c == '-' {
                ExprKind::Neg(Box::new(x))
            } else {
                x.kind
            };
            return Ok((rest, Expr { kind, span }));
        }
        self.power(j)
    }

    /// `atom ('^' unary)?`: right associative, and tighter than a unary minus on its left.
    fn power<'a>(&self, i: &'a str) -> R<'a> {
        let (i, base) = self.atom(i)?;
        match ws(char('^')).parse(i) {
            Ok((rest, _)) => {
                let (rest, exp) = self.unary(rest)?;
                let span = self.join(&base, &exp);
                Ok((
                    rest,
                    Expr {
                        kind: ExprKind::Bin(Op::Pow, Box::new(base), Box::new(exp)),
                        span,
                    },
                ))
            }
            Err(_) => Ok((i, base)),
        }
    }

    /// A number, a name, a call `f(a, ...)` or `(expr)`.
    fn atom<'a>(&self, i: &'a str) -> R<'a> {
        let (i, _) = multispace0(i)?;
        if let Ok((rest, n)) = number(i) {
            let v: f64 = n.parse().unwrap_or(f64::INFINITY);
            let span = self.span(i, rest);
            return Ok((
                rest,
                Expr {
                    kind: ExprKind::Num(v),
                    span,
                },
            ));
        }
        if let Ok((rest, name)) = ident(i) {
            let call = preceded(
                multispace0,
                delimited(
                    char('('),
                    separated_list1(ws(char(',')), |j| self.sum(j)),
                    ws(char(')')),
                ),
            )
            .parse(rest);
            if let Ok((after, args)) = call {
                let span = self.span(i, after);
                return Ok((
                    after,
                    Expr {
                        kind: ExprKind::Call(name.to_string(), args),
                        span,
                    },
                ));
            }
            let span = self.span(i, rest);
            return Ok((
                rest,
                Expr {
                    kind: ExprKind::Name(name.to_string()),
                    span,
                },
            ));
        }
        let (rest, inner) = delimited(char('('), |j| self.sum(j), ws(char(')'))).parse(i)?;
        Ok((
            rest,
            Expr {
                span: self.span(i, rest),
                ..inner
            },
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn show(e: &Expr) -> String {
        match &e.kind {
            ExprKind::Num(n) => format!("{n}"),
            ExprKind::Name(n) => n.clone(),
            ExprKind::Neg(x) => format!("(-{})", show(x)),
            ExprKind::Bin(op, a, b) => {
                let o = match op {
                    Op::Add => "+",
                    Op::Sub => "-",
                    Op::Mul => "*",
                    Op::Div => "/",
                    Op::Pow => "^",
                };
                format!("({} {o} {})", show(a), show(b))
            }
            ExprKind::Call(f, args) => {
                let a: Vec<String> = args.iter().map(show).collect();
                format!("{f}({})", a.join(", "))
            }
        }
    }

    fn p(s: &str) -> String {
        show(&parse(s, Span::new(0, 0)).unwrap())
    }

    #[test]
    fn precedence_and_associativity() {
        assert_eq!(p("1+2*3"), "(1 + (2 * 3))");
        assert_eq!(p("1-2-3"), "((1 - 2) - 3)");
        assert_eq!(p("8/4/2"), "((8 / 4) / 2)");
        assert_eq!(p("-2^2"), "(-(2 ^ 2))");
        assert_eq!(p("2^3^2"), "(2 ^ (3 ^ 2))");
        assert_eq!(p("2^-1"), "(2 ^ (-1))");
        assert_eq!(p("( 1 + 2 ) * K_M"), "((1 + 2) * K_M)");
        assert_eq!(p("-X0/K_M"), "((-X0) / K_M)");
        assert_eq!(p("1e-4*2"), "(0.0001 * 2)");
        assert_eq!(p("max(1, 2*x, 3)"), "max(1, (2 * x), 3)");
        assert_eq!(p("sqrt (K_M)"), "sqrt(K_M)");
    }

    #[test]
    fn spans_cover_each_node() {
        let e = parse("2*(K_M + 1)", Span::new(10, 10)).unwrap();
        assert_eq!(e.span, Span::new(10, 21));
        assert_eq!(e.names(), vec![("K_M", Span::new(13, 16))]);
        let ExprKind::Bin(_, _, b) = &e.kind else {
            panic!()
        };
        assert_eq!(b.span, Span::new(12, 21));
    }

    #[test]
    fn errors_point_at_the_rest() {
        let d = parse("2*K_M)", Span::new(0, 0)).unwrap_err();
        assert_eq!(d.span, Span::new(5, 6));
        assert!(parse("2*", Span::new(0, 0)).is_err());
        assert!(parse("(1", Span::new(0, 0)).is_err());
    }
}
