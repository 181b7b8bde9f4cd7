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
    Sine {
        amplitude: f64,
        omega: f64,
        phase: f64,
    },
    Step {
        time: f64,
        level: f64,
    },
    Ramp {
        time: f64,
        slope: f64,
    },
}

impl Def {
    pub fn reads(&self) -> impl Iterator<Item = Slot> + '_ {
        let terms: &[Term] = match self {
            Def::Linear(t) => t,
            _ => &[],
        };
        terms.iter().map(|t| t.slot)
    }
}
