//! `analog roots`: root locus over a pot and the stability limit.

use super::args::RootsArgs;
use crate::analysis::roots::{locus, settings, stability_limit};
use crate::error::Error;
use crate::output::csv;

/// Parses `ID=FROM:TO:STEP`.
fn parse_range(s: &str) -> Result<(String, f64, f64, f64), Error> {
    let bad = || {
        Error::Input(format!(
            "--pot {s}: write the range as ID=FROM:TO:STEP, e.g. --pot Q15=0:1:0.01"
        ))
    };
    let (id, range) = s.split_once('=').ok_or_else(bad)?;
    let parts: Vec<&str> = range.split(':').collect();
    let [from, to, step] = parts.as_slice() else {
        return Err(bad());
    };
    let num = |x: &str| {
        x.trim()
            .parse::<f64>()
            .map_err(|_| Error::Input(format!("--pot {s}: `{x}` is not a number")))
    };
    Ok((id.trim().to_string(), num(from)?, num(to)?, num(step)?))
}

pub fn roots(a: &RootsArgs) -> Result<i32, Error> {
    let (id, from, to, step) = parse_range(&a.pot)?;
    let values = settings(from, to, step)?;
    super::run::set_once("--set", &a.set)?;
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
    let (_file, mut compiled) = super::load_with_pots(&a.patch, &a.set)?;
    if compiled.pot(&id).is_none() {
        compiled.set_pot(&id, 0.0)?; // the error names the patch's pots
    }
    if a.unbounded {
        if values.iter().any(|v| !(0.0..=1.0).contains(v)) {
            errln!("warning: --unbounded: settings of {id} outside 0..1 are analysed, but no real pot reaches them");
        }
    } else if let Some(v) = values.iter().find(|v| !(0.0..=1.0).contains(*v)) {
        return Err(Error::Input(format!(
            "--pot {}: {} is outside a pot's 0..1; add --unbounded to analyse beyond the pot's range",
            a.pot,
            crate::number::g(*v)
        )));
    }
    let outputs = super::outputs::asked(&[("--csv", &a.csv), ("--plot", &a.plot)]);
    super::outputs::guard(&a.patch, &compiled, None, &outputs, a.force)?;
    let points = locus(&mut compiled, &id, &values, a.unbounded)?;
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
    let limit = stability_limit(&mut compiled, &id, &points, a.unbounded, 1e-6)?;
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
        crate::output::chart::locus(path, &format!("root locus over {id}"), &id, &points)?;
    }
    Ok(0)
}
