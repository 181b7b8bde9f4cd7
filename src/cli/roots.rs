//! `analog roots`: root locus over a pot and the stability limit.

use super::args::RootsArgs;
use crate::analysis::roots::{locus, stability_limit};
use crate::error::Error;
use crate::output::chart::LocusView;
use crate::output::{csv, legend};
use crate::setup::{PotRange, PotSlot, Request, SetupError};

pub fn roots(a: &RootsArgs, env: &super::Env) -> Result<i32, Error> {
    let (id, values) = super::pots::parse("--pot", &a.pot)?;
    let set = super::pots::fixed("--set", &a.set)?;
    let xlim = a.xlim.as_deref().map(|s| lim("--xlim", s)).transpose()?;
    let ylim = a.ylim.as_deref().map(|s| lim("--ylim", s)).transpose()?;

    if let Some(s) = a
        .set
        .iter()
        .find(|s| s.split_once('=').map(|(i, _)| i.trim()) == Some(&id))
    {
        return Err(Error::Input(format!(
            "--set {s}: pot {id} is the one --pot {} varies; give it once",
            a.pot
        )));
    }
    let (_file, compiled) = super::load(&a.patch, env)?;
    // The locus is drawn at settings the dials hold (each once); the stability limit is
    // searched over exact settings between them.
    let mut values: Vec<f64> = values.iter().map(|v| compiled.dial(*v)).collect();
    values.dedup();
    let range = if a.unbounded {
        PotRange::Unbounded
    } else {
        PotRange::Machine
    };
    let request = Request {
        pots: set,
        ..Request::default()
    };
    // The other pots are real settings; only the varied one may go beyond 0..1.
    let pots = super::setup::pots(&compiled, &request, PotRange::Machine)?.under(range);
    let pot = PotSlot::find(&compiled, &id).map_err(|e| super::setup::error(&compiled, e))?;
    // Every setting is checked before the locus is computed.
    for &v in &values {
        match pots.with(pot, v, &compiled) {
            Ok(_) => {}
            Err(SetupError::PotOutOfRange {
                range: PotRange::Machine,
                ..
            }) => {
                return Err(Error::Input(format!(
                    "--pot {}: {} is outside a pot's 0..1; add --unbounded to analyse beyond the pot's range",
                    a.pot,
                    crate::number::g(v)
                )))
            }
            Err(e) => return Err(super::setup::error(&compiled, e)),
        }
    }
    if a.unbounded && values.iter().any(|v| !(0.0..=1.0).contains(v)) {
        errln!("warning: --unbounded: settings of {id} outside 0..1 are analysed, but no real pot reaches them");
    }
    let outputs = super::outputs::asked(&[("--csv", &a.csv), ("--plot", &a.plot)]);
    super::outputs::guard(&a.patch, &compiled, None, &outputs, a.force)?;
    let points = locus(&compiled, &pots, pot, &values)?;
    if !a.quiet {
        outln!("{:>10}{:>16}   least-damped root", id, "max Re (1/s)");
    }
    for p in points.iter().filter(|_| !a.quiet) {
        let worst = p.eigenvalues.iter().max_by(|x, y| x.re.total_cmp(&y.re));
        let most = p
            .eigenvalues
            .iter()
            .filter(|e| e.im >= 0.0)
            .min_by(|x, y| x.damping.total_cmp(&y.damping));
        let max_re = worst.map_or(f64::NEG_INFINITY, |e| e.re);
        match most {
            Some(e) => outln!(
                "{:>10.4}{:>16.6}   {:.5}{:+.5}j ({:.4} Hz, ζ = {:.5})",
                p.setting,
                max_re,
                e.re,
                e.im,
                e.freq_hz,
                e.damping
            ),
            None => outln!("{:>10.4}{:>16.6}", p.setting, max_re),
        }
    }
    let limit = stability_limit(&compiled, &pots, pot, &points, 1e-6)?;
    match limit {
        _ if a.quiet => {}
        Some(v) => outln!("stability limit: {id} = {v:.4}"),
        None => outln!("stable over the whole range"),
    }
    if let Some(path) = &a.csv {
        let rows: Vec<(f64, f64, f64)> = points
            .iter()
            .flat_map(|p| p.eigenvalues.iter().map(move |e| (p.setting, e.re, e.im)))
            .collect();
        csv::write_locus(path, &id, &rows)?;
    }
    if let Some(path) = &a.plot {
        // Where the rightmost root meets the imaginary axis: the roots at the limit (a locus
        // unstable from its first setting has no crossing to mark).
        let crossing = match limit {
            Some(v) if v != values[0] => {
                let at = locus(&compiled, &pots, pot, &[v])?;
                let rightmost = at[0]
                    .eigenvalues
                    .iter()
                    .max_by(|x, y| x.re.total_cmp(&y.re));
                rightmost.map(|e| (v, e.im.abs()))
            }
            _ => None,
        };
        let view = LocusView {
            meaning: legend::meaning(compiled.pot(&id)).map(|(n, f)| (n.to_string(), f)),
            xlim,
            ylim,
            crossing,
        };
        let name = legend::axis_name(&compiled, &id);
        crate::output::chart::locus(
            path,
            &format!("root locus over {name}"),
            &id,
            &points,
            &view,
        )?;
    }
    Ok(0)
}

/// A plot range `LO,HI` of `flag`: two finite numbers, LO < HI.
fn lim(flag: &str, s: &str) -> Result<(f64, f64), Error> {
    let parsed = s.split_once(',').and_then(|(lo, hi)| {
        let (lo, hi): (f64, f64) = (lo.trim().parse().ok()?, hi.trim().parse().ok()?);
        (lo.is_finite() && hi.is_finite() && lo < hi).then_some((lo, hi))
    });
    parsed.ok_or_else(|| {
        Error::Input(format!(
            "{flag} {s}: give the range as LO,HI, two numbers with LO < HI, e.g. {flag} -3,0.5"
        ))
    })
}
