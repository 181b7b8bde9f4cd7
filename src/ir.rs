//! Equations over numbered slots: what elements lower into, before ordering.
//! Slots `0..n_states` hold the integrator states; the rest hold computed signals.

pub type Slot = u32;

/// `coef · slot`, times parameter `param` (a pot setting) when there is one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Term {
    pub slot: Slot,
    pub coef: f64,
    pub param: Option<u32>,
}

impl Term {
    pub fn constant(slot: Slot, coef: f64) -> Self {
        Term {
            slot,
            coef,
            param: None,
        }
    }

    pub fn param(slot: Slot, coef: f64, param: u32) -> Self {
        Term {
            slot,
            coef,
            param: Some(param),
        }
    }
}

/// How a signal slot is computed from other slots or from time.
#[derive(Clone, Debug, PartialEq)]
pub enum Def {
    Linear(Vec<Term>),
    Const(f64),
    /// A function of time only.
    Source(Source),
    /// A smooth nonlinear function of `x` (and `y`).
    Func {
        f: Func,
        x: Slot,
        y: Slot,
    },
    /// A piecewise function of `x` (and `y`): the branch is the value of slot `mode`, which
    /// only the solver writes (it is frozen during a step and switched at located events).
    Piece {
        f: Piece,
        x: Slot,
        y: Slot,
        mode: Slot,
    },
}

pub use crate::program::{Func, Piece, Source};

/// A slot that is no input (a switch with no B contact).
pub const NO_SLOT: Slot = u32::MAX;

impl Def {
    pub fn reads(&self) -> impl Iterator<Item = Slot> + '_ {
        let (terms, pair): (&[Term], [Slot; 2]) = match self {
            Def::Linear(t) => (t, [NO_SLOT; 2]),
            Def::Func { x, y, .. } | Def::Piece { x, y, .. } => (&[], [*x, *y]),
            _ => (&[], [NO_SLOT; 2]),
        };
        terms
            .iter()
            .map(|t| t.slot)
            .chain(pair.into_iter().filter(|&s| s != NO_SLOT))
    }
}
