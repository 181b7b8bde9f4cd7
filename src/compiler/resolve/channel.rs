//! `record` lines: a recorder channel, its source, scale and unit.

use super::Resolver;
use super::RESERVED_COLUMNS;
use crate::code::Code;
use crate::compiler::graph::Channel;
use crate::diagnostic::Diagnostic;
use crate::parser::{ElementDecl, Value};
use crate::suggest::did_you_mean;

impl Resolver {
    pub(super) fn channel(&mut self, decl: &ElementDecl) -> Option<Channel> {
        let errors_before = self.fatal();
        if RESERVED_COLUMNS.contains(&decl.id.node.as_str()) {
            self.errors.push(
                Diagnostic::error(
                    Code::BadId,
                    decl.id.span,
                    format!(
                        "a recorder channel cannot be named `{}`: the CSV has a column of that name",
                        decl.id.node
                    ),
                )
                .with_hint(format!(
                    "the CSV's own columns are {}; pick another name",
                    RESERVED_COLUMNS.join(", ")
                )),
            );
        }
        let mut scale = 1.0;
        let mut unit = "V".to_string();
        for arg in &decl.args {
            let Some(key) = &arg.key else {
                self.errors.push(Diagnostic::error(
                    Code::Syntax,
                    arg.value.span,
                    "a recorder channel takes `scale=` and `unit=`, not a bare value",
                ));
                continue;
            };
            match (key.node.as_str(), &arg.value.node) {
                ("scale", Value::Number(n)) if *n != 0.0 => scale = *n,
                ("scale", v) => self.errors.push(Diagnostic::error(
                    Code::BadValue,
                    arg.value.span,
                    format!(
                        "`scale` must be a non-zero number of units per volt, not {}",
                        v.describe()
                    ),
                )),
                ("unit", Value::Word(u) | Value::Text(u)) => unit = u.clone(),
                ("unit", v) => self.errors.push(Diagnostic::error(
                    Code::BadValue,
                    arg.value.span,
                    format!(
                        "`unit` must be a unit name such as `g` or `in/s`, not {}",
                        v.describe()
                    ),
                )),
                (k, _) => self.errors.push(
                    Diagnostic::error(
                        Code::UnknownSetting,
                        key.span,
                        format!("a recorder channel has no setting `{k}`"),
                    )
                    .with_hint(
                        did_you_mean(k, ["scale", "unit"])
                            .unwrap_or_else(|| "a recorder channel takes: scale, unit".into()),
                    ),
                ),
            }
        }
        let source = match decl.inputs.as_slice() {
            [one] if one.gain.is_none() => {
                let before = self.errors.len();
                let s = self.signal(&one.source);
                // An unknown source drops the channel; `check` reports it and goes on.
                if self.errors.len() > before {
                    self.recover();
                }
                s
            }
            [] => {
                self.errors.push(
                    Diagnostic::error(
                        Code::MissingInput,
                        decl.id.span,
                        format!("recorder channel `{}` has no source", decl.id.node),
                    )
                    .with_hint(format!(
                        "e.g. `record {} <- A22 scale=0.01 unit=g`",
                        decl.id.node
                    )),
                );
                None
            }
            [one] => {
                self.errors.push(
                    Diagnostic::error(
                        Code::BadGain,
                        one.span(),
                        "a recorder channel has no input gain",
                    )
                    .with_hint("express the conversion to physical units with `scale=`"),
                );
                None
            }
            [_, second, ..] => {
                self.errors.push(Diagnostic::error(
                    Code::TooManyInputs,
                    second
                        .span()
                        .to(decl.inputs.last().expect("non-empty").span()),
                    "a recorder channel records one signal",
                ));
                None
            }
        };
        if self.fatal() > errors_before {
            return None;
        }
        Some(Channel {
            name: decl.id.node.clone(),
            label: decl.label.as_ref().map(|l| l.node.clone()),
            source: source?,
            scale,
            unit,
            span: decl.span,
        })
    }
}
