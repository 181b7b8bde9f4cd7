//! Subcircuit instances: parameters prepared and checked, then the body copied with its names mapped.

use super::Expander;
use super::{aux_args, is_reference, Prepared, Scope, MAX_DEPTH, MAX_EXPANDED};
use crate::code::Code;
use crate::diagnostic::Diagnostic;
use crate::parser::{ElementDecl, Refile, Statement, Value};
use crate::source::Origin;
use crate::span::{Span, Spanned};
use crate::suggest::did_you_mean;
use std::collections::{HashMap, HashSet};

impl Expander<'_> {
    /// Replaces `$p` values by the instance's parameters (`None`: the top level, which has none).
    pub(super) fn substitute(&mut self, decl: &mut ElementDecl, params: Option<&Prepared>) {
        for a in &mut decl.args {
            let Value::Param(p) = &a.value.node else {
                continue;
            };
            match params.and_then(|pr| pr.params.get(p)) {
                Some(v) => a.value.node = v.node.clone(),
                None => {
                    let d = Diagnostic::error(
                        Code::UnknownName,
                        a.value.span,
                        format!("`${p}` has no value here"),
                    )
                    .with_hint("`$name` is a subcircuit parameter; it has a value only inside a `subcircuit` definition");
                    self.error(d);
                    a.value.node = Value::Number(f64::NAN);
                    self.failed = true;
                }
            }
        }
    }

    /// A source as seen from `scope`, in global terms.
    pub(super) fn resolve(&self, scope: &Scope, name: &Spanned<String>) -> Spanned<String> {
        let n = name.node.as_str();
        if is_reference(n) {
            return name.clone();
        }
        if let Some(p) = scope.ports.get(n) {
            return p.clone();
        }
        let output = |inst: &str, out: Option<&str>| -> Option<Spanned<String>> {
            let (def, outs) = scope.instances.get(inst)?;
            let k = match out {
                None => 0,
                Some(o) => self.defs[*def].outputs.iter().position(|x| x.node == o)?,
            };
            outs.get(k).map(|g| Spanned::new(g.node.clone(), name.span))
        };
        if let Some(s) = output(n, None) {
            return s;
        }
        if let Some(s) = n.split_once('.').and_then(|(i, o)| output(i, Some(o))) {
            return s;
        }
        // A local keeps the span of the cord in the body; its name is the global one.
        match scope.instance {
            Some(p) => Spanned::new(self.global(scope, p, n, name.span).node, name.span),
            None => name.clone(),
        }
    }

    /// The global name of local `local`: its mapping, or `PREFIX.LOCAL`.
    pub(super) fn global(
        &self,
        scope: &Scope,
        p: &Prepared,
        local: &str,
        span: Span,
    ) -> Spanned<String> {
        p.names
            .get(local)
            .cloned()
            .unwrap_or_else(|| Spanned::new(format!("{}.{local}", scope.prefix), span))
    }

    /// Checks an instance line (in global terms) against definition `n`: mappings, parameters.
    pub(super) fn prepare(&mut self, line: &ElementDecl, n: usize) -> Option<Prepared> {
        if !self.infos[n].valid {
            return None;
        }
        let def = &self.defs[n];
        let info = &self.infos[n];
        let mut errors = Vec::new();
        let mut names: HashMap<String, Spanned<String>> = HashMap::new();
        let mut params: HashMap<String, Spanned<Value>> = HashMap::new();
        let mut seen: HashMap<&str, Span> = HashMap::new();
        // Names an unknown key was probably meant as: not also reported missing.
        let mut meant: HashSet<&str> = HashSet::new();
        for a in &line.args {
            let Some(key) = &a.key else {
                errors.push(
                    Diagnostic::error(
                        Code::Syntax,
                        a.value.span,
                        format!("an instance of `{}` takes no bare value", def.name.node),
                    )
                    .with_hint("write panel numbers as `LOCAL=PANEL` (`A1=A30`) and parameters as `name=value`"),
                );
                continue;
            };
            if let Some(prev) = seen.insert(key.node.as_str(), key.span) {
                errors.push(
                    Diagnostic::error(
                        Code::Duplicate,
                        key.span,
                        format!("`{}` is set twice", key.node),
                    )
                    .with_label(prev, "first set here"),
                );
                continue;
            }
            if def.params.iter().any(|p| p.name.node == key.node) {
                params.insert(key.node.clone(), a.value.clone());
            } else if info.locals.contains_key(&key.node) {
                match &a.value.node {
                    Value::Word(w) => {
                        names.insert(key.node.clone(), Spanned::new(w.clone(), a.value.span));
                    }
                    other => errors.push(Diagnostic::error(
                        Code::BadValue,
                        a.value.span,
                        format!(
                            "`{}` must be mapped to a panel name such as `A30` or `Q30`, not {}",
                            key.node,
                            other.describe()
                        ),
                    )),
                }
            } else {
                let mut candidates: Vec<&str> =
                    def.params.iter().map(|p| p.name.node.as_str()).collect();
                let mut locals: Vec<&str> = info.locals.keys().map(String::as_str).collect();
                locals.sort_unstable();
                candidates.extend(locals);
                if let Some(c) = crate::suggest::closest(&key.node, candidates.iter().copied()) {
                    meant.insert(c);
                }
                let hint =
                    did_you_mean(&key.node, candidates.iter().copied()).unwrap_or_else(|| {
                        format!("`{}` takes: {}", def.name.node, candidates.join(", "))
                    });
                errors.push(
                    Diagnostic::error(
                        Code::UnknownSetting,
                        key.span,
                        format!(
                            "subcircuit `{}` has no parameter or element `{}`",
                            def.name.node, key.node
                        ),
                    )
                    .with_hint(hint),
                );
            }
        }
        let mut missing: Vec<&str> = info
            .locals
            .iter()
            .filter(|(k, &required)| {
                required && !seen.contains_key(k.as_str()) && !meant.contains(k.as_str())
            })
            .map(|(k, _)| k.as_str())
            .collect();
        missing.sort_unstable();
        if !missing.is_empty() {
            let example: Vec<String> = missing
                .iter()
                .map(|m| format!("{m}={}..", &m[..1]))
                .collect();
            errors.push(
                Diagnostic::error(
                    Code::MissingSetting,
                    line.id.span,
                    format!(
                        "instance `{}` of `{}` needs a panel number for {}",
                        line.id.node,
                        def.name.node,
                        missing.join(", ")
                    ),
                )
                .with_hint(format!(
                    "every amplifier and pot of a subcircuit gets its own panel number at each instance: add `{}`",
                    example.join(" ")
                )),
            );
        }
        for p in &def.params {
            if seen.contains_key(p.name.node.as_str()) || meant.contains(p.name.node.as_str()) {
                continue;
            }
            match &p.default {
                Some(v) => {
                    params.insert(p.name.node.clone(), v.clone());
                }
                None => errors.push(
                    Diagnostic::error(
                        Code::MissingSetting,
                        line.id.span,
                        format!(
                            "instance `{}` of `{}` needs parameter `{}`",
                            line.id.node, def.name.node, p.name.node
                        ),
                    )
                    .with_label(p.name.span, "declared here")
                    .with_hint(format!("add `{}=...` to the line", p.name.node)),
                ),
            }
        }
        if !errors.is_empty() {
            self.errors.extend(errors);
            return None;
        }
        let outputs = def
            .outputs
            .iter()
            .map(|o| {
                names.get(&o.node).cloned().unwrap_or_else(|| {
                    Spanned::new(format!("{}.{}", line.id.node, o.node), line.id.span)
                })
            })
            .collect();
        Some(Prepared {
            names,
            params,
            outputs,
        })
    }

    /// Expands one instance (its line in global terms, checked by `prepare`) into `self.out`.
    pub(super) fn instantiate(
        &mut self,
        line: &ElementDecl,
        n: usize,
        p: &Prepared,
        stack: &mut Vec<usize>,
    ) {
        let def = self.defs[n].clone();
        // Ports, in order.
        let mut ports = HashMap::new();
        let (want, got) = (def.ports.len(), line.inputs.len());
        if got < want {
            let missing: Vec<&str> = def.ports[got..].iter().map(|p| p.node.as_str()).collect();
            self.error(
                Diagnostic::error(
                    Code::MissingInput,
                    line.id.span,
                    format!(
                        "instance `{}` of `{}` has {got} input(s) but `{}` has {want} port(s): {} left open",
                        line.id.node,
                        def.name.node,
                        def.name.node,
                        missing.join(", ")
                    ),
                )
                .with_label(def.span, "the ports are declared here")
                .with_hint("patch one source per port after `<-`, in the order of the header"),
            );
            self.failed = true;
            return;
        }
        if got > want {
            self.error(
                Diagnostic::error(
                    Code::TooManyInputs,
                    line.inputs[want].span().to(line.inputs[got - 1].span()),
                    format!("`{}` has {want} port(s)", def.name.node),
                )
                .with_label(def.span, "the ports are declared here"),
            );
            self.failed = true;
            return;
        }
        for (port, input) in def.ports.iter().zip(&line.inputs) {
            if let Some(g) = &input.gain {
                self.error(
                    Diagnostic::error(Code::BadGain, g.span, "an instance's input has no gain")
                        .with_hint("a port carries a signal; put gains on the amplifier inputs inside the subcircuit"),
                );
                self.failed = true;
                return;
            }
            ports.insert(port.node.clone(), input.source.clone());
        }
        let file = self.sources.add_instance(
            def.span.file,
            Origin {
                at: line.span,
                instance: line.id.node.clone(),
                subcircuit: def.name.node.clone(),
                params: p.params.iter().map(|(k, v)| (k.clone(), v.span)).collect(),
            },
        );
        let mut scope = Scope {
            instance: Some(p),
            prefix: line.id.node.clone(),
            ports,
            instances: HashMap::new(),
        };
        let label_prefix = line
            .label
            .as_ref()
            .map_or(line.id.node.clone(), |l| l.node.clone());
        let mut body = def.body.clone();
        body.refile(file);
        // Nested instances first, so every line may name their outputs.
        let mut nested: Vec<Option<(ElementDecl, usize, Prepared)>> =
            Vec::with_capacity(body.len());
        for decl in &body {
            let Some(&m) = self.by_name.get(&decl.kind.node) else {
                nested.push(None);
                continue;
            };
            if stack.contains(&m) || stack.len() >= MAX_DEPTH {
                let why = if stack.contains(&m) {
                    format!("subcircuit `{}` contains itself", self.defs[m].name.node)
                } else {
                    format!("subcircuits are nested more than {MAX_DEPTH} deep")
                };
                self.error(
                    Diagnostic::error(Code::SubcircuitRecursion, decl.kind.span, why)
                        .with_hint("a subcircuit may use other subcircuits, but not itself, directly or through others"),
                );
                self.failed = true;
                nested.push(None);
                continue;
            }
            let mut inner = decl.clone();
            self.substitute(&mut inner, Some(p));
            let params: Vec<String> = self.defs[m]
                .params
                .iter()
                .map(|x| x.name.node.clone())
                .collect();
            for a in &mut inner.args {
                if let (Some(k), Value::Word(w)) = (&a.key, &a.value.node) {
                    if !params.contains(&k.node) {
                        a.value = self.global(&scope, p, w, a.value.span).map_value();
                    }
                }
            }
            inner.id = Spanned::new(format!("{}.{}", scope.prefix, decl.id.node), decl.id.span);
            match self.prepare(&inner, m) {
                Some(q) => {
                    scope
                        .instances
                        .insert(decl.id.node.clone(), (m, q.outputs.clone()));
                    nested.push(Some((inner, m, q)));
                }
                None => {
                    self.failed = true;
                    nested.push(None);
                }
            }
        }
        for (decl, inner) in body.into_iter().zip(nested) {
            if self.by_name.contains_key(&decl.kind.node) {
                let Some((mut inner, m, q)) = inner else {
                    continue;
                };
                for input in &mut inner.inputs {
                    input.source = self.resolve(&scope, &input.source);
                }
                stack.push(m);
                self.instantiate(&inner, m, &q, stack);
                stack.pop();
                continue;
            }
            let mut el = decl;
            self.substitute(&mut el, Some(p));
            el.id = self.global(&scope, p, &el.id.node, el.id.span);
            el.label = el
                .label
                .map(|l| Spanned::new(format!("{label_prefix}: {}", l.node), l.span));
            for i in aux_args(&el) {
                if let Value::Word(w) = &el.args[i].value.node {
                    let g = self.global(&scope, p, w, el.args[i].value.span);
                    el.args[i].value = g.map_value();
                }
            }
            for input in &mut el.inputs {
                input.source = self.resolve(&scope, &input.source);
            }
            self.produced += 1;
            if self.produced > MAX_EXPANDED {
                if self.produced == MAX_EXPANDED + 1 {
                    self.error(
                        Diagnostic::error(
                            Code::ExpansionLimit,
                            line.span,
                            format!("the subcircuits expand to more than {MAX_EXPANDED} elements"),
                        )
                        .with_hint("nested instances multiply; check for an instance inside a definition that is itself used many times"),
                    );
                }
                self.failed = true;
                return;
            }
            self.out.push(Statement::Element(el));
        }
    }
}

trait MapValue {
    fn map_value(self) -> Spanned<Value>;
}

impl MapValue for Spanned<String> {
    fn map_value(self) -> Spanned<Value> {
        Spanned::new(Value::Word(self.node), self.span)
    }
}
