//! Golden-trace comparison: a run against a committed CSV, channel by channel.

use crate::output::csv::Table;
use crate::trace::Trace;
use serde::Serialize;

/// The worst deviation of one channel.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Deviation {
    pub channel: String,
    /// Largest |run − expected|, in the channel's unit, and the time it occurs.
    pub worst: f64,
    pub at: f64,
    /// Peak |expected| of the channel: the tolerance is a fraction of it.
    pub peak: f64,
    pub passed: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    pub deviations: Vec<Deviation>,
    /// Problems that fail the comparison outright (missing channels, time ranges that differ).
    pub problems: Vec<String>,
}

impl Comparison {
    pub fn passed(&self) -> bool {
        self.problems.is_empty() && self.deviations.iter().all(|d| d.passed)
    }
}

/// Linear interpolation of `(xs, ys)` at `x` (xs sorted ascending, x inside the range).
fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let i = xs.partition_point(|&v| v < x);
    if i == 0 {
        return ys[0];
    }
    if i >= xs.len() {
        return ys[xs.len() - 1];
    }
    let (x0, x1) = (xs[i - 1], xs[i]);
    if x1 == x0 {
        return ys[i];
    }
    ys[i - 1] + (ys[i] - ys[i - 1]) * (x - x0) / (x1 - x0)
}

/// Compares `run` with `expected`; `tol` is a fraction of each channel's peak |expected|
/// (an absolute tolerance when the channel is identically zero).
pub fn compare(run: &Trace, expected: &Table, tol: f64) -> Comparison {
    let mut problems = Vec::new();
    let mut deviations = Vec::new();
    for name in &expected.names {
        if run.column(name).is_none() {
            problems.push(format!(
                "channel `{name}` is in the golden file but not in this run"
            ));
        }
    }
    for meta in &run.channels {
        if !expected.names.contains(&meta.name) {
            problems.push(format!(
                "channel `{}` is in this run but not in the golden file",
                meta.name
            ));
        }
    }
    let (Some(&e0), Some(&e1)) = (expected.time.first(), expected.time.last()) else {
        problems.push("the golden file has no rows".into());
        return Comparison {
            deviations,
            problems,
        };
    };
    if expected.time.windows(2).any(|w| w[1] < w[0]) {
        problems.push("the golden file's times are not in increasing order".into());
        return Comparison {
            deviations,
            problems,
        };
    }
    let (Some(&r0), Some(&r1)) = (run.time.first(), run.time.last()) else {
        problems.push("the run recorded no samples".into());
        return Comparison {
            deviations,
            problems,
        };
    };
    let slack = 1e-9 * (e1 - e0).abs().max(1.0);
    if (r0 - e0).abs() > slack || (r1 - e1).abs() > slack {
        problems.push(format!(
            "the golden file covers t = {e0}…{e1} s but the run covers {r0}…{r1} s (use the same --time)"
        ));
    }
    for (meta, col) in run.channels.iter().zip(&run.columns) {
        let Some(j) = expected.names.iter().position(|n| *n == meta.name) else {
            continue;
        };
        let exp = &expected.columns[j];
        let peak = exp.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut worst = 0.0f64;
        let mut at = r0;
        for (&t, &v) in run.time.iter().zip(col) {
            if t < e0 - slack || t > e1 + slack {
                continue;
            }
            let d = (v - interpolate(&expected.time, exp, t)).abs();
            // NaN on either side is the worst possible deviation.
            if d.is_nan() || d > worst {
                worst = if d.is_nan() { f64::INFINITY } else { d };
                at = t;
            }
        }
        let allowed = if peak > 0.0 { tol * peak } else { tol };
        deviations.push(Deviation {
            channel: meta.name.clone(),
            worst,
            at,
            peak,
            passed: worst <= allowed,
        });
    }
    Comparison {
        deviations,
        problems,
    }
}
