//! The track/hold: out = x while its comparator is high (track), else the value held in `y`
//! at the instant it went low.

use super::{At, Behaviour, Pass};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackHold;

impl Behaviour for TrackHold {
    const OWN_MODE: bool = false;
    const REACTS: bool = true;

    #[inline(always)]
    fn value(&self, at: &At) -> f64 {
        if at.m() > 0.0 {
            at.u()
        } else {
            at.v()
        }
    }

    /// Holds the input as it was on a falling edge (or, at the start, if it starts low).
    #[inline]
    fn on_switch(&self, before: f64, slots: &mut [f64], x: u32, y: u32, mode: u32, fresh: bool) {
        if slots[mode as usize] <= 0.0 && (fresh || before > 0.0) {
            slots[y as usize] = slots[x as usize];
        }
    }

    fn passes(&self) -> Option<[Pass; 2]> {
        Some([Pass::High, Pass::Never])
    }
}
