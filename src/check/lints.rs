//! Lints: located warnings (and errors) about patches that compile but are probably not what
//! their author meant. Each has a stable code; docs/check.md defines each one precisely.

use super::statics::Statics;
use crate::code::Code;
use crate::compiler::{describe_path, Compiled, Target};
use crate::diagnostic::Diagnostic;
use crate::elements::{Kind, Signal};
use std::collections::HashMap;

pub fn lints(c: &Compiled, s: &Statics) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    let setting = settings(c);
    let used = consumers(c);
    unused(c, &used, &mut out);
    dead(c, &setting, &used, &mut out);
    pot_one(c, &setting, &used, &mut out);
    loops(c, &mut out);
    ranges(c, s, &mut out);
    out
}

/// The setting of each pot element (by element index), as the program will run it.
fn settings(c: &Compiled) -> HashMap<usize, f64> {
    let index: HashMap<&str, usize> = c
        .graph
        .elements
        .iter()
        .enumerate()
        .map(|(i, e)| (e.id.as_str(), i))
        .collect();
    c.pots
        .iter()
        .filter_map(|p| Some((*index.get(p.id.as_str())?, c.program.params[p.param])))
        .collect()
}

/// For each element, the elements whose inputs it feeds; `true` in the second vector when a
/// recorder channel records it.
struct Used {
    feeds: Vec<Vec<usize>>,
    recorded: Vec<bool>,
}

fn consumers(c: &Compiled) -> Used {
    let n = c.graph.elements.len();
    let mut feeds = vec![Vec::new(); n];
    let mut recorded = vec![false; n];
    for (j, el) in c.graph.elements.iter().enumerate() {
        // A comparator named by `control=` drives the element as surely as a patch cord.
        let sources = el.inputs.iter().filter_map(|w| match w.from {
            Signal::Element(i) => Some(i),
            Signal::Reference(_) => None,
        });
        for i in sources.chain(el.data.control) {
            if !feeds[i].contains(&j) {
                feeds[i].push(j);
            }
        }
    }
    for ch in &c.graph.channels {
        if let Signal::Element(i) = ch.source {
            recorded[i] = true;
        }
    }
    Used { feeds, recorded }
}

impl Used {
    /// Whether another element or a channel takes `i`'s output (feeding only itself is unused).
    fn is_used(&self, i: usize) -> bool {
        self.feeds[i].iter().any(|&j| j != i) || self.recorded[i]
    }
}

/// `unused`: an element whose output is patched into no input and recorded by no channel.
fn unused(c: &Compiled, used: &Used, out: &mut Vec<Diagnostic>) {
    for (i, el) in c.graph.elements.iter().enumerate() {
        if !used.is_used(i) {
            out.push(
                Diagnostic::warning(
                    Code::Unused,
                    c.graph.spans[i],
                    format!(
                        "{} {} is unused: its output goes into no input and no recorder channel",
                        el.kind.spec().keyword,
                        el.id
                    ),
                )
                .with_hint("patch its output into an input or record it, or remove the line"),
            );
        }
    }
}

/// Why a signal is identically 0 V: pots at 0 it comes through (pots only), or `None` when
/// its deadness comes from a dead amplifier upstream (that amplifier is the one reported).
type Cause = Option<Vec<usize>>;

/// `dead-input`: an amplifier every input of which is identically 0 V because of pots set to
/// 0 (directly, or through pots). `pot-zero`: a pot at 0 whose output is used but which is
/// not the cause of a `dead-input` (it silences one path of several).
fn dead(c: &Compiled, setting: &HashMap<usize, f64>, used: &Used, out: &mut Vec<Diagnostic>) {
    let g = &c.graph;
    let n = g.elements.len();
    // dead[i]: element i's output is 0 V whatever the states and sources do. Found by a
    // worklist: an element is re-examined when one of its inputs becomes dead.
    let mut dead: Vec<Option<Cause>> = vec![None; n];
    let examine = |i: usize, dead: &Vec<Option<Cause>>| -> Option<Cause> {
        let el = &g.elements[i];
        let input_dead = |k: usize| match el.inputs[k].from {
            Signal::Element(j) => dead[j].is_some(),
            Signal::Reference(_) => false,
        };
        let all_dead = !el.inputs.is_empty() && (0..el.inputs.len()).all(input_dead);
        match el.kind {
            Kind::Pot if setting.get(&i) == Some(&0.0) => Some(Some(vec![i])),
            Kind::Pot if all_dead => match el.inputs[0].from {
                Signal::Element(j) if g.elements[j].kind == Kind::Pot => dead[j].clone(),
                _ => Some(None),
            },
            Kind::Summer | Kind::Inverter | Kind::Lead if all_dead => Some(None),
            Kind::Integrator if all_dead && el.param("ic") == 0.0 => Some(None),
            _ => None,
        }
    };
    let mut work: Vec<usize> = (0..n).collect();
    while let Some(i) = work.pop() {
        if dead[i].is_some() {
            continue;
        }
        if let Some(cause) = examine(i, &dead) {
            dead[i] = Some(cause);
            work.extend(used.feeds[i].iter().copied());
        }
    }
    let mut blamed = vec![false; n];
    for (i, el) in g.elements.iter().enumerate() {
        if !el.kind.spec().amplifier || el.inputs.is_empty() {
            continue;
        }
        let mut pots = Vec::new();
        let rooted = el.inputs.iter().all(|w| match w.from {
            Signal::Element(j) => match &dead[j] {
                Some(Some(p)) => {
                    pots.extend(p.iter().copied());
                    true
                }
                _ => false,
            },
            Signal::Reference(_) => false,
        });
        if !rooted {
            continue;
        }
        pots.sort_unstable();
        pots.dedup();
        let names: Vec<&str> = pots.iter().map(|&p| g.elements[p].id.as_str()).collect();
        let mut d = Diagnostic::warning(
            Code::DeadInput,
            g.spans[i],
            format!(
                "every input of {} {} is always 0 V: {} set to 0.0000",
                el.kind.spec().keyword,
                el.id,
                match names.as_slice() {
                    [one] => format!("pot {one} is"),
                    _ => format!("pots {} are", names.join(", ")),
                }
            ),
        )
        .with_hint(
            "set the pot; if this part of the patch is meant to be off, this warning says so",
        );
        for &p in &pots {
            blamed[p] = true;
            d = d.with_label(g.spans[p], "set to 0 here");
        }
        out.push(d);
    }
    for (i, el) in g.elements.iter().enumerate() {
        if el.kind == Kind::Pot && setting.get(&i) == Some(&0.0) && !blamed[i] && used.is_used(i) {
            out.push(
                Diagnostic::warning(
                    Code::PotZero,
                    g.spans[i],
                    format!(
                        "pot {} is set to 0.0000: the path from {} through it is dead",
                        el.id,
                        el.inputs
                            .first()
                            .map_or("its input".to_string(), |w| g.signal_name(w.from))
                    ),
                )
                .with_hint("set the pot, or remove the cord if the path is meant to be off"),
            );
        }
    }
}

/// `pot-one`: a pot at 1.0000 passes its input unchanged — a cord would do.
fn pot_one(c: &Compiled, setting: &HashMap<usize, f64>, used: &Used, out: &mut Vec<Diagnostic>) {
    let g = &c.graph;
    for (i, el) in g.elements.iter().enumerate() {
        if el.kind == Kind::Pot && setting.get(&i) == Some(&1.0) && used.is_used(i) {
            let from = el
                .inputs
                .first()
                .map_or("its input".to_string(), |w| g.signal_name(w.from));
            out.push(
                Diagnostic::warning(
                    Code::PotOne,
                    g.spans[i],
                    format!("pot {} is set to 1.0000: it passes {from} unchanged", el.id),
                )
                .with_hint(format!(
                    "patch {from} straight into the inputs {} feeds and free the pot, unless it is there to be adjusted",
                    el.id
                )),
            );
        }
    }
}

/// `algebraic-loop`: each loop of summers, inverters and pots with no integrator in it.
fn loops(c: &Compiled, out: &mut Vec<Diagnostic>) {
    let g = &c.graph;
    for l in &c.loops {
        let first = g
            .elements
            .iter()
            .position(|e| e.id == l.path[0])
            .unwrap_or(0);
        out.push(
            Diagnostic::warning(
                Code::AlgebraicLoop,
                g.spans[first],
                format!("algebraic loop with no integrator in it: {}", describe_path(&l.path)),
            )
            .with_hint("analog solves it exactly; on the machine such a loop depends on the amplifiers' own speed and can oscillate or latch up — break it with an integrator if you can"),
        );
    }
}

/// `scale-range`: a channel's stated peak (`check CH.peak=P`) that its scale puts beyond the
/// reference; `static-overload`: an amplifier already beyond the overload level at the
/// static check; `ic-at-reference`: an initial condition at the reference.
fn ranges(c: &Compiled, s: &Statics, out: &mut Vec<Diagnostic>) {
    let g = &c.graph;
    let m = &g.machine;
    for e in &g.checks {
        let Target::Peak(k) = e.target else { continue };
        let ch = &g.channels[k];
        let volts = (e.value / ch.scale).abs();
        if volts > m.reference {
            out.push(
                Diagnostic::error(
                    Code::ScaleRange,
                    e.span,
                    format!(
                        "channel {}: a peak of {} {} is {:.4} V at scale {} {}/V, beyond the ±{} V reference",
                        ch.name, e.value, ch.unit, volts, ch.scale, ch.unit, m.reference
                    ),
                )
                .with_hint(format!(
                    "rescale the signal so that |scale| is at least {:.6} {}/V (and the patch's gains with it)",
                    e.value.abs() / m.reference,
                    ch.unit
                ))
                .with_label(ch.span, "the channel's scale"),
            );
        }
    }
    let index: HashMap<&str, usize> = g
        .elements
        .iter()
        .enumerate()
        .map(|(i, e)| (e.id.as_str(), i))
        .collect();
    for a in &s.amplifiers {
        if a.volts.abs() > m.overload {
            let owner = index
                .get(a.id.as_str())
                .copied()
                .or_else(|| g.elements.iter().position(|e| e.aux.contains(&a.id)));
            let span = owner.map_or_else(Default::default, |i| g.spans[i]);
            out.push(
                Diagnostic::error(
                    Code::StaticOverload,
                    span,
                    format!(
                        "amplifier {} is at {} V at the static check, beyond the ±{} V overload level",
                        a.id, a.volts, m.overload
                    ),
                )
                .with_hint("the machine would light its overload lamp before computing; scale the signals into it down"),
            );
        }
    }
    for (i, el) in g.elements.iter().enumerate() {
        let Some(k) = el.kind.spec().params.iter().position(|p| p.name == "ic") else {
            continue;
        };
        let ic = el.params[k];
        if ic.abs() >= m.reference {
            out.push(
                Diagnostic::warning(
                    Code::IcAtReference,
                    g.spans[i],
                    format!(
                        "{} {} starts at {} V, the edge of its range: any motion outward overloads it",
                        el.kind.spec().keyword,
                        el.id,
                        ic
                    ),
                )
                .with_hint("scale the variable so that its initial value leaves headroom below the reference"),
            );
        }
    }
}
