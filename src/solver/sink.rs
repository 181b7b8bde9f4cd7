//! Where recorded samples go: a trace in memory, a comparator, a live display.

/// Receives the recorder channels (physical units) at every output time.
pub trait Sink {
    /// One output time `t` and the channels' values there.
    fn sample(&mut self, t: f64, values: &[f64]);

    /// A sink that has seen enough (a settled sweep point) ends the run early.
    fn done(&self) -> bool {
        false
    }
}

/// A sink that drops everything (for benchmarks and analyses that only need the end state).
pub struct Discard;

impl Sink for Discard {
    fn sample(&mut self, _t: f64, _values: &[f64]) {}
}
