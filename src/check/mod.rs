//! `analog check`: the problem check a 231R programmer did before computing — the static
//! check (every amplifier's output and every integrator's input with the integrators at IC),
//! the machine inventory, and lints. Depends on the compiler and the program, never on the
//! CLI; returns data (a [`Report`]) that the CLI renders as text or JSON.

mod inventory;
mod lints;
mod statics;

pub use inventory::{Inventory, PoolUse, UnitUse};
pub use statics::{AmplifierValue, ChannelValue, ExpectResult, PotValue, Statics};

use crate::code::Code;
use crate::compiler::{self, Compiled, Options};
use crate::diagnostic::{Diagnostic, Severity};
use crate::error::Error;
use crate::setup::{PotRange, Pots, Request, Setup};
use crate::source::{SourceFile, SourceMap};
use serde::Serialize;

/// Everything `check` found.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The patch file's name.
    pub patch: String,
    /// The patch's `title`, if it has one.
    pub title: Option<String>,
    /// The machine the patch was checked against.
    pub machine: MachineSummary,
    #[serde(rename = "static")]
    /// Every amplifier, pot and channel at IC and t = 0, and the `check` lines' results.
    pub statics: Statics,
    /// The machine's units the patch occupies, against what it has.
    pub inventory: Inventory,
    /// Errors and warnings, in the order of the patch.
    pub findings: Vec<Finding>,
    /// The number of errors among `findings`.
    pub errors: usize,
    /// The number of warnings among `findings`.
    pub warnings: usize,
    /// The diagnostics behind `findings`, for rendering with their source lines.
    #[serde(skip)]
    pub diagnostics: Vec<Diagnostic>,
    /// The files the diagnostics point into (the patch, its includes, subcircuit instances).
    #[serde(skip)]
    pub files: SourceMap,
}

#[derive(Clone, Debug, Serialize)]
/// The machine a patch is checked against, as `check --json` reports it.
pub struct MachineSummary {
    /// The machine's name (`pace231r`).
    pub name: String,
    /// One line on what it is.
    pub description: String,
    /// The reference voltage, in volts.
    pub reference: f64,
    /// The overload level, in volts.
    pub overload: f64,
    /// The input gains its amplifiers offer.
    pub gains: Vec<f64>,
    /// The profile file, when the machine came from one.
    pub file: Option<String>,
}

/// One diagnostic as data: where (1-based line and column), what, and a hint.
#[derive(Clone, Debug, Serialize)]
pub struct Finding {
    /// `error` or `warning`.
    pub severity: &'static str,
    /// The file the finding lies in: the patch, or a file it includes.
    pub file: String,
    /// The class of the finding.
    pub code: Code,
    /// What is wrong.
    pub message: String,
    /// 1-based line in `file`.
    pub line: usize,
    /// 1-based column (in characters) in `file`.
    pub column: usize,
    /// What to do about it, if there is a suggestion.
    pub hint: Option<String>,
}

/// Checks `file`. A patch with errors `check` cannot compile past (syntax, unknown names in
/// element inputs, …) is an `Error::Patch`, as for every command.
/// `pots` are settings for the static check, checked as for `run`.
pub fn check(file: &SourceFile, opts: &Options, pots: &[(String, f64)]) -> Result<Report, Error> {
    let (mut compiled, mut recovered) = compiler::compile_lenient(file, opts)?;
    let request = Request {
        pots: pots.to_vec(),
        ..Request::default()
    };
    Pots::new(&compiled, &request, PotRange::Machine)?.apply(&mut compiled)?;
    // The patch's own timing must be runnable: what `run` would refuse, `check` reports.
    recovered.extend(timing_errors(&compiled));
    Ok(report(file, &compiled, recovered))
}

/// What `run` would refuse in the patch's own timing (its `run` line, its schedule), each
/// with its own message: located where the patch set the value, else at the `run` line.
pub fn timing_errors(compiled: &Compiled) -> Vec<Diagnostic> {
    let Err(e) = Setup::new(compiled, &Request::default(), PotRange::Machine) else {
        return Vec::new();
    };
    let located = e.diagnostic().unwrap_or_else(|| {
        let at = compiled.graph.timing_span.unwrap_or_default();
        Diagnostic::error(Code::BadTiming, at, e.to_string())
            .with_hint("`analog run` refuses this timing; change the `run` line (or the schedule)")
    });
    vec![located]
}

/// Findings of diagnostics, for a patch that did not compile far enough for a report.
pub fn findings(files: &SourceMap, diagnostics: &[Diagnostic]) -> Vec<Finding> {
    diagnostics.iter().map(|d| finding(files, d)).collect()
}

fn finding(files: &SourceMap, d: &Diagnostic) -> Finding {
    let (line, column) = files.line_col(d.span);
    Finding {
        severity: if d.is_error() { "error" } else { "warning" },
        file: files.name(d.span.file).to_string(),
        code: d.code,
        message: d.message.clone(),
        line,
        column,
        hint: d.hint.clone(),
    }
}

fn report(file: &SourceFile, c: &Compiled, recovered: Vec<Diagnostic>) -> Report {
    let mut diagnostics = recovered;
    diagnostics.extend(c.warnings.iter().cloned());
    let statics = statics::evaluate(c);
    diagnostics.extend(statics::mismatches(&statics));
    let inventory = inventory::count(c);
    diagnostics.extend(inventory::over_capacity(c, &inventory));
    diagnostics.extend(lints::lints(c, &statics));
    diagnostics.sort_by_key(|d| (d.span.start, d.severity != Severity::Error));
    let findings = findings(&c.files, &diagnostics);
    let errors = diagnostics.iter().filter(|d| d.is_error()).count();
    let m = &c.graph.machine;
    Report {
        patch: file.name.clone(),
        title: c.graph.title.clone(),
        machine: MachineSummary {
            name: m.name.to_string(),
            description: m.description.to_string(),
            reference: m.reference,
            overload: m.overload,
            gains: m.gains.to_vec(),
            file: m.file.clone(),
        },
        statics,
        inventory,
        errors,
        warnings: diagnostics.len() - errors,
        findings,
        diagnostics,
        files: c.files.clone(),
    }
}

/// The number in an ID (`A06` → 6, `Q15` → 15) for sorting by panel position.
pub(crate) fn panel_number(id: &str) -> Option<u32> {
    id.get(1..)?.parse().ok()
}

/// IDs in panel order: by number where they have one, then by name.
pub(crate) fn panel_order(ids: &mut [String]) {
    ids.sort_by(|a, b| {
        (panel_number(a).unwrap_or(u32::MAX), a.as_str())
            .cmp(&(panel_number(b).unwrap_or(u32::MAX), b.as_str()))
    });
}
