//! AST → [`Graph`]: look up kinds and names, check every value against the element specs
//! and the machine. Collects every error it finds.

use super::graph::{Channel, Expect, Graph, RunDefaults, Target};
use super::suggest::did_you_mean;
use super::Options;
use crate::diagnostic::Diagnostic;
use crate::elements::{Data, Element, IdForm, Kind, Output, ParamType, Range, Signal, Wire, SPECS};
use crate::machine::{self, Machine};
use crate::modes::Schedule;
use crate::parser::{Directive, ElementDecl, Patch, Statement, Value};
use crate::solver::{Method, Overload};
use crate::span::{Span, Spanned};
use std::collections::HashMap;
use std::path::Path;

const RECORD: &str = "record";

/// The CSV columns of traces (time, problem time, mode segments, rep-op repetitions), which
/// a recorder channel's name would clash with.
const RESERVED_COLUMNS: &[&str] = &["t", "t_problem", "segment", "mode", "rep"];

/// Tolerance of a `check` line's expected values, volts (V/s for rates), unless it says `tol=`.
pub const CHECK_TOL: f64 = 0.01;

struct Resolver {
    errors: Vec<Diagnostic>,
    /// Errors `check` reports but compiles past (`Options::lenient`): gains the machine lacks,
    /// recorder channels with no source. Counted so that they do not drop their element.
    recoverable: usize,
    lenient: bool,
    machine: Machine,
    /// Element IDs (and amplifiers occupied through `aux`) → element index and span.
    names: HashMap<String, (Option<usize>, Span)>,
    /// Kind of each declared element (by index), so `control=` can check what it names.
    kinds: Vec<Kind>,
    /// Name comparisons left for "did you mean" hints on unknown sources. Each hint compares
    /// against every name, so without a budget a patch of n misspelt names costs n² (minutes
    /// at 20 000); past the budget the hint is the generic one.
    suggest_budget: usize,
    /// Keys of the `check` lines seen so far, so that one asked twice is a duplicate.
    check_keys: HashMap<String, Span>,
    /// IDs of element lines whose kind is unknown: a use of one points at that line rather
    /// than guessing another name.
    broken: HashMap<String, Span>,
}

/// Name comparisons the "did you mean" hints of one patch may make (well under a second).
const SUGGEST_BUDGET: usize = 1_000_000;

/// Resolves `patch`; profile files named on its `machine` line are read relative to `base`.
pub fn resolve(patch: &Patch, opts: &Options, base: &Path) -> (Option<Graph>, Vec<Diagnostic>) {
    let mut r = Resolver {
        errors: Vec::new(),
        recoverable: 0,
        lenient: opts.lenient,
        machine: opts.machine.clone().unwrap_or(machine::PACE_231R),
        names: HashMap::new(),
        kinds: Vec::new(),
        suggest_budget: SUGGEST_BUDGET,
        check_keys: HashMap::new(),
        broken: HashMap::new(),
    };
    let mut title = None;
    let mut machine_seen: Option<Span> = None;
    let mut run = RunDefaults::default();
    let mut run_seen: Option<Span> = None;
    let mut schedule_seen: Option<Span> = None;
    // Where `run time=` was given: a mode schedule fixes the run's time itself.
    let mut time_given: Option<Span> = None;
    let mut decls: Vec<(&ElementDecl, Kind)> = Vec::new();
    let mut records: Vec<&ElementDecl> = Vec::new();
    let mut checks: Vec<&Directive> = Vec::new();

    for stmt in &patch.statements {
        match stmt {
            Statement::Title { text, span } => {
                if title.is_some() {
                    r.errors.push(Diagnostic::error(
                        "duplicate",
                        *span,
                        "a second `title` line",
                    ));
                }
                title = Some(text.node.clone());
            }
            Statement::Machine { name, file, span } => {
                if let Some(prev) = machine_seen {
                    r.errors.push(
                        Diagnostic::error("duplicate", *span, "a second `machine` line")
                            .with_label(prev, "the machine is already set here"),
                    );
                }
                machine_seen = Some(*span);
                // `--machine` on the command line replaces the patch's machine unread.
                if opts.machine.is_none() {
                    r.select_machine(name, *file, base);
                }
            }
            Statement::Run { args, span } => {
                if let Some(prev) = run_seen {
                    r.errors.push(
                        Diagnostic::error("duplicate", *span, "a second `run` line")
                            .with_label(prev, "run settings are already given here"),
                    );
                }
                run_seen = Some(*span);
                time_given = args
                    .iter()
                    .find(|a| a.key.as_ref().is_some_and(|k| k.node == "time"))
                    .map(|a| a.value.span);
                r.run_settings(args, &mut run);
            }
            Statement::Directive(d) if d.keyword.node == "check" => checks.push(d),
            Statement::Directive(d) if matches!(d.keyword.node.as_str(), "modes" | "repop") => {
                if let Some(prev) = schedule_seen {
                    r.errors.push(
                        Diagnostic::error(
                            "duplicate",
                            d.span,
                            "a second mode schedule (`modes` or `repop` line)",
                        )
                        .with_label(prev, "the schedule is already given here"),
                    );
                }
                schedule_seen = Some(d.span);
                run.schedule = r.schedule(d);
            }
            Statement::Directive(d) => r.errors.push(Diagnostic::error(
                "unknown-kind",
                d.keyword.span,
                format!("the `{}` directive is not implemented", d.keyword.node),
            )),
            Statement::Element(decl) if decl.kind.node == RECORD => records.push(decl),
            Statement::Element(decl) => {
                match Kind::from_keyword(&decl.kind.node) {
                    Some(kind) => {
                        if r.check_id(decl, kind) {
                            let index = decls.len();
                            r.declare(&decl.id, Some(index));
                            decls.push((decl, kind));
                            r.kinds.push(kind);
                        }
                    }
                    None => {
                        r.broken.insert(decl.id.node.clone(), decl.id.span);
                        let mut keywords: Vec<&str> = SPECS.iter().map(|s| s.keyword).collect();
                        keywords.push(RECORD);
                        let d = Diagnostic::error(
                            "unknown-kind",
                            decl.kind.span,
                            format!("unknown element kind `{}`", decl.kind.node),
                        );
                        r.errors.push(d.with_hint(
                            did_you_mean(&decl.kind.node, keywords.iter().copied()).unwrap_or_else(
                                || format!("element kinds: {}", keywords.join(", ")),
                            ),
                        ));
                    }
                }
            }
        }
    }
    // Amplifiers occupied through `aux` are names too, so a second use is a duplicate.
    for (decl, kind) in &decls {
        for (spec, arg) in kind.spec().params.iter().zip(params_of(decl, *kind)) {
            if let (
                ParamType::Amplifier,
                Some(Spanned {
                    node: Value::Word(w),
                    span,
                }),
            ) = (spec.ty, arg)
            {
                if parse_id(w, IdForm::Amplifier) {
                    r.declare(&Spanned::new(w.clone(), *span), None);
                }
            }
        }
    }

    let mut elements = Vec::with_capacity(decls.len());
    let mut spans = Vec::with_capacity(decls.len());
    for (decl, kind) in &decls {
        if let Some(el) = r.element(decl, *kind) {
            elements.push(el);
        }
        spans.push(decl.span);
    }
    let mut channels: Vec<Channel> = Vec::new();
    // Channel name → index in `channels`, so duplicates are found in constant time.
    let mut channel_names: HashMap<String, usize> = HashMap::new();
    for decl in records {
        if let Some(prev) = channel_names.get(&decl.id.node).map(|&i| &channels[i]) {
            r.errors.push(
                Diagnostic::error(
                    "duplicate",
                    decl.id.span,
                    format!("recorder channel `{}` is declared twice", decl.id.node),
                )
                .with_label(prev.span, "first declared here"),
            );
            continue;
        }
        if let Some(c) = r.channel(decl) {
            channel_names.insert(c.name.clone(), channels.len());
            channels.push(c);
        }
    }
    let checks = checks
        .into_iter()
        .flat_map(|d| r.check_line(d, &decls, &channels))
        .collect();
    if let (Some(sch), Some(at)) = (&run.schedule, time_given) {
        if (sch.total() - run.time).abs() > 1e-9 * sch.total() {
            r.errors.push(
                Diagnostic::error(
                    "bad-value",
                    at,
                    format!(
                        "`time` = {} conflicts with the mode schedule, which runs {} s",
                        run.time,
                        crate::output::csv::format_time(sch.total())
                    ),
                )
                .with_label(schedule_seen.unwrap_or(at), "the schedule")
                .with_hint("leave `time` out: the schedule's total is the run's time"),
            );
        }
    }
    if decls.is_empty() && r.errors.is_empty() {
        r.errors.push(
            Diagnostic::error(
                "empty-patch",
                Span::new(0, 0),
                "this patch declares no computing elements",
            )
            .with_hint("declare elements like `integrator A01 <- A02` or `pot Q01 0.5 <- +REF`"),
        );
    }
    if r.fatal() > 0 || (!r.lenient && !r.errors.is_empty()) {
        return (None, r.errors);
    }
    let graph = Graph {
        title,
        machine: r.machine,
        run,
        elements,
        spans,
        channels,
        checks,
        timing_span: run_seen.or(schedule_seen),
    };
    (Some(graph), r.errors)
}

/// `keyword` with its indefinite article: "a summer", "an integrator".
fn a(keyword: &str) -> String {
    let vowel = keyword.starts_with(['a', 'e', 'i', 'o', 'u']);
    format!("{} {keyword}", if vowel { "an" } else { "a" })
}

/// Whether `id` has the form `form` asks for: `A` + digits, `P`/`Q` + digits, or a name.
fn parse_id(id: &str, form: IdForm) -> bool {
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    match form {
        IdForm::Amplifier => id.strip_prefix('A').is_some_and(digits),
        IdForm::Pot => id.strip_prefix(['P', 'Q']).is_some_and(digits),
        IdForm::Free => !id.starts_with(['+', '-']),
    }
}

/// The argument given for each parameter of the spec, positional or keyed (no checks).
fn params_of(decl: &ElementDecl, kind: Kind) -> Vec<Option<&Spanned<Value>>> {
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
    /// Errors that leave no graph to build.
    fn fatal(&self) -> usize {
        self.errors.len() - self.recoverable
    }

    /// Marks the error just pushed as one `check` compiles past.
    fn recover(&mut self) {
        if self.lenient {
            self.recoverable += 1;
        }
    }

    /// The `machine` line: a built-in name, or a profile file (in quotes) read relative to
    /// the patch's directory.
    fn select_machine(&mut self, name: &Spanned<String>, file: bool, base: &Path) {
        if file {
            match machine::load(&base.join(&name.node)) {
                Ok(m) => self.machine = m,
                Err(e) => self.errors.push(
                    Diagnostic::error("bad-profile", name.span, format!("machine profile {e}"))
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
                        "unknown-machine",
                        name.span,
                        format!("unknown machine `{}`", name.node),
                    )
                    .with_hint(hint),
                );
            }
        }
    }

    /// One `check` line: `ID=V` (an element's output, volts), `ID.rate=V` (an integrator's
    /// input, V/s), `CHANNEL.peak=P` (a channel's expected peak |value|, its unit) and
    /// `tol=V` (volts, for the whole line; default [`CHECK_TOL`]).
    fn check_line(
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
                            "bad-value",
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
                        "syntax",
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
                                "bad-value",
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
                        "unknown-name",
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
                        "unknown-name",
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
                        "duplicate",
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
                        "bad-value",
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
                    "bad-value",
                    arg.value.span,
                    format!("`{}` must be a number, not {}", key.node, v.describe()),
                )),
            }
        }
        self.errors.extend(problems);
        out
    }

    fn declare(&mut self, id: &Spanned<String>, index: Option<usize>) {
        if let Some(&(_, prev)) = self.names.get(&id.node) {
            self.errors.push(
                Diagnostic::error(
                    "duplicate",
                    id.span,
                    format!("`{}` is declared twice", id.node),
                )
                .with_label(prev, "first declared here")
                .with_hint("every amplifier and pot on the panel has one use; pick a free number"),
            );
        } else {
            self.names.insert(id.node.clone(), (index, id.span));
        }
    }

    fn check_id(&mut self, decl: &ElementDecl, kind: Kind) -> bool {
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
            "bad-id",
            decl.id.span,
            format!("{} needs {want}, not `{}`", a(spec.keyword), decl.id.node),
        ));
        false
    }

    fn run_settings(&mut self, args: &[crate::parser::Arg], run: &mut RunDefaults) {
        for arg in args {
            let key = arg.key.as_ref().expect("run arguments are keyed");
            match (key.node.as_str(), &arg.value.node) {
                ("method", Value::Word(w)) => match Method::from_name(w) {
                    Some(m) => run.method = m,
                    None => self.errors.push(
                        Diagnostic::error(
                            "bad-value",
                            arg.value.span,
                            format!("unknown method `{w}`"),
                        )
                        .with_hint("methods: rk4, heun, euler"),
                    ),
                },
                ("timescale", Value::Number(n)) if *n > 0.0 => run.timescale = *n,
                ("timescale", v) => self.errors.push(
                    Diagnostic::error(
                        "bad-value",
                        arg.value.span,
                        format!("`timescale` must be a positive number, not {}", v.describe()),
                    )
                    .with_hint("problem seconds per machine second: timescale=10 runs every integrator 10 times faster"),
                ),
                ("overload", Value::Word(w)) => match Overload::from_name(w) {
                    Some(o) => run.overload = o,
                    None => self.errors.push(
                        Diagnostic::error(
                            "bad-value",
                            arg.value.span,
                            format!("unknown overload policy `{w}`"),
                        )
                        .with_hint("overload policies: warn, clip, halt"),
                    ),
                },
                (k @ ("time" | "dt" | "interval"), Value::Number(n)) => {
                    if *n <= 0.0 {
                        self.errors.push(Diagnostic::error(
                            "bad-value",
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
                        "bad-value",
                        arg.value.span,
                        format!("`{}` cannot be {}", key.node, v.describe()),
                    ))
                }
                (k, _) => {
                    let keys = ["time", "dt", "interval", "method", "timescale", "overload"];
                    self.errors.push(
                        Diagnostic::error(
                            "unknown-setting",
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
    fn schedule(&mut self, d: &Directive) -> Option<Schedule> {
        let mut pairs = Vec::with_capacity(d.args.len());
        for arg in &d.args {
            match (&arg.key, &arg.value.node) {
                (Some(k), Value::Number(n)) => pairs.push((k.node.as_str(), *n)),
                (Some(k), v) => {
                    self.errors.push(Diagnostic::error(
                        "bad-value",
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
                            "syntax",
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
                    Some(i) if e.code == "bad-value" => d.args[i].value.span,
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

    fn signal(&mut self, name: &Spanned<String>) -> Option<Signal> {
        match name.node.as_str() {
            "+REF" => return Some(Signal::Reference(1)),
            "-REF" => return Some(Signal::Reference(-1)),
            _ => {}
        }
        match self.names.get(name.node.as_str()) {
            Some(&(Some(i), _)) => Some(Signal::Element(i)),
            Some(&(None, span)) => {
                self.errors.push(
                    Diagnostic::error(
                        "unknown-name",
                        name.span,
                        format!("`{}` is the internal amplifier of a network and has no output to patch", name.node),
                    )
                    .with_label(span, "occupied here"),
                );
                None
            }
            None if self.broken.contains_key(&name.node) => {
                let at = self.broken[&name.node];
                self.errors.push(
                    Diagnostic::error(
                        "unknown-name",
                        name.span,
                        format!("`{}` is not declared: its line has an error", name.node),
                    )
                    .with_label(at, "declared here with an unknown kind")
                    .with_hint("fix that line and this use resolves"),
                );
                None
            }
            None => {
                let cost = self.names.len() + 2;
                let suggestion = if cost <= self.suggest_budget {
                    self.suggest_budget -= cost;
                    did_you_mean(
                        &name.node,
                        self.names
                            .iter()
                            .filter(|(_, v)| v.0.is_some())
                            .map(|(k, _)| k.as_str())
                            .chain(["+REF", "-REF"]),
                    )
                } else {
                    None
                };
                let hint = suggestion.unwrap_or_else(|| {
                    "sources are element IDs (A06, Q15, F01) or the reference +REF / -REF".into()
                });
                self.errors.push(
                    Diagnostic::error(
                        "unknown-name",
                        name.span,
                        format!("unknown name `{}`", name.node),
                    )
                    .with_hint(hint),
                );
                None
            }
        }
    }

    fn element(&mut self, decl: &ElementDecl, kind: Kind) -> Option<Element> {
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
                                "unknown-setting",
                                k.span,
                                format!("{} has no setting `{}`", a(spec.keyword), k.node),
                            )
                            .with_hint(hint),
                        );
                    } else if seen.contains(&k.node.as_str()) {
                        self.errors.push(Diagnostic::error(
                            "duplicate",
                            k.span,
                            format!("`{}` is set twice", k.node),
                        ));
                    } else {
                        seen.push(&k.node);
                    }
                }
                None if spec.positional.is_none() => self.errors.push(
                    Diagnostic::error(
                        "syntax",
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
                                "missing-setting",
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
                    let n = self.number_in(&v.node, v.span, p.name, range);
                    params.push(n.unwrap_or(f64::NAN));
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
                            "missing-setting",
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
                            "bad-value",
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
                "missing-input",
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
                "too-many-inputs",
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
                            "bad-gain",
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
                            "bad-gain",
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
    fn special(&mut self, ty: ParamType, name: &str, v: &Spanned<Value>, data: &mut Data) -> f64 {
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
                        "bad-value",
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
                        "bad-value",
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
                        self.errors
                            .push(Diagnostic::error("bad-control", v.span, what).with_hint(hint));
                    }
                }
                f64::NAN
            }
            (_, other) => {
                self.errors.push(Diagnostic::error(
                    "bad-value",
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
    fn check_values(&mut self, decl: &ElementDecl, kind: Kind, params: &[f64], data: &Data) {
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
                        "bad-limits",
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
                        "bad-limits",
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
                        "out-of-range",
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
                        "bad-value",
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

    fn check_table(&mut self, given: &[Option<&Spanned<Value>>]) {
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
                    "bad-table",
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
                    "bad-table",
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
                    "bad-table",
                    at,
                    format!("{} has no diode function generators", self.machine.name),
                )
            } else {
                Diagnostic::error(
                    "bad-table",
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
                        "bad-table",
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
                    "bad-table",
                    item.span,
                    format!(
                        "breakpoint {} is beyond ±{reference} V (the machine reference)",
                        item.node
                    ),
                ));
            }
        }
    }

    fn number_in(&mut self, v: &Value, span: Span, name: &str, range: Range) -> Option<f64> {
        let Value::Number(n) = *v else {
            self.errors.push(Diagnostic::error(
                "bad-value",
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
                    "bad-value",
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
            "out-of-range",
            span,
            format!("`{name}` = {n} is out of range: it must be {want}"),
        );
        if range == Range::Unit {
            d = d.with_hint("a pot never amplifies: for a coefficient above 1 use a pot into an input of gain 10");
        }
        self.errors.push(d);
        None
    }

    fn channel(&mut self, decl: &ElementDecl) -> Option<Channel> {
        let errors_before = self.fatal();
        if RESERVED_COLUMNS.contains(&decl.id.node.as_str()) {
            self.errors.push(
                Diagnostic::error(
                    "bad-id",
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
                    "syntax",
                    arg.value.span,
                    "a recorder channel takes `scale=` and `unit=`, not a bare value",
                ));
                continue;
            };
            match (key.node.as_str(), &arg.value.node) {
                ("scale", Value::Number(n)) if *n != 0.0 => scale = *n,
                ("scale", v) => self.errors.push(Diagnostic::error(
                    "bad-value",
                    arg.value.span,
                    format!(
                        "`scale` must be a non-zero number of units per volt, not {}",
                        v.describe()
                    ),
                )),
                ("unit", Value::Word(u) | Value::Text(u)) => unit = u.clone(),
                ("unit", v) => self.errors.push(Diagnostic::error(
                    "bad-value",
                    arg.value.span,
                    format!(
                        "`unit` must be a unit name such as `g` or `in/s`, not {}",
                        v.describe()
                    ),
                )),
                (k, _) => self.errors.push(
                    Diagnostic::error(
                        "unknown-setting",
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
                        "missing-input",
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
                        "bad-gain",
                        one.span(),
                        "a recorder channel has no input gain",
                    )
                    .with_hint("express the conversion to physical units with `scale=`"),
                );
                None
            }
            [_, second, ..] => {
                self.errors.push(Diagnostic::error(
                    "too-many-inputs",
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
