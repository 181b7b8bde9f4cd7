//! `analog freq`: a sine sweep, the way the analog computer did it.

use super::args::{FreqArgs, GainAxisArg, ResponsePlotArgs};
use crate::analysis::sweep::{self, Plan, Point};
use crate::analysis::unwrap_degrees;
use crate::error::Error;
use crate::number::g;
use crate::output::chart::{Axes, GainAxis};
use crate::output::{chart, csv, legend};
use crate::setup::{PotRange, Request};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

pub fn freq(a: &FreqArgs, env: &super::Env) -> Result<i32, Error> {
    let pots = super::pots::fixed("--pot", &a.pots)?;
    let (file, compiled) = super::load(&a.patch, env)?;
    // The step obeys the rules of `run --dt` (positive, at most half of any delay); each
    // point runs for its own time, so the patch's run length does not bound it.
    let request = Request {
        pots,
        dt: a.dt,
        ..Request::default()
    };
    let setup = super::setup::stepping(&compiled, &request, PotRange::Machine)?;
    let outputs = super::outputs::asked(&[("--csv", &a.csv), ("--plot", &a.plot)]);
    super::outputs::guard(&a.patch, &compiled, None, &outputs, a.force)?;
    let (title, ratio) = legend::response_title(&compiled, &a.input, &a.output);
    let axes = axes(&a.axes, a.log, ratio)?;
    let freqs = sweep::frequencies(a.from, a.to, a.points, a.log)?;
    let plan = Plan::new(&compiled, &setup, &a.input, &a.output, a.source.as_deref())?;
    plan.check(&freqs)?;
    if !a.quiet {
        for n in &plan.notes {
            errln!("note: {n}");
        }
    }

    let bar = if !a.quiet && std::io::stderr().is_terminal() {
        let bar =
            ProgressBar::with_draw_target(Some(freqs.len() as u64), ProgressDrawTarget::stderr());
        if let Ok(style) = ProgressStyle::with_template(
            "sweeping {bar:40} {pos}/{len} points, {elapsed} ({eta} left)",
        ) {
            bar.set_style(style);
        }
        bar
    } else {
        ProgressBar::hidden()
    };
    let points = sweep::sweep(&plan, &freqs, &|| bar.inc(1));
    bar.finish_and_clear();
    let points = points?;

    let mut phase: Vec<f64> = points.iter().map(|p| p.phase_deg).collect();
    unwrap_degrees(&mut phase);
    let rows: Vec<(f64, f64, f64)> = points
        .iter()
        .zip(&phase)
        .map(|(p, &ph)| (p.freq_hz, p.gain, ph))
        .collect();

    warn_unsettled(&plan, &points);
    warn_overloads(&plan, &points);

    if !a.quiet {
        let title = compiled.graph.title.as_deref().unwrap_or(&file.name);
        outln!("{title}");
        outln!(
            "  sine sweep of {} to {}: generator {} at {} V, {}, dt ≤ {} s, settled to {:e} of the ratio",
            a.output, a.input, plan.source_id, g(plan.amplitude), plan.method, g(plan.dt), plan.tol
        );
        outln!(
            "{:>12}{:>14}{:>12}{:>12}",
            "freq_hz",
            "gain",
            "phase_deg",
            "time_s"
        );
        for (p, &(f, g, ph)) in points.iter().zip(&rows) {
            let mark = if p.settled { "" } else { "  (not settled)" };
            outln!("{f:>12.5}{g:>14.6}{ph:>12.3}{:>12.1}{mark}", p.time);
        }
        let total: f64 = points.iter().map(|p| p.time).sum();
        outln!(
            "  {} points, {:.1} s of problem time in all",
            points.len(),
            total
        );
    }
    if let Some(path) = &a.csv {
        csv::write_response(path, &rows)?;
    }
    if let Some(path) = &a.plot {
        // Dense, so the model is a line beneath the swept points, not hidden under them.
        let mut exact = plan.exact_curve(a.from, a.to)?;
        // Put the exact curve on the same branch as the measured one.
        if let (Some(e0), Some(&m0)) = (exact.first().map(|r| r.2), phase.first()) {
            let shift = 360.0 * ((m0 - e0) / 360.0).round();
            exact.iter_mut().for_each(|r| r.2 += shift);
        }
        // A nonlinear patch's model is its linearisation about the start, not the answer.
        let model = if plan.is_exact() {
            "exact (linear model)"
        } else {
            "linearised at t = 0"
        };
        let series = [("simulated".to_string(), rows), (model.to_string(), exact)];
        chart::sweep_response(path, &title, &series, &axes)?;
    }
    Ok(0)
}

/// The plot's axes from `--gain-axis` and `--omega` (checked before anything runs).
pub(super) fn axes(a: &ResponsePlotArgs, log: bool, ratio: String) -> Result<Axes, Error> {
    let mut axes = Axes::new(log);
    if let Some(g) = a.gain_axis {
        axes.gain = match g {
            GainAxisArg::Lin => GainAxis::Linear,
            GainAxisArg::Log => GainAxis::Log,
            GainAxisArg::Db => GainAxis::Db,
        };
    }
    if let Some(w) = a.omega {
        if !(w.is_finite() && w > 0.0) {
            return Err(Error::Input(format!(
                "--omega {}: ω_m must be a positive number of rad/s, e.g. --omega 30",
                g(w)
            )));
        }
        axes.omega = Some(w);
    }
    axes.ratio = ratio;
    Ok(axes)
}

fn warn_unsettled(plan: &Plan, points: &[Point]) {
    let unsettled: Vec<String> = points
        .iter()
        .filter(|p| !p.settled)
        .map(|p| {
            format!(
                "{} Hz (estimated error {:.1e} after {:.0} s)",
                g(p.freq_hz),
                p.error,
                p.time
            )
        })
        .collect();
    if !unsettled.is_empty() {
        errln!(
            "warning: {} point(s) did not settle to {:e} within the cap of {:.0} s: {}",
            unsettled.len(),
            plan.tol,
            plan.cap,
            unsettled.join(", ")
        );
    }
}

fn warn_overloads(plan: &Plan, points: &[Point]) {
    for (m, amp) in plan.amplifiers.iter().enumerate() {
        let hits: Vec<(f64, f64)> = points
            .iter()
            .filter_map(|p| {
                p.overloads
                    .iter()
                    .find(|o| o.0 == m)
                    .map(|o| (p.freq_hz, o.1))
            })
            .collect();
        if hits.is_empty() {
            continue;
        }
        let peak = hits.iter().map(|h| h.1).fold(0.0, f64::max);
        let at: Vec<String> = hits.iter().map(|h| g(h.0)).collect();
        errln!(
            "warning: amplifier {amp} exceeded ±{} V (peak {peak:.1} V) at {} Hz: on the machine these points \
             would be invalid; lower the generator amplitude or rescale the patch",
            g(plan.program.overload),
            at.join(", ")
        );
    }
}
