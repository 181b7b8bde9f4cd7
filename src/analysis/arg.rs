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
    /// The nominal step of a sweep.
    Dt,
}

/// What would shorten a sweep point that takes too many steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shorten {
    /// A higher lowest frequency (a low one needs many slow cycles), or a longer step.
    LowFrequency,
    /// A lower highest frequency (a high one needs a step shorter than the nominal one).
    HighFrequency,
    /// A longer step.
    Step,
}

/// What is wrong with an analysis argument.
#[derive(Clone, Debug, PartialEq)]
pub enum ArgError {
    /// `value` of `arg` cannot be used, for `reason`.
    Bad {
        /// The argument.
        arg: Arg,
        /// The value given, as written.
        value: String,
        /// Why it cannot be used.
        reason: String,
    },
    /// The lowest frequency is above the highest.
    Reversed {
        /// The lowest frequency.
        from: f64,
        /// The highest frequency.
        to: f64,
    },
    /// Several candidates and none chosen: `arg` must say which.
    Choose {
        /// The argument that must choose.
        arg: Arg,
        /// The candidates, in words.
        reason: String,
    },
    /// A sweep point at `freq_hz` would take `steps` steps of `step` s over `time` s.
    PointTooLong {
        /// The point's frequency.
        freq_hz: f64,
        /// The steps it would take.
        steps: f64,
        /// The problem seconds it would run.
        time: f64,
        /// The step, in seconds.
        step: f64,
        /// What would shorten it.
        fix: Shorten,
    },
}

impl ArgError {
    /// `value` of `arg` cannot be used, for `reason`.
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
            ArgError::Choose { arg, reason } => format!("{reason}; choose one with {}", name(*arg)),
            ArgError::PointTooLong {
                freq_hz,
                steps,
                time,
                step,
                fix,
            } => {
                let fix = match fix {
                    Shorten::LowFrequency => format!(
                        "a higher {} (a low frequency needs many slow cycles) or a longer {}",
                        name(Arg::From),
                        name(Arg::Dt)
                    ),
                    Shorten::HighFrequency => format!(
                        "a lower {} (a high frequency needs a step shorter than {})",
                        name(Arg::To),
                        name(Arg::Dt)
                    ),
                    Shorten::Step => format!("a longer {}", name(Arg::Dt)),
                };
                format!(
                    "the point at {} Hz could take {steps:.3e} steps ({} s of problem time at a step of {} s); \
                     the limit is 1e9: use {fix}",
                    g(*freq_hz),
                    g(time.round()),
                    g(*step),
                )
            }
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
        Arg::Dt => "dt",
    }
}

impl fmt::Display for ArgError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.describe(&plain))
    }
}

impl std::error::Error for ArgError {}
