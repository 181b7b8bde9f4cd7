//! The electronic switch: out = x while its comparator is high, else y (0 with no B contact).

use super::{At, Behaviour, Pass};
use crate::ir::NO_SLOT;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Switch;

impl Behaviour for Switch {
    const OWN_MODE: bool = false;

    #[inline(always)]
    fn value(&self, at: &At) -> f64 {
        if at.m() > 0.0 {
            at.u()
        } else if at.y == NO_SLOT {
            0.0
        } else {
            at.v()
        }
    }

    fn passes(&self) -> Option<[Pass; 2]> {
        Some([Pass::High, Pass::Low])
    }
}
