//! Root loci over a pot, and the setting where a patch first becomes unstable.

use super::linear::{linearise, stability, Eigenvalue, Stability};
use crate::compiler::Compiled;
use crate::error::Error;

/// The eigenvalues at one pot setting.
#[derive(Clone, Debug, PartialEq)]
pub struct LocusPoint {
    pub setting: f64,
    pub eigenvalues: Vec<Eigenvalue>,
}

/// A pot range `FROM:TO:STEP`, as the settings it visits (TO included when on the grid).
pub fn settings(from: f64, to: f64, step: f64) -> Result<Vec<f64>, Error> {
    for (name, v) in [("FROM", from), ("TO", to), ("STEP", step)] {
        if !v.is_finite() {
            return Err(Error::Input(format!(
                "--pot range: {name} must be a number, not {}",
                crate::number::g(v)
            )));
        }
    }
    if step <= 0.0 {
        return Err(Error::Input(format!(
            "--pot range: the step must be positive, not {} (write FROM:TO:STEP with FROM ≤ TO)",
            crate::number::g(step)
        )));
    }
    if from > to {
        return Err(Error::Input(format!(
            "--pot range: FROM {} is above TO {}",
            crate::number::g(from),
            crate::number::g(to)
        )));
    }
    let n = ((to - from) / step + 1e-9).floor() as usize + 1;
    if n > 1_000_000 {
        return Err(Error::Input(format!(
            "--pot range: {n} settings; use a larger step (at most 1000000)"
        )));
    }
    Ok((0..n).map(|i| from + i as f64 * step).collect())
}

/// Sets `pot` (beyond 0..1 only when `unbounded`) and prepares the program.
pub fn set(compiled: &mut Compiled, pot: &str, value: f64, unbounded: bool) -> Result<(), Error> {
    if unbounded {
        let Some(param) = compiled.pot(pot).map(|p| p.param) else {
            // Setting an unknown pot fails with the message that lists the patch's pots.
            return compiled.set_pot(pot, 0.0);
        };
        compiled.program.params[param] = value;
    } else {
        compiled.set_pot(pot, value)?;
    }
    compiled.prepare()
}

fn unstable_at(
    compiled: &mut Compiled,
    pot: &str,
    value: f64,
    unbounded: bool,
) -> Result<bool, Error> {
    set(compiled, pot, value, unbounded)?;
    Ok(linearise(compiled)?.stability()? == Stability::Unstable)
}

pub fn locus(
    compiled: &mut Compiled,
    pot: &str,
    settings: &[f64],
    unbounded: bool,
) -> Result<Vec<LocusPoint>, Error> {
    settings
        .iter()
        .map(|&s| {
            set(compiled, pot, s, unbounded)?;
            Ok(LocusPoint {
                setting: s,
                eigenvalues: linearise(compiled)?.eigenvalues()?,
            })
        })
        .collect()
}

/// The lowest setting in the locus where some eigenvalue has a positive real part, refined by
/// bisection between the last stable and the first unstable point to `resolution`.
pub fn stability_limit(
    compiled: &mut Compiled,
    pot: &str,
    locus: &[LocusPoint],
    unbounded: bool,
    resolution: f64,
) -> Result<Option<f64>, Error> {
    let unstable = |p: &LocusPoint| stability(&p.eigenvalues) == Stability::Unstable;
    let Some(k) = locus.iter().position(unstable) else {
        return Ok(None);
    };
    if k == 0 {
        return Ok(Some(locus[0].setting));
    }
    let (mut lo, mut hi) = (locus[k - 1].setting, locus[k].setting);
    while hi - lo > resolution {
        let mid = 0.5 * (lo + hi);
        if unstable_at(compiled, pot, mid, unbounded)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(Some(0.5 * (lo + hi)))
}
