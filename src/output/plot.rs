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
use plotters::style::FontStyle;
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
                figure.draw(&root).map_err(drawn)?;
                root.present().map_err(|e| drawn(e.to_string()))?;
            }
            png::encode_rgb(&rgb, w, h)
        }
        Format::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
                figure.draw(&root).map_err(drawn)?;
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

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let title_style = (FONT, 24).into_font().color(&BLACK);
        root.draw(&Text::new(
            self.title.clone(),
            (WIDTH as i32 / 2, 12),
            title_style.pos(Pos::new(HPos::Center, VPos::Top)),
        ))
        .map_err(e)?;
        self.draw_legend(root).map_err(e)?;

        let top = TITLE_H + self.legend_h();
        let n = self.panels.len();
        let mut breaks: Vec<u32> = (0..=n).map(|i| top + i as u32 * PANEL_H).collect();
        // The last band holds the bottom panel's time axis; it is merged into that panel.
        breaks.pop();
        let bands = root.split_by_breakpoints::<u32, u32, _, _>([], &breaks);
        // bands[0] is the title and legend; then one band per panel.
        for (i, (panel, area)) in self.panels.iter().zip(bands.iter().skip(1)).enumerate() {
            let bottom = i + 1 == n;
            let area = if bottom {
                area.margin(0, BOTTOM_MARGIN, 0, 0)
            } else {
                area.clone()
            };
            self.draw_panel(panel, &area, bottom).map_err(e)?;
        }
        Ok(())
    }

    fn draw_legend<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let style = (FONT, 15).into_font().color(&INK);
        let left = (LEFT_MARGIN + Y_LABEL_W) as i32;
        for (r, row) in self.legend_rows.iter().enumerate() {
            let y = (TITLE_H + r as u32 * LEGEND_ROW_H + LEGEND_ROW_H / 2) as i32;
            let mut x = left;
            for &k in row {
                let c = colour(k);
                root.draw(&PathElement::new(
                    vec![(x, y), (x + LEGEND_SWATCH as i32, y)],
                    c.stroke_width(3),
                ))?;
                x += LEGEND_SWATCH as i32 + 8;
                root.draw(&Text::new(
                    self.legends[k].clone(),
                    (x, y),
                    style.pos(Pos::new(HPos::Left, VPos::Center)),
                ))?;
                x += text_width(&self.legends[k], 15) as i32 + LEGEND_GAP as i32;
            }
        }
        Ok(())
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        panel: &Panel,
        area: &DrawingArea<DB, Shift>,
        bottom: bool,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let (x0, x1) = self.x_range;
        let (y0, y1) = panel.y_range;
        let mut chart = ChartBuilder::on(area)
            .margin_left(LEFT_MARGIN)
            .margin_right(RIGHT_MARGIN)
            .margin_top(CAPTION_H)
            .x_label_area_size(if bottom { X_AXIS_H } else { 0 })
            .y_label_area_size(Y_LABEL_W)
            .build_cartesian_2d(x0..x1, y0..y1)?;

        let label_style = (FONT, 13).into_font().color(&INK);
        let desc_style = (FONT, 15).into_font().color(&BLACK);
        let mut mesh = chart.configure_mesh();
        mesh.bold_line_style(GRID_BOLD.stroke_width(1))
            .light_line_style(GRID_LIGHT.stroke_width(1))
            .axis_style(FRAME.stroke_width(1))
            .x_labels(12)
            .y_labels(6)
            .max_light_lines(4)
            .label_style(label_style)
            .axis_desc_style(desc_style)
            .y_desc(panel.y_desc.as_str());
        if bottom {
            mesh.x_desc("time (s)");
        }
        mesh.draw()?;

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

        if let Some(caption) = &panel.caption {
            let style = (FONT, 15).into_font().color(&INK);
            area.draw(&Text::new(
                caption.clone(),
                ((LEFT_MARGIN + Y_LABEL_W) as i32, CAPTION_H as i32 / 2 + 1),
                style.pos(Pos::new(HPos::Left, VPos::Center)),
            ))?;
        }
        Ok(())
    }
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
        let w = LEGEND_SWATCH + 8 + text_width(l, 15) + LEGEND_GAP;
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
fn text_width(text: &str, size: u32) -> u32 {
    if register_fonts().is_ok() {
        if let Ok((w, _)) = (FONT, size).into_font().box_size(text) {
            return w;
        }
    }
    text.chars().count() as u32 * size * 2 / 3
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
