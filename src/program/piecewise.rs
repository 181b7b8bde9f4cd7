//! Nonlinear ops. Smooth ones (`Func`) are plain functions of their inputs. Piecewise ones
//! (`Piece`) evaluate one branch, chosen by a *mode* slot that only the solver writes: the mode
//! is frozen during a step, so every stage sees a smooth function, and each op states a *guard*
//! — positive while its mode holds — whose zero the solver locates before switching.

use super::piece::{At, Limit, Piece};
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
    /// The function of `slots[x]` (and `slots[y]`, which only a multiplier reads).
    #[inline]
    pub fn eval(&self, slots: &[f64], x: u32, y: u32) -> f64 {
        let v = if self.binary() {
            slots[y as usize]
        } else {
            0.0
        };
        self.apply(slots[x as usize], v)
    }

    /// Whether the function reads its second input.
    pub fn binary(&self) -> bool {
        matches!(self, Func::Mul { .. })
    }

    /// The function of the input values `u` and `v` (`v` ignored unless `binary`).
    #[inline(always)]
    pub fn apply(&self, u: f64, v: f64) -> f64 {
        match *self {
            Func::Mul { scale } => u * v * scale,
            Func::Sin { r } => r * (std::f64::consts::PI * u / r).sin(),
            Func::Cos { r } => r * (std::f64::consts::PI * u / r).cos(),
            Func::Log { r } => r * (u.max(r / 100.0) / r).log10() / 2.0,
        }
    }
}

/// Something whose guard the solver watches: a piecewise op, a clamped integrator, or (under
/// `--overload halt`) a monitored amplifier.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Guarded {
    Op(u32),
    Clamp(u32),
    Watch { slot: u32, level: f64 },
}

impl Program {
    /// The value of a piecewise op on its current branch (see [`Piece::value`]).
    #[inline(always)]
    pub(super) fn piece(&self, f: &Piece, slots: &[f64], x: u32, y: u32, mode: u32) -> f64 {
        f.value(&At::new(slots, x, y, mode, &self.tables))
    }

    /// The piece of op `i` and the slots it reads, if it is a piecewise op.
    #[inline]
    fn piece_at<'a>(&'a self, i: u32, slots: &'a [f64]) -> Option<(&'a Piece, At<'a>)> {
        let Op::Piece {
            piece, x, y, mode, ..
        } = self.ops[i as usize]
        else {
            return None;
        };
        let at = At::new(slots, x, y, mode, &self.tables);
        Some((&self.pieces[piece as usize], at))
    }

    /// Positive while the guarded thing's mode holds; its zero is the switching instant.
    pub fn guard(&self, g: Guarded, slots: &[f64]) -> f64 {
        match g {
            Guarded::Op(i) => match self.piece_at(i, slots) {
                Some((f, at)) => f.guard(&at),
                None => f64::INFINITY,
            },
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
                let Some((f, at)) = self.piece_at(i, slots) else {
                    return;
                };
                let (new, mode) = (f.next_mode(&at, fresh), at.mode);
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
    /// starting there would, and lets every follower take its starting held value. For
    /// analyses that evaluate the program outside the solver.
    pub fn settle_modes(&self, t: f64, slots: &mut [f64], deriv: &mut [f64]) {
        let guarded = self.guarded();
        for _ in 0..2 {
            self.eval(t, t, slots, deriv);
            for &g in &guarded {
                self.next_mode(g, slots, true);
            }
        }
        for &i in &self.followers() {
            self.on_switch(i, f64::NAN, slots, true);
        }
    }

    /// Everything with a guard, in op order, then the clamps.
    pub fn guarded(&self) -> Vec<Guarded> {
        let ops = self.ops.iter().enumerate().filter_map(|(i, op)| match op {
            Op::Piece { piece, .. } if self.pieces[*piece as usize].own_mode() => {
                Some(Guarded::Op(i as u32))
            }
            _ => None,
        });
        ops.chain((0..self.clamps.len()).map(|c| Guarded::Clamp(c as u32)))
            .collect()
    }

    /// The piecewise ops that act when the mode they follow switches (track/holds,
    /// sample-and-holds), each once (a loop swept several times holds its ops once per sweep).
    pub fn followers(&self) -> Vec<u32> {
        let mut out: Vec<u32> = Vec::new();
        for (i, op) in self.ops.iter().enumerate() {
            if let Op::Piece { piece, out: o, .. } = *op {
                let seen = out.iter().any(|&j| self.writes(&self.ops[j as usize], o));
                if self.pieces[piece as usize].reacts() && !seen {
                    out.push(i as u32);
                }
            }
        }
        out
    }

    /// The mode slot follower op `i` reads.
    pub fn follower_mode(&self, i: u32) -> u32 {
        match self.ops[i as usize] {
            Op::Piece { mode, .. } => mode,
            _ => NO_SLOT,
        }
    }

    /// Lets follower op `i` act on a switching round; `before` is its mode before the round.
    pub fn on_switch(&self, i: u32, before: f64, slots: &mut [f64], fresh: bool) {
        if let Op::Piece {
            piece, x, y, mode, ..
        } = self.ops[i as usize]
        {
            self.pieces[piece as usize].on_switch(before, slots, x, y, mode, fresh);
        }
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
            p.pieces.push(Piece::Limit(Limit {
                lo: -level,
                hi: level,
            }));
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
            | Op::Source { out, .. }
            | Op::Func { out, .. }
            | Op::Piece { out, .. } => out == slot,
            Op::Loop { block } => self.loops[block as usize].outs.contains(&slot),
        }
    }

    fn redirect(&mut self, at: usize, from: u32, to: u32) {
        match &mut self.ops[at] {
            Op::Linear { out, .. }
            | Op::Const { out, .. }
            | Op::Source { out, .. }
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
