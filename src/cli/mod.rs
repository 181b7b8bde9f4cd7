//! The command-line edge: parse arguments, call the library, render results and errors.

/// `println!` for the report: a closed standard output ends it quietly instead of panicking
/// (see `output::stdout`).
macro_rules! outln {
    () => {
        $crate::output::stdout::report(format_args!("\n"))
    };
    ($($arg:tt)*) => {
        $crate::output::stdout::report(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` for the report.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::output::stdout::report(format_args!($($arg)*))
    };
}

/// `eprintln!` that a closed standard error cannot turn into a panic.
macro_rules! errln {
    ($($arg:tt)*) => {
        $crate::output::stdout::warn(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `eprint!` likewise.
macro_rules! err {
    ($($arg:tt)*) => {
        $crate::output::stdout::warn(format_args!($($arg)*))
    };
}

mod args;
mod check;
mod diagram;
mod freq;
mod linear;
mod outputs;
#[cfg(feature = "panel")]
mod panel;
mod pots;
mod roots;
mod run;
mod scale;
mod schedule;
mod setup;
mod signals;
mod sweep;

use crate::compiler::{Compiled, Options};
use crate::diagnostic;
use crate::error::Error;
use crate::machine::Machine;
use crate::source::SourceFile;
use clap::Parser;
use std::io::IsTerminal;

pub use args::Cli;

/// Runs the CLI and returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { 2 } else { 0 };
        }
    };
    // `--machine` is one option of every command, resolved once and handed to each.
    let machine = match cli.machine.as_deref().map(machine) {
        None => None,
        Some(Ok(m)) => Some(m),
        Some(Err(e)) => {
            report(&e);
            return 2;
        }
    };
    let params = match pots::plan(pots::PARAM, &cli.params) {
        Ok(p) => p,
        Err(e) => {
            report(&e);
            return 2;
        }
    };
    let env = Env {
        machine,
        params,
        exact_pots: cli.exact_pots,
    };
    let _ = signals::install();
    let result = match cli.command {
        args::Command::Run(a) => run::run(&a, &env),
        args::Command::Freq(a) => freq::freq(&a, &env),
        args::Command::Linear(a) => linear::linear(&a, &env),
        args::Command::Roots(a) => roots::roots(&a, &env),
        args::Command::Check(a) => check::check(&a, &env),
        args::Command::Diagram(a) => diagram::diagram(&a, &env),
        args::Command::Scale(a) => scale::scale(&a, &env),
        #[cfg(feature = "panel")]
        args::Command::Panel(a) => panel::panel(&a, &env),
    };
    // A report that could not be shown (other than to a closed pipe) is an output failure,
    // unless the command failed already.
    let result = result.and_then(|code| crate::output::stdout::finish().map(|()| code));
    match result {
        Ok(code) => code,
        Err(e) => {
            report(&e);
            e.exit_code()
        }
    }
}

/// Prints an error to stderr, a patch's located diagnostics first with their source lines.
pub fn report(e: &Error) {
    err!("{}", describe(e, std::io::stderr().is_terminal()));
}

/// An error as `report` prints it (the panel shows the same text, without colour).
pub(crate) fn describe(e: &Error, color: bool) -> String {
    match e {
        Error::Patch {
            diagnostics, files, ..
        } => format!(
            "{}error: {e}\n",
            diagnostic::render(files, diagnostics, color)
        ),
        Error::Setup(s) => format!("error: {}\n", setup::message(s)),
        Error::Arg(a) => format!("error: {}\n", setup::arg_message(a)),
        Error::UnknownParam { name, .. } => format!("error: {} {name}: {e}\n", pots::PARAM),
        Error::Output {
            problem: crate::error::OutputProblem::ReadOnly { .. },
            ..
        } => format!("error: {e} — add --force to replace it\n"),
        _ => format!("error: {e}\n"),
    }
}

/// The `--machine` value: a built-in name or a profile file.
fn machine(value: &str) -> Result<Machine, Error> {
    crate::machine::select(value).map_err(|e| {
        if crate::machine::is_file_name(value) {
            Error::Input(e)
        } else {
            Error::Input(format!("--machine {value}: {e}"))
        }
    })
}

/// What every command takes besides its own arguments: the `--machine` and the `--param`s.
pub struct Env {
    /// The `--machine` machine, if one was given.
    pub machine: Option<Machine>,
    /// The `--param` values (at most one a list).
    pub params: pots::PotPlan,
    /// `--exact-pots`: every digit of every pot setting kept.
    pub exact_pots: bool,
}

impl Env {
    /// How the command compiles with `params` for the patch's parameters: on the
    /// `--machine` machine when one was given.
    pub fn options(&self, params: Vec<(String, f64)>) -> Options {
        Options {
            machine: self.machine.clone(),
            params,
            exact_pots: self.exact_pots,
            ..Options::default()
        }
    }

    /// The `--param` values of a command that takes one value of each.
    pub fn params(&self) -> Result<Vec<(String, f64)>, Error> {
        match &self.params.swept {
            None => Ok(self.params.fixed.clone()),
            Some((name, values)) => {
                let list: Vec<String> = values.iter().map(|v| crate::number::g(*v)).collect();
                Err(Error::Input(format!(
                    "{} {name}={}: this command takes one value of each parameter, e.g. {} {name}={}",
                    pots::PARAM,
                    list.join(","),
                    pots::PARAM,
                    list[0]
                )))
            }
        }
    }
}

/// Loads and compiles a patch with one value of each `--param` (see [`load_with`]).
pub fn load(path: &std::path::Path, env: &Env) -> Result<(SourceFile, Compiled), Error> {
    load_with(path, env, env.params()?, true)
}

/// Loads and compiles a patch (the files it includes are read relative to it, see
/// `compiler::include`) with `params` for its parameters, printing its warnings (when
/// `warn`) with their source lines — in whichever file each lies — on stderr; its errors
/// come back for `report`.
pub fn load_with(
    path: &std::path::Path,
    env: &Env,
    params: Vec<(String, f64)>,
    warn: bool,
) -> Result<(SourceFile, Compiled), Error> {
    let file = SourceFile::load(path)?;
    let c = compile(&file, &env.options(params))?;
    if warn && !c.warnings.is_empty() {
        let color = std::io::stderr().is_terminal();
        err!("{}", diagnostic::render(&c.files, &c.warnings, color));
    }
    Ok((file, c))
}

/// Compiles a loaded patch as every command does; an error carries every diagnostic of the
/// file, including what `check` finds past a recoverable error (the patch's own timing).
pub(crate) fn compile(file: &SourceFile, options: &Options) -> Result<Compiled, Error> {
    match crate::compiler::compile_with(file, options) {
        Ok(c) => Ok(c),
        // `report` renders the diagnostics where the error ends the command; they include
        // what `check` finds past a recoverable error (the patch's own timing), so every
        // command reports every error of the file.
        Err(Error::Patch {
            file: name,
            mut diagnostics,
            files,
        }) => {
            if let Ok((c, _)) = crate::compiler::compile_lenient(file, options) {
                diagnostics.extend(crate::check::timing_errors(&c));
            }
            Err(Error::Patch {
                file: name,
                diagnostics,
                files,
            })
        }
        Err(e) => Err(e),
    }
}
