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
        Method::Exact => z.exp(),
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

/// Whether every z of the closed left half-disc |z| ≤ r, Re z ≤ 0 (where h·λ of a decaying mode
/// with |λ| ≤ r/h lies) is in the method's stability region. The regions of Euler, Heun and
/// RK4 are simply connected, so the half-disc's boundary — the arc and the imaginary segment —
/// decides; it is sampled finely. A modulus bound cannot tell the imaginary axis apart, so
/// Euler and Heun (unstable on it) never pass.
fn half_disc_stable(method: Method, r: f64) -> bool {
    const N: usize = 512;
    (0..=N).all(|k| {
        let f = k as f64 / N as f64;
        let theta = std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * f;
        let on_arc = Complex::from_polar(r, theta);
        let on_axis = Complex::new(0.0, r * (2.0 * f - 1.0));
        [on_arc, on_axis]
            .iter()
            .all(|&z| amplification(method, z).norm() <= 1.0 + 1e-12)
    })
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
            return if half_disc_stable(method, dt * bound) {
                Verdict::Stable
            } else {
                Verdict::Unchecked {
                    bound,
                    reason: e.to_string(),
                }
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

#[cfg(test)]
mod tests {
    use super::half_disc_stable;
    use crate::solver::Method;

    #[test]
    fn a_modulus_bound_proves_stability_only_inside_the_region() {
        // Euler and Heun are unstable on the imaginary axis; RK4 holds |z| ≤ 1 (its region
        // reaches 2.78 on the real axis and 2.83 on the imaginary one) but not |z| ≤ 3.
        assert!(!half_disc_stable(Method::Euler, 0.1));
        assert!(!half_disc_stable(Method::Heun, 0.1));
        assert!(half_disc_stable(Method::Rk4, 1.0));
        assert!(!half_disc_stable(Method::Rk4, 3.0));
    }
}
