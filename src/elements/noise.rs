//! Seeded noise source: Gaussian samples at twice the bandwidth, interpolated; a function of
//! (seed, t) only (see `program::noise`).

use super::*;
use crate::ir::Source;

pub const SPEC: Spec = Spec::new(
    Kind::Noise,
    "noise",
    "noise source: Gaussian, rms amplitude, samples at 2·bandwidth linearly interpolated",
    lower,
)
.params(&[
    num("amplitude", None, Range::Volts, "rms volts"),
    num(
        "bandwidth",
        None,
        Range::Positive,
        "Hz; samples are drawn at twice this rate",
    ),
    num(
        "seed",
        Some(0.0),
        Range::NonNegative,
        "whole number choosing the noise sequence",
    ),
])
.inputs(0, 0);

pub fn lower(el: &Element, cx: &mut dyn LowerCx) {
    let out = cx.out();
    cx.equation(
        out,
        Def::Source(Source::Noise {
            amplitude: el.param("amplitude"),
            rate: 2.0 * el.param("bandwidth"),
            seed: el.param("seed") as u64,
        }),
    );
}
