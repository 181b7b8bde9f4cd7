//! The folded step of a linear time-invariant program (one with a kernel): the whole RK4 (or
//! Heun, Euler) step composed once per run into one matrix,
//! `y(t + h) = G · [y, u(t), u(t + h/2), u(t + h)] + g`, and the watched amplifiers and probes
//! as rows over `[y, u(t), 1]`. It is the same method, only its products are summed in another
//! order: it agrees with the stage-by-stage step to rounding.

use super::exact;
use super::grid::Grid;
use super::lamps::Lamps;
use super::{observe, Method, Outcome, RunConfig, RunReport, Sink, State, DIVERGED};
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
    /// How far each row's value (padding included) can move with `[y, u(t)]`.
    reach: Vec<Reach>,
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
        // A state whose derivative is identically 0 never moves (its step row is the unit row,
        // so even its rounding is exact): the bound leaves its column out.
        let fixed: Vec<bool> = (0..n + s)
            .map(|j| j < n && d.derivs[j * dw..(j + 1) * dw].iter().all(|&v| v == 0.0))
            .collect();
        let norm = |r: &[f64]| -> Reach {
            let (c, a) = r.split_last().expect("the constant column");
            let l1: f64 = a
                .iter()
                .zip(&fixed)
                .filter(|(_, &x)| !x)
                .map(|(v, _)| v.abs())
                .sum();
            Reach::new(l1, c.abs(), program.overload)
        };
        let reach: Vec<Reach> = rows
            .chunks_exact(dw)
            .map(norm)
            .chain(std::iter::repeat(Reach::new(0.0, 0.0, 0.0)))
            .take((rows.len() / dw).div_ceil(4) * 4)
            .collect();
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
            reach,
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
    let mut quiet = Quiet::new(n + s);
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
        // The stretch (`Stretch::run`): the points where this loop would change no lamp and
        // compute nothing but the step, taken in a loop of that alone.
        if countdown > 0 && i + 1 < steps_total && t == cached_t && i >= idle_until {
            let mut at = At {
                i,
                t,
                countdown,
                cached_t,
                since_anchor,
                steps,
            };
            let end = (i + countdown).min(steps_total - 1);
            stretch.refresh(f, &quiet, limit, &grid);
            stretch.run(
                f,
                cfg.dt,
                t0,
                end,
                &mut at,
                &mut z,
                &mut y_new,
                &mut phases,
                &mut lamps,
            );
            if at.i == i {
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
            let mut bad = z[..n].iter().fold(0.0, |a, v| a + v * 0.0) != 0.0;
            for o in &obs[..seen] {
                // Negated on purpose: NaN must count as bad, and `>` would let it pass.
                #[allow(clippy::neg_cmp_op_on_partial_ord)]
                let out = !(o.abs() <= blowup);
                bad |= out;
            }
            if bad {
                // The rows were skipped under a quiet bound: compute them for the report.
                if quiet_rows {
                    f.observe(&z, &mut obs);
                }
                let mut amps = lamps.stats(&f.obs_of);
                for (w, &o) in watched.iter_mut().zip(&f.obs_of) {
                    *w = obs[o];
                }
                let diverged = observe(&watched, &z[..n], &mut amps, t, h.max(0.0), limit, blowup);
                lamps = Lamps::from_stats(&amps, &f.obs_of, obs.len());
                if let Some(m) = diverged {
                    outcome = Outcome::Diverged { monitor: m, t };
                    break 'grid;
                }
            } else {
                lamps.observe(&obs[..seen], t, h.max(0.0), limit);
            }
            if !quiet_rows {
                quiet.anchor(&z[..n + s], &obs, f, &lamps.peak, limit);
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
                z[..n].copy_from_slice(&y_new[..n]);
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
}

/// A run of points that are not recorded, each followed by a whole folded step (no breakpoint,
/// not the last), while every entry of z = [y, u(t)] stays in its interval: within the quiet
/// bound's reach of its anchor (so no row's lamp can change) and, for an observed state, within
/// the overload level (so only its peak can change, which the stretch updates as `Lamps` does;
/// NaN and ±∞ fail). There the general loop would compute nothing but the step and the states'
/// peaks, so the stretch does only that, with the same arithmetic: the run and its lamps are
/// the same with or without it.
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
        if self.anchors == quiet.anchors {
            return;
        }
        self.anchors = quiet.anchors;
        let (lo, hi) = (&mut self.lo, &mut self.hi);
        for ((lo, hi), a) in lo.iter_mut().zip(hi.iter_mut()).zip(&quiet.anchor) {
            // (With `reach` = −∞, not yet anchored, lo = +∞ > hi = −∞: nothing passes. The
            // rounding of z₀ ± reach, ≤ ½ ulp(z₀), moves a row by ≤ ‖r‖₁·ulp(max|z₀|), far inside
            // the bound's margin of 1e-12·‖r‖₁·max|z₀|.)
            *lo = (a - quiet.reach).max(-f64::MAX);
            *hi = (a + quiet.reach).min(f64::MAX);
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
    fn run(
        &self,
        f: &Folded,
        dt: f64,
        t0: f64,
        end: usize,
        at: &mut At,
        z: &mut [f64],
        y_new: &mut [f64],
        phases: &mut [(f64, f64)],
        lamps: &mut Lamps,
    ) {
        macro_rules! fixed {
            ($($c:literal)*) => {
                match f.step.cols {
                    $($c => self.run_fixed::<$c>(f, dt, t0, end, at, z, y_new, phases, lamps),)*
                    _ => {}
                }
            };
        }
        fixed!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn run_fixed<const C: usize>(
        &self,
        f: &Folded,
        dt: f64,
        t0: f64,
        end: usize,
        at: &mut At,
        z: &mut [f64],
        y_new: &mut [f64],
        phases: &mut [(f64, f64)],
        lamps: &mut Lamps,
    ) {
        let n = f.n;
        let ns = f.state_obs.len();
        let (peak, peak_time) = (&mut lamps.peak[..ns], &mut lamps.peak_time[..ns]);
        let r = f.moving.len();
        let (lo, hi): (&[f64; C], &[f64; C]) = (
            self.lo[..C].try_into().expect("C columns"),
            self.hi[..C].try_into().expect("C columns"),
        );
        while at.i < end && at.t == at.cached_t {
            f.carry_sources(z);
            let zc: &[f64; C] = z[..C].try_into().expect("C columns");
            let mut calm = true;
            for j in 0..C {
                calm &= lo[j] <= zc[j] && zc[j] <= hi[j];
            }
            let t1 = t0 + (at.i + 1) as f64 * dt;
            let h = t1 - at.t;
            if !(calm && t1 + self.eps < self.breakpoint && f.fits(h)) {
                return;
            }
            for ((p, pt), &j) in peak.iter_mut().zip(peak_time.iter_mut()).zip(&f.state_obs) {
                let a = zc[j].abs();
                let new_peak = a > *p;
                *pt = if new_peak { at.t } else { *pt };
                *p = if new_peak { a } else { *p };
            }
            at.countdown -= 1;
            let (uh, u1) = z[n + f.s..].split_at_mut(r);
            let rotate = at.since_anchor < ANCHOR;
            at.since_anchor = if rotate { at.since_anchor + 1 } else { 0 };
            f.step_sources(at.t, h, rotate, phases, uh, u1);
            f.step.apply_fixed::<C>(z, y_new);
            z[..n].copy_from_slice(&y_new[..n]);
            at.cached_t = at.t + h;
            at.steps += 1;
            at.t = t1;
            at.i += 1;
        }
    }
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
/// computed, it moves by at most ‖r‖₁·max|z − z₀|: while that stays below every value's slack
/// (the way to its peak or to the overload level, whichever is nearer) no peak, first time or
/// time over can change. The slack leaves a margin far above the rounding of either product, so
/// the lamps are exactly those of a check at every point.
struct Quiet {
    anchor: Vec<f64>,
    /// How many times it has been anchored.
    anchors: u64,
    /// The largest max|z − z₀| that is still quiet; −∞ (never quiet) until anchored.
    reach: f64,
}

impl Quiet {
    fn new(len: usize) -> Quiet {
        Quiet {
            anchor: vec![0.0; len],
            anchors: 0,
            reach: f64::NEG_INFINITY,
        }
    }

    /// Whether no value can have changed a lamp at `z`. Branch-free; NaN fails.
    #[inline(always)]
    fn holds(&self, z: &[f64]) -> bool {
        let mut ok = true;
        for (a, b) in z.iter().zip(&self.anchor) {
            ok &= (a - b).abs() <= self.reach;
        }
        ok
    }

    /// Anchors at `z`, whose values `obs` the lamps (`peak`) have just seen.
    #[inline(always)]
    fn anchor(&mut self, z: &[f64], obs: &[f64], f: &Folded, peak: &[f64], limit: f64) {
        self.anchor.copy_from_slice(z);
        self.anchors += 1;
        let ns = f.state_obs.len();
        let (obs, reach, peak) = (&obs[ns..], &f.reach[..], &peak[ns..]);
        let big = z.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut d = f64::INFINITY;
        for ((o, r), &p) in obs.iter().zip(reach).zip(peak) {
            // (A NaN here — a constant value exactly at its threshold — is ignored by `min`,
            // rightly; a NaN value never gets here: it ends the run as diverged.)
            d = d.min((p.min(limit) - o.abs() - r.margin - r.margin_per * big) * r.per);
        }
        // Never +∞ (no rows, or only constant ones): a non-finite state must still fail.
        self.reach = d.min(f64::MAX);
    }
}

/// One value's `r·z + c` seen from the bound: it moves by at most ‖r‖₁·max|Δz| (the fixed
/// columns left out), and a margin for rounding is kept free.
#[derive(Clone, Copy, Debug)]
struct Reach {
    /// 1 / ‖r‖₁, shrunk by 1e-12; +∞ for a constant value, so that it only stops the bound when
    /// it is lit (its slack is negative).
    per: f64,
    /// The margin: `margin + margin_per · max|z₀|`. |r·z + c| ≤ ‖r‖₁·(max|z₀| + reach) + |c|
    /// and ‖r‖₁·reach ≤ the limit; the rounding of either evaluation (≤ 49 terms, each off by
    /// ≲ 1.1e-16 of that) is far below 1e-12 of it.
    margin: f64,
    margin_per: f64,
}

impl Reach {
    fn new(l1: f64, konst: f64, limit: f64) -> Reach {
        if l1 == 0.0 {
            return Reach {
                per: f64::INFINITY,
                margin: 0.0,
                margin_per: 0.0,
            };
        }
        Reach {
            per: (1.0 - 1e-12) / l1,
            margin: 1e-12 * (konst + limit),
            margin_per: 1e-12 * l1,
        }
    }
}

/// A small matrix with a constant column, stored in blocks of four rows column by column:
/// `out = M·z + k` as 4-wide columns times broadcast entries of z, a loop the compiler
/// vectorises with no remainder (the rows are padded with zeros to a multiple of four).
struct Blocks {
    /// Columns of M (the constant excluded).
    cols: usize,
    /// Block b's column j at `b * cols + j`.
    data: Vec<[f64; 4]>,
    konst: Vec<[f64; 4]>,
}

impl Blocks {
    /// From row-major rows of `width` entries, the last one the constant.
    fn new(rows: &[f64], width: usize) -> Blocks {
        let cols = width - 1;
        let n = rows.len() / width;
        let blocks = n.div_ceil(4);
        let mut data = vec![[0.0; 4]; blocks * cols];
        let mut konst = vec![[0.0; 4]; blocks];
        for (i, row) in rows.chunks_exact(width).enumerate() {
            for (j, &v) in row[..cols].iter().enumerate() {
                data[(i / 4) * cols + j][i % 4] = v;
            }
            konst[i / 4][i % 4] = row[cols];
        }
        Blocks { cols, data, konst }
    }

    /// Rows, padded to a multiple of four.
    fn padded(&self) -> usize {
        4 * self.konst.len()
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
            .zip(self.konst.iter().zip(out.chunks_exact_mut(4)))
        {
            let blk: &[[f64; 4]; C] = blk.try_into().expect("C columns");
            let mut acc = *k;
            for j in 0..C {
                for l in 0..4 {
                    acc[l] += blk[j][l] * z[j];
                }
            }
            o.copy_from_slice(&acc);
        }
    }

    fn apply_any(&self, z: &[f64], out: &mut [f64]) {
        let z = &z[..self.cols];
        for (b, (k, o)) in self.konst.iter().zip(out.chunks_exact_mut(4)).enumerate() {
            let blk = &self.data[b * self.cols..(b + 1) * self.cols];
            let mut acc = *k;
            for (c, &x) in blk.iter().zip(z) {
                for l in 0..4 {
                    acc[l] += c[l] * x;
                }
            }
            o.copy_from_slice(&acc);
        }
    }
}
