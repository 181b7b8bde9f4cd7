//! Integrator: output starts at the initial condition and moves at −k0·Σ gᵢ·uᵢ volts per
//! second; k0 is the time-constant factor (the 231R's capacitor choice).

use super::*;

pub const SPEC: Spec = Spec::new(
    Kind::Integrator,
    "integrator",
    "inverting integrator: out(t) = ic − k0·∫ Σ gᵢ·uᵢ dt, held within [lo, hi] when given",
    lower,
)
.id(IdForm::Amplifier)
.params(&[
    num(
        "ic",
        Some(0.0),
        Range::Volts,
        "initial condition: the output voltage in IC mode and at t = 0",
    ),
    num(
        "k0",
        Some(1.0),
        Range::TimeScale,
        "time-constant factor: the integrator runs k0 times faster (a machine k0 value)",
    ),
    num(
        "lo",
        Some(f64::NAN),
        Range::Volts,
        "feedback limiting: the output never goes below this (volts)",
    ),
    num(
        "hi",
        Some(f64::NAN),
        Range::Volts,
        "feedback limiting: the output never goes above this (volts)",
    ),
])
.inputs(1, 16)
.gains()
.states(1, Output::State)
.amplifier()
.uses(&[Unit::Integrator]);

pub fn lower(el: &Element, cx: &mut dyn LowerCx) {
    let s = cx.state(0);
    cx.initial(s, el.param("ic"));
    let terms = weighted_inputs(el, cx, -el.param("k0"));
    cx.derivative(s, terms);
    let (lo, hi) = (el.param("lo"), el.param("hi"));
    if !(lo.is_nan() && hi.is_nan()) {
        let side = |v: f64, open: f64| if v.is_nan() { open } else { v };
        cx.clamp(s, side(lo, f64::NEG_INFINITY), side(hi, f64::INFINITY));
    }
    cx.monitor(s, el.id.clone());
}
