//! The precision absolute value: out = |x|; mode 0 while x ≥ 0, 1 while x < 0.

use super::{At, Behaviour};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Abs;

impl Behaviour for Abs {
    const OWN_MODE: bool = true;

    #[inline(always)]
    fn value(&self, at: &At) -> f64 {
        if at.m() == 0.0 {
            at.u()
        } else {
            -at.u()
        }
    }

    #[inline]
    fn guard(&self, at: &At) -> f64 {
        self.value(at)
    }

    #[inline]
    fn next_mode(&self, at: &At, _fresh: bool) -> f64 {
        f64::from(u8::from(at.u() < 0.0))
    }
}
