//! Comparator, and what it drives: electronic switch (relay) and track/hold.

use super::*;
use crate::ir::{Piece, NO_SLOT};
use crate::program::piece::{Comparator, Switch, TrackHold};

pub const COMPARATOR: Spec = Spec::new(
    Kind::Comparator,
    "comparator",
    "comparator: high while Σ gᵢ·uᵢ > 0 (up above +h/2, down below −h/2); out = high or low",
    lower,
)
.params(&[
    num(
        "high",
        Some(f64::NAN),
        Range::Volts,
        "output while high, volts (default +ref)",
    ),
    num(
        "low",
        Some(f64::NAN),
        Range::Volts,
        "output while low, volts (default −ref)",
    ),
    num(
        "hysteresis",
        Some(0.0),
        Range::NonNegative,
        "width of the dead band around 0, volts",
    ),
])
.inputs(1, 2)
.gains()
.mode()
.uses(&[Unit::Comparator]);

pub const SWITCH: Spec = Spec::new(
    Kind::Switch,
    "switch",
    "electronic switch: out = A while the comparator is high, B (or 0) while low",
    lower,
)
.params(&[ParamSpec {
    name: "control",
    ty: ParamType::Control,
    doc: "the comparator that drives the switch",
}])
.inputs(1, 2)
.uses(&[Unit::Switch]);

pub const TRACKHOLD: Spec = summing(
    Kind::TrackHold,
    "trackhold",
    &[ParamSpec {
        name: "control",
        ty: ParamType::Control,
        doc: "the comparator: high tracks, low holds",
    }],
    &[Unit::TrackHold],
    "track/hold: out = −Σ gᵢ·uᵢ while the comparator is high, the value at the switching \
     instant while low",
    lower,
);

pub fn lower(el: &Element, cx: &mut dyn LowerCx) {
    let out = cx.out();
    match el.kind {
        Kind::Comparator => {
            let x = summing_junction(el, cx, 1.0);
            let r = cx.reference();
            let level = |v: f64, d: f64| if v.is_nan() { d } else { v };
            let f = Piece::Comparator(Comparator {
                high: level(el.param("high"), r),
                low: level(el.param("low"), -r),
                hysteresis: el.param("hysteresis"),
            });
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
        }
        Kind::Switch => {
            let x = cx.input_slot(0);
            let y = if el.inputs.len() > 1 {
                cx.input_slot(1)
            } else {
                NO_SLOT
            };
            let mode = cx.control_mode();
            cx.equation(
                out,
                Def::Piece {
                    f: Piece::Switch(Switch),
                    x,
                    y,
                    mode,
                },
            );
        }
        Kind::TrackHold => {
            let x = summing_junction(el, cx, -1.0);
            let held = cx.discrete();
            let mode = cx.control_mode();
            cx.equation(
                out,
                Def::Piece {
                    f: Piece::TrackHold(TrackHold),
                    x,
                    y: held,
                    mode,
                },
            );
            cx.monitor(out, el.id.clone());
        }
        _ => unreachable!("switching::lower is only called for comparators and what they drive"),
    }
}
