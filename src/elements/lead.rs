//! Lead network τs/(τs + 1), inverting: out = −(U − v), τ·v̇ = U − v, U = Σ gᵢ·uᵢ.
//!
//! On the machine this is an integrator (`aux`, holding v) in the feedback of a summer (the
//! element's own ID); both are watched for overload.

use super::*;

pub const SPEC: Spec = Spec::new(
    Kind::Lead,
    "lead",
    "inverting lead network: out = −τs/(τs+1) · Σ gᵢ·uᵢ; occupies its own amplifier and `aux`",
    lower,
)
.id(IdForm::Amplifier)
.params(&[
    num("tau", None, Range::Positive, "time constant τ in seconds"),
    ParamSpec {
        name: "aux",
        ty: ParamType::Amplifier,
        doc: "the integrator amplifier the network occupies",
    },
])
.inputs(1, 16)
.gains()
.states(1, Output::Signal)
.amplifier()
.uses(&[Unit::Summer, Unit::Integrator]);

pub fn lower(el: &Element, cx: &mut dyn LowerCx) {
    let tau = el.param("tau");
    let v = cx.state(0);
    cx.initial(v, 0.0);
    let u = cx.new_slot();
    let terms = weighted_inputs(el, cx, 1.0);
    cx.equation(u, Def::Linear(terms));
    let out = cx.out();
    cx.equation(
        out,
        Def::Linear(vec![Term::constant(u, -1.0), Term::constant(v, 1.0)]),
    );
    cx.derivative(
        v,
        vec![Term::constant(u, 1.0 / tau), Term::constant(v, -1.0 / tau)],
    );
    cx.monitor(out, el.id.clone());
    cx.monitor(v, el.aux[0].clone());
}
