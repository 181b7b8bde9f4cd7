//! The breakpoint table of a `dfg` (diode function generator): `x=[...]`, `y=[...]`.

use super::Resolver;
use crate::code::Code;
use crate::diagnostic::Diagnostic;
use crate::parser::Value;
use crate::span::Spanned;

impl Resolver {
    pub(super) fn check_table(&mut self, given: &[Option<&Spanned<Value>>]) {
        let items = |i: usize| match given[i].map(|v| &v.node) {
            Some(Value::List(l)) => l.as_slice(),
            _ => &[],
        };
        let (xs, ys) = (items(0), items(1));
        let (Some(xv), Some(yv)) = (given[0], given[1]) else {
            return;
        };
        let reference = self.machine.reference;
        if xs.len() < 2 {
            self.errors.push(
                Diagnostic::error(
                    Code::BadTable,
                    xv.span,
                    format!("a dfg needs at least 2 breakpoints, not {}", xs.len()),
                )
                .with_hint("e.g. `x=[-100, 0, 100] y=[0, 10, 100]`"),
            );
            return;
        }
        if xs.len() != ys.len() {
            let at = ys.get(xs.len()).map_or(yv.span, |s| s.span);
            self.errors.push(
                Diagnostic::error(
                    Code::BadTable,
                    at,
                    format!("`y` has {} values but `x` has {}", ys.len(), xs.len()),
                )
                .with_label(xv.span, "the breakpoints")
                .with_hint("give one y per x"),
            );
        }
        let segments = xs.len() - 1;
        if segments > self.machine.dfg_segments {
            // Breakpoint k + 1 ends segment k: point at the first breakpoint past the allowance.
            let at = xs[(self.machine.dfg_segments + 1).min(xs.len() - 1)].span;
            let d = if self.machine.dfg_segments == 0 {
                Diagnostic::error(
                    Code::BadTable,
                    at,
                    format!("{} has no diode function generators", self.machine.name),
                )
            } else {
                Diagnostic::error(
                    Code::BadTable,
                    at,
                    format!(
                        "{} segments: the {} dfg has at most {}",
                        segments, self.machine.name, self.machine.dfg_segments
                    ),
                )
                .with_hint(format!(
                    "at most {} breakpoints",
                    self.machine.dfg_segments + 1
                ))
            };
            self.errors.push(d);
        }
        for w in xs.windows(2) {
            if w[1].node <= w[0].node {
                self.errors.push(
                    Diagnostic::error(
                        Code::BadTable,
                        w[1].span,
                        format!(
                            "x must increase strictly: {} follows {}",
                            w[1].node, w[0].node
                        ),
                    )
                    .with_label(w[0].span, "the previous breakpoint"),
                );
            }
        }
        for item in xs.iter().chain(ys) {
            if item.node.abs() > reference {
                self.errors.push(Diagnostic::error(
                    Code::BadTable,
                    item.span,
                    format!(
                        "breakpoint {} is beyond ±{reference} V (the machine reference)",
                        item.node
                    ),
                ));
            }
        }
    }
}
