//! The errors the library returns to its edge, each with the exit code the CLI uses.

use crate::diagnostic::Diagnostic;
use crate::source::SourceMap;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum Error {
    /// The patch has errors; the diagnostics say where.
    #[error("{count} error(s) in {file}", count = .diagnostics.iter().filter(|d| d.is_error()).count())]
    Patch {
        file: String,
        diagnostics: Vec<Diagnostic>,
        /// The files and subcircuit instances the diagnostics' spans point into.
        files: Box<SourceMap>,
    },
    /// A bad command-line value or an unreadable input.
    #[error("{0}")]
    Input(String),
    /// A setting that cannot be used (the CLI words it with its flags).
    #[error("{0}")]
    Setup(#[from] crate::setup::SetupError),
    /// An analysis argument the patch cannot serve (the CLI names it by its flag).
    #[error("{0}")]
    Arg(#[from] crate::analysis::ArgError),
    /// An output could not be written.
    #[error("{0}")]
    Output(String),
    /// The simulation went non-finite or diverged.
    #[error("{0}")]
    Diverged(String),
}

impl Error {
    pub fn io(path: &str, e: std::io::Error) -> Self {
        Error::Input(format!("{path}: {e}"))
    }

    /// Exit codes: 2 bad input, 3 simulation fault, 4 output failure (1 is a failed `--expect`).
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Patch { .. } | Error::Input(_) | Error::Setup(_) | Error::Arg(_) => 2,
            Error::Diverged(_) => 3,
            Error::Output(_) => 4,
        }
    }
}
