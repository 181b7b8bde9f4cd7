//! Coefficient potentiometer: out = setting · u, setting 0.0000–1.0000. A pot never amplifies.

use super::*;

pub const SPEC: Spec = Spec::new(
    Kind::Pot,
    "pot",
    "coefficient potentiometer: out = setting · u",
    lower,
)
.id(IdForm::Pot)
.params(&[num(
    "setting",
    None,
    Range::Unit,
    "dial setting, 0.0000 to 1.0000 (four digits on the machine)",
)])
.positional("setting")
.uses(&[Unit::Pot]);

pub fn lower(_el: &Element, cx: &mut dyn LowerCx) {
    let out = cx.out();
    let term = Term::param(cx.input_slot(0), 1.0, cx.param());
    cx.equation(out, Def::Linear(vec![term]));
}
