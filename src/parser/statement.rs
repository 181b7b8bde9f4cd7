//! One line's tokens → one statement.

use super::ast::*;
use super::expr::ExprKind;
use super::token::{Tok, Token};
use crate::code::Code;
use crate::diagnostic::Diagnostic;
use crate::span::{Span, Spanned};

const SHAPE: &str =
    "a patch line is `kind ID [\"label\"] [value] [key=value]... [<- SOURCE[*GAIN], ...]`";

fn unexpected(t: &Token, wanted: &str) -> Diagnostic {
    Diagnostic::error(
        Code::Syntax,
        t.span,
        format!("expected {wanted}, found {}", t.tok.describe()),
    )
}

fn end_of(toks: &[Token]) -> Span {
    let e = toks.last().map_or(0, |t| t.span.end);
    Span::new(e, e)
}

struct Cursor<'a> {
    toks: &'a [Token],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn peek(&self) -> Option<&'a Token> {
        self.toks.get(self.pos)
    }
    fn peek2(&self) -> Option<&'a Token> {
        self.toks.get(self.pos + 1)
    }
    fn next(&mut self) -> Option<&'a Token> {
        let t = self.toks.get(self.pos);
        self.pos += t.is_some() as usize;
        t
    }
    fn missing(&self, wanted: &str) -> Diagnostic {
        Diagnostic::error(
            Code::Syntax,
            end_of(self.toks),
            format!("expected {wanted} here, at the end of the line"),
        )
    }
    fn value(&mut self) -> Result<Spanned<Value>, Diagnostic> {
        let t = self.next().ok_or_else(|| self.missing("a value"))?;
        let v = match &t.tok {
            Tok::Number(n) => Value::Number(*n),
            Tok::Word(w) => Value::Word(w.clone()),
            Tok::Text(s) => Value::Text(s.clone()),
            Tok::Param(p) => Value::Param(p.clone()),
            Tok::Expr(e) => Value::Expr(e.clone()),
            Tok::Open => return self.list(t.span),
            _ => return Err(unexpected(t, "a value (a number, a name or \"text\")")),
        };
        Ok(Spanned::new(v, t.span))
    }
}

impl Cursor<'_> {
    /// The rest of a list after its `[`: numbers (or expressions) separated by commas or
    /// spaces, then `]`. A list of plain numbers is a `List`, one with an expression `Exprs`.
    fn list(&mut self, open: Span) -> Result<Spanned<Value>, Diagnostic> {
        let mut items: Vec<Expr> = Vec::new();
        loop {
            let t = self.next().ok_or_else(|| {
                self.missing("`]` to close the list")
                    .with_label(open, "the list opens here")
            })?;
            let span = t.span;
            match &t.tok {
                Tok::Number(n) => items.push(Expr {
                    kind: ExprKind::Num(*n),
                    span,
                }),
                // In a list a word can only be a parameter or an expression of them.
                Tok::Word(w) => items.push(super::expr::parse(w, span)?),
                Tok::Expr(e) => items.push(e.clone()),
                Tok::Comma => {}
                Tok::Close => {
                    let span = open.to(span);
                    let numbers: Option<Vec<Spanned<f64>>> = items
                        .iter()
                        .map(|e| match e.kind {
                            ExprKind::Num(n) => Some(Spanned::new(n, e.span)),
                            _ => None,
                        })
                        .collect();
                    let value = match numbers {
                        Some(list) => Value::List(list),
                        None => Value::Exprs(items),
                    };
                    return Ok(Spanned::new(value, span));
                }
                _ => return Err(unexpected(t, "a number or `]` in the list")),
            }
        }
    }
}

/// One line: a statement, or the start or end of a subcircuit definition.
pub enum Line {
    Statement(Statement),
    /// A `subcircuit` header (its body still empty).
    Header(Definition),
    /// `end`
    End(Span),
}

pub fn parse_line(toks: &[Token]) -> Result<Option<Line>, Diagnostic> {
    let Some(first) = toks.first() else {
        return Ok(None);
    };
    match &first.tok {
        Tok::Word(w) if w == "subcircuit" => return header(toks).map(|d| Some(Line::Header(d))),
        Tok::Word(w) if w == "end" => {
            return match toks.get(1) {
                Some(t) => Err(unexpected(t, "the end of the line after `end`")),
                None => Ok(Some(Line::End(first.span))),
            }
        }
        _ => {}
    }
    statement(toks).map(|s| s.map(Line::Statement))
}

const HEADER: &str =
    "a subcircuit starts `subcircuit NAME [PARAM[=DEFAULT]]... [<- PORT, ...] -> OUT, ...`";

/// `subcircuit NAME [PARAM[=DEFAULT]]... [<- PORT, ...] -> OUT, ...`
fn header(toks: &[Token]) -> Result<Definition, Diagnostic> {
    let span = toks[0].span.to(end_of(toks));
    let mut c = Cursor { toks, pos: 1 };
    let name = match c.next() {
        Some(Token {
            tok: Tok::Word(w),
            span,
        }) => Spanned::new(w.clone(), *span),
        Some(t) => return Err(unexpected(t, "the name of the subcircuit").with_hint(HEADER)),
        None => return Err(c.missing("the name of the subcircuit").with_hint(HEADER)),
    };
    let mut def = Definition {
        name,
        params: Vec::new(),
        ports: Vec::new(),
        outputs: Vec::new(),
        body: Vec::new(),
        span,
    };
    // Parameters, until `<-` or `->`.
    while let Some(t) = c.peek() {
        match &t.tok {
            Tok::Word(w) => {
                c.next();
                let name = Spanned::new(w.clone(), t.span);
                let default = if matches!(c.peek(), Some(Token { tok: Tok::Eq, .. })) {
                    c.next();
                    Some(c.value()?)
                } else {
                    None
                };
                def.params.push(ParamDecl { name, default });
            }
            Tok::Arrow | Tok::Yields => break,
            _ => return Err(unexpected(t, "a parameter name, `<-` or `->`").with_hint(HEADER)),
        }
    }
    if matches!(
        c.peek(),
        Some(Token {
            tok: Tok::Arrow,
            ..
        })
    ) {
        c.next();
        def.ports = names(&mut c, "an input port name")?;
    }
    match c.next() {
        Some(Token {
            tok: Tok::Yields, ..
        }) => {}
        Some(t) => return Err(unexpected(t, "`->` and the outputs").with_hint(HEADER)),
        None => {
            return Err(c
                .missing("`->` and the subcircuit's outputs")
                .with_hint(HEADER))
        }
    }
    def.outputs = names(&mut c, "an output (a local element ID)")?;
    if def.outputs.is_empty() {
        return Err(c.missing("an output after `->`").with_hint(HEADER));
    }
    Ok(def)
}

/// Names separated by commas or spaces, up to `->` or the end of the line.
fn names(c: &mut Cursor, what: &str) -> Result<Vec<Spanned<String>>, Diagnostic> {
    let mut out = Vec::new();
    while let Some(t) = c.peek() {
        match &t.tok {
            Tok::Word(w) => out.push(Spanned::new(w.clone(), t.span)),
            Tok::Comma => {}
            Tok::Yields => break,
            _ => return Err(unexpected(t, what).with_hint(HEADER)),
        }
        c.next();
    }
    Ok(out)
}

fn statement(toks: &[Token]) -> Result<Option<Statement>, Diagnostic> {
    let first = &toks[0];
    let span = first.span.to(end_of(toks));
    let Tok::Word(keyword) = &first.tok else {
        return Err(
            unexpected(first, "a keyword such as `integrator`, `pot` or `record`").with_hint(SHAPE),
        );
    };
    let mut c = Cursor { toks, pos: 1 };
    let stmt = match keyword.as_str() {
        "title" => {
            let t = c
                .next()
                .ok_or_else(|| c.missing("the title in double quotes"))?;
            let Tok::Text(text) = &t.tok else {
                return Err(unexpected(t, "the title in double quotes"));
            };
            Statement::Title {
                text: Spanned::new(text.clone(), t.span),
                span,
            }
        }
        "machine" => {
            const WANT: &str = "a machine name such as `pace231r` or a profile file in quotes";
            let t = c.next().ok_or_else(|| c.missing(WANT))?;
            let (name, file) = match &t.tok {
                Tok::Word(name) => (name, false),
                Tok::Text(path) => (path, true),
                _ => return Err(unexpected(t, WANT)),
            };
            Statement::Machine {
                name: Spanned::new(name.clone(), t.span),
                file,
                span,
            }
        }
        "run" => {
            let mut args = Vec::new();
            while c.peek().is_some() {
                args.push(keyed_arg(&mut c)?);
            }
            Statement::Run { args, span }
        }
        k if DIRECTIVES.contains(&k) => {
            let mut args = Vec::new();
            while let Some(t) = c.peek() {
                if matches!(t.tok, Tok::Word(_))
                    && matches!(c.peek2(), Some(Token { tok: Tok::Eq, .. }))
                {
                    args.push(keyed_arg(&mut c)?);
                } else {
                    let value = c.value()?;
                    args.push(Arg { key: None, value });
                }
            }
            Statement::Directive(Directive {
                keyword: Spanned::new(k.to_string(), first.span),
                args,
                span,
            })
        }
        _ => Statement::Element(element(&mut c, first, span)?),
    };
    if let Some(t) = c.peek() {
        return Err(unexpected(t, "the end of the line"));
    }
    Ok(Some(stmt))
}

fn keyed_arg(c: &mut Cursor) -> Result<Arg, Diagnostic> {
    let t = c.next().expect("caller checked");
    let Tok::Word(key) = &t.tok else {
        return Err(unexpected(t, "a setting `key=value`"));
    };
    match c.next() {
        Some(Token { tok: Tok::Eq, .. }) => {}
        Some(other) => return Err(unexpected(other, &format!("`=` after `{key}`"))),
        None => return Err(c.missing(&format!("`=` and a value after `{key}`"))),
    }
    Ok(Arg {
        key: Some(Spanned::new(key.clone(), t.span)),
        value: c.value()?,
    })
}

fn element(c: &mut Cursor, kind: &Token, span: Span) -> Result<ElementDecl, Diagnostic> {
    let Tok::Word(kind_name) = &kind.tok else {
        unreachable!("checked by caller")
    };
    let id_tok = c
        .next()
        .ok_or_else(|| c.missing(&format!("the ID of this {kind_name} (e.g. A06, Q15)")))?;
    let Tok::Word(id) = &id_tok.tok else {
        return Err(unexpected(
            id_tok,
            &format!("the ID of this {kind_name} (e.g. A06, Q15)"),
        ));
    };
    let mut decl = ElementDecl {
        kind: Spanned::new(kind_name.clone(), kind.span),
        id: Spanned::new(id.clone(), id_tok.span),
        label: None,
        args: Vec::new(),
        inputs: Vec::new(),
        span,
    };
    let mut after_arrow = false;
    while let Some(t) = c.peek() {
        match &t.tok {
            Tok::Text(s) => {
                if let Some(prev) = &decl.label {
                    return Err(Diagnostic::error(
                        Code::Syntax,
                        t.span,
                        "a second label on one line",
                    )
                    .with_label(prev.span, "the first label"));
                }
                decl.label = Some(Spanned::new(s.clone(), t.span));
                c.next();
            }
            Tok::Word(_) if matches!(c.peek2(), Some(Token { tok: Tok::Eq, .. })) => {
                decl.args.push(keyed_arg(c)?)
            }
            Tok::Arrow if !after_arrow => {
                after_arrow = true;
                c.next();
                if c.peek().is_none() {
                    return Err(c.missing("a source after `<-`"));
                }
            }
            Tok::Word(w) if after_arrow => {
                c.next();
                let mut input = Input {
                    source: Spanned::new(w.clone(), t.span),
                    gain: None,
                };
                if matches!(c.peek(), Some(Token { tok: Tok::Star, .. })) {
                    c.next();
                    let g = c
                        .next()
                        .ok_or_else(|| c.missing("an input gain after `*`"))?;
                    let Tok::Number(n) = g.tok else {
                        return Err(unexpected(g, "an input gain (a number) after `*`"));
                    };
                    input.gain = Some(Spanned::new(n, g.span));
                }
                decl.inputs.push(input);
            }
            Tok::Comma if after_arrow => {
                c.next();
            }
            Tok::Number(_) if after_arrow => {
                return Err(unexpected(t, "a source such as `A22` or `Q06*10`")
                    .with_hint("input gains follow the source: `Q06*10`"))
            }
            Tok::Number(_) | Tok::Word(_) | Tok::Open | Tok::Param(_) | Tok::Expr(_)
                if !after_arrow =>
            {
                let value = c.value()?;
                decl.args.push(Arg { key: None, value });
            }
            _ => {
                return Err(
                    unexpected(t, "a setting, a label or `<-` and the inputs").with_hint(SHAPE)
                )
            }
        }
    }
    Ok(decl)
}
