//! Parameters and expressions: `param NAME = EXPR ["meaning"]` lines, and every value written
//! as an expression, evaluated once, after expansion and before resolving, into the `Number`s
//! the resolver reads — each keeping the span of its whole expression.
//!
//! A parameter may use the parameters declared above it. A value is an expression when the
//! lexer made it one (`0.5*K_M`, `sqrt(K_M)`), when it is a word naming a parameter (`K_M`),
//! or when it is a word such as `K_M/900` that reads as an expression of parameters (a word
//! naming none, such as `in/s`, is left to the resolver). A caller's values
//! ([`crate::compiler::Options::params`]) replace the declared ones before anything that
//! depends on them is evaluated.

use crate::code::Code;
use crate::diagnostic::Diagnostic;
use crate::error::Error;
use crate::number::g;
use crate::parser::expr::{self, Expr, ExprKind, Op, CONSTANTS, FUNCTIONS};
use crate::parser::{Arg, Patch, Statement, Value, PARAM};
use crate::source::SourceMap;
use crate::span::{Span, Spanned};
use crate::suggest::did_you_mean;
use std::collections::{HashMap, HashSet};

/// A parameter of the patch and the value it was compiled with.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// Its name (`K_M`).
    pub name: String,
    /// The value used: the declared expression's, or the caller's.
    pub value: f64,
    /// The value the patch declares (equal to `value` unless the caller replaced it).
    pub declared: f64,
    /// The meaning and unit written after it, if any (`"spring rate / mass, 1/s²"`).
    pub meaning: Option<String>,
    /// Where its name is declared.
    pub span: Span,
    /// Where its value is written (the whole expression).
    pub value_span: Span,
    /// The parameters its expression uses.
    pub uses: Vec<String>,
}

/// What [`evaluate`] found.
pub struct Evaluated {
    /// The parameters, in declaration order.
    pub params: Vec<Param>,
    /// The spans of the values computed from expressions (not written as one number).
    pub computed: HashSet<Span>,
    /// Its errors.
    pub diagnostics: Vec<Diagnostic>,
}

/// Evaluates the `param` lines of `patch` (with `overrides` in place of declared values) and
/// every expression in it; removes the `param` lines. An override naming no parameter is an
/// [`Error::UnknownParam`].
pub fn evaluate(
    patch: &mut Patch,
    overrides: &[(String, f64)],
    files: &SourceMap,
) -> Result<Evaluated, Error> {
    let mut cx = Cx {
        params: Vec::new(),
        declared: HashMap::new(),
        errors: Vec::new(),
        computed: HashSet::new(),
        files,
    };
    // Every name first, so a use before the declaration can point at it.
    for s in &patch.statements {
        if let Some((name, _, _)) = declaration(s) {
            cx.declared.entry(name.node.clone()).or_insert(name.span);
        }
    }
    for (name, _) in overrides {
        if !cx.declared.contains_key(name) {
            let mut names: Vec<String> = cx.declared.keys().cloned().collect();
            names.sort();
            return Err(Error::UnknownParam {
                suggestion: crate::suggest::closest(name, names.iter().map(String::as_str))
                    .map(str::to_string),
                name: name.clone(),
                declared: names,
            });
        }
    }
    for s in &patch.statements {
        if let Statement::Directive(d) = s {
            if d.keyword.node == PARAM {
                cx.declare(d, overrides);
            }
        }
    }
    patch
        .statements
        .retain(|s| !matches!(s, Statement::Directive(d) if d.keyword.node == PARAM));
    if !cx.params.is_empty() || has_expressions(patch) {
        for s in &mut patch.statements {
            match s {
                Statement::Run { args, .. } => cx.values(args, None),
                Statement::Directive(d) => cx.values(&mut d.args, None),
                Statement::Element(e) => {
                    let pot = (e.kind.node == "pot").then(|| e.id.node.clone());
                    cx.values(&mut e.args, pot.as_deref());
                }
                Statement::Title { .. } | Statement::Machine { .. } => {}
            }
        }
    }
    Ok(Evaluated {
        params: cx.params,
        computed: cx.computed,
        diagnostics: cx.errors,
    })
}

/// A `param` line's name, value and meaning, if `s` is one with a name.
fn declaration(s: &Statement) -> Option<(&Spanned<String>, &Spanned<Value>, Option<&str>)> {
    let Statement::Directive(d) = s else {
        return None;
    };
    if d.keyword.node != PARAM {
        return None;
    }
    let first = d.args.first()?;
    let meaning = d.args.get(1).and_then(|a| match &a.value.node {
        Value::Text(t) if a.key.is_none() => Some(t.as_str()),
        _ => None,
    });
    Some((first.key.as_ref()?, &first.value, meaning))
}

fn has_expressions(patch: &Patch) -> bool {
    let any = |args: &[Arg]| {
        args.iter()
            .any(|a| matches!(a.value.node, Value::Expr(_) | Value::Exprs(_)))
    };
    patch.statements.iter().any(|s| match s {
        Statement::Run { args, .. } => any(args),
        Statement::Directive(d) => any(&d.args),
        Statement::Element(e) => any(&e.args),
        _ => false,
    })
}

const SHAPE: &str = "a parameter line is `param NAME = VALUE [\"meaning, unit\"]`, e.g. \
                     `param K_M = 900 \"spring rate / mass, 1/s²\"`";

struct Cx<'f> {
    params: Vec<Param>,
    /// Every declared name and where (the first declaration).
    declared: HashMap<String, Span>,
    errors: Vec<Diagnostic>,
    /// The values computed from expressions.
    computed: HashSet<Span>,
    files: &'f SourceMap,
}

impl Cx<'_> {
    fn text(&self, span: Span) -> &str {
        self.files
            .text(span.file)
            .get(span.range())
            .unwrap_or("")
            .trim()
    }

    fn value_of(&self, name: &str) -> Option<&Param> {
        self.params.iter().find(|p| p.name == name)
    }

    fn declare(&mut self, d: &crate::parser::Directive, overrides: &[(String, f64)]) {
        let Some(first) = d.args.first() else {
            self.errors.push(
                Diagnostic::error(Code::Syntax, d.span, "a `param` line with no parameter")
                    .with_hint(SHAPE),
            );
            return;
        };
        let Some(name) = &first.key else {
            self.errors.push(
                Diagnostic::error(
                    Code::Syntax,
                    first.value.span,
                    format!(
                        "expected `NAME = VALUE`, found {}",
                        first.value.node.describe()
                    ),
                )
                .with_hint(SHAPE),
            );
            return;
        };
        let meaning = match d.args.get(1) {
            None => None,
            Some(Arg {
                key: None,
                value:
                    Spanned {
                        node: Value::Text(t),
                        ..
                    },
            }) => Some(t.clone()),
            Some(a) => {
                self.errors.push(
                    Diagnostic::error(
                        Code::Syntax,
                        a.value.span,
                        "after a parameter's value comes only its meaning in double quotes",
                    )
                    .with_hint(SHAPE),
                );
                None
            }
        };
        if let Some(a) = d.args.get(2) {
            self.errors.push(
                Diagnostic::error(Code::Syntax, a.value.span, "one parameter per `param` line")
                    .with_hint(SHAPE),
            );
        }
        let n = name.node.as_str();
        let bad_name = !n.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
            || !n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if bad_name {
            self.errors.push(
                Diagnostic::error(
                    Code::BadValue,
                    name.span,
                    format!("`{n}` cannot be a parameter's name"),
                )
                .with_hint("a parameter's name is letters, digits and `_`, starting with a letter: K_M, TAU_A"),
            );
            return;
        }
        if CONSTANTS.iter().any(|(c, _)| *c == n) || FUNCTIONS.iter().any(|(f, _)| *f == n) {
            self.errors.push(Diagnostic::error(
                Code::BadValue,
                name.span,
                format!("`{n}` is a built-in name of expressions and cannot be a parameter"),
            ));
            return;
        }
        if let Some(prev) = self.value_of(n) {
            self.errors.push(
                Diagnostic::error(
                    Code::Duplicate,
                    name.span,
                    format!("parameter `{n}` is declared twice"),
                )
                .with_label(prev.span, "first declared here"),
            );
            return;
        }
        let Some(declared) = self.number(&first.value, true) else {
            // Unusable, but declared: later uses are not also reported.
            self.declared.remove(n);
            return;
        };
        let value = overrides
            .iter()
            .rev()
            .find(|(o, _)| o == n)
            .map_or(declared, |(_, v)| *v);
        let uses = match &first.value.node {
            Value::Expr(e) => e.names().iter().map(|(n, _)| n.to_string()).collect(),
            Value::Word(w) => expr::parse(w, first.value.span)
                .map(|e| e.names().iter().map(|(n, _)| n.to_string()).collect())
                .unwrap_or_default(),
            _ => Vec::new(),
        };
        self.params.push(Param {
            name: n.to_string(),
            value,
            declared,
            meaning,
            span: name.span,
            value_span: first.value.span,
            uses,
        });
    }

    /// A value that must be a number, as an expression: `None` (with an error) if it is not.
    /// `must`: anything else is an error; otherwise a word that is no expression of
    /// parameters (`in/s`, `rk4`) is not a number and no error.
    fn number(&mut self, v: &Spanned<Value>, must: bool) -> Option<f64> {
        let e = match &v.node {
            Value::Number(n) => return Some(*n),
            Value::Expr(e) => e.clone(),
            Value::Word(w) => match expr::parse(w, v.span) {
                Ok(e) if must || self.of_params(&e) => e,
                Err(d) if must => {
                    self.errors.push(d);
                    return None;
                }
                _ => return None,
            },
            other => {
                if must {
                    self.errors.push(
                        Diagnostic::error(
                            Code::BadValue,
                            v.span,
                            format!(
                                "a parameter's value is a number or an expression, not {}",
                                other.describe()
                            ),
                        )
                        .with_hint(SHAPE),
                    );
                }
                return None;
            }
        };
        match self.eval(&e) {
            Ok(x) => Some(x),
            Err(d) => {
                self.errors.push(d);
                None
            }
        }
    }

    /// Whether a word's expression names a parameter, or only constants (`pi/4`); a unit
    /// such as `in/s` names neither.
    fn of_params(&self, e: &Expr) -> bool {
        let names = e.names();
        let constant = |n: &str| CONSTANTS.iter().any(|(c, _)| *c == n);
        names.iter().any(|(n, _)| self.declared.contains_key(*n))
            || names.iter().all(|(n, _)| constant(n))
    }

    /// Turns every expression among `args` into a number; `pot`: the pot whose setting these
    /// are, whose expression must give 0..1.
    fn values(&mut self, args: &mut [Arg], pot: Option<&str>) {
        for a in args {
            let span = a.value.span;
            let node = match &a.value.node {
                Value::Exprs(items) => {
                    let mut list = Vec::with_capacity(items.len());
                    for e in items.clone() {
                        match self.eval(&e) {
                            Ok(x) => list.push(Spanned::new(x, e.span)),
                            Err(d) => self.errors.push(d),
                        }
                    }
                    Value::List(list)
                }
                Value::Expr(_) | Value::Word(_) => {
                    let before = self.errors.len();
                    match self.number(&a.value, false) {
                        Some(x) => {
                            self.computed.insert(span);
                            let setting = a.key.as_ref().is_none_or(|k| k.node == "setting");
                            if let (Some(id), true) = (pot, setting) {
                                self.pot_range(id, x, span);
                            }
                            Value::Number(x)
                        }
                        // A plain word stays a word; a failed expression is reported.
                        None if self.errors.len() == before => continue,
                        None => Value::Number(f64::NAN),
                    }
                }
                _ => continue,
            };
            a.value.node = node;
        }
    }

    /// A pot expression must give a dial setting: 0..1, naming the parameters that took it
    /// beyond.
    fn pot_range(&mut self, id: &str, x: f64, span: Span) {
        if (0.0..=1.0).contains(&x) {
            return;
        }
        let text = self.text(span).to_string();
        // The parameters it uses, and those they are computed from.
        let mut queue: Vec<String> = match expr::parse(&text, span) {
            Ok(e) => e.names().iter().map(|(n, _)| n.to_string()).collect(),
            Err(_) => Vec::new(),
        };
        let mut used: Vec<String> = Vec::new();
        let mut seen: Vec<String> = Vec::new();
        let mut i = 0;
        while let Some(n) = queue.get(i).cloned() {
            i += 1;
            let Some(p) = self.value_of(&n) else { continue };
            if seen.contains(&n) {
                continue;
            }
            seen.push(n.clone());
            used.push(if p.value == p.declared {
                format!("{n} = {}", g(p.value))
            } else {
                format!("{n} = {} (in place of {})", g(p.value), g(p.declared))
            });
            queue.extend(p.uses.iter().cloned());
        }
        let with = if used.is_empty() {
            String::new()
        } else {
            format!(" with {}", used.join(", "))
        };
        let hint = if x < 0.0 {
            "a pot only attenuates, it cannot change sign: set it to the magnitude and take the sign from an inverting amplifier (or an inverter) after it".to_string()
        } else if x <= 10.0 {
            format!(
                "a pot holds 0.0000 to 1.0000: divide the expression by 10 and take {id} into its amplifier at gain 10 (`{id}*10`)"
            )
        } else {
            format!(
                "a pot holds 0.0000 to 1.0000 and an input gain is at most 10: the coefficient {} needs the problem rescaled (larger scale factors on {id}'s input, smaller on its amplifier's output)",
                g(x)
            )
        };
        self.errors.push(
            Diagnostic::error(
                Code::OutOfRange,
                span,
                format!(
                    "pot {id} would be set to {} by `{text}`{with}: outside 0..1",
                    g(x)
                ),
            )
            .with_hint(hint),
        );
    }

    fn eval(&self, e: &Expr) -> Result<f64, Diagnostic> {
        let x = match &e.kind {
            ExprKind::Num(n) => *n,
            ExprKind::Name(n) => self.name(n, e.span)?,
            ExprKind::Neg(x) => -self.eval(x)?,
            ExprKind::Bin(op, a, b) => {
                let (x, y) = (self.eval(a)?, self.eval(b)?);
                match op {
                    Op::Add => x + y,
                    Op::Sub => x - y,
                    Op::Mul => x * y,
                    Op::Div if y == 0.0 => {
                        return Err(Diagnostic::error(
                            Code::BadExpression,
                            e.span,
                            format!("division by zero: `{}` is 0", self.text(b.span)),
                        )
                        .with_label(b.span, self.with_values(b, "this is 0")))
                    }
                    Op::Div => x / y,
                    Op::Pow => x.powf(y),
                }
            }
            ExprKind::Call(f, args) => self.call(f, args, e.span)?,
        };
        if x.is_finite() {
            Ok(x)
        } else {
            Err(Diagnostic::error(
                Code::BadExpression,
                e.span,
                format!("`{}` is {}, not a finite number", self.text(e.span), g(x)),
            )
            .with_label(e.span, self.with_values(e, "here")))
        }
    }

    /// `what`, and the values of the parameters `e` uses.
    fn with_values(&self, e: &Expr, what: &str) -> String {
        let values: Vec<String> = e
            .names()
            .iter()
            .filter_map(|(n, _)| self.value_of(n).map(|p| format!("{n} = {}", g(p.value))))
            .collect();
        if values.is_empty() {
            what.to_string()
        } else {
            format!("{what}, with {}", values.join(", "))
        }
    }

    fn name(&self, n: &str, span: Span) -> Result<f64, Diagnostic> {
        if let Some(p) = self.value_of(n) {
            return Ok(p.value);
        }
        if let Some((_, v)) = CONSTANTS.iter().find(|(c, _)| *c == n) {
            return Ok(*v);
        }
        if let Some(&at) = self.declared.get(n) {
            return Err(Diagnostic::error(
                Code::UnknownParam,
                span,
                format!("parameter `{n}` is used before it is declared"),
            )
            .with_label(at, "declared here")
            .with_hint(
                "a parameter may use only those declared above it; move its `param` line up",
            ));
        }
        let known: Vec<&str> = self
            .params
            .iter()
            .map(|p| p.name.as_str())
            .chain(CONSTANTS.iter().map(|(c, _)| *c))
            .collect();
        let hint = did_you_mean(n, known.iter().copied()).unwrap_or_else(|| {
            if self.params.is_empty() {
                "declare it first: `param NAME = VALUE \"meaning, unit\"`".to_string()
            } else {
                format!("the parameters: {}", known.join(", "))
            }
        });
        Err(
            Diagnostic::error(Code::UnknownParam, span, format!("no parameter `{n}`"))
                .with_hint(hint),
        )
    }

    fn call(&self, f: &str, args: &[Expr], span: Span) -> Result<f64, Diagnostic> {
        let Some((_, arity)) = FUNCTIONS.iter().find(|(name, _)| *name == f) else {
            let names = FUNCTIONS.iter().map(|(n, _)| *n);
            return Err(
                Diagnostic::error(Code::BadExpression, span, format!("no function `{f}`"))
                    .with_hint(did_you_mean(f, names.clone()).unwrap_or_else(|| {
                        format!("the functions: {}", names.collect::<Vec<_>>().join(", "))
                    })),
            );
        };
        let ok = match arity {
            Some(n) => args.len() == *n,
            None => args.len() >= 2,
        };
        if !ok {
            let wants = match arity {
                Some(1) => "one argument".to_string(),
                Some(n) => format!("{n} arguments"),
                None => "two or more arguments".to_string(),
            };
            return Err(Diagnostic::error(
                Code::BadExpression,
                span,
                format!("`{f}` takes {wants}, not {}", args.len()),
            ));
        }
        let xs = args
            .iter()
            .map(|a| self.eval(a))
            .collect::<Result<Vec<f64>, _>>()?;
        Ok(match f {
            "sqrt" => xs[0].sqrt(),
            "exp" => xs[0].exp(),
            "ln" => xs[0].ln(),
            "log10" => xs[0].log10(),
            "sin" => xs[0].sin(),
            "cos" => xs[0].cos(),
            "abs" => xs[0].abs(),
            "min" => xs.iter().copied().fold(f64::INFINITY, f64::min),
            _ => xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        })
    }
}
