//! One run of a compiled patch with a resolved [`Setup`]: set the pots, run into a trace
//! ([`run`]) or stream the rows into any [`Record`] ([`record`]). Shared by every command that
//! runs a patch.

use crate::compiler::Compiled;
use crate::error::Error;
use crate::modes::{self, Schedule, Timing};
use crate::setup::Setup;
use crate::solver::{self, Discard, Outcome, Overload, RunConfig, RunReport, Sink, State};
use crate::trace::{ChannelMeta, Record, Tally, Trace};

/// The finished run; `trace` is what it was recorded into: a whole [`Trace`] from [`run`],
/// nothing (`()`) from [`record`], whose caller keeps its own recorder.
#[derive(Clone, Debug)]
pub struct Run<T = Trace> {
    /// `config.time` is the whole run in machine seconds.
    pub config: RunConfig,
    /// The overload policy the run used.
    pub overload: Overload,
    /// What the rows were recorded into.
    pub trace: T,
    /// Per-channel min/max/final and the last row, kept as the rows arrived.
    pub tally: Tally,
    /// Per-amplifier overload statistics and how the run ended.
    pub report: RunReport,
    /// Pot settings in effect, in patch order.
    pub pots: Vec<(String, f64)>,
    /// The pots whose setting the machine's dials rounded, with the setting asked for.
    pub asked: Vec<(String, f64)>,
    /// Warnings about the settings (from the `Setup`), for the caller to show.
    pub warnings: Vec<String>,
    /// The mode schedule the run followed, if the patch or the request gave one.
    pub schedule: Option<Schedule>,
    /// The time scale K: problem seconds per machine second of OP.
    pub timescale: f64,
}

impl<T> Run<T> {
    /// Problem seconds computed: the OP time times the time scale.
    pub fn problem_time(&self) -> f64 {
        let op = match &self.schedule {
            None => self.config.time,
            Some(Schedule::Sequence(s)) => s
                .iter()
                .filter(|s| s.mode == modes::Mode::Op)
                .map(|s| s.duration)
                .sum(),
            Some(Schedule::RepOp {
                op, count: Some(n), ..
            }) => *n as f64 * op,
            // Stopped: the whole repetitions before the last, and the last one's OP so far.
            Some(Schedule::RepOp {
                op, count: None, ..
            }) => match self.tally.last_rep {
                Some(r) => (r - 1) as f64 * op + self.tally.last_time.unwrap_or(0.0),
                None => 0.0,
            },
        };
        op * self.timescale
    }
}

/// Sets the pots, prepares the program and runs it through its modes into a trace.
pub fn run(compiled: &mut Compiled, setup: &Setup) -> Result<Run, Error> {
    run_live(compiled, setup, &mut Discard)
}

/// As [`run`], also streaming every recorded row to `live` at its machine time (a real-time
/// display); `live.done()` stops the run early with the trace so far.
pub fn run_live(
    compiled: &mut Compiled,
    setup: &Setup,
    live: &mut impl Sink,
) -> Result<Run, Error> {
    let mut trace = Trace::new(channel_meta(compiled));
    let run = record(compiled, setup, &mut trace, live)?;
    Ok(run.with(trace))
}

/// As [`run_live`], the rows streamed into `out` as they are computed and kept nowhere else:
/// memory stays bounded by what `out` keeps. `out.done()` (a failed output) stops the run
/// early, like `live.done()`.
pub fn record(
    compiled: &mut Compiled,
    setup: &Setup,
    out: &mut impl Record,
    live: &mut impl Sink,
) -> Result<Run<()>, Error> {
    setup.apply(compiled)?;
    let mut config = *setup.config();
    let schedule = setup.schedule().cloned();
    let overload = setup.overload();
    let timing = Timing {
        dt: config.dt,
        every: config.every,
        method: config.method,
        timescale: compiled.timescale(),
        overload,
    };
    let mut tally = Tally::default();
    // A recorder of the lamps gets a copy whose samples carry the amplifiers too.
    let lamped = match out.lamps() {
        true => Some(compiled.lamp_program()?),
        false => None,
    };
    let (report, reached) = modes::run_schedule(
        lamped.as_ref().unwrap_or(&compiled.program),
        &timing,
        schedule.as_ref(),
        config.time,
        &mut (&mut tally, &mut *out),
        live,
    );
    if live.done() || out.done() {
        // Stopped early: the run is as long as it went.
        config.time = reached;
    }
    let pots = compiled
        .pots
        .iter()
        .map(|p| (p.id.clone(), compiled.program.params[p.param]))
        .collect();
    Ok(Run {
        config,
        overload,
        trace: (),
        tally,
        report,
        pots,
        asked: setup.pots().asked(compiled),
        warnings: setup.warnings().to_vec(),
        schedule,
        timescale: timing.timescale,
    })
}

impl Run<()> {
    /// This run with what it was recorded into.
    pub fn with<T>(self, trace: T) -> Run<T> {
        Run {
            config: self.config,
            overload: self.overload,
            trace,
            tally: self.tally,
            report: self.report,
            pots: self.pots,
            asked: self.asked,
            warnings: self.warnings,
            schedule: self.schedule,
            timescale: self.timescale,
        }
    }
}

/// The recorder channels of a compiled patch (name, unit, label), in patch order.
pub fn channel_meta(compiled: &Compiled) -> Vec<ChannelMeta> {
    compiled
        .graph
        .channels
        .iter()
        .map(|c| ChannelMeta {
            name: c.name.clone(),
            unit: c.unit.clone(),
            label: c.label.clone(),
        })
        .collect()
}

/// Runs into a caller's sink only, as a single OP for the run's time (benchmarks; the mode
/// schedule and the trace are left out — a live display uses [`run_live`]).
pub fn run_single_op(
    compiled: &mut Compiled,
    setup: &Setup,
    sink: &mut impl Sink,
) -> Result<RunReport, Error> {
    setup.apply(compiled)?;
    let p = &compiled.program;
    Ok(solver::solve_with_policy(
        p,
        setup.config(),
        &mut State::initial(p),
        sink,
        setup.overload(),
    ))
}

impl<T> Run<T> {
    /// `HALT: A22 overloaded (+100 V) at t = 1.2345 s` when the halt policy stopped the run.
    pub fn halt(&self, compiled: &Compiled) -> Option<String> {
        let Outcome::Halted { monitor, t, value } = self.report.outcome else {
            return None;
        };
        Some(format!(
            "HALT: {} overloaded ({:+} V) at t = {} s",
            compiled.amplifiers.get(monitor).map_or("?", String::as_str),
            value.signum() * compiled.program.overload,
            crate::number::format_time(t)
        ))
    }
}
