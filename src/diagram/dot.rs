//! The model as a Graphviz digraph, for users who lay diagrams out with `dot`: left to right,
//! one cluster per group, each cord labelled with its input's gain.

use super::model::{Model, Sym};
use super::symbols::kind_name;
use std::fmt::Write;

pub fn write(m: &Model) -> String {
    let mut o = String::from(
        "digraph patch {\n  rankdir=LR;\n  node [fontname=\"DejaVu Sans\", fontsize=10];\n",
    );
    if let Some(t) = &m.title {
        let _ = writeln!(o, "  label={};\n  labelloc=t;", quote(t));
    }
    for (g, name) in m.groups.iter().enumerate() {
        let members: Vec<usize> = (0..m.nodes.len())
            .filter(|&v| m.nodes[v].group == g)
            .collect();
        if members.is_empty() {
            continue;
        }
        let _ = writeln!(
            o,
            "  subgraph cluster_{g} {{\n    label={};\n    style=dashed;",
            quote(name)
        );
        for v in members {
            let n = &m.nodes[v];
            let shape = match &n.sym {
                Sym::Element(k) => match k.spec().keyword {
                    "integrator" | "summer" | "inverter" | "limiter" | "abs" => {
                        "triangle\", orientation=\"270"
                    }
                    "pot" => "circle",
                    "sine" | "step" | "ramp" | "noise" => "doublecircle",
                    _ => "box",
                },
                Sym::Recorder => "cds",
                Sym::Reference(_) => "plaintext",
                Sym::Instance { .. } => "box3d",
            };
            let mut label = match &n.sym {
                Sym::Reference(s) => if *s > 0 { "+REF" } else { "-REF" }.to_string(),
                Sym::Instance { subcircuit, inside } => {
                    format!("{}: {subcircuit}\n{}", n.id, inside.join(" "))
                }
                _ => format!("{}\n{}", n.id, kind_name(n)),
            };
            for note in &n.notes {
                label.push('\n');
                label.push_str(note);
            }
            let _ = writeln!(o, "    n{v} [label={}, shape=\"{shape}\"];", quote(&label));
        }
        o.push_str("  }\n");
    }
    for e in &m.edges {
        let gain = &m.nodes[e.to.0].inputs[e.to.1];
        let mut attrs = Vec::new();
        if !gain.is_empty() {
            attrs.push(format!("headlabel={}", quote(gain)));
        }
        if e.control {
            attrs.push("style=dashed".to_string());
        }
        let attrs = if attrs.is_empty() {
            String::new()
        } else {
            format!(" [{}]", attrs.join(", "))
        };
        let _ = writeln!(o, "  n{} -> n{}{attrs};", e.from.0, e.to.0);
    }
    o.push_str("}\n");
    o
}

fn quote(s: &str) -> String {
    let mut o = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '\n' => o.push_str("\\n"),
            _ => o.push(c),
        }
    }
    o.push('"');
    o
}
