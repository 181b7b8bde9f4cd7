//! The folded step of a linear time-invariant program (one with a kernel): the whole RK4 (or
//! Heun, Euler) step composed once per run into one matrix,
//! `y(t + h) = G · [y, u(t), u(t + h/2), u(t + h)] + g`, and the watched amplifiers and probes
//! as rows over `[y, u(t), 1]`. It is the same method, only its products are summed in another
//! order: it agrees with the stage-by-stage step to rounding.

use super::exact;
use super::grid::Grid;
use super::lamps::{beyond, Lamps};
use super::{Method, Outcome, RunConfig, RunReport, Sink, State, DIVERGED};
use crate::program::{DenseMaps, Kernel, Program, Source};

/// Which of the monitor values come for free: a monitor whose row is ±(a state) or ±(another
/// monitor's row) has the same |value| as that one at every point, so only the distinct rows
/// are computed and checked.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Rep {
    State(usize),
    Row(usize),
}

pub(super) struct Folded<'a> {
    program: &'a Program,
    kernel: &'a Kernel,
    n: usize,
    s: usize,
    /// The step length the matrices were folded for.
    pub h: f64,
    /// n × (n + s + 2·moving), and the constant part.
    step: Blocks,
    /// The distinct computed monitor rows, each over `[y, u(t), 1]`.
    rows: Blocks,
    /// Monitor values to check, in order: the states gathered from `state_obs`, then `rows`.
    state_obs: Vec<usize>,
    /// Index into the observed values of each monitor.
    obs_of: Vec<usize>,
    /// What the bound knows of the rows and the step.
    bound: Bound,
    /// The probes' rows, each with its scale folded in.
    probes: Blocks,
    /// Sources whose value is a function of time alone (not of the step's start), so that
    /// u(t + h) of one step serves as u(t) of the next.
    smooth: Vec<bool>,
    /// The sources not constant within a step, whose u(t + h/2) and u(t + h) are columns of
    /// `step` (in this order, after the s columns of u(t)).
    moving: Vec<usize>,
    /// Index into `sines` of each source that is a sine generator.
    sine_of: Vec<Option<usize>>,
    sines: Vec<Sine>,
}

/// A sine source stepped by rotation: (sin, cos) of its phase turned by ω·h/2 per half step,
/// re-anchored on `sin_cos` every `ANCHOR` steps so that the rounding cannot build up (≲ 1e-13).
struct Sine {
    amplitude: f64,
    omega: f64,
    phase: f64,
    /// sin and cos of ω·h/2.
    turn: (f64, f64),
}

/// The longest wait, in points, before another stretch after those that took no step.
const IDLE: usize = 64;

/// Folded steps between two exact evaluations of a rotated sine.
pub(super) const ANCHOR: usize = 64;

impl<'a> Folded<'a> {
    /// Folds the step for `h`, or `None` when the program has no dense kernel.
    pub fn new(program: &'a Program, method: Method, h: f64) -> Option<Folded<'a>> {
        let kernel = program.kernel.as_ref()?;
        let n = program.n_states;
        let s = kernel.sources().len();
        let d = kernel.dense()?;
        debug_assert_eq!(d.width, n + s + 1);
        // A source constant within a step has one value at all three times: its three columns
        // are summed into the u(t) one, and only the other (`moving`) sources keep columns for
        // u(t + h/2) and u(t + h). z = [y, u(t), u_moving(t + h/2), u_moving(t + h), 1].
        let moving: Vec<usize> = (0..s)
            .filter(|&c| !program.sources[kernel.sources()[c].0 as usize].constant_in_step())
            .collect();
        let wc = n + s + 2 * moving.len() + 1;
        let compact = match method {
            Method::Exact => exact::step_rows(d, n, &kinds(program, kernel), &moving, h),
            _ => composed(d, n, s, method, &moving, h),
        };
        let step = Blocks::new(&compact, wc);

        let dw = d.width;
        let mut rows: Vec<f64> = Vec::new();
        let mut state_obs = Vec::new();
        let mut obs_of = Vec::with_capacity(program.monitors.len());
        let mut reps: Vec<Rep> = Vec::new();
        for row in d.watched.chunks_exact(dw) {
            let unit = (0..n).find(|&j| {
                row[j].abs() == 1.0 && row.iter().enumerate().all(|(c, v)| c == j || *v == 0.0)
            });
            let rep = match unit {
                Some(j) => Rep::State(j),
                None => {
                    let same = |r: &[f64]| {
                        r.iter().zip(row).all(|(a, b)| a == b)
                            || r.iter().zip(row).all(|(a, b)| *a == -b)
                    };
                    match rows.chunks_exact(dw).position(same) {
                        Some(r) => Rep::Row(r),
                        None => {
                            rows.extend_from_slice(row);
                            Rep::Row(rows.len() / dw - 1)
                        }
                    }
                }
            };
            reps.push(rep);
        }
        for rep in &reps {
            if let Rep::State(j) = *rep {
                if !state_obs.contains(&j) {
                    state_obs.push(j);
                }
            }
        }
        for rep in &reps {
            obs_of.push(match *rep {
                Rep::State(j) => state_obs.iter().position(|&x| x == j).expect("gathered"),
                Rep::Row(r) => state_obs.len() + r,
            });
        }
        let bound = Bound::new(
            &compact,
            wc,
            n,
            s,
            &rows,
            dw,
            &kinds(program, kernel),
            program.overload,
        );
        let probes: Vec<f64> = d
            .probes
            .chunks_exact(dw)
            .zip(&program.probes)
            .flat_map(|(row, &(_, scale))| row.iter().map(move |v| v * scale))
            .collect();
        let smooth = kernel
            .sources()
            .iter()
            .map(|&(source, _)| program.sources[source as usize].smooth())
            .collect();
        let mut sines = Vec::new();
        let sine_of = kernel
            .sources()
            .iter()
            .map(|&(source, _)| match program.sources[source as usize] {
                Source::Sine {
                    amplitude,
                    omega,
                    phase,
                } => {
                    sines.push(Sine {
                        amplitude,
                        omega,
                        phase,
                        turn: (0.5 * omega * h).sin_cos(),
                    });
                    Some(sines.len() - 1)
                }
                _ => None,
            })
            .collect();
        Some(Folded {
            program,
            moving,
            sine_of,
            sines,
            kernel,
            n,
            s,
            h,
            step,
            rows: Blocks::new(&rows, dw),
            state_obs,
            obs_of,
            bound,
            probes: Blocks::new(&probes, dw),
            smooth,
        })
    }

    /// The exact step for one step of another length than `h`.
    fn exact_at(&self, h: f64) -> Blocks {
        let d = self.kernel.dense().expect("folded from the dense maps");
        let rows = exact::step_rows(
            d,
            self.n,
            &kinds(self.program, self.kernel),
            &self.moving,
            h,
        );
        Blocks::new(&rows, self.z_len() + 1)
    }

    /// Number of distinct monitor values checked per point.
    pub fn observed(&self) -> usize {
        self.state_obs.len() + self.rows.padded()
    }

    /// Whether a step of `h` may use the folded matrices: the grid's steps differ from `dt`
    /// only by the rounding of `t0 + i·dt`.
    #[inline]
    pub fn fits(&self, h: f64) -> bool {
        (h - self.h).abs() <= 1e-9 * self.h
    }

    /// The sources at `t` in a step starting at `t_left`, into `u`; a smooth source keeps its
    /// value when `cached` says `u` already holds this very time.
    #[inline(always)]
    pub fn sources(&self, t: f64, t_left: f64, cached: bool, u: &mut [f64]) {
        for ((u, &(source, _)), &smooth) in
            u.iter_mut().zip(self.kernel.sources()).zip(&self.smooth)
        {
            if !(cached && smooth) {
                *u = self.program.sources[source as usize].value(t, t_left);
            }
        }
    }

    /// u(t + h/2) and u(t + h) of the moving sources for a folded step from `t`. With
    /// `rotate`, `phases` holds each sine's (sin, cos) at `t` and the sines are turned on from
    /// there; otherwise every source is evaluated and `phases` anchored at t + h.
    #[inline(always)]
    pub fn step_sources(
        &self,
        t: f64,
        h: f64,
        rotate: bool,
        phases: &mut [(f64, f64)],
        uh: &mut [f64],
        u1: &mut [f64],
    ) {
        for ((&k, uh), u1) in self.moving.iter().zip(uh).zip(u1) {
            match self.sine_of[k] {
                Some(j) if rotate => {
                    let sn = &self.sines[j];
                    let (sd, cd) = sn.turn;
                    let (s0, c0) = phases[j];
                    let (s1, c1) = (s0 * cd + c0 * sd, c0 * cd - s0 * sd);
                    let (s2, c2) = (s1 * cd + c1 * sd, c1 * cd - s1 * sd);
                    *uh = sn.amplitude * s1;
                    *u1 = sn.amplitude * s2;
                    phases[j] = (s2, c2);
                }
                Some(j) => {
                    let sn = &self.sines[j];
                    let source = &self.program.sources[self.kernel.sources()[k].0 as usize];
                    *uh = source.value(t + 0.5 * h, t);
                    let (s1, c1) = (sn.omega * (t + h) + sn.phase).sin_cos();
                    *u1 = sn.amplitude * s1;
                    phases[j] = (s1, c1);
                }
                None => {
                    let source = &self.program.sources[self.kernel.sources()[k].0 as usize];
                    *uh = source.value(t + 0.5 * h, t);
                    *u1 = source.value(t + h, t);
                }
            }
        }
    }

    /// After a folded step to `t + h`: each moving source's u(t + h) as the next step's u(t).
    #[inline(always)]
    pub fn carry_sources(&self, z: &mut [f64]) {
        let (n, s, r) = (self.n, self.s, self.moving.len());
        for (m, &k) in self.moving.iter().enumerate() {
            z[n + k] = z[n + s + r + m];
        }
    }

    /// Length of z = [y, u(t), u_moving(t + h/2), u_moving(t + h)].
    pub fn z_len(&self) -> usize {
        self.n + self.s + 2 * self.moving.len()
    }

    /// The distinct monitor values at `[y, u0]` into `obs` (`observed()` long).
    #[inline(always)]
    pub fn observe(&self, z: &[f64], obs: &mut [f64]) {
        self.observe_states(z, obs);
        self.rows.apply(z, &mut obs[self.state_obs.len()..]);
    }

    /// Only the monitor values that are states, into the start of `obs`.
    #[inline(always)]
    pub fn observe_states(&self, z: &[f64], obs: &mut [f64]) {
        for (o, &j) in obs.iter_mut().zip(&self.state_obs) {
            *o = z[j];
        }
    }

    /// The recorder's values (physical units) at `[y, u0]`, into `out` (`probes_len()` long;
    /// the probes are its first entries).
    #[inline]
    pub fn probes(&self, z: &[f64], out: &mut [f64]) {
        self.probes.apply(z, out);
    }

    pub fn probes_len(&self) -> usize {
        self.probes.padded()
    }

    /// Length of the buffer `step` writes (n, padded).
    pub fn step_len(&self) -> usize {
        self.step.padded()
    }

    /// One folded step: `z` = [y, u(t), u(t + h/2), u(t + h)] in, the new y out (`step_len()`
    /// long, y first).
    #[inline(always)]
    pub fn step(&self, z: &[f64], y: &mut [f64]) {
        self.step.apply(z, y);
    }
}

/// The fixed-step loop of `super::solve_with_policy` on the folded step: per point, the sources once per
/// distinct time, the distinct monitor rows, every lamp updated branch-free; the signals at
/// output times from the probe rows. A step of another length (a source breakpoint, the last
/// step) takes the stage-by-stage kernel step.
pub(super) fn solve(
    f: &Folded,
    cfg: &RunConfig,
    state: &mut State,
    sink: &mut impl Sink,
    stretching: bool,
) -> RunReport {
    let p = f.program;
    let (n, s) = (f.n, f.s);
    let t0 = state.t;
    let r = f.moving.len();
    // z = [y, u(t), u_moving(t + h/2), u_moving(t + h)]
    let mut z = vec![0.0; f.z_len()];
    z[..n].copy_from_slice(&state.y);
    let mut y_new = vec![0.0; f.step_len()];
    let mut obs = vec![0.0; f.observed()];
    let mut lamps = Lamps::new(obs.len());
    let mut quiet = Quiet::new(f);
    let mut watched = vec![0.0; p.monitors.len()];
    let mut probes = vec![0.0; f.probes_len()];
    let n_probes = p.probes.len();
    let limit = p.overload;
    let blowup = DIVERGED * limit;
    // For the steps the folded matrices do not fit.
    let mut slots = p.initial_slots();
    let mut k: [Vec<f64>; 4] = std::array::from_fn(|_| vec![0.0; n]);

    let mut grid = Grid::new(cfg, t0, &p.breakpoints);
    let steps_total = grid.last;
    let mut t = t0;
    let mut steps = 0;
    let mut outcome = Outcome::Completed;
    // Grid intervals until the next recorded one: a countdown, not a division per step.
    let mut countdown = 0usize;
    // The time u(t + h) of the last step was taken at.
    let mut cached_t = f64::NAN;
    // Each sine's (sin, cos) at `cached_t`, and the folded steps since they were exact.
    let mut phases = vec![(0.0, 1.0); f.sines.len()];
    let mut since_anchor = 0usize;

    let mut stretch = Stretch::new(f.z_len());
    // After a stretch that took no step, none is tried again before `idle_until`, and the
    // wait doubles while they keep failing (an overloaded state, or rows the bound cannot
    // hold from one step to the next, would only repeat): the attempts cost little then.
    let (mut idle_until, mut idle) = (0usize, 1usize);
    let mut i = 0;
    'grid: while i <= steps_total {
        // The stretch (`Stretch::run`): the plain grid points, taken in a loop of that alone.
        if stretching && i + 1 < steps_total && t == cached_t && i >= idle_until {
            let mut at = At {
                i,
                t,
                countdown,
                cached_t,
                since_anchor,
                steps,
                done: false,
            };
            stretch.refresh(f, &quiet, limit, &grid);
            let mut watch = Watch {
                sink: &mut *sink,
                probes: &mut probes,
                n_probes,
                every: cfg.every,
                obs: &mut obs,
                lamps: &mut lamps,
                quiet: &mut quiet,
                limit,
                blowup,
            };
            stretch.run(
                f,
                cfg.dt,
                t0,
                steps_total - 1,
                &mut at,
                &mut z,
                &mut y_new,
                &mut phases,
                &mut watch,
            );
            if at.i == i && !at.done {
                idle = (2 * idle).min(IDLE);
                idle_until = i + idle;
            } else {
                idle = 1;
            }
            (i, t, countdown, cached_t, since_anchor, steps) = (
                at.i,
                at.t,
                at.countdown,
                at.cached_t,
                at.since_anchor,
                at.steps,
            );
            if at.done {
                break 'grid;
            }
        }
        let multiple = countdown == 0;
        // (`every` ≥ 1; a 0 would record interval 0 only, as `is_multiple_of` does.)
        countdown = if multiple {
            cfg.every.wrapping_sub(1)
        } else {
            countdown - 1
        };
        loop {
            let (target, last) = grid.target(i, t);
            let h = target - t;
            let cached = t == cached_t;
            if cached {
                f.carry_sources(&mut z);
            }
            f.sources(t, t, cached, &mut z[n..n + s]);
            if grid.sampling_with(i, t, multiple) {
                f.probes(&z, &mut probes);
                sink.sample(t, &probes[..n_probes]);
                if sink.done() {
                    break 'grid;
                }
            }
            // Every lamp at every point. The states' are read off `z`; the rows are computed
            // only where the bound cannot prove them quiet (none can reach its peak or the
            // overload level). The values seen update their peaks, first times and times over
            // by selects, without a branch per amplifier. A non-finite or blown-up value (NaN
            // fails `<=`) or state takes the per-amplifier path, which names the first one in
            // monitor order as before.
            let quiet_rows = quiet.holds(&z[..n + s]);
            let seen = if quiet_rows {
                f.observe_states(&z, &mut obs);
                f.state_obs.len()
            } else {
                f.observe(&z, &mut obs);
                obs.len()
            };
            if beyond(&z[..n], &obs[..seen], blowup) {
                // The rows were skipped under a quiet bound: compute them for the report.
                if quiet_rows {
                    f.observe(&z, &mut obs);
                }
                let diverged = lamps.observe_each(
                    &obs,
                    &f.obs_of,
                    &mut watched,
                    &z[..n],
                    t,
                    h.max(0.0),
                    limit,
                    blowup,
                );
                if let Some(m) = diverged {
                    outcome = Outcome::Diverged { monitor: m, t };
                    break 'grid;
                }
            } else {
                lamps.observe(&obs[..seen], t, h.max(0.0), limit);
            }
            if !quiet_rows {
                quiet.anchor(&z[..n + s], i, &obs, f, &lamps.peak, limit);
            }
            if i == steps_total {
                break 'grid;
            }
            if f.fits(h) {
                let (uh, u1) = z[n + s..].split_at_mut(r);
                let rotate = cached && since_anchor < ANCHOR;
                since_anchor = if rotate { since_anchor + 1 } else { 0 };
                f.step_sources(t, h, rotate, &mut phases, uh, u1);
                f.step(&z, &mut y_new);
                copy_states(n, &y_new, &mut z);
                cached_t = t + h;
            } else if cfg.method == Method::Exact {
                // A step of another length is exact too: its matrix composed for it alone
                // (a breakpoint or the run's end: a few per run).
                if h > 0.0 {
                    let (uh, u1) = z[n + s..].split_at_mut(r);
                    f.step_sources(t, h, false, &mut phases, uh, u1);
                    f.exact_at(h).apply(&z, &mut y_new);
                    z[..n].copy_from_slice(&y_new[..n]);
                }
                cached_t = f64::NAN;
            } else {
                slots[..n].copy_from_slice(&z[..n]);
                p.eval_derivs(t, t, &mut slots, &mut k[0]);
                cfg.method
                    .advance(t, h, &mut z[..n], &mut slots, &mut k, |at, slots, k| {
                        p.eval_derivs(at, t, slots, k)
                    });
                cached_t = f64::NAN;
            }
            steps += 1;
            t = target;
            grid.reached(t);
            if last {
                break;
            }
        }
        i += 1;
    }
    state.t = t;
    state.y.copy_from_slice(&z[..n]);
    RunReport {
        steps,
        amps: lamps.stats(&f.obs_of),
        outcome,
        state: z[..n].to_vec(),
    }
}

/// Where the fixed-step loop is: grid point `i` at time `t`, and its bookkeeping.
struct At {
    i: usize,
    t: f64,
    countdown: usize,
    cached_t: f64,
    since_anchor: usize,
    steps: usize,
    /// The sink has seen enough: the run ends here.
    done: bool,
}

/// What a stretch shares with the general loop besides the step: the recorder, the lamps and
/// the bound.
struct Watch<'w, S: Sink> {
    sink: &'w mut S,
    probes: &'w mut [f64],
    n_probes: usize,
    every: usize,
    obs: &'w mut [f64],
    lamps: &'w mut Lamps,
    quiet: &'w mut Quiet,
    limit: f64,
    blowup: f64,
}

/// `z[..n] = y[..n]` for the few states of a folded program, without a call to `memmove`
/// (a copy of unknown length is one; at ~20 ns a step it showed).
#[inline(always)]
fn copy_states(n: usize, y: &[f64], z: &mut [f64]) {
    macro_rules! fixed {
        ($($c:literal)*) => {
            match n {
                $($c => z[..$c].copy_from_slice(&y[..$c]),)*
                _ => z[..n].copy_from_slice(&y[..n]),
            }
        };
    }
    fixed!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
}

/// A run of plain grid points (no breakpoint, not the last), each followed by a whole folded
/// step: the general loop's work at such a point — record, lamps, bound, step — in a loop of
/// that alone, specialised on the column count, with the same arithmetic, so that the run and
/// its lamps are the same bits with or without it. Where every entry of z = [y, u(t)] stays in
/// its interval — within the quiet bound's reach of its anchor (no row's lamp can change) and,
/// for an observed state, within the overload level (only its peak can change; NaN and ±∞
/// fail) — a point costs the states' peaks alone; elsewhere the rows are computed, the lamps
/// updated and the bound anchored anew. A value beyond any physical one ends the stretch before
/// anything changed, for the general loop to report.
struct Stretch {
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// The `Quiet::anchors` the intervals were drawn for (`u64::MAX`: none yet).
    anchors: u64,
    /// The next breakpoint and the grid's ε: a step to t1 needs t1 + ε < it, as `Grid::target`.
    breakpoint: f64,
    eps: f64,
}

impl Stretch {
    fn new(len: usize) -> Stretch {
        Stretch {
            lo: vec![f64::NEG_INFINITY; len],
            hi: vec![f64::INFINITY; len],
            anchors: u64::MAX,
            breakpoint: f64::INFINITY,
            eps: 0.0,
        }
    }

    /// The intervals from the bound's anchor and reach, the grid's next breakpoint.
    fn refresh(&mut self, f: &Folded, quiet: &Quiet, limit: f64, grid: &Grid) {
        self.breakpoint = grid.next_breakpoint();
        self.eps = grid.eps;
        self.intervals(f, quiet, limit);
    }

    /// The intervals, unless they are already those of the bound's anchor.
    #[inline(always)]
    fn intervals(&mut self, f: &Folded, quiet: &Quiet, limit: f64) {
        if self.anchors == quiet.anchors {
            return;
        }
        self.anchors = quiet.anchors;
        let (lo, hi) = (&mut self.lo, &mut self.hi);
        for (((lo, hi), a), r) in lo
            .iter_mut()
            .zip(hi.iter_mut())
            .zip(&quiet.anchor)
            .zip(&quiet.radius)
        {
            // (With `reach` = −∞, not yet anchored, lo = +∞ > hi = −∞: nothing passes. The
            // rounding of z₀ ± reach, ≤ ½ ulp(z₀), moves a row by ≤ ‖r‖₁·ulp(max|z₀|), far inside
            // the bound's margin of 1e-12·‖r‖₁·max|z₀|.)
            *lo = (a - r).max(-f64::MAX);
            *hi = (a + r).min(f64::MAX);
        }
        for &j in &f.state_obs {
            lo[j] = lo[j].max(-limit);
            hi[j] = hi[j].min(limit);
        }
    }

    /// Steps from `at` while the points qualify, up to point `end`; leaves `at` at the first
    /// point that does not (for the general loop).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn run<S: Sink>(
        &mut self,
        f: &Folded,
        dt: f64,
        t0: f64,
        end: usize,
        at: &mut At,
        z: &mut [f64],
        y_new: &mut [f64],
        phases: &mut [(f64, f64)],
        watch: &mut Watch<S>,
    ) {
        macro_rules! fixed {
            ($($c:literal)*) => {
                match f.step.cols {
                    $($c => self.run_fixed::<$c, S>(f, dt, t0, end, at, z, y_new, phases, watch),)*
                    _ => {}
                }
            };
        }
        fixed!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn run_fixed<const C: usize, S: Sink>(
        &mut self,
        f: &Folded,
        dt: f64,
        t0: f64,
        end: usize,
        at: &mut At,
        z: &mut [f64],
        y_new: &mut [f64],
        phases: &mut [(f64, f64)],
        w: &mut Watch<S>,
    ) {
        let (n, s) = (f.n, f.s);
        let r = f.moving.len();
        if at.t != at.cached_t {
            return;
        }
        // The sources as the general loop takes them: u(t + h) of the last step, and those with
        // a breakpoint (a step's level after one) evaluated anew. No step of the stretch
        // crosses a breakpoint, so after this first point carrying u(t + h) is the same.
        f.carry_sources(z);
        f.sources(at.t, at.t, true, &mut z[n..n + s]);
        while at.i < end {
            let t1 = t0 + (at.i + 1) as f64 * dt;
            let h = t1 - at.t;
            if !(t1 + self.eps < self.breakpoint && f.fits(h)) {
                return;
            }
            let zc: &[f64; C] = z[..C].try_into().expect("C columns");
            let (lo, hi): (&[f64; C], &[f64; C]) = (
                self.lo[..C].try_into().expect("C columns"),
                self.hi[..C].try_into().expect("C columns"),
            );
            let mut calm = true;
            for j in 0..C {
                calm &= lo[j] <= zc[j] && zc[j] <= hi[j];
            }
            let sampled = at.countdown == 0;
            if calm {
                if sampled && record(f, at.t, z, w) {
                    at.done = true;
                    return;
                }
                let lamps = &mut *w.lamps;
                for ((p, pt), &j) in lamps
                    .peak
                    .iter_mut()
                    .zip(lamps.peak_time.iter_mut())
                    .zip(&f.state_obs)
                {
                    let a = zc[j].abs();
                    let new_peak = a > *p;
                    *pt = if new_peak { at.t } else { *pt };
                    *p = if new_peak { a } else { *p };
                }
            } else {
                // The general loop's point with the rows computed (its order: the recorder, then
                // the lamps); a value beyond any physical one is left to it, untouched.
                f.observe(z, w.obs);
                if beyond(&z[..n], w.obs, w.blowup) {
                    return;
                }
                if sampled && record(f, at.t, z, w) {
                    at.done = true;
                    return;
                }
                w.lamps.observe(w.obs, at.t, h, w.limit);
                w.quiet
                    .anchor(&z[..n + s], at.i, w.obs, f, &w.lamps.peak, w.limit);
                self.intervals(f, w.quiet, w.limit);
            }
            at.countdown = if sampled {
                w.every.wrapping_sub(1)
            } else {
                at.countdown - 1
            };
            let (uh, u1) = z[n + s..].split_at_mut(r);
            let rotate = at.since_anchor < ANCHOR;
            at.since_anchor = if rotate { at.since_anchor + 1 } else { 0 };
            f.step_sources(at.t, h, rotate, phases, uh, u1);
            f.step.apply_fixed::<C>(z, y_new);
            copy_states(n, y_new, z);
            at.cached_t = at.t + h;
            at.steps += 1;
            at.t = t1;
            at.i += 1;
            if at.t != at.cached_t {
                return;
            }
            f.carry_sources(z);
        }
    }
}

/// The recorder's values at a point of a stretch; whether the sink has seen enough.
#[inline(always)]
fn record<S: Sink>(f: &Folded, t: f64, z: &[f64], w: &mut Watch<S>) -> bool {
    f.probes(z, w.probes);
    w.sink.sample(t, &w.probes[..w.n_probes]);
    w.sink.done()
}

/// The kernel's sources, one per column.
fn kinds(program: &Program, kernel: &Kernel) -> Vec<Source> {
    kernel
        .sources()
        .iter()
        .map(|&(source, _)| program.sources[source as usize])
        .collect()
}

/// The method's step composed as rows over [y, u(t), u_moving(t + h/2), u_moving(t + h), 1]:
/// the method's own formulas applied to linear forms instead of numbers, over
/// [y, u(t), u(t + h/2), u(t + h), 1], then each constant-within-a-step source's three
/// columns summed.
fn composed(
    d: &DenseMaps,
    n: usize,
    s: usize,
    method: Method,
    moving: &[usize],
    h: f64,
) -> Vec<f64> {
    let w = n + 3 * s + 1;
    // Each state as a linear form over z = [y, u(t), u(t + h/2), u(t + h), 1]: the method's
    // own formulas, applied to forms instead of numbers.
    let x0: Vec<f64> = (0..n * w)
        .map(|k| if k % w == k / w { 1.0 } else { 0.0 })
        .collect();
    // The derivative forms at the state forms `x`, sources at `stage` (0: t, 1: t + h/2,
    // 2: t + h), into `k`.
    let f = |x: &[f64], stage: usize, k: &mut [f64]| {
        k.fill(0.0);
        for i in 0..n {
            let a = &d.derivs[i * d.width..(i + 1) * d.width];
            let out = &mut k[i * w..(i + 1) * w];
            for (j, &aij) in a[..n].iter().enumerate() {
                if aij != 0.0 {
                    for (o, xj) in out.iter_mut().zip(&x[j * w..(j + 1) * w]) {
                        *o += aij * xj;
                    }
                }
            }
            for (c, &b) in a[n..n + s].iter().enumerate() {
                out[n + stage * s + c] += b;
            }
            out[w - 1] += a[n + s];
        }
    };
    let mut x1 = x0.clone();
    let mut stage_point = vec![0.0; n * w];
    let mut k: [Vec<f64>; 4] = std::array::from_fn(|_| vec![0.0; n * w]);
    f(&x0, 0, &mut k[0]);
    // Time 0 stands for t: a stage at h is the step's end.
    method.advance(0.0, h, &mut x1, &mut stage_point, &mut k, |at, x, k| {
        f(x, if at == h { 2 } else { 1 }, k)
    });
    let r = moving.len();
    let wc = n + s + 2 * r + 1;
    let mut compact = Vec::with_capacity(n * wc);
    for row in x1.chunks_exact(w) {
        compact.extend_from_slice(&row[..n]);
        for c in 0..s {
            let (a, b, e) = (row[n + c], row[n + s + c], row[n + 2 * s + c]);
            compact.push(if moving.contains(&c) { a } else { a + b + e });
        }
        compact.extend(moving.iter().map(|&c| row[n + s + c]));
        compact.extend(moving.iter().map(|&c| row[n + 2 * s + c]));
        compact.push(row[w - 1]);
    }
    compact
}

/// A bound that proves no lamp can change at a point without computing its values. Each value
/// is a linear form `r·z + c` over z = `[y, u(t)]`, so from the anchor `z₀`, where it was
/// computed, it moves by at most Σ|r_j|·|z_j − z₀_j|: while that stays below every value's slack
/// (the way to its peak or to the overload level, whichever is nearer) no peak, first time or
/// time over can change. Each column gets a radius, `reach · w_j`, its weight `w_j` the speed
/// it moved at between the last two anchors (so that a 50 V generator and a millivolt state
/// each get room for as many steps), and `reach` the largest that keeps every row below its
/// slack. *Frozen* columns, which cannot move while the others stay put (a state whose step is
/// the unit row; a state or step source at 0 that reads only such columns — a loop switched
/// off at its pot, a silenced generator), get radius 0, and a row that reads only those keeps
/// its very bits, so only a lit one stops the bound. Any weights give a sound bound; the slack
/// leaves a margin far above the rounding of either product, so the lamps are exactly those of
/// a check at every point.
struct Quiet {
    anchor: Vec<f64>,
    /// How many times it has been anchored, and the grid point of the last anchor.
    anchors: u64,
    at: usize,
    /// Per column, the largest |z_j − z₀_j| that is still quiet; −∞ (never quiet) until anchored.
    radius: Vec<f64>,
    /// Per column, its weight.
    weight: Vec<f64>,
    /// The zero columns and the frozen ones found for them, last time.
    zeros: u64,
    frozen: u64,
}

impl Quiet {
    fn new(f: &Folded) -> Quiet {
        let cols = f.bound.cols;
        Quiet {
            anchor: vec![0.0; cols],
            anchors: 0,
            at: 0,
            radius: vec![f64::NEG_INFINITY; cols],
            weight: vec![1.0; cols],
            zeros: 0,
            frozen: f.bound.frozen(0),
        }
    }

    /// Whether no value can have changed a lamp at `z`. Branch-free; NaN fails.
    #[inline(always)]
    fn holds(&self, z: &[f64]) -> bool {
        let mut ok = true;
        for ((a, b), r) in z.iter().zip(&self.anchor).zip(&self.radius) {
            ok &= (a - b).abs() <= *r;
        }
        ok
    }

    /// Anchors at `z`, grid point `i`, whose values `obs` the lamps (`peak`) have just seen.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn anchor(&mut self, z: &[f64], i: usize, obs: &[f64], f: &Folded, peak: &[f64], limit: f64) {
        let b = &f.bound;
        // The weights: each column's speed since the last anchor, at least 1e-6 of the fastest
        // (a column that stood still may still move); all 1 the first time, or when none moved.
        let steps = i.saturating_sub(self.at).max(1) as f64;
        let mut fastest = 0.0f64;
        for ((w, v), a) in self.weight.iter_mut().zip(z).zip(&self.anchor) {
            *w = (v - a).abs() / steps;
            fastest = fastest.max(*w);
        }
        // (NaN: a non-finite column; it fails every test below anyway.)
        let floor = if self.anchors > 0 && fastest > 0.0 && fastest.is_finite() {
            1e-6 * fastest
        } else {
            f64::INFINITY
        };
        for w in self.weight.iter_mut() {
            *w = if *w >= floor { *w } else { floor.min(1.0) };
        }
        self.anchor.copy_from_slice(z);
        self.anchors += 1;
        self.at = i;
        let zeros = b.zeros(z);
        if zeros != self.zeros {
            self.zeros = zeros;
            self.frozen = b.frozen(zeros);
        }
        let frozen = self.frozen;
        let ns = f.state_obs.len();
        let (obs, peak) = (&obs[ns..], &peak[ns..]);
        let big = z.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut d = f64::INFINITY;
        for (((o, row), &(margin, margin_per)), &p) in obs
            .iter()
            .zip(b.abs.chunks_exact(b.cols))
            .zip(&b.margin)
            .zip(peak)
        {
            let mut l = 0.0;
            for (j, (a, w)) in row.iter().zip(&self.weight).enumerate() {
                l += if frozen >> j & 1 == 0 { a * w } else { 0.0 };
            }
            // A row of frozen columns only keeps its bits: no margin, and only a lit one (its
            // slack < 0) stops the bound. (A NaN here — such a row exactly at its threshold —
            // is ignored by `min`, rightly; a NaN value never gets here: it ends the run as
            // diverged.)
            let (m, per) = if l > 0.0 {
                (margin + margin_per * big, (1.0 - 1e-12) / l)
            } else {
                (0.0, f64::INFINITY)
            };
            d = d.min((p.min(limit) - o.abs() - m) * per);
        }
        // Never +∞ (no rows, or only frozen ones): a non-finite state must still fail.
        let reach = d.min(f64::MAX);
        for (j, (r, w)) in self.radius.iter_mut().zip(&self.weight).enumerate() {
            // A lit or unreachable row (reach < 0) holds nothing, frozen columns included.
            *r = if reach < 0.0 {
                reach
            } else if frozen >> j & 1 == 1 {
                0.0
            } else {
                (reach * w).min(f64::MAX)
            };
        }
    }
}

/// What the bound knows of the distinct rows and of the step, for the whole run.
struct Bound {
    /// The columns it watches: `[y, u(t)]`.
    cols: usize,
    /// |r_j| of each row (padded rows too), row-major over `cols`.
    abs: Vec<f64>,
    /// Each row's rounding margin, `margin + margin_per · max|z₀|`: |r·z + c| ≤ ‖r‖₁·max|z| + |c|
    /// and ‖r‖₁·reach ≤ the limit; the rounding of either evaluation (≤ 49 terms, each off by
    /// ≲ 1.1e-16 of that) is far below 1e-12 of it.
    margin: Vec<(f64, f64)>,
    /// The states whose step row is the unit row: they never move, to the bit (bit j: column j;
    /// no masks beyond 64 columns, where nothing is frozen).
    fixed: u64,
    /// The columns that may rest at 0: states whose step has no constant, step sources.
    may_rest: u64,
    /// Per state, the columns its step row reads (all bits when it reads a moving source).
    reads: Vec<u64>,
}

impl Bound {
    #[allow(clippy::too_many_arguments)]
    fn new(
        step: &[f64],
        step_width: usize,
        n: usize,
        s: usize,
        rows: &[f64],
        row_width: usize,
        sources: &[Source],
        limit: f64,
    ) -> Bound {
        let cols = n + s;
        let n_rows = (rows.len() / row_width).div_ceil(LANES) * LANES;
        let mut abs = vec![0.0; n_rows * cols];
        let mut margin = vec![(0.0, 0.0); n_rows];
        for (i, row) in rows.chunks_exact(row_width).enumerate() {
            let (c, r) = row.split_last().expect("the constant column");
            for (a, v) in abs[i * cols..(i + 1) * cols].iter_mut().zip(r) {
                *a = v.abs();
            }
            let l1: f64 = r.iter().map(|v| v.abs()).sum();
            margin[i] = (1e-12 * (c.abs() + limit), 1e-12 * l1);
        }
        let (mut fixed, mut may_rest, mut reads) = (0u64, 0u64, vec![u64::MAX; n]);
        if cols <= 64 {
            for (j, row) in step.chunks_exact(step_width).enumerate() {
                let (c, r) = row.split_last().expect("the constant column");
                if r.iter()
                    .enumerate()
                    .all(|(k, &v)| v == if k == j { 1.0 } else { 0.0 })
                    && *c == 0.0
                {
                    fixed |= 1 << j;
                }
                if *c == 0.0 {
                    may_rest |= 1 << j;
                }
                if r[cols..].iter().all(|&v| v == 0.0) {
                    reads[j] = r[..cols]
                        .iter()
                        .enumerate()
                        .filter(|(_, &v)| v != 0.0)
                        .fold(0, |m, (k, _)| m | 1 << k);
                }
            }
            for (k, source) in sources.iter().enumerate() {
                if source.constant_in_step() {
                    may_rest |= 1 << (n + k);
                }
            }
        }
        Bound {
            cols,
            abs,
            margin,
            fixed,
            may_rest,
            reads,
        }
    }

    /// The columns of `z` at 0 that may rest there.
    #[inline(always)]
    fn zeros(&self, z: &[f64]) -> u64 {
        let mut zeros = 0u64;
        for (j, v) in z.iter().enumerate().take(self.cols.min(64)) {
            zeros |= u64::from(*v == 0.0) << j;
        }
        zeros & self.may_rest
    }

    /// The columns frozen for the `zeros`: the fixed states, and the largest set of zeros
    /// whose states read only that set.
    fn frozen(&self, zeros: u64) -> u64 {
        let mut rest = zeros;
        loop {
            let mut next = rest;
            for (j, &r) in self.reads.iter().enumerate() {
                if r & !rest != 0 {
                    next &= !(1 << j);
                }
            }
            if next == rest {
                return rest | self.fixed;
            }
            rest = next;
        }
    }
}

/// Rows per block of `Blocks`: two, one SSE2 register of the baseline x86-64 target (wider
/// blocks only pad more rows with zeros).
const LANES: usize = 2;

/// A small matrix with a constant column, stored in blocks of `LANES` rows column by column:
/// `out = M·z + k` as `LANES`-wide columns times broadcast entries of z, a loop the compiler
/// vectorises with no remainder (the rows are padded with zeros to a multiple of `LANES`).
struct Blocks {
    /// Columns of M (the constant excluded).
    cols: usize,
    /// Block b's column j at `b * cols + j`.
    data: Vec<[f64; LANES]>,
    konst: Vec<[f64; LANES]>,
}

impl Blocks {
    /// From row-major rows of `width` entries, the last one the constant.
    fn new(rows: &[f64], width: usize) -> Blocks {
        let cols = width - 1;
        let n = rows.len() / width;
        let blocks = n.div_ceil(LANES);
        let mut data = vec![[0.0; LANES]; blocks * cols];
        let mut konst = vec![[0.0; LANES]; blocks];
        for (i, row) in rows.chunks_exact(width).enumerate() {
            for (j, &v) in row[..cols].iter().enumerate() {
                data[(i / LANES) * cols + j][i % LANES] = v;
            }
            konst[i / LANES][i % LANES] = row[cols];
        }
        Blocks { cols, data, konst }
    }

    /// Rows, padded to a multiple of `LANES`.
    fn padded(&self) -> usize {
        LANES * self.konst.len()
    }

    /// `out = M·z + k`, each entry summed in column order (so every size gives the same bits).
    /// Up to 16 columns the column count is a constant: the loops unroll, with no bounds checks
    /// or iterator state left in them.
    #[inline(always)]
    fn apply(&self, z: &[f64], out: &mut [f64]) {
        macro_rules! fixed {
            ($($c:literal)*) => {
                match self.cols {
                    $($c => self.apply_fixed::<$c>(z, out),)*
                    _ => self.apply_any(z, out),
                }
            };
        }
        fixed!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
    }

    #[inline(always)]
    fn apply_fixed<const C: usize>(&self, z: &[f64], out: &mut [f64]) {
        let z: &[f64; C] = z[..C].try_into().expect("C columns");
        for (blk, (k, o)) in self
            .data
            .chunks_exact(C)
            .zip(self.konst.iter().zip(out.chunks_exact_mut(LANES)))
        {
            let blk: &[[f64; LANES]; C] = blk.try_into().expect("C columns");
            let mut acc = *k;
            for j in 0..C {
                for l in 0..LANES {
                    acc[l] += blk[j][l] * z[j];
                }
            }
            o.copy_from_slice(&acc);
        }
    }

    fn apply_any(&self, z: &[f64], out: &mut [f64]) {
        let z = &z[..self.cols];
        for (b, (k, o)) in self
            .konst
            .iter()
            .zip(out.chunks_exact_mut(LANES))
            .enumerate()
        {
            let blk = &self.data[b * self.cols..(b + 1) * self.cols];
            let mut acc = *k;
            for (c, &x) in blk.iter().zip(z) {
                for l in 0..LANES {
                    acc[l] += c[l] * x;
                }
            }
            o.copy_from_slice(&acc);
        }
    }
}
