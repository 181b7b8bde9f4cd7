//! The folded step of a large linear program (a sparse kernel, no dense maps): the method's
//! whole step composed once per run into one sparse matrix,
//! `y(t + h) = M · [y, u(t), u_moving(t + h/2), u_moving(t + h)] + m`, and the watched
//! amplifiers that are not ± a state as sparse rows over `[y, u(t)]`. The same method, its
//! products summed in another order: it agrees with the stage-by-stage step to rounding.
//!
//! The matrix is composed by `Method::advance` itself, run on probe vectors: the columns are
//! coloured so that no two of one colour share a row of M's pattern (the states reachable in
//! as many hops of the derivative rows as the method has stages), and one step of the probe
//! with ones at a colour's columns gives each of them exactly. Cost: a step per colour (5 for a
//! chain) and per source column.

use super::grid::Grid;
use super::lamps::{beyond, Lamps};
use super::{Method, Outcome, RunConfig, RunReport, Sink, State, DIVERGED};
use crate::program::{Kernel, Program};
use std::collections::HashMap;

/// Composition gives up (the plain loop runs) beyond this many probe steps ...
const MAX_GROUPS: usize = 64;
/// ... or when the step has more than this many times the derivative rows' nonzeros plus n:
/// a dense coupling fills in.
const MAX_FILL: usize = 8;

/// Compressed sparse rows over a z vector, each with a constant.
struct Csr {
    start: Vec<usize>,
    col: Vec<u32>,
    val: Vec<f64>,
    konst: Vec<f64>,
}

impl Csr {
    fn new() -> Csr {
        Csr {
            start: vec![0],
            col: Vec::new(),
            val: Vec::new(),
            konst: Vec::new(),
        }
    }

    fn push(&mut self, terms: impl IntoIterator<Item = (u32, f64)>, konst: f64) {
        for (c, v) in terms {
            if v != 0.0 {
                self.col.push(c);
                self.val.push(v);
            }
        }
        self.konst.push(konst);
        self.start.push(self.col.len());
    }

    fn rows(&self) -> usize {
        self.konst.len()
    }

    fn row(&self, i: usize) -> (&[u32], &[f64]) {
        let (s, e) = (self.start[i], self.start[i + 1]);
        (&self.col[s..e], &self.val[s..e])
    }

    /// Row `i`'s columns (of a pattern, which has no values).
    fn cols(&self, i: usize) -> &[u32] {
        &self.col[self.start[i]..self.start[i + 1]]
    }

    /// `out = rows · z + konst`, each entry summed in column order.
    #[inline(always)]
    fn apply(&self, z: &[f64], out: &mut [f64]) {
        for ((o, w), &k) in out.iter_mut().zip(self.start.windows(2)).zip(&self.konst) {
            let (cols, vals) = (&self.col[w[0]..w[1]], &self.val[w[0]..w[1]]);
            let mut acc = k;
            for (&c, &v) in cols.iter().zip(vals) {
                acc += v * z[c as usize];
            }
            *o = acc;
        }
    }
}

/// The step's rows in groups of four, each group's terms padded to its longest row and stored
/// lane by lane (so that four rows are summed side by side, four independent chains instead of
/// one). A padding term reads `zero`, an entry of z that is always +0, times −0: it adds −0,
/// which leaves every sum as it was, so each row is summed exactly as `Csr::apply` sums it.
struct Packed {
    /// Each group's first term.
    start: Vec<usize>,
    col: Vec<[u32; 4]>,
    val: Vec<[f64; 4]>,
    konst: Vec<[f64; 4]>,
    /// One more than the largest column: `apply` checks z against it once, not per term.
    width: usize,
}

impl Packed {
    fn new(rows: &Csr, zero: u32) -> Packed {
        let n = rows.rows();
        let mut p = Packed {
            start: vec![0],
            col: Vec::new(),
            val: Vec::new(),
            konst: Vec::new(),
            width: zero as usize + 1,
        };
        for g in 0..n.div_ceil(4) {
            let lanes = 4 * g..(4 * g + 4).min(n);
            let width = lanes
                .clone()
                .map(|i| rows.row(i).0.len())
                .max()
                .unwrap_or(0);
            let mut konst = [0.0; 4];
            for k in 0..width {
                let (mut c, mut v) = ([zero; 4], [-0.0; 4]);
                for (l, i) in lanes.clone().enumerate() {
                    let (cols, vals) = rows.row(i);
                    if k < cols.len() {
                        (c[l], v[l]) = (cols[k], vals[k]);
                    }
                    konst[l] = rows.konst[i];
                }
                p.col.push(c);
                p.val.push(v);
            }
            p.konst.push(konst);
            p.start.push(p.col.len());
        }
        p.width = p
            .col
            .iter()
            .flatten()
            .map(|&c| c as usize + 1)
            .fold(p.width, usize::max);
        p
    }

    /// `out = rows · z + konst` (`out` as long as the rows).
    #[inline(always)]
    fn apply(&self, z: &[f64], out: &mut [f64]) {
        assert!(z.len() >= self.width, "z covers every column");
        for ((o, w), k) in out
            .chunks_mut(4)
            .zip(self.start.windows(2))
            .zip(&self.konst)
        {
            let mut acc = *k;
            for (c, v) in self.col[w[0]..w[1]].iter().zip(&self.val[w[0]..w[1]]) {
                for l in 0..4 {
                    // SAFETY: every column is below `width` (`new` computed it over all of
                    // them; the fields are private and never written after) and `z` is at
                    // least that long, asserted above.
                    acc[l] += v[l] * unsafe { *z.get_unchecked(c[l] as usize) };
                }
            }
            for (o, a) in o.iter_mut().zip(acc) {
                *o = a;
            }
        }
    }
}

pub(super) struct Sparse<'a> {
    program: &'a Program,
    kernel: &'a Kernel,
    n: usize,
    s: usize,
    /// The step length the matrix was composed for.
    h: f64,
    /// n rows over z = [y, u(t), u_moving(t + h/2), u_moving(t + h), 0].
    step: Packed,
    /// The distinct computed monitor rows, over `[y, u(t)]`.
    rows: Csr,
    /// Monitor values to check, in order: the states gathered from `state_obs`, then `rows`.
    state_obs: Vec<usize>,
    /// Whether the monitor values are just `y[..state_obs.len()]` (no rows, states in order):
    /// then they are read in place.
    in_place: bool,
    /// Index into the observed values of each monitor.
    obs_of: Vec<usize>,
    /// Sources whose value is a function of time alone, so that u(t + h) of one step serves as
    /// u(t) of the next.
    smooth: Vec<bool>,
    /// The sources not constant within a step (columns for u(t + h/2) and u(t + h)).
    moving: Vec<usize>,
}

impl<'a> Sparse<'a> {
    /// Composes the step for `h`, or `None`: no sparse-only linear kernel, the exact method,
    /// or a step that would fill in.
    pub fn new(program: &'a Program, method: Method, h: f64) -> Option<Sparse<'a>> {
        let kernel = program.kernel.as_ref()?;
        if kernel.dense().is_some() || !kernel.is_linear() {
            return None;
        }
        let hops = match method {
            Method::Euler => 1,
            Method::Heun => 2,
            Method::Rk4 => 4,
            Method::Exact => return None,
        };
        let n = program.n_states;
        let s = kernel.sources().len();
        // Column of each slot: states keep theirs, source k's output is n + k.
        let mut col_of = vec![u32::MAX; kernel.n_slots()];
        for (j, c) in col_of.iter_mut().enumerate().take(n) {
            *c = j as u32;
        }
        for (k, &(_, slot)) in kernel.sources().iter().enumerate() {
            col_of[slot as usize] = (n + k) as u32;
        }
        let mut mapped = Csr::new();
        for (watched, rows) in [(false, n), (true, program.monitors.len())] {
            for i in 0..rows {
                let (cols, vals, konst) = kernel.sparse_row(watched, i);
                let cols = cols.iter().map(|&c| col_of[c as usize]);
                mapped.push(cols.zip(vals.iter().copied()), konst);
            }
        }
        if mapped.col.contains(&u32::MAX) {
            return None;
        }
        // The derivatives are the first n rows, the monitors the others.
        let derivs = &mapped;
        let moving: Vec<usize> = (0..s)
            .filter(|&c| !program.sources[kernel.sources()[c].0 as usize].constant_in_step())
            .collect();
        let step = compose(derivs, n, s, method, hops, &moving, h)?;
        let step = Packed::new(&step, (n + s + 2 * moving.len()) as u32);

        // Monitors: ± one state is read off the state; the other rows are computed once per
        // distinct row up to sign (found by hashing, sign fixed by the first term).
        let mut rows = Csr::new();
        let mut state_obs = Vec::new();
        let mut state_at = vec![usize::MAX; n];
        let mut row_at: HashMap<(Vec<(u32, u64)>, u64), usize> = HashMap::new();
        let mut reps = Vec::with_capacity(program.monitors.len());
        for m in 0..program.monitors.len() {
            let ((cols, vals), konst) = (mapped.row(n + m), mapped.konst[n + m]);
            if let ([j], [v]) = (cols, vals) {
                let j = *j as usize;
                if j < n && v.abs() == 1.0 && konst == 0.0 {
                    if state_at[j] == usize::MAX {
                        state_at[j] = state_obs.len();
                        state_obs.push(j);
                    }
                    reps.push((true, state_at[j]));
                    continue;
                }
            }
            let terms: Vec<(u32, f64)> = cols.iter().copied().zip(vals.iter().copied()).collect();
            let flip = terms.first().map_or(konst, |t| t.1) < 0.0;
            let sign = if flip { -1.0 } else { 1.0 };
            let key = (
                terms
                    .iter()
                    .map(|&(c, v)| (c, (sign * v + 0.0).to_bits()))
                    .collect(),
                (sign * konst + 0.0).to_bits(),
            );
            let next = rows.rows();
            let r = *row_at.entry(key).or_insert(next);
            if r == next {
                rows.push(terms, konst);
            }
            reps.push((false, r));
        }
        let ns = state_obs.len();
        let in_place = rows.rows() == 0 && state_obs.iter().enumerate().all(|(i, &j)| i == j);
        let obs_of = reps
            .iter()
            .map(|&(state, o)| if state { o } else { ns + o })
            .collect();
        let smooth = kernel
            .sources()
            .iter()
            .map(|&(source, _)| program.sources[source as usize].smooth())
            .collect();
        Some(Sparse {
            program,
            kernel,
            n,
            s,
            h,
            step,
            rows,
            state_obs,
            in_place,
            obs_of,
            smooth,
            moving,
        })
    }

    /// Whether a step of `h` may use the composed matrix (the grid's steps differ from `dt`
    /// only by the rounding of `t0 + i·dt`).
    #[inline]
    fn fits(&self, h: f64) -> bool {
        (h - self.h).abs() <= 1e-9 * self.h
    }

    /// The sources at `t` into `u`; a smooth one keeps its value when `cached` says `u`
    /// already holds this very time.
    #[inline]
    fn sources(&self, t: f64, cached: bool, u: &mut [f64]) {
        for ((u, &(source, _)), &smooth) in
            u.iter_mut().zip(self.kernel.sources()).zip(&self.smooth)
        {
            if !(cached && smooth) {
                *u = self.program.sources[source as usize].value(t, t);
            }
        }
    }

    /// The moving sources at t + h/2 and t + h of a step from `t`, into their columns of z.
    #[inline]
    fn step_sources(&self, t: f64, h: f64, z: &mut [f64]) {
        let (n, s, r) = (self.n, self.s, self.moving.len());
        for (m, &k) in self.moving.iter().enumerate() {
            let source = &self.program.sources[self.kernel.sources()[k].0 as usize];
            z[n + s + m] = source.value(t + 0.5 * h, t);
            z[n + s + r + m] = source.value(t + h, t);
        }
    }

    /// After a folded step to `t + h`: each moving source's u(t + h) as the next step's u(t).
    #[inline]
    fn carry_sources(&self, z: &mut [f64]) {
        let (n, s, r) = (self.n, self.s, self.moving.len());
        for (m, &k) in self.moving.iter().enumerate() {
            z[n + k] = z[n + s + r + m];
        }
    }

    fn observed(&self) -> usize {
        self.state_obs.len() + self.rows.rows()
    }

    /// The distinct monitor values at `[y, u(t)]`: in place, or computed into `obs`.
    #[inline]
    fn observe<'z>(&self, z: &'z [f64], obs: &'z mut [f64]) -> &'z [f64] {
        if self.in_place {
            return &z[..self.state_obs.len()];
        }
        let (states, rows) = obs.split_at_mut(self.state_obs.len());
        for (o, &j) in states.iter_mut().zip(&self.state_obs) {
            *o = z[j];
        }
        self.rows.apply(z, rows);
        obs
    }
}

/// The step as rows over z = [y, u(t), u_moving(t + h/2), u_moving(t + h)], composed by
/// `Method::advance` on probes (see the module's comment), or `None` when it would fill in.
fn compose(
    derivs: &Csr,
    n: usize,
    s: usize,
    method: Method,
    hops: usize,
    moving: &[usize],
    h: f64,
) -> Option<Csr> {
    let budget = MAX_FILL * (derivs.col.len() + n);
    // The pattern of the states' part: row i reaches the states within `hops` of it.
    let mut pattern = Csr::new();
    let mut stamp = vec![usize::MAX; n];
    let mut level: Vec<u32> = Vec::new();
    let mut next: Vec<u32> = Vec::new();
    let mut row: Vec<u32> = Vec::new();
    for i in 0..n {
        row.clear();
        level.clear();
        stamp[i] = i;
        row.push(i as u32);
        level.push(i as u32);
        for _ in 0..hops {
            next.clear();
            for &r in &level {
                for &c in derivs.row(r as usize).0 {
                    let c = c as usize;
                    if c < n && stamp[c] != i {
                        stamp[c] = i;
                        next.push(c as u32);
                    }
                }
            }
            row.extend_from_slice(&next);
            std::mem::swap(&mut level, &mut next);
        }
        row.sort_unstable();
        pattern.col.extend_from_slice(&row);
        pattern.start.push(pattern.col.len());
        if pattern.col.len() > budget {
            return None;
        }
    }
    // Greedy colouring of the columns: two columns sharing a row get different colours. The
    // work is Σ (row length)², bounded with the fill.
    let mut by_col = Csr::new();
    by_col.start = vec![0; n + 1];
    for &j in &pattern.col {
        by_col.start[j as usize + 1] += 1;
    }
    for j in 0..n {
        by_col.start[j + 1] += by_col.start[j];
    }
    by_col.col = vec![0; pattern.col.len()];
    let mut fill = by_col.start.clone();
    for i in 0..n {
        for &j in pattern.cols(i) {
            by_col.col[fill[j as usize]] = i as u32;
            fill[j as usize] += 1;
        }
    }
    let mut color = vec![usize::MAX; n];
    let mut taken = [usize::MAX; MAX_GROUPS];
    let mut colors = 0;
    let mut work = 0usize;
    for j in 0..n {
        for &i in by_col.cols(j) {
            let cols = pattern.cols(i as usize);
            work += cols.len();
            for &c in cols {
                if let Some(t) = taken.get_mut(color[c as usize]) {
                    *t = j;
                }
            }
        }
        if work > MAX_GROUPS * budget {
            return None;
        }
        let c = taken.iter().position(|&t| t != j)?;
        color[j] = c;
        colors = colors.max(c + 1);
    }
    drop(by_col);

    // The probes: each colour over y, each source column over u (a source constant within the
    // step at all three of its times, a moving one at each time alone), the constant.
    let r = moving.len();
    let mut probes: Vec<(Vec<(usize, usize)>, bool)> =
        (0..colors).map(|_| (vec![], false)).collect();
    let mut source_cols = Vec::new();
    for c in 0..s {
        if moving.contains(&c) {
            source_cols.push(vec![(0, c)]);
        } else {
            source_cols.push(vec![(0, c), (1, c), (2, c)]);
        }
    }
    for &c in moving {
        source_cols.push(vec![(1, c)]);
    }
    for &c in moving {
        source_cols.push(vec![(2, c)]);
    }
    probes.extend(source_cols.into_iter().map(|u| (u, false)));
    probes.push((vec![], true));
    if probes.len() > 2 * MAX_GROUPS {
        return None;
    }
    // All probes in one step of the method: entry i·G + g of each vector is state i under
    // probe g (the method's formulas act entry by entry, so they apply to each probe alone).
    let groups = probes.len();
    let mut u = vec![0.0; 3 * s * groups];
    let mut one = vec![0.0; groups];
    for (g, (us, konst)) in probes.iter().enumerate() {
        for &(stage, c) in us {
            u[(3 * c + stage) * groups + g] = 1.0;
        }
        one[g] = if *konst { 1.0 } else { 0.0 };
    }
    // The derivatives at the stage point `x`, sources at `stage` (0: t, 1: t + h/2, 2: t + h),
    // of every probe.
    let f = |x: &[f64], stage: usize, k: &mut [f64]| {
        for (i, k) in k.chunks_exact_mut(groups).enumerate() {
            let (cols, vals) = derivs.row(i);
            for (k, o) in k.iter_mut().zip(&one) {
                *k = derivs.konst[i] * o;
            }
            for (&c, &v) in cols.iter().zip(vals) {
                let c = c as usize;
                let from = if c < n {
                    &x[c * groups..(c + 1) * groups]
                } else {
                    let at = (3 * (c - n) + stage) * groups;
                    &u[at..at + groups]
                };
                for (k, x) in k.iter_mut().zip(from) {
                    *k += v * x;
                }
            }
        }
    };
    let mut y = vec![0.0; n * groups];
    for (j, &c) in color.iter().enumerate() {
        y[j * groups + c] = 1.0;
    }
    let mut slots = vec![0.0; n * groups];
    let mut k: [Vec<f64>; 4] = std::array::from_fn(|_| vec![0.0; n * groups]);
    f(&y, 0, &mut k[0]);
    // Time 0 stands for t: a stage at h is the step's end.
    method.advance(0.0, h, &mut y, &mut slots, &mut k, |at, x, k| {
        f(x, if at == h { 2 } else { 1 }, k)
    });
    drop((slots, k));
    let out = |i: usize, g: usize| y[i * groups + g];
    let (sources_at, konst_at) = (colors, probes.len() - 1);
    let mut step = Csr::new();
    step.col.reserve(pattern.col.len() + n * (s + 2 * r));
    step.val.reserve(pattern.col.len() + n * (s + 2 * r));
    for i in 0..n {
        let states = pattern
            .cols(i)
            .iter()
            .map(|&j| (j, out(i, color[j as usize])));
        let inputs = (0..s + 2 * r).map(|c| ((n + c) as u32, out(i, sources_at + c)));
        step.push(states.chain(inputs), out(i, konst_at));
        if step.col.len() > budget {
            return None;
        }
    }
    Some(step)
}

/// The fixed-step loop of `super::solve_with_policy` on the sparse folded step: per point the
/// sources once per distinct time, every lamp (the states' read off the state, the other
/// distinct rows by one product) updated branch-free, one product for the step; the signals
/// at output times from the full evaluation, as the plain loop. A step of another length (a
/// source breakpoint, the last step) takes the stage-by-stage kernel step.
pub(super) fn solve(
    f: &Sparse,
    cfg: &RunConfig,
    state: &mut State,
    sink: &mut impl Sink,
) -> RunReport {
    let p = f.program;
    let (n, s, r) = (f.n, f.s, f.moving.len());
    let t0 = state.t;
    // z = [y, u(t), u_moving(t + h/2), u_moving(t + h), 0]; the step writes the next y into
    // `z_next`, and the two are swapped.
    let mut z = vec![0.0; n + s + 2 * r + 1];
    z[..n].copy_from_slice(&state.y);
    let mut z_next = z.clone();
    let mut obs = vec![0.0; f.observed()];
    let mut lamps = Lamps::new(obs.len());
    let mut watched = vec![0.0; p.monitors.len()];
    let mut probes = vec![0.0; p.probes.len()];
    let limit = p.overload;
    let blowup = DIVERGED * limit;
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
    'grid: for i in 0..=steps_total {
        let multiple = countdown == 0;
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
            f.sources(t, cached, &mut z[n..n + s]);
            if grid.sampling_with(i, t, multiple) {
                slots[..n].copy_from_slice(&z[..n]);
                p.eval(t, t, &mut slots, &mut k[0]);
                for (v, &(slot, scale)) in probes.iter_mut().zip(&p.probes) {
                    *v = slots[slot as usize] * scale;
                }
                sink.sample(t, &probes);
                if sink.done() {
                    break 'grid;
                }
            }
            // Every lamp at every point, by selects. A non-finite or blown-up value (NaN fails
            // `<=`) or state takes the per-amplifier path, which names the first one in
            // monitor order as the plain loop does.
            let seen = f.observe(&z, &mut obs);
            if beyond(&z[..n], seen, blowup) {
                let diverged = lamps.observe_each(
                    seen,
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
                lamps.observe(seen, t, h.max(0.0), limit);
            }
            if i == steps_total {
                break 'grid;
            }
            if f.fits(h) {
                f.step_sources(t, h, &mut z);
                f.step.apply(&z, &mut z_next[..n]);
                z_next[n..].copy_from_slice(&z[n..]);
                std::mem::swap(&mut z, &mut z_next);
                cached_t = t + h;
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows of `n` states, each `(column, value)` terms and no constant.
    fn rows(n: usize, terms: impl Fn(usize) -> Vec<(u32, f64)>) -> Csr {
        let mut d = Csr::new();
        for i in 0..n {
            d.push(terms(i), 0.0);
        }
        d
    }

    /// The lag chain's RK4 step has a band of five (four hops back) and equals the dense
    /// composition of I + hA + (hA)²/2 + (hA)³/6 + (hA)⁴/24 computed here by matrix products.
    #[test]
    fn a_chains_step_is_the_rk4_polynomial() {
        let (n, h) = (200, 0.1);
        let d = rows(n, |i| {
            let mut t = vec![(i as u32, -0.5)];
            if i > 0 {
                t.insert(0, ((i - 1) as u32, 1.0));
            }
            t
        });
        let m = compose(&d, n, 0, Method::Rk4, 4, &[], h).expect("folds");
        let a = nalgebra::DMatrix::from_fn(n, n, |i, j| {
            h * if i == j {
                -0.5
            } else if j + 1 == i {
                1.0
            } else {
                0.0
            }
        });
        let eye = nalgebra::DMatrix::<f64>::identity(n, n);
        let a2 = &a * &a;
        let a3 = &a2 * &a;
        let want = &eye + &a + &a2 / 2.0 + &a3 / 6.0 + &a3 * &a / 24.0;
        for i in 0..n {
            let (cols, vals) = m.row(i);
            assert_eq!(cols.len(), (i + 1).min(5), "row {i}");
            for (&c, &v) in cols.iter().zip(vals) {
                let w = want[(i, c as usize)];
                assert!(
                    (v - w).abs() <= 1e-15 * w.abs().max(1e-300),
                    "{i},{c}: {v} vs {w}"
                );
            }
        }
    }

    /// An arrow (state 0 reads every state, every state reads state 0) fills the step in:
    /// it is not folded.
    #[test]
    fn a_coupling_that_fills_in_is_not_folded() {
        let n = 400;
        let d = rows(n, |i| {
            if i == 0 {
                (0..n as u32).map(|j| (j, 0.1)).collect()
            } else {
                vec![(0, 0.1), (i as u32, -1.0)]
            }
        });
        assert!(compose(&d, n, 0, Method::Rk4, 4, &[], 0.01).is_none());
    }
}
