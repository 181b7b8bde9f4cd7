//! The sample-and-hold with an external trigger: out = the held value `y`, which takes the
//! input `x` at each rising edge of the comparator it follows, and `ic` until the first.

use super::{At, Behaviour, Pass};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleHold {
    /// The output until the first rising edge, volts.
    pub ic: f64,
}

impl Behaviour for SampleHold {
    const OWN_MODE: bool = false;
    const REACTS: bool = true;

    #[inline(always)]
    fn value(&self, at: &At) -> f64 {
        at.v()
    }

    #[inline]
    fn on_switch(&self, before: f64, slots: &mut [f64], x: u32, y: u32, mode: u32, fresh: bool) {
        if fresh {
            slots[y as usize] = self.ic;
        } else if before <= 0.0 && slots[mode as usize] > 0.0 {
            slots[y as usize] = slots[x as usize];
        }
    }

    /// The output is always a held value: a loop through it is broken in every mode.
    fn passes(&self) -> Option<[Pass; 2]> {
        Some([Pass::Never, Pass::Never])
    }
}
