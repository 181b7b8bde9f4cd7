//! The chart paper: layout in pixels, colours, the page with its title, the grid, frames,
//! guide lines, pen lines, markers and the axis text.

use super::legend::Legend;
use super::pen::Pen;
use super::scale::decimate;
use super::{Drawn, Plane};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use std::cell::RefCell;

// Layout, in pixels.
pub(crate) const WIDTH: u32 = 1000;
pub(crate) const TITLE_H: u32 = 48;
pub(crate) const LEGEND_ROW_H: u32 = 26;
/// Room under the bottom panel for the x tick labels and the x axis description.
pub(crate) const X_AXIS_H: u32 = 52;
/// Room above each panel's plotting area for its descriptive label.
pub(crate) const CAPTION_H: u32 = 22;
pub(crate) const Y_LABEL_W: u32 = 96;
pub(crate) const LEFT_MARGIN: u32 = 14;
pub(crate) const RIGHT_MARGIN: u32 = 28;
pub(crate) const BOTTOM_MARGIN: u32 = 10;

pub(crate) const TICK_PX: f64 = 13.0;
pub(crate) const DESC_PX: f64 = 15.0;
pub(crate) const LEGEND_PX: f64 = 15.0;

pub(crate) const INK: RGBColor = RGBColor(40, 40, 40);
pub(crate) const FRAME: RGBColor = RGBColor(120, 120, 120);
pub(crate) const ZERO_LINE: RGBColor = RGBColor(160, 160, 160);
const GRID_BOLD: RGBColor = RGBColor(200, 200, 200);
const GRID_LIGHT: RGBColor = RGBColor(234, 234, 234);

/// Trace colours: dark and distinct; the first is the single-run colour.
const PALETTE: [RGBColor; 8] = [
    RGBColor(20, 20, 20),
    RGBColor(190, 30, 30),
    RGBColor(25, 80, 190),
    RGBColor(0, 125, 60),
    RGBColor(135, 55, 165),
    RGBColor(195, 105, 0),
    RGBColor(0, 130, 140),
    RGBColor(115, 75, 40),
];

/// A root locus's crossing into the right half-plane.
pub(crate) const CROSSING: RGBColor = RGBColor(200, 0, 120);

/// A lit overload lamp (on a strip chart of one run; overlaid runs use their own colours).
pub(crate) const LAMP: RGBColor = RGBColor(230, 120, 0);

pub(crate) fn colour(run: usize) -> RGBColor {
    PALETTE[run % PALETTE.len()]
}

/// A colour along the gradient from the palette's blue (`t` = 0) to its red (`t` = 1).
pub(crate) fn gradient(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (a, b) = (PALETTE[2], PALETTE[1]);
    let mix = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * t).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A fresh page: white paper, the title and the legend — how every figure starts.
pub(crate) fn page<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pen: &Pen,
    text: &str,
    legend: &Legend,
) -> Drawn<DB> {
    root.fill(&WHITE)?;
    title(root, pen, text)?;
    legend.draw(root, pen)
}

/// The figure's title, centred along the top.
fn title<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, pen: &Pen, text: &str) -> Drawn<DB> {
    pen.text(
        root,
        text,
        (WIDTH as i32 / 2, 12),
        24.0,
        BLACK,
        HPos::Center,
        VPos::Top,
    )
}

/// Marker radius for plotted points.
pub(crate) const MARKER: u32 = 3;

/// The values of the bold grid lines along x and along y.
pub(crate) type Ticks = (Vec<f64>, Vec<f64>);

/// Draws the chart paper (light and bold grid lines and the axis lines with their tick
/// marks) and returns the values of the bold lines along x and along y, whose labels the
/// caller draws with the pen (see [`Pen`]).
pub(crate) fn paper<DB: DrawingBackend>(
    chart: &mut Plane<'_, DB>,
    x_labels: usize,
    y_labels: usize,
) -> Drawn<DB, Ticks> {
    // The mesh's label formatters see each bold grid line's value: they only record it here.
    let x_ticks = RefCell::new(Vec::new());
    let y_ticks = RefCell::new(Vec::new());
    let record_x = |v: &f64| {
        x_ticks.borrow_mut().push(*v);
        String::new()
    };
    let record_y = |v: &f64| {
        y_ticks.borrow_mut().push(*v);
        String::new()
    };
    chart
        .configure_mesh()
        .bold_line_style(GRID_BOLD.stroke_width(1))
        .light_line_style(GRID_LIGHT.stroke_width(1))
        .axis_style(FRAME.stroke_width(1))
        .x_labels(x_labels)
        .y_labels(y_labels)
        .max_light_lines(4)
        .x_label_formatter(&record_x)
        .y_label_formatter(&record_y)
        .draw()?;
    Ok((x_ticks.into_inner(), y_ticks.into_inner()))
}

/// Frames the plotting area.
pub(crate) fn frame<DB: DrawingBackend>(chart: &mut Plane<'_, DB>) -> Drawn<DB> {
    let (x, y) = (chart.x_range(), chart.y_range());
    chart.draw_series(std::iter::once(Rectangle::new(
        [(x.start, y.start), (x.end, y.end)],
        FRAME.stroke_width(1),
    )))?;
    Ok(())
}

/// A straight guide line across the paper (a zero line, an axis of the s-plane).
pub(crate) fn guide<DB: DrawingBackend>(
    chart: &mut Plane<'_, DB>,
    from: (f64, f64),
    to: (f64, f64),
    colour: RGBColor,
) -> Drawn<DB> {
    chart.draw_series(std::iter::once(PathElement::new(
        vec![from, to],
        colour.stroke_width(1),
    )))?;
    Ok(())
}

/// Draws a stretch of consecutive points as a pen line (a lone point as a dot). In SVG the
/// stretch is thinned to `share` pixel columns' worth of points when given (see [`decimate`]).
pub(crate) fn pen_line<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &mut Plane<'_, DB>,
    pen: &Pen,
    seg: &[(f64, f64)],
    colour: RGBColor,
    share: Option<usize>,
) -> Drawn<DB> {
    let style = colour.stroke_width(2);
    if seg.len() == 1 {
        chart.draw_series(std::iter::once(Circle::new(seg[0], 2, style.filled())))?;
    } else if pen.bitmap {
        // plotters widens a 2 px bitmap line into a polygon whose rounded corners
        // leave nubs along a curve; three 1 px passes, offset by a pixel, give an
        // even pen line.
        let mut pixels: Vec<(i32, i32)> = seg.iter().map(|p| chart.backend_coord(p)).collect();
        pixels.dedup();
        for (dx, dy) in [(0, 0), (1, 0), (0, 1)] {
            root.draw(&PathElement::new(
                pixels
                    .iter()
                    .map(|&(x, y)| (x + dx, y + dy))
                    .collect::<Vec<_>>(),
                colour.stroke_width(1),
            ))?;
        }
    } else {
        let points = match share {
            Some(share) => decimate(seg, share),
            None => seg.to_vec(),
        };
        chart.draw_series(LineSeries::new(points, style))?;
    }
    Ok(())
}

/// Filled markers at `points`.
pub(crate) fn markers<DB: DrawingBackend>(
    chart: &mut Plane<'_, DB>,
    points: &[(f64, f64)],
    colour: RGBColor,
) -> Drawn<DB> {
    chart.draw_series(
        points
            .iter()
            .map(|&p| Circle::new(p, MARKER, colour.filled())),
    )?;
    Ok(())
}

/// The labels of the y axis's bold lines, right-aligned beside the plotting area, and the
/// axis description reading upwards at `desc_x`.
pub(crate) fn y_axis_text<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pen: &Pen,
    chart: &Plane<'_, DB>,
    ticks: &[f64],
    labels: &[String],
    desc: &str,
    desc_x: i32,
) -> Drawn<DB> {
    let (px, py) = chart.plotting_area().get_pixel_range();
    let x0 = chart.x_range().start;
    for (v, label) in ticks.iter().zip(labels) {
        let (_, y) = chart.backend_coord(&(x0, *v));
        let at = (px.start - 8, y);
        pen.text(root, label, at, TICK_PX, INK, HPos::Right, VPos::Center)?;
    }
    let mid_y = (py.start + py.end) / 2;
    pen.vertical(root, desc, (desc_x, mid_y), DESC_PX, BLACK)
}

/// The labels of the x axis's bold lines under the plotting area, and the axis description.
pub(crate) fn x_axis_text<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pen: &Pen,
    chart: &Plane<'_, DB>,
    ticks: &[f64],
    labels: &[String],
    desc: &str,
) -> Drawn<DB> {
    let (px, py) = chart.plotting_area().get_pixel_range();
    let y0 = chart.y_range().start;
    for (v, label) in ticks.iter().zip(labels) {
        let (x, _) = chart.backend_coord(&(*v, y0));
        let at = (x, py.end + 7);
        pen.text(root, label, at, TICK_PX, INK, HPos::Center, VPos::Top)?;
    }
    let at = ((px.start + px.end) / 2, py.end + 30);
    pen.text(root, desc, at, DESC_PX, BLACK, HPos::Center, VPos::Top)
}

/// A panel's descriptive label, above the top left corner of its plotting area.
pub(crate) fn caption<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pen: &Pen,
    chart: &Plane<'_, DB>,
    band: &DrawingArea<DB, Shift>,
    text: &str,
) -> Drawn<DB> {
    let (px, _) = chart.plotting_area().get_pixel_range();
    let at = (px.start, band.get_base_pixel().1 + CAPTION_H as i32 / 2 + 1);
    pen.text(root, text, at, DESC_PX, INK, HPos::Left, VPos::Center)
}
