//! A scene as SVG text: each symbol a `<g class="symbol">` with its id, kind, box and ports
//! as data attributes (and its label as a tooltip), each cord a `<polyline class="wire">`
//! naming the ports it joins.

use super::scene::{Anchor, Item, Prim, Pt, Scene};
use std::fmt::Write;

const INK: &str = "#222";

pub fn write(s: &Scene) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="DejaVu Sans, Verdana, sans-serif">"#,
        w = s.width,
        h = s.height
    );
    let _ = writeln!(
        o,
        r#"<rect x="0" y="0" width="{}" height="{}" fill="white"/>"#,
        s.width, s.height
    );
    let _ = writeln!(
        o,
        r#"<g fill="white" stroke="{INK}" stroke-width="1.4" stroke-linejoin="round">"#
    );
    for item in &s.items {
        match item {
            Item::Symbol {
                id,
                kind,
                bbox,
                ports,
                title,
            } => {
                let _ = write!(
                    o,
                    r#"<g class="symbol {kind}" data-id="{}" data-bbox="{} {} {} {}" data-ports="{}">"#,
                    esc(id),
                    bbox.x,
                    bbox.y,
                    bbox.w,
                    bbox.h,
                    points(ports)
                );
                if let Some(t) = title {
                    let _ = write!(o, "<title>{}</title>", esc(t));
                }
                o.push('\n');
            }
            Item::End => o.push_str("</g>\n"),
            Item::Wire {
                from,
                to,
                pts,
                dashed,
            } => {
                let _ = writeln!(
                    o,
                    r#"<polyline class="wire" data-from="{}" data-to="{}" fill="none" stroke-width="1.1"{} points="{}"/>"#,
                    esc(from),
                    esc(to),
                    if *dashed {
                        r#" stroke-dasharray="5 3""#
                    } else {
                        ""
                    },
                    points(pts)
                );
            }
            Item::Draw(p) => prim(&mut o, p),
        }
    }
    o.push_str("</g>\n</svg>\n");
    o
}

fn prim(o: &mut String, p: &Prim) {
    let _ = match p {
        Prim::Line { pts, dashed } => writeln!(
            o,
            r#"<polyline fill="none"{} points="{}"/>"#,
            if *dashed {
                r#" stroke-dasharray="5 3""#
            } else {
                ""
            },
            points(pts)
        ),
        Prim::Polygon { pts, solid } => writeln!(
            o,
            r#"<polygon{} points="{}"/>"#,
            if *solid { fill_ink() } else { "" },
            points(pts)
        ),
        Prim::Circle { c, r, solid } => writeln!(
            o,
            r#"<circle cx="{}" cy="{}" r="{r}"{}/>"#,
            c.0,
            c.1,
            if *solid { fill_ink() } else { "" }
        ),
        Prim::Frame { rect, dashed } => writeln!(
            o,
            r##"<rect class="group" x="{}" y="{}" width="{}" height="{}" fill="none" stroke="#888" stroke-width="1"{}/>"##,
            rect.x,
            rect.y,
            rect.w,
            rect.h,
            if *dashed {
                r#" stroke-dasharray="6 4""#
            } else {
                ""
            }
        ),
        Prim::Text {
            at,
            text,
            size,
            anchor,
        } => {
            let a = match anchor {
                Anchor::Start => "start",
                Anchor::Middle => "middle",
                Anchor::End => "end",
            };
            // The baseline of a centred line of text: about 0.35 em below its middle.
            let base = at.1 + (f64::from(*size) * 0.35).round() as i32;
            writeln!(
                o,
                r#"<text x="{}" y="{base}" font-size="{size}" text-anchor="{a}" fill="{INK}" stroke="none">{}</text>"#,
                at.0,
                esc(text)
            )
        }
    };
}

fn fill_ink() -> &'static str {
    r##" fill="#222""##
}

fn points(pts: &[Pt]) -> String {
    let mut s = String::new();
    for (i, p) in pts.iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        let _ = write!(s, "{},{}", p.0, p.1);
    }
    s
}

fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            _ => o.push(c),
        }
    }
    o
}
