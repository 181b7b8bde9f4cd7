//! Command-line syntax (clap): plain data, validated later.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Debug, Parser)]
#[command(name = "analog", version, about = "A virtual PACE 231R analog computer")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a patch and print the summary; optionally write CSV, a plot, or compare with a golden trace.
    Run(RunArgs),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    Rk4,
    Heun,
    Euler,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The patch file.
    pub patch: PathBuf,
    /// Set a pot for this run: ID=VALUE, VALUE in 0..1 (repeatable).
    #[arg(long = "pot", value_name = "ID=VALUE", allow_hyphen_values = true)]
    pub pots: Vec<String>,
    /// Problem time to run, in seconds (default: the patch's `run time=`).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub time: Option<f64>,
    /// Integration step, in seconds (default: the patch's `run dt=`).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub dt: Option<f64>,
    /// Output interval, in seconds (default: the patch's `run interval=`, else every step).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub interval: Option<f64>,
    /// Integration method.
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Write the recorder channels as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Draw the recorder channels as a strip chart (.png or .svg).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Compare the run with a golden CSV trace; exit 1 beyond the tolerance.
    #[arg(long, value_name = "GOLDEN.csv")]
    pub expect: Option<PathBuf>,
    /// Tolerance for --expect, as a fraction of each channel's peak |value|.
    #[arg(long, value_name = "X", default_value_t = 1e-3, requires = "expect", allow_hyphen_values = true)]
    pub tol: f64,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}
