//! The patch as written: names are still strings, every node carries its span.

pub use super::expr::Expr;
use crate::span::{Span, Spanned};

#[derive(Clone, Debug, Default, PartialEq)]
/// One parsed file: its statements in order, and its subcircuit definitions.
pub struct Patch {
    /// Every line but the definitions', in file order.
    pub statements: Vec<Statement>,
    /// The file's `subcircuit ... end` blocks; expansion consumes them before resolving.
    pub definitions: Vec<Definition>,
}

/// A subcircuit definition:
/// `subcircuit NAME [PARAM[=DEFAULT]]... [<- PORT, ...] -> OUT, ...`, body lines, `end`.
#[derive(Clone, Debug, PartialEq)]
pub struct Definition {
    /// The subcircuit's name.
    pub name: Spanned<String>,
    /// Its parameters, in order.
    pub params: Vec<ParamDecl>,
    /// Input ports: local signal names, wired in order to the instance's inputs.
    pub ports: Vec<Spanned<String>>,
    /// Outputs: local element IDs; the instance's name stands for the first.
    pub outputs: Vec<Spanned<String>>,
    /// Ordinary element lines (and instances of other subcircuits) over local names.
    pub body: Vec<ElementDecl>,
    /// The header line.
    pub span: Span,
}

/// A parameter of a subcircuit: `k`, or `k=0.5` with a default.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamDecl {
    /// The parameter's name (without `$`).
    pub name: Spanned<String>,
    /// Its default, if it has one.
    pub default: Option<Spanned<Value>>,
}

#[derive(Clone, Debug, PartialEq)]
/// One line of a patch.
pub enum Statement {
    /// `title "text"`
    Title {
        /// The title.
        text: Spanned<String>,
        /// The whole line.
        span: Span,
    },
    /// `machine pace231r`, or `machine "profiles/m.toml"` (`file`: a profile file's path).
    Machine {
        /// The machine's name, or the profile file's path.
        name: Spanned<String>,
        /// Whether `name` is a profile file's path (it was quoted).
        file: bool,
        /// The whole line.
        span: Span,
    },
    /// `run time=6 dt=1e-4 ...`
    Run {
        /// Its settings, in order.
        args: Vec<Arg>,
        /// The whole line.
        span: Span,
    },
    /// A directive of [`DIRECTIVES`]: its keyword and its arguments (keyed or bare), in order.
    Directive(Directive),
    /// `kind ID ["label"] [value] [key=value]... [<- source[*gain]...]`;
    /// recorder channels (`record NAME <- SOURCE ...`) have this shape too.
    Element(ElementDecl),
}

/// The keywords of lines that configure the patch rather than declare an element.
pub const DIRECTIVES: &[&str] = &["modes", "repop", "include", "check", "param"];

/// The keyword of parameter lines, `param NAME = EXPR ["meaning, unit"]`.
pub const PARAM: &str = "param";

/// The keyword of recorder channel lines, which have an element line's shape.
pub const RECORD: &str = "record";

/// `modes ic=0.1 op=6 hold=1`, `include "lib/filters.patch"`, ...
#[derive(Clone, Debug, PartialEq)]
pub struct Directive {
    /// The directive's keyword.
    pub keyword: Spanned<String>,
    /// Its arguments, in order.
    pub args: Vec<Arg>,
    /// The whole line.
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
/// An element line (or a recorder channel, or a subcircuit instance), names still strings.
pub struct ElementDecl {
    /// The element kind (`integrator`, `pot`, `record`, or a subcircuit's name).
    pub kind: Spanned<String>,
    /// The element's ID (`A06`).
    pub id: Spanned<String>,
    /// Its label, if the line has one.
    pub label: Option<Spanned<String>>,
    /// Its settings, keyed and bare, in order.
    pub args: Vec<Arg>,
    /// Its input cords, in order.
    pub inputs: Vec<Input>,
    /// The whole line.
    pub span: Span,
}

/// `key=value`, or a bare value (`pot Q15 0.0231`) when `key` is `None`.
#[derive(Clone, Debug, PartialEq)]
pub struct Arg {
    /// The key, or `None` for a bare value.
    pub key: Option<Spanned<String>>,
    /// The value.
    pub value: Spanned<Value>,
}

#[derive(Clone, Debug, PartialEq)]
/// A setting's value as written.
pub enum Value {
    /// A number (`0.0231`, `1e-4`).
    Number(f64),
    /// A bare word (`rk4`, `A21`, `in/s`).
    Word(String),
    /// Quoted text.
    Text(String),
    /// `[-100, -50, 0, 50, 100]`: numbers, each with its span.
    List(Vec<Spanned<f64>>),
    /// `$k`: a subcircuit parameter, replaced by its value when the subcircuit is expanded.
    Param(String),
    /// An arithmetic expression (`0.5*K_M`); `compiler::params` turns it into a `Number`.
    Expr(Expr),
    /// A list with an expression in it; `compiler::params` turns it into a `List`.
    Exprs(Vec<Expr>),
}

/// One patch cord into an element: `A22` or `Q06*10`.
#[derive(Clone, Debug, PartialEq)]
pub struct Input {
    /// The signal the cord comes from (`A22`, `Q06`, `-REF`).
    pub source: Spanned<String>,
    /// The input's gain, if written (`*10`).
    pub gain: Option<Spanned<f64>>,
}

impl Input {
    /// The span of the whole cord, source and gain.
    pub fn span(&self) -> Span {
        match &self.gain {
            Some(g) => self.source.span.to(g.span),
            None => self.source.span,
        }
    }
}

impl Value {
    /// The value in words, for messages (`the number 0.5`).
    pub fn describe(&self) -> String {
        match self {
            Value::Number(n) => format!("the number {n}"),
            Value::Word(w) => format!("`{w}`"),
            Value::Text(t) => format!("the text \"{t}\""),
            Value::List(l) => format!("a list of {} numbers", l.len()),
            Value::Param(p) => format!("the parameter `${p}`"),
            Value::Expr(_) => "an expression".into(),
            Value::Exprs(l) => format!("a list of {} numbers", l.len()),
        }
    }
}

/// Moves every span of a parsed file into file `file` (the parser numbers them as file 0).
pub trait Refile {
    /// Moves the spans into file `file`.
    fn refile(&mut self, file: crate::span::FileId);
}

impl Refile for Span {
    fn refile(&mut self, file: crate::span::FileId) {
        self.file = file;
    }
}

impl<T: Refile> Refile for Vec<T> {
    fn refile(&mut self, file: crate::span::FileId) {
        self.iter_mut().for_each(|x| x.refile(file));
    }
}

impl<T: Refile> Refile for Option<T> {
    fn refile(&mut self, file: crate::span::FileId) {
        if let Some(x) = self {
            x.refile(file);
        }
    }
}

impl<T> Refile for Spanned<T> {
    fn refile(&mut self, file: crate::span::FileId) {
        self.span.file = file;
    }
}

impl Refile for Arg {
    fn refile(&mut self, file: crate::span::FileId) {
        self.key.refile(file);
        self.value.refile(file);
        match &mut self.value.node {
            Value::List(items) => items.refile(file),
            Value::Expr(e) => e.refile(file),
            Value::Exprs(items) => items.iter_mut().for_each(|e| e.refile(file)),
            _ => {}
        }
    }
}

impl Refile for Input {
    fn refile(&mut self, file: crate::span::FileId) {
        self.source.refile(file);
        self.gain.refile(file);
    }
}

impl Refile for ElementDecl {
    fn refile(&mut self, file: crate::span::FileId) {
        self.kind.refile(file);
        self.id.refile(file);
        self.label.refile(file);
        self.args.refile(file);
        self.inputs.refile(file);
        self.span.refile(file);
    }
}

impl Refile for ParamDecl {
    fn refile(&mut self, file: crate::span::FileId) {
        self.name.refile(file);
        self.default.refile(file);
    }
}

impl Refile for Definition {
    fn refile(&mut self, file: crate::span::FileId) {
        self.name.refile(file);
        self.params.refile(file);
        self.ports.refile(file);
        self.outputs.refile(file);
        self.body.refile(file);
        self.span.refile(file);
    }
}

impl Refile for Statement {
    fn refile(&mut self, file: crate::span::FileId) {
        match self {
            Statement::Title { text, span } => {
                text.refile(file);
                span.refile(file);
            }
            Statement::Machine { name, span, .. } => {
                name.refile(file);
                span.refile(file);
            }
            Statement::Run { args, span } => {
                args.refile(file);
                span.refile(file);
            }
            Statement::Directive(d) => {
                d.keyword.refile(file);
                d.args.refile(file);
                d.span.refile(file);
            }
            Statement::Element(e) => e.refile(file),
        }
    }
}

impl Refile for Patch {
    fn refile(&mut self, file: crate::span::FileId) {
        self.statements.refile(file);
        self.definitions.refile(file);
    }
}
