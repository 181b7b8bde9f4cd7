//! The CLI's words for a `SetupError` and an analysis `ArgError`: each setting and argument
//! named by its flag, a step the patch set located at its `run` line.

use crate::analysis::{Arg, ArgError};
use crate::compiler::Compiled;
use crate::error::Error;
use crate::setup::{PotRange, Pots, Quantity, Request, Setup, SetupError};

/// The flag that sets each quantity.
pub fn flag(q: Quantity) -> &'static str {
    match q {
        Quantity::Time => "--time",
        Quantity::Dt => "--dt",
        Quantity::Interval => "--interval",
        Quantity::Timescale => "--timescale",
        Quantity::Pot => "--pot",
    }
}

/// The message, in the flags' words.
pub fn message(e: &SetupError) -> String {
    e.describe(&flag)
}

/// The flag that gives each analysis argument.
pub fn arg_flag(a: Arg) -> &'static str {
    match a {
        Arg::Input => "--input",
        Arg::Output => "--output",
        Arg::Source => "--source",
        Arg::From => "--from",
        Arg::To => "--to",
        Arg::Points => "--points",
        Arg::Dt => "--dt",
    }
}

/// An analysis argument's error, in the flags' words.
pub fn arg_message(e: &ArgError) -> String {
    e.describe(&arg_flag)
}

/// The error to report: located in the patch when the patch set the value.
pub fn error(compiled: &Compiled, e: SetupError) -> Error {
    match e.diagnostic() {
        Some(d) => Error::Patch {
            file: compiled.files.name(d.span.file).to_string(),
            diagnostics: vec![match e {
                SetupError::NotExact { .. } => d,
                _ => d.with_hint("give a smaller `dt=` on the `run` line, or --dt"),
            }],
            files: Box::new(compiled.files.clone()),
        },
        None => Error::Setup(e),
    }
}

/// `Setup::new`, its error ready to report.
pub fn setup(compiled: &Compiled, request: &Request, range: PotRange) -> Result<Setup, Error> {
    Setup::new(compiled, request, range).map_err(|e| error(compiled, e))
}

/// `Setup::stepping`, its error ready to report.
pub fn stepping(compiled: &Compiled, request: &Request, range: PotRange) -> Result<Setup, Error> {
    Setup::stepping(compiled, request, range).map_err(|e| error(compiled, e))
}

/// `Pots::new`, its error ready to report.
pub fn pots(compiled: &Compiled, request: &Request, range: PotRange) -> Result<Pots, Error> {
    Pots::new(compiled, request, range).map_err(|e| error(compiled, e))
}
