//! One element line: its ID, its settings against the spec and the machine, its inputs.

use super::Resolver;
use crate::code::Code;
use crate::diagnostic::Diagnostic;
use crate::elements::{Data, Element, IdForm, Kind, ParamType, Range, Wire};
use crate::parser::{ElementDecl, Value};
use crate::span::{Span, Spanned};
use crate::suggest::did_you_mean;

/// `keyword` with its indefinite article: "a summer", "an integrator".
pub(super) fn a(keyword: &str) -> String {
    let vowel = keyword.starts_with(['a', 'e', 'i', 'o', 'u']);
    format!("{} {keyword}", if vowel { "an" } else { "a" })
}

/// Whether `id` has the form `form` asks for: `A` + digits, `P`/`Q` + digits, or a name.
pub(super) fn parse_id(id: &str, form: IdForm) -> bool {
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    match form {
        IdForm::Amplifier => id.strip_prefix('A').is_some_and(digits),
        IdForm::Pot => id.strip_prefix(['P', 'Q']).is_some_and(digits),
        IdForm::Free => !id.starts_with(['+', '-']),
    }
}

/// The argument given for each parameter of the spec, positional or keyed (no checks).
pub(super) fn params_of(decl: &ElementDecl, kind: Kind) -> Vec<Option<&Spanned<Value>>> {
    let spec = kind.spec();
    spec.params
        .iter()
        .map(|p| {
            decl.args.iter().rev().find_map(|a| match &a.key {
                Some(k) if k.node == p.name => Some(&a.value),
                None if spec.positional == Some(p.name) => Some(&a.value),
                _ => None,
            })
        })
        .collect()
}

impl Resolver {
    pub(super) fn element(&mut self, decl: &ElementDecl, kind: Kind) -> Option<Element> {
        let spec = kind.spec();
        let errors_before = self.fatal();
        // Unknown or repeated keys, and bare values where none is taken.
        let mut seen: Vec<&str> = Vec::new();
        for arg in &decl.args {
            match &arg.key {
                Some(k) => {
                    if !spec.params.iter().any(|p| p.name == k.node) {
                        let names: Vec<&str> = spec.params.iter().map(|p| p.name).collect();
                        let hint =
                            did_you_mean(&k.node, names.iter().copied()).unwrap_or_else(|| {
                                if names.is_empty() {
                                    format!("{} takes no settings", a(spec.keyword))
                                } else {
                                    format!("{} takes: {}", a(spec.keyword), names.join(", "))
                                }
                            });
                        self.errors.push(
                            Diagnostic::error(
                                Code::UnknownSetting,
                                k.span,
                                format!("{} has no setting `{}`", a(spec.keyword), k.node),
                            )
                            .with_hint(hint),
                        );
                    } else if seen.contains(&k.node.as_str()) {
                        self.errors.push(Diagnostic::error(
                            Code::Duplicate,
                            k.span,
                            format!("`{}` is set twice", k.node),
                        ));
                    } else {
                        seen.push(&k.node);
                    }
                }
                None if spec.positional.is_none() => self.errors.push(
                    Diagnostic::error(
                        Code::Syntax,
                        arg.value.span,
                        format!(
                            "{} takes no bare value; write it as `key=value`",
                            a(spec.keyword)
                        ),
                    )
                    .with_hint(format!(
                        "{} takes: {}",
                        a(spec.keyword),
                        spec.params
                            .iter()
                            .map(|p| p.name)
                            .collect::<Vec<_>>()
                            .join(", ")
                    )),
                ),
                None => {}
            }
        }
        let given = params_of(decl, kind);
        let mut params = Vec::with_capacity(spec.params.len());
        let mut aux = Vec::new();
        let mut data = Data::default();
        for (p, arg) in spec.params.iter().zip(given) {
            match (p.ty, arg) {
                (ParamType::Number { default, .. }, None) => match default {
                    Some(d) => params.push(d),
                    None => {
                        self.errors.push(
                            Diagnostic::error(
                                Code::MissingSetting,
                                decl.id.span,
                                format!(
                                    "{} `{}` needs `{}` ({})",
                                    spec.keyword, decl.id.node, p.name, p.doc
                                ),
                            )
                            .with_hint(match spec.positional {
                                Some(name) if name == p.name => format!(
                                    "e.g. `{} {} 0.5000 <- ...`",
                                    spec.keyword, decl.id.node
                                ),
                                _ => format!("add `{}=...` to the line", p.name),
                            }),
                        );
                        params.push(f64::NAN);
                    }
                },
                (ParamType::Number { range, .. }, Some(v)) => {
                    let mut n = self.number_in(&v.node, v.span, p.name, range);
                    if let (Kind::Pot, Some(x)) = (kind, n) {
                        n = Some(self.dial(decl, x, v.span));
                    }
                    params.push(n.unwrap_or(f64::NAN));
                }
                // A name is optional: without it the element is called by its ID.
                (ParamType::Name, None) => params.push(f64::NAN),
                (ParamType::Name, Some(v)) => {
                    match &v.node {
                        Value::Word(w) | Value::Text(w) if !w.trim().is_empty() => {
                            data.name = Some(w.trim().to_string())
                        }
                        other => self.errors.push(
                            Diagnostic::error(
                                Code::BadValue,
                                v.span,
                                format!("`{}` must be a name, not {}", p.name, other.describe()),
                            )
                            .with_hint(format!(
                                "e.g. `{}=k_c` or `{}=\"k_c\"` (what legends call the setting)",
                                p.name, p.name
                            )),
                        ),
                    }
                    params.push(f64::NAN);
                }
                (
                    ty @ (ParamType::Amplifier
                    | ParamType::Choice(_)
                    | ParamType::Table
                    | ParamType::Control),
                    None,
                ) => {
                    let hint = match ty {
                        ParamType::Amplifier => {
                            format!("add `{}=A..` naming a free amplifier", p.name)
                        }
                        _ => format!("add `{}=...` to the line", p.name),
                    };
                    self.errors.push(
                        Diagnostic::error(
                            Code::MissingSetting,
                            decl.id.span,
                            format!(
                                "{} `{}` needs `{}` ({})",
                                spec.keyword, decl.id.node, p.name, p.doc
                            ),
                        )
                        .with_hint(hint),
                    );
                    params.push(f64::NAN);
                }
                (ParamType::Amplifier, Some(v)) => {
                    match &v.node {
                        Value::Word(w) if parse_id(w, IdForm::Amplifier) => aux.push(w.clone()),
                        other => self.errors.push(Diagnostic::error(
                            Code::BadValue,
                            v.span,
                            format!(
                                "`{}` must name an amplifier such as `A21`, not {}",
                                p.name,
                                other.describe()
                            ),
                        )),
                    }
                    params.push(f64::NAN);
                }
                (ty @ (ParamType::Choice(_) | ParamType::Table | ParamType::Control), Some(v)) => {
                    params.push(self.special(ty, p.name, v, &mut data));
                }
            }
        }
        self.check_values(decl, kind, &params, &data);
        let n = decl.inputs.len();
        if n < spec.min_inputs {
            let d = Diagnostic::error(
                Code::MissingInput,
                decl.id.span,
                format!(
                    "{} `{}` has {} input(s) but needs at least {}",
                    spec.keyword, decl.id.node, n, spec.min_inputs
                ),
            );
            self.errors
                .push(d.with_hint("patch its input after `<-`, e.g. `<- A22` or `<- Q06*10`"));
        } else if n > spec.max_inputs {
            let extra = decl.inputs[spec.max_inputs]
                .span()
                .to(decl.inputs[n - 1].span());
            self.errors.push(Diagnostic::error(
                Code::TooManyInputs,
                extra,
                match spec.max_inputs {
                    0 => format!("{} takes no inputs", a(spec.keyword)),
                    1 => format!("{} takes one input", a(spec.keyword)),
                    n => format!("{} takes at most {n} inputs", a(spec.keyword)),
                },
            ));
        }
        let mut inputs = Vec::with_capacity(n);
        for input in &decl.inputs {
            let gain = match &input.gain {
                None => 1.0,
                Some(g) if !spec.input_gains => {
                    self.errors.push(
                        Diagnostic::error(
                            Code::BadGain,
                            g.span,
                            format!("{}'s input has no gain resistor", a(spec.keyword)),
                        )
                        .with_hint(match kind {
                            Kind::Pot => {
                                "a pot only attenuates; put the gain on the amplifier it feeds"
                                    .to_string()
                            }
                            _ => "use a summer for a weighted input".to_string(),
                        }),
                    );
                    1.0
                }
                Some(g) if !self.machine.offers_gain(g.node) => {
                    self.errors.push(
                        Diagnostic::error(
                            Code::BadGain,
                            g.span,
                            format!("{} has no input gain {}", self.machine.name, g.node),
                        )
                        .with_hint(format!(
                            "input gains: {}; make other coefficients with a pot ahead of the input",
                            self.machine.gain_list()
                        )),
                    );
                    self.recover();
                    // `check` computes with the gain as patched.
                    if self.lenient {
                        g.node
                    } else {
                        1.0
                    }
                }
                Some(g) => g.node,
            };
            if let Some(from) = self.signal(&input.source) {
                inputs.push(Wire { from, gain });
            }
        }
        if self.fatal() > errors_before {
            return None;
        }
        Some(Element {
            kind,
            id: decl.id.node.clone(),
            label: decl.label.as_ref().map(|l| l.node.clone()),
            params,
            aux,
            inputs,
            data,
        })
    }

    /// A `Choice` (its index), `Table` (into `data.tables`) or `Control` (into `data.control`)
    /// parameter; NaN in `params` for the latter two.
    pub(super) fn special(
        &mut self,
        ty: ParamType,
        name: &str,
        v: &Spanned<Value>,
        data: &mut Data,
    ) -> f64 {
        match (ty, &v.node) {
            (ParamType::Choice(words), Value::Word(w)) if words.contains(&w.as_str()) => {
                words.iter().position(|c| c == w).expect("contained") as f64
            }
            (ParamType::Choice(words), other) => {
                let hint = match other {
                    Value::Word(w) => did_you_mean(w, words.iter().copied()),
                    _ => None,
                };
                self.errors.push(
                    Diagnostic::error(
                        Code::BadValue,
                        v.span,
                        format!("`{name}` cannot be {}", other.describe()),
                    )
                    .with_hint(
                        hint.unwrap_or_else(|| format!("`{name}` is one of: {}", words.join(", "))),
                    ),
                );
                f64::NAN
            }
            (ParamType::Table, Value::List(items)) => {
                data.tables.push(items.iter().map(|i| i.node).collect());
                f64::NAN
            }
            (ParamType::Table, other) => {
                self.errors.push(
                    Diagnostic::error(
                        Code::BadValue,
                        v.span,
                        format!(
                            "`{name}` must be a list of numbers, not {}",
                            other.describe()
                        ),
                    )
                    .with_hint(format!("e.g. `{name}=[-100, -50, 0, 50, 100]`")),
                );
                data.tables.push(Vec::new());
                f64::NAN
            }
            (ParamType::Control, Value::Word(w)) => {
                match self.names.get(w.as_str()) {
                    Some(&(Some(i), _)) if self.kinds[i] == Kind::Comparator => {
                        data.control = Some(i)
                    }
                    found => {
                        let what = match found {
                            Some(&(Some(i), _)) => {
                                format!(
                                    "`{w}` is {}, not a comparator",
                                    a(self.kinds[i].spec().keyword)
                                )
                            }
                            _ => format!("`{w}` names no comparator"),
                        };
                        let comparators: Vec<&str> = self
                            .names
                            .iter()
                            .filter(|(_, v)| v.0.is_some_and(|i| self.kinds[i] == Kind::Comparator))
                            .map(|(k, _)| k.as_str())
                            .collect();
                        let hint = did_you_mean(w, comparators.iter().copied()).unwrap_or_else(|| {
                            "`control=` names a comparator, e.g. `comparator C01 <- A01` then `control=C01`".into()
                        });
                        self.errors.push(
                            Diagnostic::error(Code::BadControl, v.span, what).with_hint(hint),
                        );
                    }
                }
                f64::NAN
            }
            (_, other) => {
                self.errors.push(Diagnostic::error(
                    Code::BadValue,
                    v.span,
                    format!(
                        "`{name}` must name a comparator such as `C01`, not {}",
                        other.describe()
                    ),
                ));
                f64::NAN
            }
        }
    }

    /// Checks that involve more than one value: limits in order, dfg tables, whole seeds.
    pub(super) fn check_values(
        &mut self,
        decl: &ElementDecl,
        kind: Kind,
        params: &[f64],
        data: &Data,
    ) {
        let given = params_of(decl, kind);
        let spec = kind.spec();
        let arg = |name: &str| {
            spec.params
                .iter()
                .position(|p| p.name == name)
                .map(|i| (params[i], given[i]))
        };
        if let (Some((lo, Some(_))), Some((hi, Some(h)))) = (arg("lo"), arg("hi")) {
            if lo >= hi {
                self.errors.push(
                    Diagnostic::error(
                        Code::BadLimits,
                        h.span,
                        format!("`hi` = {hi} must be above `lo` = {lo}"),
                    )
                    .with_hint("the output stays within [lo, hi]: give lo < hi"),
                );
            }
        }
        // An integrator with feedback limiting starts within its limits.
        if let Some((ic, Some(v))) = arg("ic") {
            let side = |name: &str| arg(name).filter(|(x, _)| !x.is_nan()).map(|(x, _)| x);
            let (lo, hi) = (side("lo"), side("hi"));
            if lo.is_some_and(|lo| ic < lo) || hi.is_some_and(|hi| ic > hi) {
                self.errors.push(
                    Diagnostic::error(
                        Code::BadLimits,
                        v.span,
                        format!(
                            "`ic` = {ic} lies outside the limits [{}, {}]",
                            lo.map_or("-".to_string(), |x| x.to_string()),
                            hi.map_or("-".to_string(), |x| x.to_string())
                        ),
                    )
                    .with_hint("the limiter holds the output within [lo, hi] from the start: give an ic inside them"),
                );
            }
        }
        if kind == Kind::Noise {
            if let Some((amp, Some(v))) = arg("amplitude") {
                if amp < 0.0 {
                    self.errors.push(Diagnostic::error(
                        Code::OutOfRange,
                        v.span,
                        format!(
                            "`amplitude` = {amp} is out of range: an rms amplitude is 0 or more"
                        ),
                    ));
                }
            }
            if let Some((seed, Some(v))) = arg("seed") {
                if seed.fract() != 0.0 || seed > 9.0e15 {
                    self.errors.push(Diagnostic::error(
                        Code::BadValue,
                        v.span,
                        format!("`seed` must be a whole number, not {seed}"),
                    ));
                }
            }
        }
        if kind == Kind::Dfg && data.tables.len() == 2 {
            self.check_table(&given);
        }
    }

    /// A pot's setting as the machine's dial holds it (see `Machine::dial`); a written
    /// number with more digits than the dial is set to it with a warning.
    fn dial(&mut self, decl: &ElementDecl, x: f64, span: Span) -> f64 {
        if self.exact_pots {
            return x;
        }
        let set = self.machine.dial(x);
        if set == x {
            return x;
        }
        self.asked.insert(decl.id.node.clone(), x);
        if !self.computed.contains(&span) {
            let d = self.machine.pot_digits as usize;
            self.warnings.push(
                Diagnostic::warning(
                    Code::PotDigits,
                    span,
                    format!(
                        "pot {} is set to {set:.d$}: a {} pot holds {d} digits, not {x}",
                        decl.id.node, self.machine.name
                    ),
                )
                .with_hint("--exact-pots keeps every digit"),
            );
        }
        set
    }

    pub(super) fn number_in(
        &mut self,
        v: &Value,
        span: Span,
        name: &str,
        range: Range,
    ) -> Option<f64> {
        let Value::Number(n) = *v else {
            self.errors.push(Diagnostic::error(
                Code::BadValue,
                span,
                format!("`{name}` must be a number, not {}", v.describe()),
            ));
            return None;
        };
        if range == Range::TimeScale {
            let scales = &self.machine.time_scales;
            if scales.contains(&n) {
                return Some(n);
            }
            let list: Vec<String> = scales.iter().map(|k| k.to_string()).collect();
            self.errors.push(
                Diagnostic::error(
                    Code::BadValue,
                    span,
                    format!("{} has no time scale `{name}` = {n}", self.machine.name),
                )
                .with_hint(format!(
                    "{name} values on the {}: {}; for any other factor use `run timescale=`",
                    self.machine.name,
                    list.join(", ")
                )),
            );
            return None;
        }
        let reference = self.machine.reference;
        let (ok, want) = match range {
            Range::Volts => (
                n.abs() <= reference,
                format!("within ±{reference} V (the machine reference)"),
            ),
            Range::Unit => (
                (0.0..=1.0).contains(&n),
                "between 0.0000 and 1.0000".to_string(),
            ),
            Range::Positive => (n > 0.0, "greater than 0".to_string()),
            Range::NonNegative => (n >= 0.0, "0 or more".to_string()),
            Range::Any | Range::TimeScale => (true, String::new()),
        };
        if ok {
            return Some(n);
        }
        let mut d = Diagnostic::error(
            Code::OutOfRange,
            span,
            format!("`{name}` = {n} is out of range: it must be {want}"),
        );
        if range == Range::Unit {
            d = d.with_hint("a pot never amplifies: for a coefficient above 1 use a pot into an input of gain 10");
        }
        self.errors.push(d);
        None
    }

    pub(super) fn check_id(&mut self, decl: &ElementDecl, kind: Kind) -> bool {
        let spec = kind.spec();
        if parse_id(&decl.id.node, spec.id) {
            return true;
        }
        let want = match spec.id {
            IdForm::Amplifier => "an amplifier number such as `A06`",
            IdForm::Pot => "a pot such as `Q15` or `P03`",
            IdForm::Free => "a name that does not start with + or -",
        };
        self.errors.push(Diagnostic::error(
            Code::BadId,
            decl.id.span,
            format!("{} needs {want}, not `{}`", a(spec.keyword), decl.id.node),
        ));
        false
    }
}
