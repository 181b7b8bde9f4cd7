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
mod schedule;
mod setup;
mod signals;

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
    let machine = machine.as_ref();
    let _ = signals::install();
    let result = match cli.command {
        args::Command::Run(a) => run::run(&a, machine),
        args::Command::Freq(a) => freq::freq(&a, machine),
        args::Command::Linear(a) => linear::linear(&a, machine),
        args::Command::Roots(a) => roots::roots(&a, machine),
        args::Command::Check(a) => check::check(&a, machine),
        args::Command::Diagram(a) => diagram::diagram(&a, machine),
        #[cfg(feature = "panel")]
        args::Command::Panel(a) => panel::panel(&a, machine),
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

/// How every command compiles: on the `--machine` machine when one was given.
pub fn options(machine: Option<&Machine>) -> Options {
    Options {
        machine: machine.cloned(),
        ..Options::default()
    }
}

/// Loads and compiles a patch (the files it includes are read relative to it, see
/// `compiler::include`), printing its warnings with their source lines — in whichever file
/// each lies — on stderr; its errors come back for `report`.
pub fn load(
    path: &std::path::Path,
    machine: Option<&Machine>,
) -> Result<(SourceFile, Compiled), Error> {
    let file = SourceFile::load(path)?;
    let c = compile(&file, machine)?;
    if !c.warnings.is_empty() {
        let color = std::io::stderr().is_terminal();
        err!("{}", diagnostic::render(&c.files, &c.warnings, color));
    }
    Ok((file, c))
}

/// Compiles a loaded patch as every command does; an error carries every diagnostic of the
/// file, including what `check` finds past a recoverable error (the patch's own timing).
pub(crate) fn compile(file: &SourceFile, machine: Option<&Machine>) -> Result<Compiled, Error> {
    let options = options(machine);
    match crate::compiler::compile_with(file, &options) {
        Ok(c) => Ok(c),
        // `report` renders the diagnostics where the error ends the command; they include
        // what `check` finds past a recoverable error (the patch's own timing), so every
        // command reports every error of the file.
        Err(Error::Patch {
            file: name,
            mut diagnostics,
            files,
        }) => {
            if let Ok((c, _)) = crate::compiler::compile_lenient(file, &options) {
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
