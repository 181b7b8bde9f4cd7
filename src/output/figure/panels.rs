//! The one layout of a chart: the title and legend, then panels stacked over a shared x
//! axis, a band each; the last band runs to the foot of the figure and so also holds the x
//! axis. Strip charts, frequency responses, root loci and measures are all drawn by it.

use super::legend::Legend;
use super::paper::{
    caption, frame, guide, markers, page, paper, pen_line, x_axis_text, y_axis_text, BOTTOM_MARGIN,
    CAPTION_H, FRAME, LEFT_MARGIN, RIGHT_MARGIN, TITLE_H, WIDTH, X_AXIS_H, Y_LABEL_W, ZERO_LINE,
};
use super::pen::Pen;
use super::scale::Scale;
use super::{Drawing, Drawn};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

/// A figure of panels over a shared x axis, under a title and an optional legend; everything
/// needed to draw, checked and measured before any backend exists.
pub(crate) struct Panels {
    pub(crate) title: String,
    pub(crate) legend: Legend,
    pub(crate) x: Scale,
    pub(crate) x_desc: String,
    pub(crate) panels: Vec<Panel>,
}

/// One band of a [`Panels`] figure: its own y axis and what it draws.
pub(crate) struct Panel {
    pub(crate) height: u32,
    pub(crate) y: Scale,
    pub(crate) y_desc: String,
    /// How many bold lines plotters aims for along y.
    pub(crate) y_labels: usize,
    /// Text above the plotting area's top left corner.
    pub(crate) caption: Option<String>,
    /// Draw the line Re s = 0 (the s-plane's imaginary axis).
    pub(crate) imaginary_axis: bool,
    /// Names in place of the y axis's numbers, at these heights (a lamp strip's rows).
    pub(crate) y_names: Vec<(f64, String)>,
    pub(crate) layers: Vec<Layer>,
}

/// What a panel draws, in order.
pub(crate) enum Layer {
    /// Pen lines through runs of points. `thinned`: in SVG each run keeps only its share of
    /// the plotting area's pixel columns in points (see `decimate`), for lines of many samples.
    Line {
        runs: Vec<Vec<(f64, f64)>>,
        colour: RGBColor,
        thinned: bool,
    },
    /// A thin straight line.
    Thin(Vec<(f64, f64)>, RGBColor),
    /// Markers.
    Dots(Vec<(f64, f64)>, RGBColor),
    /// Filled rectangles, each by two opposite corners.
    Bars(Vec<[(f64, f64); 2]>, RGBColor),
    /// Points marked ×, or ○, as a root locus marks its first and last settings' roots.
    Marks(Vec<(f64, f64)>, Mark, RGBColor),
    /// Arrowheads at the first point of each pair, pointing towards the second.
    Arrows(Vec<((f64, f64), (f64, f64))>, RGBColor),
    /// Text beside a point (to its right, or to its left when it would leave the paper).
    Note((f64, f64), String, RGBColor),
}

/// The shape of a [`Layer::Marks`] marker.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Mark {
    Cross,
    Ring,
}

impl Panel {
    pub(crate) fn new(height: u32, y: Scale, y_desc: &str, layers: Vec<Layer>) -> Self {
        Panel {
            height,
            y,
            y_desc: y_desc.to_string(),
            y_labels: 6,
            caption: None,
            imaginary_axis: false,
            y_names: Vec::new(),
            layers,
        }
    }
}

impl Panels {
    fn draw_panel<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        pen: &Pen,
        panel: &Panel,
        band: &DrawingArea<DB, Shift>,
        bottom: bool,
    ) -> Drawn<DB> {
        let (x, y) = (&self.x, &panel.y);
        let mut chart = ChartBuilder::on(band)
            .margin_left(LEFT_MARGIN)
            .margin_right(RIGHT_MARGIN)
            .margin_top(CAPTION_H)
            .x_label_area_size(if bottom { X_AXIS_H } else { 0 })
            .y_label_area_size(Y_LABEL_W)
            .build_cartesian_2d(x.clone(), y.clone())?;

        let (x_ticks, y_ticks) = paper(&mut chart, 12, panel.y_labels)?;
        if !y.is_log() && y.inside(0.0) {
            guide(&mut chart, (x.lo(), 0.0), (x.hi(), 0.0), ZERO_LINE)?;
        }
        if panel.imaginary_axis && x.inside(0.0) {
            guide(&mut chart, (0.0, y.lo()), (0.0, y.hi()), FRAME)?;
        }
        let plot_w = chart.plotting_area().dim_in_pixel().0 as usize;
        for layer in &panel.layers {
            match layer {
                Layer::Line {
                    runs,
                    colour,
                    thinned,
                } => {
                    let total: usize = runs.iter().map(Vec::len).sum();
                    for run in runs {
                        // Each stretch gets its share of the plot's width in points.
                        let share = (plot_w.max(1) * run.len()).div_ceil(total.max(1));
                        let share = thinned.then_some(share);
                        pen_line(root, &mut chart, pen, run, *colour, share)?;
                    }
                }
                Layer::Thin(points, colour) => {
                    chart.draw_series(std::iter::once(PathElement::new(
                        points.clone(),
                        colour.stroke_width(1),
                    )))?;
                }
                Layer::Dots(points, colour) => markers(&mut chart, points, *colour)?,
                Layer::Bars(bars, colour) => {
                    let style = colour.filled();
                    chart.draw_series(bars.iter().map(|&b| Rectangle::new(b, style)))?;
                }
                Layer::Marks(points, mark, colour) => {
                    for p in points.iter().filter(|p| in_view(x, y, p)) {
                        let c = chart.backend_coord(p);
                        draw_mark(root, c, *mark, *colour)?;
                    }
                }
                Layer::Arrows(pairs, colour) => {
                    for (a, b) in pairs.iter().filter(|(a, _)| in_view(x, y, a)) {
                        let (p, q) = (chart.backend_coord(a), chart.backend_coord(b));
                        arrowhead(root, p, q, *colour)?;
                    }
                }
                Layer::Note(at, text, colour) if in_view(x, y, at) => {
                    let (px, py) = chart.backend_coord(at);
                    let right = chart.plotting_area().get_pixel_range().0.end;
                    let w = super::pen::text_width(text, TICK_PX_NOTE) as i32;
                    let (tx, h) = if px + 10 + w < right {
                        (px + 10, HPos::Left)
                    } else {
                        (px - 10, HPos::Right)
                    };
                    pen.text(root, text, (tx, py), TICK_PX_NOTE, *colour, h, VPos::Center)?;
                }
                Layer::Note(..) => {}
            }
        }
        frame(&mut chart)?;

        // Text, in the figure's pixel coordinates.
        let desc_x = band.get_base_pixel().0 + LEFT_MARGIN as i32;
        let (y_ticks, labels) = if panel.y_names.is_empty() {
            let labels = y.labels(&y_ticks);
            (y_ticks, labels)
        } else {
            panel.y_names.iter().cloned().unzip()
        };
        y_axis_text(root, pen, &chart, &y_ticks, &labels, &panel.y_desc, desc_x)?;
        if bottom {
            let labels = x.labels(&x_ticks);
            x_axis_text(root, pen, &chart, &x_ticks, &labels, &self.x_desc)?;
        }
        if let Some(text) = &panel.caption {
            caption(root, pen, &chart, band, text)?;
        }
        Ok(())
    }
}

/// Size of a note's text.
const TICK_PX_NOTE: f64 = 14.0;
/// Half the size of a × or ○ marker, and an arrowhead's length, in pixels.
const MARK_R: i32 = 6;
const ARROW_LEN: f64 = 11.0;

fn in_view(x: &Scale, y: &Scale, p: &(f64, f64)) -> bool {
    let within = |s: &Scale, v: f64| s.lo() <= v && v <= s.hi();
    within(x, p.0) && within(y, p.1)
}

/// A × or ○ of two pixels' pen at pixel `c`.
pub(crate) fn draw_mark<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: (i32, i32),
    mark: Mark,
    colour: RGBColor,
) -> Drawn<DB> {
    let style = colour.stroke_width(2);
    let r = MARK_R;
    match mark {
        Mark::Cross => {
            root.draw(&PathElement::new(
                vec![(c.0 - r, c.1 - r), (c.0 + r, c.1 + r)],
                style,
            ))?;
            root.draw(&PathElement::new(
                vec![(c.0 - r, c.1 + r), (c.0 + r, c.1 - r)],
                style,
            ))
        }
        Mark::Ring => {
            root.draw(&Circle::new(c, r as u32, style))?;
            root.draw(&Circle::new(c, r as u32 - 1, colour.stroke_width(1)))
        }
    }
}

/// A filled arrowhead with its tip just beyond pixel `p`, pointing from `p` towards `q`
/// (nothing when they are the same pixel).
pub(crate) fn arrowhead<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    p: (i32, i32),
    q: (i32, i32),
    colour: RGBColor,
) -> Drawn<DB> {
    let (dx, dy) = ((q.0 - p.0) as f64, (q.1 - p.1) as f64);
    let n = dx.hypot(dy);
    if n < 0.5 {
        return Ok(());
    }
    let (ux, uy) = (dx / n, dy / n);
    let tip = (
        p.0 as f64 + ux * ARROW_LEN / 2.0,
        p.1 as f64 + uy * ARROW_LEN / 2.0,
    );
    let back = (tip.0 - ux * ARROW_LEN, tip.1 - uy * ARROW_LEN);
    let half = ARROW_LEN * 0.45;
    let pts = [
        tip,
        (back.0 - uy * half, back.1 + ux * half),
        (back.0 + uy * half, back.1 - ux * half),
    ];
    let pts: Vec<(i32, i32)> = pts
        .iter()
        .map(|&(a, b)| (a.round() as i32, b.round() as i32))
        .collect();
    root.draw(&Polygon::new(pts, colour.filled()))
}

impl Drawing for Panels {
    fn size(&self) -> (u32, u32) {
        let panels: u32 = self.panels.iter().map(|p| p.height).sum();
        let h = TITLE_H + self.legend.height() + panels + X_AXIS_H + BOTTOM_MARGIN;
        (WIDTH, h)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        pen: &Pen,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        page(root, pen, &self.title, &self.legend).map_err(e)?;

        // Band 0 is the title and legend, then one band per panel.
        let mut breaks = Vec::with_capacity(self.panels.len());
        let mut top = TITLE_H + self.legend.height();
        for p in &self.panels {
            breaks.push(top);
            top += p.height;
        }
        let bands = root.split_by_breakpoints::<u32, u32, _, _>([], &breaks);
        let n = self.panels.len();
        for (i, (panel, band)) in self.panels.iter().zip(bands.iter().skip(1)).enumerate() {
            let bottom = i + 1 == n;
            let band = if bottom {
                band.margin(0, BOTTOM_MARGIN, 0, 0)
            } else {
                band.clone()
            };
            self.draw_panel(root, pen, panel, &band, bottom)
                .map_err(e)?;
        }
        Ok(())
    }
}
