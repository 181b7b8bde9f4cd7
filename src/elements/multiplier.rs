//! Quarter-square multiplier, and the two circuits built from a multiplier in the feedback of
//! a summer: divider and square-rooter. All three have an output amplifier (watched).

use super::*;
use crate::ir::{Func, Piece, NO_SLOT};
use crate::program::piece::{Divide, Sqrt};

pub const MULTIPLIER: Spec = Spec::new(
    Kind::Multiplier,
    "multiplier",
    "quarter-square multiplier, non-inverting: out = X·Y/ref",
    lower,
)
.inputs(2, 2)
.amplifier()
.uses(&[Unit::Multiplier]);

pub const DIVIDER: Spec = Spec::new(
    Kind::Divider,
    "divider",
    "divider (multiplier in a summer's feedback): out = −ref·X/Y for Y > 0; latched at \
     ±overload (sign of −X) while Y ≤ 0",
    lower,
)
.inputs(2, 2)
.amplifier()
.mode()
.uses(&[Unit::Multiplier, Unit::Summer]);

pub const SQRT: Spec = Spec::new(
    Kind::Sqrt,
    "sqrt",
    "square-rooter (squarer in a summer's feedback): out = √(ref·X) for X ≥ 0; latched at 0 \
     while X < 0",
    lower,
)
.amplifier()
.mode()
.uses(&[Unit::Multiplier, Unit::Summer]);

pub fn lower(el: &Element, cx: &mut dyn LowerCx) {
    let r = cx.reference();
    let out = cx.out();
    let x = cx.input_slot(0);
    let def = match el.kind {
        Kind::Multiplier => Def::Func {
            f: Func::Mul { scale: 1.0 / r },
            x,
            y: cx.input_slot(1),
        },
        Kind::Divider => Def::Piece {
            f: Piece::Divide(Divide {
                r,
                latch: cx.overload(),
            }),
            x,
            y: cx.input_slot(1),
            mode: cx.mode(),
        },
        Kind::Sqrt => Def::Piece {
            f: Piece::Sqrt(Sqrt { r }),
            x,
            y: NO_SLOT,
            mode: cx.mode(),
        },
        _ => unreachable!("multiplier::lower is only called for multiplier circuits"),
    };
    cx.equation(out, def);
    cx.monitor(out, el.id.clone());
}
