//! The diode function generator: piecewise-linear through `tables[table]`; mode = segment.

use super::{At, Behaviour};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dfg {
    /// Index into `Program::tables`.
    pub table: u32,
}

impl Dfg {
    /// The breakpoints and the current segment (segment k runs from point k to k + 1).
    #[inline(always)]
    fn segment<'a>(&self, at: &At<'a>) -> (&'a [(f64, f64)], usize) {
        let t = &at.tables[self.table as usize];
        (t, (at.m().max(0.0) as usize).min(t.len() - 2))
    }
}

impl Behaviour for Dfg {
    const OWN_MODE: bool = true;

    #[inline(always)]
    fn value(&self, at: &At) -> f64 {
        let (t, k) = self.segment(at);
        let ((x0, y0), (x1, y1)) = (t[k], t[k + 1]);
        y0 + (y1 - y0) / (x1 - x0) * (at.u() - x0)
    }

    #[inline]
    fn guard(&self, at: &At) -> f64 {
        let (t, k) = self.segment(at);
        let u = at.u();
        let below = if k > 0 { u - t[k].0 } else { f64::INFINITY };
        let above = if k + 2 < t.len() {
            t[k + 1].0 - u
        } else {
            f64::INFINITY
        };
        below.min(above)
    }

    /// The segment of `x`; the end segments extend to ±∞.
    #[inline]
    fn next_mode(&self, at: &At, _fresh: bool) -> f64 {
        let t = &at.tables[self.table as usize];
        let n = t.len() - 1;
        t[1..n].partition_point(|p| p.0 <= at.u()) as f64
    }
}
