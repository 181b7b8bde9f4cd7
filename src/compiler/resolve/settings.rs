//! The settings lines: `machine` (a built-in or a profile file), `run` and the mode schedule (`modes`, `repop`).

use super::Resolver;
use crate::code::Code;
use crate::compiler::graph::RunDefaults;
use crate::diagnostic::Diagnostic;
use crate::machine;
use crate::modes::Schedule;
use crate::parser::{Directive, Value};
use crate::solver::{Method, Overload};
use crate::span::Spanned;
use crate::suggest::did_you_mean;
use std::path::Path;

impl Resolver {
    /// The `machine` line: a built-in name, or a profile file (in quotes) read relative to
    /// the patch's directory.
    pub(super) fn select_machine(&mut self, name: &Spanned<String>, file: bool, base: &Path) {
        if file {
            match machine::load(&base.join(&name.node)) {
                Ok(m) => self.machine = m,
                Err(e) => self.errors.push(
                    Diagnostic::error(Code::BadProfile, name.span, format!("machine profile {e}"))
                        .with_hint("the profile file format is in docs/machines.md"),
                ),
            }
            return;
        }
        match machine::lookup(&name.node) {
            Some(m) => self.machine = m.clone(),
            None => {
                let names: Vec<&str> = machine::MACHINES.iter().map(|m| m.name.as_ref()).collect();
                let hint = if machine::is_file_name(&name.node) {
                    format!(
                        "a profile file is named in double quotes: machine \"{}\"",
                        name.node
                    )
                } else {
                    did_you_mean(&name.node, names.iter().copied())
                        .unwrap_or_else(|| format!("known machines: {}", names.join(", ")))
                };
                self.errors.push(
                    Diagnostic::error(
                        Code::UnknownMachine,
                        name.span,
                        format!("unknown machine `{}`", name.node),
                    )
                    .with_hint(hint),
                );
            }
        }
    }

    pub(super) fn run_settings(&mut self, args: &[crate::parser::Arg], run: &mut RunDefaults) {
        for arg in args {
            let key = arg.key.as_ref().expect("run arguments are keyed");
            match (key.node.as_str(), &arg.value.node) {
                ("method", Value::Word(w)) => match Method::from_name(w) {
                    Some(m) => run.method = m,
                    None => self.errors.push(
                        Diagnostic::error(
                            Code::BadValue,
                            arg.value.span,
                            format!("unknown method `{w}`"),
                        )
                        .with_hint("methods: rk4, heun, euler"),
                    ),
                },
                ("timescale", Value::Number(n)) if *n > 0.0 => run.timescale = *n,
                ("timescale", v) => self.errors.push(
                    Diagnostic::error(
                        Code::BadValue,
                        arg.value.span,
                        format!("`timescale` must be a positive number, not {}", v.describe()),
                    )
                    .with_hint("problem seconds per machine second: timescale=10 runs every integrator 10 times faster"),
                ),
                ("overload", Value::Word(w)) => match Overload::from_name(w) {
                    Some(o) => run.overload = o,
                    None => self.errors.push(
                        Diagnostic::error(
                            Code::BadValue,
                            arg.value.span,
                            format!("unknown overload policy `{w}`"),
                        )
                        .with_hint("overload policies: warn, clip, halt"),
                    ),
                },
                (k @ ("time" | "dt" | "interval"), Value::Number(n)) => {
                    if *n <= 0.0 {
                        self.errors.push(Diagnostic::error(
                            Code::BadValue,
                            arg.value.span,
                            format!("`{k}` must be a positive number of seconds, not {n}"),
                        ));
                    } else {
                        match k {
                            "time" => run.time = *n,
                            "dt" => run.dt = *n,
                            _ => run.interval = Some(*n),
                        }
                    }
                }
                ("time" | "dt" | "interval" | "method" | "overload", v) => {
                    self.errors.push(Diagnostic::error(
                        Code::BadValue,
                        arg.value.span,
                        format!("`{}` cannot be {}", key.node, v.describe()),
                    ))
                }
                (k, _) => {
                    let keys = ["time", "dt", "interval", "method", "timescale", "overload"];
                    self.errors.push(
                        Diagnostic::error(
                            Code::UnknownSetting,
                            key.span,
                            format!("unknown run setting `{k}`"),
                        )
                        .with_hint(
                            did_you_mean(k, keys)
                                .unwrap_or_else(|| format!("run settings: {}", keys.join(", "))),
                        ),
                    )
                }
            }
        }
        if let Some(i) = run.interval {
            if i < run.dt {
                run.interval = Some(run.dt);
            }
        }
    }

    /// A `modes` or `repop` line: keyed numbers in order, checked by [`Schedule`].
    pub(super) fn schedule(&mut self, d: &Directive) -> Option<Schedule> {
        let mut pairs = Vec::with_capacity(d.args.len());
        for arg in &d.args {
            match (&arg.key, &arg.value.node) {
                (Some(k), Value::Number(n)) => pairs.push((k.node.as_str(), *n)),
                (Some(k), v) => {
                    self.errors.push(Diagnostic::error(
                        Code::BadValue,
                        arg.value.span,
                        format!(
                            "`{}` must be a number of seconds, not {}",
                            k.node,
                            v.describe()
                        ),
                    ));
                    return None;
                }
                (None, _) => {
                    self.errors.push(
                        Diagnostic::error(
                            Code::Syntax,
                            arg.value.span,
                            format!("`{}` takes `name=value` settings only", d.keyword.node),
                        )
                        .with_hint(
                            "e.g. `modes ic=0.5 op=6 hold=1` or `repop op=0.02 ic=0.002 count=50`",
                        ),
                    );
                    return None;
                }
            }
        }
        let parsed = if d.keyword.node == "repop" {
            Schedule::repop(&pairs)
        } else {
            Schedule::sequence(&pairs)
        };
        match parsed {
            Ok(s) => Some(s),
            Err(e) => {
                let span = match e.arg {
                    Some(i) if e.code == Code::BadValue => d.args[i].value.span,
                    Some(i) => d.args[i].key.as_ref().map_or(d.span, |k| k.span),
                    None => d.span,
                };
                let mut diag = Diagnostic::error(e.code, span, e.message);
                if let Some(h) = e.hint {
                    diag = diag.with_hint(h);
                }
                self.errors.push(diag);
                None
            }
        }
    }
}
