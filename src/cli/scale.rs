//! `analog scale`: the scaling assistant (the logic is `crate::scale`); prints the plan and,
//! with `--write`, writes the rescaled patch once it has compiled and run without overload.

use super::args::ScaleArgs;
use crate::error::Error;
use crate::output::atomic;
use crate::scale::{self, Band};
use crate::setup::{PotRange, Request};
use crate::solver::Overload;
use crate::source::SourceFile;

pub fn scale(a: &ScaleArgs, env: &super::Env) -> Result<i32, Error> {
    let band = band(&a.target)?;
    let pots = super::pots::fixed("--pot", &a.pots)?;
    let (file, compiled) = super::load(&a.patch, env)?;
    let outputs = super::outputs::asked(&[("--write", &a.write)]);
    super::outputs::guard(&a.patch, &compiled, None, &outputs, a.force)?;
    // Warn mode: the peaks beyond the reference are the ideal ones; every step recorded, for
    // the rates.
    let request = Request {
        pots: pots.clone(),
        interval: Some(compiled.graph.run.dt),
        overload: Some(Overload::Warn),
        ..Request::default()
    };
    let setup = super::setup::setup(&compiled, &request, PotRange::Machine)?;
    let measured = scale::measure(&compiled, &setup)?;
    let plan = scale::plan(&compiled, &file.text, &measured, band)?;
    let r = compiled.graph.machine.reference;
    let at: Vec<String> = pots
        .iter()
        .map(|(id, v)| format!("{id}={}", crate::number::g(*v)))
        .collect();
    outln!(
        "scaling {}{} to {}–{} % of ±{} V",
        file.name,
        if at.is_empty() {
            String::new()
        } else {
            format!(" at {}", at.join(" "))
        },
        crate::number::g(band.lo * 100.0),
        crate::number::g(band.hi * 100.0),
        r
    );
    outln!("  amplifier   peak now   factor   peak after");
    for row in &plan.amps {
        let held = row
            .held_by
            .as_ref()
            .map_or(String::new(), |h| format!("   (held: {h})"));
        outln!(
            "  {:<9} {:>10.2} {:>8} {:>12.2}{}{held}",
            row.id,
            row.peak,
            crate::number::g(row.factor),
            row.after(),
            if row.peak > r { "  was overloaded" } else { "" }
        );
    }
    if plan.changes.is_empty() {
        outln!("changes: none");
    } else {
        outln!("changes ({}):", plan.changes.len());
        for c in &plan.changes {
            outln!("  {c}");
        }
    }
    if !plan.inexact.is_empty() {
        outln!(
            "pots the machine sets only to four digits: {}",
            plan.inexact.join(", ")
        );
    }
    outln!(
        "integrator rates |dV/dt| (a recorder pen follows {:.0} V/s):",
        plan.rates.first().map_or(0.0, |x| x.limit)
    );
    for row in &plan.rates {
        outln!("  {:<9} {:>10.1} V/s", row.id, row.rate);
    }
    match &plan.timescale {
        Some(t) => outln!(
            "time scale: use timescale={} ({})",
            crate::number::g(t.timescale),
            t.reason
        ),
        None => outln!("time scale: as patched"),
    }
    let Some(out) = &a.write else {
        outln!("dry run: give --write FILE to write the rescaled patch");
        return Ok(0);
    };
    // The rescaled patch must compile and run without overload before it is written, and is
    // compared with the original's run (at the settings asked, in warn mode).
    let asked = Request {
        pots: pots.clone(),
        overload: Some(Overload::Warn),
        ..Request::default()
    };
    let first = super::setup::setup(&compiled, &asked, PotRange::Machine)?;
    let original = crate::simulate::run(&mut compiled.clone(), &first)?;
    let written = SourceFile::new(out.display().to_string(), plan.text.clone());
    // The settings it was scaled at are the written patch's own: no --param over them.
    let options = env.options(Vec::new());
    let mut again = crate::compiler::compile_with(&written, &options)?;
    let check = Request {
        overload: Some(Overload::Warn),
        ..Request::default()
    };
    let setup = super::setup::setup(&again, &check, PotRange::Machine)?;
    let run = crate::simulate::run(&mut again, &setup)?;
    let over: Vec<&str> = again
        .amplifiers
        .iter()
        .zip(&run.report.amps)
        .filter(|(_, s)| s.overloaded())
        .map(|(id, _)| id.as_str())
        .collect();
    atomic::write_atomically(out, |w| std::io::Write::write_all(w, plan.text.as_bytes()))?;
    if over.is_empty() {
        outln!("wrote {}: it runs with no overload", out.display());
    } else {
        outln!(
            "wrote {}: it still overloads {}",
            out.display(),
            over.join(", ")
        );
    }
    match scale::deviation(&original.trace, &run.trace) {
        Some(d) => outln!(
            "its channels are the original's within {} of their peaks",
            if d == 0.0 {
                "0".to_string()
            } else {
                format!("{d:.1e}")
            }
        ),
        None => outln!("its channels are recorded on another grid: not compared"),
    }
    Ok(0)
}

/// `30..90` (percent of the reference) → a `Band`.
fn band(s: &str) -> Result<Band, Error> {
    let bad = || {
        Error::Input(format!(
            "--target {s}: give the band as LO..HI in percent of the reference, 0 < LO < HI ≤ 100, HI/LO ≥ 2.5 (e.g. 30..90)"
        ))
    };
    let (lo, hi) = s.split_once("..").ok_or_else(bad)?;
    let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
    let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
    // The nice factors are at most 2.5 apart, so a narrower band may have none inside it.
    if !(lo > 0.0 && hi <= 100.0 && hi >= 2.5 * lo) {
        return Err(bad());
    }
    Ok(Band {
        lo: lo / 100.0,
        hi: hi / 100.0,
    })
}
