//! Resolved graph → flat program: resolve names, check the machine, lower elements to
//! equations, order them, solve linear algebraic loops, emit ops over numbered slots.

mod emit;
pub mod expand;
pub mod graph;
pub mod include;
mod lower;
mod order;
mod resolve;
mod sniff;
mod suggest;

pub use graph::{Channel, Expect, Graph, RunDefaults, Target};
pub use resolve::CHECK_TOL;
pub use suggest::did_you_mean;

use crate::diagnostic::Diagnostic;
use crate::error::Error;
use crate::machine::Machine;
use crate::program::Program;
use crate::source::{SourceFile, SourceMap};
use crate::span::Span;

/// The largest algebraic loop (strongly connected set of equations with no integrator in it)
/// the compiler solves exactly. Solving needs a dense n×n matrix, n² memory and n³ time, so a
/// larger loop is an `algebraic-loop` error rather than gigabytes and minutes.
pub const MAX_LOOP_EQUATIONS: usize = 1000;

/// A loop's cycle for a message: all of it, or for a long one its start, its end and a count.
pub(crate) fn describe_path(path: &[String]) -> String {
    const SHOWN: usize = 6;
    if path.len() <= 2 * SHOWN {
        return path.join(" -> ");
    }
    format!(
        "{} -> ... -> {} ({} elements)",
        path[..SHOWN].join(" -> "),
        path[path.len() - 1],
        path.len() - 1
    )
}

/// A pot of the patch: its ID, parameter slot and default setting.
#[derive(Clone, Debug, PartialEq)]
pub struct PotInfo {
    pub id: String,
    pub label: Option<String>,
    pub param: usize,
    pub setting: f64,
    pub span: Span,
}

/// An algebraic loop the compiler solves exactly; `path` is the cycle in signal order.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopInfo {
    pub path: Vec<String>,
}

/// Everything the later stages need: the program to run and the names to report it with.
#[derive(Clone, Debug)]
pub struct Compiled {
    pub graph: Graph,
    pub program: Program,
    pub pots: Vec<PotInfo>,
    /// Amplifier ID of each overload monitor (parallel to `program.monitors`).
    pub amplifiers: Vec<String>,
    pub loops: Vec<LoopInfo>,
    /// Each source element (sine, step, ramp) and the index of its op in `program.ops`.
    pub sources: Vec<(String, usize)>,
    /// The output slot of each element (parallel to `graph.elements`); an element whose output
    /// is a state has its derivative at the same index of the derivative vector.
    pub outputs: Vec<u32>,
    pub warnings: Vec<Diagnostic>,
    /// The global time scale folded into the program's derivatives (`setup::Pots::apply` sets it).
    timescale: f64,
    /// Every file the patch read and every subcircuit instance, by the file ids of the spans.
    pub files: SourceMap,
}

/// How a patch is compiled.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// The machine the command line imposes (`--machine`); it replaces the patch's `machine` line.
    pub machine: Option<Machine>,
    /// Compile past the errors `check` reports and still analyses: gains the machine lacks
    /// (kept as patched) and recorder channels with no source (dropped).
    pub lenient: bool,
}

/// Parses and compiles a patch: reads its includes (relative to `file.name`), expands its
/// subcircuits, resolves, lowers and emits. On failure every diagnostic found is returned.
pub fn compile(file: &SourceFile) -> Result<Compiled, Error> {
    compile_with(file, &Options::default())
}

/// As [`compile`], on the machine `opts` imposes (`opts.lenient` is ignored).
pub fn compile_with(file: &SourceFile, opts: &Options) -> Result<Compiled, Error> {
    let strict = Options {
        lenient: false,
        ..opts.clone()
    };
    build(file, &strict).map(|(c, _)| c)
}

/// Compiles for `check`: the errors `Options::lenient` compiles past come back beside the
/// program; any other error fails as in [`compile`].
pub fn compile_lenient(
    file: &SourceFile,
    opts: &Options,
) -> Result<(Compiled, Vec<Diagnostic>), Error> {
    let lenient = Options {
        lenient: true,
        ..opts.clone()
    };
    build(file, &lenient)
}

fn build(file: &SourceFile, opts: &Options) -> Result<(Compiled, Vec<Diagnostic>), Error> {
    let mut files = SourceMap::new(file);
    let (ast, mut diagnostics) = include::load(&mut files);
    let (ast, expand_diags, blocking) = expand::expand(ast, &mut files);
    diagnostics.extend(expand_diags);
    // A file whose every line failed to parse is not also "empty".
    let parse_failed = diagnostics.iter().any(|d| d.is_error());
    // Profile files named in the patch are found relative to it.
    let base = std::path::Path::new(&file.name)
        .parent()
        .unwrap_or(std::path::Path::new(""));
    // A file that is not a patch has nothing to resolve: its lines would only add noise.
    let not_patch = diagnostics.iter().any(|d| d.code == "not-a-patch");
    let graph = if blocking || not_patch {
        None
    } else {
        let (graph, resolve_diags) = resolve::resolve(&ast, opts, base);
        diagnostics.extend(
            resolve_diags
                .into_iter()
                .filter(|d| !(parse_failed && d.code == "empty-patch")),
        );
        graph
    };
    // Parse and expansion errors are never recoverable; the resolver returns a graph only
    // when its own errors are (and then only in lenient mode).
    let graph = match graph {
        Some(g) if !parse_failed => g,
        _ => return Err(fail(file, files, diagnostics)),
    };
    let (mut recovered, diagnostics): (Vec<Diagnostic>, Vec<Diagnostic>) =
        diagnostics.into_iter().partition(|d| d.is_error());
    let mut compiled = match emit::emit(graph, diagnostics) {
        Ok(c) => c,
        Err(mut d) => {
            d.extend(recovered);
            return Err(fail(file, files, d));
        }
    };
    expand::locate(&files, &mut compiled.warnings);
    expand::locate(&files, &mut recovered);
    compiled.files = files;
    // The patch's own time scale is part of the machine as patched, for every command.
    let k = compiled.graph.run.timescale;
    if k != 1.0 {
        compiled.set_timescale(k);
        compiled.prepare()?;
    }
    Ok((compiled, recovered))
}

fn fail(file: &SourceFile, files: SourceMap, mut diagnostics: Vec<Diagnostic>) -> Error {
    expand::locate(&files, &mut diagnostics);
    Error::Patch {
        file: file.name.clone(),
        diagnostics,
        files: Box::new(files),
    }
}

impl Compiled {
    pub fn pot(&self, id: &str) -> Option<&PotInfo> {
        self.pots.iter().find(|p| p.id == id)
    }

    /// The global time scale in effect: every integrator runs `k` times faster.
    pub fn timescale(&self) -> f64 {
        self.timescale
    }

    /// Sets the global time scale for the next run (the program must be prepared again): every
    /// state derivative — each integrator, with its own `k0`, and the integrator inside each
    /// lead network — is multiplied by `k`, so the problem runs `k` times faster in machine
    /// time while the sources, which are external equipment, keep machine time.
    pub(crate) fn set_timescale(&mut self, k: f64) {
        if k == self.timescale {
            return;
        }
        let factor = k / self.timescale;
        let p = &mut self.program;
        for &(s, e) in &p.derivs {
            for b in &mut p.base[s as usize..e as usize] {
                *b *= factor;
            }
        }
        self.timescale = k;
    }

    /// Folds the pot settings into the program; a loop with no unique solution is an error.
    pub(crate) fn prepare(&mut self) -> Result<(), crate::setup::SetupError> {
        self.program
            .prepare()
            .map_err(|e| crate::setup::SetupError::SingularLoop {
                path: describe_path(&self.loops[e.block].path),
            })
    }
}
