//! Subcircuit definitions: collected by name, each checked once (ports, parameters, locals).

use super::Expander;
use super::{aux_args, is_reference, Info};
use crate::code::Code;
use crate::diagnostic::Diagnostic;
use crate::elements::{IdForm, Kind};
use crate::parser::{Definition, Value, RECORD};
use crate::span::{Span, Spanned};
use crate::suggest::did_you_mean;
use std::collections::{HashMap, HashSet};

impl Expander<'_> {
    /// Registers the definitions (names unique, not an element kind), then checks each.
    pub(super) fn collect(&mut self, defs: Vec<Definition>) {
        for def in defs {
            let name = &def.name;
            if Kind::from_keyword(&name.node).is_some() || name.node == RECORD {
                self.error(
                    Diagnostic::error(
                        Code::Duplicate,
                        name.span,
                        format!("`{}` is a built-in element kind", name.node),
                    )
                    .with_hint("name the subcircuit something else"),
                );
                continue;
            }
            if let Some(&prev) = self.by_name.get(&name.node) {
                let d = Diagnostic::error(
                    Code::Duplicate,
                    name.span,
                    format!("subcircuit `{}` is defined twice", name.node),
                )
                .with_label(self.defs[prev].name.span, "first defined here");
                self.error(d);
                continue;
            }
            self.by_name.insert(name.node.clone(), self.defs.len());
            self.defs.push(def);
        }
        for i in 0..self.defs.len() {
            let info = self.check(i);
            self.infos.push(info);
        }
    }

    /// Checks a definition once, whatever its instances: its names, its references and kinds.
    pub(super) fn check(&mut self, i: usize) -> Info {
        let def = self.defs[i].clone();
        let before = self.errors.len();
        let mut info = Info {
            locals: HashMap::new(),
            nested: HashMap::new(),
            valid: true,
        };
        // Parameters, ports and locals share one namespace.
        let mut declared: HashMap<String, Span> = HashMap::new();
        let mut declare = |x: &mut Self, name: &Spanned<String>| {
            if let Some(prev) = declared.get(&name.node) {
                x.error(
                    Diagnostic::error(
                        Code::Duplicate,
                        name.span,
                        format!(
                            "`{}` is declared twice in subcircuit `{}`",
                            name.node, def.name.node
                        ),
                    )
                    .with_label(*prev, "first declared here"),
                );
            } else {
                declared.insert(name.node.clone(), name.span);
            }
        };
        for p in &def.params {
            declare(self, &p.name);
            if let Some(
                v @ Spanned {
                    node: Value::Param(_),
                    ..
                },
            ) = &p.default
            {
                self.error(Diagnostic::error(
                    Code::BadValue,
                    v.span,
                    "a parameter's default is a value, not another parameter",
                ));
            }
        }
        for p in &def.ports {
            declare(self, p);
        }
        for decl in &def.body {
            declare(self, &decl.id);
            if let Some(&n) = self.by_name.get(&decl.kind.node) {
                info.nested.insert(decl.id.node.clone(), n);
                let params: Vec<&str> = self.defs[n]
                    .params
                    .iter()
                    .map(|p| p.name.node.as_str())
                    .collect();
                for a in &decl.args {
                    if let (Some(k), Value::Word(w)) = (&a.key, &a.value.node) {
                        if !params.contains(&k.node.as_str()) {
                            info.locals.insert(w.clone(), true);
                        }
                    }
                }
                continue;
            }
            match Kind::from_keyword(&decl.kind.node) {
                Some(kind) => {
                    info.locals
                        .insert(decl.id.node.clone(), kind.spec().id != IdForm::Free);
                    for i in aux_args(decl) {
                        let v = &decl.args[i].value;
                        if let Value::Word(w) = &v.node {
                            declare(self, &Spanned::new(w.clone(), v.span));
                            info.locals.insert(w.clone(), true);
                        }
                    }
                }
                None => self.unknown_kind(&decl.kind),
            }
        }
        let ports: HashSet<&str> = def.ports.iter().map(|p| p.node.as_str()).collect();
        let params: HashSet<&str> = def.params.iter().map(|p| p.name.node.as_str()).collect();
        let known = |name: &str| -> bool {
            if is_reference(name) || ports.contains(name) || info.locals.contains_key(name) {
                return true;
            }
            if info.nested.contains_key(name) {
                return true;
            }
            match name.split_once('.') {
                Some((inst, out)) => info
                    .nested
                    .get(inst)
                    .is_some_and(|&n| self.defs[n].outputs.iter().any(|o| o.node == out)),
                None => false,
            }
        };
        let mut unknown: Vec<Spanned<String>> = Vec::new();
        let mut bad_params: Vec<Spanned<String>> = Vec::new();
        for decl in &def.body {
            for input in &decl.inputs {
                if !known(&input.source.node) {
                    unknown.push(input.source.clone());
                }
            }
            for a in &decl.args {
                if let Value::Param(p) = &a.value.node {
                    if !params.contains(p.as_str()) {
                        bad_params.push(Spanned::new(p.clone(), a.value.span));
                    }
                }
            }
        }
        let bad_outputs: Vec<Spanned<String>> = def
            .outputs
            .iter()
            .filter(|o| !info.locals.contains_key(&o.node) || self.is_aux(&def, &o.node))
            .cloned()
            .collect();
        let candidates: Vec<String> = ports
            .iter()
            .map(|s| s.to_string())
            .chain(info.locals.keys().cloned())
            .chain(info.nested.keys().cloned())
            .collect();
        for name in unknown {
            let rule =
                "a subcircuit's lines refer only to its own elements, its ports and +REF / -REF";
            let hint = match did_you_mean(&name.node, candidates.iter().map(String::as_str)) {
                Some(h) => format!("{h} ({rule})"),
                None => rule.to_string(),
            };
            self.error(
                Diagnostic::error(
                    Code::UnknownName,
                    name.span,
                    format!(
                        "unknown name `{}` in subcircuit `{}`",
                        name.node, def.name.node
                    ),
                )
                .with_hint(hint),
            );
        }
        for p in bad_params {
            let hint = did_you_mean(&p.node, params.iter().copied()).unwrap_or_else(|| {
                format!(
                    "declare it in the header: `subcircuit {} {} ...`",
                    def.name.node, p.node
                )
            });
            self.error(
                Diagnostic::error(
                    Code::UnknownName,
                    p.span,
                    format!(
                        "subcircuit `{}` has no parameter `{}`",
                        def.name.node, p.node
                    ),
                )
                .with_hint(hint),
            );
        }
        for (k, o) in def.outputs.iter().enumerate() {
            if let Some(prev) = def.outputs[..k].iter().find(|p| p.node == o.node) {
                self.error(
                    Diagnostic::error(
                        Code::Duplicate,
                        o.span,
                        format!(
                            "output `{}` of subcircuit `{}` is listed twice",
                            o.node, def.name.node
                        ),
                    )
                    .with_label(prev.span, "first listed here")
                    .with_hint("list each output once; an instance names them by position"),
                );
            }
        }
        for o in bad_outputs {
            let elements: Vec<&str> = def.body.iter().map(|d| d.id.node.as_str()).collect();
            let hint = did_you_mean(&o.node, elements.iter().copied())
                .unwrap_or_else(|| "an output is the ID of an element of the body".into());
            self.error(
                Diagnostic::error(
                    Code::UnknownName,
                    o.span,
                    format!(
                        "output `{}` is not an element of subcircuit `{}`",
                        o.node, def.name.node
                    ),
                )
                .with_hint(hint),
            );
        }
        info.valid = self.errors.len() == before;
        info
    }

    /// Whether `name` is only occupied through `aux=` in `def` (it has no output to offer).
    pub(super) fn is_aux(&self, def: &Definition, name: &str) -> bool {
        let declared = def.body.iter().any(|d| d.id.node == name);
        let mapped_by_nested = def.body.iter().any(|d| {
            self.by_name.contains_key(&d.kind.node)
                && d.args
                    .iter()
                    .any(|a| a.value.node == Value::Word(name.to_string()) && a.key.is_some())
        });
        !declared && !mapped_by_nested
    }
}
