//! `analog run`.

use super::args::{MethodArg, RunArgs};
use crate::error::Error;
use crate::output::{csv, plot, summary};
use crate::simulate::{self, Settings};
use crate::solver::Method;
use std::path::Path;

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Method {
        match m {
            MethodArg::Rk4 => Method::Rk4,
            MethodArg::Heun => Method::Heun,
            MethodArg::Euler => Method::Euler,
        }
    }
}

/// Parses `ID=VALUE` (the ID is checked against the patch later).
pub fn parse_pot(s: &str) -> Result<(String, f64), Error> {
    let Some((id, value)) = s.split_once('=') else {
        return Err(Error::Input(format!("--pot {s}: write it as ID=VALUE, e.g. --pot Q15=0.231")));
    };
    let v: f64 = value.trim().parse().map_err(|_| {
        Error::Input(format!("--pot {s}: `{value}` is not a number; a pot setting is 0.0000 to 1.0000"))
    })?;
    if !v.is_finite() {
        return Err(Error::Input(format!("--pot {s}: a pot setting must be a finite number from 0 to 1")));
    }
    Ok((id.trim().to_string(), v))
}

/// Refuses to write an output over the patch being run.
pub fn guard_output(out: &Path, input: &Path) -> Result<(), Error> {
    let canon = |p: &Path| std::fs::canonicalize(p).ok();
    let same = match (canon(out), canon(input)) {
        (Some(a), Some(b)) => a == b,
        _ => false,
    };
    if same {
        return Err(Error::Input(format!(
            "{}: refusing to overwrite the input patch with an output",
            out.display()
        )));
    }
    Ok(())
}

/// Fails before the run, not after it, when the plot format is unknown.
fn check_plot_extension(p: &Path) -> Result<(), Error> {
    let ext = p.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("png" | "svg") => Ok(()),
        _ => Err(Error::Input(format!(
            "--plot {}: the plot format comes from the extension: .png or .svg",
            p.display()
        ))),
    }
}

pub fn run(a: &RunArgs) -> Result<i32, Error> {
    let (file, mut compiled) = match super::load(&a.patch) {
        Ok(x) => x,
        Err((e, f)) => {
            super::report_in(&e, f.as_ref());
            return Ok(e.exit_code());
        }
    };
    for out in [&a.csv, &a.plot].into_iter().flatten() {
        guard_output(out, &a.patch)?;
    }
    if let Some(p) = &a.plot {
        check_plot_extension(p)?;
    }
    if !(a.tol.is_finite() && a.tol >= 0.0) {
        return Err(Error::Input(format!("--tol {}: the tolerance must be a number ≥ 0", a.tol)));
    }
    let settings = Settings {
        pots: a.pots.iter().map(|s| parse_pot(s)).collect::<Result<_, _>>()?,
        time: a.time,
        dt: a.dt,
        interval: a.interval,
        method: a.method.map(Method::from),
    };
    let run = simulate::run(&mut compiled, &settings)?;
    for w in &run.warnings {
        eprintln!("warning: {w}");
    }
    if !a.quiet {
        print!("{}", summary::summary(&compiled, &file.name, &run));
    }
    let title = compiled.graph.title.clone().unwrap_or_else(|| file.name.clone());
    if let Some(p) = &a.csv {
        csv::write(p, &run.trace)?;
    }
    if let Some(p) = &a.plot {
        plot::write(
            p,
            &title,
            &[plot::Run {
                legend: String::new(),
                trace: &run.trace,
            }],
        )?;
    }
    if let Some(e) = run.divergence(&compiled) {
        return Err(e);
    }
    if let Some(g) = &a.expect {
        let table = csv::read(g)?;
        let cmp = crate::golden::compare(&run.trace, &table, a.tol);
        println!("comparison with {} (tolerance {} of each channel's peak):", g.display(), a.tol);
        for p in &cmp.problems {
            println!("  FAIL  {p}");
        }
        for d in &cmp.deviations {
            println!(
                "  {}  {:<14} worst deviation {:.4e} at t = {} s ({:.3e} of peak {:.4e})",
                if d.passed { "ok  " } else { "FAIL" },
                d.channel,
                d.worst,
                csv::format_time(d.at),
                if d.peak > 0.0 { d.worst / d.peak } else { d.worst },
                d.peak
            );
        }
        if !cmp.passed() {
            eprintln!("error: the run differs from {} beyond the tolerance", g.display());
            return Ok(1);
        }
    }
    Ok(0)
}
