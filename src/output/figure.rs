//! What the figure writers share: the chart-paper look (layout, colours, grid), the bundled
//! font and the [`Pen`] that draws text with it, tick labels, axis ranges and scales, legends,
//! trace lines, and rendering in memory to PNG or SVG bytes that are then written whole.
//!
//! Text uses the bundled DejaVu Sans through plotters' `ab_glyph` renderer, so drawing needs
//! no system fonts. PNG encoding is done here (the `png` module below): plotters' own encoder only
//! writes to a file path (which would bypass the atomic write) and the `image` crate behind
//! it is not a direct dependency of this crate.

use crate::error::{Error, OutputProblem};
use crate::output::atomic::write_bytes;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, FontTransform};
use std::cell::RefCell;
use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

/// A figure that knows its size and can draw itself on any backend.
pub(super) trait Drawing {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        pen: &Pen,
    ) -> Result<(), String>;
}

/// Renders `figure` in memory in `format` and writes it to `path` atomically.
pub(super) fn render(path: &Path, format: Format, figure: &impl Drawing) -> Result<(), Error> {
    let shown = path.display().to_string();
    let bytes = bytes(format, figure).map_err(|problem| Error::output(&shown, problem))?;
    write_bytes(path, &bytes)
}

/// Renders `figure` in memory as PNG or SVG bytes.
pub(super) fn bytes(format: Format, figure: &impl Drawing) -> Result<Vec<u8>, OutputProblem> {
    register_fonts().map_err(OutputProblem::Font)?;
    let (w, h) = figure.size();
    let drawn = OutputProblem::Draw;
    Ok(match format {
        Format::Png => {
            let mut rgb = vec![255u8; w as usize * h as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
                figure.draw(&root, &Pen::new(true)).map_err(drawn)?;
                root.present().map_err(|e| drawn(e.to_string()))?;
            }
            png::encode_rgb(&rgb, w, h).map_err(drawn)?
        }
        Format::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
                figure.draw(&root, &Pen::new(false)).map_err(drawn)?;
                root.present().map_err(|e| drawn(e.to_string()))?;
            }
            svg.into_bytes()
        }
    })
}

pub(super) const FONT: &str = "sans-serif";
static DEJAVU: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

pub(super) fn register_fonts() -> Result<(), String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU).is_ok());
    if ok {
        Ok(())
    } else {
        Err("the bundled font assets/DejaVuSans.ttf could not be loaded".to_string())
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Format {
    Png,
    Svg,
}

impl Format {
    pub(super) fn of(path: &Path) -> Result<Self, Error> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(Format::Png),
            Some("svg") => Ok(Format::Svg),
            _ => Err(Error::Input(format!(
                "{}: a plot is written as .png or .svg (chosen by the file extension)",
                path.display()
            ))),
        }
    }
}

// Layout, in pixels.
pub(super) const WIDTH: u32 = 1000;
pub(super) const TITLE_H: u32 = 48;
pub(super) const LEGEND_ROW_H: u32 = 26;
/// Room under the bottom panel for the x tick labels and the x axis description.
pub(super) const X_AXIS_H: u32 = 52;
/// Room above each panel's plotting area for its descriptive label.
pub(super) const CAPTION_H: u32 = 22;
pub(super) const Y_LABEL_W: u32 = 96;
pub(super) const LEFT_MARGIN: u32 = 14;
pub(super) const RIGHT_MARGIN: u32 = 28;
pub(super) const BOTTOM_MARGIN: u32 = 10;

pub(super) const TICK_PX: f64 = 13.0;
pub(super) const DESC_PX: f64 = 15.0;
pub(super) const LEGEND_PX: f64 = 15.0;

pub(super) const INK: RGBColor = RGBColor(40, 40, 40);
pub(super) const FRAME: RGBColor = RGBColor(120, 120, 120);
pub(super) const ZERO_LINE: RGBColor = RGBColor(160, 160, 160);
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

pub(super) fn colour(run: usize) -> RGBColor {
    PALETTE[run % PALETTE.len()]
}

/// A colour along the gradient from the palette's blue (`t` = 0) to its red (`t` = 1).
pub(super) fn gradient(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (a, b) = (PALETTE[2], PALETTE[1]);
    let mix = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * t).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The figure's title, centred along the top.
/// A fresh page: white paper, the title and the legend — how every figure starts.
pub(super) fn page<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pen: &Pen,
    text: &str,
    legend: &Legend,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    title(root, pen, text)?;
    legend.draw(root, pen)
}

pub(super) fn title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pen: &Pen,
    text: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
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

/// How a legend entry shows what it names.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Swatch {
    /// A pen line.
    Line(RGBColor),
    /// A line through a marker.
    Marked(RGBColor),
    /// A row of markers shading from the first colour to the second.
    Gradient(RGBColor, RGBColor),
}

impl Swatch {
    fn width(&self) -> u32 {
        match self {
            Swatch::Line(_) | Swatch::Marked(_) => LEGEND_SWATCH,
            Swatch::Gradient(..) => 3 * LEGEND_SWATCH,
        }
    }
}

const LEGEND_SWATCH: u32 = 28;
const LEGEND_GAP: u32 = 28;

/// Legend entries laid out left to right under the title, wrapping within the figure width.
pub(super) struct Legend {
    entries: Vec<(String, Swatch)>,
    rows: Vec<Vec<usize>>,
}

impl Legend {
    pub(super) fn new(entries: Vec<(String, Swatch)>) -> Self {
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

    pub(super) fn none() -> Self {
        Legend {
            entries: Vec::new(),
            rows: Vec::new(),
        }
    }

    pub(super) fn height(&self) -> u32 {
        LEGEND_ROW_H * self.rows.len() as u32
    }

    /// Draws the legend in the band just under the title.
    pub(super) fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        pen: &Pen,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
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

/// Marker radius for plotted points.
pub(super) const MARKER: u32 = 3;

/// The values of the bold grid lines along x and along y.
pub(super) type Ticks = (Vec<f64>, Vec<f64>);

/// Draws the chart paper (light and bold grid lines and the axis lines with their tick
/// marks) and returns the values of the bold lines along x and along y, whose labels the
/// caller draws with the pen (see [`Pen`]).
pub(super) fn paper<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    x_labels: usize,
    y_labels: usize,
) -> Result<Ticks, DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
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
pub(super) fn frame<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let (x, y) = (chart.x_range(), chart.y_range());
    chart.draw_series(std::iter::once(Rectangle::new(
        [(x.start, y.start), (x.end, y.end)],
        FRAME.stroke_width(1),
    )))?;
    Ok(())
}

/// A straight guide line across the paper (a zero line, an axis of the s-plane).
pub(super) fn guide<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    from: (f64, f64),
    to: (f64, f64),
    colour: RGBColor,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart.draw_series(std::iter::once(PathElement::new(
        vec![from, to],
        colour.stroke_width(1),
    )))?;
    Ok(())
}

/// Draws a stretch of consecutive points as a pen line (a lone point as a dot). In SVG the
/// stretch is thinned to `share` pixel columns' worth of points when given (see [`decimate`]).
pub(super) fn pen_line<DB, X, Y>(
    root: &DrawingArea<DB, Shift>,
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    pen: &Pen,
    seg: &[(f64, f64)],
    colour: RGBColor,
    share: Option<usize>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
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
pub(super) fn markers<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    points: &[(f64, f64)],
    colour: RGBColor,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart.draw_series(
        points
            .iter()
            .map(|&p| Circle::new(p, MARKER, colour.filled())),
    )?;
    Ok(())
}

/// The labels of the y axis's bold lines, right-aligned beside the plotting area, and the
/// axis description reading upwards at `desc_x`.
pub(super) fn y_axis_text<DB, X, Y>(
    root: &DrawingArea<DB, Shift>,
    pen: &Pen,
    chart: &ChartContext<'_, DB, Cartesian2d<X, Y>>,
    ticks: &[f64],
    labels: &[String],
    desc: &str,
    desc_x: i32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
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
pub(super) fn x_axis_text<DB, X, Y>(
    root: &DrawingArea<DB, Shift>,
    pen: &Pen,
    chart: &ChartContext<'_, DB, Cartesian2d<X, Y>>,
    ticks: &[f64],
    labels: &[String],
    desc: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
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
pub(super) fn caption<DB, X, Y>(
    root: &DrawingArea<DB, Shift>,
    pen: &Pen,
    chart: &ChartContext<'_, DB, Cartesian2d<X, Y>>,
    band: &DrawingArea<DB, Shift>,
    text: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let (px, _) = chart.plotting_area().get_pixel_range();
    let at = (px.start, band.get_base_pixel().1 + CAPTION_H as i32 / 2 + 1);
    pen.text(root, text, at, DESC_PX, INK, HPos::Left, VPos::Center)
}

/// Draws text in the bundled font.
///
/// plotters 0.3.7's `ab_glyph` renderer drops each glyph's left side bearing when it
/// rasterises a string, so bitmap text comes out unevenly spaced ("p ot setting"). For the
/// bitmap backend the pen therefore draws one glyph at a time, each at its pen position plus
/// the bearing read from the font's own tables. SVG text is left to the viewer's renderer.
pub(super) struct Pen {
    /// Drawing into a bitmap (rather than SVG).
    pub(super) bitmap: bool,
    metrics: Option<&'static ttf::Metrics>,
}

impl Pen {
    pub(super) fn new(bitmap: bool) -> Self {
        Pen {
            bitmap,
            metrics: if bitmap { ttf::dejavu() } else { None },
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn text<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        text: &str,
        at: (i32, i32),
        size: f64,
        color: RGBColor,
        h: HPos,
        v: VPos,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        self.draw(area, text, at, size, color, (h, v), false)
    }

    /// Text reading upwards, its top edge at `at.0`, centred on `at.1`.
    pub(super) fn vertical<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        text: &str,
        at: (i32, i32),
        size: f64,
        color: RGBColor,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        self.draw(area, text, at, size, color, (HPos::Center, VPos::Top), true)
    }

    /// Text standing on the baseline `at.1` (in a bitmap glyph by glyph, as `text` does).
    pub(super) fn on_baseline<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        text: &str,
        (x, y): (i32, i32),
        size: f64,
        color: RGBColor,
        h: HPos,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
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
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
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
fn text_width(text: &str, size: f64) -> u32 {
    if register_fonts().is_ok() {
        if let Ok((w, _)) = (FONT, size).into_font().box_size(text) {
            return w;
        }
    }
    (text.chars().count() as f64 * size * 0.7) as u32
}

/// Tick labels for evenly spaced values, all with the same (fewest exact) number of decimals;
/// scientific notation for very large or very small magnitudes.
pub(super) fn tick_labels(values: &[f64]) -> Vec<String> {
    let step = values
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    let biggest = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let step = if step.is_finite() {
        step
    } else {
        biggest.max(1.0)
    };
    // A tick at zero computed as a rounding residue (-2e-25) is shown as zero.
    let values: Vec<f64> = values
        .iter()
        .map(|&v| if v.abs() < step * 1e-6 { 0.0 } else { v })
        .collect();
    let scientific =
        (biggest >= 1e6 && (biggest >= 1e10 || step < 1.0)) || (biggest < 1e-3 && biggest > 0.0);
    if scientific {
        let scale = 10f64.powi(biggest.log10().floor() as i32);
        let d = decimals(step / scale, values.iter().map(|v| v / scale));
        return values.iter().map(|v| format!("{:.*e}", d, v)).collect();
    }
    let d = decimals(step, values.iter().copied());
    values.iter().map(|v| format!("{v:.d$}")).collect()
}

/// Tick labels for a logarithmic axis (0.01, 0.1, 1, 10 …): each value in its own shortest
/// form to six significant figures, in scientific notation outside 0.001 to 100000.
pub(super) fn log_tick_labels(values: &[f64]) -> Vec<String> {
    values
        .iter()
        .map(|&v| {
            let v: f64 = format!("{v:.5e}").parse().unwrap_or(v);
            let m = v.abs();
            if v == 0.0 || (1e-3..1e5).contains(&m) {
                format!("{v}")
            } else {
                format!("{v:e}")
            }
        })
        .collect()
}

/// The fewest decimals (up to 9) that show every value to within a millionth of the step.
fn decimals(step: f64, values: impl Iterator<Item = f64> + Clone) -> usize {
    (0..9)
        .find(|&d| {
            let s = 10f64.powi(d as i32);
            values
                .clone()
                .all(|v| ((v * s).round() / s - v).abs() <= step * 1e-6)
        })
        .unwrap_or(9)
}

/// Min..max of the finite values, widened by 5% (or around a constant value).
pub(super) fn padded(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let Some((lo, hi)) = finite_extent(values) else {
        return (-1.0, 1.0);
    };
    spannable(if hi > lo {
        let pad = (hi - lo) * 0.05;
        widen(lo, hi, pad)
    } else {
        widen(lo, hi, constant_pad(lo))
    })
}

/// Min..max of the finite values (the time axis is not padded).
pub(super) fn tight(values: impl Iterator<Item = f64>) -> (f64, f64) {
    spannable(match finite_extent(values) {
        Some((lo, hi)) if hi > lo => (lo, hi),
        Some((v, _)) => widen(v, v, constant_pad(v)),
        None => (0.0, 1.0),
    })
}

/// Halves a range whose width overflows: plotters never finishes ruling an axis of infinite
/// width (values beyond ±f64::MAX/2 then fall off the paper).
fn spannable((lo, hi): (f64, f64)) -> (f64, f64) {
    if (hi - lo).is_finite() {
        (lo, hi)
    } else {
        (lo / 2.0, hi / 2.0)
    }
}

pub(super) fn finite_extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

fn constant_pad(v: f64) -> f64 {
    if v == 0.0 {
        1.0
    } else {
        v.abs() * 0.1
    }
}

/// lo - pad .. hi + pad, falling back where that would overflow or fail to widen.
fn widen(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    let (a, b) = (lo - pad, hi + pad);
    let (a, b) = (
        if a.is_finite() { a } else { lo },
        if b.is_finite() { b } else { hi },
    );
    if b > a {
        (a, b)
    } else {
        // pad lost to rounding (or both ends at ±MAX): widen relative to magnitude.
        let m = lo.abs().max(1.0) * 1e-6;
        (lo - m, hi + m)
    }
}

/// Keeps at most a few points per pixel column: the first, the extremes of each bucket and the
/// last, in order, so the drawn envelope is unchanged while the SVG stays small.
pub(super) fn decimate(points: &[(f64, f64)], pixels: usize) -> Vec<(f64, f64)> {
    if points.len() <= 4 * pixels {
        return points.to_vec();
    }
    let per = points.len().div_ceil(pixels);
    let mut out = Vec::with_capacity(2 * pixels + 2);
    out.push(points[0]);
    for chunk in points.chunks(per) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    out.push(points[points.len() - 1]);
    out
}

/// An axis: its range and how values map onto it. As a plotters coordinate it also chooses
/// the grid lines: a linear axis the way plotters does for an `f64` range; a logarithmic one
/// at the decades (with 2 and 5 when the range spans less than two, and 2 … 9 as light
/// lines); an angle in degrees at multiples of 15°, 30°, 45°, 90° ….
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Scale {
    lo: f64,
    hi: f64,
    kind: ScaleKind,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ScaleKind {
    Linear,
    Log,
    Degrees,
}

impl Scale {
    /// A linear axis over the finite values, padded by 5%.
    pub(super) fn linear(values: impl Iterator<Item = f64>) -> Self {
        let (lo, hi) = padded(values);
        Scale {
            lo,
            hi,
            kind: ScaleKind::Linear,
        }
    }

    /// A linear axis from `lo` to `hi` (which must be finite, `lo` < `hi`).
    pub(super) fn between(lo: f64, hi: f64) -> Self {
        Scale {
            lo,
            hi,
            kind: ScaleKind::Linear,
        }
    }

    /// A logarithmic axis over the positive finite values, padded by 5% of its decades;
    /// `None` when there are none.
    pub(super) fn log(values: impl Iterator<Item = f64>) -> Option<Self> {
        let logs = values.filter(|v| *v > 0.0 && v.is_finite()).map(f64::log10);
        let (a, b) = finite_extent(logs)?;
        let (a, b) = if b > a {
            padded([a, b].into_iter())
        } else {
            // A constant: a decade's tenth either way.
            (a - 0.05, b + 0.05)
        };
        let (lo, hi) = (10f64.powf(a), 10f64.powf(b));
        // The extremes of f64 overflow or underflow when padded; keep them positive and finite.
        let lo = if lo > 0.0 { lo } else { f64::MIN_POSITIVE };
        let hi = if hi.is_finite() { hi } else { f64::MAX };
        (hi > lo).then_some(Scale {
            lo,
            hi,
            kind: ScaleKind::Log,
        })
    }

    /// An angle in degrees over the finite values, padded by 5%.
    pub(super) fn degrees(values: impl Iterator<Item = f64>) -> Self {
        Scale {
            kind: ScaleKind::Degrees,
            ..Scale::linear(values)
        }
    }

    pub(super) fn is_log(&self) -> bool {
        self.kind == ScaleKind::Log
    }

    /// Whether `v` can be placed on this axis (finite, and positive on a log axis).
    pub(super) fn admits(&self, v: f64) -> bool {
        v.is_finite() && (self.kind != ScaleKind::Log || v > 0.0)
    }

    pub(super) fn lo(&self) -> f64 {
        self.lo
    }

    pub(super) fn hi(&self) -> f64 {
        self.hi
    }

    /// Whether `v` lies strictly inside the axis.
    pub(super) fn inside(&self, v: f64) -> bool {
        self.lo < v && v < self.hi
    }

    /// Labels for the bold lines at `ticks`.
    pub(super) fn labels(&self, ticks: &[f64]) -> Vec<String> {
        let even = ticks.len() < 3
            || ticks.windows(3).all(|w| {
                let (a, b) = (w[1] - w[0], w[2] - w[1]);
                (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
            });
        if self.kind == ScaleKind::Log && !(even && ticks.len() >= 3) {
            log_tick_labels(ticks)
        } else {
            tick_labels(ticks)
        }
    }

    fn linear_coord(&self) -> RangedCoordf64 {
        (self.lo..self.hi).into()
    }

    /// Grid values on a log axis: decades (every `stride`-th when there are many), or the
    /// 1-2-5 sequence over fewer than three decades (when it fits); `None` when even that
    /// gives fewer than two lines.
    fn log_points(&self, bold: usize, light: Option<usize>) -> Option<Vec<f64>> {
        let (a, b) = (self.lo.log10(), self.hi.log10());
        let (k0, k1) = (a.floor() as i32, b.ceil() as i32);
        let within = |v: &f64| self.lo <= *v && *v <= self.hi;
        let series = |mantissas: &[u32], stride: i32| -> Vec<f64> {
            (k0..=k1)
                .filter(|k| k.rem_euclid(stride) == 0)
                .flat_map(|k| mantissas.iter().map(move |m| decade(*m, k)))
                .filter(within)
                .collect()
        };
        let bold = bold.max(1);
        let decades = series(&[1], 1);
        let marked = series(&[1, 2, 5], 1);
        let points = if decades.len() >= 3 || (decades.len() == 2 && marked.len() > bold) {
            let stride = decades.len().div_ceil(bold) as i32;
            match light {
                None => series(&[1], stride),
                Some(limit) => {
                    if stride > 1 {
                        decades
                    } else {
                        [&[1, 2, 3, 4, 5, 6, 7, 8, 9][..], &[1, 2, 5]]
                            .iter()
                            .map(|m| series(m, 1))
                            .find(|p| p.len() <= limit)
                            .unwrap_or(decades)
                    }
                }
            }
        } else if marked.len() < 2 || marked.len() > bold {
            return None;
        } else {
            match light {
                None => marked,
                Some(_) => series(&[1, 2, 3, 4, 5, 6, 7, 8, 9], 1),
            }
        };
        Some(points)
    }

    /// Grid values on a degree axis, `None` for a range too short for 15° steps.
    fn degree_points(&self, bold: usize, light: bool) -> Option<Vec<f64>> {
        let count = |step: f64| ((self.hi / step).floor() - (self.lo / step).ceil() + 1.0).max(0.0);
        let steps = [15.0, 30.0, 45.0, 90.0, 180.0, 360.0];
        let mut step = *steps.iter().find(|&&s| count(s) <= bold as f64)?;
        if count(step) < 2.0 {
            return None;
        }
        if light {
            // 5°, 10°, 15°, 30° between lines 15° … 90° apart; 45°, 90° between 180° and 360°.
            step /= if step >= 180.0 { 4.0 } else { 3.0 };
        }
        let (k0, k1) = (
            (self.lo / step).ceil() as i64,
            (self.hi / step).floor() as i64,
        );
        Some((k0..=k1).map(|k| k as f64 * step).collect())
    }
}

/// m × 10^k, as exactly as a decimal literal.
fn decade(m: u32, k: i32) -> f64 {
    format!("{m}e{k}").parse().unwrap_or(f64::NAN)
}

impl Ranged for Scale {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        match self.kind {
            ScaleKind::Log => {
                let (a, b) = (self.lo.log10(), self.hi.log10());
                // Nothing at or below zero is drawn; map it well below the axis regardless.
                let l = if *v > 0.0 { v.log10() } else { a - (b - a) };
                RangedCoordf64::from(a..b).map(&l, limit)
            }
            _ => self.linear_coord().map(v, limit),
        }
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        let light = hint.weight().allow_light_points();
        let picked = match self.kind {
            ScaleKind::Linear => None,
            ScaleKind::Log => {
                self.log_points(hint.bold_points(), light.then(|| hint.max_num_points()))
            }
            ScaleKind::Degrees => self.degree_points(hint.bold_points(), light),
        };
        picked.unwrap_or_else(|| self.linear_coord().key_points(hint))
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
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

/// PNG encoding (the `png` crate): 8-bit RGB.
mod png {
    pub fn encode_rgb(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, String> {
        let mut out = Vec::new();
        let mut enc = ::png::Encoder::new(&mut out, w, h);
        enc.set_color(::png::ColorType::Rgb);
        enc.set_depth(::png::BitDepth::Eight);
        enc.set_compression(::png::Compression::Best);
        let mut writer = enc.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(rgb).map_err(|e| e.to_string())?;
        writer.finish().map_err(|e| e.to_string())?;
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_pad_and_survive_odd_values() {
        assert_eq!(padded([0.0, 10.0].into_iter()), (-0.5, 10.5));
        assert_eq!(padded([0.0, 0.0].into_iter()), (-1.0, 1.0));
        let (a, b) = padded([5.0].into_iter());
        assert!((a - 4.5).abs() < 1e-12 && (b - 5.5).abs() < 1e-12);
        assert_eq!(padded([f64::NAN, f64::INFINITY].into_iter()), (-1.0, 1.0));
        let (a, b) = padded([f64::MAX, -f64::MAX].into_iter());
        assert!(a.is_finite() && b.is_finite() && b > a && (b - a).is_finite());
        let (a, b) = tight([f64::MAX, -f64::MAX].into_iter());
        assert!((b - a).is_finite() && b > a);
        let (a, b) = padded([1e300, 1e300].into_iter());
        assert!(b > a);
    }

    #[test]
    fn decimation_keeps_the_envelope() {
        let pts: Vec<(f64, f64)> = (0..10_000)
            .map(|i| (i as f64, (i as f64 * 0.1).sin()))
            .collect();
        let d = decimate(&pts, 100);
        assert!(d.len() <= 2 * 100 + 2);
        let max = d.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = d.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert!(max > 0.9999 && min < -0.9999);
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0));
    }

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

    #[test]
    fn tick_labels_share_their_decimals() {
        assert_eq!(tick_labels(&[0.0, 0.5, 1.0]), ["0.0", "0.5", "1.0"]);
        assert_eq!(
            tick_labels(&[-20.0, -10.0, 0.0, 10.0]),
            ["-20", "-10", "0", "10"]
        );
        assert_eq!(tick_labels(&[0.25, 0.5, 0.75]), ["0.25", "0.50", "0.75"]);
        assert_eq!(tick_labels(&[-0.2, -1e-17, 0.2]), ["-0.2", "0.0", "0.2"]);
        assert_eq!(
            tick_labels(&[1234.4995, 1234.5]),
            ["1234.4995", "1234.5000"]
        );
        assert_eq!(tick_labels(&[0.0, 2e6, 4e6]), ["0", "2000000", "4000000"]);
        assert_eq!(tick_labels(&[0.0, 2e10, 4e10]), ["0e0", "2e10", "4e10"]);
        assert_eq!(tick_labels(&[5.0]), ["5"]);
        assert!(tick_labels(&[]).is_empty());
        assert_eq!(
            tick_labels(&[-1e-9, -2e-25, 1e-9]),
            ["-1e-9", "0e0", "1e-9"]
        );
        assert_eq!(
            tick_labels(&[-10000002.0, -10000000.0]),
            ["-10000002", "-10000000"]
        );
        assert_eq!(tick_labels(&[1e300, 2e300]), ["1e300", "2e300"]);
    }

    #[test]
    fn log_labels_are_each_in_their_shortest_form() {
        assert_eq!(
            log_tick_labels(&[decade(1, -2), decade(1, -1), 1.0, 10.0, 100.0]),
            ["0.01", "0.1", "1", "10", "100"]
        );
        assert_eq!(log_tick_labels(&[0.2, 0.5, 2.0]), ["0.2", "0.5", "2"]);
        assert_eq!(
            log_tick_labels(&[1e-5, 1e5, 2e7, 0.1 + 0.2]),
            ["1e-5", "1e5", "2e7", "0.3"]
        );
    }

    fn bold(scale: &Scale, n: usize) -> Vec<f64> {
        scale.key_points(plotters::coord::ranged1d::BoldPoints(n))
    }

    fn light(scale: &Scale, n: usize, per: usize) -> Vec<f64> {
        scale.key_points(plotters::coord::ranged1d::LightPoints::new(n, n * per))
    }

    #[test]
    fn log_axes_are_ruled_at_the_decades() {
        let s = Scale::log([0.1, 10.0].into_iter()).unwrap();
        assert!(s.lo() < 0.1 && s.hi() > 10.0 && s.hi() < 13.0);
        assert_eq!(bold(&s, 12), [0.1, 1.0, 10.0]);
        assert_eq!(s.labels(&bold(&s, 12)), ["0.1", "1", "10"]);
        let l = light(&s, 12, 4);
        assert!(l.contains(&0.2) && l.contains(&9.0) && l.contains(&10.0));
        assert_eq!(l.len(), 21); // 0.08 and 0.09 are inside too

        // Many decades: every other one is labelled, the rest are light lines.
        let s = Scale::log([1e-6, 1e6].into_iter()).unwrap();
        assert_eq!(bold(&s, 6), [1e-6, 1e-3, 1.0, 1e3, 1e6]);
        assert_eq!(light(&s, 6, 4).len(), 13);

        // Fewer than three decades: 1, 2, 5 when they fit.
        let s = Scale::log([0.035, 3.2].into_iter()).unwrap();
        assert_eq!(bold(&s, 6), [0.05, 0.1, 0.2, 0.5, 1.0, 2.0]);
        assert_eq!(bold(&s, 4), [0.1, 1.0]);
        assert!(light(&s, 6, 4).contains(&0.03));
        let s = Scale::log([0.3, 3.0].into_iter()).unwrap();
        assert_eq!(bold(&s, 12), [0.5, 1.0, 2.0]);
        assert_eq!(s.labels(&bold(&s, 12)), ["0.5", "1", "2"]);

        // A narrow range falls back on linear steps.
        let s = Scale::log([1.1, 1.3].into_iter()).unwrap();
        let b = bold(&s, 12);
        assert!(b.len() >= 2 && b.iter().all(|v| s.inside(*v)), "{b:?}");

        assert!(Scale::log([0.0, -1.0, f64::NAN].into_iter()).is_none());
        let s = Scale::log([5.0].into_iter()).unwrap();
        assert!(s.lo() < 5.0 && s.hi() > 5.0);
        assert!(Scale::log([f64::MAX, f64::MIN_POSITIVE].into_iter()).is_some());
    }

    #[test]
    fn degree_axes_step_by_common_angles() {
        let s = Scale::degrees([-180.0, 0.0].into_iter());
        assert_eq!(bold(&s, 6), [-180.0, -135.0, -90.0, -45.0, 0.0]);
        assert_eq!(light(&s, 6, 4).len(), 13);
        let s = Scale::degrees([-720.0, 0.0].into_iter());
        assert_eq!(bold(&s, 6), [-720.0, -540.0, -360.0, -180.0, 0.0]);
        let s = Scale::degrees([-2.0, 3.0].into_iter());
        assert_eq!(bold(&s, 6), s.linear_coord().key_points(6));
    }

    #[test]
    fn linear_axes_are_ruled_as_plotters_rules_them() {
        let s = Scale::linear([0.0, 10.0].into_iter());
        let c: RangedCoordf64 = (-0.5..10.5).into();
        assert_eq!(bold(&s, 12), c.key_points(12));
        assert_eq!(s.map(&5.0, (0, 100)), c.map(&5.0, (0, 100)));
    }
}
