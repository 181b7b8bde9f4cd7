//! The comparator: mode 1 (high) or 0 (low) of its summing junction `x`, with a dead band.

use super::{At, Behaviour};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparator {
    /// The output levels, volts.
    pub high: f64,
    pub low: f64,
    /// Width of the dead band around 0, volts.
    pub hysteresis: f64,
}

impl Behaviour for Comparator {
    const OWN_MODE: bool = true;

    #[inline(always)]
    fn value(&self, at: &At) -> f64 {
        if at.m() > 0.0 {
            self.high
        } else {
            self.low
        }
    }

    #[inline]
    fn guard(&self, at: &At) -> f64 {
        if at.m() > 0.0 {
            at.u() + self.hysteresis / 2.0
        } else {
            self.hysteresis / 2.0 - at.u()
        }
    }

    #[inline]
    fn next_mode(&self, at: &At, fresh: bool) -> f64 {
        if fresh {
            f64::from(u8::from(at.u() > 0.0))
        } else if self.guard(at) < 0.0 {
            1.0 - at.m()
        } else {
            at.m()
        }
    }
}
