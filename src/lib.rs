//! analog: a virtual PACE 231R analog computer.
//!
//! Text → [`parser`] (AST with spans) → [`compiler`] (resolved graph, ordered equations)
//! → [`Program`] (flat ops over slots) → [`solver`] (fixed-step run) → traces.
//!
//! The front door is re-exported here: load a patch ([`SourceFile`]), [`compile`] it, resolve
//! the settings ([`Request`] → [`Setup`]), [`run`] it into a [`Trace`] (or [`record`] it into
//! any [`Record`]), [`linearise`] it, [`sweep`] its frequency response, find its [`roots`],
//! [`measure`] a step response, [`check()`] it statically, and [`render`] the [`Diagnostic`]s of
//! an [`Error`]. The modules below are the stages themselves, public for the tests and tools
//! that look inside one.
//!
//! ```
//! use analog::{compile, run, PotRange, Request, Setup, SourceFile};
//!
//! // An integrator fed −REF (−100 V) through pot Q01 = 0.5: its output ramps at 50 V/s.
//! let patch = SourceFile::new(
//!     "ramp.patch",
//!     "pot Q01 <- -REF setting=0.5\nintegrator A01 <- Q01\nrecord v <- A01\n",
//! );
//! let mut compiled = compile(&patch)?;
//! let request = Request { time: Some(1.0), ..Request::default() };
//! let setup = Setup::new(&compiled, &request, PotRange::Machine)?;
//! let trace = run(&mut compiled, &setup)?.trace;
//! let v = trace.column("v").unwrap();
//! assert!((v.last().unwrap().abs() - 50.0).abs() < 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![deny(missing_docs)]

pub mod analysis;
pub mod check;
#[cfg(feature = "cli")]
mod cli;
pub mod code;
pub mod compiler;
pub mod diagnostic;
pub mod diagram;
pub mod elements;
pub mod error;
pub mod golden;
mod ir;
pub mod machine;
pub mod modes;
mod number;
pub mod output;
#[cfg(feature = "panel")]
mod panel;
pub mod parser;
mod program;
#[cfg(feature = "cli")]
mod realtime;
pub mod scale;
pub mod setup;
pub mod simulate;
pub mod solver;
pub mod source;
pub mod span;
mod suggest;
pub mod trace;

pub use analysis::linear::{linearise, LinearModel};
pub use analysis::measure::{measure, Measures};
pub use analysis::{roots, sweep};
pub use check::{check, Report};
pub use compiler::{compile, compile_with, Compiled, Options};
pub use diagnostic::{render, Diagnostic};
pub use error::Error;
pub use program::Program;
pub use setup::{PotRange, Request, Setup, SetupError};
pub use simulate::{record, run, Run};
pub use solver::{Method, Outcome, Sink};
pub use source::{SourceFile, SourceMap};
pub use trace::{Record, Trace};

/// The `analog` command line: reads `std::env::args`, runs the command and returns the
/// process's exit code. What the `analog` binary calls; needs the default feature `cli`.
#[cfg(feature = "cli")]
pub use cli::main as cli_main;
