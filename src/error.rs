//! The errors the library returns to its edge, each with the exit code the CLI uses.

use crate::diagnostic::Diagnostic;
use crate::source::SourceMap;
use std::io;
use thiserror::Error;

#[derive(Debug, Error)]
/// Everything the library can fail with: a bad patch, input, output, setting or run.
pub enum Error {
    /// The patch has errors; the diagnostics say where.
    #[error("{count} error(s) in {file}", count = .diagnostics.iter().filter(|d| d.is_error()).count())]
    Patch {
        /// The patch file's name, as given.
        file: String,
        /// Every diagnostic of the compile, errors and warnings, in source order.
        diagnostics: Vec<Diagnostic>,
        /// The files and subcircuit instances the diagnostics' spans point into.
        files: Box<SourceMap>,
    },
    /// A bad command-line value or setting.
    #[error("{0}")]
    Input(String),
    /// An input file (a patch, a golden trace) that cannot be read, or is not what it must be;
    /// `line` and `column` (1-based) where the problem is in it.
    #[error("{path}{}: {problem}", place(*.line, *.column))]
    File {
        /// The input file, as given.
        path: String,
        /// The 1-based line of the problem, where it has one.
        line: Option<usize>,
        /// The 1-based column of the problem, where it has one.
        column: Option<usize>,
        /// What is wrong with the file.
        problem: FileProblem,
    },
    /// An output could not be written: `path` as given, `link` the file it leads to when it
    /// is a symbolic link.
    #[error("{path}{}: {problem}", .link.as_ref().map(|l| format!(" (a link to {l})")).unwrap_or_default())]
    Output {
        /// The output path, as given.
        path: String,
        /// The file a symbolic link at `path` leads to.
        link: Option<String>,
        /// Why it could not be written.
        problem: OutputProblem,
    },
    /// A setting that cannot be used (the CLI words it with its flags).
    #[error("{0}")]
    Setup(#[from] crate::setup::SetupError),
    /// An analysis argument the patch cannot serve (the CLI names it by its flag).
    #[error("{0}")]
    Arg(#[from] crate::analysis::ArgError),
    /// A parameter the caller set (`compiler::Options::params`) that the patch does not
    /// declare (the CLI names the flag).
    #[error("the patch declares no parameter `{name}`{}", unknown_param_hint(.suggestion, .declared))]
    UnknownParam {
        /// The name given.
        name: String,
        /// The declared name it is closest to, if any.
        suggestion: Option<String>,
        /// Every parameter the patch declares, sorted.
        declared: Vec<String>,
    },
    /// The simulation went non-finite or diverged.
    #[error("{0}")]
    Diverged(String),
}

/// The end of an unknown-parameter message: a did-you-mean, else what is declared.
fn unknown_param_hint(suggestion: &Option<String>, declared: &[String]) -> String {
    match (suggestion, declared) {
        (Some(s), _) => format!("; did you mean `{s}`?"),
        (None, []) => " (it declares none)".to_string(),
        (None, d) => format!(" (it declares {})", d.join(", ")),
    }
}

/// What is wrong with an input file.
#[derive(Debug, Error)]
pub enum FileProblem {
    /// The system refused it (missing, unreadable); [`io::Error::kind`] says how.
    #[error("{0}")]
    Io(#[from] io::Error),
    #[error("is a directory, not a patch file")]
    /// A directory where a patch file was expected.
    Directory,
    #[error("{bytes} bytes is over the {limit_mib} MiB limit for a patch file")]
    /// A file larger than `source::MAX_PATCH_BYTES`.
    TooLarge {
        /// The file's size.
        bytes: u64,
        /// The limit, in MiB.
        limit_mib: u64,
    },
    #[error("looks like a binary file (it contains NUL bytes), not a patch")]
    /// A file with NUL bytes.
    Binary,
    #[error("not valid UTF-8 text; save the patch as UTF-8")]
    /// A file that is not UTF-8 text.
    NotUtf8,
    /// A CSV the reader cannot parse (unequal rows, a read error).
    #[error("{0}")]
    Csv(#[from] csv::Error),
    #[error("the first column must be `t` (a trace as `analog run` records it)")]
    /// A trace CSV whose first column is not `t`.
    NoTimeColumn,
    #[error("`{0}` is not a number")]
    /// A CSV field that does not parse as a number.
    NotANumber(String),
}

/// Why an output could not be written.
#[derive(Debug, Error)]
pub enum OutputProblem {
    /// The system refused a write, a sync or a rename; [`io::Error::kind`] says how.
    #[error("{0}")]
    Io(#[from] io::Error),
    #[error("too many levels of symbolic links")]
    /// A symbolic link that leads back to itself.
    LinkLoop,
    #[error("the directory {0} does not exist")]
    /// The directory the output would go into does not exist.
    NoDirectory(String),
    #[error("is a directory; name a file to write")]
    /// A directory where a file was to be written.
    Directory,
    /// A read-only file without `--force`; `mode` its permission bits (on Unix).
    #[error("the file is read-only{}; it is left as it is", .mode.map(|m| format!(" (mode {m:04o})")).unwrap_or_default())]
    /// A read-only file the caller did not allow to be replaced.
    ReadOnly {
        /// The permission bits, on Unix.
        mode: Option<u32>,
    },
    #[error("cannot create a file in {dir}: {source}")]
    /// The temporary file beside the output could not be created in `dir`.
    CreateIn {
        /// The directory of the output.
        dir: String,
        /// What the system said.
        source: io::Error,
    },
    /// The CSV writer failed for another reason than I/O.
    #[error("{0}")]
    Csv(#[from] csv::Error),
    #[error("{0}")]
    /// The plot font could not be loaded.
    Font(String),
    #[error("cannot draw the plot: {0}")]
    /// The plotting backend failed.
    Draw(String),
    /// A report that could not be encoded (JSON).
    #[error("{0}")]
    Encode(String),
}

/// `:line` or `:line:column`, after a file name.
fn place(line: Option<usize>, column: Option<usize>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!(":{l}:{c}"),
        (Some(l), None) => format!(":{l}"),
        _ => String::new(),
    }
}

impl Error {
    /// An input file the system refused.
    pub fn io(path: &str, e: io::Error) -> Self {
        Error::file(path, None, FileProblem::Io(e))
    }

    /// A problem with the input file `path`, at `line` where it has one.
    pub fn file(path: &str, line: Option<usize>, problem: FileProblem) -> Self {
        Error::File {
            path: path.to_string(),
            line,
            column: None,
            problem,
        }
    }

    /// An output `path` could not be written.
    pub fn output(path: impl Into<String>, problem: impl Into<OutputProblem>) -> Self {
        Error::Output {
            path: path.into(),
            link: None,
            problem: problem.into(),
        }
    }

    /// Exit codes: 2 bad input, 3 simulation fault, 4 output failure (1 is a failed `--expect`).
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Patch { .. }
            | Error::Input(_)
            | Error::File { .. }
            | Error::Setup(_)
            | Error::UnknownParam { .. }
            | Error::Arg(_) => 2,
            Error::Diverged(_) => 3,
            Error::Output { .. } => 4,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The typed errors read as the messages the CLI's tests pin.
    #[test]
    fn typed_errors_render_as_before() {
        let e = Error::io("no/such.patch", io::Error::from(io::ErrorKind::NotFound));
        assert_eq!(e.to_string(), "no/such.patch: entity not found");
        let e = Error::file("l.patch", Some(3), FileProblem::NotUtf8);
        assert_eq!(
            e.to_string(),
            "l.patch:3: not valid UTF-8 text; save the patch as UTF-8"
        );
        let e = Error::File {
            path: "g.csv".into(),
            line: Some(7),
            column: Some(2),
            problem: FileProblem::NotANumber("x".into()),
        };
        assert_eq!(e.to_string(), "g.csv:7:2: `x` is not a number");
        let e = Error::Output {
            path: "g.csv".into(),
            link: Some("data/g.csv".into()),
            problem: OutputProblem::ReadOnly { mode: Some(0o444) },
        };
        assert_eq!(
            e.to_string(),
            "g.csv (a link to data/g.csv): the file is read-only (mode 0444); it is left as it \
             is"
        );
        assert_eq!(e.exit_code(), 4);
        let e = Error::output("nodir/o.csv", OutputProblem::NoDirectory("nodir".into()));
        assert_eq!(
            e.to_string(),
            "nodir/o.csv: the directory nodir does not exist"
        );
    }
}
