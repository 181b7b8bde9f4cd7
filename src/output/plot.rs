//! Strip-chart figures: one panel per recorder channel, stacked over a shared time axis, the
//! way the pen recorder drew them. PNG or SVG, rendered in memory and then written whole.
//!
//! Text uses the bundled DejaVu Sans through plotters' `ab_glyph` renderer, so drawing needs
//! no system fonts. PNG encoding is done here (the `png` module below): plotters' own encoder only
//! writes to a file path (which would bypass the atomic write) and the `image` crate behind
//! it is not a direct dependency of this crate.

use crate::error::Error;
use crate::output::atomic::write_bytes;
use crate::trace::Trace;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, FontTransform};
use std::cell::RefCell;
use std::path::Path;
use std::sync::OnceLock;

/// One run to draw; several runs are overlaid in every panel (e.g. one per pot setting), each with its legend text.
pub struct Run<'a> {
    pub legend: String,
    pub trace: &'a Trace,
}

/// Writes a PNG or SVG (chosen by the extension, case-insensitive) with one panel per channel
/// of the first run, stacked vertically over a shared time axis, each panel's y axis labelled
/// `"<channel name> (<unit>)"` and the figure titled `title`. With several runs every panel
/// overlays the same channel of each run in distinct colours, with a legend. The figure is
/// rendered in memory and written atomically: a failure never leaves a partial file.
pub fn write(path: &Path, title: &str, runs: &[Run]) -> Result<(), Error> {
    let shown = path.display();
    let format = Format::of(path)?;
    let figure = Figure::prepare(title, runs).map_err(|e| Error::Input(format!("{shown}: {e}")))?;
    register_fonts().map_err(|e| Error::Output(format!("{shown}: {e}")))?;
    let (w, h) = figure.size();
    let drawn = |e: String| Error::Output(format!("{shown}: cannot draw the plot: {e}"));
    let bytes = match format {
        Format::Png => {
            let mut rgb = vec![255u8; w as usize * h as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
                figure.draw(&root, true).map_err(drawn)?;
                root.present().map_err(|e| drawn(e.to_string()))?;
            }
            png::encode_rgb(&rgb, w, h).map_err(drawn)?
        }
        Format::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
                figure.draw(&root, false).map_err(drawn)?;
                root.present().map_err(|e| drawn(e.to_string()))?;
            }
            svg.into_bytes()
        }
    };
    write_bytes(path, &bytes)
}

const FONT: &str = "sans-serif";
static DEJAVU: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn register_fonts() -> Result<(), String> {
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
enum Format {
    Png,
    Svg,
}

impl Format {
    fn of(path: &Path) -> Result<Self, Error> {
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
const WIDTH: u32 = 1000;
const TITLE_H: u32 = 48;
const LEGEND_ROW_H: u32 = 26;
const PANEL_H: u32 = 220;
/// Room under the bottom panel for the time tick labels and "time (s)".
const X_AXIS_H: u32 = 52;
/// Room above each panel's plotting area for the channel's descriptive label.
const CAPTION_H: u32 = 22;
const Y_LABEL_W: u32 = 96;
const LEFT_MARGIN: u32 = 14;
const RIGHT_MARGIN: u32 = 28;
const BOTTOM_MARGIN: u32 = 10;

const INK: RGBColor = RGBColor(40, 40, 40);
const FRAME: RGBColor = RGBColor(120, 120, 120);
const ZERO_LINE: RGBColor = RGBColor(160, 160, 160);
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

fn colour(run: usize) -> RGBColor {
    PALETTE[run % PALETTE.len()]
}

/// Everything needed to draw, checked and measured before any backend exists.
struct Figure {
    title: String,
    legends: Vec<String>,
    legend_rows: Vec<Vec<usize>>,
    x_range: (f64, f64),
    panels: Vec<Panel>,
}

struct Panel {
    y_desc: String,
    caption: Option<String>,
    y_range: (f64, f64),
    /// Per run: runs of consecutive finite points (non-finite samples break the line).
    series: Vec<Vec<Vec<(f64, f64)>>>,
}

impl Figure {
    fn prepare(title: &str, runs: &[Run]) -> Result<Self, String> {
        let first = runs.first().ok_or("nothing to plot: no runs were given")?;
        if first.trace.channels.is_empty() {
            return Err("nothing to plot: the trace has no recorder channels".to_string());
        }
        for (k, run) in runs.iter().enumerate() {
            if run.trace.time.is_empty() {
                return Err(format!(
                    "nothing to plot: {} has no samples",
                    run_name(runs, k)
                ));
            }
        }

        let mut panels = Vec::with_capacity(first.trace.channels.len());
        for (i, meta) in first.trace.channels.iter().enumerate() {
            let mut series = Vec::with_capacity(runs.len());
            for (k, run) in runs.iter().enumerate() {
                let j = if k == 0 {
                    i
                } else {
                    run.trace
                        .channels
                        .iter()
                        .position(|c| c.name == meta.name)
                        .ok_or_else(|| {
                            format!(
                                "{} has no channel `{}`, so it cannot be overlaid on {}",
                                run_name(runs, k),
                                meta.name,
                                run_name(runs, 0)
                            )
                        })?
                };
                let column = run.trace.columns.get(j).map(Vec::as_slice).unwrap_or(&[]);
                series.push(segments(&run.trace.time, column));
            }
            let ys = series.iter().flatten().flatten().map(|&(_, y)| y);
            let y_range = padded(ys);
            let y_desc = if meta.unit.trim().is_empty() {
                meta.name.clone()
            } else {
                format!("{} ({})", meta.name, meta.unit)
            };
            let caption = meta.label.clone().filter(|l| !l.trim().is_empty());
            panels.push(Panel {
                y_desc,
                caption,
                y_range,
                series,
            });
        }

        let times = runs.iter().flat_map(|r| r.trace.time.iter().copied());
        let x_range = tight(times);
        let legends: Vec<String> = runs.iter().map(|r| r.legend.clone()).collect();
        let legend_rows = if runs.len() > 1 {
            legend_layout(&legends)
        } else {
            Vec::new()
        };
        Ok(Figure {
            title: title.to_string(),
            legends,
            legend_rows,
            x_range,
            panels,
        })
    }

    fn legend_h(&self) -> u32 {
        LEGEND_ROW_H * self.legend_rows.len() as u32
    }

    fn size(&self) -> (u32, u32) {
        let n = self.panels.len() as u32;
        let h = TITLE_H + self.legend_h() + n * PANEL_H + X_AXIS_H + BOTTOM_MARGIN;
        (WIDTH, h)
    }

    /// Draws the figure; `bitmap` is set for the PNG backend (see [`Pen`]).
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        bitmap: bool,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let pen = Pen::new(bitmap);
        root.fill(&WHITE).map_err(e)?;
        pen.text(
            root,
            &self.title,
            (WIDTH as i32 / 2, 12),
            24.0,
            BLACK,
            HPos::Center,
            VPos::Top,
        )
        .map_err(e)?;
        self.draw_legend(root, &pen).map_err(e)?;

        let top = TITLE_H + self.legend_h();
        let n = self.panels.len();
        // Band 0 is the title and legend, then one band per panel; the last panel's band runs
        // to the bottom of the figure and so also holds the time axis.
        let breaks: Vec<u32> = (0..n).map(|i| top + i as u32 * PANEL_H).collect();
        let bands = root.split_by_breakpoints::<u32, u32, _, _>([], &breaks);
        for (i, (panel, band)) in self.panels.iter().zip(bands.iter().skip(1)).enumerate() {
            let bottom = i + 1 == n;
            let band = if bottom {
                band.margin(0, BOTTOM_MARGIN, 0, 0)
            } else {
                band.clone()
            };
            self.draw_panel(root, &pen, panel, &band, bottom)
                .map_err(e)?;
        }
        Ok(())
    }

    fn draw_legend<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        pen: &Pen,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let left = (LEFT_MARGIN + Y_LABEL_W) as i32;
        for (r, row) in self.legend_rows.iter().enumerate() {
            let y = (TITLE_H + r as u32 * LEGEND_ROW_H + LEGEND_ROW_H / 2) as i32;
            let mut x = left;
            for &k in row {
                root.draw(&PathElement::new(
                    vec![(x, y), (x + LEGEND_SWATCH as i32, y)],
                    colour(k).stroke_width(3),
                ))?;
                x += LEGEND_SWATCH as i32 + 8;
                let text = &self.legends[k];
                pen.text(root, text, (x, y), LEGEND_PX, INK, HPos::Left, VPos::Center)?;
                x += text_width(text, LEGEND_PX) as i32 + LEGEND_GAP as i32;
            }
        }
        Ok(())
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        pen: &Pen,
        panel: &Panel,
        band: &DrawingArea<DB, Shift>,
        bottom: bool,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let (x0, x1) = self.x_range;
        let (y0, y1) = panel.y_range;
        let mut chart = ChartBuilder::on(band)
            .margin_left(LEFT_MARGIN)
            .margin_right(RIGHT_MARGIN)
            .margin_top(CAPTION_H)
            .x_label_area_size(if bottom { X_AXIS_H } else { 0 })
            .y_label_area_size(Y_LABEL_W)
            .build_cartesian_2d(x0..x1, y0..y1)?;

        // The mesh draws the chart paper; its labels are only recorded here (the formatters
        // see each bold grid line's value) and drawn below with the pen.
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
            .x_labels(12)
            .y_labels(6)
            .max_light_lines(4)
            .x_label_formatter(&record_x)
            .y_label_formatter(&record_y)
            .draw()?;

        if y0 < 0.0 && 0.0 < y1 {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x0, 0.0), (x1, 0.0)],
                ZERO_LINE.stroke_width(1),
            )))?;
        }
        let plot_w = chart.plotting_area().dim_in_pixel().0 as usize;
        for (k, run) in panel.series.iter().enumerate() {
            let style = colour(k).stroke_width(2);
            let total: usize = run.iter().map(Vec::len).sum();
            for seg in run {
                if seg.len() == 1 {
                    chart.draw_series(std::iter::once(Circle::new(seg[0], 2, style.filled())))?;
                } else if pen.bitmap {
                    // plotters widens a 2 px bitmap line into a polygon whose rounded corners
                    // leave nubs along a curve; three 1 px passes, offset by a pixel, give an
                    // even pen line.
                    let mut pixels: Vec<(i32, i32)> =
                        seg.iter().map(|p| chart.backend_coord(p)).collect();
                    pixels.dedup();
                    for (dx, dy) in [(0, 0), (1, 0), (0, 1)] {
                        root.draw(&PathElement::new(
                            pixels
                                .iter()
                                .map(|&(x, y)| (x + dx, y + dy))
                                .collect::<Vec<_>>(),
                            colour(k).stroke_width(1),
                        ))?;
                    }
                } else {
                    // Each stretch gets its share of the plot's width in points.
                    let share = (plot_w.max(1) * seg.len()).div_ceil(total.max(1));
                    chart.draw_series(LineSeries::new(decimate(seg, share), style))?;
                }
            }
        }
        // Frame the chart paper.
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x0, y0), (x1, y1)],
            FRAME.stroke_width(1),
        )))?;

        // Text, in the figure's pixel coordinates.
        let (px, py) = chart.plotting_area().get_pixel_range();
        let y_ticks = y_ticks.into_inner();
        for (v, label) in y_ticks.iter().zip(tick_labels(&y_ticks)) {
            let (_, y) = chart.backend_coord(&(x0, *v));
            let at = (px.start - 8, y);
            pen.text(root, &label, at, TICK_PX, INK, HPos::Right, VPos::Center)?;
        }
        let mid_y = (py.start + py.end) / 2;
        let desc_x = band.get_base_pixel().0 + LEFT_MARGIN as i32;
        pen.vertical(root, &panel.y_desc, (desc_x, mid_y), DESC_PX, BLACK)?;
        if bottom {
            let x_ticks = x_ticks.into_inner();
            for (v, label) in x_ticks.iter().zip(tick_labels(&x_ticks)) {
                let (x, _) = chart.backend_coord(&(*v, y0));
                let at = (x, py.end + 7);
                pen.text(root, &label, at, TICK_PX, INK, HPos::Center, VPos::Top)?;
            }
            let at = ((px.start + px.end) / 2, py.end + 30);
            pen.text(
                root,
                "time (s)",
                at,
                DESC_PX,
                BLACK,
                HPos::Center,
                VPos::Top,
            )?;
        }
        if let Some(caption) = &panel.caption {
            let at = (px.start, band.get_base_pixel().1 + CAPTION_H as i32 / 2 + 1);
            pen.text(root, caption, at, DESC_PX, INK, HPos::Left, VPos::Center)?;
        }
        Ok(())
    }
}

const TICK_PX: f64 = 13.0;
const DESC_PX: f64 = 15.0;
const LEGEND_PX: f64 = 15.0;

/// Draws text in the bundled font.
///
/// plotters 0.3.7's `ab_glyph` renderer drops each glyph's left side bearing when it
/// rasterises a string, so bitmap text comes out unevenly spaced ("p ot setting"). For the
/// bitmap backend the pen therefore draws one glyph at a time, each at its pen position plus
/// the bearing read from the font's own tables. SVG text is left to the viewer's renderer.
struct Pen {
    /// Drawing into a bitmap (rather than SVG).
    bitmap: bool,
    metrics: Option<&'static ttf::Metrics>,
}

impl Pen {
    fn new(bitmap: bool) -> Self {
        Pen {
            bitmap,
            metrics: if bitmap { ttf::dejavu() } else { None },
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn text<DB: DrawingBackend>(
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
    fn vertical<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        text: &str,
        at: (i32, i32),
        size: f64,
        color: RGBColor,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        self.draw(area, text, at, size, color, (HPos::Center, VPos::Top), true)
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

/// Tick labels for evenly spaced values, all with the same (fewest exact) number of decimals;
/// scientific notation for very large or very small magnitudes.
fn tick_labels(values: &[f64]) -> Vec<String> {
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

fn run_name(runs: &[Run], k: usize) -> String {
    match runs[k].legend.trim() {
        "" => format!("run {}", k + 1),
        l => format!("run {} ({l})", k + 1),
    }
}

/// Splits a channel into stretches of consecutive finite (t, y) samples.
fn segments(time: &[f64], column: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for (&t, &y) in time.iter().zip(column) {
        if t.is_finite() && y.is_finite() {
            cur.push((t, y));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Min..max of the finite values, widened by 5% (or around a constant value).
fn padded(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let Some((lo, hi)) = finite_extent(values) else {
        return (-1.0, 1.0);
    };
    if hi > lo {
        let pad = (hi - lo) * 0.05;
        widen(lo, hi, pad)
    } else {
        widen(lo, hi, constant_pad(lo))
    }
}

/// Min..max of the finite values (the time axis is not padded).
fn tight(values: impl Iterator<Item = f64>) -> (f64, f64) {
    match finite_extent(values) {
        Some((lo, hi)) if hi > lo => (lo, hi),
        Some((v, _)) => widen(v, v, constant_pad(v)),
        None => (0.0, 1.0),
    }
}

fn finite_extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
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
fn decimate(points: &[(f64, f64)], pixels: usize) -> Vec<(f64, f64)> {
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

const LEGEND_SWATCH: u32 = 28;
const LEGEND_GAP: u32 = 28;

/// Legend entries laid out left to right, wrapping within the figure width.
fn legend_layout(legends: &[String]) -> Vec<Vec<usize>> {
    let avail = WIDTH - LEFT_MARGIN - Y_LABEL_W - RIGHT_MARGIN;
    let mut rows: Vec<Vec<usize>> = Vec::new();
    let mut used = 0;
    for (k, l) in legends.iter().enumerate() {
        let w = LEGEND_SWATCH + 8 + text_width(l, LEGEND_PX) + LEGEND_GAP;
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
    rows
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
            .get_or_init(|| FontRef::try_from_slice(super::DEJAVU).ok().map(|font| Metrics { font }))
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
        assert!(a.is_finite() && b.is_finite() && b > a);
        let (a, b) = padded([1e300, 1e300].into_iter());
        assert!(b > a);
    }

    #[test]
    fn non_finite_samples_split_the_line() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [1.0, f64::NAN, 2.0, 3.0, f64::INFINITY];
        assert_eq!(
            segments(&t, &y),
            vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]
        );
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
}
