//! Nonlinear ops. Smooth ones (`Func`) are plain functions of their inputs. Piecewise ones
//! (`Piece`) evaluate one branch, chosen by a *mode* slot that only the solver writes: the mode
//! is frozen during a step, so every stage sees a smooth function, and each op states a *guard*
//! — positive while its mode holds — whose zero the solver locates before switching.

use super::{Clamp, Op, Program};
use crate::ir::NO_SLOT;

/// A smooth nonlinear function of one or two slots.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Func {
    /// `x · y · scale` (a multiplier: scale = 1/ref; a squarer has y = x).
    Mul { scale: f64 },
    /// `r · sin(π x / r)`: ±r is ±180°.
    Sin { r: f64 },
    /// `r · cos(π x / r)`.
    Cos { r: f64 },
    /// `r · log10(x / r) / 2`, the argument floored at r/100 (output −r).
    Log { r: f64 },
}

impl Func {
    #[inline]
    pub fn eval(&self, slots: &[f64], x: u32, y: u32) -> f64 {
        let u = slots[x as usize];
        match *self {
            Func::Mul { scale } => u * slots[y as usize] * scale,
            Func::Sin { r } => r * (std::f64::consts::PI * u / r).sin(),
            Func::Cos { r } => r * (std::f64::consts::PI * u / r).cos(),
            Func::Log { r } => r * (u.max(r / 100.0) / r).log10() / 2.0,
        }
    }
}

/// A piecewise function; its branch is `slots[mode]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Piece {
    /// Mode 1 (high) or 0 (low) of `Σ gᵢ·uᵢ` in `x`; out is the logic level.
    Comparator {
        high: f64,
        low: f64,
        hysteresis: f64,
    },
    /// out = clamp(x, lo, hi); mode −1 below, 0 inside, +1 above.
    Limit { lo: f64, hi: f64 },
    /// out = |x|; mode 0 while x ≥ 0, 1 while x < 0.
    Abs,
    /// Piecewise-linear through `tables[table]`; mode = segment index.
    Dfg { table: u32 },
    /// out = x while the comparator whose mode slot is `mode` is high, else y (0 if none).
    Switch,
    /// out = x while the comparator is high (track), else the held value in slot y.
    TrackHold,
    /// out = −r·x/y; mode 0 while y > 0, ±1 latched at ±latch once y ≤ 0.
    Divide { r: f64, latch: f64 },
    /// out = √(r·x); mode 0 while x ≥ 0, 1 latched at 0 once x < 0.
    Sqrt { r: f64 },
}

/// Something whose guard the solver watches: a piecewise op, a clamped integrator, or (under
/// `--overload halt`) a monitored amplifier.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Guarded {
    Op(u32),
    Clamp(u32),
    Watch { slot: u32, level: f64 },
}

/// A dfg segment's index for input `x`: segment k runs from point k to k+1, the end segments
/// extend to ±∞.
fn segment(table: &[(f64, f64)], x: f64) -> usize {
    let n = table.len() - 1;
    table[1..n].partition_point(|p| p.0 <= x)
}

impl Program {
    /// The value of a piecewise op on its current branch. Never NaN: a branch evaluated outside
    /// its domain (a stage overshooting a guard) returns the value it is about to switch to.
    #[inline]
    pub(super) fn piece(&self, f: &Piece, slots: &[f64], x: u32, y: u32, mode: u32) -> f64 {
        let m = slots[mode as usize];
        let u = slots[x as usize];
        match *f {
            Piece::Comparator { high, low, .. } => {
                if m > 0.0 {
                    high
                } else {
                    low
                }
            }
            Piece::Limit { lo, hi } => {
                if m < 0.0 {
                    lo
                } else if m > 0.0 {
                    hi
                } else {
                    u
                }
            }
            Piece::Abs => {
                if m == 0.0 {
                    u
                } else {
                    -u
                }
            }
            Piece::Dfg { table } => {
                let t = &self.tables[table as usize];
                let k = (m.max(0.0) as usize).min(t.len() - 2);
                let ((x0, y0), (x1, y1)) = (t[k], t[k + 1]);
                y0 + (y1 - y0) / (x1 - x0) * (u - x0)
            }
            Piece::Switch => {
                if m > 0.0 {
                    u
                } else if y == NO_SLOT {
                    0.0
                } else {
                    slots[y as usize]
                }
            }
            Piece::TrackHold => {
                if m > 0.0 {
                    u
                } else {
                    slots[y as usize]
                }
            }
            Piece::Divide { r, latch } => {
                let d = slots[y as usize];
                if m != 0.0 {
                    m * latch
                } else if d > 0.0 {
                    -r * u / d
                } else {
                    latch_sign(u) * latch
                }
            }
            Piece::Sqrt { r } => {
                if m == 0.0 {
                    (r * u.max(0.0)).sqrt()
                } else {
                    0.0
                }
            }
        }
    }

    /// Positive while the guarded thing's mode holds; its zero is the switching instant.
    pub fn guard(&self, g: Guarded, slots: &[f64]) -> f64 {
        match g {
            Guarded::Op(i) => {
                let Op::Piece {
                    piece, x, y, mode, ..
                } = self.ops[i as usize]
                else {
                    return f64::INFINITY;
                };
                let f = self.pieces[piece as usize];
                let m = slots[mode as usize];
                let u = slots[x as usize];
                match f {
                    Piece::Comparator { hysteresis, .. } => {
                        if m > 0.0 {
                            u + hysteresis / 2.0
                        } else {
                            hysteresis / 2.0 - u
                        }
                    }
                    Piece::Limit { lo, hi } => {
                        if m < 0.0 {
                            lo - u
                        } else if m > 0.0 {
                            u - hi
                        } else {
                            (u - lo).min(hi - u)
                        }
                    }
                    Piece::Abs => {
                        if m == 0.0 {
                            u
                        } else {
                            -u
                        }
                    }
                    Piece::Dfg { table } => {
                        let t = &self.tables[table as usize];
                        let k = (m.max(0.0) as usize).min(t.len() - 2);
                        let below = if k > 0 { u - t[k].0 } else { f64::INFINITY };
                        let above = if k + 2 < t.len() {
                            t[k + 1].0 - u
                        } else {
                            f64::INFINITY
                        };
                        below.min(above)
                    }
                    Piece::Switch | Piece::TrackHold => f64::INFINITY,
                    Piece::Divide { .. } => {
                        let d = slots[y as usize];
                        if m == 0.0 {
                            d
                        } else {
                            -d
                        }
                    }
                    Piece::Sqrt { .. } => {
                        if m == 0.0 {
                            u
                        } else {
                            -u
                        }
                    }
                }
            }
            Guarded::Clamp(c) => {
                let c = self.clamps[c as usize];
                let m = slots[c.mode as usize];
                let y = slots[c.state as usize];
                let f = self.raw_deriv(c.state as usize, slots);
                if m > 0.0 {
                    f
                } else if m < 0.0 {
                    -f
                } else {
                    (y - c.lo).min(c.hi - y)
                }
            }
            Guarded::Watch { slot, level } => level - slots[slot as usize].abs(),
        }
    }

    /// The mode a guarded op takes at the current slots: `fresh` at the start of a run (from
    /// the inputs alone), otherwise after its guard went negative. Clamps may move their state
    /// onto the limit (`slots[state]` is written). Watches have no mode.
    pub fn next_mode(&self, g: Guarded, slots: &mut [f64], fresh: bool) {
        match g {
            Guarded::Op(i) => {
                let Op::Piece {
                    piece, x, y, mode, ..
                } = self.ops[i as usize]
                else {
                    return;
                };
                let f = self.pieces[piece as usize];
                let m = slots[mode as usize];
                let u = slots[x as usize];
                let new = match f {
                    Piece::Comparator { .. } if fresh => f64::from(u8::from(u > 0.0)),
                    Piece::Comparator { .. } => {
                        if self.guard(g, slots) < 0.0 {
                            1.0 - m
                        } else {
                            m
                        }
                    }
                    Piece::Limit { lo, hi } => {
                        if u < lo {
                            -1.0
                        } else if u > hi {
                            1.0
                        } else {
                            0.0
                        }
                    }
                    Piece::Abs => f64::from(u8::from(u < 0.0)),
                    Piece::Dfg { table } => segment(&self.tables[table as usize], u) as f64,
                    Piece::Switch | Piece::TrackHold => return,
                    Piece::Divide { .. } => {
                        if slots[y as usize] > 0.0 {
                            0.0
                        } else if m != 0.0 {
                            m
                        } else {
                            latch_sign(u)
                        }
                    }
                    Piece::Sqrt { .. } => f64::from(u8::from(u < 0.0)),
                };
                slots[mode as usize] = new;
            }
            Guarded::Clamp(c) => {
                let Clamp {
                    state,
                    mode,
                    lo,
                    hi,
                } = self.clamps[c as usize];
                let (s, md) = (state as usize, mode as usize);
                let f = self.raw_deriv(s, slots);
                let y = slots[s];
                let m = slots[md];
                if m != 0.0 && !fresh {
                    // Released once the integrand turns inward.
                    if self.guard(g, slots) < 0.0 {
                        slots[md] = 0.0;
                    }
                    return;
                }
                if y >= hi {
                    slots[s] = hi;
                    slots[md] = f64::from(u8::from(f > 0.0));
                } else if y <= lo {
                    slots[s] = lo;
                    slots[md] = -f64::from(u8::from(f < 0.0));
                } else {
                    slots[md] = 0.0;
                }
            }
            Guarded::Watch { .. } => {}
        }
    }

    /// Sets every mode from the inputs at `t` (the state in `slots[..n_states]`), as a run
    /// starting there would, and holds each track/hold that starts low at its input. For
    /// analyses that evaluate the program outside the solver.
    pub fn settle_modes(&self, t: f64, slots: &mut [f64], deriv: &mut [f64]) {
        let guarded = self.guarded();
        for _ in 0..2 {
            self.eval(t, t, slots, deriv);
            for &g in &guarded {
                self.next_mode(g, slots, true);
            }
        }
        for (x, held, mode) in self.track_holds() {
            if slots[mode as usize] <= 0.0 {
                slots[held as usize] = slots[x as usize];
            }
        }
    }

    /// Everything with a guard, in op order, then the clamps.
    pub fn guarded(&self) -> Vec<Guarded> {
        let ops = self.ops.iter().enumerate().filter_map(|(i, op)| match op {
            Op::Piece { piece, .. }
                if !matches!(
                    self.pieces[*piece as usize],
                    Piece::Switch | Piece::TrackHold
                ) =>
            {
                Some(Guarded::Op(i as u32))
            }
            _ => None,
        });
        ops.chain((0..self.clamps.len()).map(|c| Guarded::Clamp(c as u32)))
            .collect()
    }

    /// The track/holds: (input slot, held slot, comparator mode slot), each once (a loop
    /// swept several times holds its track/holds' ops once per sweep).
    pub fn track_holds(&self) -> Vec<(u32, u32, u32)> {
        let mut out: Vec<(u32, u32, u32)> = Vec::new();
        for op in &self.ops {
            if let Op::Piece {
                piece, x, y, mode, ..
            } = *op
            {
                if self.pieces[piece as usize] == Piece::TrackHold && out.iter().all(|h| h.1 != y) {
                    out.push((x, y, mode));
                }
            }
        }
        out
    }

    /// This program with every monitored amplifier saturating at ±`level` like a real one
    /// (`--overload clip`): integrators are clamped, every other amplifier's output goes
    /// through a limiter. An amplifier inside a solved algebraic loop is clipped after the
    /// loop is solved (the loop itself is solved unclipped).
    pub fn clipped(&self, level: f64) -> Program {
        let mut p = self.clone();
        for &m in &self.monitors {
            if (m as usize) < p.n_states {
                if let Some(c) = p.clamps.iter_mut().find(|c| c.state == m) {
                    c.lo = c.lo.max(-level);
                    c.hi = c.hi.min(level);
                } else {
                    let mode = p.new_discrete();
                    p.clamps.push(Clamp {
                        state: m,
                        mode,
                        lo: -level,
                        hi: level,
                    });
                }
                continue;
            }
            // Every op that writes the amplifier: a loop swept several times writes it once
            // per sweep, and each sweep must see the clipped value.
            let at: Vec<usize> = (0..p.ops.len())
                .filter(|&i| p.writes(&p.ops[i], m))
                .collect();
            if at.is_empty() {
                continue;
            }
            let raw = p.n_slots as u32;
            p.n_slots += 1;
            let mode = p.new_discrete();
            p.pieces.push(Piece::Limit {
                lo: -level,
                hi: level,
            });
            let piece = (p.pieces.len() - 1) as u32;
            for &i in at.iter().rev() {
                p.redirect(i, m, raw);
                let limit = Op::Piece {
                    out: m,
                    piece,
                    x: raw,
                    y: NO_SLOT,
                    mode,
                };
                p.ops.insert(i + 1, limit);
            }
        }
        p.kernel = None;
        p
    }

    fn new_discrete(&mut self) -> u32 {
        let s = self.n_slots as u32;
        self.n_slots += 1;
        self.discrete.push(s);
        s
    }

    fn writes(&self, op: &Op, slot: u32) -> bool {
        match *op {
            Op::Linear { out, .. }
            | Op::Const { out, .. }
            | Op::Sine { out, .. }
            | Op::Step { out, .. }
            | Op::Ramp { out, .. }
            | Op::Noise { out, .. }
            | Op::Func { out, .. }
            | Op::Piece { out, .. } => out == slot,
            Op::Loop { block } => self.loops[block as usize].outs.contains(&slot),
        }
    }

    fn redirect(&mut self, at: usize, from: u32, to: u32) {
        match &mut self.ops[at] {
            Op::Linear { out, .. }
            | Op::Const { out, .. }
            | Op::Sine { out, .. }
            | Op::Step { out, .. }
            | Op::Ramp { out, .. }
            | Op::Noise { out, .. }
            | Op::Func { out, .. }
            | Op::Piece { out, .. } => *out = to,
            Op::Loop { block } => {
                // The loop's own equations read the raw value too, so `prepare` still solves it.
                let b = &mut self.loops[*block as usize];
                for o in b.outs.iter_mut().filter(|o| **o == from) {
                    *o = to;
                }
                for &(s, e) in &b.rows {
                    for src in &mut self.src[s as usize..e as usize] {
                        if *src == from {
                            *src = to;
                        }
                    }
                }
            }
        }
    }
}

/// The latch of a divider whose denominator reached 0: the sign of −x (x = 0 latches high).
fn latch_sign(x: f64) -> f64 {
    if x > 0.0 {
        -1.0
    } else {
        1.0
    }
}
