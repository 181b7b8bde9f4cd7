//! Fixed-step solvers over a [`Program`]. Never sees a name or a span; never allocates,
//! hashes or looks anything up inside a step.

mod method;
mod overload;
mod sink;

pub use method::Method;
pub use overload::AmpStats;
pub use sink::{Discard, Sink};

use crate::program::Program;
use serde::Serialize;

/// Timing of one run, already validated by the caller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunConfig {
    pub time: f64,
    pub dt: f64,
    /// Record every `every` steps (and always the final time).
    pub every: usize,
    pub method: Method,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Outcome {
    Completed,
    /// Monitor `monitor` went non-finite or beyond any physical value at time `t`.
    Diverged { monitor: usize, t: f64 },
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunReport {
    /// Integration steps taken (a step split at a source discontinuity counts twice).
    pub steps: usize,
    pub amps: Vec<AmpStats>,
    pub outcome: Outcome,
    /// Final state vector.
    #[serde(skip)]
    pub state: Vec<f64>,
}

/// Outputs beyond this many times the reference mean the patch has blown up.
const DIVERGED: f64 = 1e6;

struct Work {
    slots: Vec<f64>,
    y: Vec<f64>,
    k: [Vec<f64>; 4],
}

/// Runs `program` (prepared) from its initial state, sending the probes to `sink`.
pub fn run(program: &Program, cfg: &RunConfig, sink: &mut impl Sink) -> RunReport {
    let n = program.n_states;
    let mut w = Work {
        slots: program.initial_slots(),
        y: program.initial.clone(),
        k: std::array::from_fn(|_| vec![0.0; n]),
    };
    let mut probes = vec![0.0; program.probes.len()];
    let mut amps = vec![AmpStats::default(); program.monitors.len()];
    let limit = program.reference;
    let blowup = DIVERGED * limit;
    let steps_total = ((cfg.time / cfg.dt) - 1e-9).ceil().max(1.0) as usize;
    let grid = |i: usize| {
        if i >= steps_total {
            cfg.time
        } else {
            i as f64 * cfg.dt
        }
    };
    let eps = cfg.dt * 1e-6;
    let bps = &program.breakpoints;
    let mut bi = bps.partition_point(|&b| b <= eps);
    let mut t = 0.0;
    let mut steps = 0;
    let mut outcome = Outcome::Completed;

    // Watches the amplifiers at (t, y); returns the first monitor that diverged.
    let observe = |slots: &[f64], y: &[f64], amps: &mut [AmpStats], t: f64, h: f64| -> Option<usize> {
        for (m, (stats, &slot)) in amps.iter_mut().zip(&program.monitors).enumerate() {
            let v = slots[slot as usize];
            if !v.is_finite() || v.abs() > blowup {
                return Some(m);
            }
            stats.observe(v, t, h, limit);
        }
        if y.iter().any(|v| !v.is_finite()) {
            return Some(0);
        }
        None
    };

    'grid: for i in 0..=steps_total {
        let t1 = grid(i + 1);
        loop {
            // Stage 1 of the next step doubles as the observation of the current point.
            w.slots[..n].copy_from_slice(&w.y);
            let (target, last) = if i == steps_total {
                (t, true)
            } else {
                match bps.get(bi) {
                    Some(&b) if b < t1 - eps => (b, false),
                    Some(&b) if b <= t1 + eps => (b, true),
                    _ => (t1, true),
                }
            };
            let h = target - t;
            let (k1, rest) = w.k.split_first_mut().expect("four stages");
            program.eval(t, t, &mut w.slots, k1);
            if t <= grid(i) + eps && (i % cfg.every == 0 || i == steps_total) {
                for (p, &(slot, scale)) in probes.iter_mut().zip(&program.probes) {
                    *p = w.slots[slot as usize] * scale;
                }
                sink.sample(t, &probes);
                if sink.done() {
                    break 'grid;
                }
            }
            if let Some(m) = observe(&w.slots, &w.y, &mut amps, t, h.max(0.0)) {
                outcome = Outcome::Diverged { monitor: m, t };
                break 'grid;
            }
            if i == steps_total {
                break 'grid;
            }
            step(program, cfg.method, t, h, &mut w.y, &mut w.slots, k1, rest);
            steps += 1;
            t = target;
            while bi < bps.len() && bps[bi] <= t + eps {
                bi += 1;
            }
            if last {
                break;
            }
        }
    }
    RunReport {
        steps,
        amps,
        outcome,
        state: w.y,
    }
}

/// Advances `y` by one step of `h` from `t`; `k1` already holds f(t, y).
#[allow(clippy::too_many_arguments)]
#[inline]
fn step(
    p: &Program,
    method: Method,
    t: f64,
    h: f64,
    y: &mut [f64],
    slots: &mut [f64],
    k1: &mut [f64],
    rest: &mut [Vec<f64>],
) {
    let n = y.len();
    match method {
        Method::Euler => {
            for j in 0..n {
                y[j] += h * k1[j];
            }
        }
        Method::Heun => {
            let k2 = &mut rest[0];
            for j in 0..n {
                slots[j] = y[j] + h * k1[j];
            }
            p.eval(t + h, t, slots, k2);
            for j in 0..n {
                y[j] += 0.5 * h * (k1[j] + k2[j]);
            }
        }
        Method::Rk4 => {
            let [k2, k3, k4] = rest else { unreachable!("three more stages") };
            for j in 0..n {
                slots[j] = y[j] + 0.5 * h * k1[j];
            }
            p.eval(t + 0.5 * h, t, slots, k2);
            for j in 0..n {
                slots[j] = y[j] + 0.5 * h * k2[j];
            }
            p.eval(t + 0.5 * h, t, slots, k3);
            for j in 0..n {
                slots[j] = y[j] + h * k3[j];
            }
            p.eval(t + h, t, slots, k4);
            for j in 0..n {
                y[j] += h / 6.0 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j]);
            }
        }
    }
}
