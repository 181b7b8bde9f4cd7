//! The [`Pen`]: text in the bundled DejaVu Sans, glyph by glyph in a bitmap, and the font's
//! metrics.

use super::Drawn;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, FontTransform};
use std::sync::OnceLock;

pub(crate) const FONT: &str = "sans-serif";
static DEJAVU: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");

pub(crate) fn register_fonts() -> Result<(), String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU).is_ok());
    if ok {
        Ok(())
    } else {
        Err("the bundled font assets/DejaVuSans.ttf could not be loaded".to_string())
    }
}

/// Draws text in the bundled font.
///
/// plotters 0.3.7's `ab_glyph` renderer drops each glyph's left side bearing when it
/// rasterises a string, so bitmap text comes out unevenly spaced ("p ot setting"). For the
/// bitmap backend the pen therefore draws one glyph at a time, each at its pen position plus
/// the bearing read from the font's own tables. SVG text is left to the viewer's renderer.
pub(crate) struct Pen {
    /// Drawing into a bitmap (rather than SVG).
    pub(crate) bitmap: bool,
    metrics: Option<&'static ttf::Metrics>,
}

impl Pen {
    pub(crate) fn new(bitmap: bool) -> Self {
        Pen {
            bitmap,
            metrics: if bitmap { ttf::dejavu() } else { None },
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub(crate) fn text<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        text: &str,
        at: (i32, i32),
        size: f64,
        color: RGBColor,
        h: HPos,
        v: VPos,
    ) -> Drawn<DB> {
        self.draw(area, text, at, size, color, (h, v), false)
    }

    /// Text reading upwards, its top edge at `at.0`, centred on `at.1`.
    pub(crate) fn vertical<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        text: &str,
        at: (i32, i32),
        size: f64,
        color: RGBColor,
    ) -> Drawn<DB> {
        self.draw(area, text, at, size, color, (HPos::Center, VPos::Top), true)
    }

    /// Text standing on the baseline `at.1` (in a bitmap glyph by glyph, as `text` does).
    pub(crate) fn on_baseline<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        text: &str,
        (x, y): (i32, i32),
        size: f64,
        color: RGBColor,
        h: HPos,
    ) -> Drawn<DB> {
        let font = (FONT, size).into_font();
        let Some(metrics) = self.metrics else {
            return area.draw(&Text::new(
                text.to_string(),
                (x, y),
                font.color(&color).pos(Pos::new(h, VPos::Bottom)),
            ));
        };
        let width = |s: &str| advance(s, size);
        let start = match h {
            HPos::Left => 0,
            HPos::Center => -width(text) / 2,
            HPos::Right => -width(text),
        };
        // Hung from the top, ab_glyph puts every glyph's baseline half the size below it.
        let top = y - (size / 2.0).round() as i32;
        let style = font.color(&color).pos(Pos::new(HPos::Left, VPos::Top));
        for (i, c) in text.char_indices() {
            if c.is_whitespace() {
                continue;
            }
            let along = start + width(&text[..i]) + metrics.x_min_px(c, size);
            area.draw(&Text::new(c.to_string(), (x + along, top), style.clone()))?;
        }
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        text: &str,
        (x, y): (i32, i32),
        size: f64,
        color: RGBColor,
        (h, v): (HPos, VPos),
        upwards: bool,
    ) -> Drawn<DB> {
        if text.is_empty() {
            return Ok(());
        }
        let font = (FONT, size).into_font();
        let font = if upwards {
            font.transform(FontTransform::Rotate270)
        } else {
            font
        };
        let style = font.color(&color);
        let Some(metrics) = self.metrics else {
            return area.draw(&Text::new(
                text.to_string(),
                (x, y),
                style.pos(Pos::new(h, v)),
            ));
        };
        let width = |s: &str| advance(s, size);
        let start = match h {
            HPos::Left => 0,
            HPos::Center => -width(text) / 2,
            HPos::Right => -width(text),
        };
        let style = style.pos(Pos::new(HPos::Left, v));
        for (i, c) in text.char_indices() {
            if c.is_whitespace() {
                continue;
            }
            let along = start + width(&text[..i]) + metrics.x_min_px(c, size);
            let at = if upwards {
                (x, y - along)
            } else {
                (x + along, y)
            };
            area.draw(&Text::new(c.to_string(), at, style.clone()))?;
        }
        Ok(())
    }
}

/// The advance width of `text` in pixels, as plotters lays it out (kerning included).
fn advance(text: &str, size: f64) -> i32 {
    match (FONT, size).into_font().layout_box(text) {
        Ok(((x0, _), (x1, _))) => x1 - x0,
        Err(_) => (text.chars().count() as f64 * size * 0.6) as i32,
    }
}

/// Width of `text` in the bundled font, or a generous estimate if it cannot be measured.
pub(crate) fn text_width(text: &str, size: f64) -> u32 {
    if register_fonts().is_ok() {
        if let Ok((w, _)) = (FONT, size).into_font().box_size(text) {
            return w;
        }
    }
    (text.chars().count() as f64 * size * 0.7) as u32
}

/// Glyph left edges of the bundled font, read with `ab_glyph` (the font crate plotters uses).
mod ttf {
    use ab_glyph::{Font, FontRef};
    use std::sync::OnceLock;

    pub struct Metrics {
        font: FontRef<'static>,
    }

    pub fn dejavu() -> Option<&'static Metrics> {
        static METRICS: OnceLock<Option<Metrics>> = OnceLock::new();
        METRICS
            .get_or_init(|| {
                FontRef::try_from_slice(super::DEJAVU)
                    .ok()
                    .map(|font| Metrics { font })
            })
            .as_ref()
    }

    impl Metrics {
        /// Where `c`'s outline starts, in whole pixels from its pen position, at `size` px,
        /// scaled as `ab_glyph` scales (pixel height / (ascent − descent)).
        pub fn x_min_px(&self, c: char, size: f64) -> i32 {
            let id = self.font.glyph_id(c);
            if id.0 == 0 {
                return 0; // not in the font
            }
            let x_min = self.font.outline(id).map_or(0.0, |o| o.bounds.min.x);
            (x_min * size as f32 / self.font.height_unscaled()).floor() as i32
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glyph_left_edges_come_from_the_bundled_font() {
        let m = ttf::dejavu().expect("DejaVu Sans parses");
        // At 2384 px (ascent - descent in font units) pixels are font units.
        assert_eq!(m.x_min_px('A', 2384.0), 16);
        assert_eq!(m.x_min_px('o', 2384.0), 113);
        assert_eq!(m.x_min_px('j', 2384.0), -37);
        assert_eq!(m.x_min_px(' ', 2384.0), 0);
        assert_eq!(m.x_min_px('\u{10FFFD}', 2384.0), 0); // not in the font
        assert_eq!(m.x_min_px('o', 15.0), 0);
    }
}
