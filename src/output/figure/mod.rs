//! What the figure writers share: the chart-paper look (`paper`: layout, colours, grid, axis
//! text), the bundled font and the [`Pen`] that draws text with it (`pen`), tick labels, axis
//! ranges and scales (`scale`), legends (`legend`), the stacked-panel layout every chart uses
//! (`panels`), and rendering in memory to PNG (`png`) or SVG bytes that are then written whole.
//!
//! Text uses the bundled DejaVu Sans through plotters' `ab_glyph` renderer, so drawing needs
//! no system fonts. PNG encoding is done here (`png.rs`): plotters' own encoder only writes to
//! a file path (which would bypass the atomic write) and the `image` crate behind it is not a
//! direct dependency of this crate.

mod legend;
mod panels;
mod paper;
mod pen;
mod png;
mod scale;

pub(crate) use legend::{Legend, Swatch};
pub(crate) use panels::{Layer, Mark, Panel, Panels};
pub(crate) use paper::{colour, gradient, CAPTION_H, CROSSING, INK, LAMP};
pub(crate) use pen::Pen;
pub(crate) use scale::{stretches, tight, Scale};

use crate::error::{Error, OutputProblem};
use crate::output::atomic::write_bytes;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// What drawing on a backend returns.
pub(crate) type Drawn<DB, T = ()> =
    Result<T, DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// A panel's plotting area, over the figure's scales.
pub(crate) type Plane<'a, DB> = ChartContext<'a, DB, Cartesian2d<Scale, Scale>>;

/// A figure that knows its size and can draw itself on any backend.
pub(crate) trait Drawing {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        pen: &Pen,
    ) -> Result<(), String>;
}

/// Renders `figure` in memory in `format` and writes it to `path` atomically.
pub(crate) fn render(path: &Path, format: Format, figure: &impl Drawing) -> Result<(), Error> {
    let shown = path.display().to_string();
    let bytes = bytes(format, figure).map_err(|problem| Error::output(&shown, problem))?;
    write_bytes(path, &bytes)
}

/// Renders `figure` in memory as PNG or SVG bytes.
pub(crate) fn bytes(format: Format, figure: &impl Drawing) -> Result<Vec<u8>, OutputProblem> {
    pen::register_fonts().map_err(OutputProblem::Font)?;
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

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Format {
    Png,
    Svg,
}

impl Format {
    pub(crate) fn of(path: &Path) -> Result<Self, Error> {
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
