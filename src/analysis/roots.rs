//! Root loci over a pot, and the setting where a patch first becomes unstable.

use super::linear::{linearise, stability, Eigenvalue, Stability};
use crate::compiler::Compiled;
use crate::error::Error;
use crate::setup::{PotSlot, Pots};

/// The eigenvalues at one pot setting.
#[derive(Clone, Debug, PartialEq)]
pub struct LocusPoint {
    /// The pot setting.
    pub setting: f64,
    /// The eigenvalues of A there, sorted by real part.
    pub eigenvalues: Vec<Eigenvalue>,
}

/// The patch as set by `pots`, with `pot` at `value` (refused beyond the pots' range policy).
fn at(
    work: &mut Compiled,
    base: &Compiled,
    pots: &Pots,
    pot: PotSlot,
    value: f64,
) -> Result<(), Error> {
    pots.with(pot, value, base)?.apply(work)?;
    Ok(())
}

/// The eigenvalues at each of `settings` of `pot`, the other pots as `pots` sets them.
pub fn locus(
    compiled: &Compiled,
    pots: &Pots,
    pot: PotSlot,
    settings: &[f64],
) -> Result<Vec<LocusPoint>, Error> {
    let mut work = compiled.clone();
    settings
        .iter()
        .map(|&s| {
            at(&mut work, compiled, pots, pot, s)?;
            Ok(LocusPoint {
                setting: s,
                eigenvalues: linearise(&work)?.eigenvalues()?,
            })
        })
        .collect()
}

/// The lowest setting in the locus where some eigenvalue has a positive real part, refined by
/// bisection between the last stable and the first unstable point to `resolution`.
pub fn stability_limit(
    compiled: &Compiled,
    pots: &Pots,
    pot: PotSlot,
    locus: &[LocusPoint],
    resolution: f64,
) -> Result<Option<f64>, Error> {
    let unstable = |p: &LocusPoint| stability(&p.eigenvalues) == Stability::Unstable;
    let Some(k) = locus.iter().position(unstable) else {
        return Ok(None);
    };
    if k == 0 {
        return Ok(Some(locus[0].setting));
    }
    let mut work = compiled.clone();
    let (mut lo, mut hi) = (locus[k - 1].setting, locus[k].setting);
    while hi - lo > resolution {
        let mid = 0.5 * (lo + hi);
        at(&mut work, compiled, pots, pot, mid)?;
        if linearise(&work)?.stability()? == Stability::Unstable {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(Some(0.5 * (lo + hi)))
}
