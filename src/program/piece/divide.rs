//! The divider: out = −r·x/y; mode 0 while y > 0, ±1 latched at ±latch once y ≤ 0.

use super::{At, Behaviour};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Divide {
    /// The machine reference, volts.
    pub r: f64,
    /// Where the output latches (the overload level), volts.
    pub latch: f64,
}

/// The latch of a divider whose denominator reached 0: the sign of −x (x = 0 latches high).
fn latch_sign(x: f64) -> f64 {
    if x > 0.0 {
        -1.0
    } else {
        1.0
    }
}

impl Behaviour for Divide {
    const OWN_MODE: bool = true;

    #[inline(always)]
    fn value(&self, at: &At) -> f64 {
        let (m, u, d) = (at.m(), at.u(), at.v());
        if m != 0.0 {
            m * self.latch
        } else if d > 0.0 {
            -self.r * u / d
        } else {
            latch_sign(u) * self.latch
        }
    }

    #[inline]
    fn guard(&self, at: &At) -> f64 {
        if at.m() == 0.0 {
            at.v()
        } else {
            -at.v()
        }
    }

    #[inline]
    fn next_mode(&self, at: &At, _fresh: bool) -> f64 {
        let m = at.m();
        if at.v() > 0.0 {
            0.0
        } else if m != 0.0 {
            m
        } else {
            latch_sign(at.u())
        }
    }
}
