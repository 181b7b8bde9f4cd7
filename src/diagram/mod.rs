//! `analog diagram`: a patch drawn as an analog-computer circuit diagram in the symbols of the
//! 231R and EAI manuals. The compiled graph becomes boxes and cords (`model`), a layered
//! layout (`layout`), orthogonal channel routing (`route`), and a `Scene` of primitives
//! (`symbols` draws each symbol) written as SVG (`svg`) or painted as PNG by
//! `output::diagram`; `dot` writes the model for Graphviz instead.
//!
//! Output is a pure function of the compiled patch: integer coordinates, no hash order.

mod dot;
mod layout;
pub(crate) mod model;
mod route;
pub(crate) mod scene;
mod svg;
mod symbols;

pub(crate) use scene::Scene;

use crate::compiler::Compiled;
use scene::{Anchor, Item, Prim, Pt};
use std::collections::BTreeMap;

/// How to draw a patch.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Options {
    /// Draw inside subcircuit instances instead of one box each.
    pub expand: bool,
}

/// The patch drawn as a scene.
pub(crate) fn scene(c: &Compiled, opts: Options) -> Scene {
    let m = model::build(c, opts.expand);
    draw(&m)
}

/// The patch as SVG text.
pub fn svg(c: &Compiled, opts: Options) -> String {
    svg::write(&scene(c, opts))
}

/// The patch as a Graphviz digraph.
pub fn dot(c: &Compiled, opts: Options) -> String {
    dot::write(&model::build(c, opts.expand))
}

fn draw(m: &model::Model) -> Scene {
    let geo: Vec<symbols::Geometry> = m.nodes.iter().map(symbols::geometry).collect();
    let grid = layout::grid(m);
    let r = route::route(m, &grid, &geo);
    let mut items = Vec::new();
    if let Some(t) = &m.title {
        items.push(Item::Draw(Prim::Text {
            at: (12, route::TITLE / 2),
            text: t.clone(),
            size: 15,
            anchor: Anchor::Start,
        }));
    }
    for (g, frame) in r.frames.iter().enumerate() {
        let (Some(rect), name) = (frame, &m.groups[g]) else {
            continue;
        };
        if name.is_empty() {
            continue;
        }
        items.push(Item::Draw(Prim::Frame {
            rect: *rect,
            dashed: true,
        }));
        items.push(Item::Draw(Prim::Text {
            at: (rect.x + 8, rect.y + 11),
            text: name.clone(),
            size: 11,
            anchor: Anchor::Start,
        }));
    }
    for (v, node) in m.nodes.iter().enumerate() {
        let b = r.boxes[v];
        symbols::draw(node, &geo[v], (b.x, b.y), &mut items);
    }
    let port_name = |v: usize, out: bool, k: usize| {
        let n = &m.nodes[v];
        let names = if out { &n.outputs } else { &n.inputs };
        if out && names.len() == 1 && names[0].is_empty() {
            n.id.clone()
        } else if out {
            format!("{}.{}", n.id, names[k])
        } else {
            format!("{}.{}", n.id, k + 1)
        }
    };
    for (e, pts) in m.edges.iter().zip(&r.wires) {
        items.push(Item::Wire {
            from: port_name(e.from.0, true, e.from.1),
            to: port_name(e.to.0, false, e.to.1),
            pts: pts.clone(),
            dashed: e.control,
        });
    }
    for dot in junctions(m, &r.wires) {
        items.push(Item::Draw(Prim::Circle {
            c: dot,
            r: 3,
            solid: true,
        }));
    }
    Scene {
        width: r.width,
        height: r.height,
        items,
    }
}

/// The points where a net's cords part: three or more directions meet there.
fn junctions(m: &model::Model, wires: &[Vec<Pt>]) -> Vec<Pt> {
    let mut dirs: BTreeMap<((usize, usize), Pt), u8> = BTreeMap::new();
    for (e, pts) in m.edges.iter().zip(wires) {
        for w in pts.windows(2) {
            let (a, b) = (w[0], w[1]);
            let d = |p: Pt, q: Pt| -> u8 {
                match ((q.0 - p.0).signum(), (q.1 - p.1).signum()) {
                    (1, _) => 1,
                    (-1, _) => 2,
                    (_, 1) => 4,
                    _ => 8,
                }
            };
            *dirs.entry((e.from, a)).or_default() |= d(a, b);
            *dirs.entry((e.from, b)).or_default() |= d(b, a);
        }
    }
    // A point passed straight through by one cord and left by another is interior to the
    // first: add the through directions of every interior point on a segment.
    let mut out: Vec<Pt> = Vec::new();
    let mut by_net: BTreeMap<(usize, usize), Vec<&Vec<Pt>>> = BTreeMap::new();
    for (e, pts) in m.edges.iter().zip(wires) {
        by_net.entry(e.from).or_default().push(pts);
    }
    for (net, cords) in &by_net {
        if cords.len() < 2 {
            continue;
        }
        let points: Vec<Pt> = dirs
            .range((*net, (i32::MIN, i32::MIN))..=(*net, (i32::MAX, i32::MAX)))
            .map(|(k, _)| k.1)
            .collect();
        for p in points {
            let mut d = dirs[&(*net, p)];
            for pts in cords {
                for w in pts.windows(2) {
                    let (a, b) = (w[0], w[1]);
                    let inside = if a.0 == b.0 && p.0 == a.0 {
                        p.1 > a.1.min(b.1) && p.1 < a.1.max(b.1)
                    } else if a.1 == b.1 && p.1 == a.1 {
                        p.0 > a.0.min(b.0) && p.0 < a.0.max(b.0)
                    } else {
                        false
                    };
                    if inside {
                        d |= if a.0 == b.0 { 4 | 8 } else { 1 | 2 };
                    }
                }
            }
            if d.count_ones() >= 3 {
                out.push(p);
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}
