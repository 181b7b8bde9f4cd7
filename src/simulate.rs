//! One run of a compiled patch with the user's settings: validate the timing, set the pots,
//! run into a trace ([`run`]) or stream the rows into any [`Record`] ([`record`]). Shared by
//! every command that runs a patch.

use crate::code::Code;
use crate::compiler::Compiled;
use crate::diagnostic::Diagnostic;
use crate::error::Error;
use crate::modes::{self, Schedule, Timing};
use crate::number::g;
use crate::solver::{self, Discard, Method, Outcome, Overload, RunConfig, RunReport, Sink, State};
use crate::trace::{ChannelMeta, Record, Tally, Trace};

/// What the user asked for; `None` keeps the patch's own `run` settings.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Settings {
    pub pots: Vec<(String, f64)>,
    /// Machine seconds to run; with a mode schedule it must equal the schedule's total.
    pub time: Option<f64>,
    pub dt: Option<f64>,
    pub interval: Option<f64>,
    pub method: Option<Method>,
    /// Global time scale (every integrator × K); `None` keeps the patch's `run timescale=`.
    pub timescale: Option<f64>,
    /// A mode sequence or rep-op replacing the patch's `modes`/`repop` line.
    pub schedule: Option<Schedule>,
    /// Overload policy (default: the patch's `run overload=`, else warn).
    pub overload: Option<Overload>,
}

/// The finished run; `trace` is what it was recorded into: a whole [`Trace`] from [`run`],
/// nothing (`()`) from [`record`], whose caller keeps its own recorder.
#[derive(Clone, Debug)]
pub struct Run<T = Trace> {
    /// `config.time` is the whole run in machine seconds.
    pub config: RunConfig,
    pub overload: Overload,
    pub trace: T,
    /// Per-channel min/max/final and the last row, kept as the rows arrived.
    pub tally: Tally,
    pub report: RunReport,
    /// Pot settings in effect, in patch order.
    pub pots: Vec<(String, f64)>,
    pub warnings: Vec<String>,
    pub schedule: Option<Schedule>,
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

fn positive(name: &str, v: f64) -> Result<f64, Error> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::Input(format!(
            "{name} must be a positive number of seconds, not {}",
            g(v)
        )))
    }
}

/// Resolves the timing against the patch defaults. Returns the config and any warnings.
pub fn config(compiled: &Compiled, s: &Settings) -> Result<(RunConfig, Vec<String>), Error> {
    let d = &compiled.graph.run;
    let schedule = schedule(compiled, s);
    let time = match (schedule, s.time) {
        (None, t) => positive("--time", t.unwrap_or(d.time))?,
        (Some(sch), Some(t)) if sch.endless() => {
            return Err(Error::Input(format!(
                "--time {}: the schedule ({}) runs until stopped; give rep-op a count instead",
                g(t),
                sch.describe()
            )))
        }
        (Some(sch), Some(t)) if (t - sch.total()).abs() > 1e-9 * sch.total() => {
            return Err(Error::Input(format!(
                "--time {} conflicts with the mode schedule ({}), which runs {} s of machine time; \
                 leave out --time or make them agree",
                g(t),
                sch.describe(),
                crate::number::format_time(sch.total())
            )))
        }
        (Some(sch), _) => sch.total(),
    };
    // Name each value as the user gave it: the flag, or the patch's own setting.
    let dt_is = if s.dt.is_some() {
        "--dt"
    } else {
        "the patch's dt"
    };
    let dt = positive(dt_is, s.dt.unwrap_or(d.dt))?;
    // A step the patch itself sets is a patch error, located at its `run` line.
    let bad_step = |message: String| {
        if s.dt.is_some() {
            return Error::Input(message);
        }
        let span = compiled.graph.timing_span.unwrap_or_default();
        Error::Patch {
            file: compiled.files.name(span.file).to_string(),
            diagnostics: vec![Diagnostic::error(Code::BadTiming, span, message)
                .with_hint("give a smaller `dt=` on the `run` line, or --dt")],
            files: Box::new(compiled.files.clone()),
        }
    };
    if dt > time {
        return Err(bad_step(format!(
            "{dt_is} {} is longer than the run ({} s); make the step smaller than the run",
            g(dt),
            g(time)
        )));
    }
    if let Some(op) = schedule.map(Schedule::shortest_op).filter(|&op| dt > op) {
        return Err(bad_step(format!(
            "{dt_is} {} is longer than the shortest OP segment ({} s); make the step smaller than it",
            g(dt),
            g(op)
        )));
    }
    // A delay reads its history at t − time, which must lie before the current step.
    if let Some(d) = compiled.program.delays.iter().find(|d| d.time < 2.0 * dt) {
        return Err(bad_step(format!(
            "a delay of {} s needs a step of at most {} s (half the delay); {dt_is} is {} s",
            g(d.time),
            g(d.time / 2.0),
            g(dt),
        )));
    }
    // An endless rep-op is bounded by its repetitions, each checked here.
    let bounded = match schedule {
        Some(Schedule::RepOp { op, ic, .. }) if time.is_infinite() => op + ic,
        _ => time,
    };
    if bounded / dt > 1e9 {
        return Err(Error::Input(format!(
            "--time {} at --dt {} would take {:.3e} steps; the limit is 1e9",
            g(bounded),
            g(dt),
            bounded / dt
        )));
    }
    let mut warnings = Vec::new();
    let interval = positive("--interval", s.interval.or(d.interval).unwrap_or(dt))?;
    let ratio = interval / dt;
    let every = ratio.round().max(1.0);
    if (ratio - every).abs() > 1e-6 * ratio {
        warnings.push(format!(
            "output interval {} s is not a multiple of dt {} s; recording every {} s instead",
            g(interval),
            g(dt),
            g(every * dt)
        ));
    }
    let method = s.method.unwrap_or(d.method);
    Ok((
        RunConfig {
            time,
            dt,
            every: every as usize,
            method,
        },
        warnings,
    ))
}

/// The schedule in effect: the command line's, else the patch's.
fn schedule<'a>(compiled: &'a Compiled, s: &'a Settings) -> Option<&'a Schedule> {
    s.schedule.as_ref().or(compiled.graph.run.schedule.as_ref())
}

/// The global time scale in effect, checked.
fn timescale(compiled: &Compiled, s: &Settings) -> Result<f64, Error> {
    let k = s.timescale.unwrap_or(compiled.graph.run.timescale);
    if k.is_finite() && k > 0.0 {
        Ok(k)
    } else {
        Err(Error::Input(format!(
            "--timescale {}: the time scale must be a positive number (problem seconds per machine second)",
            g(k)
        )))
    }
}

/// Sets the pots, prepares the program and runs it through its modes into a trace.
pub fn run(compiled: &mut Compiled, s: &Settings) -> Result<Run, Error> {
    bounded(compiled, s)?;
    run_live(compiled, s, &mut Discard)
}

/// Refuses a schedule that runs until stopped: only a real-time run can be stopped.
pub fn bounded(compiled: &Compiled, s: &Settings) -> Result<(), Error> {
    if let Some(sch) = schedule(compiled, s).filter(|s| s.endless()) {
        return Err(Error::Input(format!(
            "the schedule ({}) runs until stopped, and only a real-time run (--realtime) can be \
             stopped; give rep-op a count, e.g. count=50",
            sch.describe()
        )));
    }
    Ok(())
}

/// As [`run`], also streaming every recorded row to `live` at its machine time (a real-time
/// display); `live.done()` stops the run early with the trace so far.
pub fn run_live(compiled: &mut Compiled, s: &Settings, live: &mut impl Sink) -> Result<Run, Error> {
    let mut trace = Trace::new(channel_meta(compiled));
    let run = record(compiled, s, &mut trace, live)?;
    Ok(run.with(trace))
}

/// As [`run_live`], the rows streamed into `out` as they are computed and kept nowhere else:
/// memory stays bounded by what `out` keeps. `out.done()` (a failed output) stops the run
/// early, like `live.done()`.
pub fn record(
    compiled: &mut Compiled,
    s: &Settings,
    out: &mut impl Record,
    live: &mut impl Sink,
) -> Result<Run<()>, Error> {
    let (mut config, warnings) = ready(compiled, s)?;
    let schedule = schedule(compiled, s).cloned();
    let overload = s.overload.unwrap_or(compiled.graph.run.overload);
    let timing = Timing {
        dt: config.dt,
        every: config.every,
        method: config.method,
        timescale: compiled.timescale(),
        overload,
    };
    let mut tally = Tally::default();
    let (report, reached) = modes::run(
        &compiled.program,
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
        warnings,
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
            warnings: self.warnings,
            schedule: self.schedule,
            timescale: self.timescale,
        }
    }
}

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
pub fn run_into(
    compiled: &mut Compiled,
    s: &Settings,
    sink: &mut impl Sink,
) -> Result<RunReport, Error> {
    let (config, _) = ready(compiled, s)?;
    let overload = s.overload.unwrap_or(compiled.graph.run.overload);
    let p = &compiled.program;
    Ok(solver::run_with(
        p,
        &config,
        &mut State::initial(p),
        sink,
        overload,
    ))
}

/// Validates the timing, sets the pots and prepares the program: everything before a run.
pub fn ready(compiled: &mut Compiled, s: &Settings) -> Result<(RunConfig, Vec<String>), Error> {
    let ready = config(compiled, s)?;
    for (id, v) in &s.pots {
        compiled.set_pot(id, *v)?;
    }
    compiled.set_timescale(timescale(compiled, s)?);
    compiled.prepare()?;
    Ok(ready)
}

impl<T> Run<T> {
    /// `HALT: A22 overloaded (+100 V) at t = 1.2345 s` when `--overload halt` stopped the run.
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

    /// The divergence, as an error naming the amplifier and the time.
    pub fn divergence(&self, compiled: &Compiled) -> Option<Error> {
        match self.report.outcome {
            Outcome::Completed => None,
            Outcome::Diverged { monitor, t } => Some(Error::Diverged(format!(
                "the run diverged: amplifier {} went non-finite or beyond {:e} V at t = {} s; \
                 the trace up to that time is kept. Check the patch for a positive feedback loop, \
                 or try a smaller --dt",
                compiled.amplifiers.get(monitor).map_or("?", String::as_str),
                1e6 * compiled.program.overload,
                crate::number::format_time(t)
            ))),
            Outcome::Halted { .. } => Some(Error::Diverged(format!(
                "{} (--overload halt); the trace up to that time is kept",
                self.halt(compiled).unwrap_or_default()
            ))),
        }
    }
}
