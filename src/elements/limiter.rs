//! Summers with diode feedback: the limiter (feedback limiting) and the precision
//! absolute-value circuit.

use super::*;
use crate::ir::{Piece, NO_SLOT};
use crate::program::piece::{Abs, Limit};

pub const LIMITER: Spec = summing(
    Kind::Limiter,
    "limiter",
    &[
        ParamSpec {
            name: "lo",
            ty: ParamType::Number {
                default: None,
                range: Range::Volts,
            },
            doc: "lower limit, volts",
        },
        ParamSpec {
            name: "hi",
            ty: ParamType::Number {
                default: None,
                range: Range::Volts,
            },
            doc: "upper limit, volts (above lo)",
        },
    ],
    &[Unit::Summer],
    "summer with feedback limiting: out = clamp(−Σ gᵢ·uᵢ, lo, hi)",
    lower,
)
.mode();

pub const ABS: Spec = summing(
    Kind::Abs,
    "abs",
    &[],
    &[Unit::Summer, Unit::Summer],
    "precision absolute value: out = |Σ gᵢ·uᵢ| (never negative)",
    lower,
)
.mode();

pub fn lower(el: &Element, cx: &mut dyn LowerCx) {
    let out = cx.out();
    let (f, scale) = match el.kind {
        Kind::Limiter => (
            Piece::Limit(Limit {
                lo: el.param("lo"),
                hi: el.param("hi"),
            }),
            -1.0,
        ),
        Kind::Abs => (Piece::Abs(Abs), 1.0),
        _ => unreachable!("limiter::lower is only called for limiter and abs"),
    };
    let x = summing_junction(el, cx, scale);
    let mode = cx.mode();
    cx.equation(
        out,
        Def::Piece {
            f,
            x,
            y: NO_SLOT,
            mode,
        },
    );
    cx.monitor(out, el.id.clone());
}
