//! `analog linear`: eigenvalues, stability, the exact frequency response.

use super::args::LinearArgs;
use crate::analysis::linear::{linearise, Stability};
use crate::analysis::{gain_phase, sweep, unwrap_degrees};
use crate::error::Error;
use crate::output::csv;

pub fn linear(a: &LinearArgs) -> Result<i32, Error> {
    let (file, compiled) = super::load_with_pots(&a.patch, &a.pots)?;
    if let Some(out) = &a.csv {
        super::run::guard_output(out, &a.patch)?;
    }
    let model = linearise(&compiled);
    let ev = model.eigenvalues();
    let abscissa = model.abscissa();
    let stability = model.stability();
    let stable = stability == Stability::Stable;
    if a.json {
        let json = serde_json::json!({ "eigenvalues": ev, "stable": stable });
        println!("{json}");
    } else {
        println!("{}", compiled.graph.title.as_deref().unwrap_or(&file.name));
        let pots: Vec<String> = compiled
            .pots
            .iter()
            .map(|p| format!("{}={:.4}", p.id, compiled.program.params[p.param]))
            .collect();
        println!(
            "  linear model of {} ({}), {} states; pots {}",
            file.name,
            if model.exact { "exact: every element is linear" } else { "linearised about the initial operating point" },
            model.a.nrows(),
            if pots.is_empty() { "none".to_string() } else { pots.join(" ") }
        );
        println!("eigenvalues (1/s):{:>16}{:>12}{:>12}", "im", "freq_hz", "damping");
        for e in &ev {
            println!("  {:>14.6}{:>+16.6}{:>12.5}{:>12.6}", e.re, e.im, e.freq_hz, e.damping);
        }
        match stability {
            Stability::Stable => println!("stable: yes (largest real part {abscissa:.6} 1/s)"),
            Stability::Marginal => println!("stable: marginally (roots on the imaginary axis; a disturbance never dies out)"),
            Stability::Unstable => println!("stable: NO (largest real part {abscissa:.6} 1/s)"),
        }
    }
    if let (Some(input), Some(output)) = (&a.input, &a.output) {
        let (Some(from), Some(to), Some(points)) = (a.from, a.to, a.points) else {
            return Err(Error::Input(
                "the frequency response needs --from HZ --to HZ --points N as well as --input and --output".into(),
            ));
        };
        let freqs = sweep::frequencies(from, to, points, a.log)?;
        let src = model.input_index(a.source.as_deref())?;
        let i = model.output_index(input, "--input")?;
        let o = model.output_index(output, "--output")?;
        let mut rows: Vec<(f64, f64, f64)> = freqs
            .iter()
            .map(|&f| {
                let (g, p) = gain_phase(model.transfer(o, i, src, f));
                (f, g, p)
            })
            .collect();
        let mut phase: Vec<f64> = rows.iter().map(|r| r.2).collect();
        unwrap_degrees(&mut phase);
        for (r, p) in rows.iter_mut().zip(phase) {
            r.2 = p;
        }
        match &a.csv {
            Some(path) => csv::write_response(path, &rows)?,
            None if !a.json => {
                println!("response of {output} to {input}:\n{:>12}{:>14}{:>12}", "freq_hz", "gain", "phase_deg");
                for (f, g, p) in &rows {
                    println!("{f:>12.5}{g:>14.6}{p:>12.3}");
                }
            }
            None => {}
        }
    }
    Ok(0)
}
