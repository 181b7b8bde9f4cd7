//! The analyses the thesis did by hand: linear models and eigenvalues, root loci, sine
//! sweeps, transient measures. They sit on top of the compiler and the solver and never
//! touch the text of a patch.

mod arg;
pub mod eigen;
pub mod linear;
pub mod measure;
pub mod roots;
pub mod step;
pub mod sweep;

pub use arg::{Arg, ArgError, Shorten};

/// One point of a frequency response: (frequency in Hz, gain, phase in degrees).
pub type FreqPoint = (f64, f64, f64);

/// Unwraps a phase sequence in degrees so neighbouring points differ by less than 180°.
pub fn unwrap_degrees(phase: &mut [f64]) {
    for i in 1..phase.len() {
        let d = phase[i] - phase[i - 1];
        phase[i] -= 360.0 * (d / 360.0).round();
    }
}

/// Gain and phase (degrees, in (−180, 180]) of a complex ratio.
pub fn gain_phase(z: nalgebra::Complex<f64>) -> (f64, f64) {
    (z.norm(), z.arg().to_degrees())
}
