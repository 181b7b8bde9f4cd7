//! The text that says which setting a curve or run is: the one place legends are worded, so
//! every plot (and any later kind of setting) labels its curves the same way.

use crate::compiler::{Compiled, PotInfo};

/// The legend of a pot at `value`: `Q15 = 0.2310` (the dial's four digits), or, when the
/// patch gives the pot a meaning (`name=`, `factor=`: see [`meaning`]), the quantity it
/// stands for, `k_c = 23.1` (value × factor to five significant digits, trailing zeros
/// dropped).
pub fn label(id: &str, meaning: Option<(&str, f64)>, value: f64) -> String {
    match meaning {
        Some((name, factor)) => format!("{name} = {}", scaled(value, factor)),
        None => format!("{id} = {value:.4}"),
    }
}

/// The legend of a parameter at `value`: `K_M = 1600` (shortest exact form).
pub fn param_label(name: &str, value: f64) -> String {
    format!("{name} = {}", crate::number::g(value))
}

/// A pot's meaning as the patch declares it: its display name and factor.
pub fn meaning(pot: Option<&PotInfo>) -> Option<(&str, f64)> {
    pot.and_then(|p| Some((p.name.as_deref()?, p.factor)))
}

/// The legend of a pot in a patch: [`label`] with the pot's meaning looked up by its ID.
pub fn pot_label(compiled: &Compiled, id: &str, value: f64) -> String {
    label(id, meaning(compiled.pot(id)), value)
}

/// What an axis over the pot's settings is called: its name when it has one (`k_c`), else
/// its ID.
pub fn axis_name(compiled: &Compiled, id: &str) -> String {
    match compiled.pot(id).and_then(|p| p.name.as_deref()) {
        Some(name) => name.to_string(),
        None => id.to_string(),
    }
}

/// What a frequency response of channel `output` to channel `input` shows: its title and
/// the ratio the gain axis is of. A channel whose label ends in a symbol (`payload velocity
/// ẋ`) is called by it: `frequency response ẋ/ż: payload velocity over vehicle velocity`
/// and `ẋ/ż`; otherwise by its label or name.
pub fn response_title(compiled: &Compiled, input: &str, output: &str) -> (String, String) {
    let channel = |name: &str| {
        let label = compiled
            .graph
            .channels
            .iter()
            .find(|c| c.name == name)
            .and_then(|c| c.label.clone());
        match label.as_deref().and_then(|l| l.trim().rsplit_once(' ')) {
            Some((what, sym)) if sym.chars().count() <= 3 => {
                (sym.to_string(), Some(what.trim().to_string()))
            }
            _ => (name.to_string(), label),
        }
    };
    let ((o, o_what), (i, i_what)) = (channel(output), channel(input));
    let sep = if o.chars().count() <= 3 && i.chars().count() <= 3 {
        "/"
    } else {
        " / "
    };
    let ratio = format!("{o}{sep}{i}");
    let title = match (o_what, i_what) {
        (Some(a), Some(b)) => format!("frequency response {ratio}: {a} over {b}"),
        _ => format!("frequency response {ratio}"),
    };
    (title, ratio)
}

/// `value × factor` to five significant digits, trailing zeros dropped: `23.1` for 0.231 ×
/// 100, `2.31` for 0.00231 × 1000 (a dial's four decimals would round that to 2.3).
fn scaled(value: f64, factor: f64) -> String {
    let v = value * factor;
    if v == 0.0 || !v.is_finite() {
        return format!("{}", if v == 0.0 { 0.0 } else { v });
    }
    let decimals = (4 - v.abs().log10().floor() as i32).max(0) as usize;
    let text = format!("{v:.decimals$}");
    let text = if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    };
    if text == "-0" {
        "0".into()
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pot(name: Option<&str>, factor: f64) -> PotInfo {
        PotInfo {
            id: "Q15".into(),
            label: None,
            name: name.map(String::from),
            factor,
            param: 0,
            setting: 0.0,
            asked: None,
            span: crate::span::Span::new(0, 0),
        }
    }

    #[test]
    fn legends_name_the_quantity_when_the_patch_gives_one() {
        let of = |p: &PotInfo, v| label("Q15", meaning(Some(p)), v);
        assert_eq!(label("Q15", None, 0.231), "Q15 = 0.2310");
        assert_eq!(of(&pot(None, 100.0), 0.231), "Q15 = 0.2310");
        let kc = pot(Some("k_c"), 100.0);
        assert_eq!(of(&kc, 0.231), "k_c = 23.1");
        assert_eq!(of(&kc, 0.0231), "k_c = 2.31");
        assert_eq!(of(&kc, 0.0), "k_c = 0");
        assert_eq!(of(&kc, 0.5), "k_c = 50");
        assert_eq!(of(&pot(Some("g"), 1.0), 0.123456), "g = 0.12346");
        assert_eq!(of(&pot(Some("k_c"), 1000.0), 0.00231), "k_c = 2.31");
        assert_eq!(of(&kc, 1.3170985), "k_c = 131.71");
        assert_eq!(of(&pot(Some("g"), -2.0), 0.25), "g = -0.5");
        assert_eq!(of(&pot(Some("k_c"), 1000.0), 0.924), "k_c = 924");
    }
}
