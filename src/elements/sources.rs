//! Signal sources: sine function generator, step and ramp. Levels are in volts.

use super::*;
use crate::ir::Source;

/// A source: no inputs, no units (external to the machine).
const fn source(
    kind: Kind,
    keyword: &'static str,
    params: &'static [ParamSpec],
    doc: &'static str,
) -> Spec {
    Spec::new(kind, keyword, doc, lower)
        .params(params)
        .inputs(0, 0)
}

pub const SINE: Spec = source(
    Kind::Sine,
    "sine",
    &[
        num("amplitude", None, Range::Volts, "peak volts"),
        num("freq", None, Range::NonNegative, "frequency in Hz"),
        num("phase", Some(0.0), Range::Any, "phase in degrees"),
    ],
    "sine function generator: out = amplitude · sin(2π·freq·t + phase)",
);

pub const STEP: Spec = source(
    Kind::Step,
    "step",
    &[
        num(
            "time",
            Some(0.0),
            Range::NonNegative,
            "switching time in seconds",
        ),
        num(
            "level",
            None,
            Range::Volts,
            "volts from the switching time on (0 before)",
        ),
    ],
    "step: out = level for t ≥ time, 0 before",
);

pub const RAMP: Spec = source(
    Kind::Ramp,
    "ramp",
    &[
        num(
            "time",
            Some(0.0),
            Range::NonNegative,
            "start time in seconds",
        ),
        num(
            "slope",
            None,
            Range::Any,
            "volts per second after the start",
        ),
    ],
    "ramp: out = slope · (t − time) for t ≥ time, 0 before",
);

pub fn lower(el: &Element, cx: &mut dyn LowerCx) {
    let source = match el.kind {
        Kind::Sine => Source::Sine {
            amplitude: el.param("amplitude"),
            omega: 2.0 * std::f64::consts::PI * el.param("freq"),
            phase: el.param("phase").to_radians(),
        },
        Kind::Step => Source::Step {
            time: el.param("time"),
            level: el.param("level"),
        },
        Kind::Ramp => Source::Ramp {
            time: el.param("time"),
            slope: el.param("slope"),
        },
        _ => unreachable!("sources::lower is only called for sources"),
    };
    if let Some(t) = source.breakpoint() {
        cx.breakpoint(t);
    }
    let out = cx.out();
    cx.equation(out, Def::Source(source));
}
