//! Subcircuit expansion: the AST with `subcircuit` definitions and their instances → the AST
//! of plain element lines the resolver reads. Nothing after this stage knows subcircuits.
//!
//! Each instance gets its own file id in the [`SourceMap`]: its text is the definition's file
//! and its origin the instance line, so an error in an expanded line points at the definition
//! body and (through [`locate`]) at every instance around it.
//!
//! Names: an instance maps each local amplifier and pot (any element whose ID is a panel
//! number, every `aux=` amplifier, and every local a nested instance maps to) to a panel name,
//! `A1=A30`; other locals (sources) may be mapped and are otherwise named `INSTANCE.LOCAL`. The
//! instance name used as a source is its first output; `INSTANCE.OUT` names any output.

mod definition;
mod instance;

use crate::code::Code;
use crate::diagnostic::Diagnostic;
use crate::elements::{Kind, ParamType, SPECS};
use crate::parser::{Definition, ElementDecl, Patch, Statement, Value, RECORD};
use crate::source::SourceMap;
use crate::span::{Span, Spanned};
use crate::suggest::did_you_mean;
use std::collections::HashMap;

/// Instances inside instances, at most this deep (a definition cannot contain itself).
pub const MAX_DEPTH: usize = 16;

/// Element lines expansion may produce: nesting multiplies, so a few lines could otherwise
/// ask for billions.
pub const MAX_EXPANDED: usize = 1_000_000;

/// What expansion knows of a definition beyond its text.
struct Info {
    /// Local name → whether an instance must map it to a panel name.
    locals: HashMap<String, bool>,
    /// Local instance name → index of its definition.
    nested: HashMap<String, usize>,
    valid: bool,
}

/// One instance's names and parameter values, in global terms.
struct Prepared {
    names: HashMap<String, Spanned<String>>,
    params: HashMap<String, Spanned<Value>>,
    /// The global names of the definition's outputs, in order.
    outputs: Vec<Spanned<String>>,
}

/// The names a level of lines sees: the top level, or one instance's body.
struct Scope<'a> {
    /// `None` at the top level, where names are global already.
    instance: Option<&'a Prepared>,
    prefix: String,
    ports: HashMap<String, Spanned<String>>,
    /// Instances at this level: local name → definition and global outputs.
    instances: HashMap<String, (usize, Vec<Spanned<String>>)>,
}

struct Expander<'a> {
    sources: &'a mut SourceMap,
    defs: Vec<Definition>,
    infos: Vec<Info>,
    by_name: HashMap<String, usize>,
    errors: Vec<Diagnostic>,
    /// Whether an instance failed, so names it would have declared are missing downstream.
    failed: bool,
    produced: usize,
    out: Vec<Statement>,
}

/// Expands every instance of `patch`. Returns the plain patch, the diagnostics, and whether
/// they leave names undeclared (then resolving would only add noise).
pub fn expand(patch: Patch, sources: &mut SourceMap) -> (Patch, Vec<Diagnostic>, bool) {
    if patch.definitions.is_empty() && !uses_params(&patch) {
        return (patch, Vec::new(), false);
    }
    let mut x = Expander {
        sources,
        defs: Vec::new(),
        infos: Vec::new(),
        by_name: HashMap::new(),
        errors: Vec::new(),
        failed: false,
        produced: 0,
        out: Vec::new(),
    };
    x.collect(patch.definitions);
    x.top(patch.statements);
    let statements = std::mem::take(&mut x.out);
    let blocking = x.failed;
    (
        Patch {
            statements,
            definitions: Vec::new(),
        },
        x.errors,
        blocking,
    )
}

fn uses_params(patch: &Patch) -> bool {
    patch.statements.iter().any(|s| match s {
        Statement::Element(e) => e
            .args
            .iter()
            .any(|a| matches!(a.value.node, Value::Param(_))),
        _ => false,
    })
}

/// Adds to every diagnostic located in an instance a label at each instance line around it,
/// innermost first. (Each instance's errors are its own: two instances with the same bad
/// value are two errors, told apart by these labels.)
pub fn locate(sources: &SourceMap, diagnostics: &mut [Diagnostic]) {
    for d in diagnostics {
        for o in sources.origins(d.span.file) {
            d.labels.push((
                o.at,
                format!(
                    "in instance `{}` of `{}`, instantiated here",
                    o.instance, o.subcircuit
                ),
            ));
        }
        // A value that was `$p` in the body: where the instance (or an enclosing one, or the
        // default) gave it.
        let mut at = d.span;
        while let Some(name) = text_at(sources, at).strip_prefix('$') {
            let Some(&(_, given)) = sources
                .origin(at.file)
                .and_then(|o| o.params.iter().find(|(k, _)| k == name))
            else {
                break;
            };
            d.labels.push((given, format!("`{name}` is given here")));
            at = given;
        }
    }
}

fn text_at(sources: &SourceMap, span: Span) -> &str {
    sources.text(span.file).get(span.range()).unwrap_or("")
}

fn is_reference(name: &str) -> bool {
    matches!(name, "+REF" | "-REF")
}

/// The arguments of an element line that name an amplifier it occupies (`aux=A2`).
fn aux_args(decl: &ElementDecl) -> Vec<usize> {
    let Some(kind) = Kind::from_keyword(&decl.kind.node) else {
        return Vec::new();
    };
    let spec = kind.spec();
    (0..decl.args.len())
        .filter(|&i| {
            decl.args[i].key.as_ref().is_some_and(|k| {
                spec.params
                    .iter()
                    .any(|p| p.name == k.node && matches!(p.ty, ParamType::Amplifier))
            })
        })
        .collect()
}

impl Expander<'_> {
    fn error(&mut self, d: Diagnostic) {
        self.errors.push(d);
    }

    fn kinds(&self) -> Vec<&str> {
        let mut k: Vec<&str> = SPECS.iter().map(|s| s.keyword).collect();
        k.push(RECORD);
        k.extend(self.defs.iter().map(|d| d.name.node.as_str()));
        k
    }

    fn unknown_kind(&mut self, kind: &Spanned<String>) {
        let kinds = self.kinds();
        let hint = did_you_mean(&kind.node, kinds.iter().copied())
            .unwrap_or_else(|| format!("element kinds and subcircuits: {}", kinds.join(", ")));
        self.error(
            Diagnostic::error(
                Code::UnknownKind,
                kind.span,
                format!("unknown element kind or subcircuit `{}`", kind.node),
            )
            .with_hint(hint),
        );
    }

    /// The top level: plain lines pass through (sources naming instances rewritten), instances
    /// expand.
    fn top(&mut self, statements: Vec<Statement>) {
        let mut scope = Scope {
            instance: None,
            prefix: String::new(),
            ports: HashMap::new(),
            instances: HashMap::new(),
        };
        // Every top-level ID: where it is declared, and whether by an instance.
        let mut ids: HashMap<String, Vec<(usize, Span)>> = HashMap::new();
        let mut lines = Vec::new();
        for stmt in statements {
            let Statement::Element(mut decl) = stmt else {
                self.out.push(stmt);
                continue;
            };
            let is_instance = self.by_name.contains_key(&decl.kind.node);
            if !is_instance
                && decl.kind.node != RECORD
                && Kind::from_keyword(&decl.kind.node).is_none()
                && !self.defs.is_empty()
            {
                self.unknown_kind(&decl.kind);
                continue;
            }
            self.substitute(&mut decl, None);
            if decl.kind.node != RECORD {
                ids.entry(decl.id.node.clone())
                    .or_default()
                    .push((lines.len(), decl.id.span));
            }
            lines.push((decl, is_instance));
        }
        // First the instances' outputs, so any line may name any instance.
        let mut prepared: Vec<Option<Prepared>> = Vec::with_capacity(lines.len());
        for (k, (decl, is_instance)) in lines.iter().enumerate() {
            if !is_instance {
                prepared.push(None);
                continue;
            }
            let n = self.by_name[&decl.kind.node];
            // An instance name is the name of its first output: it collides with any element
            // of that ID and with an earlier instance (the resolver sees neither clash).
            let clash = ids[&decl.id.node]
                .iter()
                .find(|&&(j, _)| j != k && (j < k || !lines[j].1));
            if let Some(&(_, first)) = clash {
                self.error(
                    Diagnostic::error(
                        Code::Duplicate,
                        decl.id.span,
                        format!("`{}` is declared twice", decl.id.node),
                    )
                    .with_label(first, "the other declaration"),
                );
                prepared.push(None);
                self.failed = true;
                continue;
            }
            let p = self.prepare(decl, n);
            if let Some(p) = &p {
                scope
                    .instances
                    .insert(decl.id.node.clone(), (n, p.outputs.clone()));
            } else {
                self.failed = true;
            }
            prepared.push(p);
        }
        for ((mut decl, is_instance), p) in lines.into_iter().zip(prepared) {
            for input in &mut decl.inputs {
                input.source = self.resolve(&scope, &input.source);
            }
            if !is_instance {
                self.out.push(Statement::Element(decl));
            } else if let Some(p) = p {
                let n = self.by_name[&decl.kind.node];
                self.instantiate(&decl, n, &p, &mut vec![n]);
            }
        }
    }
}
