//! AST → [`Graph`]: look up kinds and names, check every value against the element specs
//! and the machine. Collects every error it finds.

mod channel;
mod check_line;
mod element;
mod settings;
mod table;

use super::graph::{Channel, Graph, RunDefaults};
use super::Options;
use crate::code::Code;
use crate::diagnostic::Diagnostic;
use crate::elements::{IdForm, Kind, ParamType, Signal, SPECS};
use crate::machine::{self, Machine};
use crate::parser::{Directive, ElementDecl, Patch, Statement, Value, RECORD};
use crate::span::{Span, Spanned};
use crate::suggest::did_you_mean;
use element::{params_of, parse_id};
use std::collections::{HashMap, HashSet};
use std::path::Path;

/// The CSV columns of traces (time, problem time, mode segments, rep-op repetitions), which
/// a recorder channel's name would clash with.
const RESERVED_COLUMNS: &[&str] = &["t", "t_problem", "segment", "mode", "rep"];

/// Tolerance of a `check` line's expected values, volts (V/s for rates), unless it says `tol=`.
pub const CHECK_TOL: f64 = 0.01;

struct Resolver {
    /// Keep pot settings whole (`Options::exact_pots`).
    exact_pots: bool,
    /// Values computed from expressions.
    computed: HashSet<Span>,
    /// Pot settings the dials rounded, by the pot's ID: the value asked for.
    asked: HashMap<String, f64>,
    warnings: Vec<Diagnostic>,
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
/// `computed`: the spans of values computed from expressions (rounded to the dials without a
/// warning).
pub fn resolve(
    patch: &Patch,
    opts: &Options,
    base: &Path,
    computed: &HashSet<Span>,
) -> (Option<Graph>, Vec<Diagnostic>) {
    let mut r = Resolver {
        exact_pots: opts.exact_pots,
        computed: computed.clone(),
        asked: HashMap::new(),
        warnings: Vec::new(),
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
                        Code::Duplicate,
                        *span,
                        "a second `title` line",
                    ));
                }
                title = Some(text.node.clone());
            }
            Statement::Machine { name, file, span } => {
                if let Some(prev) = machine_seen {
                    r.errors.push(
                        Diagnostic::error(Code::Duplicate, *span, "a second `machine` line")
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
                        Diagnostic::error(Code::Duplicate, *span, "a second `run` line")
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
                            Code::Duplicate,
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
                Code::UnknownKind,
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
                            Code::UnknownKind,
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
                    Code::Duplicate,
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
                    Code::BadValue,
                    at,
                    format!(
                        "`time` = {} conflicts with the mode schedule, which runs {} s",
                        run.time,
                        crate::number::format_time(sch.total())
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
                Code::EmptyPatch,
                Span::new(0, 0),
                "this patch declares no computing elements",
            )
            .with_hint("declare elements like `integrator A01 <- A02` or `pot Q01 0.5 <- +REF`"),
        );
    }
    let fail = r.fatal() > 0 || (!r.lenient && !r.errors.is_empty());
    let mut errors = std::mem::take(&mut r.errors);
    errors.append(&mut r.warnings);
    if fail {
        return (None, errors);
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
        asked: r.asked,
    };
    (Some(graph), errors)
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

    fn declare(&mut self, id: &Spanned<String>, index: Option<usize>) {
        if let Some(&(_, prev)) = self.names.get(&id.node) {
            self.errors.push(
                Diagnostic::error(
                    Code::Duplicate,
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
                        Code::UnknownName,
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
                        Code::UnknownName,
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
                        Code::UnknownName,
                        name.span,
                        format!("unknown name `{}`", name.node),
                    )
                    .with_hint(hint),
                );
                None
            }
        }
    }
}
