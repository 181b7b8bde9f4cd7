//! X–Y charts: frequency responses (Bode style), root loci in the s-plane, and transient
//! measures against a pot setting. PNG or SVG, rendered in memory and then written whole,
//! on the same chart paper as the strip charts (see `figure`).

use super::figure::{self, stretches, Format, Layer, Legend, Mark, Panel, Panels, Scale, Swatch};
use crate::analysis::roots::LocusPoint;
use crate::error::Error;
use std::path::Path;

/// How a root locus is framed and labelled.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LocusView {
    /// The pot's meaning as the patch declares it (display name, factor), for the legend
    /// (`k_c = 23.1`, see `output::legend::label`); `None`: `Q15 = 0.2310`.
    pub meaning: Option<(String, f64)>,
    /// The Re s range shown; `None`: automatic (the dominant roots and the imaginary axis).
    pub xlim: Option<(f64, f64)>,
    /// The Im s range shown; `None`: automatic.
    pub ylim: Option<(f64, f64)>,
    /// Where the locus crosses into the right half-plane: the setting and ω (rad/s, ≥ 0).
    pub crossing: Option<(f64, f64)>,
}

/// Writes the s-plane of a root locus: every finite eigenvalue of every setting of `pot` as a
/// marker shaded from blue (the first setting) to red (the last), the roots joined in setting
/// order where they can be followed from one setting to the next with arrowheads pointing
/// the way the setting grows, the first setting's roots marked × and the last's ○, the
/// crossing into the right half-plane marked with its setting and frequency, and the
/// imaginary axis drawn. Framed as `view` says: by default around the imaginary axis and the
/// dominant roots, leaving out far ones (counted in a caption). PNG or SVG by the
/// extension; written atomically.
pub fn locus(
    path: &Path,
    title: &str,
    pot: &str,
    points: &[LocusPoint],
    view: &LocusView,
) -> Result<(), Error> {
    let format = Format::of(path)?;
    let chart = locus_chart(title, pot, points, view).map_err(|e| nothing(path, e))?;
    figure::render(path, format, &chart)
}

/// Writes transient measures against the setting of `pot` (figure 15 of the thesis): the
/// overshoot λ above the normalised damping time Δ, each a line through its points in order of
/// setting (a missing value breaks the line). PNG or SVG by the extension; written atomically.
pub fn measures(
    path: &Path,
    title: &str,
    pot: &str,
    points: &[(f64, Option<f64>, Option<f64>)],
) -> Result<(), Error> {
    let format = Format::of(path)?;
    let chart = measures_chart(title, pot, points).map_err(|e| nothing(path, e))?;
    figure::render(path, format, &chart)
}

/// How a frequency response is put on paper.
#[derive(Clone, Debug, PartialEq)]
pub struct Axes {
    /// A logarithmic frequency axis (as the sweep's spacing, `--log`).
    pub log_freq: bool,
    /// The gain axis: linear, logarithmic or in decibels.
    pub gain: GainAxis,
    /// The reference frequency ω_m in rad/s: the frequency axis is then ω/ω_m (2πf/ω_m), as
    /// the thesis plots it; `None`: hertz.
    pub omega: Option<f64>,
    /// What the gain is the ratio of (`ẋ/ż`), for the gain axis's description.
    pub ratio: String,
}

/// The gain axis of a frequency response.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GainAxis {
    /// The ratio on a linear axis.
    Linear,
    /// The ratio on a logarithmic axis.
    Log,
    /// 20·log10 of the ratio, in dB, on a linear axis.
    Db,
}

impl Axes {
    /// Hertz, the gain logarithmic with a logarithmic frequency axis and linear otherwise.
    pub fn new(log_freq: bool) -> Self {
        Axes {
            log_freq,
            gain: if log_freq {
                GainAxis::Log
            } else {
                GainAxis::Linear
            },
            omega: None,
            ratio: String::new(),
        }
    }

    /// A row (Hz, gain, degrees) as drawn: the frequency in Hz or ω/ω_m, the gain as a
    /// ratio or in dB (a gain of 0 is −∞ dB: off the paper).
    fn place(&self, (f, g, p): (f64, f64, f64)) -> (f64, f64, f64) {
        let x = match self.omega {
            Some(w) => std::f64::consts::TAU * f / w,
            None => f,
        };
        let y = match self.gain {
            GainAxis::Db => 20.0 * g.log10(),
            _ => g,
        };
        (x, y, p)
    }

    fn x_desc(&self) -> String {
        match self.omega {
            Some(w) => format!("ω/ω_m (ω_m = {} rad/s)", crate::number::g(w)),
            None => "frequency (Hz)".into(),
        }
    }

    fn gain_desc(&self) -> String {
        let ratio = if self.ratio.is_empty() {
            String::new()
        } else {
            format!(" {}", self.ratio)
        };
        match self.gain {
            GainAxis::Db => format!("gain{ratio} (dB)"),
            _ => format!("gain{ratio}"),
        }
    }
}

/// Gain and phase against frequency; several series (e.g. one per pot setting) overlaid.
///
/// Two panels over a shared frequency axis (hertz, or ω/ω_m): gain above (linear, log or dB
/// as `axes` say; points a log axis cannot take are left out), phase in degrees below, as
/// given (unwrapped by the caller). The first series is drawn as points joined by a line, the
/// others as lines beneath it, with a legend when there are several. PNG or SVG by the
/// extension; written atomically.
#[allow(clippy::type_complexity)] // the rows as `analog freq` makes them: (Hz, gain, degrees)
pub fn response(
    path: &Path,
    title: &str,
    series: &[(String, Vec<(f64, f64, f64)>)],
    axes: &Axes,
) -> Result<(), Error> {
    let format = Format::of(path)?;
    let chart = response_chart(title, series, axes, false).map_err(|e| nothing(path, e))?;
    figure::render(path, format, &chart)
}

/// As [`response()`], for a sweep over its model: the first series (the swept points) as
/// markers alone (as a line beyond 200 points), so that the others (a dense model curve)
/// show beneath them.
#[allow(clippy::type_complexity)] // the rows as `analog freq` makes them: (Hz, gain, degrees)
pub fn sweep_response(
    path: &Path,
    title: &str,
    series: &[(String, Vec<(f64, f64, f64)>)],
    axes: &Axes,
) -> Result<(), Error> {
    let format = Format::of(path)?;
    let chart = response_chart(title, series, axes, true).map_err(|e| nothing(path, e))?;
    figure::render(path, format, &chart)
}

fn nothing(path: &Path, why: String) -> Error {
    Error::Input(format!("{}: nothing to plot: {why}", path.display()))
}

/// At most this many points of a series get markers (more would only blot the line).
const MAX_MARKED: usize = 200;
/// At most this many settings of a locus are drawn (evenly chosen, first and last kept).
const MAX_SETTINGS: usize = 1000;
/// Roots of successive settings further apart than this (in plot widths and heights) are
/// not joined: they are more likely two different roots than one that moved.
const MAX_JOIN: f64 = 0.25;

/// A named series of (frequency in Hz, gain, phase in degrees).
type Series = (String, Vec<(f64, f64, f64)>);
/// A pot setting with its overshoot and normalised damping time.
type Measures = (f64, Option<f64>, Option<f64>);

/// `dots_only`: the first series' markers without the line through them.
fn response_chart(
    title: &str,
    series: &[Series],
    axes: &Axes,
    dots_only: bool,
) -> Result<Panels, String> {
    if series.iter().all(|(_, rows)| rows.is_empty()) {
        return Err("the frequency response has no points".into());
    }
    let placed: Vec<Series> = series
        .iter()
        .map(|(name, rows)| (name.clone(), rows.iter().map(|&r| axes.place(r)).collect()))
        .collect();
    let series = &placed[..];
    let log = axes.gain == GainAxis::Log;
    let all = || series.iter().flat_map(|(_, rows)| rows.iter().copied());
    let x = axis(all().map(|r| r.0), axes.log_freq)
        .ok_or("the frequency response has no positive finite frequencies")?;
    let in_x = |r: &(f64, f64, f64)| x.admits(r.0);
    let gain = axis(all().filter(in_x).map(|r| r.1), log);
    let phases = || all().filter(in_x).map(|r| r.2).filter(|p| p.is_finite());
    if gain.is_none() && phases().next().is_none() {
        return Err(if log {
            "the frequency response has no positive finite gains or finite phases".into()
        } else {
            "the frequency response has no finite gains or phases".into()
        });
    }
    let gain = gain.unwrap_or_else(|| Scale::linear(std::iter::empty()));
    let phase = Scale::degrees(phases());

    // The first series on top: the others are drawn first.
    let order: Vec<usize> = (1..series.len()).chain([0]).collect();
    let mut gain_layers = Vec::new();
    let mut phase_layers = Vec::new();
    for &k in &order {
        let rows = &series[k].1;
        let colour = figure::colour(k);
        let g = stretches(rows.iter().map(|r| (r.0, r.1)), &x, &gain);
        let p = stretches(rows.iter().map(|r| (r.0, r.2)), &x, &phase);
        for (layers, segs) in [(&mut gain_layers, g), (&mut phase_layers, p)] {
            let count: usize = segs.iter().map(Vec::len).sum();
            let dots = (k == 0 && count <= MAX_MARKED).then(|| segs.concat());
            if !(dots_only && dots.is_some()) {
                layers.push(Layer::Line {
                    runs: segs,
                    colour,
                    thinned: false,
                });
            }
            if let Some(dots) = dots {
                layers.push(Layer::Dots(dots, colour));
            }
        }
    }
    let legend = if series.len() > 1 {
        let entries = series.iter().enumerate().map(|(k, (name, rows))| {
            let c = figure::colour(k);
            let marked = k == 0 && rows.len() <= MAX_MARKED;
            let swatch = if marked && dots_only {
                Swatch::Dot(c)
            } else if marked {
                Swatch::Marked(c)
            } else {
                Swatch::Line(c)
            };
            (name.clone(), swatch)
        });
        Legend::new(entries.collect())
    } else {
        Legend::none()
    };
    let panels = vec![
        Panel::new(300, gain, &axes.gain_desc(), gain_layers),
        Panel::new(240, phase, "phase (deg)", phase_layers),
    ];
    Ok(Panels {
        title: title.to_string(),
        legend,
        x,
        x_desc: axes.x_desc(),
        panels,
    })
}

fn axis(values: impl Iterator<Item = f64>, log: bool) -> Option<Scale> {
    if log {
        Scale::log(values)
    } else {
        let values: Vec<f64> = values.filter(|v| v.is_finite()).collect();
        (!values.is_empty()).then(|| Scale::linear(values.into_iter()))
    }
}

fn measures_chart(title: &str, pot: &str, points: &[Measures]) -> Result<Panels, String> {
    let mut rows: Vec<Measures> = points
        .iter()
        .filter(|r| r.0.is_finite())
        .map(|&(s, a, b)| {
            let keep = |v: Option<f64>| v.filter(|v| v.is_finite());
            (s, keep(a), keep(b))
        })
        .filter(|r| r.1.is_some() || r.2.is_some())
        .collect();
    if rows.is_empty() {
        return Err(format!(
            "no setting of {pot} has a finite overshoot or damping time"
        ));
    }
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    let x = Scale::linear(rows.iter().map(|r| r.0));
    let colour = figure::colour(0);
    let panel = |height, desc: &str, pick: fn(&Measures) -> Option<f64>| {
        let y = Scale::linear(rows.iter().filter_map(pick));
        let segs = stretches(
            rows.iter().map(|r| (r.0, pick(r).unwrap_or(f64::NAN))),
            &x,
            &y,
        );
        let empty = segs.is_empty();
        let dots = Layer::Dots(segs.concat(), colour);
        let line = Layer::Line {
            runs: segs,
            colour,
            thinned: false,
        };
        let mut p = Panel::new(height, y, desc, vec![line, dots]);
        if empty {
            p.caption = Some("no values".into());
        }
        p
    };
    let panels = vec![
        panel(240, "overshoot λ", |r| r.1),
        panel(240, "normalised damping time Δ", |r| r.2),
    ];
    Ok(Panels {
        title: title.to_string(),
        legend: Legend::none(),
        x,
        x_desc: pot.to_string(),
        panels,
    })
}

/// Roots further from the origin than this many times the dominant roots' typical modulus
/// are left out of the automatic view.
const FAR: f64 = 10.0;
/// Arrowheads along each followed root.
const ARROWS: usize = 5;

fn locus_chart(
    title: &str,
    pot: &str,
    points: &[LocusPoint],
    view: &LocusView,
) -> Result<Panels, String> {
    // Settings evenly chosen when there are very many; first and last always kept.
    let picked: Vec<&LocusPoint> = if points.len() > MAX_SETTINGS {
        let last = points.len() - 1;
        (0..MAX_SETTINGS)
            .map(|i| &points[i * last / (MAX_SETTINGS - 1)])
            .collect()
    } else {
        points.iter().collect()
    };
    let roots: Vec<Vec<(f64, f64)>> = picked
        .iter()
        .map(|p| {
            let finite = p
                .eigenvalues
                .iter()
                .filter(|e| e.re.is_finite() && e.im.is_finite());
            finite.map(|e| (e.re, e.im)).collect()
        })
        .collect();
    if roots.iter().all(Vec::is_empty) {
        return Err(if points.is_empty() {
            format!("the locus over {pot} has no settings")
        } else {
            format!("the locus over {pot} has no finite eigenvalues")
        });
    }
    let crossing: Vec<(f64, f64)> = view
        .crossing
        .iter()
        .filter(|c| c.1.is_finite())
        .flat_map(|c| [(0.0, c.1.abs()), (0.0, -c.1.abs())])
        .collect();
    let (x, y) = frame(&roots, &crossing, view);
    let shown = |p: &(f64, f64)| x.lo() <= p.0 && p.0 <= x.hi() && y.lo() <= p.1 && p.1 <= y.hi();

    // Where each setting lies along the gradient: by value, or by position if that fails.
    let (first, last) = (picked[0].setting, picked[picked.len() - 1].setting);
    let by_value = first.is_finite() && last.is_finite() && first != last;
    let along = |i: usize| {
        let s = picked[i].setting;
        if by_value && s.is_finite() {
            (s - first) / (last - first)
        } else if picked.len() > 1 {
            i as f64 / (picked.len() - 1) as f64
        } else {
            0.0
        }
    };
    let shade = |i: usize| figure::gradient(along(i));

    let mut layers = Vec::new();
    let (sx, sy) = (x.hi() - x.lo(), y.hi() - y.lo());
    // Arrowheads at a few settings along the way, on the moves that show.
    let n = roots.len();
    let arrow_at: Vec<usize> = (1..=ARROWS).map(|k| k * n / (ARROWS + 1)).collect();
    let mut arrows: Vec<((f64, f64), (f64, f64))> = Vec::new();
    for (i, w) in roots.windows(2).enumerate() {
        let colour = figure::gradient((along(i) + along(i + 1)) / 2.0);
        for (a, b) in track(&w[0], &w[1], sx, sy) {
            let (p, q) = (w[0][a], w[1][b]);
            if shown(&p) && shown(&q) {
                layers.push(Layer::Thin(vec![p, q], colour));
                if arrow_at.contains(&i) {
                    arrows.push((p, q));
                }
            }
        }
    }
    for (i, r) in roots.iter().enumerate() {
        let dots: Vec<(f64, f64)> = r.iter().copied().filter(shown).collect();
        layers.push(Layer::Dots(dots, shade(i)));
    }
    // In ink: on a root's own colour an arrowhead would vanish among its markers.
    let arrowed = !arrows.is_empty();
    layers.push(Layer::Arrows(arrows, figure::INK));
    let hidden = roots.iter().flatten().filter(|p| !shown(p)).count();
    let total: usize = roots.iter().map(Vec::len).sum();

    let meaning = view.meaning.as_ref().map(|(n, f)| (n.as_str(), *f));
    let label = |v: f64| crate::output::legend::label(pot, meaning, v);
    let name = meaning.map_or(pot, |m| m.0);
    let mut legend = Vec::new();
    let swatch = Swatch::Gradient(shade(0), shade(picked.len() - 1));
    if picked.len() > 1 {
        let [a, b] = [label(first), label(last)];
        legend.push((format!("{a} … {b}"), swatch));
        layers.push(Layer::Marks(roots[0].clone(), Mark::Cross, figure::INK));
        layers.push(Layer::Marks(roots[n - 1].clone(), Mark::Ring, figure::INK));
        let open = if first == 0.0 {
            "open-loop poles"
        } else {
            "roots at the first setting"
        };
        legend.push((
            format!("{open} ({a})"),
            Swatch::Mark(Mark::Cross, figure::INK),
        ));
        legend.push((
            format!("roots at the last setting ({b}): towards the loop's zeros"),
            Swatch::Mark(Mark::Ring, figure::INK),
        ));
        if arrowed {
            legend.push((format!("increasing {name}"), Swatch::Arrow(figure::INK)));
        }
    } else {
        legend.push((label(first), swatch));
    }
    if let Some((setting, omega)) = view.crossing {
        let text = format!(
            "crossing: {}, ω = {} rad/s ({} Hz)",
            label(setting),
            crate::number::g(round_sig(omega.abs(), 4)),
            crate::number::g(round_sig(omega.abs() / std::f64::consts::TAU, 4))
        );
        layers.push(Layer::Marks(crossing.clone(), Mark::Ring, figure::CROSSING));
        layers.push(Layer::Dots(crossing.clone(), figure::CROSSING));
        if let Some(top) = crossing.first() {
            layers.push(Layer::Note(*top, text.clone(), figure::CROSSING));
        }
        legend.push((text, Swatch::Dot(figure::CROSSING)));
    }

    let mut panel = Panel::new(560, y, "Im s (1/s)", layers);
    panel.y_labels = 10;
    panel.imaginary_axis = true;
    if hidden > 0 {
        panel.caption = Some(format!("{hidden} of {total} roots lie outside this view"));
    }
    Ok(Panels {
        title: title.to_string(),
        legend: Legend::new(legend),
        x,
        x_desc: "Re s (1/s)".into(),
        panels: vec![panel],
    })
}

/// `v` to `digits` significant digits.
fn round_sig(v: f64, digits: i32) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let p = 10f64.powi(digits - 1 - v.abs().log10().floor() as i32);
    (v * p).round() / p
}

/// The view of a locus: the limits given, else the imaginary axis, the crossing and every
/// root within [`FAR`] times the dominant roots' typical modulus (the median over the
/// settings of the modulus of each setting's rightmost root), padded by 5 %.
fn frame(roots: &[Vec<(f64, f64)>], crossing: &[(f64, f64)], view: &LocusView) -> (Scale, Scale) {
    let mut dominant: Vec<f64> = roots
        .iter()
        .filter_map(|r| r.iter().max_by(|a, b| a.0.total_cmp(&b.0)))
        .map(|r| r.0.hypot(r.1))
        .collect();
    dominant.sort_by(f64::total_cmp);
    let typical = dominant.get(dominant.len() / 2).copied().unwrap_or(0.0);
    let reach = if typical > 0.0 {
        FAR * typical
    } else {
        f64::INFINITY
    };
    let near: Vec<(f64, f64)> = roots
        .iter()
        .flatten()
        .copied()
        .filter(|r| r.0.hypot(r.1) <= reach)
        .chain(crossing.iter().copied())
        .collect();
    // Nothing near (every root far from a root at the origin): the whole plane.
    let near = if near.is_empty() {
        roots.iter().flatten().copied().collect()
    } else {
        near
    };
    let x = match view.xlim {
        Some((lo, hi)) => Scale::between(lo, hi),
        None => Scale::linear(near.iter().map(|r| r.0).chain([0.0])),
    };
    let in_x = |r: &&(f64, f64)| x.lo() <= r.0 && r.0 <= x.hi();
    let y = match view.ylim {
        Some((lo, hi)) => Scale::between(lo, hi),
        None if near.iter().filter(in_x).any(|r| r.1 != 0.0) => {
            Scale::linear(near.iter().filter(in_x).flat_map(|r| [r.1, -r.1]))
        }
        None => {
            // Real roots only: a strip of plane around the real axis, a quarter as tall as wide.
            let h = (x.hi() - x.lo()) / 4.0;
            Scale::between(-h, h)
        }
    };
    (x, y)
}

/// Pairs each root of one setting with the nearest still unpaired root of the next (the
/// closest pairs first, distances in plot widths and heights), leaving out far jumps.
fn track(prev: &[(f64, f64)], next: &[(f64, f64)], sx: f64, sy: f64) -> Vec<(usize, usize)> {
    let (sx, sy) = (sx.max(f64::MIN_POSITIVE), sy.max(f64::MIN_POSITIVE));
    let mut pairs: Vec<(f64, usize, usize)> = Vec::with_capacity(prev.len() * next.len());
    for (i, a) in prev.iter().enumerate() {
        for (j, b) in next.iter().enumerate() {
            let d = ((a.0 - b.0) / sx).hypot((a.1 - b.1) / sy);
            if d <= MAX_JOIN {
                pairs.push((d, i, j));
            }
        }
    }
    pairs.sort_by(|p, q| p.0.total_cmp(&q.0));
    let (mut used_a, mut used_b) = (vec![false; prev.len()], vec![false; next.len()]);
    let mut out = Vec::new();
    for (_, i, j) in pairs {
        if !used_a[i] && !used_b[j] {
            used_a[i] = true;
            used_b[j] = true;
            out.push((i, j));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn responses_are_placed_in_decibels_and_frequency_ratios() {
        let mut axes = Axes::new(true);
        assert_eq!(axes.place((2.0, 10.0, -90.0)), (2.0, 10.0, -90.0));
        axes.gain = GainAxis::Db;
        axes.omega = Some(30.0);
        let (x, y, p) = axes.place((30.0 / std::f64::consts::TAU, 0.01, -720.0));
        assert!((x - 1.0).abs() < 1e-15 && (y + 40.0).abs() < 1e-12 && p == -720.0);
        // A gain of 0 is off the paper, not a number on it.
        assert_eq!(axes.place((1.0, 0.0, 0.0)).1, f64::NEG_INFINITY);
        assert_eq!(axes.x_desc(), "ω/ω_m (ω_m = 30 rad/s)");
        axes.ratio = "ẋ/ż".into();
        assert_eq!(axes.gain_desc(), "gain ẋ/ż (dB)");
    }

    #[test]
    fn the_view_leaves_out_far_roots_but_keeps_the_crossing() {
        // A pair near the axis and a root running off to −1000 over ten settings.
        let roots: Vec<Vec<(f64, f64)>> = (0..10)
            .map(|i| {
                let k = i as f64;
                vec![
                    (-1.0 + 0.1 * k, 2.0),
                    (-1.0 + 0.1 * k, -2.0),
                    (-100.0 * (k + 1.0), 0.0),
                ]
            })
            .collect();
        let (x, y) = frame(&roots, &[(0.0, 3.0), (0.0, -3.0)], &LocusView::default());
        assert!(x.lo() > -2.0 && x.lo() < -1.0 && x.hi() > 0.0, "{x:?}");
        assert!(y.hi() > 3.0 && y.hi() < 3.5 && y.lo() < -3.0, "{y:?}");
        let given = LocusView {
            xlim: Some((-5.0, 1.0)),
            ylim: Some((-1.0, 1.0)),
            ..LocusView::default()
        };
        let (x, y) = frame(&roots, &[], &given);
        assert_eq!((x.lo(), x.hi(), y.lo(), y.hi()), (-5.0, 1.0, -1.0, 1.0));
    }

    #[test]
    fn roots_are_followed_to_their_nearest_successors() {
        let prev = [(-1.0, 1.0), (-1.0, -1.0), (-5.0, 0.0)];
        let next = [(-1.1, -0.9), (-4.9, 0.0), (-1.1, 0.9)];
        let mut t = track(&prev, &next, 10.0, 4.0);
        t.sort();
        assert_eq!(t, [(0, 2), (1, 0), (2, 1)]);
        // A jump across the plane is not a move.
        assert!(track(&[(-9.0, 0.0)], &[(0.0, 0.0)], 10.0, 4.0).is_empty());
        assert!(track(&[], &next, 10.0, 4.0).is_empty());
    }
}
