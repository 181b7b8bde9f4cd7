//! The compiled patch as boxes and cords: one node per element (or per subcircuit instance,
//! unless expanded), one per recorder channel and one per use of ±REF, each with its input
//! and output ports, and the group each belongs to (a `# --- name ---` section comment, or
//! the instance it was expanded from).

use crate::compiler::Compiled;
use crate::elements::{Element, Kind, ParamType, Signal};
use crate::span::FileId;
use std::collections::BTreeMap;

/// What a node is drawn as.
#[derive(Clone, Debug, PartialEq)]
pub enum Sym {
    Element(Kind),
    Recorder,
    Reference(i8),
    /// A collapsed subcircuit instance: its definition's name and the panel ids inside.
    Instance {
        subcircuit: String,
        inside: Vec<String>,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    pub id: String,
    pub sym: Sym,
    pub label: Option<String>,
    /// Text inside or beside the symbol (a pot's setting, an integrator's IC, a channel's unit).
    pub notes: Vec<String>,
    /// A label per input port (an input's gain, a control input's `ctl`).
    pub inputs: Vec<String>,
    /// A name per output port.
    pub outputs: Vec<String>,
    /// A function generator's curve, in its own units (sketched in its box).
    pub curve: Vec<(f64, f64)>,
    pub group: usize,
}

/// A cord from (node, output port) to (node, input port).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edge {
    pub from: (usize, usize),
    pub to: (usize, usize),
    /// A comparator's control line to a switch or track/hold.
    pub control: bool,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Model {
    pub title: Option<String>,
    pub nodes: Vec<Node>,
    pub edges: Vec<Edge>,
    /// Group names, in order of first appearance ("" is the unnamed group).
    pub groups: Vec<String>,
}

/// Where an element's output is drawn: a node and one of its output ports.
type Place = (usize, usize);

/// Builds the model; `expand` draws inside subcircuit instances.
pub fn build(c: &Compiled, expand: bool) -> Model {
    let g = &c.graph;
    let mut m = Model {
        title: g.title.clone(),
        ..Model::default()
    };
    let mut sections = Sections::default();
    let mut group_ids: BTreeMap<String, usize> = BTreeMap::new();
    let mut group_of = |m: &mut Model, name: String| -> usize {
        *group_ids.entry(name.clone()).or_insert_with(|| {
            m.groups.push(name);
            m.groups.len() - 1
        })
    };
    // The outermost instance of each element, when instances are collapsed.
    let outer: Vec<Option<(String, String, FileId, usize)>> = g
        .spans
        .iter()
        .map(|s| {
            let chain = c.files.origins(s.file);
            chain.last().map(|o| {
                (
                    o.instance.clone(),
                    o.subcircuit.clone(),
                    o.at.file,
                    o.at.start,
                )
            })
        })
        .collect();
    let mut place: Vec<Option<Place>> = vec![None; g.elements.len()];
    let mut instance_node: BTreeMap<String, usize> = BTreeMap::new();
    for (i, e) in g.elements.iter().enumerate() {
        let span = g.spans[i];
        match (&outer[i], expand) {
            (Some((inst, sub, file, at)), false) => {
                let n = match instance_node.get(inst) {
                    Some(&n) => n,
                    None => {
                        let name = sections.at(c, *file, *at);
                        let group = group_of(&mut m, name);
                        m.nodes.push(Node {
                            id: inst.clone(),
                            sym: Sym::Instance {
                                subcircuit: sub.clone(),
                                inside: Vec::new(),
                            },
                            label: None,
                            notes: Vec::new(),
                            inputs: Vec::new(),
                            outputs: Vec::new(),
                            curve: Vec::new(),
                            group,
                        });
                        instance_node.insert(inst.clone(), m.nodes.len() - 1);
                        m.nodes.len() - 1
                    }
                };
                if let Sym::Instance { inside, .. } = &mut m.nodes[n].sym {
                    inside.push(e.id.clone());
                }
                place[i] = Some((n, usize::MAX));
            }
            (Some((inst, sub, _, _)), true) => {
                let group = group_of(&mut m, format!("{inst} ({sub})"));
                m.nodes.push(element_node(c, e, group));
                place[i] = Some((m.nodes.len() - 1, 0));
            }
            (None, _) => {
                let name = sections.at(c, span.file, span.start);
                let group = group_of(&mut m, name);
                m.nodes.push(element_node(c, e, group));
                place[i] = Some((m.nodes.len() - 1, 0));
            }
        }
    }
    // Cords. An instance's output port is made when something outside first reads it.
    let mut wires: Vec<(Signal, usize, usize, bool)> = Vec::new(); // (from, to node, to port, control)
    for (i, e) in g.elements.iter().enumerate() {
        let (to, _) = place[i].expect("every element is placed");
        let inside = |s: Signal| match s {
            Signal::Element(j) => place[j].map(|p| p.0) == Some(to),
            Signal::Reference(_) => false,
        };
        let sources = e
            .inputs
            .iter()
            .map(|w| (w.from, false))
            .chain(e.data.control.map(|j| (Signal::Element(j), true)));
        for (k, (from, control)) in sources.enumerate() {
            if matches!(m.nodes[to].sym, Sym::Instance { .. }) {
                if inside(from) {
                    continue;
                }
                // One port per outside signal and inner element.
                let label = e.id.clone();
                let port = m.nodes[to].inputs.len();
                m.nodes[to].inputs.push(label);
                wires.push((from, to, port, control));
            } else {
                wires.push((from, to, k, control));
            }
        }
    }
    let mut refs = 0usize;
    let mut source_of = |m: &mut Model, from: Signal, group: usize| -> Place {
        match from {
            Signal::Element(j) => {
                let (n, port) = place[j].expect("every element is placed");
                if port != usize::MAX {
                    return (n, port);
                }
                let id = &g.elements[j].id;
                let outs = &mut m.nodes[n].outputs;
                match outs.iter().position(|o| o == id) {
                    Some(p) => (n, p),
                    None => {
                        outs.push(id.clone());
                        (n, outs.len() - 1)
                    }
                }
            }
            Signal::Reference(s) => {
                refs += 1;
                m.nodes.push(Node {
                    id: format!("{}REF#{refs}", if s > 0 { '+' } else { '-' }),
                    sym: Sym::Reference(s),
                    label: None,
                    notes: Vec::new(),
                    inputs: Vec::new(),
                    outputs: vec![String::new()],
                    curve: Vec::new(),
                    group,
                });
                (m.nodes.len() - 1, 0)
            }
        }
    };
    for (from, to, port, control) in wires {
        let group = m.nodes[to].group;
        let from = source_of(&mut m, from, group);
        m.edges.push(Edge {
            from,
            to: (to, port),
            control,
        });
    }
    for ch in &g.channels {
        let group = match ch.source {
            Signal::Element(j) => m.nodes[place[j].expect("placed").0].group,
            Signal::Reference(_) => 0,
        };
        let from = source_of(&mut m, ch.source, group);
        let scale = crate::number::g(ch.scale);
        m.nodes.push(Node {
            id: ch.name.clone(),
            sym: Sym::Recorder,
            label: ch.label.clone(),
            notes: vec![format!("{scale} {} per V", ch.unit)],
            inputs: vec![String::new()],
            outputs: Vec::new(),
            curve: Vec::new(),
            group,
        });
        m.edges.push(Edge {
            from,
            to: (m.nodes.len() - 1, 0),
            control: false,
        });
    }
    if m.groups.is_empty() {
        m.groups.push(String::new());
    }
    m
}

/// The node of one element drawn as itself.
fn element_node(c: &Compiled, e: &Element, group: usize) -> Node {
    let spec = e.kind.spec();
    let mut inputs: Vec<String> = e
        .inputs
        .iter()
        .map(|w| {
            if spec.input_gains {
                crate::number::g(w.gain)
            } else {
                String::new()
            }
        })
        .collect();
    if e.data.control.is_some() {
        inputs.push("ctl".into());
    }
    let p = |name: &str| crate::number::g(e.param(name));
    let mut notes = Vec::new();
    let mut curve = Vec::new();
    match e.kind {
        Kind::Integrator => {
            notes.push(format!("IC {}", p("ic")));
            let k0 = e.param("k0");
            if k0 != 1.0 {
                notes.push(format!("k0 {}", crate::number::g(k0)));
            }
        }
        Kind::Pot => {
            let setting = c
                .pot(&e.id)
                .map_or(e.param("setting"), |pot| c.program.params[pot.param]);
            notes.push(format!("{setting:.4}"));
        }
        Kind::Lead => notes.push(format!("τ {}", p("tau"))),
        Kind::Sine => notes.push(format!("{} V {} Hz", p("amplitude"), p("freq"))),
        Kind::Step => notes.push(format!("{} V at {} s", p("level"), p("time"))),
        Kind::Ramp => notes.push(format!("from {} s", p("time"))),
        Kind::Delay => notes.push(format!("{} s", p("time"))),
        Kind::Limiter => notes.push(format!("{}…{} V", p("lo"), p("hi"))),
        Kind::Function => {
            let f = e.param("f") as usize;
            // The function's name, from the spec's own list of choices.
            let name = spec
                .params
                .iter()
                .find_map(|p| match p.ty {
                    ParamType::Choice(names) if p.name == "f" => names.get(f).copied(),
                    _ => None,
                })
                .unwrap_or("f");
            notes.push(name.into());
            // Its curve over X = −ref…ref in units of ref (docs/elements.md); log over
            // ref/100…ref, where it is defined.
            curve = (0..=24)
                .map(|k| {
                    let x = -1.0 + f64::from(k) / 12.0;
                    match name {
                        "sin" => (x, (x * std::f64::consts::PI).sin()),
                        "cos" => (x, (x * std::f64::consts::PI).cos()),
                        "log" => {
                            let x = 10f64.powf(-2.0 + f64::from(k) / 12.0);
                            (x, x.log10() / 2.0)
                        }
                        _ => (x, x * x),
                    }
                })
                .collect();
        }
        Kind::Dfg => {
            if let (Some(x), Some(y)) = (e.data.tables.first(), e.data.tables.get(1)) {
                curve = x.iter().copied().zip(y.iter().copied()).collect();
            }
        }
        _ => {}
    }
    Node {
        id: e.id.clone(),
        sym: Sym::Element(e.kind),
        label: e.label.clone(),
        notes,
        inputs,
        outputs: vec![String::new()],
        curve,
        group,
    }
}

/// Section comments (`# --- payload ---`) of each text, by byte offset.
#[derive(Default)]
struct Sections {
    by_text: BTreeMap<usize, Vec<(usize, String)>>,
}

impl Sections {
    /// The section an offset of file `file` lies in ("" before the first one).
    fn at(&mut self, c: &Compiled, file: FileId, offset: usize) -> String {
        let list = self
            .by_text
            .entry(c.files.text_id(file))
            .or_insert_with(|| scan(c.files.text(file)));
        let k = list.partition_point(|(o, _)| *o <= offset);
        if k == 0 {
            String::new()
        } else {
            list[k - 1].1.clone()
        }
    }
}

/// Every `# --- name ---` (or `# === name ===`) line: its offset and name.
fn scan(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        if let Some(rest) = line.trim_start().strip_prefix('#') {
            let rest = rest.trim();
            let bar = rest
                .chars()
                .take_while(|&ch| ch == '-' || ch == '=')
                .count();
            if bar >= 3 {
                let name = rest
                    .trim_start_matches(['-', '='])
                    .trim_end_matches(['-', '=', ' ', '\t'])
                    .trim();
                out.push((offset, name.to_string()));
            }
        }
        offset += line.len();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::scan;

    #[test]
    fn section_comments_name_groups() {
        // Offsets: "a\n" is 2 bytes, the payload line 21, "x\n" 2.
        let s = scan("a\n# --- payload ------\nx\n  # === lead network (eq. 12b) ===\n# plain\n");
        assert_eq!(
            s,
            vec![
                (2, "payload".to_string()),
                (25, "lead network (eq. 12b)".to_string())
            ]
        );
    }
}
