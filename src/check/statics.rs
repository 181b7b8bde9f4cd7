//! The static check: the program evaluated once with every integrator at its initial
//! condition and every source at t = 0 — each amplifier's output (volts), each integrator's
//! input (its derivative, V/s), each recorder channel in its unit — and the `check` lines'
//! expected values compared with it.

use crate::code::Code;
use crate::compiler::{Compiled, Target};
use crate::diagnostic::Diagnostic;
use crate::elements::Signal;
use crate::span::Span;
use serde::Serialize;
use std::collections::HashMap;

#[derive(Clone, Debug, Serialize)]
/// The patch at rest: every value at IC and t = 0, piecewise elements in their starting modes.
pub struct Statics {
    /// Every amplifier (the internal ones of networks too), in panel order.
    pub amplifiers: Vec<AmplifierValue>,
    /// Every pot's setting and output.
    pub pots: Vec<PotValue>,
    /// Every recorder channel's value.
    pub channels: Vec<ChannelValue>,
    /// The `check` lines' expected values (channel peaks are lints, not values).
    pub expects: Vec<ExpectResult>,
    /// The output of each element (parallel to `graph.elements`), volts.
    #[serde(skip)]
    pub outputs: Vec<f64>,
}

#[derive(Clone, Debug, Serialize)]
/// One amplifier's output at IC and t = 0.
pub struct AmplifierValue {
    /// The amplifier's ID.
    pub id: String,
    /// Its label, if the patch gives one.
    pub label: Option<String>,
    /// Its output, in volts.
    pub volts: f64,
    /// An integrator's input: the rate of change of its output, V/s.
    pub rate: Option<f64>,
    /// The recorder channels that record this amplifier, in their units.
    pub recorded: Vec<Recorded>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Recorded {
    pub channel: String,
    pub value: f64,
    pub unit: String,
    /// For an integrator, its input in the channel's unit per second of problem time
    /// (scale × V/s ÷ the global time scale).
    pub rate: Option<f64>,
}

#[derive(Clone, Debug, Serialize)]
/// One pot at IC and t = 0.
pub struct PotValue {
    /// The pot's ID.
    pub id: String,
    /// Its setting (0..1).
    pub setting: f64,
    /// Its output, in volts.
    pub volts: f64,
}

#[derive(Clone, Debug, Serialize)]
/// One recorder channel at IC and t = 0.
pub struct ChannelValue {
    /// The channel's name.
    pub name: String,
    /// The element it records.
    pub source: String,
    /// The element's output, in volts.
    pub volts: f64,
    /// volts × scale, in `unit`.
    pub value: f64,
    /// The channel's unit.
    pub unit: String,
}

#[derive(Clone, Debug, Serialize)]
/// One `check` line's expected value against the static value.
pub struct ExpectResult {
    /// `A22` or `A06.rate`.
    pub key: String,
    /// `V` or `V/s`.
    pub unit: &'static str,
    /// The value the line expects.
    pub expected: f64,
    /// The static value.
    pub got: f64,
    /// The tolerance the line allows.
    pub tol: f64,
    /// Whether `got` is within `tol` of `expected`.
    pub ok: bool,
    #[serde(skip)]
    /// The `check` line, for a diagnostic.
    pub span: Span,
}

/// Sorting key of an ID on the panel: its letters, then its number (A01 … A60, C01, M01, Q01).
fn panel_order(id: &str) -> (String, u32, String) {
    let letters: String = id.chars().take_while(|c| !c.is_ascii_digit()).collect();
    let number = super::panel_number(id).unwrap_or(u32::MAX);
    (letters, number, id.to_string())
}

/// `-0` prints as `0`.
fn clean(x: f64) -> f64 {
    if x == 0.0 {
        0.0
    } else {
        x
    }
}

pub fn evaluate(c: &Compiled) -> Statics {
    let p = &c.program;
    let g = &c.graph;
    let mut slots = p.initial_slots();
    let mut deriv = vec![0.0; p.n_states];
    // Comparators, limiters and the like take the modes a run would start in.
    p.settle_modes(0.0, &mut slots, &mut deriv);
    p.eval(0.0, 0.0, &mut slots, &mut deriv);
    let outputs: Vec<f64> = c
        .outputs
        .iter()
        .map(|&s| clean(slots[s as usize]))
        .collect();
    let index: HashMap<&str, usize> = g
        .elements
        .iter()
        .enumerate()
        .map(|(i, e)| (e.id.as_str(), i))
        .collect();
    let mut recorded: HashMap<usize, Vec<Recorded>> = HashMap::new();
    let mut channels = Vec::with_capacity(g.channels.len());
    for ch in &g.channels {
        let volts = match ch.source {
            Signal::Element(i) => outputs[i],
            Signal::Reference(r) => f64::from(r) * g.machine.reference,
        };
        let value = clean(volts * ch.scale);
        if let Signal::Element(i) = ch.source {
            let slot = c.outputs[i] as usize;
            recorded.entry(i).or_default().push(Recorded {
                channel: ch.name.clone(),
                value,
                unit: ch.unit.clone(),
                rate: (slot < p.n_states).then(|| clean(deriv[slot] * ch.scale / c.timescale())),
            });
        }
        channels.push(ChannelValue {
            name: ch.name.clone(),
            source: g.signal_name(ch.source),
            volts,
            value,
            unit: ch.unit.clone(),
        });
    }
    let mut amplifiers: Vec<AmplifierValue> =
        c.amplifiers
            .iter()
            .zip(&p.monitors)
            .map(|(id, &slot)| {
                let element = index.get(id.as_str()).copied();
                let label = match element {
                    Some(i) => g.elements[i].label.clone(),
                    None => g.elements.iter().find(|e| e.aux.contains(id)).map(|e| {
                        format!("internal amplifier of {} {}", e.kind.spec().keyword, e.id)
                    }),
                };
                AmplifierValue {
                    id: id.clone(),
                    label,
                    volts: clean(slots[slot as usize]),
                    rate: ((slot as usize) < p.n_states).then(|| clean(deriv[slot as usize])),
                    recorded: element
                        .and_then(|i| recorded.remove(&i))
                        .unwrap_or_default(),
                }
            })
            .collect();
    amplifiers.sort_by_key(|a| panel_order(&a.id));
    let mut pots: Vec<PotValue> = c
        .pots
        .iter()
        .map(|pot| PotValue {
            id: pot.id.clone(),
            setting: p.params[pot.param],
            volts: index.get(pot.id.as_str()).map_or(0.0, |&i| outputs[i]),
        })
        .collect();
    pots.sort_by_key(|p| panel_order(&p.id));
    let expects = g
        .checks
        .iter()
        .filter_map(|e| {
            let (key, unit, got) = match e.target {
                Target::Output(i) => (g.elements[i].id.clone(), "V", outputs[i]),
                Target::Rate(i) => (
                    format!("{}.rate", g.elements[i].id),
                    "V/s",
                    clean(deriv[c.outputs[i] as usize]),
                ),
                Target::Peak(_) => return None,
            };
            Some(ExpectResult {
                key,
                unit,
                expected: e.value,
                got,
                tol: e.tol,
                ok: (got - e.value).abs() <= e.tol,
                span: e.span,
            })
        })
        .collect();
    Statics {
        amplifiers,
        pots,
        channels,
        expects,
        outputs,
    }
}

/// A `check-mismatch` error for every expected value the static check does not meet.
pub fn mismatches(s: &Statics) -> Vec<Diagnostic> {
    s.expects
        .iter()
        .filter(|e| !e.ok)
        .map(|e| {
            Diagnostic::error(
                Code::CheckMismatch,
                e.span,
                format!(
                    "static check: {} is {} {}, the check line expects {} {} (tolerance {})",
                    e.key, e.got, e.unit, e.expected, e.unit, e.tol
                ),
            )
            .with_hint(
                "recompute the hand value, or look for a wrong pot setting, gain or cord upstream",
            )
        })
        .collect()
}
