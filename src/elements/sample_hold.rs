//! Sample-and-hold with an external trigger: a track/hold unit whose logic samples on each
//! rising edge of its comparator. out = −Σ gᵢ·uᵢ as it was at the comparator's last rising
//! edge (inverting, like the track/hold it is built on); `ic` until the first edge.

use super::*;
use crate::ir::Piece;
use crate::program::piece::SampleHold;

pub const SPEC: Spec = summing(
    Kind::SampleHold,
    "samplehold",
    &[
        ParamSpec {
            name: "control",
            ty: ParamType::Control,
            doc: "the trigger comparator: each rising edge samples",
        },
        num(
            "ic",
            Some(0.0),
            Range::Volts,
            "output until the first rising edge, volts",
        ),
    ],
    &[Unit::TrackHold],
    "sample-and-hold: out = −Σ gᵢ·uᵢ at the comparator's last rising edge, ic before the first",
    lower,
);

fn lower(el: &Element, cx: &mut dyn LowerCx) {
    let out = cx.out();
    let x = summing_junction(el, cx, -1.0);
    let held = cx.discrete();
    let mode = cx.control_mode();
    let f = Piece::SampleHold(SampleHold { ic: el.param("ic") });
    cx.equation(
        out,
        Def::Piece {
            f,
            x,
            y: held,
            mode,
        },
    );
    cx.monitor(out, el.id.clone());
}
