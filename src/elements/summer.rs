//! Summer and inverter: out = −Σ gᵢ·uᵢ (an inverter is a summer with one unit-gain input).

use super::*;

pub const SUMMER: Spec = summing(
    Kind::Summer,
    "summer",
    &[],
    &[Unit::Summer],
    "inverting summer: out = −Σ gᵢ·uᵢ",
    lower,
);

pub const INVERTER: Spec = Spec::new(Kind::Inverter, "inverter", "sign changer: out = −u", lower)
    .id(IdForm::Amplifier)
    .amplifier()
    .uses(&[Unit::Inverter]);

pub fn lower(el: &Element, cx: &mut dyn LowerCx) {
    let terms = weighted_inputs(el, cx, -1.0);
    let out = cx.out();
    cx.equation(out, Def::Linear(terms));
    cx.monitor(out, el.id.clone());
}
