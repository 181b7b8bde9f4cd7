//! Whether a fixed step is numerically stable for a linear patch: every eigenvalue λ with
//! Re λ < 0 must give |R(hλ)| ≤ 1, where R is the method's stability function.

use super::eigen::gershgorin_radius;
use super::linear::{Eigenvalue, LinearModel};
use crate::solver::Method;
use nalgebra::Complex;

/// Patches with more states than this are not checked: the linear model's limit.
pub const MAX_STATES: usize = super::linear::MAX_STATES;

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

/// What the check found.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// Every decaying mode stays decaying at this step.
    Stable,
    /// `dt` is above `largest`, the largest step for which `mode` decays.
    Unstable {
        /// The largest stable step, in seconds.
        largest: f64,
        /// The mode that limits it.
        mode: Eigenvalue,
    },
    /// The eigenvalues are not available (`reason`), and the Gershgorin bound `bound` on |λ|
    /// puts a real mode at −bound outside the method's stability interval at this step: the
    /// step may be unstable.
    Unchecked {
        /// The Gershgorin bound on |λ|.
        bound: f64,
        /// Why the eigenvalues are not available.
        reason: String,
    },
}

/// How far along the negative real axis each method is stable: |R(−x)| ≤ 1 for x ≤ this.
fn real_limit(method: Method) -> f64 {
    match method {
        Method::Euler | Method::Heun => 2.0,
        Method::Rk4 => 2.785_293_563_405_282,
    }
}

/// Checks `dt` against every decaying mode of `model`; `Stable` above [`MAX_STATES`].
pub fn check(model: &LinearModel, method: Method, dt: f64) -> Verdict {
    if model.a.nrows() > MAX_STATES {
        return Verdict::Stable;
    }
    let ev = match model.eigenvalues() {
        Ok(ev) => ev,
        Err(e) => {
            let bound = gershgorin_radius(&model.a);
            return if dt * bound > real_limit(method) {
                Verdict::Unchecked {
                    bound,
                    reason: e.to_string(),
                }
            } else {
                Verdict::Stable
            };
        }
    };
    let mut worst: Option<(f64, Eigenvalue)> = None;
    for l in ev.iter().filter(|l| l.re < 0.0) {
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
    match worst {
        Some((largest, mode)) => Verdict::Unstable { largest, mode },
        None => Verdict::Stable,
    }
}
