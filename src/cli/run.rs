//! `analog run`: one run, or one per value of a swept pot, overlaid.

use super::args::{MethodArg, RunArgs};
use super::pots::plan;
use super::schedule;
use super::setup::setup;
use super::sweep::Runs;
use crate::analysis::measure::{measure, Measures};
use crate::compiler::Compiled;
use crate::error::Error;
use crate::golden::{Comparator, Comparison};
use crate::modes::Schedule;
use crate::output::{chart, csv, plot, summary, xy};
use crate::realtime::Pacer;
use crate::setup::{PotRange, Request, Setup};
use crate::simulate;
use crate::solver::{Discard, Method, Outcome};
use crate::trace::{Columns, Record};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Method {
        match m {
            MethodArg::Rk4 => Method::Rk4,
            MethodArg::Heun => Method::Heun,
            MethodArg::Euler => Method::Euler,
            MethodArg::Exact => Method::Exact,
        }
    }
}

pub fn run(a: &RunArgs, env: &super::Env) -> Result<i32, Error> {
    let pot_plan = Runs::new(plan("--pot", &a.pots)?, &env.params)?;
    let values = pot_plan.values();
    // One compile, or one per value of a swept parameter (its warnings shown once).
    let (file, mut compiled) =
        super::load_with(&a.patch, env, pot_plan.params_at(values[0]), true)?;
    let mut variants = Vec::new();
    if pot_plan.by_param() {
        for v in &values[1..] {
            variants.push(super::load_with(&a.patch, env, pot_plan.params_at(*v), false)?.1);
        }
    }
    let outputs = super::outputs::asked(&[
        ("--csv", &a.csv),
        ("--plot", &a.plot),
        ("--measure-csv", &a.measure_csv),
        ("--measure-plot", &a.measure_plot),
    ]);
    super::outputs::guard(&a.patch, &compiled, a.expect.as_deref(), &outputs, a.force)?;
    if !(a.tol.is_finite() && a.tol >= 0.0) {
        return Err(Error::Input(format!(
            "--tol {}: the tolerance must be a number ≥ 0",
            crate::number::g(a.tol)
        )));
    }
    let swept = pot_plan.name();
    if swept.is_some() && a.expect.is_some() {
        return Err(Error::Input(if pot_plan.by_param() {
            "--expect compares one run; give every --param a single value".into()
        } else {
            "--expect compares one run; give every --pot a single value".into()
        }));
    }
    if a.measure_plot.is_some() && swept.is_none() {
        return Err(Error::Input(
            "--measure-plot draws measures against a swept pot: give one --pot a list, e.g. --pot Q15=0,0.0231,0.231".into(),
        ));
    }
    for ch in [&a.measure_channel, &a.reference].into_iter().flatten() {
        if !compiled.graph.channels.iter().any(|c| &c.name == ch) {
            let names: Vec<&str> = compiled
                .graph
                .channels
                .iter()
                .map(|c| c.name.as_str())
                .collect();
            return Err(Error::Input(format!(
                "the patch has no recorder channel `{ch}`; its channels are: {}",
                names.join(", ")
            )));
        }
    }
    let xy_channels = a.xy.as_deref().map(|s| xy_pair(&compiled, s)).transpose()?;
    let base = request(a, pot_plan.pots.fixed.clone())?;
    check_schedule(&compiled, &base, swept.is_some(), a)?;
    let first = setup(&compiled, &base, PotRange::Machine)?;
    warn_unstable_step(&mut compiled, &first)?;
    // Every run's settings are checked before the first one starts.
    let setups = values
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let request = Request {
                pots: pot_plan.pots_at(*v),
                ..base.clone()
            };
            let c = match i {
                0 => &compiled,
                _ => variants.get(i - 1).unwrap_or(&compiled),
            };
            setup(c, &request, PotRange::Machine)
        })
        .collect::<Result<Vec<Setup>, Error>>()?;
    let stop = match a.realtime {
        Some(speed) if !(speed.is_finite() && speed > 0.0) => {
            return Err(Error::Input(format!(
                "--realtime={}: the speed must be a positive number of machine seconds per second",
                crate::number::g(speed)
            )))
        }
        Some(_) => Some(super::signals::live()),
        None => None,
    };
    if a.realtime.is_none() {
        bounded(&first)?;
    }
    // Every output streams: the rows go to the CSV's temporary file, the plot's buckets, the
    // golden comparison and the measured columns as they are computed, and nowhere else.
    let channels = simulate::channel_meta(&compiled);
    let mut csv_out = match &a.csv {
        Some(p) => Some(csv::Stream::create(p, &channels, swept)?),
        None => None,
    };
    let mut golden = match &a.expect {
        Some(g) => Some(Comparator::open(g, &channels, a.tol)?),
        None => None,
    };
    let measured: Vec<usize> = channels
        .iter()
        .enumerate()
        .filter(|(_, c)| a.measure_channel.as_deref().is_none_or(|m| m == c.name))
        .map(|(i, _)| i)
        .collect();
    let mut runs = Vec::with_capacity(values.len());
    let mut strips = Vec::new();
    let mut xys = Vec::new();
    let mut columns = Vec::new();
    for (i, (v, setup)) in values.iter().zip(&setups).enumerate() {
        // A swept parameter's run takes its own compile; `compiled` stays the first.
        if let Some(next) = i.checked_sub(1).and_then(|k| variants.get_mut(k)) {
            std::mem::swap(&mut compiled, next);
        }
        if let (Some(c), Some(v)) = (&mut csv_out, v) {
            c.setting(*v);
        }
        let mut plot_run = (a.plot.is_some() && xy_channels.is_none())
            .then(|| plot::Strips::new(&channels).with_lamps(&compiled.amplifiers));
        let mut xy_run = xy_channels.map(|(x, y)| xy::Xy::new(&channels, x, y));
        let mut kept = a.measure.then(|| Columns::new(measured.clone()));
        let mut rec = (
            &mut csv_out,
            ((&mut plot_run, &mut xy_run), (&mut golden, &mut kept)),
        );
        let run = match a.realtime {
            None => simulate::record(&mut compiled, setup, &mut rec, &mut Discard)?,
            Some(speed) => realtime(&mut compiled, setup, speed, a.quiet, &stop, &mut rec)?,
        };
        if runs.is_empty() {
            for w in &run.warnings {
                errln!("warning: {w}");
            }
        }
        if !a.quiet {
            if let (Some(_), Some(_)) = (swept, v) {
                outln!("── {} ──", pot_plan.legend(&compiled, *v, ""));
            }
            out!("{}", summary::summary(&compiled, &file.name, &run));
        }
        if let Some(s) = &mut plot_run {
            match run.report.outcome {
                Outcome::Halted { .. } => s.stopped("halted"),
                Outcome::Diverged { .. } => s.stopped("diverged"),
                Outcome::Completed => {}
            }
        }
        runs.push(run);
        strips.extend(plot_run);
        xys.extend(xy_run);
        columns.extend(kept);
        if let Some(next) = i.checked_sub(1).and_then(|k| variants.get_mut(k)) {
            std::mem::swap(&mut compiled, next);
        }
    }
    let title = compiled
        .graph
        .title
        .clone()
        .unwrap_or_else(|| file.name.clone());
    if let Some(out) = csv_out {
        out.commit()?;
    }
    if let (Some(p), Some((x, y))) = (&a.plot, xy_channels) {
        let overlay: Vec<(String, &xy::Xy)> = values
            .iter()
            .zip(&xys)
            .map(|(v, s)| (pot_plan.legend(&compiled, *v, ""), s))
            .collect();
        let name = |i: usize| channels[i].name.as_str();
        let xy_title = format!("{title}: {} against {}", name(y), name(x));
        xy::write_xy(p, &xy_title, &overlay)?;
    } else if let Some(p) = &a.plot {
        let overlay: Vec<(String, &plot::Strips)> = values
            .iter()
            .zip(&strips)
            .map(|(v, s)| (pot_plan.legend(&compiled, *v, ""), s))
            .collect();
        plot::write_strips(p, &title, &overlay)?;
    }
    for r in &runs {
        if let Some(e) = divergence(r, &compiled) {
            return Err(e);
        }
    }
    if a.measure {
        report_measures(a, &compiled, &pot_plan, &values, &runs, &columns, &title)?;
    }
    // Stopped by a signal: the outputs hold the run so far; a comparison of it would mislead.
    if super::signals::stopped() {
        return Ok(super::signals::INTERRUPTED);
    }
    if let (Some(g), Some(cmp)) = (&a.expect, golden) {
        return expect(g, cmp.finish(), a.tol);
    }
    Ok(0)
}

/// The channels `--xy CH_X,CH_Y` names, as indices into the recorder channels: exactly two,
/// different, each one of the patch's.
fn xy_pair(compiled: &Compiled, s: &str) -> Result<(usize, usize), Error> {
    let names: Vec<&str> = compiled
        .graph
        .channels
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let [x, y] = parts[..] else {
        return Err(Error::Input(format!(
            "--xy {s}: give two recorder channels, X then Y, e.g. --xy {}",
            names.get(..2).map_or("X,Y".into(), |n| n.join(","))
        )));
    };
    if x == y {
        return Err(Error::Input(format!(
            "--xy {s}: X and Y are the same channel; give two different ones"
        )));
    }
    let find = |ch: &str| {
        names.iter().position(|n| *n == ch).ok_or_else(|| {
            let hint = crate::suggest::did_you_mean(ch, names.iter().copied())
                .map_or(String::new(), |h| format!(" {h}"));
            Error::Input(format!(
                "--xy {s}: the patch has no recorder channel `{ch}`;{hint} its channels are: {}",
                names.join(", ")
            ))
        })
    };
    Ok((find(x)?, find(y)?))
}

/// One run paced to the wall clock, streaming the channels to stdout (unless quiet).
fn realtime(
    compiled: &mut Compiled,
    setup: &Setup,
    speed: f64,
    quiet: bool,
    stop: &Option<Arc<AtomicBool>>,
    rec: &mut impl Record,
) -> Result<simulate::Run<()>, Error> {
    let out = (!quiet).then_some(crate::output::stdout::Report);
    let mut pacer = Pacer::new(speed, &simulate::channel_meta(compiled), out, stop.clone());
    let run = simulate::record(compiled, setup, rec, &mut pacer)?;
    let pace = pacer.finish();
    if let Some(achieved) = pace.behind {
        errln!(
            "warning: --realtime={speed}: the computation cannot keep up; it runs at {achieved:.3}× real time"
        );
    }
    if pace.stopped {
        errln!(
            "stopped at {} s of machine time by a signal (Ctrl-C, SIGTERM); the outputs hold the run so far",
            crate::number::format_time(pace.machine)
        );
    }
    Ok(run)
}

/// What the arguments ask for, with the pots set once.
fn request(a: &RunArgs, pots: Vec<(String, f64)>) -> Result<Request, Error> {
    let schedule = match (&a.modes, &a.repop) {
        (Some(m), _) => Some(schedule::parse(schedule::Flag::Modes, m)?),
        (_, Some(r)) => Some(schedule::parse(schedule::Flag::Repop, r)?),
        _ => None,
    };
    Ok(Request {
        pots,
        time: a.time,
        dt: a.dt,
        interval: a.interval,
        method: a.method.map(Method::from),
        timescale: a.timescale,
        overload: a.overload.map(Into::into),
        schedule,
    })
}

/// A run that did not complete, as an error naming the amplifier and the time.
fn divergence<T>(run: &simulate::Run<T>, compiled: &Compiled) -> Option<Error> {
    match run.report.outcome {
        Outcome::Completed => None,
        Outcome::Diverged { monitor, t } => Some(Error::Diverged(format!(
            "the run diverged: amplifier {} went non-finite or beyond {:e} V at t = {} s; \
             the trace up to that time is kept. Check the patch for a positive feedback loop, \
             or try a smaller --dt",
            compiled.amplifiers.get(monitor).map_or("?", String::as_str),
            1e6 * compiled.program.overload,
            crate::number::format_time(t)
        ))),
        Outcome::Halted { .. } => Some(Error::Diverged(format!(
            "{} (--overload halt); the trace up to that time is kept",
            run.halt(compiled).unwrap_or_default()
        ))),
    }
}

/// Refuses a schedule that runs until stopped: only a real-time run can be stopped.
fn bounded(setup: &Setup) -> Result<(), Error> {
    match setup.schedule().filter(|s| s.endless()) {
        Some(sch) => Err(Error::Input(format!(
            "the schedule ({}) runs until stopped, and only a real-time run (--realtime) can be \
             stopped; give rep-op a count, e.g. count=50",
            sch.describe()
        ))),
        None => Ok(()),
    }
}

/// Rejects what a mode schedule cannot be combined with, before anything runs.
fn check_schedule(compiled: &Compiled, s: &Request, swept: bool, a: &RunArgs) -> Result<(), Error> {
    let Some(sch) = s.schedule.as_ref().or(compiled.graph.run.schedule.as_ref()) else {
        return Ok(());
    };
    let repop = matches!(sch, Schedule::RepOp { .. });
    if repop && swept {
        return Err(Error::Input(
            "rep-op repeats one setting; give every --pot a single value (or run the list without rep-op)".into(),
        ));
    }
    if a.measure && (repop || sch.resets_after_op()) {
        return Err(Error::Input(format!(
            "--measure measures one transient; the schedule ({}) restarts the problem",
            sch.describe()
        )));
    }
    if a.expect.is_some() && (repop || sch.resets_after_op()) {
        return Err(Error::Input(format!(
            "--expect compares a trace whose time only moves forward; the schedule ({}) restarts the problem",
            sch.describe()
        )));
    }
    Ok(())
}

/// Warns before the run when the step is numerically unstable for a linear patch.
fn warn_unstable_step(compiled: &mut Compiled, setup: &Setup) -> Result<(), Error> {
    use crate::analysis::{linear::linearise, step};
    if compiled.program.n_states > step::MAX_STATES {
        return Ok(());
    }
    setup.apply(compiled)?;
    let config = setup.config();
    let model = linearise(compiled)?;
    match step::check(&model, config.method, config.dt) {
        step::Verdict::Stable => {}
        step::Verdict::Unstable { largest, mode } => errln!(
            "warning: dt = {} s is unstable for this patch with {}: the mode λ = {:.4}{:+.4}j 1/s would grow \
             numerically; the largest stable step is {} s",
            config.dt,
            config.method,
            mode.re,
            mode.im,
            crate::number::format_time(largest)
        ),
        step::Verdict::Unchecked { bound, reason } => errln!(
            "warning: dt = {} s may be unstable for this patch with {}: {reason}; every mode has \
             |λ| ≤ {bound:.4} 1/s (Gershgorin), and not every step·λ of that size lies in the \
             method's stability region",
            config.dt, config.method,
        ),
    }
    Ok(())
}

fn report_measures(
    a: &RunArgs,
    compiled: &Compiled,
    plan: &Runs,
    values: &[Option<f64>],
    runs: &[simulate::Run<()>],
    columns: &[Columns],
    title: &str,
) -> Result<(), Error> {
    // The transient starts at the first source discontinuity (the input step), else at 0.
    let start = compiled.program.breakpoints.first().copied().unwrap_or(0.0);
    let all = &compiled.graph.channels;
    let index = |name: &str| all.iter().position(|c| c.name == name);
    let channels: Vec<&str> = all
        .iter()
        .map(|c| c.name.as_str())
        .filter(|c| a.measure_channel.as_deref().is_none_or(|m| m == *c))
        .collect();
    let pot = plan.name().unwrap_or("setting");
    let by_param = plan.by_param();
    // measures[channel][run]
    let mut table: Vec<Vec<Option<Measures>>> = Vec::new();
    for ch in &channels {
        table.push(
            runs.iter()
                .zip(columns)
                .map(|(r, kept)| {
                    let x = index(ch).and_then(|i| kept.column(i))?;
                    let reference = a
                        .reference
                        .as_deref()
                        .and_then(index)
                        .and_then(|i| r.tally.stats(i))
                        .map(|s| s.last);
                    measure(&kept.time, x, start, reference)
                })
                .collect(),
        );
    }
    // Eq. 41 normalises by the control-off run, the setting 0 of the swept pot: without it
    // there is nothing to compare with.
    let base = values.iter().position(|v| *v == Some(0.0));
    let fmt =
        |v: Option<f64>, p: usize| v.map_or("—".to_string(), |x| format!("{x:.prec$}", prec = p));
    outln!(
        "transient measures from t = {} s:",
        crate::number::format_time(start)
    );
    outln!(
        "  {:<12}{:>9}{:>12}{:>12}{:>11}{:>13}{:>9}{:>12}",
        "channel",
        pot,
        "peak",
        "steady",
        "overshoot",
        "t_half (s)",
        "Δ",
        "settle (s)"
    );
    let mut rows = Vec::new();
    for (ch, ms) in channels.iter().zip(&table) {
        let t0 = base.and_then(|b| ms[b]).and_then(|m| m.half_time);
        for (v, m) in values.iter().zip(ms) {
            let Some(m) = m else { continue };
            let delta = match (m.half_time, t0) {
                (Some(t), Some(t0)) if t0 > 0.0 => Some(t / t0),
                _ => None,
            };
            let half = match m.half_time {
                Some(t) if m.half_extrapolated => format!("{t:.4}*"),
                other => fmt(other, 4),
            };
            outln!(
                "  {:<12}{:>9}{:>12.5}{:>12}{:>11}{:>13}{:>9}{:>12}",
                ch,
                v.map_or("—".into(), |v| match by_param {
                    true => crate::number::g(v),
                    false => format!("{v:.4}"),
                }),
                m.peak,
                m.steady.map_or("not settled".into(), |l| format!("{l:.5}")),
                fmt(m.overshoot, 4),
                half,
                fmt(delta, 3),
                fmt(m.settling_time, 3)
            );
            rows.push((ch.to_string(), *v, *m, delta));
        }
    }
    if rows.iter().any(|r| r.2.steady.is_none()) {
        outln!(
            "  not settled: the last quarter of the run is not within 2 % of the final value (run longer)"
        );
    }
    if rows.iter().any(|r| r.2.half_extrapolated) {
        outln!("  * extrapolated from the decay rate of the swings: the run ended before the amplitude halved");
    }
    if let Some(p) = &a.measure_csv {
        csv::write_measures(p, pot, &rows)?;
    }
    if let Some(p) = &a.measure_plot {
        let ch = channels[0];
        // Against what the pot stands for when the patch says (k_c = 100 · Q15).
        let meaning = crate::output::legend::meaning(compiled.pot(pot));
        let (axis, factor) = match meaning {
            Some((name, f)) => (format!("{name} (= {} · {pot})", crate::number::g(f)), f),
            None => (pot.to_string(), 1.0),
        };
        let pts: Vec<(f64, Option<f64>, Option<f64>)> = rows
            .iter()
            .filter(|r| r.0 == ch)
            .filter_map(|r| r.1.map(|v| (v * factor, r.2.overshoot, r.3)))
            .collect();
        chart::measures(
            p,
            &format!("{title}: transient measures of {ch}"),
            &axis,
            &pts,
        )?;
    }
    Ok(())
}

fn expect(golden: &Path, cmp: Comparison, tol: f64) -> Result<i32, Error> {
    outln!(
        "comparison with {} (tolerance {} of each channel's peak):",
        golden.display(),
        tol
    );
    for p in &cmp.problems {
        outln!("  FAIL  {p}");
    }
    for d in &cmp.deviations {
        outln!(
            "  {}  {:<14} worst deviation {:.4e} at t = {} s ({:.3e} of peak {:.4e})",
            if d.passed { "ok  " } else { "FAIL" },
            d.channel,
            d.worst,
            crate::number::format_time(d.at),
            if d.peak > 0.0 {
                d.worst / d.peak
            } else {
                d.worst
            },
            d.peak
        );
    }
    if cmp.passed() {
        Ok(0)
    } else {
        errln!(
            "error: the run differs from {} beyond the tolerance",
            golden.display()
        );
        Ok(1)
    }
}
