//! Realising the weights at given factors: an input weight w from j into i becomes w·s_i/s_j,
//! made from the machine's input gains and pots of at most 1 — a new pot setting, a gain of 1
//! raised to 10, a weight split over several inputs, or a new pot on a free ID where a direct
//! cord needs one. What cannot be realised ties the two groups to one factor (the next pass).

use super::groups::{Constraint, Groups, Hold};
use super::sums;
use crate::compiler::Compiled;
use crate::elements::{Kind, Signal, Unit};
use std::collections::HashMap;

/// A pot the plan adds: from `from` into the junction of `into`.
#[derive(Clone, Debug)]
pub struct NewPot {
    /// Its ID (a free one of the machine).
    pub id: String,
    /// What it takes, as the patch spells it (an instance's output by the instance's name).
    pub from: String,
    /// Its setting.
    pub setting: f64,
    /// The element it feeds (its line is written after that one).
    pub into: usize,
    /// The weight ratio it realises.
    pub ratio: f64,
}

/// The weights at the plan's factors.
#[derive(Clone, Debug, Default)]
pub struct Realised {
    /// Each pot's new setting (every pot of the patch file, changed or not) and why, in the
    /// words of its line's mark (`×2`, `×0.4 of --pot 0.5000`, `×40, its gains 1 → 10`).
    pub settings: HashMap<usize, (f64, String)>,
    /// Consumers whose cords change: per input, its replacement text (`None`: as written;
    /// empty: removed).
    pub cords: HashMap<usize, Vec<Option<String>>>,
    /// New pots.
    pub added: Vec<NewPot>,
    /// Pot settings not exact at four digits, described.
    pub inexact: Vec<String>,
}

pub enum Outcome {
    Done(Realised),
    /// These two must share a factor (a `Signal::Reference`: the first is held at 1).
    Tie(usize, Signal),
    /// This summer without pots follows its input (a tie the plan may undo).
    Follow(usize, usize),
    /// A group's cap was lowered (a pot or a weight would pass its limit): plan again.
    Capped,
}

const TOL: f64 = 1e-12;

#[allow(clippy::too_many_arguments)]
pub fn realise(
    compiled: &Compiled,
    groups: &mut Groups,
    f: &[f64],
    peaks: &[f64],
    lo: f64,
    hi: f64,
    pots: &[(String, f64)],
    spelled: &HashMap<usize, Vec<String>>,
    unfollowing: &std::collections::HashSet<usize>,
) -> Outcome {
    let g = &compiled.graph;
    let machine = &g.machine;
    let n = g.elements.len();
    let factor = |s: Signal| match s {
        Signal::Element(j) => f[j],
        Signal::Reference(_) => 1.0,
    };
    let local = |i: usize| g.spans[i].file == 0;
    // A source as the consumer's line spells it (`L1` for an instance's output).
    let name = |i: usize, x: usize| {
        spelled
            .get(&i)
            .and_then(|v| v.get(x))
            .cloned()
            .unwrap_or_else(|| g.signal_name(g.elements[i].inputs[x].from))
    };
    let mut out = Realised::default();
    let setting: HashMap<&str, f64> = pots.iter().map(|(id, v)| (id.as_str(), *v)).collect();
    let mut extra = vec![0usize; n];
    let max_gain = machine.gains.iter().copied().fold(1.0, f64::max);

    // Pots: the new setting p·s_Q/s_j, with the gains it feeds raised or the weight split when
    // it exceeds 1.
    for (q, el) in g.elements.iter().enumerate() {
        if el.kind != Kind::Pot {
            continue;
        }
        let from = el.inputs[0].from;
        let r = f[q] / factor(from);
        let p = setting.get(el.id.as_str()).copied().unwrap_or(el.params[0]);
        let want = p * r;
        if !local(q) {
            if (r - 1.0).abs() > TOL {
                return Outcome::Tie(q, from);
            }
            continue;
        }
        // The mark: the factor, and the setting it applies to when that is not the patch's.
        let literal = el.params[0];
        let why = match ((p - literal).abs() > 1e-12, (r - 1.0).abs() > TOL) {
            (true, true) => format!(
                "×{} of --pot {}",
                super::rewrite::number(r),
                super::rewrite::setting(p)
            ),
            (true, false) => format!("set by --pot {}", super::rewrite::setting(p)),
            _ => format!("×{}", super::rewrite::number(r)),
        };
        if want <= 1.0 + TOL {
            out.settings.insert(q, (want.min(1.0), why));
            continue;
        }
        let feeds: Vec<(usize, usize, f64)> = g
            .elements
            .iter()
            .enumerate()
            .flat_map(|(k, c)| {
                c.inputs
                    .iter()
                    .enumerate()
                    .filter(|(_, w)| w.from == Signal::Element(q))
                    .map(move |(x, w)| (k, x, w.gain))
            })
            .collect();
        if feeds
            .iter()
            .any(|&(k, _, _)| !sums(g.elements[k].kind) || !local(k))
        {
            return Outcome::Tie(q, from);
        }
        let id = &el.id;
        // Raise every gain of 1 to the machine's largest when that brings the pot within 1.
        if feeds.iter().all(|&(_, _, gain)| gain == 1.0) && want / max_gain <= 1.0 + TOL {
            let note = format!("{why}, its gains 1 → {}", super::rewrite::number(max_gain));
            out.settings.insert(q, ((want / max_gain).min(1.0), note));
            for &(k, x, _) in &feeds {
                cords_of(&mut out, g, k)[x] = Some(cord(id, max_gain));
            }
            continue;
        }
        // Split: each cord from the pot repeated (twice at most), the pot at want/d.
        let d = (want - TOL).ceil() as usize;
        let fits = feeds.iter().all(|&(k, _, _)| {
            let per = feeds.iter().filter(|(kk, _, _)| *kk == k).count();
            g.elements[k].inputs.len() + extra[k] + per * (d - 1)
                <= g.elements[k].kind.spec().max_inputs
        });
        if !fits || d > 2 {
            // Rather than tie the two sides, hold the side the pot feeds low enough for the
            // pot to stay within 1 (at the gains it feeds): a cap lowers its factor.
            let room = if feeds.iter().all(|&(_, _, gain)| gain == 1.0) {
                max_gain
            } else {
                1.0
            };
            let cap = f[q] * room / want;
            if groups.is_free(q) && groups.cap(q, cap, format!("{id} would pass 1")) {
                return Outcome::Capped;
            }
            return Outcome::Tie(q, from);
        }
        out.settings
            .insert(q, (want / d as f64, format!("{why}, over {d} inputs each")));
        for &(k, x, gain) in &feeds {
            extra[k] += d - 1;
            cords_of(&mut out, g, k)[x] = Some(vec![cord(id, gain); d].join(", "));
        }
    }

    // Direct cords (not through a pot): the summed weight from each source, rescaled.
    let mut used: Vec<String> = g.elements.iter().map(|e| e.id.clone()).collect();
    let mut free_pots = machine
        .capacity(Unit::Pot)
        .unwrap_or(0)
        .saturating_sub(compiled.pots.len());
    for (i, el) in g.elements.iter().enumerate() {
        if !sums(el.kind) {
            continue;
        }
        let mut sources: Vec<Signal> = Vec::new();
        for w in &el.inputs {
            let is_pot = matches!(w.from, Signal::Element(j) if g.elements[j].kind == Kind::Pot);
            if !is_pot && !sources.contains(&w.from) {
                sources.push(w.from);
            }
        }
        for s in sources {
            let r = f[i] / factor(s);
            if (r - 1.0).abs() <= TOL {
                continue;
            }
            if !local(i) {
                return Outcome::Tie(i, s);
            }
            // A summer without pots only adds and changes sign: it follows its inputs' factor
            // where both sides are free (a pot on another factor would be new).
            let potless = el.kind == Kind::Summer
                && !unfollowing.contains(&i)
                && el.inputs.iter().all(
                    |w| !matches!(w.from, Signal::Element(j) if g.elements[j].kind == Kind::Pot),
                );
            if let (true, Signal::Element(j)) = (potless, s) {
                if groups.is_free(i) && groups.is_free(j) {
                    return Outcome::Follow(i, j);
                }
            }
            let idx: Vec<usize> = (0..el.inputs.len())
                .filter(|&x| el.inputs[x].from == s)
                .collect();
            let weight: f64 = idx.iter().map(|&x| el.inputs[x].gain).sum::<f64>() * r;
            let slots = el.kind.spec().max_inputs - (el.inputs.len() + extra[i] - idx.len());
            // Gains alone for at most two inputs (20 = 10 + 10); more is a pot's work.
            let text = match decompose(weight, &machine.gains, slots.min(2)) {
                Some(gains) => gains
                    .iter()
                    .map(|&gn| cord(&name(i, idx[0]), gn))
                    .collect::<Vec<_>>()
                    .join(", "),
                None => {
                    if harmless(groups, f, peaks, lo, hi, i, s) {
                        return Outcome::Tie(i, s);
                    }
                    let per_gain = if weight <= 1.0 + TOL { 1.0 } else { max_gain };
                    let count = inputs_for(weight, per_gain, slots);
                    if free_pots == 0 {
                        return Outcome::Tie(i, s);
                    }
                    // More than two inputs: rather hold the consumer lower, unless that would
                    // push it below 1 (or below its own factor, if that is under 1); then split
                    // over as many inputs as it has, or hold it just low enough for that.
                    if count > 2 || count > slots {
                        let own = own_factor(groups, peaks, lo, hi, i);
                        let floor = own.min(1.0) * (1.0 - 1e-12);
                        let from = name(i, idx[0]);
                        let two = f[i] * per_gain * 2.0 / weight;
                        let all = f[i] * per_gain * slots as f64 / weight;
                        let why = |most: f64| {
                            format!(
                                "the weight from {from} into {} would exceed {}",
                                el.id,
                                super::rewrite::number(most)
                            )
                        };
                        if groups.is_free(i) {
                            if super::groups::nice_at_most(two) >= floor {
                                if groups.cap(i, two, why(per_gain * 2.0)) {
                                    return Outcome::Capped;
                                }
                            } else if count > slots
                                && groups.cap(i, all, why(per_gain * slots as f64))
                            {
                                return Outcome::Capped;
                            }
                        }
                        if count > slots {
                            return Outcome::Tie(i, s);
                        }
                    }
                    // A pot at 1 is a cord: the gains alone, if the inputs are there.
                    if let Some(gains) = decompose(weight, &machine.gains, slots) {
                        if exact_one(weight, count, per_gain) {
                            let text = gains
                                .iter()
                                .map(|&gn| cord(&name(i, idx[0]), gn))
                                .collect::<Vec<_>>();
                            let c = cords_of(&mut out, g, i);
                            for (k, &x) in idx.iter().enumerate() {
                                c[x] = Some(if k == 0 {
                                    text.join(", ")
                                } else {
                                    String::new()
                                });
                            }
                            extra[i] += text.len().saturating_sub(idx.len());
                            continue;
                        }
                    }
                    free_pots -= 1;
                    let id = free_id(&mut used, machine.capacity(Unit::Pot).unwrap_or(0));
                    out.added.push(NewPot {
                        id: id.clone(),
                        from: name(i, idx[0]),
                        setting: weight / (per_gain * count as f64),
                        into: i,
                        ratio: r,
                    });
                    vec![cord(&id, per_gain); count].join(", ")
                }
            };
            let c = cords_of(&mut out, g, i);
            for (k, &x) in idx.iter().enumerate() {
                c[x] = Some(if k == 0 { text.clone() } else { String::new() });
            }
            extra[i] += text.split(", ").count().saturating_sub(idx.len());
        }
    }
    for (&q, &(p, _)) in &out.settings {
        if !exact(p) {
            out.inexact
                .push(format!("{} = {}", g.elements[q].id, crate::number::g(p)));
        }
    }
    for a in &out.added {
        if !exact(a.setting) {
            out.inexact
                .push(format!("{} = {}", a.id, crate::number::g(a.setting)));
        }
    }
    out.inexact.sort();
    Outcome::Done(out)
}

/// How many inputs of gain `gain` a new pot feeds to make `weight`: the fewest that keep the
/// pot within 1, or up to two more when that makes its setting exact at four digits.
fn inputs_for(weight: f64, gain: f64, slots: usize) -> usize {
    let least = ((weight / gain) - TOL).ceil().max(1.0) as usize;
    (least..=least + 2)
        .filter(|&c| c <= slots)
        .find(|&c| exact(weight / (gain * c as f64)))
        .unwrap_or(least)
}

/// Whether a new pot for `weight` over `count` inputs of `gain` would sit at exactly 1.
fn exact_one(weight: f64, count: usize, gain: f64) -> bool {
    (weight / (gain * count as f64) - 1.0).abs() <= 1e-12
}

/// Four-digit pots: whether `p` is a setting the dial holds exactly.
fn exact(p: f64) -> bool {
    ((p * 1e4).round() - p * 1e4).abs() < 1e-6
}

fn cords_of<'a>(
    out: &'a mut Realised,
    g: &crate::compiler::Graph,
    k: usize,
) -> &'a mut Vec<Option<String>> {
    out.cords
        .entry(k)
        .or_insert_with(|| vec![None; g.elements[k].inputs.len()])
}

/// `A19*10`, or `A19` for a gain of 1.
pub fn cord(source: &str, gain: f64) -> String {
    if gain == 1.0 {
        source.to_string()
    } else {
        format!("{source}*{}", crate::number::g(gain))
    }
}

/// `w` as a sum of the machine's gains in at most `slots` inputs (largest gains first).
fn decompose(w: f64, gains: &[f64], slots: usize) -> Option<Vec<f64>> {
    let mut sorted: Vec<f64> = gains.to_vec();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let mut left = w;
    let mut out = Vec::new();
    for g in sorted {
        let k = (left / g + 1e-9).floor();
        for _ in 0..k as usize {
            out.push(g);
        }
        left -= k * g;
    }
    (left.abs() <= 1e-9 * w.max(1.0) && !out.is_empty() && out.len() <= slots).then_some(out)
}

/// Whether tying the groups of `i` and `s` moves no amplifier farther from the band: then a
/// tie is better than a new pot.
fn harmless(
    groups: &mut Groups,
    f: &[f64],
    peaks: &[f64],
    lo: f64,
    hi: f64,
    i: usize,
    s: Signal,
) -> bool {
    let Signal::Element(j) = s else { return false };
    let (a, b) = (groups.find(i), groups.find(j));
    let members: Vec<usize> = (0..f.len())
        .filter(|&m| {
            let r = groups.find(m);
            r == a || r == b
        })
        .collect();
    let merged = match (groups.is_free(a), groups.is_free(b)) {
        (true, true) => {
            let max = members.iter().map(|&m| peaks[m]).fold(0.0, f64::max);
            let own = super::groups::nice_factor(max, lo, hi);
            let cap = groups.caps[a].min(groups.caps[b]);
            if own > cap {
                super::groups::nice_at_most(cap)
            } else {
                own
            }
        }
        (false, true) => f[a],
        (true, false) => f[b],
        (false, false) => return false,
    };
    // How far a peak is from the band, as a ratio (1 inside it).
    let off = |v: f64| {
        if v < lo {
            lo / v
        } else if v > hi {
            v / hi
        } else {
            1.0
        }
    };
    members
        .iter()
        .filter(|&&m| peaks[m] > 0.0)
        .all(|&m| off(peaks[m] * merged) <= off(peaks[m] * f[m]) * (1.0 + 1e-12))
}

/// The factor `i`'s group would take by its own peaks alone.
fn own_factor(groups: &mut Groups, peaks: &[f64], lo: f64, hi: f64, i: usize) -> f64 {
    let root = groups.find(i);
    let max = (0..peaks.len())
        .filter(|&m| groups.find(m) == root)
        .map(|m| peaks[m])
        .fold(0.0, f64::max);
    super::groups::nice_factor(max, lo, hi)
}

/// The first free `Q` number of the machine's pots.
fn free_id(used: &mut Vec<String>, capacity: usize) -> String {
    for k in 1..=capacity.max(1) * 2 {
        let id = format!("Q{k:02}");
        let taken = used.iter().any(|u| {
            (u.starts_with('Q') || u.starts_with('P')) && u[1..].parse::<usize>().ok() == Some(k)
        });
        if !taken {
            used.push(id.clone());
            return id;
        }
    }
    unreachable!("a machine with a free pot has a free pot number")
}

/// Used by `tie`'s callers: a reference tie holds `a` at 1.
pub fn hold(groups: &mut Groups, a: usize) {
    groups.constrain(a, Constraint::Fixed(a, Hold::Reference));
}
