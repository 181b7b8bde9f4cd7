//! The solver for programs with piecewise ops, clamped integrators, delays or an overload
//! policy other than `warn`. Modes are frozen during a step; after a trial step whose guards
//! went negative, the earliest crossing is located by root-finding on the step length
//! (re-integrating from the step start), the step is taken to the crossing, the modes switch,
//! and the rest of the interval follows. Linear programs never come here. A trial step's stages
//! 2–4 run on the program's kernel when it has one; stage 1 and the end point evaluate every slot.

use super::grid::Grid;
use super::{observe, Outcome, Overload, RunConfig, RunReport, State, DIVERGED};
use super::{AmpStats, Method, Sink};
use crate::program::{Guarded, Program};
use std::collections::VecDeque;

/// Events located within one step interval before the rest of it is taken unlocated: a mode
/// that switches more often than this per step is chattering (e.g. a comparator on a noisy
/// signal with no hysteresis); its switches are then applied at step ends only.
pub const MAX_EVENTS_PER_STEP: usize = 32;

/// Root-finding stops when the bracket is this fraction of dt.
const LOCATE_TOL: f64 = 1e-12;

/// Switching rounds at one instant (a switch that flips a comparator downstream, ...).
const MAX_CASCADE: usize = 8;

/// The event solver's working state over one program: guards, holds, delay histories and the
/// stage buffers of a step.
struct EventState<'a> {
    p: &'a Program,
    guards: Vec<Guarded>,
    /// The ops that act when the mode they follow switches, and that mode before a round.
    followers: Vec<u32>,
    before: Vec<f64>,
    /// Per delay line: (time, x) at accepted points, and x at the start of the run.
    history: Vec<VecDeque<(f64, f64)>>,
    start: Vec<f64>,
    slots: Vec<f64>,
    /// Stages 1–4; stage 1 always holds f at (t, y0). Slot 4 takes f at a trial's end point.
    k: [Vec<f64>; 5],
    y0: Vec<f64>,
    scratch: Vec<f64>,
}

impl EventState<'_> {
    /// All signals and the derivatives at `t` (in a step starting at `t_left`) from the states
    /// in `slots`; delay outputs come from the history.
    fn eval(&mut self, t: f64, t_left: f64, stage: usize) {
        let (p, history, start) = (self.p, &self.history, &self.start);
        eval_at(
            p,
            history,
            start,
            t,
            t_left,
            &mut self.slots,
            &mut self.k[stage],
        );
    }

    fn record(&mut self, t: f64) {
        for (d, line) in self.p.delays.iter().enumerate() {
            let x = self.slots[line.x as usize];
            let h = &mut self.history[d];
            match h.back_mut() {
                Some(last) if last.0 == t => last.1 = x,
                _ => h.push_back((t, x)),
            }
            // Keep one point before the oldest time still to be read (interpolation uses
            // two points on each side).
            let oldest = t - line.time;
            while h.len() > 4 && h[2].0 <= oldest {
                h.pop_front();
            }
        }
    }

    fn min_guard(&self) -> f64 {
        self.guards
            .iter()
            .map(|&g| self.p.guard(g, &self.slots))
            .fold(f64::INFINITY, f64::min)
    }

    /// One step of `h` from (t, y0), with `k[0]` = f(t, y0) already evaluated; leaves every
    /// slot evaluated at the end point and its derivatives in `k[4]`.
    fn trial(&mut self, method: Method, t: f64, h: f64) {
        let n = self.p.n_states;
        let EventState {
            p,
            history,
            start,
            slots,
            k,
            y0,
            scratch,
            ..
        } = self;
        scratch.copy_from_slice(y0);
        // Stages 2–4 need only the derivatives (the kernel's, when there is one); the end
        // point below evaluates every slot, for the guards.
        method.advance(t, h, scratch, slots, &mut k[..4], |at, slots, k| {
            write_delays(p, history, start, at, slots);
            p.eval_derivs(at, t, slots, k)
        });
        self.slots[..n].copy_from_slice(&self.scratch[..n]);
        self.eval(t + h, t, 4);
    }

    /// Switches every mode whose guard is negative at the current slots, repeating while a
    /// switch makes another guard negative. Returns the first watched amplifier that crossed
    /// its level (halt), if any.
    fn switch(&mut self, t: f64, fresh: bool) -> Option<usize> {
        for _ in 0..MAX_CASCADE {
            let mut any = false;
            for (b, &i) in self.before.iter_mut().zip(&self.followers) {
                *b = self.slots[self.p.follower_mode(i) as usize];
            }
            for gi in 0..self.guards.len() {
                let g = self.guards[gi];
                if fresh || self.p.guard(g, &self.slots) < 0.0 {
                    if let Guarded::Watch { .. } = g {
                        if !fresh {
                            return Some(gi - (self.guards.len() - self.p.monitors.len()));
                        }
                        continue;
                    }
                    self.p.next_mode(g, &mut self.slots, fresh);
                    any = true;
                }
            }
            // A track/hold whose comparator went low holds its input as it was, ...
            for (&i, &b) in self.followers.iter().zip(&self.before) {
                self.p.on_switch(i, b, &mut self.slots, fresh);
            }
            self.eval(t, t, 0);
            if !any || (!fresh && self.min_guard() >= 0.0) {
                break;
            }
        }
        None
    }
}

/// All signals and the derivatives at `t` (in a step starting at `t_left`) from the states in
/// `slots`; delay outputs come from the history.
fn eval_at(
    p: &Program,
    history: &[VecDeque<(f64, f64)>],
    start: &[f64],
    t: f64,
    t_left: f64,
    slots: &mut [f64],
    deriv: &mut [f64],
) {
    write_delays(p, history, start, t, slots);
    p.eval(t, t_left, slots, deriv);
}

/// Every delay output at `t`, from the history.
fn write_delays(
    p: &Program,
    history: &[VecDeque<(f64, f64)>],
    start: &[f64],
    t: f64,
    slots: &mut [f64],
) {
    for (d, line) in p.delays.iter().enumerate() {
        slots[line.out as usize] = delayed(&history[d], start[d], t - line.time);
    }
}

/// `x(tq)` by cubic Lagrange interpolation through the history points around `tq`; `start`
/// before the run's first point.
fn delayed(h: &VecDeque<(f64, f64)>, start: f64, tq: f64) -> f64 {
    let Some(&(t0, _)) = h.front() else {
        return start;
    };
    if tq <= t0 || h.len() < 2 {
        return start;
    }
    let j = h.partition_point(|p| p.0 <= tq).saturating_sub(1);
    let lo = j.saturating_sub(1).min(h.len().saturating_sub(4));
    let hi = (lo + 4).min(h.len());
    let mut v = 0.0;
    for a in lo..hi {
        let mut w = 1.0;
        for b in lo..hi {
            if a != b {
                w *= (tq - h[b].0) / (h[a].0 - h[b].0);
            }
        }
        v += w * h[a].1;
    }
    v
}

pub fn solve(
    program: &Program,
    cfg: &RunConfig,
    state: &mut State,
    sink: &mut impl Sink,
    policy: Overload,
) -> RunReport {
    let clipped;
    let p = if policy == Overload::Clip {
        clipped = program.clipped(program.overload);
        &clipped
    } else {
        program
    };
    let n = p.n_states;
    let limit = p.overload;
    let blowup = DIVERGED * limit;
    // Clipped amplifiers never exceed the level; their lamps light while they sit on it.
    let lamp = if policy == Overload::Clip {
        limit * (1.0 - 1e-12)
    } else {
        limit
    };
    let mut guards = p.guarded();
    if policy == Overload::Halt {
        guards.extend(
            p.monitors
                .iter()
                .map(|&slot| Guarded::Watch { slot, level: limit }),
        );
    }
    let followers = p.followers();
    let mut m = EventState {
        p,
        guards,
        before: vec![0.0; followers.len()],
        followers,
        history: vec![VecDeque::new(); p.delays.len()],
        start: vec![0.0; p.delays.len()],
        slots: p.initial_slots(),
        k: std::array::from_fn(|_| vec![0.0; n]),
        y0: state.y.clone(),
        scratch: vec![0.0; n],
    };
    let t0 = state.t;
    m.slots[..n].copy_from_slice(&state.y);
    let resumed = state.discrete.len() == p.discrete.len() && state.history.len() == p.delays.len();
    if resumed {
        for (&s, &v) in p.discrete.iter().zip(&state.discrete) {
            m.slots[s as usize] = v;
        }
        for (d, h) in state.history.iter().enumerate() {
            m.history[d] = h.iter().copied().collect();
            m.start[d] = state.delay_start[d];
        }
        m.eval(t0, t0, 0);
    } else {
        // A delay reads its input as it is at the start until it has filled.
        m.eval(t0, t0, 0);
        for (d, line) in p.delays.iter().enumerate() {
            m.start[d] = m.slots[line.x as usize];
        }
        for _ in 0..2 {
            m.switch(t0, true);
        }
        for (d, line) in p.delays.iter().enumerate() {
            m.start[d] = m.slots[line.x as usize];
        }
    }
    m.y0.copy_from_slice(&m.slots[..n]);

    let mut probes = vec![0.0; p.probes.len()];
    let mut watched = vec![0.0; p.monitors.len()];
    let mut amps = vec![AmpStats::default(); p.monitors.len()];
    let mut grid = Grid::new(cfg, t0, &p.breakpoints);
    let steps_total = grid.last;
    let mut t = t0;
    let mut steps = 0;
    let mut outcome = Outcome::Completed;
    let sample = |m: &EventState, probes: &mut [f64], sink: &mut dyn FnMut(f64, &[f64]), t: f64| {
        for (v, &(slot, scale)) in probes.iter_mut().zip(&p.probes) {
            *v = m.slots[slot as usize] * scale;
        }
        sink(t, probes);
    };

    'grid: for i in 0..=steps_total {
        loop {
            let (target, last) = grid.target(i, t);
            let h = target - t;
            m.slots[..n].copy_from_slice(&m.y0);
            m.eval(t, t, 0);
            m.record(t);
            let sampling = grid.sampling(i, t);
            if sampling {
                sample(&m, &mut probes, &mut |t, v| sink.sample(t, v), t);
                if sink.done() {
                    break 'grid;
                }
            }
            for (v, &slot) in watched.iter_mut().zip(&p.monitors) {
                *v = m.slots[slot as usize];
            }
            if let Some(k) = observe(&watched, &m.y0, &mut amps, t, h.max(0.0), lamp, blowup) {
                outcome = Outcome::Diverged { monitor: k, t };
                break 'grid;
            }
            if i == steps_total {
                break 'grid;
            }
            // Advance from t to target, stopping at every located event.
            let tol = (LOCATE_TOL * cfg.dt).max(4.0 * f64::EPSILON * target.abs());
            let mut events = 0;
            // Here and after every sub-step, the slots and k[0] are evaluated at (t, y0).
            while target - t > tol {
                let rem = target - t;
                let g0 = m.min_guard();
                // A guard already negative at the start (a switch that left another guard
                // negative) switches at once; otherwise a trial step, and a located crossing.
                let switch_now = if g0 < 0.0 && events < MAX_EVENTS_PER_STEP {
                    true
                } else {
                    m.trial(cfg.method, t, rem);
                    let g1 = m.min_guard();
                    let located = g1 < 0.0 && events < MAX_EVENTS_PER_STEP;
                    if located {
                        let s = locate(&mut m, cfg.method, t, rem, g0, g1, tol);
                        m.trial(cfg.method, t, s);
                        t += s;
                    } else {
                        t = target;
                    }
                    steps += 1;
                    m.y0.copy_from_slice(&m.slots[..n]);
                    // Past the cap the modes switch at the step's end, unlocated.
                    located || g1 < 0.0
                };
                if switch_now {
                    events += 1;
                    if let Some(k) = m.switch(t, false) {
                        for (v, &slot) in watched.iter_mut().zip(&p.monitors) {
                            *v = m.slots[slot as usize];
                        }
                        observe(&watched, &m.y0, &mut amps, t, 0.0, lamp, blowup);
                        let value = m.slots[p.monitors[k] as usize];
                        outcome = Outcome::Halted {
                            monitor: k,
                            t,
                            value,
                        };
                        sample(&m, &mut probes, &mut |t, v| sink.sample(t, v), t);
                        break 'grid;
                    }
                    // A clamp may have moved its state onto the limit; the switch evaluated k[0].
                    m.y0.copy_from_slice(&m.slots[..n]);
                } else {
                    // The trial's end point is the next sub-step's start.
                    let [k0, .., k4] = &mut m.k;
                    k0.copy_from_slice(k4);
                }
            }
            t = target;
            grid.reached(t);
            if last {
                break;
            }
        }
    }
    state.t = t;
    state.y.copy_from_slice(&m.y0);
    state.discrete = p.discrete.iter().map(|&s| m.slots[s as usize]).collect();
    state.history = m
        .history
        .iter()
        .map(|h| h.iter().copied().collect())
        .collect();
    state.delay_start = m.start.clone();
    RunReport {
        steps,
        amps,
        outcome,
        state: m.y0,
    }
}

/// The step length in `(0, rem]` at which the smallest guard first goes negative, to `tol`:
/// Illinois (a secant that halves the stale end's weight), with a bisection every third try
/// so the bracket always shrinks. Leaves the slots at the returned length's end point.
fn locate(m: &mut EventState, method: Method, t: f64, rem: f64, g0: f64, g1: f64, tol: f64) -> f64 {
    let (mut a, mut fa, mut b, mut fb) = (0.0, g0, rem, g1);
    let mut side = 0;
    for iter in 0..200 {
        if b - a <= tol {
            break;
        }
        let mut s = (a * fb - b * fa) / (fb - fa);
        if iter % 3 == 2 || !(s > a && s < b) {
            s = 0.5 * (a + b);
        }
        m.trial(method, t, s);
        let fs = m.min_guard();
        if fs < 0.0 {
            b = s;
            fb = fs;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = s;
            fa = fs;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    b
}
