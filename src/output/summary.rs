//! The run summary printed after every run: pots, channels, amplifier peaks, overload lamps.

use crate::compiler::Compiled;
use crate::simulate::Run;
use crate::solver::Overload;
use std::fmt::Write;

/// The text summary of a run: its settings, each channel's range and final value, overloads.
pub fn summary<T>(compiled: &Compiled, file: &str, run: &Run<T>) -> String {
    let mut s = String::new();
    let g = &compiled.graph;
    let c = &run.config;
    let _ = writeln!(s, "{}", g.title.as_deref().unwrap_or(file));
    // Machine and problem time differ under a time scale or a mode schedule: state both.
    let time = if run.timescale == 1.0 && run.schedule.is_none() {
        format!("{} s", c.time)
    } else {
        format!(
            "{} s machine time, {} s problem time (time scale {})",
            crate::number::format_time(c.time),
            crate::number::format_time(run.problem_time()),
            run.timescale
        )
    };
    let _ = writeln!(
        s,
        "  {file} on {} · {} · dt {} s · {time} · {} steps",
        g.machine.name, c.method, c.dt, run.report.steps
    );
    if let Some(sch) = &run.schedule {
        let _ = writeln!(s, "modes: {}", sch.describe());
    }
    if run.pots.is_empty() {
        let _ = writeln!(s, "pots: none");
    } else {
        let _ = writeln!(s, "pots:");
        for (id, v) in &run.pots {
            let label = compiled
                .pot(id)
                .and_then(|p| p.label.clone())
                .unwrap_or_default();
            // The setting used, every digit of it beyond the dial's (`exact_pots`); beside it
            // the one asked for when the dial rounded it.
            let used = if g.machine.dial(*v) == *v {
                format!("{v:.4}")
            } else {
                format!("{v}")
            };
            match run.asked.iter().find(|(a, _)| a == id) {
                Some((_, asked)) => {
                    let _ = writeln!(s, "  {id:<6} {used}  {label} (asked {asked})");
                }
                None => {
                    let _ = writeln!(s, "  {id:<6} {used}  {label}");
                }
            }
        }
    }
    let channels = &compiled.graph.channels;
    if !channels.is_empty() {
        let _ = writeln!(
            s,
            "channels:{:>14}{:>12}{:>12}{:>12}",
            "unit", "min", "max", "final"
        );
        for (i, meta) in channels.iter().enumerate() {
            if let Some(st) = run.tally.stats(i) {
                let _ = writeln!(
                    s,
                    "  {:<14}{:>8}{:>12}{:>12}{:>12}",
                    meta.name,
                    meta.unit,
                    num(st.min),
                    num(st.max),
                    num(st.last)
                );
            }
        }
    }
    let _ = writeln!(s, "amplifier peaks |V|:");
    let mut line = String::new();
    for (name, a) in compiled.amplifiers.iter().zip(&run.report.amps) {
        let cell = format!("{name} {:.2}", a.peak);
        if line.len() + cell.len() > 72 {
            let _ = writeln!(s, "  {}", line.trim_end());
            line.clear();
        }
        let _ = write!(line, "{cell:<14}");
    }
    if !line.is_empty() {
        let _ = writeln!(s, "  {}", line.trim_end());
    }
    let over: Vec<_> = compiled
        .amplifiers
        .iter()
        .zip(&run.report.amps)
        .filter(|(_, a)| a.overloaded())
        .collect();
    if over.is_empty() {
        let _ = writeln!(s, "overloads: none");
    } else {
        let _ = writeln!(
            s,
            "overloads: {} amplifier(s) beyond ±{} V",
            over.len(),
            compiled.program.overload
        );
        for (name, a) in over {
            let _ = writeln!(
                s,
                "  [OVERLOAD] {name:<5} first at {:.4} s, peak {:.2} V at {:.4} s, {:.4} s over",
                a.first_over.unwrap_or(0.0),
                a.peak,
                a.peak_time,
                a.time_over
            );
        }
    }
    match run.overload {
        Overload::Warn => {}
        Overload::Clip => {
            let _ = writeln!(
                s,
                "overload policy: clip (amplifiers saturate at ±{} V)",
                compiled.program.overload
            );
        }
        Overload::Halt => {
            let _ = writeln!(s, "overload policy: halt at the first overload");
        }
    }
    if let Some(h) = run.halt(compiled) {
        let _ = writeln!(s, "{h}");
    }
    s
}

fn num(v: f64) -> String {
    let v = v + 0.0; // no "-0.00000"
    if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3) {
        format!("{v:.4e}")
    } else {
        format!("{v:.5}")
    }
}
