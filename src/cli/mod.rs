//! The command-line edge: parse arguments, call the library, render results and errors.

mod args;
mod run;

use crate::diagnostic;
use crate::error::Error;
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
    let result = match cli.command {
        args::Command::Run(a) => run::run(&a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            report(&e);
            e.exit_code()
        }
    }
}

/// Prints an error to stderr; patch errors with their source lines.
pub fn report(e: &Error) {
    report_in(e, None)
}

pub fn report_in(e: &Error, file: Option<&SourceFile>) {
    let color = std::io::stderr().is_terminal();
    match (e, file) {
        (Error::Patch { diagnostics, .. }, Some(f)) => {
            eprint!("{}", diagnostic::render(f, diagnostics, color));
            eprintln!("error: {e}");
        }
        _ => eprintln!("error: {e}"),
    }
}

/// Loads and compiles a patch, printing its diagnostics (errors and warnings) on stderr.
pub fn load(path: &std::path::Path) -> Result<(SourceFile, crate::compiler::Compiled), (Error, Option<SourceFile>)> {
    let file = SourceFile::load(path).map_err(|e| (e, None))?;
    match crate::compiler::compile(&file) {
        Ok(c) => {
            if !c.warnings.is_empty() {
                eprint!("{}", diagnostic::render(&file, &c.warnings, std::io::stderr().is_terminal()));
            }
            Ok((file, c))
        }
        Err(e) => Err((e, Some(file))),
    }
}
