//! The symbols of the 231R and EAI manuals, sized and drawn: an amplifier is a triangle
//! pointing along the signal, an integrator has the integrating bar at its inputs and its IC
//! at the top, a pot is a circle with its id and setting, a multiplier a box with ×, a
//! function generator a box with its curve, sources circles with their waveform, recorder
//! channels terminals with their name and unit. Each input's gain is written at the input.
//!
//! Every symbol's box holds its labels; its input ports lie on the box's left edge and its
//! outputs on the right edge, so a cord that ends on a port never enters a box.

use super::model::{Node, Sym};
use super::scene::{text_width, Anchor, Item, Prim, Pt, Rect};
use crate::elements::Kind;

/// Vertical distance between two input ports.
pub const PITCH: i32 = 16;
/// Room left of a body for the input leads and their gains.
const LEAD: i32 = 18;
/// The output lead, right of a body.
const OUT: i32 = 10;
/// Room above a body for its id or IC.
const TOP: i32 = 16;

const ID_PX: u8 = 11;
const NOTE_PX: u8 = 9;

/// A symbol's size and its ports relative to its box's top-left corner.
#[derive(Clone, Debug, PartialEq)]
pub struct Geometry {
    pub w: i32,
    pub h: i32,
    pub inputs: Vec<Pt>,
    pub outputs: Vec<Pt>,
}

/// What the body of a symbol looks like.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Body {
    Integrator,
    /// A triangle; its width.
    Amplifier(i32),
    Pot,
    /// A box; its width.
    Boxed(i32),
    Source,
    Reference,
    Recorder,
    Instance(i32),
}

fn body(n: &Node) -> Body {
    match &n.sym {
        Sym::Element(k) => match k {
            Kind::Integrator => Body::Integrator,
            Kind::Summer | Kind::Limiter | Kind::Abs => Body::Amplifier(46),
            Kind::Inverter => Body::Amplifier(34),
            Kind::Pot => Body::Pot,
            Kind::Sine | Kind::Step | Kind::Ramp | Kind::Noise => Body::Source,
            Kind::Function | Kind::Dfg | Kind::Lead => Body::Boxed(56),
            _ => Body::Boxed(44),
        },
        Sym::Recorder => Body::Recorder,
        Sym::Reference(_) => Body::Reference,
        Sym::Instance { subcircuit, inside } => {
            let title = text_width(&format!("{}: {}", n.id, subcircuit), ID_PX);
            let ids = inside.join(" ");
            let port = n
                .inputs
                .iter()
                .chain(&n.outputs)
                .map(|s| text_width(s, NOTE_PX))
                .max()
                .unwrap_or(0);
            Body::Instance(
                (title + 16)
                    .max(text_width(&ids, NOTE_PX) + 12)
                    .max(2 * port + 24)
                    .max(80),
            )
        }
    }
}

/// Port offsets of `n` ports spread about `mid`, `PITCH` apart.
fn spread(n: usize, x: i32, mid: i32) -> Vec<Pt> {
    let n = n as i32;
    (0..n)
        .map(|k| (x, mid - (n - 1) * PITCH / 2 + k * PITCH))
        .collect()
}

/// The height a body needs for `n` ports.
fn for_ports(n: usize, least: i32) -> i32 {
    (n as i32 * PITCH + 8).max(least)
}

pub fn geometry(n: &Node) -> Geometry {
    let ins = n.inputs.len();
    let outs = n.outputs.len();
    let (w, h, mid) = match body(n) {
        Body::Integrator => {
            let bh = for_ports(ins, 48);
            (LEAD + 10 + 52 + OUT, TOP + 6 + bh + 14, TOP + 6 + bh / 2)
        }
        Body::Amplifier(tw) => {
            let bh = for_ports(ins, if tw < 40 { 32 } else { 40 });
            let note = n.notes.first().map_or(0, |s| text_width(s, NOTE_PX));
            (
                (LEAD + tw + OUT).max(LEAD + note + 4),
                TOP + bh + 4,
                TOP + bh / 2,
            )
        }
        Body::Pot => {
            let note = n.notes.first().map_or(0, |s| text_width(s, NOTE_PX));
            ((LEAD + 30 + OUT).max(note + 4), TOP + 30 + 4, TOP + 15)
        }
        Body::Boxed(bw) => {
            let bh = for_ports(ins, 40);
            let note = n.notes.first().map_or(0, |s| text_width(s, NOTE_PX));
            ((LEAD + bw + OUT).max(note + 4), TOP + bh + 14, TOP + bh / 2)
        }
        Body::Source => {
            let note = n.notes.first().map_or(0, |s| text_width(s, NOTE_PX));
            ((28 + OUT + 4).max(note + 4), TOP + 28 + 14, TOP + 14)
        }
        Body::Reference => (46, 18, 9),
        Body::Recorder => {
            let name = text_width(&n.id, ID_PX);
            let note = n
                .notes
                .iter()
                .map(|s| text_width(s, NOTE_PX))
                .max()
                .unwrap_or(0);
            (14 + 10 + name.max(note) + 4, 34, 11)
        }
        Body::Instance(bw) => {
            let bh = for_ports(ins.max(outs), 40) + 24;
            (LEAD + bw + OUT, bh + 4, 2 + 24 + (bh - 24) / 2)
        }
    };
    Geometry {
        w,
        h,
        inputs: spread(ins, 0, mid),
        outputs: spread(outs, w, mid),
    }
}

fn line(pts: Vec<Pt>) -> Item {
    Item::Draw(Prim::Line { pts, dashed: false })
}

fn text(at: Pt, s: impl Into<String>, size: u8, anchor: Anchor) -> Item {
    Item::Draw(Prim::Text {
        at,
        text: s.into(),
        size,
        anchor,
    })
}

fn shift(pts: &[Pt], (dx, dy): Pt) -> Vec<Pt> {
    pts.iter().map(|&(x, y)| (x + dx, y + dy)).collect()
}

/// Draws `n` with its box at `at`; returns the box.
pub fn draw(n: &Node, g: &Geometry, at: Pt, items: &mut Vec<Item>) -> Rect {
    let (x, y) = at;
    let bbox = Rect {
        x,
        y,
        w: g.w,
        h: g.h,
    };
    let ins = shift(&g.inputs, at);
    let outs = shift(&g.outputs, at);
    let mut ports = ins.clone();
    ports.extend(&outs);
    items.push(Item::Symbol {
        id: n.id.clone(),
        kind: kind_name(n),
        bbox,
        ports,
        title: n.label.clone(),
    });
    let mid = outs.first().or(ins.first()).map_or(y + g.h / 2, |p| p.1);
    // Input leads and their gains.
    let body_x = match body(n) {
        Body::Source | Body::Reference | Body::Recorder => x,
        _ => x + LEAD,
    };
    for (p, gain) in ins.iter().zip(&n.inputs) {
        if body_x > p.0 {
            items.push(line(vec![*p, (body_x, p.1)]));
        }
        if !gain.is_empty() && !matches!(body(n), Body::Instance(_)) {
            items.push(text(
                (p.0 + 2, p.1 - 6),
                gain.clone(),
                NOTE_PX,
                Anchor::Start,
            ));
        }
    }
    let id_px = ID_PX;
    match body(n) {
        Body::Integrator => {
            let top = y + TOP + 6;
            let bh = g.h - TOP - 6 - 14;
            let bar = body_x + 10;
            let tip = bar + 52;
            items.push(Item::Draw(Prim::Polygon {
                pts: vec![
                    (body_x, top),
                    (bar, top),
                    (bar, top + bh),
                    (body_x, top + bh),
                ],
                solid: false,
            }));
            items.push(Item::Draw(Prim::Polygon {
                pts: vec![(bar, top), (tip, mid), (bar, top + bh)],
                solid: false,
            }));
            // The IC input enters the integrating bar from above.
            let icx = body_x + 5;
            items.push(line(vec![(icx, top), (icx, top - 6)]));
            if let Some(ic) = n.notes.first() {
                items.push(text(
                    (icx - 2, y + TOP / 2),
                    ic.clone(),
                    NOTE_PX,
                    Anchor::Start,
                ));
            }
            if let Some(k0) = n.notes.get(1) {
                items.push(text(
                    (bar, top + bh + 7),
                    k0.clone(),
                    NOTE_PX,
                    Anchor::Start,
                ));
            }
            items.push(text((bar + 18, mid), n.id.clone(), id_px, Anchor::Middle));
            items.push(line(vec![(tip, mid), (x + g.w, mid)]));
        }
        Body::Amplifier(tw) => {
            let bh = g.h - TOP - 4;
            let top = y + TOP;
            let tip = body_x + tw;
            items.push(Item::Draw(Prim::Polygon {
                pts: vec![(body_x, top), (tip, mid), (body_x, top + bh)],
                solid: false,
            }));
            items.push(text(
                (body_x + tw * 2 / 5, mid),
                n.id.clone(),
                id_px,
                Anchor::Middle,
            ));
            let mark = match &n.sym {
                Sym::Element(Kind::Abs) => Some("|x|"),
                _ => None,
            };
            if let Some(m) = mark {
                items.push(text((body_x + 4, top + 4), m, NOTE_PX, Anchor::Start));
            }
            if let Some(note) = n.notes.first() {
                items.push(text(
                    (body_x, y + TOP / 2),
                    note.clone(),
                    NOTE_PX,
                    Anchor::Start,
                ));
            }
            items.push(line(vec![(tip, mid), (x + g.w, mid)]));
        }
        Body::Pot => {
            let cx = body_x + 15;
            items.push(Item::Draw(Prim::Circle {
                c: (cx, mid),
                r: 15,
                solid: false,
            }));
            items.push(text((cx, mid), n.id.clone(), 10, Anchor::Middle));
            if let Some(s) = n.notes.first() {
                items.push(text((cx, y + TOP / 2), s.clone(), NOTE_PX, Anchor::Middle));
            }
            items.push(line(vec![(cx + 15, mid), (x + g.w, mid)]));
        }
        Body::Boxed(bw) => {
            let bh = g.h - TOP - 14;
            let top = y + TOP;
            let r = Rect {
                x: body_x,
                y: top,
                w: bw,
                h: bh,
            };
            items.push(Item::Draw(Prim::Polygon {
                pts: vec![
                    (r.x, r.y),
                    (r.right(), r.y),
                    (r.right(), r.bottom()),
                    (r.x, r.bottom()),
                ],
                solid: false,
            }));
            items.push(text(
                (body_x + bw / 2, y + TOP / 2),
                n.id.clone(),
                id_px,
                Anchor::Middle,
            ));
            boxed_mark(n, r, items);
            if let Some(note) = n.notes.first() {
                items.push(text(
                    (body_x + bw / 2, r.bottom() + 7),
                    note.clone(),
                    NOTE_PX,
                    Anchor::Middle,
                ));
            }
            for p in &outs {
                items.push(line(vec![(r.right(), p.1), *p]));
            }
        }
        Body::Source => {
            let cx = x + g.w - OUT - 14;
            items.push(Item::Draw(Prim::Circle {
                c: (cx, mid),
                r: 14,
                solid: false,
            }));
            items.push(line(wave(n, (cx, mid))));
            items.push(text((cx, y + TOP / 2), n.id.clone(), id_px, Anchor::Middle));
            if let Some(note) = n.notes.first() {
                items.push(text(
                    (x + g.w / 2, mid + 14 + 7),
                    note.clone(),
                    NOTE_PX,
                    Anchor::Middle,
                ));
            }
            items.push(line(vec![(cx + 14, mid), (x + g.w, mid)]));
        }
        Body::Reference => {
            let s = if matches!(n.sym, Sym::Reference(v) if v > 0) {
                "+REF"
            } else {
                "−REF"
            };
            items.push(text((x + 15, mid), s, 10, Anchor::Middle));
            items.push(Item::Draw(Prim::Circle {
                c: (x + 33, mid),
                r: 3,
                solid: false,
            }));
            items.push(line(vec![(x + 36, mid), (x + g.w, mid)]));
        }
        Body::Recorder => {
            items.push(line(vec![(x, mid), (x + 10, mid)]));
            items.push(Item::Draw(Prim::Circle {
                c: (x + 13, mid),
                r: 3,
                solid: true,
            }));
            items.push(text((x + 20, mid), n.id.clone(), id_px, Anchor::Start));
            for (k, note) in n.notes.iter().enumerate() {
                items.push(text(
                    (x + 20, mid + 13 + 11 * k as i32),
                    note.clone(),
                    NOTE_PX,
                    Anchor::Start,
                ));
            }
        }
        Body::Instance(bw) => {
            let r = Rect {
                x: body_x,
                y: y + 2,
                w: bw,
                h: g.h - 4,
            };
            items.push(Item::Draw(Prim::Polygon {
                pts: vec![
                    (r.x, r.y),
                    (r.right(), r.y),
                    (r.right(), r.bottom()),
                    (r.x, r.bottom()),
                ],
                solid: false,
            }));
            if let Sym::Instance { subcircuit, inside } = &n.sym {
                items.push(text(
                    (r.x + bw / 2, r.y + 9),
                    format!("{}: {subcircuit}", n.id),
                    id_px,
                    Anchor::Middle,
                ));
                items.push(text(
                    (r.x + bw / 2, r.y + 21),
                    inside.join(" "),
                    NOTE_PX,
                    Anchor::Middle,
                ));
            }
            for (p, name) in ins.iter().zip(&n.inputs) {
                items.push(text((r.x + 3, p.1), name.clone(), NOTE_PX, Anchor::Start));
            }
            for (p, name) in outs.iter().zip(&n.outputs) {
                items.push(line(vec![(r.right(), p.1), *p]));
                items.push(text(
                    (r.right() - 3, p.1),
                    name.clone(),
                    NOTE_PX,
                    Anchor::End,
                ));
            }
        }
    }
    items.push(Item::End);
    bbox
}

/// The mark inside a boxed symbol: ×, ÷, √, a curve, a switch.
fn boxed_mark(n: &Node, r: Rect, items: &mut Vec<Item>) {
    let c = (r.x + r.w / 2, r.y + r.h / 2);
    let mark = match &n.sym {
        Sym::Element(Kind::Multiplier) => "×",
        Sym::Element(Kind::Divider) => "÷",
        Sym::Element(Kind::Sqrt) => "√x",
        Sym::Element(Kind::TrackHold) => "T/H",
        Sym::Element(Kind::SampleHold) => "S/H",
        Sym::Element(Kind::Delay) => "e⁻ˢᵀ",
        Sym::Element(Kind::Lead) => "lead",
        Sym::Element(Kind::Comparator) => {
            // A relay contact changing over at zero.
            items.push(line(vec![
                (r.x + 8, c.1 + 8),
                (c.0, c.1 + 8),
                (c.0, c.1 - 8),
                (r.right() - 8, c.1 - 8),
            ]));
            return;
        }
        Sym::Element(Kind::Switch) => {
            items.push(Item::Draw(Prim::Circle {
                c: (r.x + 10, c.1),
                r: 2,
                solid: true,
            }));
            items.push(Item::Draw(Prim::Circle {
                c: (r.right() - 10, c.1 - 6),
                r: 2,
                solid: true,
            }));
            items.push(line(vec![(r.x + 10, c.1), (r.right() - 12, c.1 - 12)]));
            return;
        }
        Sym::Element(Kind::Function | Kind::Dfg) => {
            items.push(line(sketch(&n.curve, r)));
            return;
        }
        _ => "?",
    };
    let size = if mark.chars().count() > 1 { 11 } else { 20 };
    items.push(text(c, mark, size, Anchor::Middle));
}

/// A curve scaled into a box, with a margin.
fn sketch(curve: &[(f64, f64)], r: Rect) -> Vec<Pt> {
    let finite: Vec<(f64, f64)> = curve
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    if finite.len() < 2 {
        return vec![(r.x + 6, r.y + r.h / 2), (r.right() - 6, r.y + r.h / 2)];
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in &finite {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let sx = if x1 > x0 {
        f64::from(r.w - 12) / (x1 - x0)
    } else {
        0.0
    };
    let sy = if y1 > y0 {
        f64::from(r.h - 12) / (y1 - y0)
    } else {
        0.0
    };
    finite
        .iter()
        .map(|&(x, y)| {
            (
                r.x + 6 + ((x - x0) * sx).round() as i32,
                r.bottom() - 6 - ((y - y0) * sy).round() as i32,
            )
        })
        .collect()
}

/// A source's waveform inside its circle.
fn wave(n: &Node, (cx, cy): Pt) -> Vec<Pt> {
    match &n.sym {
        Sym::Element(Kind::Sine) => (0..=16)
            .map(|k| {
                let t = f64::from(k) / 16.0;
                (
                    cx - 9 + (18.0 * t).round() as i32,
                    cy - (7.0 * (t * std::f64::consts::TAU).sin()).round() as i32,
                )
            })
            .collect(),
        Sym::Element(Kind::Step) => vec![
            (cx - 9, cy + 6),
            (cx - 1, cy + 6),
            (cx - 1, cy - 6),
            (cx + 9, cy - 6),
        ],
        Sym::Element(Kind::Ramp) => vec![(cx - 9, cy + 6), (cx - 3, cy + 6), (cx + 9, cy - 7)],
        _ => vec![
            (cx - 9, cy),
            (cx - 6, cy - 5),
            (cx - 3, cy + 4),
            (cx, cy - 7),
            (cx + 3, cy + 6),
            (cx + 6, cy - 3),
            (cx + 9, cy),
        ],
    }
}

/// The symbol's kind, for the SVG's `class` and the DOT label.
pub fn kind_name(n: &Node) -> &'static str {
    match &n.sym {
        Sym::Element(k) => k.spec().keyword,
        Sym::Recorder => "record",
        Sym::Reference(_) => "reference",
        Sym::Instance { .. } => "instance",
    }
}
