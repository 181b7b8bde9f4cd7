//! `analog check`: the problem check as a readable report on stdout, or JSON.

use super::args::CheckArgs;
use crate::check::{self, Report};
use crate::diagnostic;
use crate::error::{Error, OutputProblem};
use crate::number::g;
use crate::source::SourceFile;
use std::fmt::Write as _;
use std::io::IsTerminal;

pub fn check(a: &CheckArgs, env: &super::Env) -> Result<i32, Error> {
    let file = SourceFile::load(&a.patch)?;
    let pots = super::pots::fixed("--pot", &a.pots)?;
    let options = env.options(env.params()?);
    let color = std::io::stdout().is_terminal() && !a.json;
    let report = match check::check(&file, &options, &pots) {
        Ok(r) => r,
        // Errors the check cannot compile past: reported like the report's own, exit 1.
        Err(Error::Patch {
            diagnostics, files, ..
        }) => {
            let errors = diagnostics.iter().filter(|d| d.is_error()).count();
            if a.json {
                let out = serde_json::json!({
                    "patch": file.name,
                    "compiled": false,
                    "findings": check::findings(&files, &diagnostics),
                    "errors": errors,
                    "warnings": diagnostics.len() - errors,
                });
                outln!("{out:#}");
            } else if a.quiet {
                let color = std::io::stderr().is_terminal();
                err!("{}", diagnostic::render(&files, &diagnostics, color));
            } else {
                out!("{}", diagnostic::render(&files, &diagnostics, color));
                outln!(
                    "check {}: {errors} error(s); the static check and the inventory need a patch that compiles",
                    file.name
                );
            }
            return Ok(1);
        }
        Err(e) => return Err(e),
    };
    if a.json {
        let mut v = serde_json::to_value(&report)
            .map_err(|e| Error::output("the JSON report", OutputProblem::Encode(e.to_string())))?;
        v["compiled"] = serde_json::Value::Bool(true);
        outln!("{v:#}");
    } else if a.quiet {
        // The findings alone, on stderr.
        let color = std::io::stderr().is_terminal();
        err!(
            "{}",
            diagnostic::render(&report.files, &report.diagnostics, color)
        );
    } else {
        out!("{}", text(&report, color));
    }
    Ok(if report.errors > 0 { 1 } else { 0 })
}

/// A number for the report: four decimals, no `-0`.
fn num(x: f64) -> String {
    let s = format!("{x:.4}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

fn text(r: &Report, color: bool) -> String {
    let mut o = String::new();
    let m = &r.machine;
    let _ = writeln!(
        o,
        "check {}{}",
        r.patch,
        r.title
            .as_ref()
            .map(|t| format!(" — {t}"))
            .unwrap_or_default()
    );
    let gains: Vec<String> = m.gains.iter().map(|&x| g(x)).collect();
    let _ = writeln!(
        o,
        "machine {}{}: reference ±{} V, overload ±{} V, input gains {}",
        m.name,
        m.file
            .as_ref()
            .map(|f| format!(" ({f})"))
            .unwrap_or_default(),
        g(m.reference),
        g(m.overload),
        gains.join(", ")
    );
    let s = &r.statics;
    let _ = writeln!(
        o,
        "\nstatic check (integrators at IC, sources at t = 0)\n  {:<8} {:>12} {:>14}  recorded",
        "amp", "output V", "input V/s"
    );
    for a in &s.amplifiers {
        let rec: Vec<String> = a
            .recorded
            .iter()
            .map(|x| match x.rate {
                Some(r) => format!(
                    "{} = {} {}, rising at {} {}/s",
                    x.channel,
                    num(x.value),
                    x.unit,
                    num(r),
                    x.unit
                ),
                None => format!("{} = {} {}", x.channel, num(x.value), x.unit),
            })
            .collect();
        let row = format!(
            "  {:<8} {:>12} {:>14}  {}",
            a.id,
            num(a.volts),
            a.rate.map(num).unwrap_or_default(),
            rec.join(", ")
        );
        let _ = writeln!(o, "{}", row.trim_end());
    }
    if !s.pots.is_empty() {
        let _ = writeln!(o, "  {:<8} {:>12} {:>14}", "pot", "output V", "setting");
        for p in &s.pots {
            let _ = writeln!(
                o,
                "  {:<8} {:>12} {:>14}",
                p.id,
                num(p.volts),
                format!("{:.4}", p.setting)
            );
        }
    }
    if !s.channels.is_empty() {
        let _ = writeln!(o, "\nrecorder channels");
        for c in &s.channels {
            let _ = writeln!(
                o,
                "  {:<12} <- {:<6} {:>12} V  = {} {}",
                c.name,
                c.source,
                num(c.volts),
                num(c.value),
                c.unit
            );
        }
    }
    if !s.expects.is_empty() {
        let _ = writeln!(o, "\nexpected values (check lines)");
        for e in &s.expects {
            let _ = writeln!(
                o,
                "  {:<4}  {:<12} got {} {}, expected {} ± {}",
                if e.ok { "ok" } else { "FAIL" },
                e.key,
                num(e.got),
                e.unit,
                g(e.expected),
                g(e.tol)
            );
        }
    }
    let inv = &r.inventory;
    let _ = writeln!(
        o,
        "\ninventory on {}\n  {:<20} {:>6} {:>9}",
        m.name, "unit", "used", "machine"
    );
    for u in &inv.units {
        let _ = writeln!(
            o,
            "  {:<20} {:>6} {:>9}{}",
            u.unit,
            u.used,
            u.capacity.map_or("pool".to_string(), |c| c.to_string()),
            if u.over { "  OVER" } else { "" }
        );
    }
    if let Some(p) = &inv.pool {
        let _ = writeln!(
            o,
            "  {:<20} {:>6} {:>9}{}",
            "amplifier pool",
            p.used,
            p.capacity,
            if p.over { "  OVER" } else { "" }
        );
    }
    let _ = writeln!(o, "  amplifiers: {}", list(&inv.amplifiers));
    let _ = writeln!(o, "  pots:       {}", list(&inv.pots));
    if !r.diagnostics.is_empty() {
        let _ = writeln!(o);
        o.push_str(&diagnostic::render(&r.files, &r.diagnostics, color));
    }
    let _ = writeln!(
        o,
        "\n{}: {} error(s), {} warning(s)",
        if r.errors > 0 { "FAILED" } else { "ok" },
        r.errors,
        r.warnings
    );
    o
}

fn list(ids: &[String]) -> String {
    if ids.is_empty() {
        "(none)".into()
    } else {
        ids.join(" ")
    }
}
