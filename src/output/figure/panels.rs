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
