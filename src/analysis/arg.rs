//! An analysis argument the patch cannot serve, as data: which argument and why. The CLI
//! names the argument by its flag; the library's own words are plain.

use crate::number::g;
use std::fmt;

/// An argument of an analysis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arg {
    /// The reference channel of a response.
    Input,
    /// The measured channel.
    Output,
    /// The source that drives the response.
    Source,
    /// The lowest frequency.
    From,
    /// The highest frequency.
    To,
    /// The number of frequencies.
    Points,
}

/// What is wrong with an analysis argument.
#[derive(Clone, Debug, PartialEq)]
pub enum ArgError {
    /// `value` of `arg` cannot be used, for `reason`.
    Bad {
        arg: Arg,
        value: String,
        reason: String,
    },
    /// The lowest frequency is above the highest.
    Reversed { from: f64, to: f64 },
}

impl ArgError {
    pub fn bad(arg: Arg, value: impl fmt::Display, reason: impl Into<String>) -> Self {
        ArgError::Bad {
            arg,
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// The message, each argument named by `name` (the CLI passes its flags).
    pub fn describe(&self, name: &dyn Fn(Arg) -> &'static str) -> String {
        match self {
            ArgError::Bad { arg, value, reason } => format!("{} {value}: {reason}", name(*arg)),
            ArgError::Reversed { from, to } => format!(
                "{} {} is above {} {}; give the range low to high",
                name(Arg::From),
                g(*from),
                name(Arg::To),
                g(*to)
            ),
        }
    }
}

/// The library's own words for the arguments.
fn plain(arg: Arg) -> &'static str {
    match arg {
        Arg::Input => "input",
        Arg::Output => "output",
        Arg::Source => "source",
        Arg::From => "from",
        Arg::To => "to",
        Arg::Points => "points",
    }
}

impl fmt::Display for ArgError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.describe(&plain))
    }
}

impl std::error::Error for ArgError {}
