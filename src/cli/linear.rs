//! `analog linear`: eigenvalues, stability, the exact frequency response.

use super::args::LinearArgs;
use super::sweep::Runs;
use crate::analysis::linear::{abscissa, linearise, stability, Eigenvalue, LinearModel, Stability};
use crate::analysis::{gain_phase, sweep, unwrap_degrees, Arg, FreqPoint};
use crate::compiler::Compiled;
use crate::error::Error;
use crate::output::{chart, csv, legend};
use crate::setup::{PotRange, Pots, Request};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressFinish, ProgressStyle};
use std::io::IsTerminal;

/// From this many states a model and its response take long enough (the cost grows as n³,
/// see `linear::MAX_STATES`) to show progress on a terminal.
const PROGRESS_STATES: usize = 100;

/// A bar over the models and response points to compute, drawn only on a terminal and only
/// for a large patch.
fn progress(compiled: &Compiled, a: &LinearArgs, models: usize) -> ProgressBar {
    if compiled.program.n_states < PROGRESS_STATES || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let per_model = 1 + if a.input.is_some() {
        a.points.unwrap_or(0)
    } else {
        0
    };
    // Cleared when dropped, so an error mid-way leaves no bar above its message.
    let bar = ProgressBar::with_draw_target(
        Some((models * per_model) as u64),
        ProgressDrawTarget::stderr(),
    )
    .with_finish(ProgressFinish::AndClear);
    if let Ok(style) = ProgressStyle::with_template(&format!(
        "linear model of {} states {{bar:40}} {{pos}}/{{len}} (eigenvalues and response points), {{elapsed}} ({{eta}} left)",
        compiled.program.n_states
    )) {
        bar.set_style(style);
    }
    // The clock moves while one long eigenvalue computation runs.
    bar.enable_steady_tick(std::time::Duration::from_millis(250));
    bar
}

pub fn linear(a: &LinearArgs, env: &super::Env) -> Result<i32, Error> {
    let plan = Runs::new(super::pots::plan("--pot", &a.pots)?, &env.params)?;
    let settings = plan.values();
    // One compile, or one per value of a swept parameter (its warnings shown once).
    let mut variants = Vec::new();
    let mut file = None;
    for (i, v) in settings.iter().enumerate() {
        if i == 0 || plan.by_param() {
            let (f, c) = super::load_with(&a.patch, env, plan.params_at(*v), i == 0)?;
            file.get_or_insert(f);
            variants.push(c);
        }
    }
    let file = file.expect("one value at least");
    let at = |i: usize| if plan.by_param() { i } else { 0 };
    // Every model's settings are checked before the first is computed.
    let pots = settings
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let request = Request {
                pots: plan.pots_at(*v),
                ..Request::default()
            };
            super::setup::pots(&variants[at(i)], &request, PotRange::Machine)
        })
        .collect::<Result<Vec<Pots>, Error>>()?;
    let (title, ratio) = legend::response_title(
        &variants[0],
        a.input.as_deref().unwrap_or(""),
        a.output.as_deref().unwrap_or(""),
    );
    let axes = super::freq::axes(&a.axes, a.log, ratio)?;
    let outputs = super::outputs::asked(&[("--csv", &a.csv), ("--plot", &a.plot)]);
    super::outputs::guard(&a.patch, &variants[0], None, &outputs, a.force)?;
    let swept = plan.name();
    let bar = progress(&variants[0], a, settings.len());
    let mut curves = Vec::new();
    let mut json = Vec::new();
    for (i, (v, pots)) in settings.iter().zip(&pots).enumerate() {
        let compiled = &mut variants[at(i)];
        pots.apply(compiled)?;
        if let (Some(_), Some(_)) = (swept, v) {
            if !a.json && !a.quiet {
                bar.suspend(|| outln!("── {} ──", plan.legend(compiled, *v, "")));
            }
        }
        let model = linearise(compiled)?;
        let ev = model.eigenvalues()?;
        bar.inc(1);
        let stable = stability(&ev) == Stability::Stable;
        // The response first: a bad channel is an error before anything is printed.
        if a.input.is_some() {
            curves.push((*v, response(a, &model, &bar)?));
        }
        if a.json {
            json.push(serde_json::json!({ "eigenvalues": ev, "stable": stable }));
        } else if !a.quiet {
            bar.suspend(|| print_model(compiled, &file.name, &model, &ev));
        }
    }
    bar.finish_and_clear();
    if a.json {
        // One object for one model, an array of them for a list of pot values.
        match json.as_slice() {
            [one] => outln!("{one}"),
            many => outln!("{}", serde_json::Value::Array(many.to_vec())),
        }
    }
    let legend = |v: &Option<f64>| plan.legend(&variants[0], *v, "exact (linear model)");
    if let Some(path) = &a.csv {
        match swept {
            None => csv::write_response(path, &curves[0].1)?,
            Some(id) => {
                let rows: Vec<(f64, &[FreqPoint])> = curves
                    .iter()
                    .map(|(v, r)| (v.unwrap_or(0.0), r.as_slice()))
                    .collect();
                csv::write_response_long(path, id, &rows)?
            }
        }
    } else if !a.json && !a.quiet {
        for (v, rows) in &curves {
            outln!(
                "response of {} to {} ({}):\n{:>12}{:>14}{:>12}",
                a.output.as_deref().unwrap_or(""),
                a.input.as_deref().unwrap_or(""),
                legend(v),
                "freq_hz",
                "gain",
                "phase_deg"
            );
            for (f, g, p) in rows {
                outln!("{f:>12.5}{g:>14.6}{p:>12.3}");
            }
        }
    }
    if let Some(path) = &a.plot {
        let series: Vec<(String, Vec<FreqPoint>)> =
            curves.iter().map(|(v, r)| (legend(v), r.clone())).collect();
        chart::response(path, &title, &series, &axes)?;
    }
    Ok(0)
}

fn print_model(compiled: &Compiled, file: &str, model: &LinearModel, ev: &[Eigenvalue]) {
    let abscissa = abscissa(ev);
    outln!("{}", compiled.graph.title.as_deref().unwrap_or(file));
    let pots: Vec<String> = compiled
        .pots
        .iter()
        .map(|p| format!("{}={:.4}", p.id, compiled.program.params[p.param]))
        .collect();
    outln!(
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
    outln!(
        "eigenvalues (1/s):\n  {:>14}{:>16}{:>12}{:>12}",
        "re",
        "im",
        "freq_hz",
        "damping"
    );
    for e in ev {
        outln!(
            "  {:>14.6}{:>+16.6}{:>12.5}{:>12.6}",
            e.re,
            e.im,
            e.freq_hz,
            e.damping
        );
    }
    match stability(ev) {
        Stability::Stable => outln!("stable: yes (largest real part {abscissa:.6} 1/s)"),
        Stability::Marginal => {
            outln!("stable: marginally (roots on the imaginary axis; a disturbance never dies out)")
        }
        Stability::Unstable => outln!("stable: NO (largest real part {abscissa:.6} 1/s)"),
    }
}

/// The exact response `--output`/`--input` over the requested frequencies, phase unwrapped.
fn response(
    a: &LinearArgs,
    model: &LinearModel,
    bar: &ProgressBar,
) -> Result<Vec<FreqPoint>, Error> {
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
    let i = model.output_index(input, Arg::Input)?;
    let o = model.output_index(output, Arg::Output)?;
    let mut rows: Vec<FreqPoint> = freqs
        .iter()
        .map(|&f| {
            let (g, p) = gain_phase(model.transfer(o, i, src, f));
            bar.inc(1);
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
