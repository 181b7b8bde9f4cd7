//! Coefficient potentiometer: out = setting · u, setting 0.0000–1.0000. A pot never amplifies.

use super::*;

pub const SPEC: Spec = Spec::new(
    Kind::Pot,
    "pot",
    "coefficient potentiometer: out = setting · u",
    lower,
)
.id(IdForm::Pot)
.params(&[
    num(
        "setting",
        None,
        Range::Unit,
        "dial setting, 0.0000 to 1.0000 (four digits on the machine)",
    ),
    ParamSpec {
        name: "name",
        ty: ParamType::Name,
        doc: "what the setting stands for in legends (`k_c`); none: the pot's ID",
    },
    num(
        "factor",
        Some(1.0),
        Range::Any,
        "the named quantity per unit of setting (`k_c` = 100 · setting: 100)",
    ),
])
.positional("setting")
.uses(&[Unit::Pot]);

pub fn lower(_el: &Element, cx: &mut dyn LowerCx) {
    let out = cx.out();
    let term = Term::param(cx.input_slot(0), 1.0, cx.param());
    cx.equation(out, Def::Linear(vec![term]));
}
