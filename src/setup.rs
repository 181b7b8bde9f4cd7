//! The user's settings resolved once against a compiled patch: pots by parameter slot, the
//! timing checked, the method, schedule and overload policy chosen. Every command and analysis
//! takes a [`Setup`] (or, for an analysis of the model alone, its [`Pots`]) instead of names
//! and options, and every rule on a setting lives here, once.
//!
//! Errors are [`SetupError`]s: data naming the quantity and where its value came from
//! ([`Origin`]), never a command-line flag; the CLI words them with its flags, `check` locates
//! the patch's own.

use crate::compiler::Compiled;
use crate::diagnostic::Diagnostic;
use crate::modes::Schedule;
use crate::number::g;
use crate::solver::{Method, Overload, RunConfig};
use crate::span::Span;
use crate::suggest::did_you_mean;
use std::fmt;

/// What the user asked for (plain data); `None` keeps the patch's own `run` settings.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Request {
    /// Pot settings by pot ID, applied in order.
    pub pots: Vec<(String, f64)>,
    /// Machine seconds to run; with a mode schedule it must equal the schedule's total.
    pub time: Option<f64>,
    /// Integration step in machine seconds.
    pub dt: Option<f64>,
    /// Recording interval in machine seconds (rounded to whole steps).
    pub interval: Option<f64>,
    /// Integration method.
    pub method: Option<Method>,
    /// Global time scale (every integrator × K); `None` keeps the patch's `run timescale=`.
    pub timescale: Option<f64>,
    /// A mode sequence or rep-op replacing the patch's `modes`/`repop` line.
    pub schedule: Option<Schedule>,
    /// Overload policy (default: the patch's `run overload=`, else warn).
    pub overload: Option<Overload>,
}

/// Which pot settings are accepted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PotRange {
    /// 0..1, what a real pot reaches.
    Machine,
    /// Any finite setting (analyses beyond the machine, `roots --unbounded`).
    Unbounded,
}

impl PotRange {
    fn admits(self, v: f64) -> bool {
        match self {
            PotRange::Machine => (0.0..=1.0).contains(&v),
            PotRange::Unbounded => v.is_finite(),
        }
    }
}

/// A setting a [`SetupError`] is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// The run's length.
    Time,
    /// The integration step.
    Dt,
    /// The recording interval.
    Interval,
    /// The time scale K.
    Timescale,
    /// A pot setting.
    Pot,
}

/// Where a value came from: the request, or the patch (at this span).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Origin {
    /// The request (the caller's own words for it).
    Request,
    /// A `run` or `machine` line of the patch, at this span.
    Patch(Span),
}

/// What a step must fit in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepLimit {
    /// The whole run, of this many seconds.
    Run(f64),
    /// The shortest OP segment of the schedule, of this many seconds.
    OpSegment(f64),
    /// A delay of this many seconds (the step must be at most half of it).
    Delay(f64),
}

/// A setting that cannot be used, one variant per rule.
#[derive(Clone, Debug, PartialEq)]
pub enum SetupError {
    /// No pot of this ID; `hint` is a did-you-mean, `known` the patch's pots.
    UnknownPot {
        /// The ID asked for.
        id: String,
        /// A pot of a similar ID, if there is one.
        hint: Option<String>,
        /// Every pot ID of the patch.
        known: Vec<String>,
    },
    /// A pot setting outside the range the caller accepts.
    PotOutOfRange {
        /// The pot's ID.
        id: String,
        /// The setting asked for.
        value: f64,
        /// The range it is outside of.
        range: PotRange,
    },
    /// A time, step, interval or time scale that is not a positive number.
    NotPositive {
        /// Which setting.
        what: Quantity,
        /// Its value.
        value: f64,
    },
    /// A step longer than the run, the shortest OP segment, or half of a delay.
    StepTooLong {
        /// The step.
        dt: f64,
        /// What it must fit in.
        limit: StepLimit,
        /// Where the step was set.
        origin: Origin,
    },
    /// More than 10⁹ steps.
    TooManySteps {
        /// The run's length.
        time: f64,
        /// The step.
        dt: f64,
    },
    /// A requested time that differs from the schedule's total.
    TimeVsSchedule {
        /// The time asked for.
        time: f64,
        /// The schedule, as written.
        schedule: String,
        /// Its total.
        total: f64,
    },
    /// A requested time with a schedule that runs until stopped.
    TimeWithEndless {
        /// The time asked for.
        time: f64,
        /// The schedule, as written.
        schedule: String,
    },
    /// The exact method asked of a patch it does not apply to.
    NotExact {
        /// The element that makes it inexact, if one does.
        span: Option<Span>,
        /// Why, in full.
        reason: String,
    },
    /// An algebraic loop with loop gain 1 at these settings.
    SingularLoop {
        /// The loop's elements, in order around it.
        path: String,
    },
}

impl SetupError {
    /// Where the offending value came from.
    pub fn origin(&self) -> Origin {
        match self {
            SetupError::StepTooLong { origin, .. } => *origin,
            SetupError::NotExact {
                span: Some(span), ..
            } => Origin::Patch(*span),
            _ => Origin::Request,
        }
    }

    /// The message, each setting named by `name` (the CLI passes its flags). A step the patch
    /// set is "the patch's dt" whatever `name` says.
    pub fn describe(&self, name: &dyn Fn(Quantity) -> &'static str) -> String {
        let n = name;
        match self {
            SetupError::UnknownPot { id, hint, known } => format!(
                "{}: this patch has no pot `{id}`{}; its pots are: {}",
                n(Quantity::Pot),
                hint.as_ref().map(|h| format!(" ({h})")).unwrap_or_default(),
                if known.is_empty() {
                    "(none)".to_string()
                } else {
                    known.join(", ")
                }
            ),
            SetupError::PotOutOfRange { id, value, range } => match range {
                PotRange::Machine => format!(
                    "{} {id}={}: a pot setting must be between 0.0000 and 1.0000",
                    n(Quantity::Pot),
                    g(*value)
                ),
                PotRange::Unbounded => format!(
                    "{} {id}={}: a pot setting must be a finite number",
                    n(Quantity::Pot),
                    g(*value)
                ),
            },
            SetupError::NotPositive {
                what: Quantity::Timescale,
                value,
            } => format!(
                "{} {}: the time scale must be a positive number (problem seconds per machine second)",
                n(Quantity::Timescale),
                g(*value)
            ),
            SetupError::NotPositive { what, value } => format!(
                "{} must be a positive number of seconds, not {}",
                n(*what),
                g(*value)
            ),
            SetupError::StepTooLong { dt, limit, origin } => {
                let dt_is = match origin {
                    Origin::Request => n(Quantity::Dt),
                    Origin::Patch(_) => "the patch's dt",
                };
                match limit {
                    StepLimit::Run(t) => format!(
                        "{dt_is} {} is longer than the run ({} s); make the step smaller than the run",
                        g(*dt),
                        g(*t)
                    ),
                    StepLimit::OpSegment(op) => format!(
                        "{dt_is} {} is longer than the shortest OP segment ({} s); make the step smaller than it",
                        g(*dt),
                        g(*op)
                    ),
                    StepLimit::Delay(d) => format!(
                        "a delay of {} s needs a step of at most {} s (half the delay); {dt_is} is {} s",
                        g(*d),
                        g(d / 2.0),
                        g(*dt),
                    ),
                }
            }
            SetupError::TooManySteps { time, dt } => format!(
                "{} {} at {} {} would take {:.3e} steps; the limit is 1e9",
                n(Quantity::Time),
                g(*time),
                n(Quantity::Dt),
                g(*dt),
                time / dt
            ),
            SetupError::TimeVsSchedule {
                time,
                schedule,
                total,
            } => format!(
                "{t} {} conflicts with the mode schedule ({schedule}), which runs {} s of machine time; \
                 leave out {t} or make them agree",
                g(*time),
                crate::number::format_time(*total),
                t = n(Quantity::Time),
            ),
            SetupError::TimeWithEndless { time, schedule } => format!(
                "{} {}: the schedule ({schedule}) runs until stopped; give rep-op a count instead",
                n(Quantity::Time),
                g(*time)
            ),
            SetupError::NotExact { reason, .. } => reason.clone(),
            SetupError::SingularLoop { path } => format!(
                "the algebraic loop {path} has no unique solution at these pot settings (its loop gain is 1)"
            ),
        }
    }

    /// A located `bad-timing` diagnostic, for an error whose value the patch set.
    pub fn diagnostic(&self) -> Option<Diagnostic> {
        let Origin::Patch(span) = self.origin() else {
            return None;
        };
        if let SetupError::NotExact { .. } = self {
            return Some(
                Diagnostic::error(crate::code::Code::BadValue, span, self.to_string())
                    .with_hint(EXACT_HINT),
            );
        }
        Some(
            Diagnostic::error(crate::code::Code::BadTiming, span, self.to_string())
                .with_hint("give a smaller `dt=` on the `run` line"),
        )
    }
}

/// The library's own words for the settings.
fn plain(q: Quantity) -> &'static str {
    match q {
        Quantity::Time => "time",
        Quantity::Dt => "dt",
        Quantity::Interval => "interval",
        Quantity::Timescale => "timescale",
        Quantity::Pot => "pot",
    }
}

impl fmt::Display for SetupError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.describe(&plain))
    }
}

impl std::error::Error for SetupError {}

/// A pot of the patch, resolved: its index in `Compiled::pots` of the patch it was found in
/// (only [`PotSlot::find`] makes one).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PotSlot(usize);

impl PotSlot {
    /// The one lookup of a pot by its ID.
    pub fn find(compiled: &Compiled, id: &str) -> Result<PotSlot, SetupError> {
        if let Some(i) = compiled.pots.iter().position(|p| p.id == id) {
            return Ok(PotSlot(i));
        }
        let known: Vec<String> = compiled.pots.iter().map(|p| p.id.clone()).collect();
        Err(SetupError::UnknownPot {
            id: id.to_string(),
            hint: did_you_mean(id, known.iter().map(String::as_str)),
            known,
        })
    }

    /// The pot's ID.
    pub fn id(self, compiled: &Compiled) -> &str {
        &compiled.pots[self.0].id
    }
}

/// The pot settings (by slot, under a range policy) and the global time scale: everything an
/// analysis of the model needs.
#[derive(Clone, Debug, PartialEq)]
pub struct Pots {
    slots: Vec<(PotSlot, f64)>,
    /// The settings asked for that the machine's dials rounded (`Compiled::dial`).
    asked: Vec<(PotSlot, f64)>,
    range: PotRange,
    timescale: f64,
}

impl Pots {
    /// Resolves `request.pots` and `request.timescale` against the patch.
    pub fn new(
        compiled: &Compiled,
        request: &Request,
        range: PotRange,
    ) -> Result<Pots, SetupError> {
        let mut pots = Pots {
            slots: Vec::with_capacity(request.pots.len()),
            asked: Vec::new(),
            range,
            timescale: 1.0,
        };
        // A requested setting is set as the dial holds it (an analysis varying one setting
        // through `with` keeps its values whole).
        for (id, v) in &request.pots {
            let slot = PotSlot::find(compiled, id)?;
            pots = pots.with(slot, *v, compiled)?;
            let set = compiled.dial(*v);
            if set != *v {
                if let Some(last) = pots.slots.last_mut() {
                    last.1 = set;
                }
                pots.asked.push((slot, *v));
            }
        }
        let k = request.timescale.unwrap_or(compiled.graph.run.timescale);
        if !(k.is_finite() && k > 0.0) {
            return Err(SetupError::NotPositive {
                what: Quantity::Timescale,
                value: k,
            });
        }
        pots.timescale = k;
        Ok(pots)
    }

    /// These settings, later ones ([`Pots::with`]) checked under `range` (`roots --unbounded`
    /// varies one pot beyond 0..1 while the others stay real settings).
    pub fn under(self, range: PotRange) -> Pots {
        Pots { range, ..self }
    }

    /// These settings with `slot` at `value` (checked against the range policy).
    pub fn with(&self, slot: PotSlot, value: f64, compiled: &Compiled) -> Result<Pots, SetupError> {
        if !self.range.admits(value) {
            return Err(SetupError::PotOutOfRange {
                id: slot.id(compiled).to_string(),
                value,
                range: self.range,
            });
        }
        let mut pots = self.clone();
        pots.slots.retain(|(s, _)| *s != slot);
        pots.asked.retain(|(s, _)| *s != slot);
        pots.slots.push((slot, value));
        Ok(pots)
    }

    /// Each pot whose dial rounded the setting asked for, and that setting: from these
    /// settings, or the patch's own for a pot they leave as patched.
    pub fn asked(&self, compiled: &Compiled) -> Vec<(String, f64)> {
        compiled
            .pots
            .iter()
            .enumerate()
            .filter_map(|(i, p)| {
                let given = self.slots.iter().any(|(s, _)| s.0 == i);
                let asked = match given {
                    true => self.asked.iter().find(|(s, _)| s.0 == i).map(|a| a.1),
                    false => p.asked,
                };
                asked.map(|a| (p.id.clone(), a))
            })
            .collect()
    }

    /// Writes the settings into the program's parameter slots, applies the time scale and
    /// prepares the program; pots not set keep their current settings.
    pub fn apply(&self, compiled: &mut Compiled) -> Result<(), SetupError> {
        for &(PotSlot(i), v) in &self.slots {
            let param = compiled.pots[i].param;
            compiled.program.params[param] = v;
        }
        compiled.set_timescale(self.timescale);
        compiled.prepare()
    }

    /// The time scale K the pots were resolved under.
    pub fn timescale(&self) -> f64 {
        self.timescale
    }
}

/// Everything a run needs, resolved and checked (see [`Setup::new`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    pots: Pots,
    config: RunConfig,
    warnings: Vec<String>,
    schedule: Option<Schedule>,
    overload: Overload,
}

impl Setup {
    /// Resolves `request` against the patch's own `run` settings and checks every rule: the
    /// time, step and interval positive; the step no longer than the run, the shortest OP
    /// segment or half of any delay; at most 1e9 steps; a time that agrees with the schedule;
    /// then the pots and the time scale.
    pub fn new(
        compiled: &Compiled,
        request: &Request,
        range: PotRange,
    ) -> Result<Setup, SetupError> {
        Setup::resolve(compiled, request, range, Scope::Run)
    }

    /// As [`Setup::new`] for an analysis that steps the patch for durations of its own (a sine
    /// sweep's points): the step's own rules (positive, at most half of any delay) hold, the
    /// run's length and schedule are not checked, and `config().time` is the patch's.
    pub fn stepping(
        compiled: &Compiled,
        request: &Request,
        range: PotRange,
    ) -> Result<Setup, SetupError> {
        Setup::resolve(compiled, request, range, Scope::Step)
    }

    fn resolve(
        compiled: &Compiled,
        request: &Request,
        range: PotRange,
        scope: Scope,
    ) -> Result<Setup, SetupError> {
        let schedule = request
            .schedule
            .as_ref()
            .or(compiled.graph.run.schedule.as_ref());
        let (config, warnings) = match scope {
            Scope::Run => timing(compiled, request, schedule)?,
            Scope::Step => {
                let dt = positive(Quantity::Dt, request.dt.unwrap_or(compiled.graph.run.dt))?;
                delay_rule(compiled, request, dt)?;
                let config = RunConfig {
                    time: compiled.graph.run.time,
                    dt,
                    every: 1,
                    method: request.method.unwrap_or(compiled.graph.run.method),
                };
                (config, Vec::new())
            }
        };
        let overload = request.overload.unwrap_or(compiled.graph.run.overload);
        if config.method == Method::Exact {
            exact_rule(compiled, overload, config.dt)?;
        }
        let pots = Pots::new(compiled, request, range)?;
        Ok(Setup {
            pots,
            config,
            warnings,
            schedule: schedule.cloned(),
            overload,
        })
    }

    /// Sets the pots and the time scale and prepares the program (see [`Pots::apply`]).
    pub fn apply(&self, compiled: &mut Compiled) -> Result<(), SetupError> {
        self.pots.apply(compiled)
    }

    /// The pot settings, resolved and checked.
    pub fn pots(&self) -> &Pots {
        &self.pots
    }

    /// Time, step, recording interval (in steps) and method.
    pub fn config(&self) -> &RunConfig {
        &self.config
    }

    /// What the settings adjusted (an interval rounded to whole steps).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The schedule in effect: the request's, else the patch's.
    pub fn schedule(&self) -> Option<&Schedule> {
        self.schedule.as_ref()
    }

    /// The overload policy: the request's, else the patch's, else warn.
    pub fn overload(&self) -> Overload {
        self.overload
    }
}

/// Which timing rules a setup is held to.
#[derive(Clone, Copy, PartialEq)]
enum Scope {
    /// A run of the patch: every rule.
    Run,
    /// Steps of the patch's own length: the step's rules only.
    Step,
}

/// Where a step came from: the request, or the patch's `run` line.
fn step_origin(compiled: &Compiled, s: &Request) -> Origin {
    match s.dt {
        Some(_) => Origin::Request,
        None => Origin::Patch(compiled.graph.timing_span.unwrap_or_default()),
    }
}

/// How to go on when the exact method does not apply.
pub const EXACT_HINT: &str =
    "`--method exact` applies to linear time-invariant patches; use rk4 (the default) here";

/// `--method exact` needs a patch whose step folds (`solver::exact`): linear time-invariant
/// elements only, sources that are outputs of linear generators (not noise), the `warn`
/// overload policy (clip and halt switch the patch at located overloads), and at least about
/// two steps per period of every sine.
fn exact_rule(compiled: &Compiled, overload: Overload, dt: f64) -> Result<(), SetupError> {
    use crate::elements::Kind;
    let lti = |k: Kind| {
        matches!(
            k,
            Kind::Integrator
                | Kind::Summer
                | Kind::Inverter
                | Kind::Lead
                | Kind::Pot
                | Kind::Sine
                | Kind::Step
                | Kind::Ramp
        )
    };
    let graph = &compiled.graph;
    if let Some((el, span)) = graph
        .elements
        .iter()
        .zip(&graph.spans)
        .find(|(el, _)| !lti(el.kind))
    {
        let what = match el.kind {
            Kind::Noise => "its output is not that of a linear generator",
            Kind::Delay => "a delay line has no finite state",
            _ => "it is not linear time-invariant",
        };
        return Err(SetupError::NotExact {
            span: Some(*span),
            reason: format!(
                "--method exact: {} {} makes the patch inexact: {what}",
                el.kind.spec().keyword,
                el.id
            ),
        });
    }
    if overload != Overload::Warn {
        return Err(SetupError::NotExact {
            span: None,
            reason: "--method exact needs the `warn` overload policy: clip and halt switch the \
                     patch at the overloads they locate"
                .into(),
        });
    }
    let p = &compiled.program;
    if !p.folds_its_step() {
        return Err(SetupError::NotExact {
            span: graph.timing_span,
            reason: format!(
                "--method exact: the patch does not fold into one linear step (limited \
                 integrators, or more than {} states and sources)",
                crate::program::KERNEL_MAX
            ),
        });
    }
    for (id, op) in &compiled.sources {
        let crate::program::Op::Source { source, .. } = p.ops[*op] else {
            continue;
        };
        let crate::program::Source::Sine { omega, .. } = p.sources[source as usize] else {
            continue;
        };
        if 0.5 * omega.abs() * dt > crate::solver::MAX_HALF_TURN {
            let span = graph
                .elements
                .iter()
                .position(|el| &el.id == id)
                .map(|i| graph.spans[i]);
            return Err(SetupError::NotExact {
                span,
                reason: format!(
                    "--method exact: sine {id} of {} rad/s takes fewer than about two steps of {} s per period",
                    g(omega.abs()),
                    g(dt)
                ),
            });
        }
    }
    Ok(())
}

/// A delay reads its history at t − time, which must lie before the current step.
fn delay_rule(compiled: &Compiled, s: &Request, dt: f64) -> Result<(), SetupError> {
    match compiled.program.delays.iter().find(|d| d.time < 2.0 * dt) {
        Some(d) => Err(SetupError::StepTooLong {
            dt,
            limit: StepLimit::Delay(d.time),
            origin: step_origin(compiled, s),
        }),
        None => Ok(()),
    }
}

fn positive(what: Quantity, v: f64) -> Result<f64, SetupError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(SetupError::NotPositive { what, value: v })
    }
}

/// The timing rules: the run's config, and any warnings.
fn timing(
    compiled: &Compiled,
    s: &Request,
    schedule: Option<&Schedule>,
) -> Result<(RunConfig, Vec<String>), SetupError> {
    let d = &compiled.graph.run;
    let time = match (schedule, s.time) {
        (None, t) => positive(Quantity::Time, t.unwrap_or(d.time))?,
        (Some(sch), Some(t)) if sch.endless() => {
            return Err(SetupError::TimeWithEndless {
                time: t,
                schedule: sch.describe(),
            })
        }
        (Some(sch), Some(t)) if (t - sch.total()).abs() > 1e-9 * sch.total() => {
            return Err(SetupError::TimeVsSchedule {
                time: t,
                schedule: sch.describe(),
                total: sch.total(),
            })
        }
        (Some(sch), _) => sch.total(),
    };
    let dt = positive(Quantity::Dt, s.dt.unwrap_or(d.dt))?;
    // A step the patch itself sets is the patch's error, located at its `run` line.
    let origin = step_origin(compiled, s);
    let too_long = |limit| SetupError::StepTooLong { dt, limit, origin };
    if dt > time {
        return Err(too_long(StepLimit::Run(time)));
    }
    if let Some(op) = schedule.map(Schedule::shortest_op).filter(|&op| dt > op) {
        return Err(too_long(StepLimit::OpSegment(op)));
    }
    delay_rule(compiled, s, dt)?;
    // An endless rep-op is bounded by its repetitions, each checked here.
    let bounded = match schedule {
        Some(Schedule::RepOp { op, ic, .. }) if time.is_infinite() => op + ic,
        _ => time,
    };
    if bounded / dt > 1e9 {
        return Err(SetupError::TooManySteps { time: bounded, dt });
    }
    let mut warnings = Vec::new();
    let interval = positive(Quantity::Interval, s.interval.or(d.interval).unwrap_or(dt))?;
    let ratio = interval / dt;
    let every = ratio.round().max(1.0);
    if (ratio - every).abs() > 1e-6 * ratio {
        warnings.push(format!(
            "output interval {} s is not a multiple of dt {} s; recording every {} s instead",
            g(interval),
            g(dt),
            g(every * dt)
        ));
    }
    Ok((
        RunConfig {
            time,
            dt,
            every: every as usize,
            method: s.method.unwrap_or(d.method),
        },
        warnings,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compiler::compile;
    use crate::source::SourceFile;

    fn compiled(src: &str) -> Compiled {
        compile(&SourceFile::new("t.patch", src)).unwrap()
    }

    /// A run of 3 ms and a delay of 10 ms: a step of at most 5 ms for the delay.
    const DELAY: &str = "run time=0.003 dt=1e-3\nsine F01 amplitude=10 freq=1\n\
                         delay T01 time=0.01 <- F01\nrecord y <- T01\n";

    fn dt(v: f64, time: Option<f64>) -> Request {
        Request {
            dt: Some(v),
            time,
            ..Request::default()
        }
    }

    #[test]
    fn a_run_and_a_sweep_share_the_step_rules_but_only_a_run_is_bounded_by_its_length() {
        let c = compiled(DELAY);
        for resolve in [Setup::new, Setup::stepping] {
            assert_eq!(
                resolve(&c, &dt(0.02, Some(1.0)), PotRange::Machine),
                Err(SetupError::StepTooLong {
                    dt: 0.02,
                    limit: StepLimit::Delay(0.01),
                    origin: Origin::Request
                })
            );
            assert_eq!(
                resolve(&c, &dt(0.0, None), PotRange::Machine),
                Err(SetupError::NotPositive {
                    what: Quantity::Dt,
                    value: 0.0
                })
            );
        }
        // 4 ms fits the delay; it is longer than the 3 ms run, which bounds only a run.
        assert_eq!(
            Setup::new(&c, &dt(0.004, None), PotRange::Machine),
            Err(SetupError::StepTooLong {
                dt: 0.004,
                limit: StepLimit::Run(0.003),
                origin: Origin::Request
            })
        );
        let sweep = Setup::stepping(&c, &dt(0.004, None), PotRange::Machine).unwrap();
        assert_eq!(sweep.config().dt, 0.004);
    }

    #[test]
    fn the_patchs_own_step_is_located_at_its_run_line() {
        let c = compiled(&DELAY.replace("dt=1e-3", "dt=6e-3").replace("0.003", "1"));
        let e = Setup::stepping(&c, &Request::default(), PotRange::Machine).unwrap_err();
        let Origin::Patch(span) = e.origin() else {
            panic!("{e:?}")
        };
        assert_eq!(span.start, 0);
        let d = e.diagnostic().unwrap();
        assert_eq!(
            d.message,
            "a delay of 0.01 s needs a step of at most 0.005 s (half the delay); the patch's dt is 0.006 s"
        );
    }

    #[test]
    fn pots_resolve_once_under_their_range_policy() {
        let c = compiled("integrator A01 ic=1 <- Q01\npot Q01 0.5 <- A01\nrecord x <- A01\n");
        let q01 = PotSlot::find(&c, "Q01").unwrap();
        assert_eq!(q01.id(&c), "Q01");
        let machine = Pots::new(&c, &Request::default(), PotRange::Machine).unwrap();
        assert!(matches!(
            machine.with(q01, 1.5, &c),
            Err(SetupError::PotOutOfRange { value, .. }) if value == 1.5
        ));
        let unbounded = Pots::new(&c, &Request::default(), PotRange::Unbounded).unwrap();
        let mut set = c.clone();
        unbounded
            .with(q01, 1.5, &c)
            .unwrap()
            .apply(&mut set)
            .unwrap();
        assert_eq!(set.program.params[c.pots[0].param], 1.5);
        assert!(unbounded.with(q01, f64::NAN, &c).is_err());
        // The library's words name no flag.
        let e = Pots::new(
            &c,
            &Request {
                pots: vec![("Q0l".into(), 0.5)],
                ..Request::default()
            },
            PotRange::Machine,
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "pot: this patch has no pot `Q0l` (did you mean `Q01`?); its pots are: Q01"
        );
    }
}
