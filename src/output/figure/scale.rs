//! Axes: tick labels, padded and tight ranges, decimation of long lines, the [`Scale`] that
//! plotters rules, and the one line splitter.

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use std::ops::Range;

/// Tick labels for evenly spaced values, all with the same (fewest exact) number of decimals;
/// scientific notation for very large or very small magnitudes.
pub(crate) fn tick_labels(values: &[f64]) -> Vec<String> {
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
pub(crate) fn log_tick_labels(values: &[f64]) -> Vec<String> {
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
pub(crate) fn padded(values: impl Iterator<Item = f64>) -> (f64, f64) {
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
pub(crate) fn tight(values: impl Iterator<Item = f64>) -> (f64, f64) {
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

pub(crate) fn finite_extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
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
pub(crate) fn decimate(points: &[(f64, f64)], pixels: usize) -> Vec<(f64, f64)> {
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
pub(crate) struct Scale {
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
    pub(crate) fn linear(values: impl Iterator<Item = f64>) -> Self {
        let (lo, hi) = padded(values);
        Scale {
            lo,
            hi,
            kind: ScaleKind::Linear,
        }
    }

    /// A linear axis from `lo` to `hi` (which must be finite, `lo` < `hi`).
    pub(crate) fn between(lo: f64, hi: f64) -> Self {
        Scale {
            lo,
            hi,
            kind: ScaleKind::Linear,
        }
    }

    /// A logarithmic axis over the positive finite values, padded by 5% of its decades;
    /// `None` when there are none.
    pub(crate) fn log(values: impl Iterator<Item = f64>) -> Option<Self> {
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
    pub(crate) fn degrees(values: impl Iterator<Item = f64>) -> Self {
        Scale {
            kind: ScaleKind::Degrees,
            ..Scale::linear(values)
        }
    }

    pub(crate) fn is_log(&self) -> bool {
        self.kind == ScaleKind::Log
    }

    /// Whether `v` can be placed on this axis (finite, and positive on a log axis).
    pub(crate) fn admits(&self, v: f64) -> bool {
        v.is_finite() && (self.kind != ScaleKind::Log || v > 0.0)
    }

    pub(crate) fn lo(&self) -> f64 {
        self.lo
    }

    pub(crate) fn hi(&self) -> f64 {
        self.hi
    }

    /// Whether `v` lies strictly inside the axis.
    pub(crate) fn inside(&self, v: f64) -> bool {
        self.lo < v && v < self.hi
    }

    /// Labels for the bold lines at `ticks`.
    pub(crate) fn labels(&self, ticks: &[f64]) -> Vec<String> {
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

/// Splits a line into runs of consecutive points that both axes admit: a non-finite point
/// (a break of a strip chart's lanes, a missing measure) or one off a log axis ends a run.
pub(crate) fn stretches(
    points: impl Iterator<Item = (f64, f64)>,
    x: &Scale,
    y: &Scale,
) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for (a, b) in points {
        if x.admits(a) && y.admits(b) {
            cur.push((a, b));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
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

    #[test]
    fn unusable_points_break_the_line() {
        let x = Scale::log([1.0, 10.0].into_iter()).unwrap();
        let y = Scale::linear([0.0, 1.0].into_iter());
        let pts = [
            (1.0, 0.5),
            (2.0, f64::NAN),
            (3.0, 0.1),
            (0.0, 0.2),
            (5.0, 0.3),
            (6.0, f64::INFINITY),
            (7.0, 0.4),
            (8.0, 0.6),
        ];
        assert_eq!(
            stretches(pts.into_iter(), &x, &y),
            vec![
                vec![(1.0, 0.5)],
                vec![(3.0, 0.1)],
                vec![(5.0, 0.3)],
                vec![(7.0, 0.4), (8.0, 0.6)]
            ]
        );
    }
}
