//! The scaling assistant behind `analog scale`: from one warn-mode run, amplitude scale
//! factors that put every amplifier's peak in a target band, the patch rewritten consistently
//! (weights, ICs, source levels, limits, record scales, `check` values) so that every recorded
//! channel in physical units is unchanged, and the integrators' rates against the machine's
//! limits (a suggested time scale). docs/scaling.md describes the rules.
//!
//! A factor s means new volts = s × old volts. An input weight w from j into i becomes
//! w·s_i/s_j. Only the patch file's own text is rewritten, each value by its source span.

mod groups;
mod measure;
mod realise;
mod rewrite;
mod time;

pub use groups::Hold;
pub use measure::{measure, Measured};
pub use time::{RateRow, TimeAdvice};

use crate::code::Code;
use crate::compiler::Compiled;
use crate::diagnostic::Diagnostic;
use crate::elements::{Kind, Signal};
use crate::error::Error;
use groups::{Constraint, Groups};

/// The target band of the peaks, as fractions of the machine's reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Band {
    /// Lowest wanted peak / reference.
    pub lo: f64,
    /// Highest wanted peak / reference.
    pub hi: f64,
}

impl Default for Band {
    fn default() -> Band {
        Band { lo: 0.3, hi: 0.9 }
    }
}

/// One amplifier of the table: its peak now, its factor, its peak after.
#[derive(Clone, Debug, PartialEq)]
pub struct AmpRow {
    /// The amplifier's ID (a lead network's `aux` integrator has its own row).
    pub id: String,
    /// Peak |V| in the run.
    pub peak: f64,
    /// Its scale factor.
    pub factor: f64,
    /// What holds the factor where it is, when not its own band: the element that decides it.
    pub held_by: Option<String>,
}

impl AmpRow {
    /// The peak the rescaled patch reaches.
    pub fn after(&self) -> f64 {
        self.peak * self.factor
    }
}

/// The finished plan.
#[derive(Clone, Debug)]
pub struct Plan {
    /// One row per monitored amplifier, in `Compiled::amplifiers` order.
    pub amps: Vec<AmpRow>,
    /// The scale factor of each element's output (parallel to the graph's elements).
    pub factors: Vec<f64>,
    /// What changed, one line each (`A18: inputs A19*10, A14*10 → …`).
    pub changes: Vec<String>,
    /// Elements the plan adds (new pots), by ID.
    pub added: Vec<String>,
    /// Pot settings the machine cannot set exactly at four digits.
    pub inexact: Vec<String>,
    /// The rescaled patch text (the input text where nothing changed).
    pub text: String,
    /// The integrators' rates against the machine's limits.
    pub rates: Vec<RateRow>,
    /// A time scale to use, if the rates call for one.
    pub timescale: Option<TimeAdvice>,
}

/// Plans the rescaling of `compiled` (whose patch file's text is `text`) from the run `m`.
/// A constraint the plan cannot honour is an `Error::Patch` with a located `unscalable`
/// diagnostic naming the element.
pub fn plan(compiled: &Compiled, text: &str, m: &Measured, band: Band) -> Result<Plan, Error> {
    let g = &compiled.graph;
    let r = g.machine.reference;
    let (lo, hi) = (band.lo * r, band.hi * r);
    let peaks = node_peaks(compiled, m);
    // A setting the rescaled patch cannot carry: a pot of another file set from outside.
    for (i, el) in g.elements.iter().enumerate() {
        let given = m.pots.iter().find(|(id, _)| *id == el.id).map(|p| p.1);
        if el.kind == Kind::Pot && g.spans[i].file != 0 && given.is_some_and(|v| v != el.params[0])
        {
            return Err(refuse(
                compiled,
                unscalable(
                    compiled,
                    i,
                    format!("{} is set from the command line, but it is declared in another file (an included file or a subcircuit instance), whose text `scale` does not rewrite", el.id),
                    "set it in its own file, or give it as a parameter of the instance",
                ),
            ));
        }
    }
    let spelled = rewrite::spellings(compiled, text);
    // Summers without pots that must not follow their inputs (they did, and that held them
    // where they overload): their gains take up the factor instead.
    let mut unfollowing = std::collections::HashSet::new();
    let (mut groups, factors, realised) = 'attempt: loop {
        let mut groups = tie(compiled);
        let mut followed: Vec<usize> = Vec::new();
        // Each pass either realises every weight or ties two groups, lowers a cap (both end:
        // a tie removes a group, caps only fall through nice factors), or gives up a summer's
        // following (at most once each).
        let mut passes = 0;
        loop {
            passes += 1;
            if passes > 20 * g.elements.len() + 100 {
                return Err(refuse(
                    compiled,
                    unscalable(
                        compiled,
                        0,
                        "the scale factors do not settle".into(),
                        "scale this patch by hand (docs/scaling.md)",
                    ),
                ));
            }
            let f = match factors(compiled, &mut groups, &peaks, lo, hi, &followed) {
                Ok(f) => f,
                Err(Fail::Unfollow(summer)) => {
                    unfollowing.insert(summer);
                    continue 'attempt;
                }
                Err(Fail::Refuse(d)) => return Err(refuse(compiled, *d)),
            };
            let outcome = realise::realise(
                compiled,
                &mut groups,
                &f,
                &peaks,
                lo,
                hi,
                &m.pots,
                &spelled,
                &unfollowing,
            );
            match outcome {
                realise::Outcome::Done(x) => break 'attempt (groups, f, x),
                realise::Outcome::Tie(a, Signal::Element(b)) => {
                    groups.union(a, b);
                }
                realise::Outcome::Follow(a, b) => {
                    groups.union(a, b);
                    followed.push(a);
                }
                realise::Outcome::Tie(a, Signal::Reference(_)) => realise::hold(&mut groups, a),
                // A cap was lowered in `groups`: plan again.
                realise::Outcome::Capped => {}
            }
        }
    };
    let mut amps = Vec::new();
    for (k, id) in compiled.amplifiers.iter().enumerate() {
        let e = owner(compiled, id);
        let f = e.map_or(1.0, |e| factors[e]);
        let held_by = e.and_then(|e| {
            let root = groups.find(e);
            let constrained = groups.constraints[root].first().map(|c| match *c {
                Constraint::Fixed(i, h) => format!("{}, {}", g.elements[i].id, hold_short(h)),
                Constraint::Derived(i) => format!("{}, from its inputs", g.elements[i].id),
            });
            constrained.or_else(|| {
                // Below its own nice factor only because a pot it feeds through would pass 1.
                let by = groups.capped_by[root].clone()?;
                let max = (0..peaks.len())
                    .filter(|&m| groups.find(m) == root)
                    .map(|m| peaks[m])
                    .fold(0.0, f64::max);
                (f < groups::nice_factor(max, lo, hi)).then_some(by)
            })
        });
        amps.push(AmpRow {
            id: id.clone(),
            peak: m.peaks.get(k).copied().unwrap_or(0.0),
            factor: f,
            held_by,
        });
    }
    let out =
        rewrite::rewrite(compiled, text, &factors, &realised).map_err(|d| refuse(compiled, d))?;
    let (rates, timescale) = time::advise(compiled, m);
    Ok(Plan {
        amps,
        factors,
        changes: out.changes,
        added: realised.added.iter().map(|p| p.id.clone()).collect(),
        inexact: realised.inexact.clone(),
        text: out.text,
        rates,
        timescale,
    })
}

fn refuse(compiled: &Compiled, d: Diagnostic) -> Error {
    let mut diagnostics = vec![d];
    // Inside a subcircuit instance: labelled with the instance line, as the compiler does.
    crate::compiler::expand::locate(&compiled.files, &mut diagnostics);
    Error::Patch {
        file: compiled.files.name(0).to_string(),
        diagnostics,
        files: Box::new(compiled.files.clone()),
    }
}

/// The element an amplifier monitor belongs to: its own ID, or a lead network's `aux`.
fn owner(compiled: &Compiled, id: &str) -> Option<usize> {
    let els = &compiled.graph.elements;
    els.iter()
        .position(|e| e.id == id)
        .or_else(|| els.iter().position(|e| e.aux.iter().any(|a| a == id)))
}

/// Each element's peak |V|: its amplifiers' (a lead has two), a source's level.
fn node_peaks(compiled: &Compiled, m: &Measured) -> Vec<f64> {
    let g = &compiled.graph;
    let mut p = vec![0.0f64; g.elements.len()];
    for (k, id) in compiled.amplifiers.iter().enumerate() {
        if let Some(e) = owner(compiled, id) {
            p[e] = p[e].max(m.peaks.get(k).copied().unwrap_or(0.0));
        }
    }
    for (i, el) in g.elements.iter().enumerate() {
        p[i] = p[i].max(match el.kind {
            Kind::Step => el.param("level").abs(),
            Kind::Sine => el.param("amplitude").abs(),
            Kind::Ramp => (el.param("slope") * (m.time - el.param("time")).max(0.0)).abs(),
            _ => 0.0,
        });
    }
    p
}

/// The largest |difference| between the channels of two runs on one time grid, as a fraction
/// of each channel's peak (the worst channel); `None` when the grids or channels differ.
pub fn deviation(a: &crate::trace::Trace, b: &crate::trace::Trace) -> Option<f64> {
    if a.time != b.time || a.channels.len() != b.channels.len() {
        return None;
    }
    let mut worst = 0.0f64;
    for (k, meta) in a.channels.iter().enumerate() {
        let x = &a.columns[k];
        let y = b.column(&meta.name)?;
        let peak = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let d = x
            .iter()
            .zip(y)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        if d > 0.0 {
            worst = worst.max(if peak > 0.0 { d / peak } else { f64::INFINITY });
        }
    }
    Some(worst)
}

/// Whether a kind sums weighted inputs at a junction whose scale is its own output's.
pub(crate) fn sums(kind: Kind) -> bool {
    kind.spec().input_gains
}

/// The ties that hold whatever the peaks: pass-through elements, pots and what they feed,
/// fixed and derived elements.
fn tie(compiled: &Compiled) -> Groups {
    let g = &compiled.graph;
    let n = g.elements.len();
    let mut groups = Groups::new(n);
    let mut used_as_signal = vec![false; n];
    for el in &g.elements {
        for w in &el.inputs {
            if let Signal::Element(j) = w.from {
                used_as_signal[j] = true;
            }
        }
    }
    // A channel or a check line of another file keeps its scale: so does its signal.
    let elsewhere = g
        .channels
        .iter()
        .filter(|c| c.span.file != 0)
        .map(|c| c.source)
        .chain(
            g.checks
                .iter()
                .filter(|c| c.span.file != 0)
                .filter_map(|c| match c.target {
                    crate::compiler::Target::Output(i) | crate::compiler::Target::Rate(i) => {
                        Some(Signal::Element(i))
                    }
                    crate::compiler::Target::Peak(_) => None,
                }),
        );
    for s in elsewhere {
        if let Signal::Element(j) = s {
            groups.constrain(j, Constraint::Fixed(j, Hold::Elsewhere));
        }
    }
    for (i, el) in g.elements.iter().enumerate() {
        if g.spans[i].file != 0 {
            groups.constrain(i, Constraint::Fixed(i, Hold::Elsewhere));
        }
        let from = |k: usize| el.inputs.get(k).map(|w| w.from);
        match el.kind {
            // What passes straight through keeps its input's scale (a summer without pots
            // follows its inputs too, where they are free: `realise`).
            Kind::Inverter | Kind::Switch | Kind::Delay => {
                for w in &el.inputs {
                    tie_to(&mut groups, i, w.from);
                }
            }
            Kind::Pot => {
                // A pot takes the scale of the junctions it feeds (so that a pot feeding several
                // amplifiers constrains them alike); feeding no junction, its own.
                for (k, other) in g.elements.iter().enumerate() {
                    if sums(other.kind) && other.inputs.iter().any(|w| w.from == Signal::Element(i))
                    {
                        groups.union(i, k);
                    }
                }
            }
            Kind::Function => {
                let f = crate::elements::FUNCTIONS[el.param("f") as usize];
                if f == "square" {
                    groups.constrain(i, Constraint::Derived(i));
                } else {
                    groups.constrain(i, Constraint::Fixed(i, Hold::Function));
                    if let Some(s) = from(0) {
                        tie_to(&mut groups, i, s);
                    }
                }
            }
            Kind::Multiplier | Kind::Divider | Kind::Sqrt => {
                groups.constrain(i, Constraint::Derived(i))
            }
            Kind::Comparator => {
                // A comparator's junction may take any positive scale (it switches on a sign):
                // the scale of its first input, the others weighted to match.
                if used_as_signal[i] {
                    groups.constrain(i, Constraint::Fixed(i, Hold::ComparatorOutput));
                }
                if let Some(s) = from(0) {
                    if !matches!(s, Signal::Element(j) if g.elements[j].kind == Kind::Pot) {
                        tie_to(&mut groups, i, s);
                    }
                }
            }
            Kind::Noise => groups.constrain(i, Constraint::Fixed(i, Hold::Noise)),
            _ => {}
        }
    }
    groups
}

fn tie_to(groups: &mut Groups, i: usize, s: Signal) {
    match s {
        Signal::Element(j) => {
            groups.union(i, j);
        }
        Signal::Reference(_) => groups.constrain(i, Constraint::Fixed(i, Hold::Reference)),
    }
}

/// Why `factors` has no answer.
enum Fail {
    /// This summer followed its inputs into a group that holds it where it overloads.
    Unfollow(usize),
    /// A located refusal.
    Refuse(Box<Diagnostic>),
}

impl From<Diagnostic> for Fail {
    fn from(d: Diagnostic) -> Fail {
        Fail::Refuse(Box::new(d))
    }
}

/// The factor of every element: a free group's nice factor from its largest peak, 1 for a
/// fixed group, a derived group's from its inputs'. A group whose constraints disagree, or a
/// constrained group that would overload, is refused.
fn factors(
    compiled: &Compiled,
    groups: &mut Groups,
    peaks: &[f64],
    lo: f64,
    hi: f64,
    followed: &[usize],
) -> Result<Vec<f64>, Fail> {
    let g = &compiled.graph;
    let n = g.elements.len();
    let roots: Vec<usize> = (0..n).map(|i| groups.find(i)).collect();
    let mut max = vec![0.0f64; n];
    for i in 0..n {
        max[roots[i]] = max[roots[i]].max(peaks[i]);
    }
    let mut f: Vec<Option<f64>> = vec![None; n];
    for &root in &roots {
        if groups.constraints[root].is_empty() {
            let own = groups::nice_factor(max[root], lo, hi);
            let cap = groups.caps[root];
            f[root] = Some(if own > cap {
                groups::nice_at_most(cap)
            } else {
                own
            });
        } else if groups.constraints[root]
            .iter()
            .any(|c| matches!(c, Constraint::Fixed(..)))
        {
            f[root] = Some(1.0);
        }
    }
    // Derived groups, in as many passes as the longest chain of them.
    let signal = |f: &[Option<f64>], s: Signal| match s {
        Signal::Element(j) => f[roots[j]],
        Signal::Reference(_) => Some(1.0),
    };
    for _ in 0..=n {
        let mut progress = false;
        for root in 0..n {
            for c in groups.constraints[root].clone() {
                let Constraint::Derived(e) = c else { continue };
                let el = &g.elements[e];
                let ins: Option<Vec<f64>> = el.inputs.iter().map(|w| signal(&f, w.from)).collect();
                let Some(ins) = ins else { continue };
                let v = groups::derived(el.kind, &ins);
                match f[root] {
                    None => {
                        f[root] = Some(v);
                        progress = true;
                    }
                    Some(have) if (have - v).abs() > 1e-12 * have.abs().max(v.abs()) => {
                        // Who else holds the group: a fixed element, or another derived one.
                        let by = groups.constraints[root]
                            .iter()
                            .find_map(|c| match *c {
                                Constraint::Fixed(k, h) => {
                                    Some(format!("{}, which {}", g.elements[k].id, hold_words(h)))
                                }
                                Constraint::Derived(k) if k != e => {
                                    Some(format!("{}'s inputs", g.elements[k].id))
                                }
                                Constraint::Derived(_) => None,
                            })
                            .unwrap_or_else(|| "its group".into());
                        return Err(unscalable(
                            compiled,
                            e,
                            format!(
                                "{}'s output scale must be ×{} (from its inputs' factors), but it is held at ×{} by {by}",
                                el.id,
                                crate::number::g(v),
                                crate::number::g(have)
                            ),
                            "put a pot after the element to absorb its factor, or scale this part of the patch by hand",
                        ).into());
                    }
                    Some(_) => {}
                }
            }
        }
        if !progress {
            break;
        }
    }
    let mut out = vec![1.0; n];
    for i in 0..n {
        let Some(v) = f[roots[i]] else {
            let e = groups.constraints[roots[i]]
                .iter()
                .find_map(|c| match c {
                    Constraint::Derived(e) => Some(*e),
                    Constraint::Fixed(..) => None,
                })
                .unwrap_or(i);
            return Err(unscalable(
                compiled,
                e,
                format!(
                    "{}'s output scale follows from a loop through its own inputs",
                    g.elements[e].id
                ),
                "scale this loop by hand",
            )
            .into());
        };
        out[i] = v;
    }
    // A constrained group cannot move to its band: it must at least stay within the reference.
    for i in 0..n {
        let root = roots[i];
        if groups.constraints[root].is_empty() || peaks[i] * out[i] <= g.machine.reference {
            continue;
        }
        // A summer that followed its inputs into this group may take the factor in its gains.
        if let Some(&s) = followed.iter().find(|&&s| groups.find(s) == root) {
            return Err(Fail::Unfollow(s));
        }
        let (e, why) = match groups.constraints[root][0] {
            // Held where it stands: the refusal is at the amplifier itself.
            Constraint::Fixed(_, Hold::Elsewhere) if g.spans[i].file != 0 => {
                (i, hold_words(Hold::Elsewhere).to_string())
            }
            Constraint::Fixed(e, h) => (e, hold_words(h).to_string()),
            Constraint::Derived(e) => (
                e,
                "its output scale is fixed by its inputs' factors".to_string(),
            ),
        };
        return Err(unscalable(
            compiled,
            e,
            format!(
                "{} would peak at {:.2} V, beyond ±{} V, and cannot be scaled down: {} {why}",
                g.elements[i].id,
                peaks[i] * out[i],
                g.machine.reference,
                if e == i {
                    "it".to_string()
                } else {
                    g.elements[e].id.clone()
                },
            ),
            "scale this part of the patch by hand (docs/scaling.md)",
        )
        .into());
    }
    Ok(out)
}

fn hold_short(h: Hold) -> &'static str {
    match h {
        Hold::Elsewhere => "in another file or an instance",
        Hold::Function => "a fixed function",
        Hold::ComparatorOutput => "a comparator's output",
        Hold::Noise => "a noise source",
        Hold::Reference => "the reference",
    }
}

fn hold_words(h: Hold) -> &'static str {
    match h {
        Hold::Elsewhere => "is declared in another file (an included file or a subcircuit instance), whose text `scale` does not rewrite",
        Hold::Function => "is a fixed function generator: its input and output are in machine units",
        Hold::ComparatorOutput => "is a comparator whose output levels feed other elements",
        Hold::Noise => "is a noise source: its rms level is kept",
        Hold::Reference => "takes the reference, which is the machine's",
    }
}

/// A located refusal at element `e`'s line.
pub(crate) fn unscalable(compiled: &Compiled, e: usize, message: String, hint: &str) -> Diagnostic {
    Diagnostic::error(Code::Unscalable, compiled.graph.spans[e], message).with_hint(hint)
}
