//! Transport delay: out(t) = X(t − time), from the solver's history of X.

use super::*;

pub const SPEC: Spec = Spec::new(
    Kind::Delay,
    "delay",
    "transport delay: out(t) = X(t − time); X at the start of the run until it has filled",
    lower,
)
.params(&[num(
    "time",
    None,
    Range::Positive,
    "delay in seconds (at least 2·dt)",
)])
.uses(&[Unit::Delay]);

pub fn lower(el: &Element, cx: &mut dyn LowerCx) {
    let out = cx.out();
    let x = cx.input_slot(0);
    cx.delay(out, x, el.param("time"));
}
