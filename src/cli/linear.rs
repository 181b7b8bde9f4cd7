//! `analog linear`: eigenvalues, stability, the exact frequency response.

use super::args::LinearArgs;
use crate::analysis::linear::{linearise, LinearModel, Stability};
use crate::analysis::{gain_phase, sweep, unwrap_degrees, FreqPoint};
use crate::compiler::Compiled;
use crate::error::Error;
use crate::output::{chart, csv};

pub fn linear(a: &LinearArgs) -> Result<i32, Error> {
    let plan = super::run::plan(&a.pots)?;
    let fixed: Vec<String> = plan
        .fixed
        .iter()
        .map(|(id, v)| format!("{id}={v}"))
        .collect();
    let (file, mut compiled) = super::load_with_pots(&a.patch, &fixed)?;
    for out in [&a.csv, &a.plot].into_iter().flatten() {
        super::run::guard_output(out, &a.patch)?;
    }
    if let Some(p) = &a.plot {
        super::run::check_plot_extension(p)?;
    }
    let swept = &plan.swept;
    let settings = plan.values();
    let mut curves = Vec::new();
    let mut json = Vec::new();
    for v in &settings {
        if let (Some((id, _)), Some(v)) = (swept, v) {
            compiled.set_pot(id, *v)?;
            compiled.prepare()?;
            if !a.json && !a.quiet {
                println!("── {id} = {v:.4} ──");
            }
        }
        let model = linearise(&compiled);
        let ev = model.eigenvalues();
        let stable = model.stability() == Stability::Stable;
        // The response first: a bad channel is an error before anything is printed.
        if a.input.is_some() {
            curves.push((*v, response(a, &model)?));
        }
        if a.json {
            json.push(serde_json::json!({ "eigenvalues": ev, "stable": stable }));
        } else if !a.quiet {
            print_model(&compiled, &file.name, &model);
        }
    }
    if a.json {
        // One object for one model, an array of them for a list of pot values.
        match json.as_slice() {
            [one] => println!("{one}"),
            many => println!("{}", serde_json::Value::Array(many.to_vec())),
        }
    }
    let legend = |v: &Option<f64>| plan.legend(*v, "exact (linear model)");
    if let Some(path) = &a.csv {
        match swept {
            None => csv::write_response(path, &curves[0].1)?,
            Some((id, _)) => {
                let rows: Vec<(f64, &[FreqPoint])> = curves
                    .iter()
                    .map(|(v, r)| (v.unwrap_or(0.0), r.as_slice()))
                    .collect();
                csv::write_response_long(path, id, &rows)?
            }
        }
    } else if !a.json && !a.quiet {
        for (v, rows) in &curves {
            println!(
                "response of {} to {} ({}):\n{:>12}{:>14}{:>12}",
                a.output.as_deref().unwrap_or(""),
                a.input.as_deref().unwrap_or(""),
                legend(v),
                "freq_hz",
                "gain",
                "phase_deg"
            );
            for (f, g, p) in rows {
                println!("{f:>12.5}{g:>14.6}{p:>12.3}");
            }
        }
    }
    if let Some(path) = &a.plot {
        let series: Vec<(String, Vec<FreqPoint>)> =
            curves.iter().map(|(v, r)| (legend(v), r.clone())).collect();
        let title = compiled
            .graph
            .title
            .clone()
            .unwrap_or_else(|| file.name.clone());
        chart::response(
            path,
            &format!(
                "{title}: {} / {}",
                a.output.as_deref().unwrap_or(""),
                a.input.as_deref().unwrap_or("")
            ),
            &series,
            a.log,
        )?;
    }
    Ok(0)
}

fn print_model(compiled: &Compiled, file: &str, model: &LinearModel) {
    let ev = model.eigenvalues();
    let abscissa = model.abscissa();
    println!("{}", compiled.graph.title.as_deref().unwrap_or(file));
    let pots: Vec<String> = compiled
        .pots
        .iter()
        .map(|p| format!("{}={:.4}", p.id, compiled.program.params[p.param]))
        .collect();
    println!(
        "  linear model of {} ({}), {} states; pots {}",
        file,
        if model.exact {
            "exact: every element is linear"
        } else {
            "linearised about the initial operating point"
        },
        model.a.nrows(),
        if pots.is_empty() {
            "none".to_string()
        } else {
            pots.join(" ")
        }
    );
    println!(
        "eigenvalues (1/s):\n  {:>14}{:>16}{:>12}{:>12}",
        "re", "im", "freq_hz", "damping"
    );
    for e in &ev {
        println!(
            "  {:>14.6}{:>+16.6}{:>12.5}{:>12.6}",
            e.re, e.im, e.freq_hz, e.damping
        );
    }
    match model.stability() {
        Stability::Stable => println!("stable: yes (largest real part {abscissa:.6} 1/s)"),
        Stability::Marginal => {
            println!(
                "stable: marginally (roots on the imaginary axis; a disturbance never dies out)"
            )
        }
        Stability::Unstable => println!("stable: NO (largest real part {abscissa:.6} 1/s)"),
    }
}

/// The exact response `--output`/`--input` over the requested frequencies, phase unwrapped.
fn response(a: &LinearArgs, model: &LinearModel) -> Result<Vec<FreqPoint>, Error> {
    let (Some(input), Some(output), Some(from), Some(to), Some(points)) =
        (&a.input, &a.output, a.from, a.to, a.points)
    else {
        return Err(Error::Input(
            "the frequency response needs --input CH --output CH --from HZ --to HZ --points N"
                .into(),
        ));
    };
    let freqs = sweep::frequencies(from, to, points, a.log)?;
    let src = model.input_index(a.source.as_deref())?;
    let i = model.output_index(input, "--input")?;
    let o = model.output_index(output, "--output")?;
    let mut rows: Vec<FreqPoint> = freqs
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
    Ok(rows)
}
