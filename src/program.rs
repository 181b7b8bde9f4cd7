//! The flat program the solver runs: ops over numbered slots, pots as parameter slots.
//! It holds no names and no spans; `prepare` folds the pot settings in once before a run.

mod noise;
pub mod piece;
mod piecewise;
mod source;

pub use piece::Piece;
pub use piecewise::{Func, Guarded};
pub use source::Source;

use crate::ir::NO_SLOT;
use nalgebra::DMatrix;
use std::collections::HashMap;

/// One step of evaluation, in dependency order. `repr(u32)`: a plain tag that the evaluation
/// loop dispatches on directly (without it the tag moves into `Func`'s niche, and every op
/// pays a subtraction and a conditional move before the jump).
#[derive(Clone, Debug, PartialEq)]
#[repr(u32)]
pub enum Op {
    /// `slots[out] = Σ coef[k] · slots[src[k]]` for `k` in `start..end`.
    Linear {
        out: u32,
        start: u32,
        end: u32,
    },
    Const {
        out: u32,
        value: f64,
    },
    /// `slots[out] = sources[source](t)`. (The source's settings live in `sources`, so that
    /// no op is larger than the largest of them.)
    Source {
        out: u32,
        source: u32,
    },
    /// An algebraic loop solved exactly: `outs = K · ins`.
    Loop {
        block: u32,
    },
    /// `slots[out] = f(slots[x], slots[y])`, smooth.
    Func {
        out: u32,
        f: Func,
        x: u32,
        y: u32,
    },
    /// `slots[out] = pieces[piece](slots[x], slots[y])` on the branch `slots[mode]`, which only
    /// the solver writes: frozen during a step, switched at located events. (The function's
    /// settings live in `pieces`, so that no op is larger than a sine's.)
    Piece {
        out: u32,
        piece: u32,
        x: u32,
        y: u32,
        mode: u32,
    },
}

// The linear path walks the op list: the nonlinear ops must not make it any larger.
const _: () = assert!(std::mem::size_of::<Op>() <= 32);

/// An integrator whose output is held in `[lo, hi]` (feedback limiting, or `--overload clip`):
/// `slots[mode]` is 0 inside, −1 held at `lo`, +1 held at `hi`; held, its derivative is 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clamp {
    pub state: u32,
    pub mode: u32,
    pub lo: f64,
    pub hi: f64,
}

/// A transport delay: the solver writes `slots[out]` = `slots[x]` at `t − time`, from its
/// history of `x` at accepted steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DelayLine {
    pub out: u32,
    pub x: u32,
    pub time: f64,
}

/// A strongly connected set of linear equations `y = M y + N x`, solved as `y = (I − M)⁻¹ N x`.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopBlock {
    pub outs: Vec<u32>,
    pub ins: Vec<u32>,
    /// Term range of each out's equation.
    pub rows: Vec<(u32, u32)>,
    /// `outs.len() × ins.len()`, row-major; filled by `prepare`.
    pub k: Vec<f64>,
}

#[derive(Clone, Debug, PartialEq)]
/// A compiled patch as flat ops over numbered slots (states first, then signals): what the solver evaluates. Built by `compile`; its fields are the crate's.
pub struct Program {
    pub(crate) n_states: usize,
    pub(crate) n_slots: usize,
    pub(crate) initial: Vec<f64>,
    /// Pot settings, indexed by parameter slot.
    pub(crate) params: Vec<f64>,
    pub(crate) ops: Vec<Op>,
    /// Term range of each state's derivative.
    pub(crate) derivs: Vec<(u32, u32)>,
    pub(crate) src: Vec<u32>,
    pub(crate) base: Vec<f64>,
    /// Parameter slot of each term, or `NO_PARAM`.
    pub(crate) param_of: Vec<u32>,
    /// Effective coefficients (`base` times the parameter); filled by `prepare`.
    pub(crate) coef: Vec<f64>,
    pub(crate) loops: Vec<LoopBlock>,
    /// Amplifier outputs, watched for overload.
    pub(crate) monitors: Vec<u32>,
    /// Recorder channels: slot and scale to physical units; then, in a copy made by
    /// [`Program::with_lamp_probes`], the last `lamp_probes` are the monitored amplifiers.
    pub(crate) probes: Vec<(u32, f64)>,
    /// How many of `probes` (at the end) read the monitored amplifiers (volts) for the lamps.
    pub(crate) lamp_probes: usize,
    /// Times where a source jumps, sorted.
    pub(crate) breakpoints: Vec<f64>,
    /// Overload level in volts.
    pub(crate) overload: f64,
    /// The derivatives as linear forms over (states, sources, the nonlinear ops' outputs,
    /// delay outputs, discrete slots, 1); filled by `prepare`. Used for the stages that need
    /// no signal values.
    pub(crate) kernel: Option<Kernel>,
    /// Integrators with feedback limiting.
    pub(crate) clamps: Vec<Clamp>,
    pub(crate) delays: Vec<DelayLine>,
    /// The piecewise functions of the `Op::Piece` ops.
    pub(crate) pieces: Vec<Piece>,
    /// The sources of the `Op::Source` ops.
    pub(crate) sources: Vec<Source>,
    /// Breakpoint tables of the diode function generators: `(x, y)` pairs, x increasing.
    pub(crate) tables: Vec<Vec<(f64, f64)>>,
    /// The slots only the solver writes (modes of piecewise ops and clamps, held values of
    /// track/holds), in a fixed order: the discrete part of the machine's state.
    pub(crate) discrete: Vec<u32>,
}

/// The derivatives and the monitored amplifier outputs of a program as sparse linear forms
/// over the state slots, the source slots, the output slots of its smooth functions and
/// piecewise ops, and the slots only the solver writes (delay outputs, modes, held values):
/// `row_i = konst_i + Σ val · slots[col]`. Each function's inputs are such
/// forms too, over the functions before it; a stage writes the sources, then the functions in
/// op order, then evaluates the rows.
///
/// Built only by `Program::prepare`, which checks every index against the program's slot
/// count (`SparseRows::valid`) and records that count here; its fields are private to this
/// module so that nothing can change them afterwards. That is what makes the unchecked
/// indexing of `SparseRows::eval` sound.
#[derive(Clone, Debug, PartialEq)]
pub struct Kernel {
    /// Index into `Program::sources` and output slot of each source (written before the rows
    /// are evaluated).
    sources: Vec<(u32, u32)>,
    /// The smooth functions and the piecewise ops in op order: e.g. `slots[out] =
    /// f(inputs[x] · slots, inputs[y] · slots)`.
    funcs: Vec<KernelOp>,
    inputs: SparseRows,
    derivs: SparseRows,
    watched: SparseRows,
    /// The slot count every column of `derivs` and `watched` was checked against; `eval`
    /// refuses a shorter slot vector.
    n_slots: usize,
    /// The same maps dense, row-major over the columns (states, sources, 1): what the solver
    /// folds a whole step from (`solver::folded`). `None` for a large or a nonlinear
    /// program, whose kernel is sparse only.
    dense: Option<DenseMaps>,
}

/// A smooth function of a kernel: its output slot and its input rows in `Kernel::inputs` (`y == x`
/// for a squarer and for the one-input functions).
#[derive(Clone, Copy, Debug, PartialEq)]
struct KernelFunc {
    out: u32,
    f: Func,
    x: u32,
    y: u32,
}

/// A piecewise op of a kernel, on the mode frozen in `slots[mode]`: its inputs' rows in
/// `Kernel::inputs` are written into their own slots `x` and `y` (`y_row` is `None` when `y`
/// is no slot or a discrete one, read as it is), then `slots[out] = pieces[piece]` there.
#[derive(Clone, Copy, Debug, PartialEq)]
struct KernelPiece {
    out: u32,
    piece: u32,
    x: u32,
    x_row: u32,
    y: u32,
    y_row: Option<u32>,
    mode: u32,
}

/// The nonlinear ops of a kernel, in op order.
#[derive(Clone, Copy, Debug, PartialEq)]
enum KernelOp {
    Func(KernelFunc),
    Piece(KernelPiece),
}

impl Kernel {
    /// A kernel of rows whose indices have been checked against `n_slots` slots, or `None`.
    fn new(
        sources: Vec<(u32, u32)>,
        (funcs, inputs): (Vec<KernelOp>, SparseRows),
        derivs: SparseRows,
        watched: SparseRows,
        n_slots: usize,
        dense: Option<DenseMaps>,
    ) -> Option<Kernel> {
        let rows = inputs.konst.len();
        let slot = |s: u32| (s as usize) < n_slots;
        let row = |r: u32| (r as usize) < rows;
        let funcs_valid = funcs.iter().all(|op| match *op {
            KernelOp::Func(f) => slot(f.out) && row(f.x) && row(f.y),
            KernelOp::Piece(p) => {
                slot(p.out)
                    && slot(p.x)
                    && row(p.x_row)
                    && p.y_row.is_none_or(|r| slot(p.y) && row(r))
                    && slot(p.mode)
            }
        });
        let inputs_valid = funcs.is_empty() || inputs.valid(n_slots);
        let ok = funcs_valid
            && inputs_valid
            && (funcs.is_empty() || dense.is_none())
            && derivs.valid(n_slots)
            && watched.valid(n_slots);
        ok.then_some(Kernel {
            sources,
            funcs,
            inputs,
            derivs,
            watched,
            n_slots,
            dense,
        })
    }

    /// `(index into Program::sources, output slot)` of each source op.
    pub(crate) fn sources(&self) -> &[(u32, u32)] {
        &self.sources
    }

    /// The dense maps the folded step is composed from, for a small program.
    pub(crate) fn dense(&self) -> Option<&DenseMaps> {
        self.dense.as_ref()
    }

    /// Whether the rows are the whole program (no smooth function between them): only then
    /// may a step be folded from them.
    pub(crate) fn is_linear(&self) -> bool {
        self.funcs.is_empty()
    }

    /// The slot count the rows' columns index.
    pub(crate) fn n_slots(&self) -> usize {
        self.n_slots
    }

    /// Row `i` of the derivatives (or, with `watched`, of the watched amplifier outputs) as
    /// its columns (slots: the states' and the sources' outputs), values and constant.
    pub(crate) fn sparse_row(&self, watched: bool, i: usize) -> (&[u32], &[f64], f64) {
        let rows = if watched { &self.watched } else { &self.derivs };
        let (s, e) = (rows.start[i] as usize, rows.start[i + 1] as usize);
        (&rows.col[s..e], &rows.val[s..e], rows.konst[i])
    }

    /// The functions' and the pieces' outputs into `slots`, then `deriv` (and `watched`, if
    /// given), from the states, source outputs and frozen columns (delay outputs, discrete
    /// slots) in `slots`; the pieces and their tables are `program`'s.
    #[inline(always)]
    fn eval(
        &self,
        program: &Program,
        slots: &mut [f64],
        deriv: &mut [f64],
        watched: Option<&mut [f64]>,
    ) {
        assert!(slots.len() >= self.n_slots, "the program's own slot vector");
        for op in &self.funcs {
            match *op {
                // SAFETY: as in `SparseRows::eval`; `Kernel::new` also checked that `x` and
                // `y` are rows of `inputs` and `out` is below `n_slots`.
                KernelOp::Func(f) => unsafe {
                    let u = self.inputs.row(f.x as usize, slots);
                    // A squarer or a one-input function reads one row.
                    let v = match f.y == f.x {
                        true => u,
                        false => self.inputs.row(f.y as usize, slots),
                    };
                    *slots.get_unchecked_mut(f.out as usize) = f.f.apply(u, v);
                },
                KernelOp::Piece(p) => {
                    // SAFETY: as for a function: `Kernel::new` checked the rows and the slots.
                    unsafe {
                        *slots.get_unchecked_mut(p.x as usize) =
                            self.inputs.row(p.x_row as usize, slots);
                        if let Some(r) = p.y_row {
                            *slots.get_unchecked_mut(p.y as usize) =
                                self.inputs.row(r as usize, slots);
                        }
                    }
                    let at = piece::At::new(slots, p.x, p.y, p.mode, &program.tables);
                    slots[p.out as usize] = program.pieces[p.piece as usize].value(&at);
                }
            }
        }
        self.derivs.eval(slots, deriv);
        if let Some(w) = watched {
            self.watched.eval(slots, w);
        }
    }
}

/// Row-major linear forms over `width` = states + sources + 1 columns (the last one is the
/// constant): the derivatives, the watched amplifier outputs and the recorder probes (unscaled).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct DenseMaps {
    pub(crate) width: usize,
    pub(crate) derivs: Vec<f64>,
    pub(crate) watched: Vec<f64>,
    pub(crate) probes: Vec<f64>,
}

/// Compressed sparse rows; private to this module, so only a `Kernel` holds them.
#[derive(Clone, Debug, Default, PartialEq)]
struct SparseRows {
    start: Vec<u32>,
    col: Vec<u32>,
    val: Vec<f64>,
    konst: Vec<f64>,
}

impl SparseRows {
    fn push(&mut self, dense: &[f64], cols: &[u32]) {
        if self.start.is_empty() {
            self.start.push(0);
        }
        let (konst, coefs) = dense.split_last().expect("the constant column");
        for (&v, &c) in coefs.iter().zip(cols) {
            if v != 0.0 {
                self.col.push(c);
                self.val.push(v);
            }
        }
        self.konst.push(*konst);
        self.start.push(self.col.len() as u32);
    }

    /// Whether every index is in range for `n_slots` slots: checked once when the kernel is
    /// built, so that `eval` may skip the per-element bounds checks.
    fn valid(&self, n_slots: usize) -> bool {
        self.start.len() == self.konst.len() + 1
            && self.start.windows(2).all(|w| w[0] <= w[1])
            && self
                .start
                .last()
                .is_some_and(|&e| e as usize == self.col.len())
            && self.col.len() == self.val.len()
            && self.col.iter().all(|&c| (c as usize) < n_slots)
    }

    #[inline(always)]
    fn eval(&self, slots: &[f64], out: &mut [f64]) {
        let rows = out.len().min(self.konst.len());
        for (i, o) in out[..rows].iter_mut().enumerate() {
            // SAFETY: these rows belong to a `Kernel`, and `Kernel::new` (the only constructor)
            // checked `valid(n_slots)`: every row range lies within `col`/`val` and every
            // column is below `n_slots`. The fields are private to this module and never
            // written after that, and `Kernel::eval`, the only caller, asserts
            // `slots.len() >= n_slots`. `i` is below `konst.len()`.
            unsafe { *o = self.row(i, slots) }
        }
    }

    /// Row `i` at `slots`.
    ///
    /// # Safety
    /// `i < konst.len()`, the rows `valid(n)` and `slots.len() >= n` (see `eval`).
    #[inline(always)]
    unsafe fn row(&self, i: usize, slots: &[f64]) -> f64 {
        let (s, e) = (
            *self.start.get_unchecked(i) as usize,
            *self.start.get_unchecked(i + 1) as usize,
        );
        let mut acc = *self.konst.get_unchecked(i);
        for k in s..e {
            acc += self.val.get_unchecked(k)
                * slots.get_unchecked(*self.col.get_unchecked(k) as usize);
        }
        acc
    }
}

/// Largest (states + sources) for which `prepare` builds a kernel: composing it costs
/// O(slots × (states + sources)), and beyond this the ops are as cheap as its rows.
pub const KERNEL_MAX: usize = 48;

pub const NO_PARAM: u32 = u32::MAX;

/// ln 1e-12: a loop whose `|det(I − M)|` is below 1e-12 counts as singular.
const MIN_LOG_DET: f64 = -27.631021115928547;

/// `prepare` found an algebraic loop with no unique solution at these pot settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SingularLoop {
    pub block: usize,
}

impl Program {
    /// The number of integrator states: slots `0..n_states` of the slot vector.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Whether `prepare` composed the program into a kernel (sparse enough), so that the
    /// solver's stages (an event solver's trial stages 2–4) skip the op list.
    pub fn has_kernel(&self) -> bool {
        self.kernel.is_some()
    }

    /// Whether the kernel has the dense rows the solver folds a whole step from (a linear
    /// program of at most `KERNEL_MAX` states and sources).
    pub fn folds_its_step(&self) -> bool {
        self.kernel.as_ref().is_some_and(|k| k.dense.is_some())
    }

    /// The same program without its kernel: stepped op by op, a reference for what the
    /// kernel computes (dropping a kernel can never break its invariants).
    pub fn without_kernel(&self) -> Program {
        Program {
            kernel: None,
            ..self.clone()
        }
    }

    /// A copy of this (prepared) program whose samples also carry every monitored amplifier's
    /// output, after the channels (`lamp_probes` of them): what a recorder that marks the
    /// overload lamps row by row needs. The probes are read-only, so the run is the same.
    pub(crate) fn with_lamp_probes(&self) -> Result<Program, SingularLoop> {
        let mut p = self.clone();
        p.probes.extend(self.monitors.iter().map(|&m| (m, 1.0)));
        p.lamp_probes += self.monitors.len();
        p.prepare()?;
        Ok(p)
    }

    /// Folds the parameters into the coefficients and solves the algebraic loops. Call after
    /// changing `params` and before running.
    pub fn prepare(&mut self) -> Result<(), SingularLoop> {
        for k in 0..self.base.len() {
            let p = self.param_of[k];
            self.coef[k] = if p == NO_PARAM {
                self.base[k]
            } else {
                self.base[k] * self.params[p as usize]
            };
        }
        for (b, block) in self.loops.iter_mut().enumerate() {
            let n = block.outs.len();
            let m = block.ins.len();
            // Column of each slot: outs first, then ins (a slot is never both).
            let col: HashMap<u32, usize> = block
                .outs
                .iter()
                .chain(&block.ins)
                .enumerate()
                .map(|(j, &s)| (s, j))
                .collect();
            let mut a = DMatrix::<f64>::identity(n, n);
            let mut rhs = DMatrix::<f64>::zeros(n, m);
            for (i, &(s, e)) in block.rows.iter().enumerate() {
                for k in s as usize..e as usize {
                    let j = *col.get(&self.src[k]).expect("loop output or input");
                    if j < n {
                        a[(i, j)] -= self.coef[k];
                    } else {
                        rhs[(i, j - n)] += self.coef[k];
                    }
                }
            }
            let lu = a.lu();
            // Reject near-singular systems: a loop gain of one has no finite solution. The test
            // is |det| < 1e-12, summed as logarithms of the pivots: the determinant of a large
            // loop with gains of 10 overflows f64 (10³⁰⁹) although the system is far from singular.
            let log_det: f64 = lu.u().diagonal().iter().map(|p| p.abs().ln()).sum();
            if !(log_det.is_finite() && log_det >= MIN_LOG_DET) {
                return Err(SingularLoop { block: b });
            }
            let k = lu.solve(&rhs).ok_or(SingularLoop { block: b })?;
            if k.iter().any(|v| !v.is_finite()) {
                return Err(SingularLoop { block: b });
            }
            block.k = (0..n)
                .flat_map(|i| (0..m).map(move |j| (i, j)))
                .map(|(i, j)| k[(i, j)])
                .collect();
        }
        self.kernel = self.build_kernel();
        Ok(())
    }

    /// The composed linear map of every slot and derivative over (states, sources, 1), dense
    /// if every op is linear and the program is small; sparse (and over the smooth functions'
    /// and piecewise ops' outputs, the delay outputs and the discrete slots too) otherwise.
    fn build_kernel(&self) -> Option<Kernel> {
        let nonlinear = self.is_piecewise()
            || self
                .ops
                .iter()
                .any(|op| matches!(op, Op::Func { .. } | Op::Piece { .. }));
        let n = self.n_states;
        let sources: Vec<(u32, u32)> = self
            .ops
            .iter()
            .filter_map(|op| match *op {
                Op::Source { out, source } => Some((source, out)),
                _ => None,
            })
            .collect();
        let cols = n + sources.len() + 1;
        if nonlinear || cols > KERNEL_MAX + 1 || self.n_slots > 4096 {
            return self.build_sparse_kernel(sources);
        }
        let mut rows = vec![0.0; self.n_slots * cols];
        for j in 0..n {
            rows[j * cols + j] = 1.0;
        }
        let combine =
            |rows: &mut Vec<f64>, out: usize, terms: &mut dyn Iterator<Item = (usize, f64)>| {
                let mut acc = vec![0.0; cols];
                for (src, c) in terms {
                    for (a, r) in acc.iter_mut().zip(&rows[src * cols..(src + 1) * cols]) {
                        *a += c * r;
                    }
                }
                rows[out * cols..(out + 1) * cols].copy_from_slice(&acc);
            };
        let terms =
            |s: u32, e: u32| (s as usize..e as usize).map(|k| (self.src[k] as usize, self.coef[k]));
        for op in &self.ops {
            match *op {
                Op::Linear { out, start, end } => {
                    combine(&mut rows, out as usize, &mut terms(start, end))
                }
                Op::Const { out, value } => {
                    let r = out as usize * cols;
                    rows[r..r + cols].fill(0.0);
                    rows[r + cols - 1] = value;
                }
                Op::Func { .. } | Op::Piece { .. } => unreachable!("a nonlinear program"),
                Op::Source { out, source } => {
                    let k = sources.iter().position(|&s| s.0 == source)?;
                    let r = out as usize * cols;
                    rows[r..r + cols].fill(0.0);
                    rows[r + n + k] = 1.0;
                }
                Op::Loop { block } => {
                    let b = &self.loops[block as usize];
                    let m = b.ins.len();
                    for (i, &out) in b.outs.iter().enumerate() {
                        let mut it = b
                            .ins
                            .iter()
                            .enumerate()
                            .map(|(j, &x)| (x as usize, b.k[i * m + j]));
                        combine(&mut rows, out as usize, &mut it);
                    }
                }
            }
        }
        // Column j < n is state slot j; column n + k is the output slot of source k.
        let col_slots: Vec<u32> = (0..n as u32).chain(sources.iter().map(|s| s.1)).collect();
        let mut derivs = SparseRows::default();
        let mut dense = DenseMaps {
            width: cols,
            ..DenseMaps::default()
        };
        for &(s, e) in &self.derivs {
            let mut acc = vec![0.0; cols];
            for (src, c) in terms(s, e) {
                for (x, r) in acc.iter_mut().zip(&rows[src * cols..(src + 1) * cols]) {
                    *x += c * r;
                }
            }
            derivs.push(&acc, &col_slots);
            dense.derivs.extend_from_slice(&acc);
        }
        let row = |slot: u32| &rows[slot as usize * cols..(slot as usize + 1) * cols];
        let mut watched = SparseRows::default();
        for &m in &self.monitors {
            watched.push(row(m), &col_slots);
            dense.watched.extend_from_slice(row(m));
        }
        for &(p, _) in &self.probes {
            dense.probes.extend_from_slice(row(p));
        }
        let no_funcs = (Vec::new(), SparseRows::default());
        Kernel::new(
            sources,
            no_funcs,
            derivs,
            watched,
            self.n_slots,
            Some(dense),
        )
    }

    /// The kernel of a large or a nonlinear program: the same composition with sparse rows
    /// (columns are slots: the states, the sources' outputs and the smooth functions'
    /// outputs), so that a stage costs the functions' input rows, the functions, and one CSR
    /// product over the derivatives' nonzeros instead of the whole op list. `None` when
    /// composing fills the rows in beyond a few times the program's own terms (a dense
    /// coupling).
    fn build_sparse_kernel(&self, sources: Vec<(u32, u32)>) -> Option<Kernel> {
        let n = self.n_states;
        let budget = 4 * (self.src.len() + self.n_slots);
        let mut nnz = 0usize;
        let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); self.n_slots];
        let mut konst = vec![0.0; self.n_slots];
        for (j, row) in rows.iter_mut().enumerate().take(n) {
            row.push((j as u32, 1.0));
        }
        // Delay outputs and discrete slots are written by the solver only: columns, frozen
        // within a stage like the states. (A piece's `y` may be such a slot, a held value.)
        let mut frozen = vec![false; self.n_slots];
        for &s in self.delays.iter().map(|d| &d.out).chain(&self.discrete) {
            let s = s as usize;
            *frozen.get_mut(s)? = true;
            rows[s] = vec![(s as u32, 1.0)];
        }
        // A column is one op's output: an out written twice (a clipped loop's sweeps) would
        // overwrite a value the rows still read.
        let mut column = frozen.clone();
        let mut new_column = |out: u32| -> Option<()> {
            let c = column.get_mut(out as usize)?;
            (!std::mem::replace(c, true)).then_some(())
        };
        // Scratch accumulator over slots, with the list of columns touched.
        let mut acc = vec![0.0; self.n_slots];
        let mut touched: Vec<u32> = Vec::new();
        let mut seen = vec![false; self.n_slots];
        let mut combine = |rows: &[Vec<(u32, f64)>],
                           konst: &[f64],
                           terms: &mut dyn Iterator<Item = (usize, f64)>|
         -> (Vec<(u32, f64)>, f64) {
            let mut k = 0.0;
            for (src, c) in terms {
                k += c * konst[src];
                for &(col, v) in &rows[src] {
                    if !seen[col as usize] {
                        seen[col as usize] = true;
                        touched.push(col);
                    }
                    acc[col as usize] += c * v;
                }
            }
            touched.sort_unstable();
            let mut row = Vec::with_capacity(touched.len());
            for &col in &touched {
                let v = std::mem::take(&mut acc[col as usize]);
                seen[col as usize] = false;
                if v != 0.0 {
                    row.push((col, v));
                }
            }
            touched.clear();
            (row, k)
        };
        let terms =
            |s: u32, e: u32| (s as usize..e as usize).map(|k| (self.src[k] as usize, self.coef[k]));
        let push = |rows_out: &mut SparseRows, row: &[(u32, f64)], k: f64| {
            if rows_out.start.is_empty() {
                rows_out.start.push(0);
            }
            for &(c, v) in row {
                rows_out.col.push(c);
                rows_out.val.push(v);
            }
            rows_out.konst.push(k);
            rows_out.start.push(rows_out.col.len() as u32);
        };
        let mut funcs = Vec::new();
        let mut inputs = SparseRows::default();
        for op in &self.ops {
            let (out, row, k) = match *op {
                Op::Linear { out, start, end } => {
                    let (row, k) = combine(&rows, &konst, &mut terms(start, end));
                    (out, row, k)
                }
                Op::Const { out, value } => (out, Vec::new(), value),
                Op::Func { out, f, x, y } => {
                    // Its inputs as rows over the columns so far; the output a new column.
                    let mut input = |slot: u32| {
                        let r = rows.get(slot as usize)?;
                        nnz += r.len();
                        push(&mut inputs, r, konst[slot as usize]);
                        Some(inputs.konst.len() as u32 - 1)
                    };
                    let xi = input(x)?;
                    let yi = match f.binary() && y != x {
                        true => input(y)?,
                        false => xi,
                    };
                    new_column(out)?;
                    funcs.push(KernelOp::Func(KernelFunc {
                        out,
                        f,
                        x: xi,
                        y: yi,
                    }));
                    (out, vec![(out, 1.0)], 0.0)
                }
                Op::Piece {
                    out,
                    piece,
                    x,
                    y,
                    mode,
                } => {
                    let mut input = |slot: u32| {
                        let r = rows.get(slot as usize)?;
                        nnz += r.len();
                        push(&mut inputs, r, konst[slot as usize]);
                        Some(inputs.konst.len() as u32 - 1)
                    };
                    let x_row = input(x)?;
                    let y_row = match y == NO_SLOT || frozen.get(y as usize) == Some(&true) {
                        true => None,
                        false => Some(input(y)?),
                    };
                    new_column(out)?;
                    funcs.push(KernelOp::Piece(KernelPiece {
                        out,
                        piece,
                        x,
                        x_row,
                        y,
                        y_row,
                        mode,
                    }));
                    (out, vec![(out, 1.0)], 0.0)
                }
                Op::Source { out, source } => {
                    sources.iter().position(|&s| s.0 == source)?;
                    new_column(out)?;
                    (out, vec![(out, 1.0)], 0.0)
                }
                Op::Loop { block } => {
                    let b = &self.loops[block as usize];
                    let m = b.ins.len();
                    for (r, &out) in b.outs.iter().enumerate() {
                        let mut it = b
                            .ins
                            .iter()
                            .enumerate()
                            .map(|(j, &x)| (x as usize, b.k[r * m + j]));
                        let (row, k) = combine(&rows, &konst, &mut it);
                        nnz += row.len();
                        rows[out as usize] = row;
                        konst[out as usize] = k;
                    }
                    if nnz > budget {
                        return None;
                    }
                    continue;
                }
            };
            nnz += row.len();
            if nnz > budget {
                return None;
            }
            rows[out as usize] = row;
            konst[out as usize] = k;
        }
        let mut derivs = SparseRows::default();
        for &(s, e) in &self.derivs {
            let (row, k) = combine(&rows, &konst, &mut terms(s, e));
            push(&mut derivs, &row, k);
        }
        let mut watched = SparseRows::default();
        for &m in &self.monitors {
            push(&mut watched, &rows[m as usize], konst[m as usize]);
        }
        if derivs.col.len().max(inputs.col.len()) > u32::MAX as usize / 2 {
            return None;
        }
        Kernel::new(
            sources,
            (funcs, inputs),
            derivs,
            watched,
            self.n_slots,
            None,
        )
    }

    #[inline(always)]
    fn kernel_sources(&self, k: &Kernel, t: f64, t_left: f64, slots: &mut [f64]) {
        for &(source, out) in &k.sources {
            slots[out as usize] = self.sources[source as usize].value(t, t_left);
        }
    }

    /// Derivatives and monitored amplifier outputs from the kernel, without the other signal
    /// slots. Returns false (and computes nothing) when the program has no kernel.
    #[inline]
    pub fn eval_watched(
        &self,
        t: f64,
        t_left: f64,
        slots: &mut [f64],
        deriv: &mut [f64],
        watched: &mut [f64],
    ) -> bool {
        let Some(k) = &self.kernel else { return false };
        self.kernel_sources(k, t, t_left, slots);
        k.eval(self, slots, deriv, Some(watched));
        self.hold_clamped(slots, deriv);
        true
    }

    /// The derivatives only, at `t` in a step interval starting at `t_left`, from the states in
    /// `slots[..n_states]` (and the delay outputs and discrete slots, which only the solver
    /// writes). Signal slots other than the sources are left stale when the kernel is used:
    /// call `eval` where signal values are needed.
    #[inline]
    pub fn eval_derivs(&self, t: f64, t_left: f64, slots: &mut [f64], deriv: &mut [f64]) {
        let Some(k) = &self.kernel else {
            return self.eval(t, t_left, slots, deriv);
        };
        self.kernel_sources(k, t, t_left, slots);
        k.eval(self, slots, deriv, None);
        self.hold_clamped(slots, deriv);
    }

    /// A held (clamped) integrator's derivative is 0.
    #[inline(always)]
    fn hold_clamped(&self, slots: &[f64], deriv: &mut [f64]) {
        for c in &self.clamps {
            if slots[c.mode as usize] != 0.0 {
                deriv[c.state as usize] = 0.0;
            }
        }
    }

    /// Computes every signal slot from the states in `slots[..n_states]`, then the
    /// derivatives. `t_left` is the start of the current step interval.
    #[inline]
    pub fn eval(&self, t: f64, t_left: f64, slots: &mut [f64], deriv: &mut [f64]) {
        self.eval_with(slots, deriv, |_, source| source.value(t, t_left));
    }

    /// As `eval`, with every source op's output taken from `inputs[op index]` instead of time:
    /// the program as a function of (states, inputs), for linearisation.
    pub fn eval_frozen(&self, inputs: &[f64], slots: &mut [f64], deriv: &mut [f64]) {
        self.eval_with(slots, deriv, |i, _| inputs[i]);
    }

    #[inline(always)]
    fn eval_with(
        &self,
        slots: &mut [f64],
        deriv: &mut [f64],
        value: impl Fn(usize, &Source) -> f64,
    ) {
        for (i, op) in self.ops.iter().enumerate() {
            match *op {
                Op::Linear { out, start, end } => {
                    slots[out as usize] = self.dot(start, end, slots);
                }
                Op::Const { out, value } => slots[out as usize] = value,
                Op::Loop { block } => self.solve_loop(&self.loops[block as usize], slots),
                Op::Source { out, source } => {
                    slots[out as usize] = value(i, &self.sources[source as usize])
                }
                Op::Func { out, f, x, y } => slots[out as usize] = f.eval(slots, x, y),
                Op::Piece {
                    out,
                    piece,
                    x,
                    y,
                    mode,
                } => {
                    slots[out as usize] =
                        self.piece(&self.pieces[piece as usize], slots, x, y, mode)
                }
            }
        }
        for (d, &(s, e)) in deriv.iter_mut().zip(&self.derivs) {
            *d = self.dot(s, e, slots);
        }
        self.hold_clamped(slots, deriv);
    }

    /// The raw derivative of state `i` (before any clamp), from the current slots.
    pub fn raw_deriv(&self, i: usize, slots: &[f64]) -> f64 {
        let (s, e) = self.derivs[i];
        self.dot(s, e, slots)
    }

    /// Whether running needs the solver's event machinery: piecewise ops, clamps or delays.
    pub fn is_piecewise(&self) -> bool {
        !(self.discrete.is_empty() && self.delays.is_empty())
    }

    /// Whether every op is linear (the state-space model of `analysis::linear` is exact).
    pub fn is_linear(&self) -> bool {
        !self.is_piecewise()
            && self
                .ops
                .iter()
                .all(|op| !matches!(op, Op::Func { .. } | Op::Piece { .. }))
    }

    /// The source of op `op`, if it is a source op.
    pub fn source(&self, op: usize) -> Option<&Source> {
        match self.ops.get(op) {
            Some(&Op::Source { source, .. }) => self.sources.get(source as usize),
            _ => None,
        }
    }

    /// The source of op `op`, to change its settings (`None` if the op is not a source).
    pub fn source_mut(&mut self, op: usize) -> Option<&mut Source> {
        match self.ops.get(op) {
            Some(&Op::Source { source, .. }) => self.sources.get_mut(source as usize),
            _ => None,
        }
    }

    /// Retunes a sine generator (the sweeps drive the patch's function generator).
    pub fn set_sine(&mut self, op: usize, amplitude: f64, freq_hz: f64) {
        if let Some(Source::Sine {
            amplitude: a,
            omega,
            ..
        }) = self.source_mut(op)
        {
            *a = amplitude;
            *omega = 2.0 * std::f64::consts::PI * freq_hz;
        }
    }

    #[inline(always)]
    fn dot(&self, start: u32, end: u32, slots: &[f64]) -> f64 {
        let (s, e) = (start as usize, end as usize);
        self.coef[s..e]
            .iter()
            .zip(&self.src[s..e])
            .map(|(c, &i)| c * slots[i as usize])
            .sum()
    }

    fn solve_loop(&self, block: &LoopBlock, slots: &mut [f64]) {
        let m = block.ins.len();
        for (i, &out) in block.outs.iter().enumerate() {
            let row = &block.k[i * m..(i + 1) * m];
            slots[out as usize] = row
                .iter()
                .zip(&block.ins)
                .map(|(k, &x)| k * slots[x as usize])
                .sum();
        }
    }

    /// The initial slot vector: states at their initial conditions, signals zero.
    pub fn initial_slots(&self) -> Vec<f64> {
        let mut s = vec![0.0; self.n_slots];
        s[..self.n_states].copy_from_slice(&self.initial);
        s
    }
}
