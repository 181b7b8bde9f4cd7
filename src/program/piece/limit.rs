//! The limiter: out = clamp(x, lo, hi); mode −1 below, 0 inside, +1 above.

use super::{At, Behaviour};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limit {
    pub lo: f64,
    pub hi: f64,
}

impl Behaviour for Limit {
    const OWN_MODE: bool = true;

    #[inline(always)]
    fn value(&self, at: &At) -> f64 {
        let m = at.m();
        if m < 0.0 {
            self.lo
        } else if m > 0.0 {
            self.hi
        } else {
            at.u()
        }
    }

    #[inline]
    fn guard(&self, at: &At) -> f64 {
        let (m, u) = (at.m(), at.u());
        if m < 0.0 {
            self.lo - u
        } else if m > 0.0 {
            u - self.hi
        } else {
            (u - self.lo).min(self.hi - u)
        }
    }

    #[inline]
    fn next_mode(&self, at: &At, _fresh: bool) -> f64 {
        let u = at.u();
        if u < self.lo {
            -1.0
        } else if u > self.hi {
            1.0
        } else {
            0.0
        }
    }
}
