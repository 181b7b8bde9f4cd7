//! Item 4 of the scaling: the integrators' peak rates against what the machine's recorder can
//! follow, and a time scale when the problem runs too fast for it or needlessly slowly.
//!
//! The limit is the machine's `recorder_hz` (a profile field; the built-ins' 10 Hz is a stated
//! assumption, not a data-sheet figure): a pen that follows a full-scale (±reference) sine up
//! to that frequency follows a signal whose rate stays below 2π·`recorder_hz`·reference volts
//! per second. The 231R's amplifiers are far faster than any pen, so the pen is the limit.

use super::groups::nice_at_most;
use crate::compiler::Compiled;

/// A run longer than this many machine seconds is "slow": a time scale could shorten it.
pub const SLOW_RUN: f64 = 100.0;

/// One integrator's peak rate.
#[derive(Clone, Debug, PartialEq)]
pub struct RateRow {
    /// The integrator's ID.
    pub id: String,
    /// Peak |dV/dt| in the run, volts per machine second.
    pub rate: f64,
    /// The recorder's limit, volts per second.
    pub limit: f64,
}

/// A suggested global time scale (`run timescale=K`).
#[derive(Clone, Debug, PartialEq)]
pub struct TimeAdvice {
    /// The time scale to use (the patch's own times this factor).
    pub timescale: f64,
    /// Why, in words.
    pub reason: String,
}

pub fn advise(compiled: &Compiled, m: &super::Measured) -> (Vec<RateRow>, Option<TimeAdvice>) {
    let g = &compiled.graph;
    let hz = g.machine.recorder_hz;
    let limit = 2.0 * std::f64::consts::PI * hz * g.machine.reference;
    let rows: Vec<RateRow> = m
        .rates
        .iter()
        .map(|&(i, rate)| RateRow {
            id: g.elements[i].id.clone(),
            rate,
            limit,
        })
        .collect();
    let fastest = rows.iter().map(|r| r.rate).fold(0.0, f64::max);
    let k = m.timescale;
    let advice = if fastest > limit {
        // Slow the problem down until the fastest integrator is within the pen's reach.
        let f = nice_at_most(limit / fastest);
        Some(TimeAdvice {
            timescale: k * f,
            reason: format!(
                "the fastest integrator moves at {:.0} V/s, beyond the {:.0} V/s a recorder pen follows ({hz} Hz at full scale): run {} times slower (and the run {} times longer)",
                fastest,
                limit,
                crate::number::g(1.0 / f),
                crate::number::g(1.0 / f)
            ),
        })
    } else if m.time > SLOW_RUN && fastest > 0.0 {
        // Faster, as far as the pen allows and the run stays at least a tenth of SLOW_RUN.
        let f = nice_at_most((limit / 2.0 / fastest).min(m.time / (SLOW_RUN / 10.0)));
        (f > 1.0).then(|| TimeAdvice {
            timescale: k * f,
            reason: format!(
                "the run lasts {} s of machine time and its fastest integrator moves at only {:.1} V/s: run {} times faster (and {} times shorter)",
                crate::number::g(m.time),
                fastest,
                crate::number::g(f),
                crate::number::g(f)
            ),
        })
    } else {
        None
    };
    (rows, advice)
}
