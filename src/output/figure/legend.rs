//! Legends: entries laid out left to right under the title.

use super::panels::{arrowhead, draw_mark, Mark};
use super::paper::{
    INK, LEFT_MARGIN, LEGEND_PX, LEGEND_ROW_H, MARKER, RIGHT_MARGIN, TITLE_H, WIDTH, Y_LABEL_W,
};
use super::pen::{text_width, Pen};
use super::Drawn;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

/// How a legend entry shows what it names.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Swatch {
    /// A pen line.
    Line(RGBColor),
    /// A line through a marker.
    Marked(RGBColor),
    /// A marker alone.
    Dot(RGBColor),
    /// A filled block (a lamp strip's band).
    Block(RGBColor),
    /// A row of markers shading from the first colour to the second.
    Gradient(RGBColor, RGBColor),
    /// A × or ○ marker.
    Mark(Mark, RGBColor),
    /// An arrowhead pointing right.
    Arrow(RGBColor),
}

impl Swatch {
    fn width(&self) -> u32 {
        match self {
            Swatch::Line(_)
            | Swatch::Marked(_)
            | Swatch::Dot(_)
            | Swatch::Block(_)
            | Swatch::Mark(..)
            | Swatch::Arrow(_) => LEGEND_SWATCH,
            Swatch::Gradient(..) => 3 * LEGEND_SWATCH,
        }
    }
}

const LEGEND_SWATCH: u32 = 28;
const LEGEND_GAP: u32 = 28;

/// Legend entries laid out left to right under the title, wrapping within the figure width.
pub(crate) struct Legend {
    entries: Vec<(String, Swatch)>,
    rows: Vec<Vec<usize>>,
}

impl Legend {
    pub(crate) fn new(entries: Vec<(String, Swatch)>) -> Self {
        let avail = WIDTH - LEFT_MARGIN - Y_LABEL_W - RIGHT_MARGIN;
        let mut rows: Vec<Vec<usize>> = Vec::new();
        let mut used = 0;
        for (k, (l, swatch)) in entries.iter().enumerate() {
            let w = swatch.width() + 8 + text_width(l, LEGEND_PX) + LEGEND_GAP;
            match rows.last_mut() {
                Some(row) if used + w <= avail => {
                    row.push(k);
                    used += w;
                }
                _ => {
                    rows.push(vec![k]);
                    used = w;
                }
            }
        }
        Legend { entries, rows }
    }

    pub(crate) fn none() -> Self {
        Legend {
            entries: Vec::new(),
            rows: Vec::new(),
        }
    }

    pub(crate) fn height(&self) -> u32 {
        LEGEND_ROW_H * self.rows.len() as u32
    }

    /// Draws the legend in the band just under the title.
    pub(crate) fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        pen: &Pen,
    ) -> Drawn<DB> {
        let left = (LEFT_MARGIN + Y_LABEL_W) as i32;
        for (r, row) in self.rows.iter().enumerate() {
            let y = (TITLE_H + r as u32 * LEGEND_ROW_H + LEGEND_ROW_H / 2) as i32;
            let mut x = left;
            for &k in row {
                let (text, swatch) = &self.entries[k];
                let w = swatch.width() as i32;
                match *swatch {
                    Swatch::Line(c) | Swatch::Marked(c) => {
                        root.draw(&PathElement::new(
                            vec![(x, y), (x + w, y)],
                            c.stroke_width(3),
                        ))?;
                        if let Swatch::Marked(_) = swatch {
                            root.draw(&Circle::new((x + w / 2, y), MARKER, c.filled()))?;
                        }
                    }
                    Swatch::Block(c) => {
                        let h = MARKER as i32 + 2;
                        root.draw(&Rectangle::new([(x, y - h), (x + w, y + h)], c.filled()))?;
                    }
                    Swatch::Dot(c) => {
                        root.draw(&Circle::new((x + w / 2, y), MARKER, c.filled()))?;
                    }
                    Swatch::Mark(m, c) => draw_mark(root, (x + w / 2, y), m, c)?,
                    Swatch::Arrow(c) => arrowhead(root, (x + w / 2, y), (x + w, y), c)?,
                    Swatch::Gradient(a, b) => {
                        let n = 6;
                        for i in 0..n {
                            let t = i as f64 / (n - 1) as f64;
                            let mix = |p: u8, q: u8| (p as f64 + (q as f64 - p as f64) * t) as u8;
                            let c = RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2));
                            let cx = x + MARKER as i32 + i * (w - 2 * MARKER as i32) / (n - 1);
                            root.draw(&Circle::new((cx, y), MARKER, c.filled()))?;
                        }
                    }
                }
                x += w + 8;
                pen.text(root, text, (x, y), LEGEND_PX, INK, HPos::Left, VPos::Center)?;
                x += text_width(text, LEGEND_PX) as i32 + LEGEND_GAP as i32;
            }
        }
        Ok(())
    }
}
