//! Fixed-step solvers over a [`Program`]. Never sees a name or a span; never allocates,
//! hashes or looks anything up inside a step.

mod events;
mod exact;
mod folded;
mod grid;
mod lamps;
mod method;
mod overload;
mod sink;
mod sparse;

pub use events::MAX_EVENTS_PER_STEP;
pub use exact::MAX_HALF_TURN;
pub use method::Method;
pub use overload::AmpStats;
pub use sink::{Discard, Sink};

use crate::program::Program;
use grid::Grid;
use serde::Serialize;

/// Timing of one run, already validated by the caller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunConfig {
    /// Machine seconds to run.
    pub time: f64,
    /// The integration step in machine seconds.
    pub dt: f64,
    /// Record every `every` steps (and always the final time).
    pub every: usize,
    /// The integration method.
    pub method: Method,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Outcome {
    /// The whole time was computed.
    Completed,
    /// Monitor `monitor` went non-finite or beyond any physical value at time `t`.
    Diverged {
        /// Index of the monitored amplifier.
        monitor: usize,
        /// Machine time of the step where it diverged.
        t: f64,
    },
    /// `--overload halt`: monitor `monitor` reached ±overload (`value`) at the located time `t`.
    Halted {
        /// Index of the monitored amplifier.
        monitor: usize,
        /// The located machine time of the overload.
        t: f64,
        /// Its output there.
        value: f64,
    },
}

/// What an amplifier beyond the overload level does to the run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub enum Overload {
    /// Light the lamp and go on computing the ideal (unsaturated) value.
    #[default]
    Warn,
    /// Saturate at ±overload like a real amplifier.
    Clip,
    /// Stop the run at the located instant of the first overload.
    Halt,
}

impl Overload {
    /// The names `from_name` accepts, the default first.
    pub const NAMES: &'static [&'static str] = &["warn", "clip", "halt"];

    /// The policy of this name.
    pub fn from_name(s: &str) -> Option<Overload> {
        match s {
            "warn" => Some(Overload::Warn),
            "clip" => Some(Overload::Clip),
            "halt" => Some(Overload::Halt),
            _ => None,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
/// What a run did: its steps, each amplifier's overload statistics, how it ended.
pub struct RunReport {
    /// Integration steps taken (a step split at a source discontinuity counts twice).
    pub steps: usize,
    /// Overload statistics of each monitored amplifier, in monitor order.
    pub amps: Vec<AmpStats>,
    /// How the run ended.
    pub outcome: Outcome,
    /// Final state vector.
    #[serde(skip)]
    pub state: Vec<f64>,
}

/// Outputs beyond this many times the reference mean the patch has blown up.
const DIVERGED: f64 = 1e6;

struct Work {
    slots: Vec<f64>,
    /// The monitored amplifier outputs at the current point.
    watched: Vec<f64>,
    y: Vec<f64>,
    k: [Vec<f64>; 4],
}

/// The machine between runs: the problem time and the integrator states. A mode sequence
/// runs its OP segments one after another from the state the last one left.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Machine time.
    pub t: f64,
    /// The integrator outputs, one per state.
    pub y: Vec<f64>,
    /// The discrete part (`Program::discrete`: modes and held values); empty = take the modes
    /// from the inputs at the start.
    pub discrete: Vec<f64>,
    /// Each delay line's history of its input, and its input at the start of the first run.
    pub history: Vec<Vec<(f64, f64)>>,
    /// Each delay line's input at the start of the first run.
    pub delay_start: Vec<f64>,
}

impl State {
    /// Problem time 0, integrators at their initial conditions.
    pub fn initial(program: &Program) -> State {
        State {
            t: 0.0,
            y: program.initial.clone(),
            discrete: Vec::new(),
            history: Vec::new(),
            delay_start: Vec::new(),
        }
    }
}

/// Runs `program` (prepared) from its initial state, sending the probes to `sink`.
pub fn solve(program: &Program, cfg: &RunConfig, sink: &mut impl Sink) -> RunReport {
    solve_from(program, cfg, &mut State::initial(program), sink)
}

/// Runs `program` (prepared) for `cfg.time` from `state`, which it leaves at the end of the
/// run. Sample times are problem times, starting at `state.t`.
pub fn solve_from(
    program: &Program,
    cfg: &RunConfig,
    state: &mut State,
    sink: &mut impl Sink,
) -> RunReport {
    solve_with_policy(program, cfg, state, sink, Overload::Warn)
}

/// As `solve_from`, under an overload policy. Linear programs under `warn` take the plain
/// fixed-step loop; anything with modes, delays or another policy takes the event solver.
pub fn solve_with_policy(
    program: &Program,
    cfg: &RunConfig,
    state: &mut State,
    sink: &mut impl Sink,
    policy: Overload,
) -> RunReport {
    solve_inner(program, cfg, state, sink, policy, true)
}

/// As [`solve`], with the folded step's stretches off, so that every point takes its general
/// loop: for the test that a stretch changes no bit.
#[doc(hidden)]
pub fn solve_unstretched(program: &Program, cfg: &RunConfig, sink: &mut impl Sink) -> RunReport {
    let state = &mut State::initial(program);
    solve_inner(program, cfg, state, sink, Overload::Warn, false)
}

fn solve_inner(
    program: &Program,
    cfg: &RunConfig,
    state: &mut State,
    sink: &mut impl Sink,
    policy: Overload,
    stretching: bool,
) -> RunReport {
    if policy != Overload::Warn || program.is_piecewise() {
        return events::solve(program, cfg, state, sink, policy);
    }
    if let Some(f) = folded::Folded::new(program, cfg.method, cfg.dt) {
        return folded::solve(&f, cfg, state, sink, stretching);
    }
    if let Some(f) = sparse::Sparse::new(program, cfg.method, cfg.dt) {
        return sparse::solve(&f, cfg, state, sink);
    }
    let n = program.n_states;
    let t0 = state.t;
    let mut slots = program.initial_slots();
    slots[..n].copy_from_slice(&state.y);
    let mut w = Work {
        slots,
        watched: vec![0.0; program.monitors.len()],
        y: state.y.clone(),
        k: std::array::from_fn(|_| vec![0.0; n]),
    };
    let mut probes = vec![0.0; program.probes.len()];
    let mut amps = vec![AmpStats::default(); program.monitors.len()];
    let limit = program.overload;
    let blowup = DIVERGED * limit;
    let mut grid = Grid::new(cfg, t0, &program.breakpoints);
    let steps_total = grid.last;
    let mut t = t0;
    let mut steps = 0;
    let mut outcome = Outcome::Completed;

    'grid: for i in 0..=steps_total {
        loop {
            // Stage 1 of the next step doubles as the observation of the current point.
            w.slots[..n].copy_from_slice(&w.y);
            let (target, last) = grid.target(i, t);
            let h = target - t;
            let k1 = &mut w.k[0];
            let sampling = grid.sampling(i, t);
            // Signal values are needed at output times; in between the amplifier outputs come
            // from the kernel's dense rows when there is one.
            if sampling || !program.eval_watched(t, t, &mut w.slots, k1, &mut w.watched) {
                program.eval(t, t, &mut w.slots, k1);
                for (v, &slot) in w.watched.iter_mut().zip(&program.monitors) {
                    *v = w.slots[slot as usize];
                }
            }
            if sampling {
                for (p, &(slot, scale)) in probes.iter_mut().zip(&program.probes) {
                    *p = w.slots[slot as usize] * scale;
                }
                sink.sample(t, &probes);
                if sink.done() {
                    break 'grid;
                }
            }
            if let Some(m) = observe(&w.watched, &w.y, &mut amps, t, h.max(0.0), limit, blowup) {
                outcome = Outcome::Diverged { monitor: m, t };
                break 'grid;
            }
            if i == steps_total {
                break 'grid;
            }
            cfg.method
                .advance(t, h, &mut w.y, &mut w.slots, &mut w.k, |at, slots, k| {
                    program.eval_derivs(at, t, slots, k)
                });
            steps += 1;
            t = target;
            grid.reached(t);
            if last {
                break;
            }
        }
    }
    state.t = t;
    state.y.copy_from_slice(&w.y);
    RunReport {
        steps,
        amps,
        outcome,
        state: w.y,
    }
}

/// Watches the amplifiers at (t, y); returns the first monitor that diverged.
#[inline(always)]
fn observe(
    watched: &[f64],
    y: &[f64],
    amps: &mut [AmpStats],
    t: f64,
    h: f64,
    limit: f64,
    blowup: f64,
) -> Option<usize> {
    for (m, (stats, &v)) in amps.iter_mut().zip(watched).enumerate() {
        let a = v.abs();
        // Most steps set no new peak and light no lamp: two comparisons. NaN fails
        // both, so it takes the slow path and is caught there.
        if a <= stats.peak && a <= limit {
            continue;
        }
        if a.is_nan() || a > blowup {
            return Some(m);
        }
        stats.observe(v, t, h, limit);
    }
    if y.iter().any(|v| !v.is_finite()) {
        return Some(0);
    }
    None
}
