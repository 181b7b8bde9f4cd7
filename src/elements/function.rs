//! Function generators: the fixed ones (sin, cos, log, square) and the diode function
//! generator (piecewise-linear through set breakpoints).

use super::*;
use crate::ir::{Func, Piece, NO_SLOT};
use crate::program::piece::Dfg;

/// The fixed functions, in the order of `f=`'s index.
pub const FUNCTIONS: &[&str] = &["sin", "cos", "log", "square"];

pub const FUNCTION: Spec = Spec::new(
    Kind::Function,
    "function",
    "fixed function generator: sin ref·sin(πX/ref), cos ref·cos(πX/ref), square X²/ref, \
     log ref·log10(X/ref)/2 (X floored at ref/100)",
    lower,
)
.params(&[ParamSpec {
    name: "f",
    ty: ParamType::Choice(FUNCTIONS),
    doc: "the function: sin, cos, log or square",
}])
.amplifier()
.uses(&[Unit::FunctionGenerator]);

pub const DFG: Spec = Spec::new(
    Kind::Dfg,
    "dfg",
    "diode function generator: piecewise-linear through (x, y), end segments extended",
    lower,
)
.params(&[
    ParamSpec {
        name: "x",
        ty: ParamType::Table,
        doc: "breakpoint inputs in volts, strictly increasing",
    },
    ParamSpec {
        name: "y",
        ty: ParamType::Table,
        doc: "breakpoint outputs in volts, one per x",
    },
])
.amplifier()
.mode()
.uses(&[Unit::FunctionGenerator]);

pub fn lower(el: &Element, cx: &mut dyn LowerCx) {
    let r = cx.reference();
    let out = cx.out();
    let x = cx.input_slot(0);
    let def = match el.kind {
        Kind::Function => {
            let f = match FUNCTIONS[el.param("f") as usize] {
                "sin" => Func::Sin { r },
                "cos" => Func::Cos { r },
                "log" => Func::Log { r },
                _ => Func::Mul { scale: 1.0 / r },
            };
            Def::Func { f, x, y: x }
        }
        Kind::Dfg => {
            let points = el.data.tables[0]
                .iter()
                .copied()
                .zip(el.data.tables[1].iter().copied())
                .collect();
            Def::Piece {
                f: Piece::Dfg(Dfg {
                    table: cx.table(points),
                }),
                x,
                y: NO_SLOT,
                mode: cx.mode(),
            }
        }
        _ => unreachable!("function::lower is only called for function generators"),
    };
    cx.equation(out, def);
    cx.monitor(out, el.id.clone());
}
