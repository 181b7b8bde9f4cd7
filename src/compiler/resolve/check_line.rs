//! `check` lines: expected static values, rates and channel peaks, keyed by resolved names.

use super::element::a;
use super::Resolver;
use super::CHECK_TOL;
use crate::code::Code;
use crate::compiler::graph::{Channel, Expect, Target};
use crate::diagnostic::Diagnostic;
use crate::elements::{Kind, Output};
use crate::parser::{Directive, ElementDecl, Value};
use crate::suggest::did_you_mean;

impl Resolver {
    /// One `check` line: `ID=V` (an element's output, volts), `ID.rate=V` (an integrator's
    /// input, V/s), `CHANNEL.peak=P` (a channel's expected peak |value|, its unit) and
    /// `tol=V` (volts, for the whole line; default [`CHECK_TOL`]).
    pub(super) fn check_line(
        &mut self,
        d: &Directive,
        decls: &[(&ElementDecl, Kind)],
        channels: &[Channel],
    ) -> Vec<Expect> {
        let mut tol = CHECK_TOL;
        for arg in &d.args {
            if let (Some(k), v) = (&arg.key, &arg.value) {
                if k.node == "tol" {
                    match v.node {
                        Value::Number(n) if n >= 0.0 => tol = n,
                        _ => self.errors.push(Diagnostic::error(
                            Code::BadValue,
                            v.span,
                            format!(
                                "`tol` must be a tolerance of 0 volts or more, not {}",
                                v.node.describe()
                            ),
                        )),
                    }
                }
            }
        }
        let element = |id: &str| -> Option<usize> {
            match self.names.get(id) {
                Some(&(Some(i), _)) => Some(i),
                _ => None,
            }
        };
        let mut out = Vec::new();
        let mut problems = Vec::new();
        for arg in &d.args {
            let Some(key) = &arg.key else {
                problems.push(
                    Diagnostic::error(
                        Code::Syntax,
                        arg.value.span,
                        "a `check` line takes `ID=volts`, `ID.rate=volts/s`, `CHANNEL.peak=value` and `tol=volts`",
                    )
                    .with_hint("e.g. `check A22=-50 A06.rate=0 tol=0.01`"),
                );
                continue;
            };
            if key.node == "tol" {
                continue;
            }
            let span = key.span.to(arg.value.span);
            let target = if let Some(i) = element(&key.node) {
                Some(Target::Output(i))
            } else {
                match key.node.rsplit_once('.') {
                    Some((id, "rate")) => match element(id) {
                        Some(i) if decls[i].1.spec().output == Output::State => {
                            Some(Target::Rate(i))
                        }
                        Some(i) => {
                            problems.push(Diagnostic::error(
                                Code::BadValue,
                                key.span,
                                format!(
                                    "`{id}` is {}: `.rate` is the input of an integrator (the derivative of its output)",
                                    a(decls[i].1.spec().keyword)
                                ),
                            ).with_hint(format!("check its output instead: `{id}=...`")));
                            continue;
                        }
                        None => None,
                    },
                    Some((name, "peak")) => channels
                        .iter()
                        .position(|c| c.name == name)
                        .map(Target::Peak),
                    _ => None,
                }
            };
            if let Some(&(None, occupied)) = self.names.get(key.node.as_str()) {
                problems.push(
                    Diagnostic::error(
                        Code::UnknownName,
                        key.span,
                        format!("`{}` is the internal amplifier of a network: a `check` line cannot name it", key.node),
                    )
                    .with_label(occupied, "occupied here")
                    .with_hint("the report shows its static value; check the network's own output instead"),
                );
                continue;
            }
            let Some(target) = target else {
                let mut known: Vec<String> = self
                    .names
                    .iter()
                    .filter(|(_, v)| v.0.is_some())
                    .map(|(k, _)| k.clone())
                    .collect();
                known.extend(
                    decls
                        .iter()
                        .filter(|(_, k)| k.spec().output == Output::State)
                        .map(|(e, _)| format!("{}.rate", e.id.node)),
                );
                known.extend(channels.iter().map(|c| format!("{}.peak", c.name)));
                let hint = did_you_mean(&key.node, known.iter().map(String::as_str)).unwrap_or_else(|| {
                    "check keys are an element ID (its output in volts), `ID.rate` (an integrator's input) or `CHANNEL.peak`".into()
                });
                problems.push(
                    Diagnostic::error(
                        Code::UnknownName,
                        key.span,
                        format!("`check`: unknown name `{}`", key.node),
                    )
                    .with_hint(hint),
                );
                continue;
            };
            if let Some(&prev) = self.check_keys.get(&key.node) {
                problems.push(
                    Diagnostic::error(
                        Code::Duplicate,
                        key.span,
                        format!("`{}` is checked twice", key.node),
                    )
                    .with_label(prev, "first checked here")
                    .with_hint("one expected value per check; remove one"),
                );
                continue;
            }
            self.check_keys.insert(key.node.clone(), key.span);
            match arg.value.node {
                Value::Number(value) if matches!(target, Target::Peak(_)) && value < 0.0 => {
                    problems.push(Diagnostic::error(
                        Code::BadValue,
                        arg.value.span,
                        format!("`{}` = {value}: a peak is a magnitude, 0 or more", key.node),
                    ))
                }
                Value::Number(value) => out.push(Expect {
                    target,
                    value,
                    tol,
                    span,
                }),
                ref v => problems.push(Diagnostic::error(
                    Code::BadValue,
                    arg.value.span,
                    format!("`{}` must be a number, not {}", key.node, v.describe()),
                )),
            }
        }
        self.errors.extend(problems);
        out
    }
}
