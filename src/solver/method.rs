//! The fixed-step integration methods.

use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
/// A fixed-step integration method.
pub enum Method {
    /// Forward Euler: first order, one evaluation per step.
    Euler,
    /// Heun (improved Euler): second order, two evaluations per step.
    Heun,
    /// Classical Runge–Kutta: fourth order, four evaluations per step (the default).
    Rk4,
    /// The exact discretisation of a linear time-invariant patch (`solver::exact`): no
    /// truncation error, at the folded RK4's cost per step. `setup` refuses it, with the
    /// element that is not linear, wherever the step does not fold.
    Exact,
}

impl Method {
    /// The names `from_name` accepts, the default first.
    pub const NAMES: &'static [&'static str] = &["rk4", "heun", "euler", "exact"];

    /// The method of this name (case-insensitive).
    pub fn from_name(name: &str) -> Option<Method> {
        match name.to_ascii_lowercase().as_str() {
            "rk4" => Some(Method::Rk4),
            "heun" => Some(Method::Heun),
            "euler" => Some(Method::Euler),
            "exact" => Some(Method::Exact),
            _ => None,
        }
    }

    /// The method's name, as `from_name` accepts it.
    pub fn name(self) -> &'static str {
        match self {
            Method::Euler => "euler",
            Method::Heun => "heun",
            Method::Rk4 => "rk4",
            Method::Exact => "exact",
        }
    }

    /// Order of accuracy: the global error falls as dtᵖ (`u32::MAX` for the exact step, which
    /// has no truncation error).
    pub fn order(self) -> u32 {
        match self {
            Method::Euler => 1,
            Method::Heun => 2,
            Method::Rk4 => 4,
            Method::Exact => u32::MAX,
        }
    }
}

impl Method {
    /// Advances `y` in place by one step of `h` from `t`. `k[0]` already holds f(t, y);
    /// `k[1..]` (three more for RK4, one for Heun) take the later stages, each evaluated by
    /// `f(time, slots, k)` from the stage point written into `slots[..y.len()]`. The one
    /// definition of the three methods: the plain solver, the event solver's trial steps and the
    /// folded step's composition all step through it.
    // Out of line, as the plain solver's own step function was, so that each solver's loop
    // compiles as it did before (instruction counts under callgrind within 2% of it).
    #[inline(never)]
    pub fn advance(
        self,
        t: f64,
        h: f64,
        y: &mut [f64],
        slots: &mut [f64],
        k: &mut [Vec<f64>],
        mut f: impl FnMut(f64, &mut [f64], &mut [f64]),
    ) {
        // Zipped slices: one length check per loop instead of one per element.
        let stage = |slots: &mut [f64], y: &[f64], k: &[f64], c: f64| {
            for ((s, y), k) in slots.iter_mut().zip(y).zip(k) {
                *s = y + c * k;
            }
        };
        match self {
            Method::Euler => {
                for (y, k) in y.iter_mut().zip(k[0].iter()) {
                    *y += h * k;
                }
            }
            Method::Heun => {
                let [k1, k2, ..] = k else {
                    unreachable!("two stages")
                };
                stage(slots, y, k1, h);
                f(t + h, slots, k2);
                for ((y, a), b) in y.iter_mut().zip(k1.iter()).zip(k2.iter()) {
                    *y += 0.5 * h * (a + b);
                }
            }
            // The exact step is the folded one (`solver::exact`); stage by stage, which `setup`
            // never lets an exact run reach, it is RK4.
            Method::Rk4 | Method::Exact => {
                let [k1, k2, k3, k4, ..] = k else {
                    unreachable!("four stages")
                };
                stage(slots, y, k1, 0.5 * h);
                f(t + 0.5 * h, slots, k2);
                stage(slots, y, k2, 0.5 * h);
                f(t + 0.5 * h, slots, k3);
                stage(slots, y, k3, h);
                f(t + h, slots, k4);
                for ((((y, a), b), c), d) in y
                    .iter_mut()
                    .zip(k1.iter())
                    .zip(k2.iter())
                    .zip(k3.iter())
                    .zip(k4.iter())
                {
                    *y += h / 6.0 * (a + 2.0 * (b + c) + d);
                }
            }
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
