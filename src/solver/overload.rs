//! Overload supervision: the machine's lamps, one per amplifier.

use serde::Serialize;

/// What one amplifier did during a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct AmpStats {
    /// Largest |output| in volts, and when.
    pub peak: f64,
    /// When the peak was reached.
    pub peak_time: f64,
    /// First time the output exceeded the reference; `None` if it never did.
    pub first_over: Option<f64>,
    /// Total time spent beyond the reference, in seconds.
    pub time_over: f64,
}

impl AmpStats {
    #[inline]
    /// Takes one output `v` at time `t` over a step of `h` against the overload `limit`.
    pub fn observe(&mut self, v: f64, t: f64, h: f64, limit: f64) {
        let a = v.abs();
        if a > self.peak {
            self.peak = a;
            self.peak_time = t;
        }
        if a > limit {
            self.first_over.get_or_insert(t);
            self.time_over += h;
        }
    }

    /// Whether the output ever went beyond the overload level (the lamp lit).
    pub fn overloaded(&self) -> bool {
        self.first_over.is_some()
    }
}
