//! The rescaled patch text: the input text with only the changed values replaced, each by its
//! source span (the AST keeps a `Spanned` value for every setting), each changed line marked
//! with a trailing comment, new pots on new lines after the element they feed.

use super::realise::Realised;
use crate::compiler::{Compiled, Target};
use crate::diagnostic::Diagnostic;
use crate::elements::{Kind, Signal};
use crate::parser::{self, Arg, ElementDecl, Statement, Value, RECORD};
use crate::span::Span;
use std::collections::{BTreeMap, HashMap};

pub struct Rewritten {
    pub text: String,
    pub changes: Vec<String>,
}

#[derive(Default)]
struct Edits {
    /// (start, end, replacement) in the patch file's bytes.
    spans: Vec<(usize, usize, String)>,
    /// Notes for the line holding each offset.
    notes: BTreeMap<usize, Vec<String>>,
    /// New lines after the line holding each offset.
    lines: BTreeMap<usize, Vec<String>>,
    changes: Vec<String>,
}

impl Edits {
    fn replace(&mut self, span: Span, text: String, note: String, change: String) {
        self.spans.push((span.start, span.end, text));
        self.notes.entry(span.start).or_default().push(note);
        self.changes.push(change);
    }
}

const TOL: f64 = 1e-12;

fn moved(f: f64) -> bool {
    (f - 1.0).abs() > TOL
}

/// A number as the patch would write it: integers plainly, else twelve significant digits
/// (the shortest text of the value rounded to them), so a rescaled patch records its channels
/// as the original did to far better than 1e-6 of their peaks.
pub fn number(v: f64) -> String {
    if v == v.round() && v.abs() < 1e9 {
        return format!("{}", v as i64);
    }
    let rounded: f64 = format!("{v:.11e}").parse().unwrap_or(v);
    format!("{rounded}")
}

/// A pot setting: four decimals when the dial holds it exactly, else every digit it needs.
pub fn setting(p: f64) -> String {
    if ((p * 1e4).round() - p * 1e4).abs() < 1e-6 {
        format!("{p:.4}")
    } else {
        number(p)
    }
}

pub fn rewrite(
    compiled: &Compiled,
    text: &str,
    f: &[f64],
    realised: &Realised,
) -> Result<Rewritten, Diagnostic> {
    let g = &compiled.graph;
    // Values read as the compile read them: expressions evaluated at the parameters used
    // (their spans kept, so a changed value replaces the whole expression).
    let (mut patch, _) = parser::parse(text);
    let file = crate::source::SourceFile::new(String::new(), text.to_string());
    let used: Vec<(String, f64)> = compiled
        .params
        .iter()
        .map(|p| (p.name.clone(), p.value))
        .collect();
    if crate::compiler::params::evaluate(&mut patch, &used, &crate::source::SourceMap::new(&file))
        .is_err()
    {
        return Ok(Rewritten {
            text: text.to_string(),
            changes: Vec::new(),
        });
    }
    let mut decls: HashMap<&str, &ElementDecl> = HashMap::new();
    let mut records: HashMap<&str, &ElementDecl> = HashMap::new();
    let mut check_args: Vec<&Arg> = Vec::new();
    for st in &patch.statements {
        match st {
            Statement::Element(d) if d.kind.node == RECORD => {
                records.insert(d.id.node.as_str(), d);
            }
            Statement::Element(d) => {
                decls.insert(d.id.node.as_str(), d);
            }
            Statement::Directive(d) if d.keyword.node == "check" => check_args.extend(&d.args),
            _ => {}
        }
    }
    let factor = |s: Signal| match s {
        Signal::Element(j) => f[j],
        Signal::Reference(_) => 1.0,
    };
    let src = |s: Span| &text[s.start..s.end];
    let mut e = Edits::default();
    for (i, el) in g.elements.iter().enumerate() {
        if g.spans[i].file != 0 {
            continue;
        }
        let Some(decl) = decls.get(el.id.as_str()) else {
            continue;
        };
        let fi = f[i];
        // Settings in volts of the element's own output scale.
        let own: &[&str] = match el.kind {
            Kind::Integrator => &["ic", "lo", "hi"],
            Kind::Limiter => &["lo", "hi"],
            Kind::Comparator => &["hysteresis"],
            Kind::Step => &["level"],
            Kind::Sine => &["amplitude"],
            Kind::Ramp => &["slope"],
            _ => &[],
        };
        if moved(fi) {
            for &key in own {
                let Some(arg) = find_arg(decl, el.kind, key) else {
                    continue;
                };
                let Value::Number(v) = arg.value.node else {
                    continue;
                };
                if v * fi == v || v.is_nan() {
                    continue;
                }
                let new = number(v * fi);
                e.replace(
                    arg.value.span,
                    new.clone(),
                    format!("{key} ×{}: was {}", number(fi), src(arg.value.span)),
                    format!(
                        "{}: {key} {} → {new} (×{})",
                        el.id,
                        src(arg.value.span),
                        number(fi)
                    ),
                );
            }
        }
        if el.kind == Kind::Dfg {
            let (fx, fy) = (factor(el.inputs[0].from), fi);
            let (Some(xa), Some(ya)) = (find_arg(decl, el.kind, "x"), find_arg(decl, el.kind, "y"))
            else {
                continue;
            };
            if !moved(fx) && !moved(fy) {
                continue;
            }
            let r = g.machine.reference;
            let points: Vec<(f64, f64)> = el.data.tables[0]
                .iter()
                .zip(&el.data.tables[1])
                .map(|(x, y)| (x * fx, y * fy))
                .collect();
            let points = clip(&points, r);
            if points.iter().any(|p| p.1.abs() > r) {
                return Err(super::unscalable(
                    compiled,
                    i,
                    format!(
                        "{}'s breakpoint outputs would go beyond ±{r} V at ×{}",
                        el.id,
                        number(fy)
                    ),
                    "drop the breakpoints beyond the signal's range, or scale the generator by hand",
                ));
            }
            let list = |v: Vec<f64>| {
                let items: Vec<String> = v.into_iter().map(number).collect();
                format!("[{}]", items.join(", "))
            };
            let xs = list(points.iter().map(|p| p.0).collect());
            let ys = list(points.iter().map(|p| p.1).collect());
            e.replace(
                xa.value.span,
                xs.clone(),
                format!("x ×{}: was {}", number(fx), src(xa.value.span)),
                format!("{}: x {} → {xs}", el.id, src(xa.value.span)),
            );
            e.replace(
                ya.value.span,
                ys.clone(),
                format!("y ×{}: was {}", number(fy), src(ya.value.span)),
                format!("{}: y {} → {ys}", el.id, src(ya.value.span)),
            );
        }
        if el.kind == Kind::Pot {
            if let (Some((p, why)), Some(arg)) = (
                realised.settings.get(&i),
                find_arg(decl, el.kind, "setting"),
            ) {
                if let Value::Number(v) = arg.value.node {
                    if (p - v).abs() > 1e-12 {
                        let new = setting(*p);
                        e.replace(
                            arg.value.span,
                            new.clone(),
                            format!("{why}: was {}", src(arg.value.span)),
                            format!("{}: setting {} → {new}", el.id, src(arg.value.span)),
                        );
                    }
                }
            }
        }
        if let Some(cords) = realised.cords.get(&i) {
            let (Some(first), Some(last)) = (decl.inputs.first(), decl.inputs.last()) else {
                continue;
            };
            let whole = first.span().to(last.span());
            let pieces: Vec<String> = decl
                .inputs
                .iter()
                .zip(cords)
                .map(|(input, c)| c.clone().unwrap_or_else(|| src(input.span()).to_string()))
                .filter(|c| !c.is_empty())
                .collect();
            let new = pieces.join(", ");
            e.replace(
                whole,
                new.clone(),
                format!("inputs were {}", src(whole)),
                format!("{}: inputs {} → {new}", el.id, src(whole)),
            );
        }
    }
    for a in &realised.added {
        let into = &g.elements[a.into];
        let Some(decl) = decls.get(into.id.as_str()) else {
            continue;
        };
        let from = &a.from;
        let line = format!(
            "pot {} \"{from} into {}, ×{}\" {} <- {from}    # scaled: new pot",
            a.id,
            into.id,
            number(a.ratio),
            setting(a.setting),
        );
        e.changes.push(format!(
            "{}: new pot {} {} <- {from} (into {})",
            a.id,
            a.id,
            setting(a.setting),
            into.id
        ));
        e.lines.entry(decl.span.start).or_default().push(line);
    }
    for ch in &g.channels {
        if ch.span.file != 0 {
            continue;
        }
        let s = factor(ch.source);
        if !moved(s) {
            continue;
        }
        let Some(decl) = records.get(ch.name.as_str()) else {
            continue;
        };
        let new = number(ch.scale / s);
        match decl
            .args
            .iter()
            .find(|a| a.key.as_ref().is_some_and(|k| k.node == "scale"))
        {
            Some(arg) => e.replace(
                arg.value.span,
                new.clone(),
                format!("scale ÷{}: was {}", number(s), src(arg.value.span)),
                format!("record {}: scale {} → {new}", ch.name, src(arg.value.span)),
            ),
            None => {
                let at = Span::new(decl.span.end, decl.span.end);
                e.replace(
                    at,
                    format!(" scale={new}"),
                    format!("scale ÷{}: was 1", number(s)),
                    format!("record {}: scale 1 → {new}", ch.name),
                );
            }
        }
    }
    for expect in &g.checks {
        let i = match expect.target {
            Target::Output(i) | Target::Rate(i) => i,
            Target::Peak(_) => continue,
        };
        if expect.span.file != 0 || !moved(f[i]) {
            continue;
        }
        let Some(arg) = check_args.iter().find(|a| {
            a.value.span.start >= expect.span.start && a.value.span.end <= expect.span.end
        }) else {
            continue;
        };
        let new = number(expect.value * f[i]);
        e.replace(
            arg.value.span,
            new.clone(),
            format!(
                "{} ×{}: was {}",
                src(expect.span).split('=').next().unwrap_or(""),
                number(f[i]),
                src(arg.value.span)
            ),
            format!(
                "check {}: {} → {new}",
                src(expect.span),
                src(arg.value.span)
            ),
        );
    }
    // A `--param` given becomes the patch's own value, as a `--pot` does.
    for p in &compiled.params {
        if p.value != p.declared && p.value_span.file == 0 {
            e.replace(
                p.value_span,
                number(p.value),
                format!("of --param: was {}", src(p.value_span)),
                format!(
                    "param {}: {} → {}",
                    p.name,
                    src(p.value_span),
                    number(p.value)
                ),
            );
        }
    }
    Ok(Rewritten {
        text: apply(text, e.spans, &e.notes, &e.lines),
        changes: e.changes,
    })
}

/// A function generator's breakpoints cut to ±`r` on the input side: a breakpoint beyond is
/// replaced by the point of its segment at ±`r`, so the curve is the same wherever the input
/// (which stays within the reference) can be.
fn clip(points: &[(f64, f64)], r: f64) -> Vec<(f64, f64)> {
    let at =
        |a: (f64, f64), b: (f64, f64), x: f64| (x, a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0));
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (k, &p) in points.iter().enumerate() {
        if p.0.abs() <= r {
            if p.0 > -r && k > 0 && points[k - 1].0 < -r {
                out.push(at(points[k - 1], p, -r));
            }
            out.push(p);
            if p.0 < r && points.get(k + 1).is_some_and(|n| n.0 > r) {
                out.push(at(p, points[k + 1], r));
            }
        } else if p.0 < -r && points.get(k + 1).is_some_and(|n| n.0 > r) {
            // One segment spans the whole range.
            out.push(at(p, points[k + 1], -r));
            out.push(at(p, points[k + 1], r));
        }
    }
    if out.len() < 2 {
        // Every breakpoint beyond on one side: the end segment, extended, is the curve.
        let n = points.len();
        let (a, b) = if points[0].0 > r {
            (points[0], points[1])
        } else {
            (points[n - 2], points[n - 1])
        };
        return vec![at(a, b, -r), at(a, b, r)];
    }
    out
}

/// Each element line's cords' sources as the patch file spells them, by element index.
pub fn spellings(compiled: &Compiled, text: &str) -> HashMap<usize, Vec<String>> {
    let (patch, _) = parser::parse(text);
    let g = &compiled.graph;
    let mut out = HashMap::new();
    for st in &patch.statements {
        let Statement::Element(d) = st else { continue };
        if d.kind.node == RECORD {
            continue;
        }
        let found =
            (0..g.elements.len()).find(|&i| g.spans[i].file == 0 && g.elements[i].id == d.id.node);
        if let Some(i) = found {
            out.insert(i, d.inputs.iter().map(|x| x.source.node.clone()).collect());
        }
    }
    out
}

/// The argument `key` of a line: keyed, or the bare value of a positional setting.
fn find_arg<'a>(decl: &'a ElementDecl, kind: Kind, key: &str) -> Option<&'a Arg> {
    decl.args.iter().find(|a| match &a.key {
        Some(k) => k.node == key,
        None => kind.spec().positional == Some(key),
    })
}

/// The text with the replacements made, each touched line marked, new lines inserted.
fn apply(
    text: &str,
    mut spans: Vec<(usize, usize, String)>,
    notes: &BTreeMap<usize, Vec<String>>,
    lines: &BTreeMap<usize, Vec<String>>,
) -> String {
    spans.sort_by_key(|s| s.0);
    let mut out = String::with_capacity(text.len() + 256);
    let mut base = 0;
    let mut next = spans.iter().peekable();
    for (n, line) in text.split('\n').enumerate() {
        if n > 0 {
            out.push('\n');
        }
        let end = base + line.len();
        let mut at = base;
        while let Some((s, e, new)) = next.next_if(|(s, _, _)| *s <= end) {
            out.push_str(&text[at..*s]);
            out.push_str(new);
            at = *e;
        }
        out.push_str(&text[at..end]);
        let mine: Vec<&String> = notes.range(base..=end).flat_map(|(_, v)| v).collect();
        if !mine.is_empty() {
            let joined: Vec<&str> = mine.iter().map(|s| s.as_str()).collect();
            out.push_str(&format!("    # scaled {}", joined.join("; ")));
        }
        for (_, new) in lines.range(base..=end) {
            for l in new {
                out.push('\n');
                out.push_str(l);
            }
        }
        base = end + 1;
    }
    out
}
