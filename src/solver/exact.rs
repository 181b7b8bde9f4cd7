//! The exact discretisation of a linear time-invariant program (`--method exact`). Between
//! two switching instants the sources are outputs of linear generators — a step is constant,
//! a ramp `v̇ = w, ẇ = 0`, a sine `ṗ = ω·q, q̇ = −ω·p` — so the states and the generators
//! together are autonomous, `ż = M z`, and one step is `z(t + h) = e^{M h} z(t)` exactly
//! (Van Loan's augmented matrix, nalgebra's Padé `exp`). The generators' states are read off
//! the values the folded step already has: u(t) of every source, u(t + h) of a ramp (its slope
//! is (u(t + h) − u(t))/h) and u(t + h/2) of a sine (its quadrature part is
//! (u(t + h/2) − u(t)·cos(ωh/2)) / sin(ωh/2)). Steps, and the ramps' start, switch at their
//! breakpoints, where the grid already splits the step.

use crate::program::{DenseMaps, Source};
use nalgebra::DMatrix;

/// Largest ω·h/2 of a sine the exact step accepts: its quadrature part is read through
/// sin(ω·h/2), which must stay well away from 0 (about 2.1 steps per period at least).
pub const MAX_HALF_TURN: f64 = 3.0;

/// The exact step over `h` as rows over [y, u(t), u_moving(t + h/2), u_moving(t + h), 1]
/// (n rows; `moving` as in `folded::Folded`), for sources `kinds` (one per kernel column).
pub(super) fn step_rows(
    d: &DenseMaps,
    n: usize,
    kinds: &[Source],
    moving: &[usize],
    h: f64,
) -> Vec<f64> {
    let s = kinds.len();
    let dims: Vec<usize> = kinds
        .iter()
        .map(|k| match k {
            Source::Step { .. } => 1,
            _ => 2,
        })
        .collect();
    let size = n + dims.iter().sum::<usize>() + 1;
    let mut m = DMatrix::<f64>::zeros(size, size);
    let mut at = Vec::with_capacity(s);
    let mut o = n;
    for &g in &dims {
        at.push(o);
        o += g;
    }
    for i in 0..n {
        let row = &d.derivs[i * d.width..(i + 1) * d.width];
        for j in 0..n {
            m[(i, j)] = row[j];
        }
        for (c, &a) in at.iter().enumerate() {
            m[(i, a)] = row[n + c];
        }
        m[(i, size - 1)] = row[n + s];
    }
    for (k, &a) in kinds.iter().zip(&at) {
        match *k {
            Source::Step { .. } => {}
            Source::Ramp { .. } => m[(a, a + 1)] = 1.0,
            Source::Sine { omega, .. } => {
                m[(a, a + 1)] = omega;
                m[(a + 1, a)] = -omega;
            }
            // `setup` refuses noise under the exact method; a zero generator keeps it finite.
            Source::Noise { .. } => {}
        }
    }
    let e = (m * h).exp();
    let r = moving.len();
    let width = n + s + 2 * r + 1;
    let mut rows = vec![0.0; n * width];
    for i in 0..n {
        let out = &mut rows[i * width..(i + 1) * width];
        for j in 0..n {
            out[j] = e[(i, j)];
        }
        for (c, (k, &a)) in kinds.iter().zip(&at).enumerate() {
            let slot = moving.iter().position(|&x| x == c);
            match (*k, slot) {
                (Source::Ramp { .. }, Some(mi)) => {
                    out[n + c] = e[(i, a)] - e[(i, a + 1)] / h;
                    out[n + s + r + mi] = e[(i, a + 1)] / h;
                }
                (Source::Sine { omega, .. }, Some(mi)) => {
                    let (sn, cs) = (0.5 * omega * h).sin_cos();
                    out[n + c] = e[(i, a)] - e[(i, a + 1)] * cs / sn;
                    out[n + s + mi] = e[(i, a + 1)] / sn;
                }
                _ => out[n + c] = e[(i, a)],
            }
        }
        out[width - 1] = e[(i, size - 1)];
    }
    rows
}
