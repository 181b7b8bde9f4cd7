//! The step grid of one run: points every `dt` from the start, the last step shortened to end
//! exactly at the run's end, and the source breakpoints in between landed on exactly.

use super::RunConfig;

pub(super) struct Grid<'a> {
    t0: f64,
    cfg: &'a RunConfig,
    /// Grid intervals in the run (the last one may be short).
    pub last: usize,
    /// Two times closer than this are the same instant.
    pub eps: f64,
    breakpoints: &'a [f64],
    /// The first breakpoint not yet passed.
    next: usize,
}

impl<'a> Grid<'a> {
    pub fn new(cfg: &'a RunConfig, t0: f64, breakpoints: &'a [f64]) -> Self {
        let eps = cfg.dt * 1e-6;
        Grid {
            t0,
            cfg,
            last: ((cfg.time / cfg.dt) - 1e-9).ceil().max(1.0) as usize,
            eps,
            next: breakpoints.partition_point(|&b| b <= t0 + eps),
            breakpoints,
        }
    }

    /// Grid point `i`.
    #[inline]
    pub fn at(&self, i: usize) -> f64 {
        if i >= self.last {
            self.t0 + self.cfg.time
        } else {
            self.t0 + i as f64 * self.cfg.dt
        }
    }

    /// Where the next step from `t` in grid interval `i` ends, and whether it ends the interval:
    /// at the next breakpoint inside the interval, else at the interval's end.
    #[inline]
    pub fn target(&self, i: usize, t: f64) -> (f64, bool) {
        if i == self.last {
            return (t, true);
        }
        let t1 = self.at(i + 1);
        match self.breakpoints.get(self.next) {
            Some(&b) if b < t1 - self.eps => (b, false),
            Some(&b) if b <= t1 + self.eps => (b, true),
            _ => (t1, true),
        }
    }

    /// Whether `t` in interval `i` is an output time.
    #[inline]
    pub fn sampling(&self, i: usize, t: f64) -> bool {
        self.sampling_with(i, t, i.is_multiple_of(self.cfg.every))
    }

    /// As `sampling`, with `multiple` = whether `i` is a multiple of the recording interval
    /// (the caller counts down instead of dividing).
    #[inline]
    pub fn sampling_with(&self, i: usize, t: f64, multiple: bool) -> bool {
        t <= self.at(i) + self.eps && (multiple || i == self.last)
    }

    /// The first breakpoint not yet passed, or +∞.
    #[inline]
    pub fn next_breakpoint(&self) -> f64 {
        self.breakpoints
            .get(self.next)
            .copied()
            .unwrap_or(f64::INFINITY)
    }

    /// The run has reached `t`: breakpoints up to it are behind.
    #[inline]
    pub fn reached(&mut self, t: f64) {
        while self.next < self.breakpoints.len() && self.breakpoints[self.next] <= t + self.eps {
            self.next += 1;
        }
    }
}
