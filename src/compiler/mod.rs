//! Resolved graph → flat program: resolve names, check the machine, lower elements to
//! equations, order them, solve linear algebraic loops, emit ops over numbered slots.

mod compiled;
mod emit;
pub mod expand;
pub mod graph;
pub mod include;
mod lower;
mod order;
pub mod params;
mod resolve;
mod sniff;

pub(crate) use compiled::describe_path;
pub use compiled::{Compiled, LoopInfo, PotInfo};
pub use emit::MAX_LOOP_EQUATIONS;
pub use graph::{Channel, Expect, Graph, RunDefaults, Target};
pub use resolve::CHECK_TOL;

use crate::code::Code;
use crate::diagnostic::Diagnostic;
use crate::error::Error;
use crate::machine::Machine;
use crate::source::{SourceFile, SourceMap};

/// How a patch is compiled.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// The machine the command line imposes (`--machine`); it replaces the patch's `machine` line.
    pub machine: Option<Machine>,
    /// Compile past the errors `check` reports and still analyses: gains the machine lacks
    /// (kept as patched) and recorder channels with no source (dropped).
    pub lenient: bool,
    /// Parameter values that replace the patch's declared ones (`--param`), by name; each
    /// must name a `param` of the patch.
    pub params: Vec<(String, f64)>,
    /// Keep every digit of a pot setting (`--exact-pots`); otherwise each setting, written,
    /// computed or given (`setup::Pots::new`), is rounded to the machine's `pot_digits`.
    pub exact_pots: bool,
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
    let (mut ast, expand_diags, mut blocking) = expand::expand(ast, &mut files);
    diagnostics.extend(expand_diags);
    // Expressions become numbers before resolving; one that fails leaves a value the
    // resolver would only misreport.
    let params::Evaluated {
        params,
        computed,
        diagnostics: param_diags,
    } = params::evaluate(&mut ast, &opts.params, &files)?;
    blocking |= param_diags.iter().any(Diagnostic::is_error);
    diagnostics.extend(param_diags);
    // A file whose every line failed to parse is not also "empty".
    let parse_failed = diagnostics.iter().any(|d| d.is_error());
    // Profile files named in the patch are found relative to it.
    let base = std::path::Path::new(&file.name)
        .parent()
        .unwrap_or(std::path::Path::new(""));
    // A file that is not a patch has nothing to resolve: its lines would only add noise.
    let not_patch = diagnostics.iter().any(|d| d.code == Code::NotAPatch);
    let graph = if blocking || not_patch {
        None
    } else {
        let (graph, resolve_diags) = resolve::resolve(&ast, opts, base, &computed);
        diagnostics.extend(
            resolve_diags
                .into_iter()
                .filter(|d| !(parse_failed && d.code == Code::EmptyPatch)),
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
    compiled.params = params;
    compiled.exact_pots = opts.exact_pots;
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
