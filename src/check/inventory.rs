//! The machine inventory: the units a patch occupies (each element's `Spec::uses`, so a
//! `lead` is a summer and an integrator) against the machine's capacity and amplifier pool,
//! and the panel numbers in use.

use crate::code::Code;
use crate::compiler::Compiled;
use crate::diagnostic::Diagnostic;
use crate::elements::{IdForm, Unit};
use crate::machine::{is_amplifier_unit, unit_key, unit_name, Machine, UNITS};
use serde::Serialize;

#[derive(Clone, Debug, Serialize)]
/// The machine's units the patch occupies, against its capacity.
pub struct Inventory {
    /// Each unit the patch uses or the machine lists, in the order of `machine::UNITS`.
    pub units: Vec<UnitUse>,
    /// Integrators, summers and inverters against a shared amplifier pool.
    pub pool: Option<PoolUse>,
    /// Amplifier numbers in use (elements and the amplifiers networks occupy), panel order.
    pub amplifiers: Vec<String>,
    /// Pot numbers in use, panel order.
    pub pots: Vec<String>,
}

#[derive(Clone, Debug, Serialize)]
/// How many of one kind of unit the patch uses.
pub struct UnitUse {
    /// The profile file's key: `integrators`, `function_generators`, …
    pub unit: &'static str,
    /// How many the patch uses.
    pub used: usize,
    /// What the machine has: `None` when only the amplifier pool limits it.
    pub capacity: Option<usize>,
    /// Whether it uses more than the machine has.
    pub over: bool,
    #[serde(skip)]
    kind: Unit,
}

#[derive(Clone, Debug, Serialize)]
/// The integrators, summers and inverters against the machine's shared amplifier pool.
pub struct PoolUse {
    /// Amplifiers the patch uses from the pool.
    pub used: usize,
    /// The pool's size.
    pub capacity: usize,
    /// Whether the patch needs more than the pool has.
    pub over: bool,
}

/// How many of `u` the machine offers: its count, the pool (`None`) or none at all (0).
fn limit(m: &Machine, u: Unit) -> Option<usize> {
    match m.capacity(u) {
        Some(n) => Some(n),
        None if is_amplifier_unit(u) && m.amplifier_pool.is_some() => None,
        None => Some(0),
    }
}

pub fn count(c: &Compiled) -> Inventory {
    let g = &c.graph;
    let m = &g.machine;
    let mut used = [0usize; UNITS.len()];
    for el in &g.elements {
        for u in el.kind.spec().uses {
            used[UNITS
                .iter()
                .position(|x| x == u)
                .expect("every unit is listed")] += 1;
        }
    }
    let units = UNITS
        .iter()
        .zip(used)
        .filter(|(u, n)| *n > 0 || m.capacity(**u).is_some())
        .map(|(&u, n)| {
            let capacity = limit(m, u);
            UnitUse {
                unit: unit_key(u),
                used: n,
                capacity,
                over: capacity.is_some_and(|cap| n > cap),
                kind: u,
            }
        })
        .collect();
    let pool = m.amplifier_pool.map(|capacity| {
        let used: usize = UNITS
            .iter()
            .zip(used)
            .filter(|(u, _)| is_amplifier_unit(**u))
            .map(|(_, n)| n)
            .sum();
        PoolUse {
            used,
            capacity,
            over: used > capacity,
        }
    });
    let mut amplifiers = Vec::new();
    let mut pots = Vec::new();
    for el in &g.elements {
        match el.kind.spec().id {
            IdForm::Amplifier => amplifiers.push(el.id.clone()),
            IdForm::Pot => pots.push(el.id.clone()),
            IdForm::Free => {}
        }
        amplifiers.extend(el.aux.iter().cloned());
    }
    super::panel_order(&mut amplifiers);
    super::panel_order(&mut pots);
    Inventory {
        units,
        pool,
        amplifiers,
        pots,
    }
}

/// An `over-capacity` error for each unit (and the pool) the patch needs more of than the
/// machine has, located at the first element past the machine's count.
pub fn over_capacity(c: &Compiled, inv: &Inventory) -> Vec<Diagnostic> {
    let g = &c.graph;
    let m = &g.machine;
    // The span of the n-th (1-based) element occupying a unit that `counts`.
    let nth = |n: usize, counts: &dyn Fn(Unit) -> bool| {
        let mut seen = 0;
        for (el, span) in g.elements.iter().zip(&g.spans) {
            seen += el.kind.spec().uses.iter().filter(|u| counts(**u)).count();
            if seen >= n {
                return *span;
            }
        }
        g.spans.last().copied().unwrap_or_default()
    };
    let mut out = Vec::new();
    for u in inv.units.iter().filter(|u| u.over) {
        let cap = u.capacity.unwrap_or(0);
        let has = if cap == 0 {
            "none".to_string()
        } else {
            cap.to_string()
        };
        out.push(
            Diagnostic::error(
                Code::OverCapacity,
                nth(cap + 1, &|x| x == u.kind),
                format!(
                    "this patch needs {}; {} has {has}",
                    unit_name(u.kind, u.used),
                    m.name
                ),
            )
            .with_hint(format!(
                "this is the first {} past the machine's count; run it on a larger machine profile or patch fewer",
                unit_name(u.kind, 1).trim_start_matches("1 ")
            )),
        );
    }
    if let Some(p) = inv.pool.as_ref().filter(|p| p.over) {
        out.push(
            Diagnostic::error(
                Code::OverCapacity,
                nth(p.capacity + 1, &is_amplifier_unit),
                format!(
                    "this patch needs {} amplifiers (integrators, summers and inverters); {} has {}",
                    p.used, m.name, p.capacity
                ),
            )
            .with_hint("this is the first amplifier past the machine's pool"),
        );
    }
    out
}
