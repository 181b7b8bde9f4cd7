//! Runs a schedule ([`run_schedule`]): OP segments through `solver::solve_with_policy`, IC
//! and HOLD as held values on the recording grid, every row into one [`Record`] (a
//! [`Trace`](crate::trace::Trace), or the CLI's streaming outputs) and a live sink in machine
//! time.
//!
//! The solver's clock (`State::t`) is the OP clock in machine seconds: it is what the sources
//! see, IC sets it to 0 and HOLD stops it. Problem time is the OP clock times the time scale.

use super::{Mode, Schedule, Segment};
use crate::program::Program;
use crate::solver::{self, AmpStats, Method, Outcome, Overload, RunConfig, RunReport, Sink, State};
use crate::trace::{Layout, Record, Row};

/// Timing of every segment: the step, the recording interval in steps, the method, and the
/// global time scale (problem seconds per machine second of OP).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// Integration step, machine seconds.
    pub dt: f64,
    /// Record every `every` steps.
    pub every: usize,
    /// Integration method.
    pub method: Method,
    /// Problem seconds per machine second of OP.
    pub timescale: f64,
    /// What an overload does to the run.
    pub overload: Overload,
}

/// How rows are marked in the trace.
#[derive(Clone, Copy, PartialEq)]
enum Marking {
    /// One OP for the run's time: today's trace, plus `t_problem` at a time scale ≠ 1.
    Plain,
    Sequence,
    RepOp,
}

/// Runs `program` (prepared) through `schedule` (or a single OP of `time` machine seconds)
/// into `out`, forwarding every recorded row to `live` at its machine time since the start
/// of the run. `live.done()` (or `out.done()`) stops the run after the current row; what was
/// recorded stays whole.
/// Returns the report and the machine time of the last row.
pub fn run_schedule(
    program: &Program,
    timing: &Timing,
    schedule: Option<&Schedule>,
    time: f64,
    out: &mut impl Record,
    live: &mut impl Sink,
) -> (RunReport, f64) {
    let plain = [Segment {
        mode: Mode::Op,
        duration: time,
    }];
    let mut layout = Layout::default();
    let (kind, segments): (Marking, Box<dyn Iterator<Item = Segment>>) = match schedule {
        None => (Marking::Plain, Box::new(plain.into_iter())),
        Some(s @ Schedule::Sequence(seq)) => {
            layout.segment_modes = seq.iter().map(|s| s.mode).collect();
            (Marking::Sequence, s.segments())
        }
        Some(s @ Schedule::RepOp { .. }) => (Marking::RepOp, s.segments()),
    };
    layout.problem_time = kind != Marking::Plain || timing.timescale != 1.0;
    layout.rep = kind == Marking::RepOp;
    out.begin(&layout);
    let mut state = State::initial(program);
    let mut report = RunReport {
        steps: 0,
        amps: vec![AmpStats::default(); program.monitors.len()],
        outcome: Outcome::Completed,
        state: state.y.clone(),
    };
    let mut machine = 0.0;
    let mut reached = 0.0;
    for (j, seg) in segments.enumerate() {
        let mut rec = Recorder {
            channels: program.probes.len() - program.lamp_probes,
            limit: program.overload,
            lamps: Vec::with_capacity(program.lamp_probes),
            rec: &mut *out,
            live: &mut *live,
            kind,
            k: timing.timescale,
            // A segment that continues from the state the previous one ended in would repeat
            // the row that ended it; a reset to IC is a new row at the same instant.
            skip: j > 0 && seg.mode != Mode::Ic && kind == Marking::Sequence,
            segment: j as u32,
            rep: (j / 2 + 1) as u32,
            record: !(kind == Marking::RepOp && seg.mode == Mode::Ic),
            m0: machine,
            t0: 0.0,
            trace_t0: if kind == Marking::RepOp { 0.0 } else { machine },
            last: reached,
        };
        match seg.mode {
            Mode::Op => {
                rec.t0 = state.t;
                let cfg = RunConfig {
                    time: seg.duration,
                    dt: timing.dt,
                    every: timing.every,
                    method: timing.method,
                };
                let part =
                    solver::solve_with_policy(program, &cfg, &mut state, &mut rec, timing.overload);
                merge(&mut report, part, machine - rec.t0);
            }
            Mode::Ic | Mode::Hold => {
                if seg.mode == Mode::Ic {
                    state = State::initial(program);
                }
                rec.t0 = state.t;
                let Some(values) = held_values(program, timing, &mut state) else {
                    break;
                };
                let iv = timing.every as f64 * timing.dt;
                let n = ((seg.duration / iv) - 1e-9).ceil().max(1.0) as usize;
                for i in 0..=n {
                    let dm = if i == n { seg.duration } else { i as f64 * iv };
                    rec.row(dm, state.t, &values);
                    if rec.done() {
                        break;
                    }
                }
                report.state.clone_from(&state.y);
            }
        }
        reached = rec.last;
        let stopped = rec.done();
        machine += seg.duration;
        if report.outcome != Outcome::Completed || stopped {
            break;
        }
    }
    (report, reached)
}

/// The recorder channels at `state` without advancing it: the first sample of a run from it.
fn held_values(program: &Program, timing: &Timing, state: &mut State) -> Option<Vec<f64>> {
    struct First(Option<Vec<f64>>);
    impl Sink for First {
        fn sample(&mut self, _t: f64, values: &[f64]) {
            self.0.get_or_insert_with(|| values.to_vec());
        }
        fn done(&self) -> bool {
            self.0.is_some()
        }
    }
    let cfg = RunConfig {
        time: timing.dt,
        dt: timing.dt,
        every: 1,
        method: timing.method,
    };
    let mut first = First(None);
    solver::solve_from(program, &cfg, state, &mut first);
    first.0
}

/// Adds one segment's report to the run's; `shift` turns the segment's OP-clock times into
/// machine times.
fn merge(total: &mut RunReport, part: RunReport, shift: f64) {
    total.steps += part.steps;
    for (t, p) in total.amps.iter_mut().zip(&part.amps) {
        if p.peak > t.peak {
            t.peak = p.peak;
            t.peak_time = p.peak_time + shift;
        }
        if t.first_over.is_none() {
            t.first_over = p.first_over.map(|f| f + shift);
        }
        t.time_over += p.time_over;
    }
    total.outcome = part.outcome;
    if let Outcome::Diverged { t, .. } = &mut total.outcome {
        *t += shift;
    }
    total.state = part.state;
}

/// Marks the rows of one segment and forwards them to the live sink.
struct Recorder<'a, R: Record, S: Sink> {
    /// The samples' first `channels` values are the channels, the rest amplifier outputs.
    channels: usize,
    /// The overload level the lamps compare against.
    limit: f64,
    lamps: Vec<bool>,
    rec: &'a mut R,
    live: &'a mut S,
    kind: Marking,
    k: f64,
    skip: bool,
    segment: u32,
    rep: u32,
    /// Whether rows go into the trace (rep-op's IC only passes on the machine clock).
    record: bool,
    /// Machine time, OP clock and trace time at the start of the segment.
    m0: f64,
    t0: f64,
    trace_t0: f64,
    /// Machine time of the last row.
    last: f64,
}

impl<R: Record, S: Sink> Recorder<'_, R, S> {
    /// A row `dm` machine seconds into the segment, with the OP clock at `op`.
    fn row(&mut self, dm: f64, op: f64, values: &[f64]) {
        if std::mem::take(&mut self.skip) {
            return;
        }
        let (values, amps) = values.split_at(self.channels.min(values.len()));
        if self.record {
            self.lamps.clear();
            let limit = self.limit;
            self.lamps.extend(amps.iter().map(|v| v.abs() > limit));
            let op_marks = self.kind != Marking::Plain || self.k != 1.0;
            self.rec.row(&Row {
                t: self.trace_t0 + dm,
                problem_time: op_marks.then_some(self.k * op),
                segment: (self.kind == Marking::Sequence).then_some(self.segment),
                rep: (self.kind == Marking::RepOp).then_some(self.rep),
                values,
                lamps: &self.lamps,
                amps,
            });
        }
        self.last = self.m0 + dm;
        self.live.sample(self.last, values);
    }
}

impl<R: Record, S: Sink> Sink for Recorder<'_, R, S> {
    fn sample(&mut self, t: f64, values: &[f64]) {
        self.row(t - self.t0, t, values);
    }

    fn done(&self) -> bool {
        self.live.done() || self.rec.done()
    }
}
