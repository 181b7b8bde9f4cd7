//! Strip-chart figures: one panel per recorder channel, stacked over a shared time axis, the
//! way the pen recorder drew them. PNG or SVG, rendered in memory and then written whole.
//!
//! Text uses the bundled DejaVu Sans through plotters' `ab_glyph` renderer, so drawing needs
//! no system fonts. PNG encoding is done here (see [`png`]) because plotters can only encode
//! PNG straight to a file path, which would defeat the atomic write.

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
/// "<channel name> (<unit>)" and the figure titled `title`. With several runs every panel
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
            png::encode_rgb(&rgb, w, h)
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
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU).is_ok()
    });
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
                return Err(format!("nothing to plot: {} has no samples", run_name(runs, k)));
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
            panels.push(Panel { y_desc, caption, y_range, series });
        }

        let times = runs.iter().flat_map(|r| r.trace.time.iter().copied());
        let x_range = tight(times);
        let legends: Vec<String> = runs.iter().map(|r| r.legend.clone()).collect();
        let legend_rows = if runs.len() > 1 { legend_layout(&legends) } else { Vec::new() };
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

    /// Draws the figure. `per_glyph` places bitmap text glyph by glyph (see [`Pen`]).
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        per_glyph: bool,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let pen = Pen::new(per_glyph);
        root.fill(&WHITE).map_err(e)?;
        pen.text(root, &self.title, (WIDTH as i32 / 2, 12), 24.0, BLACK, HPos::Center, VPos::Top)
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
            self.draw_panel(root, &pen, panel, &band, bottom).map_err(e)?;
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
            for seg in run {
                if seg.len() == 1 {
                    chart.draw_series(std::iter::once(Circle::new(seg[0], 2, style.filled())))?;
                } else {
                    chart.draw_series(LineSeries::new(decimate(seg, plot_w.max(1)), style))?;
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
            pen.text(root, "time (s)", at, DESC_PX, BLACK, HPos::Center, VPos::Top)?;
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
    metrics: Option<&'static ttf::Metrics>,
}

impl Pen {
    fn new(per_glyph: bool) -> Self {
        Pen {
            metrics: if per_glyph { ttf::dejavu() } else { None },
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
            return area.draw(&Text::new(text.to_string(), (x, y), style.pos(Pos::new(h, v))));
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
            let at = if upwards { (x, y - along) } else { (x + along, y) };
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

/// Tick labels for evenly spaced values, all with the same (fewest exact) number of decimals.
fn tick_labels(values: &[f64]) -> Vec<String> {
    let step = values
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    let biggest = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let step = if step.is_finite() { step } else { biggest.max(1.0) };
    if biggest >= 1e6 || (biggest < 1e-3 && biggest > 0.0) {
        let exp = biggest.log10().floor() as i32;
        let d = decimals(step / 10f64.powi(exp), values.iter().map(|v| v / 10f64.powi(exp)));
        return values.iter().map(|v| format!("{:.*e}", d, v)).collect();
    }
    let d = decimals(step, values.iter().copied());
    values
        .iter()
        .map(|&v| {
            let v = if v.abs() < step * 1e-6 { 0.0 } else { v };
            format!("{v:.d$}")
        })
        .collect()
}

/// The fewest decimals (up to 9) that show every value to within a millionth of the step.
fn decimals(step: f64, values: impl Iterator<Item = f64> + Clone) -> usize {
    (0..9)
        .find(|&d| {
            let s = 10f64.powi(d as i32);
            values.clone().all(|v| ((v * s).round() / s - v).abs() <= step * 1e-6)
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

/// Just enough of the TrueType format to read a glyph's left edge (`glyf` xMin) for the
/// bundled font, scaled the way `ab_glyph` scales it (pixel height / (ascent - descent)).
mod ttf {
    use std::sync::OnceLock;

    pub struct Metrics {
        data: &'static [u8],
        cmap: usize,
        loca: usize,
        long_loca: bool,
        glyf: usize,
        glyphs: u16,
        height: f32,
    }

    pub fn dejavu() -> Option<&'static Metrics> {
        static METRICS: OnceLock<Option<Metrics>> = OnceLock::new();
        METRICS.get_or_init(|| Metrics::parse(super::DEJAVU)).as_ref()
    }

    fn u16_at(d: &[u8], o: usize) -> Option<u16> {
        Some(u16::from_be_bytes(d.get(o..o + 2)?.try_into().ok()?))
    }

    fn i16_at(d: &[u8], o: usize) -> Option<i16> {
        u16_at(d, o).map(|v| v as i16)
    }

    fn u32_at(d: &[u8], o: usize) -> Option<u32> {
        Some(u32::from_be_bytes(d.get(o..o + 4)?.try_into().ok()?))
    }

    impl Metrics {
        pub fn parse(data: &'static [u8]) -> Option<Self> {
            let tables = u16_at(data, 4)? as usize;
            let table = |tag: &[u8; 4]| {
                (0..tables).find_map(|i| {
                    let rec = 12 + 16 * i;
                    (data.get(rec..rec + 4)? == tag).then(|| u32_at(data, rec + 8).map(|o| o as usize))?
                })
            };
            let head = table(b"head")?;
            let hhea = table(b"hhea")?;
            let (mut ascent, mut descent) = (i16_at(data, hhea + 4)?, i16_at(data, hhea + 6)?);
            if let Some(os2) = table(b"OS/2") {
                // USE_TYPO_METRICS (fsSelection bit 7) switches to the typographic values.
                if u16_at(data, os2 + 62)? & 0x80 != 0 {
                    ascent = i16_at(data, os2 + 68)?;
                    descent = i16_at(data, os2 + 70)?;
                }
            }
            let height = ascent as f32 - descent as f32;
            let cmap = table(b"cmap")?;
            let subtable = (0..u16_at(data, cmap + 2)? as usize).find_map(|i| {
                let rec = cmap + 4 + 8 * i;
                let (platform, encoding) = (u16_at(data, rec)?, u16_at(data, rec + 2)?);
                let at = cmap + u32_at(data, rec + 4)? as usize;
                let unicode = platform == 0 || (platform == 3 && encoding == 1);
                (unicode && u16_at(data, at)? == 4).then_some(at)
            })?;
            let m = Metrics {
                data,
                cmap: subtable,
                loca: table(b"loca")?,
                long_loca: i16_at(data, head + 50)? == 1,
                glyf: table(b"glyf")?,
                glyphs: u16_at(data, table(b"maxp")? + 4)?,
                height,
            };
            (height > 0.0).then_some(m)
        }

        /// The glyph for `c` from the format-4 (BMP) cmap; 0 (.notdef) if none.
        fn glyph(&self, c: char) -> Option<u16> {
            let c = u16::try_from(c as u32).ok()?;
            let d = self.data;
            let segs2 = u16_at(d, self.cmap + 6)? as usize;
            let ends = self.cmap + 14;
            let starts = ends + segs2 + 2;
            let deltas = starts + segs2;
            let ranges = deltas + segs2;
            for i in (0..segs2).step_by(2) {
                if c > u16_at(d, ends + i)? {
                    continue;
                }
                let start = u16_at(d, starts + i)?;
                if c < start {
                    return Some(0);
                }
                let delta = u16_at(d, deltas + i)?;
                let range = u16_at(d, ranges + i)? as usize;
                if range == 0 {
                    return Some(c.wrapping_add(delta));
                }
                let at = ranges + i + range + 2 * (c - start) as usize;
                let g = u16_at(d, at)?;
                return Some(if g == 0 { 0 } else { g.wrapping_add(delta) });
            }
            Some(0)
        }

        fn x_min(&self, g: u16) -> Option<i16> {
            if g >= self.glyphs {
                return None;
            }
            let g = g as usize;
            let (start, end) = if self.long_loca {
                (u32_at(self.data, self.loca + 4 * g)? as usize, u32_at(self.data, self.loca + 4 * g + 4)? as usize)
            } else {
                (2 * u16_at(self.data, self.loca + 2 * g)? as usize, 2 * u16_at(self.data, self.loca + 2 * g + 2)? as usize)
            };
            if end <= start {
                return Some(0); // no outline
            }
            i16_at(self.data, self.glyf + start + 2)
        }

        /// Where `c`'s outline starts, in whole pixels from its pen position, at `size` px.
        pub fn x_min_px(&self, c: char, size: f64) -> i32 {
            let x_min = self.glyph(c).and_then(|g| self.x_min(g)).unwrap_or(0);
            (x_min as f32 * size as f32 / self.height).floor() as i32
        }
    }
}

/// A small PNG encoder (8-bit RGB, zlib with fixed-Huffman LZ77 blocks): chart images are
/// mostly long runs of white and grey, which this compresses well.
mod png {
    pub fn encode_rgb(rgb: &[u8], w: u32, h: u32) -> Vec<u8> {
        let stride = w as usize * 3;
        let mut raw = Vec::with_capacity((stride + 1) * h as usize);
        for row in rgb.chunks(stride).take(h as usize) {
            raw.push(0); // filter: none
            raw.extend_from_slice(row);
        }
        let mut out = Vec::with_capacity(raw.len() / 8 + 1024);
        out.extend_from_slice(b"\x89PNG\r\n\x1a\n");
        let mut ihdr = Vec::with_capacity(13);
        ihdr.extend_from_slice(&w.to_be_bytes());
        ihdr.extend_from_slice(&h.to_be_bytes());
        ihdr.extend_from_slice(&[8, 2, 0, 0, 0]); // 8-bit, RGB, deflate, no filter set, no interlace
        chunk(&mut out, b"IHDR", &ihdr);
        chunk(&mut out, b"IDAT", &zlib(&raw));
        chunk(&mut out, b"IEND", &[]);
        out
    }

    fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let start = out.len();
        out.extend_from_slice(kind);
        out.extend_from_slice(data);
        let crc = crc32(&out[start..]);
        out.extend_from_slice(&crc.to_be_bytes());
    }

    pub(super) fn crc32(bytes: &[u8]) -> u32 {
        static TABLE: std::sync::OnceLock<[u32; 256]> = std::sync::OnceLock::new();
        let table = TABLE.get_or_init(|| {
            let mut t = [0u32; 256];
            for (n, e) in t.iter_mut().enumerate() {
                let mut c = n as u32;
                for _ in 0..8 {
                    c = if c & 1 != 0 { 0xedb8_8320 ^ (c >> 1) } else { c >> 1 };
                }
                *e = c;
            }
            t
        });
        let mut c = 0xffff_ffffu32;
        for &b in bytes {
            c = table[((c ^ b as u32) & 0xff) as usize] ^ (c >> 8);
        }
        c ^ 0xffff_ffff
    }

    fn adler32(bytes: &[u8]) -> u32 {
        let (mut a, mut b) = (1u32, 0u32);
        for block in bytes.chunks(5552) {
            for &x in block {
                a += x as u32;
                b += a;
            }
            a %= 65521;
            b %= 65521;
        }
        (b << 16) | a
    }

    struct Bits {
        out: Vec<u8>,
        acc: u64,
        n: u32,
    }

    impl Bits {
        /// Appends the low `n` bits of `v`, least significant first.
        fn put(&mut self, v: u32, n: u32) {
            self.acc |= (v as u64) << self.n;
            self.n += n;
            while self.n >= 8 {
                self.out.push(self.acc as u8);
                self.acc >>= 8;
                self.n -= 8;
            }
        }

        /// Appends a Huffman code (stored most significant bit first).
        fn code(&mut self, code: u32, len: u32) {
            self.put(code.reverse_bits() >> (32 - len), len);
        }

        fn finish(mut self) -> Vec<u8> {
            if self.n > 0 {
                self.out.push(self.acc as u8);
            }
            self.out
        }
    }

    const LEN_BASE: [u16; 29] = [
        3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115,
        131, 163, 195, 227, 258,
    ];
    const LEN_EXTRA: [u8; 29] = [
        0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0,
    ];
    const DIST_BASE: [u16; 30] = [
        1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193, 257, 385, 513, 769, 1025, 1537,
        2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577,
    ];
    const DIST_EXTRA: [u8; 30] = [
        0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12,
        13, 13,
    ];

    /// The fixed literal/length code for symbol `s` (RFC 1951, 3.2.6).
    fn lit(bits: &mut Bits, s: u32) {
        match s {
            0..=143 => bits.code(0x30 + s, 8),
            144..=255 => bits.code(0x190 + (s - 144), 9),
            256..=279 => bits.code(s - 256, 7),
            _ => bits.code(0xc0 + (s - 280), 8),
        }
    }

    fn length(bits: &mut Bits, len: usize) {
        let i = LEN_BASE.partition_point(|&b| b as usize <= len) - 1;
        lit(bits, 257 + i as u32);
        bits.put((len - LEN_BASE[i] as usize) as u32, LEN_EXTRA[i] as u32);
    }

    fn distance(bits: &mut Bits, dist: usize) {
        let i = DIST_BASE.partition_point(|&b| b as usize <= dist) - 1;
        bits.code(i as u32, 5);
        bits.put((dist - DIST_BASE[i] as usize) as u32, DIST_EXTRA[i] as u32);
    }

    const WINDOW: usize = 32768;
    const MIN_MATCH: usize = 3;
    const MAX_MATCH: usize = 258;
    const HASH_BITS: u32 = 15;
    const MAX_CHAIN: usize = 48;

    fn hash(d: &[u8], i: usize) -> usize {
        let v = (d[i] as u32) << 16 | (d[i + 1] as u32) << 8 | d[i + 2] as u32;
        (v.wrapping_mul(0x9e37_79b1) >> (32 - HASH_BITS)) as usize
    }

    /// A zlib stream of `data`: one final fixed-Huffman block, greedy LZ77 with hash chains.
    pub(super) fn zlib(data: &[u8]) -> Vec<u8> {
        let mut bits = Bits {
            out: vec![0x78, 0x01],
            acc: 0,
            n: 0,
        };
        bits.put(1, 1); // BFINAL
        bits.put(1, 2); // BTYPE = fixed Huffman
        let none = usize::MAX;
        let mut head = vec![none; 1 << HASH_BITS];
        let mut prev = vec![none; WINDOW];
        let insert = |head: &mut Vec<usize>, prev: &mut Vec<usize>, i: usize| {
            if i + MIN_MATCH <= data.len() {
                let h = hash(data, i);
                prev[i % WINDOW] = head[h];
                head[h] = i;
            }
        };
        let mut i = 0;
        while i < data.len() {
            let mut best_len = 0;
            let mut best_dist = 0;
            if i + MIN_MATCH <= data.len() {
                let max = (data.len() - i).min(MAX_MATCH);
                let mut cand = head[hash(data, i)];
                let mut chain = 0;
                while cand != none && i - cand <= WINDOW - 1 && chain < MAX_CHAIN {
                    if data[cand + best_len.min(max - 1)] == data[i + best_len.min(max - 1)] {
                        let l = data[cand..]
                            .iter()
                            .zip(&data[i..i + max])
                            .take_while(|(a, b)| a == b)
                            .count();
                        if l > best_len {
                            best_len = l;
                            best_dist = i - cand;
                            if l == max {
                                break;
                            }
                        }
                    }
                    let next = prev[cand % WINDOW];
                    // Entries older than the window (or overwritten) end the chain.
                    if next == none || next >= cand {
                        break;
                    }
                    cand = next;
                    chain += 1;
                }
            }
            if best_len >= MIN_MATCH {
                length(&mut bits, best_len);
                distance(&mut bits, best_dist);
                for j in i..i + best_len {
                    insert(&mut head, &mut prev, j);
                }
                i += best_len;
            } else {
                lit(&mut bits, data[i] as u32);
                insert(&mut head, &mut prev, i);
                i += 1;
            }
        }
        lit(&mut bits, 256); // end of block
        let mut out = bits.finish();
        out.extend_from_slice(&adler32(data).to_be_bytes());
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_of_known_text() {
        assert_eq!(png::crc32(b"123456789"), 0xcbf4_3926);
    }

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
        let pts: Vec<(f64, f64)> = (0..10_000).map(|i| (i as f64, (i as f64 * 0.1).sin())).collect();
        let d = decimate(&pts, 100);
        assert!(d.len() <= 2 * 100 + 2);
        let max = d.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = d.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert!(max > 0.9999 && min < -0.9999);
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0));
    }
}
