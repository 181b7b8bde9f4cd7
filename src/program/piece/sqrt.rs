//! The square-rooter: out = √(r·x); mode 0 while x ≥ 0, 1 latched at 0 once x < 0.

use super::{At, Behaviour};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sqrt {
    /// The machine reference, volts.
    pub r: f64,
}

impl Behaviour for Sqrt {
    const OWN_MODE: bool = true;

    #[inline(always)]
    fn value(&self, at: &At) -> f64 {
        if at.m() == 0.0 {
            (self.r * at.u().max(0.0)).sqrt()
        } else {
            0.0
        }
    }

    #[inline]
    fn guard(&self, at: &At) -> f64 {
        if at.m() == 0.0 {
            at.u()
        } else {
            -at.u()
        }
    }

    #[inline]
    fn next_mode(&self, at: &At, _fresh: bool) -> f64 {
        f64::from(u8::from(at.u() < 0.0))
    }
}
