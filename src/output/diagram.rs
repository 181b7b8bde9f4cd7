//! A circuit diagram's scene painted as PNG, through the plots' renderer: plotters' bitmap
//! backend with the bundled DejaVu Sans and the same glyph-by-glyph pen.

use super::figure::{self, Drawing, Format, Pen, INK};
use crate::diagram::scene::{Anchor, Item, Prim, Scene};
use crate::error::Error;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::HPos;

/// The diagram as PNG bytes; one too large for a bitmap is refused (SVG has no limit).
pub fn png(scene: &Scene) -> Result<Vec<u8>, Error> {
    let (w, h) = (i64::from(scene.width), i64::from(scene.height));
    if w > MAX_SIDE || h > MAX_SIDE || w * h > MAX_PIXELS {
        return Err(Error::Input(format!(
            "the diagram is {w} × {h} pixels, beyond what a PNG is drawn at ({MAX_SIDE} pixels a \
             side, {} million in all); write it as SVG (-o FILE.svg), which has no such limit",
            MAX_PIXELS / 1_000_000
        )));
    }
    figure::bytes(Format::Png, &Painted(scene))
        .map_err(|problem| Error::output("the diagram", problem))
}

struct Painted<'a>(&'a Scene);

/// The largest bitmap drawn: 3 bytes a pixel, so at most 120 MB in memory.
const MAX_SIDE: i64 = 20_000;
const MAX_PIXELS: i64 = 40_000_000;

impl Drawing for Painted<'_> {
    fn size(&self) -> (u32, u32) {
        let side = |v: i32| v.max(1) as u32;
        (side(self.0.width), side(self.0.height))
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        pen: &Pen,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let ink = ShapeStyle::from(INK).stroke_width(1);
        let wire = ShapeStyle::from(INK).stroke_width(1);
        for item in &self.0.items {
            match item {
                Item::Symbol { .. } | Item::End => {}
                Item::Wire { pts, dashed, .. } => {
                    if *dashed {
                        root.draw(&DashedPathElement::new(pts.clone(), 5, 3, wire))
                            .map_err(e)?;
                    } else {
                        root.draw(&PathElement::new(pts.clone(), wire)).map_err(e)?;
                    }
                }
                Item::Draw(p) => match p {
                    Prim::Line { pts, dashed } => {
                        if *dashed {
                            root.draw(&DashedPathElement::new(pts.clone(), 5, 3, ink))
                                .map_err(e)?;
                        } else {
                            root.draw(&PathElement::new(pts.clone(), ink)).map_err(e)?;
                        }
                    }
                    Prim::Polygon { pts, solid } => {
                        root.draw(&Polygon::new(
                            pts.clone(),
                            if *solid { INK.filled() } else { WHITE.filled() },
                        ))
                        .map_err(e)?;
                        let mut closed = pts.clone();
                        closed.extend(pts.first().copied());
                        root.draw(&PathElement::new(closed, ink)).map_err(e)?;
                    }
                    Prim::Circle { c, r, solid } => {
                        let r = (*r).max(1) as u32;
                        root.draw(&Circle::new(
                            *c,
                            r,
                            if *solid { INK.filled() } else { WHITE.filled() },
                        ))
                        .map_err(e)?;
                        root.draw(&Circle::new(*c, r, ink)).map_err(e)?;
                    }
                    Prim::Frame { rect, dashed } => {
                        let grey = ShapeStyle::from(RGBColor(136, 136, 136)).stroke_width(1);
                        let pts = vec![
                            (rect.x, rect.y),
                            (rect.right(), rect.y),
                            (rect.right(), rect.bottom()),
                            (rect.x, rect.bottom()),
                            (rect.x, rect.y),
                        ];
                        if *dashed {
                            root.draw(&DashedPathElement::new(pts, 6, 4, grey))
                                .map_err(e)?;
                        } else {
                            root.draw(&PathElement::new(pts, grey)).map_err(e)?;
                        }
                    }
                    Prim::Text {
                        at,
                        text,
                        size,
                        anchor,
                    } => {
                        let h = match anchor {
                            Anchor::Start => HPos::Left,
                            Anchor::Middle => HPos::Center,
                            Anchor::End => HPos::Right,
                        };
                        // The baseline of a centred line: about 0.35 em below its middle.
                        let base = (at.0, at.1 + (f64::from(*size) * 0.35).round() as i32);
                        pen.on_baseline(root, text, base, f64::from(*size), INK, h)
                            .map_err(e)?;
                    }
                },
            }
        }
        Ok(())
    }
}
