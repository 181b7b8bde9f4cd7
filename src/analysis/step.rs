//! Whether a fixed step is numerically stable for a linear patch: every eigenvalue λ with
//! Re λ < 0 must give |R(hλ)| ≤ 1, where R is the method's stability function.

use super::linear::{Eigenvalue, LinearModel};
use crate::solver::Method;
use nalgebra::Complex;

/// Patches with more states than this are not checked (the eigenvalues cost O(n³)).
pub const MAX_STATES: usize = 400;

/// The stability function R(z) of each method: one step multiplies a mode e^{λt} by R(hλ).
pub fn amplification(method: Method, z: Complex<f64>) -> Complex<f64> {
    let one = Complex::new(1.0, 0.0);
    match method {
        Method::Euler => one + z,
        Method::Heun => one + z + z * z / 2.0,
        Method::Rk4 => one + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0,
    }
}

fn stable_at(method: Method, l: &Eigenvalue, h: f64) -> bool {
    amplification(method, Complex::new(l.re, l.im) * h).norm() <= 1.0 + 1e-12
}

/// The largest step for which every decaying mode stays decaying, if `dt` is larger than it:
/// `Some((largest stable step, the eigenvalue that limits it))`.
pub fn unstable_step(model: &LinearModel, method: Method, dt: f64) -> Option<(f64, Eigenvalue)> {
    if model.a.nrows() > MAX_STATES {
        return None;
    }
    let mut worst: Option<(f64, Eigenvalue)> = None;
    for l in model.eigenvalues().iter().filter(|l| l.re < 0.0) {
        if stable_at(method, l, dt) {
            continue;
        }
        // Bisect on the ray hλ from the origin (inside the region) to dt (outside).
        let (mut lo, mut hi) = (0.0, dt);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if stable_at(method, l, mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        if worst.is_none_or(|(h, _)| lo < h) {
            worst = Some((lo, *l));
        }
    }
    worst
}
