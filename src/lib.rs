//! analog: a virtual PACE 231R analog computer.
//!
//! Text → [`parser`] (AST with spans) → [`compiler`] (resolved graph, ordered equations)
//! → [`program::Program`] (flat ops over slots) → [`solver`] (fixed-step run) → traces.

pub mod analysis;
pub mod check;
#[cfg(feature = "cli")]
pub mod cli;
pub mod code;
pub mod compiler;
pub mod diagnostic;
pub mod diagram;
pub mod elements;
pub mod error;
pub mod golden;
pub mod ir;
pub mod machine;
pub mod modes;
pub mod number;
pub mod output;
pub mod parser;
pub mod program;
pub mod realtime;
pub mod setup;
pub mod simulate;
pub mod solver;
pub mod source;
pub mod span;
pub mod suggest;
pub mod trace;
