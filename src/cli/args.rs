//! Command-line syntax (clap): plain data, validated later.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Debug, Parser)]
#[command(
    name = "analog",
    version,
    about = "A virtual PACE 231R analog computer"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// The machine, for every command: a built-in name (pace231r, the-analog-thing) or a
    /// profile file (a path containing `/` or ending in .toml); replaces the patch's `machine` line.
    #[arg(long, global = true, value_name = "NAME|FILE")]
    pub machine: Option<String>,
    /// Set a parameter of the patch, for every command: NAME=VALUE (repeatable), in place of
    /// its `param` line's value, before the pots and values that use it are computed. One
    /// parameter may take a list NAME=V1,V2,... or a range NAME=FROM:TO:STEP where a --pot
    /// list may (run, linear: one run or model per value, overlaid).
    #[arg(
        long = "param",
        global = true,
        value_name = "NAME=VALUE",
        allow_hyphen_values = true
    )]
    pub params: Vec<String>,
    /// Keep every digit of every pot setting, for every command; by default each setting
    /// (written, computed, --pot, --param) is set as the machine's dials hold it (pace231r:
    /// four digits, 0.0000 to 1.0000).
    #[arg(long, global = true)]
    pub exact_pots: bool,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a patch and print the summary; optionally write CSV, a plot, or compare with a golden trace.
    Run(RunArgs),
    /// Sine sweep, the way the analog computer did it: gain and phase of one channel to another.
    Freq(FreqArgs),
    /// The exact linear model: eigenvalues, stability, exact frequency response.
    Linear(LinearArgs),
    /// Root locus over a pot, and the setting where the patch becomes unstable.
    Roots(RootsArgs),
    /// The problem check: static check, machine inventory and lints; exit 1 on any error.
    Check(CheckArgs),
    /// Draw the patch as an analog-computer circuit diagram (SVG, PNG or Graphviz DOT).
    Diagram(DiagramArgs),
    /// The scaling assistant: amplitude scale factors that put every amplifier's peak in a
    /// band, the patch rewritten to match (--write), and a time scale for the recorder.
    Scale(ScaleArgs),
    /// The front panel in a browser: pots to turn, modes, a live scope, the lamps.
    #[cfg(feature = "panel")]
    Panel(PanelArgs),
}

#[derive(Debug, Args)]
pub struct ScaleArgs {
    /// The patch file.
    pub patch: PathBuf,
    /// Set a pot for the run it scales from: ID=VALUE, VALUE in 0..1 (repeatable; one value
    /// each). The rescaled patch carries these settings as its own.
    #[arg(long = "pot", value_name = "ID=VALUE", allow_hyphen_values = true)]
    pub pots: Vec<String>,
    /// The band the peaks should lie in, in percent of the machine's reference.
    #[arg(long, value_name = "LO..HI", default_value = "30..90")]
    pub target: String,
    /// Write the rescaled patch to FILE (without it: a dry run, the report only).
    #[arg(long, value_name = "FILE")]
    pub write: Option<PathBuf>,
    /// Replace the output file even if it is read-only (its mode is kept).
    #[arg(long)]
    pub force: bool,
}

#[cfg(feature = "panel")]
#[derive(Debug, Args)]
pub struct PanelArgs {
    /// The patch file (watched: saved edits reload the panel; a save writes the pots back).
    pub patch: PathBuf,
    /// The port to listen on (0: any free port).
    #[arg(long, default_value_t = 8231)]
    pub port: u16,
    /// Listen on this address instead of 127.0.0.1 (anyone who can reach it can change the
    /// patch file's pot settings).
    #[arg(long, value_name = "ADDR")]
    pub bind: Option<std::net::IpAddr>,
    /// Do not open the browser.
    #[arg(long)]
    pub no_open: bool,
    /// Start with a pot at this setting: ID=VALUE (repeatable).
    #[arg(long = "pot", value_name = "ID=VALUE", allow_hyphen_values = true)]
    pub pots: Vec<String>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum DiagramFormat {
    Svg,
    Png,
    Dot,
}

#[derive(Debug, Args)]
pub struct DiagramArgs {
    /// The patch file.
    pub patch: PathBuf,
    /// Write the diagram to FILE (.svg, .png, .dot or .gv; `-` or none: standard output).
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// The output format; by default the extension of -o's file, else svg.
    #[arg(long, value_enum)]
    pub format: Option<DiagramFormat>,
    /// Show a pot at this setting: ID=VALUE (repeatable).
    #[arg(long = "pot", value_name = "ID=VALUE", allow_hyphen_values = true)]
    pub pots: Vec<String>,
    /// Draw inside subcircuit instances instead of one box per instance.
    #[arg(long)]
    pub expand: bool,
    /// Replace the output file even if it is read-only (its mode is kept).
    #[arg(long)]
    pub force: bool,
}

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The patch file.
    pub patch: PathBuf,
    /// Set a pot for the static check: ID=VALUE, VALUE in 0..1 (repeatable; one value each).
    #[arg(long = "pot", value_name = "ID=VALUE", allow_hyphen_values = true)]
    pub pots: Vec<String>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Print no report on stdout (--json still prints); errors and warnings go to stderr,
    /// and the exit code says whether the check passed.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The gain axis of a frequency plot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
// Undocumented variants: documented ones would turn `--help` into the long layout.
pub enum GainAxisArg {
    Lin,
    Log,
    Db,
}

/// How `freq` and `linear` draw a frequency response (`--plot`).
#[derive(Debug, Args)]
pub struct ResponsePlotArgs {
    /// The plot's gain axis: lin, log or db (20·log10 gain). Default: log with --log, else
    /// lin. Independent of the frequency spacing.
    #[arg(long, value_enum, value_name = "AXIS", requires = "plot")]
    pub gain_axis: Option<GainAxisArg>,
    /// Plot against ω/ω_m, the frequency relative to ω_m = RAD_S (in rad/s, e.g. 30 for the
    /// thesis patches), instead of hertz. --from/--to and the CSV stay in hertz.
    #[arg(
        long,
        value_name = "RAD_S",
        allow_hyphen_values = true,
        requires = "plot"
    )]
    pub omega: Option<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    Rk4,
    Heun,
    Euler,
    /// The exact discretisation of a linear time-invariant patch.
    Exact,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum OverloadArg {
    Warn,
    Clip,
    Halt,
}

impl From<OverloadArg> for crate::solver::Overload {
    fn from(o: OverloadArg) -> Self {
        match o {
            OverloadArg::Warn => Self::Warn,
            OverloadArg::Clip => Self::Clip,
            OverloadArg::Halt => Self::Halt,
        }
    }
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The patch file.
    pub patch: PathBuf,
    /// Set a pot: ID=VALUE, VALUE in 0..1 (repeatable). One pot may take several values, a
    /// list ID=V1,V2,... or a range ID=FROM:TO:STEP: the patch runs once per value and the
    /// runs are overlaid.
    #[arg(long = "pot", value_name = "ID=VALUE", allow_hyphen_values = true)]
    pub pots: Vec<String>,
    /// Machine time to run, in seconds (default: the patch's `run time=`; with a mode
    /// schedule, the schedule's total).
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
    /// Mode sequence, in machine seconds: e.g. ic=0.5,op=6,hold=1 (overrides the patch's `modes`).
    #[arg(long, value_name = "MODE=S,...", conflicts_with = "repop")]
    pub modes: Option<String>,
    /// Repetitive operation: op=S,ic=S,count=N (overrides the patch's `repop`).
    #[arg(long, value_name = "op=S,ic=S,count=N")]
    pub repop: Option<String>,
    /// Global time scale K: every integrator ×K, the problem runs K times faster in machine time.
    #[arg(long, value_name = "K", allow_hyphen_values = true)]
    pub timescale: Option<f64>,
    /// Pace the run to the wall clock, SPEED machine seconds per second (default 1), and
    /// stream the recorder channels to the terminal; Ctrl-C stops it with the trace so far.
    #[arg(
        long,
        value_name = "SPEED",
        num_args = 0..=1,
        require_equals = true,
        default_missing_value = "1"
    )]
    pub realtime: Option<f64>,
    /// Overloaded amplifiers: warn (lamps only), clip (saturate at ±overload), halt (stop at
    /// the first overload). Default: the patch's `run overload=`, else warn.
    #[arg(long, value_enum)]
    pub overload: Option<OverloadArg>,
    /// Write the recorder channels as CSV (`-`: standard output).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Draw the recorder channels as a strip chart (.png or .svg).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Draw channel Y against channel X in the --plot file instead (the X–Y recorder: phase
    /// portraits, Lissajous figures), one curve per pot value.
    #[arg(long, value_name = "CH_X,CH_Y", requires = "plot")]
    pub xy: Option<String>,
    /// Compare the run with a golden CSV trace; exit 1 beyond the tolerance.
    #[arg(long, value_name = "GOLDEN.csv")]
    pub expect: Option<PathBuf>,
    /// Tolerance for --expect, as a fraction of each channel's peak |value|.
    #[arg(
        long,
        value_name = "X",
        default_value_t = 1e-3,
        requires = "expect",
        allow_hyphen_values = true
    )]
    pub tol: f64,
    /// Print transient measures of each channel: peak, overshoot, half-amplitude time, settling.
    #[arg(long)]
    pub measure: bool,
    /// Measure only this channel (the one drawn by --measure-plot).
    #[arg(long, value_name = "CH", requires = "measure")]
    pub measure_channel: Option<String>,
    /// Overshoot relative to this channel's final value (eq. 42 uses the input, e.g. zdd_g).
    #[arg(long, value_name = "CH", requires = "measure")]
    pub reference: Option<String>,
    /// Write the measures (per channel and pot setting) as CSV (`-`: standard output).
    #[arg(long, value_name = "FILE", requires = "measure")]
    pub measure_csv: Option<PathBuf>,
    /// Plot overshoot and normalised damping time against the swept pot (figure 15).
    #[arg(long, value_name = "FILE", requires = "measure")]
    pub measure_plot: Option<PathBuf>,
    /// Print nothing but errors (and the requested measures).
    #[arg(long, short)]
    pub quiet: bool,
    /// Replace an output file even if it is read-only (its mode is kept).
    #[arg(long)]
    pub force: bool,
}

#[derive(Debug, Args)]
pub struct FreqArgs {
    /// The patch file.
    pub patch: PathBuf,
    /// The recorder channel of the input sinusoid (the reference of gain and phase).
    #[arg(long, value_name = "CH")]
    pub input: String,
    /// The recorder channel whose response is measured.
    #[arg(long, value_name = "CH")]
    pub output: String,
    /// Lowest frequency, in Hz.
    #[arg(long, value_name = "HZ", allow_hyphen_values = true)]
    pub from: f64,
    /// Highest frequency, in Hz.
    #[arg(long, value_name = "HZ", allow_hyphen_values = true)]
    pub to: f64,
    /// Number of frequencies.
    #[arg(long, value_name = "N")]
    pub points: usize,
    /// Space the frequencies logarithmically (and plot the gain on a log scale).
    #[arg(long)]
    pub log: bool,
    /// The sine generator to sweep, when the patch has several.
    #[arg(long, value_name = "ID")]
    pub source: Option<String>,
    /// Set a pot: ID=VALUE, VALUE in 0..1 (repeatable; one value each).
    #[arg(long = "pot", value_name = "ID=VALUE", allow_hyphen_values = true)]
    pub pots: Vec<String>,
    /// Integration step, in seconds (default: the patch's; shortened so a period is whole
    /// steps); the same rules as `run --dt` (at most half of any delay, …).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub dt: Option<f64>,
    /// Write `freq_hz,gain,phase_deg` as CSV (`-`: standard output).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Plot gain and phase against frequency (.png or .svg).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub axes: ResponsePlotArgs,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
    /// Replace an output file even if it is read-only (its mode is kept).
    #[arg(long)]
    pub force: bool,
}

#[derive(Debug, Args)]
pub struct LinearArgs {
    /// The patch file.
    pub patch: PathBuf,
    /// Set a pot: ID=VALUE (repeatable). One pot may take several values, a list
    /// ID=V1,V2,... or a range ID=FROM:TO:STEP: one model (and one response curve) per value.
    #[arg(long = "pot", value_name = "ID=VALUE", allow_hyphen_values = true)]
    pub pots: Vec<String>,
    /// Print the eigenvalues and stability as JSON.
    #[arg(long)]
    pub json: bool,
    /// The recorder channel the response is relative to (with --output, --from, --to,
    /// --points: the exact frequency response of OUTPUT to INPUT).
    #[arg(long, value_name = "CH")]
    pub input: Option<String>,
    /// The recorder channel whose response is computed.
    #[arg(long, value_name = "CH", requires = "input")]
    pub output: Option<String>,
    /// Lowest frequency of the response, in Hz.
    #[arg(
        long,
        value_name = "HZ",
        allow_hyphen_values = true,
        requires = "input"
    )]
    pub from: Option<f64>,
    /// Highest frequency of the response, in Hz.
    #[arg(
        long,
        value_name = "HZ",
        allow_hyphen_values = true,
        requires = "input"
    )]
    pub to: Option<f64>,
    /// Number of frequencies of the response.
    #[arg(long, value_name = "N", requires = "input")]
    pub points: Option<usize>,
    /// Space the frequencies logarithmically.
    #[arg(long)]
    pub log: bool,
    /// The source that drives the response, when the patch has several.
    #[arg(long, value_name = "ID")]
    pub source: Option<String>,
    /// Write `freq_hz,gain,phase_deg` (with a list of pot values: `<pot>,freq_hz,gain,phase_deg`);
    /// `-`: standard output.
    #[arg(long, value_name = "FILE", requires = "input")]
    pub csv: Option<PathBuf>,
    /// Plot gain and phase against frequency, one curve per pot value (.png or .svg).
    #[arg(long, value_name = "FILE", requires = "input")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub axes: ResponsePlotArgs,
    /// Replace an output file even if it is read-only (its mode is kept).
    #[arg(long)]
    pub force: bool,
    /// Print no eigenvalue table or response on stdout (--json still prints); files are
    /// still written, errors still go to stderr.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct RootsArgs {
    /// The patch file.
    pub patch: PathBuf,
    /// The pot to vary and its settings: a range ID=FROM:TO:STEP, a list ID=V1,V2,... or
    /// one value ID=V.
    #[arg(
        long = "pot",
        value_name = "ID=FROM:TO:STEP",
        allow_hyphen_values = true
    )]
    pub pot: String,
    /// Other pots to set first: ID=VALUE (repeatable; one value each).
    #[arg(long = "set", value_name = "ID=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
    /// Let the analysis take settings beyond a pot's 0..1 (a real pot cannot; prints a warning).
    #[arg(long)]
    pub unbounded: bool,
    /// Write `pot,re,im` as CSV (`-`: standard output).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Plot the locus in the s-plane (.png or .svg); framed around the imaginary axis and
    /// the dominant roots unless --xlim/--ylim say otherwise.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// The plot's range of Re s, in 1/s: LO,HI (e.g. -3,0.5).
    #[arg(
        long,
        value_name = "LO,HI",
        allow_hyphen_values = true,
        requires = "plot"
    )]
    pub xlim: Option<String>,
    /// The plot's range of Im s, in 1/s: LO,HI (e.g. -4,4).
    #[arg(
        long,
        value_name = "LO,HI",
        allow_hyphen_values = true,
        requires = "plot"
    )]
    pub ylim: Option<String>,
    /// Replace an output file even if it is read-only (its mode is kept).
    #[arg(long)]
    pub force: bool,
    /// Print no locus table or stability limit on stdout; files are still written, errors
    /// still go to stderr.
    #[arg(long, short)]
    pub quiet: bool,
}
