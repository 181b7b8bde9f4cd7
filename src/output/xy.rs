//! X–Y plots: one recorder channel against another, as the machine's X–Y recorder drew them
//! (phase portraits, Lissajous figures). PNG or SVG, rendered in memory and written whole,
//! on the same chart paper as the strip charts (see `figure`).

use super::figure::{self, stretches, Format, Layer, Legend, Panel, Panels, Scale, Swatch};
use crate::error::Error;
use crate::trace::{ChannelMeta, Record, Row};
use std::path::Path;

/// Points per curve beyond which [`Xy`] keeps every other row (and so on, doubling): the
/// pen's path stays smooth at a figure's resolution while memory and SVG size stay bounded.
const MAX_POINTS: usize = 8192;

/// The pen's path of one run on the X–Y recorder, recorded as the rows arrive in bounded
/// memory: the rows at multiples of a stride (1, doubling whenever more than
/// `MAX_POINTS` (8192) are held). A non-finite value or a new rep-op repetition lifts the pen.
#[derive(Clone, Debug)]
pub struct Xy {
    x: ChannelMeta,
    y: ChannelMeta,
    at: (usize, usize),
    /// (row, x, y); a NaN pair is a pen lift.
    points: Vec<(u64, f64, f64)>,
    stride: u64,
    rows: u64,
    rep: Option<u32>,
}

impl Xy {
    /// The recorder of channel `x` against channel `y`, by their indices in `channels` (the
    /// caller checked them).
    pub fn new(channels: &[ChannelMeta], x: usize, y: usize) -> Self {
        Xy {
            x: channels[x].clone(),
            y: channels[y].clone(),
            at: (x, y),
            points: Vec::new(),
            stride: 1,
            rows: 0,
            rep: None,
        }
    }

    fn lift(&mut self) {
        if self.points.last().is_some_and(|p| p.1.is_finite()) {
            self.points.push((self.rows, f64::NAN, f64::NAN));
        }
    }

    /// The points drawn, pen lifts as NaN.
    fn path(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.points.iter().map(|p| (p.1, p.2))
    }
}

impl Record for Xy {
    fn row(&mut self, row: &Row) {
        let n = self.rows;
        if n > 0 && row.rep != self.rep {
            self.lift();
        }
        self.rep = row.rep;
        let (x, y) = (row.values[self.at.0], row.values[self.at.1]);
        if !(x.is_finite() && y.is_finite()) {
            self.lift();
        } else if n.is_multiple_of(self.stride) {
            self.points.push((n, x, y));
            if self.points.len() > MAX_POINTS {
                self.stride *= 2;
                let s = self.stride;
                self.points
                    .retain(|p| !p.1.is_finite() || p.0.is_multiple_of(s));
            }
        }
        self.rows += 1;
    }
}

/// Writes `runs` (legend, path) as an X–Y plot: channel Y of each run against its channel X,
/// overlaid in distinct colours with a legend when there are several, the start of each
/// path marked. Axes in physical units, labelled with the channels' names and units; when
/// both channels share a unit, one unit is as long on either axis (a circle stays round).
/// PNG or SVG by the extension; written atomically.
pub fn write_xy(path: &Path, title: &str, runs: &[(String, &Xy)]) -> Result<(), Error> {
    let format = Format::of(path)?;
    let figure =
        prepare(title, runs).map_err(|e| Error::Input(format!("{}: {e}", path.display())))?;
    figure::render(path, format, &figure)
}

/// Width of the plotting area (the figure's width less the y axis and margins) and the
/// tallest panel an X–Y plot takes.
const PLOT_W: f64 = 862.0;
const MAX_H: f64 = 700.0;
const MIN_H: f64 = 320.0;

fn describe(c: &ChannelMeta) -> String {
    if c.unit.trim().is_empty() {
        c.name.clone()
    } else {
        format!("{} ({})", c.name, c.unit)
    }
}

fn prepare(title: &str, runs: &[(String, &Xy)]) -> Result<Panels, String> {
    let (_, first) = runs.first().ok_or("nothing to plot: no runs were given")?;
    let all = || runs.iter().flat_map(|(_, r)| r.path());
    let finite = || all().filter(|p| p.0.is_finite() && p.1.is_finite());
    if finite().next().is_none() {
        return Err(format!(
            "nothing to plot: {} against {} has no finite samples",
            first.y.name, first.x.name
        ));
    }
    let mut x = Scale::linear(finite().map(|p| p.0));
    let mut y = Scale::linear(finite().map(|p| p.1));
    let mut height = 540.0;
    if first.x.unit == first.y.unit {
        // One unit as long on both axes: the panel's height follows the ranges, within
        // bounds; beyond them the shorter range is widened about its middle.
        let (w, h) = (x.hi() - x.lo(), y.hi() - y.lo());
        height = (PLOT_W * h / w).clamp(MIN_H, MAX_H);
        let per_px = (w / PLOT_W).max(h / height);
        let centred = |s: &Scale, px: f64| {
            let mid = (s.lo() + s.hi()) / 2.0;
            Scale::between(mid - per_px * px / 2.0, mid + per_px * px / 2.0)
        };
        x = centred(&x, PLOT_W);
        y = centred(&y, height);
    }
    let mut layers = Vec::new();
    for (k, (_, run)) in runs.iter().enumerate().rev() {
        let colour = figure::colour(k);
        let runs_of = stretches(run.path(), &x, &y);
        let start = runs_of.first().and_then(|r| r.first().copied());
        layers.push(Layer::Line {
            runs: runs_of,
            colour,
            thinned: false,
        });
        layers.extend(start.map(|p| Layer::Dots(vec![p], colour)));
    }
    let legend = if runs.len() > 1 {
        let entries = runs.iter().enumerate();
        Legend::new(
            entries
                .map(|(k, (l, _))| (l.clone(), Swatch::Line(figure::colour(k))))
                .collect(),
        )
    } else {
        Legend::none()
    };
    let what = |c: &ChannelMeta| c.label.clone().unwrap_or_else(|| c.name.clone());
    let mut panel = Panel::new(
        height as u32 + figure::CAPTION_H,
        y,
        &describe(&first.y),
        layers,
    );
    panel.y_labels = 8;
    panel.caption = Some(format!(
        "{} against {} (• where each run starts)",
        what(&first.y),
        what(&first.x)
    ));
    Ok(Panels {
        title: title.to_string(),
        legend,
        x,
        x_desc: describe(&first.x),
        panels: vec![panel],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trace::Row;

    fn meta(name: &str) -> ChannelMeta {
        ChannelMeta {
            name: name.into(),
            unit: "V".into(),
            label: None,
        }
    }

    fn feed(xy: &mut Xy, rows: impl Iterator<Item = (f64, f64, Option<u32>)>) {
        for (a, b, rep) in rows {
            xy.row(&Row {
                t: 0.0,
                problem_time: None,
                segment: None,
                rep,
                values: &[b, a],
                lamps: &[],
                amps: &[],
            });
        }
    }

    #[test]
    fn long_paths_are_thinned_in_bounded_memory() {
        let mut xy = Xy::new(&[meta("y"), meta("x")], 1, 0);
        let n = 100_000;
        feed(
            &mut xy,
            (0..n).map(|i| {
                let t = i as f64 * 1e-3;
                (t.cos(), t.sin(), None)
            }),
        );
        assert!(xy.points.len() <= MAX_POINTS, "{}", xy.points.len());
        assert!(xy.points.len() > MAX_POINTS / 2);
        // Every point kept is a row of the stride, with its own values.
        for &(r, a, b) in &xy.points {
            assert!(r.is_multiple_of(xy.stride));
            let t = r as f64 * 1e-3;
            assert_eq!((a, b), (t.cos(), t.sin()));
        }
    }

    #[test]
    fn the_pen_lifts_at_gaps_and_repetitions() {
        let mut xy = Xy::new(&[meta("y"), meta("x")], 1, 0);
        let rows = [
            (0.0, 0.0, Some(1)),
            (1.0, 1.0, Some(1)),
            (2.0, 2.0, Some(2)),
            (f64::NAN, 3.0, Some(2)),
            (4.0, 4.0, Some(2)),
        ];
        feed(&mut xy, rows.into_iter());
        let breaks = xy.points.iter().filter(|p| p.1.is_nan()).count();
        assert_eq!(breaks, 2);
        assert_eq!(xy.points.len(), 6);
    }
}
