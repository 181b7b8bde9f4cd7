//! What a diagram is drawn with: a list of primitives in integer pixels, written as SVG
//! (`svg.rs`) or painted into a bitmap (`output::diagram`). Integer coordinates keep the
//! output the same bytes for the same patch.

/// A point in pixels, y downwards.
pub type Pt = (i32, i32);

/// An axis-aligned box: left, top, width, height.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    pub x: i32,
    pub y: i32,
    pub w: i32,
    pub h: i32,
}

impl Rect {
    pub fn right(&self) -> i32 {
        self.x + self.w
    }
    pub fn bottom(&self) -> i32 {
        self.y + self.h
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    Start,
    Middle,
    End,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Prim {
    /// An open polyline.
    Line {
        pts: Vec<Pt>,
        dashed: bool,
    },
    /// A closed outline, filled white (or ink when `solid`).
    Polygon {
        pts: Vec<Pt>,
        solid: bool,
    },
    Circle {
        c: Pt,
        r: i32,
        solid: bool,
    },
    /// An outline only; `dashed` for group frames.
    Frame {
        rect: Rect,
        dashed: bool,
    },
    /// Text whose vertical centre is at `at.1`.
    Text {
        at: Pt,
        text: String,
        size: u8,
        anchor: Anchor,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// Starts a symbol: its id, its box (labels included) and its ports; the primitives up to
    /// the matching `End` draw it.
    Symbol {
        id: String,
        kind: &'static str,
        bbox: Rect,
        ports: Vec<Pt>,
        title: Option<String>,
    },
    End,
    /// A patch cord from an output port to an input port.
    Wire {
        from: String,
        to: String,
        pts: Vec<Pt>,
        dashed: bool,
    },
    Draw(Prim),
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    pub width: i32,
    pub height: i32,
    pub items: Vec<Item>,
}

/// Width of `text` at `size` px: a fixed per-character estimate (DejaVu Sans averages about
/// 0.6 em), so layout does not depend on font loading.
pub fn text_width(text: &str, size: u8) -> i32 {
    (text.chars().count() as f64 * f64::from(size) * 0.62).ceil() as i32
}
