//! Sine sweeps (`analog freq`): drive the patch's sine generator at each frequency, run
//! until the response is periodic, and measure gain and phase over whole cycles.
//!
//! The measurement is the one the machine's operator made, done exactly (docs/freq.md):
//!
//! - **Step.** One period is a whole number of steps: `dt' = P / max(⌈P/dt⌉, 32)`, with `dt`
//!   the patch's step or `--dt`. Long periods are recorded every `k` steps, `k` chosen so
//!   that a period is still a whole number (64 to 127) of samples.
//! - **DFT.** A [`Sink`] correlates both channels with `e^{−iωt}` (a single-bin DFT) over
//!   *blocks* of whole cycles (at least [`MIN_CYCLES`] and [`MIN_BLOCK`] seconds), each block
//!   weighted by a Hann window. Over whole cycles a steady sinusoid gives the same sum in
//!   every block and a DC level gives nothing; every transient mode λ adds a term `c·q^b`
//!   to block `b`, with `q = e^{(λ − iω)·T_block}`, and the window keeps the terms of modes
//!   away from the drive frequency small.
//! - **Settling.** With `r_b` the block ratio (output over input) and `Δ_b = r_b − r_{b−1}`,
//!   a geometric transient of ratio `q` per block still owes `|Δ_b|·|q/(1−q)|` to the
//!   measured value. The rule takes for `|q/(1−q)|` the largest of: the last two measured
//!   ratios `Δ_b/Δ_{b−1}`, and every mode of the patch's linear model ([`linearise`]) at
//!   this frequency and block length; and for `|Δ_b|` the largest of the last four. A
//!   lightly damped mode (q near 1) is thus never mistaken for a settled one, and a point
//!   it barely reaches is not held to its pace. The point has settled when that estimate,
//!   relative to `|r_b|`, is below [`TOLERANCE`] for [`PASSES`] consecutive blocks; the sink
//!   then says `done()` and the run stops. The reported ratio is the last block's.
//! - **Cap.** No point runs longer than 1.5 times the time for the slowest mode to decay by
//!   10⁻⁶ (bounded to 10 – 2000 s, and at least [`MIN_BLOCKS`] blocks); a point that did not
//!   settle by then reports its last block and its estimated error.
//!
//! Frequencies run in parallel (rayon); each point clones the program and runs from the
//! patch's own initial state, as the machine did.

use super::linear::{linearise, LinearModel};
use super::{gain_phase, Arg, ArgError, Shorten};
use crate::compiler::Compiled;
use crate::error::Error;
use crate::number::g;
use crate::program::{Program, Source};
use crate::setup::Setup;
use crate::solver::{self, Method, Outcome, RunConfig, Sink};
use nalgebra::Complex;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Relative change of the complex ratio the settling rule accepts.
pub const TOLERANCE: f64 = 1e-5;
/// Consecutive blocks that must pass the rule.
pub const PASSES: usize = 2;
/// Shortest block, in seconds (a block is a whole number of cycles).
pub const MIN_BLOCK: f64 = 1.0;
/// Fewest cycles in a block (the window needs two to keep a DC level out of the bin).
pub const MIN_CYCLES: usize = 2;
/// Fewest blocks a point may be capped at.
pub const MIN_BLOCKS: usize = 12;
/// Fewest integration steps per cycle, whatever `--dt` says.
pub const MIN_STEPS_PER_CYCLE: usize = 32;
/// Bounds of the time cap per point, in seconds.
pub const CAP_BOUNDS: (f64, f64) = (10.0, 2000.0);
/// Most steps one point may take.
const MAX_STEPS: f64 = 1e9;

/// Frequencies of the exact curve a `freq` plot draws: dense enough to be a smooth line
/// whatever the sweep's own points.
pub const CURVE_POINTS: usize = 400;

/// The frequencies of a sweep, validated: `points` from `from` to `to` Hz inclusive.
pub fn frequencies(from: f64, to: f64, points: usize, log: bool) -> Result<Vec<f64>, ArgError> {
    if !(from.is_finite() && from > 0.0) {
        return Err(ArgError::bad(
            Arg::From,
            g(from),
            "the lowest frequency must be a positive number of Hz",
        ));
    }
    if !(to.is_finite() && to > 0.0) {
        return Err(ArgError::bad(
            Arg::To,
            g(to),
            "the highest frequency must be a positive number of Hz",
        ));
    }
    if from > to {
        return Err(ArgError::Reversed { from, to });
    }
    if points == 0 {
        return Err(ArgError::bad(
            Arg::Points,
            0,
            "a sweep needs at least one frequency",
        ));
    }
    if points > 100_000 {
        return Err(ArgError::bad(
            Arg::Points,
            points,
            "at most 100000 frequencies",
        ));
    }
    if points == 1 || from == to {
        return Ok(vec![from; points.min(1)]);
    }
    let k = (points - 1) as f64;
    Ok((0..points)
        .map(|i| {
            let x = i as f64 / k;
            if log {
                from * (to / from).powf(x)
            } else {
                from + (to - from) * x
            }
        })
        .collect())
}

/// A validated sweep: the program to run, the generator to drive and the channels to measure.
pub struct Plan {
    /// Prepared, with every source but the swept generator switched off.
    pub program: Program,
    /// Op index and element ID of the swept sine generator.
    pub source: usize,
    /// Element ID of the swept sine generator.
    pub source_id: String,
    /// Peak volts the generator is driven at.
    pub amplitude: f64,
    /// Probe (recorder channel) indices of the reference and the measured channel.
    pub input: usize,
    /// Probe index of the measured channel.
    pub output: usize,
    /// The nominal step (the patch's or `--dt`); each point shortens it to fit its period.
    pub dt: f64,
    /// The integration method.
    pub method: Method,
    /// Relative tolerance of the settling rule.
    pub tol: f64,
    /// Decay rate (1/s) of the slowest mode that can reach the measurement: 0 when the patch
    /// has undamped modes, ∞ when it has no dynamics at all.
    pub slowest_decay: f64,
    /// The eigenvalues of the linear model that can show in the measurement (all but lone
    /// roots at s = 0).
    pub modes: Vec<Complex<f64>>,
    /// Problem-time cap per point, before rounding up to whole blocks.
    pub cap: f64,
    /// What the plan changed about the patch, to tell the user.
    pub notes: Vec<String>,
    /// Amplifier ID of each overload monitor.
    pub amplifiers: Vec<String>,
    model: LinearModel,
    model_input: usize,
}

/// One measured frequency.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// The frequency, in Hz.
    pub freq_hz: f64,
    /// Output over input, as a complex ratio (gain and phase).
    pub ratio: Complex<f64>,
    /// `|ratio|`.
    pub gain: f64,
    /// In (−180, 180]; [`sweep`] callers unwrap across the sweep.
    pub phase_deg: f64,
    /// Problem seconds run before the point settled (or the cap).
    pub time: f64,
    /// Whether the point settled within the cap.
    pub settled: bool,
    /// Estimated relative error of `ratio` still owed to the transient.
    pub error: f64,
    /// The step used and the steps taken.
    pub dt: f64,
    /// The steps taken.
    pub steps: usize,
    /// Monitors (indices into `Plan::amplifiers`) that exceeded the reference, with their peaks.
    pub overloads: Vec<(usize, f64)>,
}

impl Plan {
    /// Checks the channels and the generator against the patch as `setup` sets it and works
    /// out the caps; the setup's step is the nominal one.
    pub fn new(
        compiled: &Compiled,
        setup: &Setup,
        input: &str,
        output: &str,
        source: Option<&str>,
    ) -> Result<Plan, Error> {
        let mut work = compiled.clone();
        setup.apply(&mut work)?;
        let compiled = &work;
        let model = linearise(compiled)?;
        let in_ch = model.output_index(input, Arg::Input)?;
        let out_ch = model.output_index(output, Arg::Output)?;
        let is_sine = |op: usize| matches!(compiled.program.source(op), Some(Source::Sine { .. }));
        let sines: Vec<&str> = compiled
            .sources
            .iter()
            .filter(|s| is_sine(s.1))
            .map(|s| s.0.as_str())
            .collect();
        let model_input = match source {
            Some(_) => model.input_index(source)?,
            None => match sines.as_slice() {
                [one] => model.input_index(Some(one))?,
                [] => {
                    let others: Vec<&str> = compiled.sources.iter().map(|s| s.0.as_str()).collect();
                    return Err(Error::Input(format!(
                        "the patch has no sine generator to sweep (its sources: {}); add a `sine` element",
                        if others.is_empty() { "none".to_string() } else { others.join(", ") }
                    )));
                }
                several => {
                    return Err(ArgError::Choose {
                        arg: Arg::Source,
                        reason: format!(
                            "the patch has several sine generators ({})",
                            several.join(", ")
                        ),
                    }
                    .into())
                }
            },
        };
        let (source_id, op) = compiled.sources[model_input].clone();
        let Some(&Source::Sine { amplitude, .. }) = compiled.program.source(op) else {
            let kind = compiled.program.source(op).map_or("source", |s| s.name());
            let sines = if sines.is_empty() {
                "(none)".to_string()
            } else {
                sines.join(", ")
            };
            return Err(ArgError::bad(
                Arg::Source,
                &source_id,
                format!("`{source_id}` is a {kind}, not a sine generator; the patch's sine generators are: {sines}"),
            )
            .into());
        };
        let dt = setup.config().dt;
        let reference = compiled.graph.machine.reference;
        let mut notes = Vec::new();
        let amplitude = if amplitude == 0.0 {
            notes.push(format!(
                "the sine generator {source_id} is off in the patch (amplitude 0); driving it at {} V, half the reference",
                0.5 * reference
            ));
            0.5 * reference
        } else {
            amplitude
        };

        let mut program = compiled.program.clone();
        let mut off = Vec::new();
        for (id, i) in &compiled.sources {
            if *i == op {
                continue;
            }
            if program.source_mut(*i).is_some_and(|s| s.silence()) {
                off.push(id.as_str());
            }
        }
        if !off.is_empty() {
            notes.push(format!(
                "switched off the patch's other sources for the sweep: {}",
                off.join(", ")
            ));
        }
        program.breakpoints.clear();
        program
            .prepare()
            .map_err(|e| crate::setup::SetupError::SingularLoop {
                path: crate::compiler::describe_path(&compiled.loops[e.block].path),
            })?;

        // The slowest mode that can show in a DFT over whole cycles: a lone root at s = 0 (a
        // free DC level) cannot, so it is left out.
        let ev = model.eigenvalues()?;
        let tiny = |re: f64, im: f64| re.hypot(im) <= 1e-9;
        let unstable = ev
            .iter()
            .filter(|e| e.is_unstable())
            .map(|e| e.re)
            .fold(f64::NEG_INFINITY, f64::max);
        if unstable.is_finite() {
            return Err(Error::Input(format!(
                "the patch is unstable at these pot settings (an eigenvalue has real part {unstable:.6} 1/s): \
                 its response to a sine grows without bound, so there is no steady state to measure; \
                 `analog linear` shows the eigenvalues"
            )));
        }
        let modes: Vec<Complex<f64>> = ev
            .iter()
            .filter(|e| !tiny(e.re, e.im))
            .map(|e| Complex::new(e.re, e.im))
            .collect();
        let mut slowest_decay = modes.iter().map(|l| -l.re).fold(f64::INFINITY, f64::min);
        if slowest_decay <= 1e-9 {
            slowest_decay = 0.0;
            notes.push(
                "the patch has undamped modes (roots on the imaginary axis): their free oscillation never dies out, \
                 so points may not settle"
                    .into(),
            );
        }
        // With no dynamics at all the first blocks already say everything.
        let cap = (1.5 * 1e6f64.ln() / slowest_decay).clamp(CAP_BOUNDS.0, CAP_BOUNDS.1);
        Ok(Plan {
            program,
            source: op,
            source_id,
            amplitude,
            input: in_ch,
            output: out_ch,
            dt,
            method: setup.config().method,
            tol: TOLERANCE,
            slowest_decay,
            modes,
            cap,
            notes,
            amplifiers: compiled.amplifiers.clone(),
            model,
            model_input,
        })
    }

    /// The grid of one point: (steps per sample `k`, samples per cycle `m`, cycles per block).
    fn grid(&self, freq_hz: f64) -> (usize, usize, usize) {
        let period = 1.0 / freq_hz;
        let n0 = ((period / self.dt) * (1.0 - 1e-12))
            .ceil()
            .max(MIN_STEPS_PER_CYCLE as f64) as usize;
        let k = (n0 / 64).max(1);
        let m = n0.div_ceil(k);
        (k, m, self.cycles(freq_hz))
    }

    /// Cycles per block: at least [`MIN_CYCLES`] and [`MIN_BLOCK`] seconds.
    fn cycles(&self, freq_hz: f64) -> usize {
        (((MIN_BLOCK * freq_hz) * (1.0 - 1e-12)).ceil() as usize).max(MIN_CYCLES)
    }

    /// Blocks a point at `freq_hz` may run, and its block length in seconds.
    fn blocks(&self, freq_hz: f64) -> (usize, f64) {
        let block = self.cycles(freq_hz) as f64 / freq_hz;
        (((self.cap / block).ceil() as usize).max(MIN_BLOCKS), block)
    }

    /// Refuses a sweep that would take more than 10⁹ steps at one point, or whose `--input`
    /// channel does not carry the generator's signal (there would be no reference).
    pub fn check(&self, freqs: &[f64]) -> Result<(), Error> {
        for &f in freqs {
            let (k, m, cycles) = self.grid(f);
            let (blocks, block) = self.blocks(f);
            let steps = (k * m * cycles) as f64 * blocks as f64;
            if steps > MAX_STEPS {
                let time = blocks as f64 * cycles as f64 / f;
                let step = 1.0 / (f * (k * m) as f64);
                // What makes the point long: a low frequency needs its fewest blocks of slow
                // cycles (beyond the cap), a high one a step shortened below the nominal one;
                // else the step.
                let fix = if ((self.cap / block).ceil() as usize) < MIN_BLOCKS {
                    Shorten::LowFrequency
                } else if step < self.dt * (1.0 - 1e-9) {
                    Shorten::HighFrequency
                } else {
                    Shorten::Step
                };
                return Err(ArgError::PointTooLong {
                    freq_hz: f,
                    steps,
                    time,
                    step,
                    fix,
                }
                .into());
            }
            let reference = self.response(self.input, f).norm();
            if reference.is_nan() || reference <= 1e-12 {
                return Err(no_reference(
                    &self.model.outputs[self.input],
                    &self.source_id,
                    f,
                ));
            }
        }
        Ok(())
    }

    /// Whether [`Plan::exact`] is the patch's exact response (a linear patch) rather than its
    /// linearisation about the start.
    pub fn is_exact(&self) -> bool {
        self.model.exact
    }

    /// The exact response of the linear model at `freq_hz` (what the sweep should find).
    pub fn exact(&self, freq_hz: f64) -> Complex<f64> {
        self.response(self.output, freq_hz) / self.response(self.input, freq_hz)
    }

    /// [`Plan::exact`] as a curve: (Hz, gain, phase in degrees, unwrapped) at
    /// [`CURVE_POINTS`] log-spaced frequencies from `from` to `to` Hz inclusive.
    pub fn exact_curve(&self, from: f64, to: f64) -> Result<Vec<(f64, f64, f64)>, ArgError> {
        let freqs = frequencies(from, to, CURVE_POINTS, true)?;
        let mut rows: Vec<(f64, f64, f64)> = freqs
            .into_iter()
            .map(|f| {
                let (g, p) = gain_phase(self.exact(f));
                (f, g, p)
            })
            .collect();
        let mut phase: Vec<f64> = rows.iter().map(|r| r.2).collect();
        super::unwrap_degrees(&mut phase);
        rows.iter_mut().zip(phase).for_each(|(r, p)| r.2 = p);
        Ok(rows)
    }

    /// One channel's response to the generator (`LinearModel::response`, which needs at least
    /// one state; a patch without any is just its feed-through D).
    fn response(&self, channel: usize, freq_hz: f64) -> Complex<f64> {
        if self.model.a.nrows() == 0 {
            Complex::new(self.model.d[(channel, self.model_input)], 0.0)
        } else {
            self.model.response(channel, self.model_input, freq_hz)
        }
    }

    /// Runs one point: from the initial state until the measured ratio has settled.
    pub fn point(&self, freq_hz: f64) -> Result<Point, Error> {
        let (k, m, cycles) = self.grid(freq_hz);
        let (blocks, block) = self.blocks(freq_hz);
        let dt = 1.0 / (freq_hz * (k * m) as f64);
        let mut program = self.program.clone();
        program.set_sine(self.source, self.amplitude, freq_hz);
        let cfg = RunConfig {
            time: blocks as f64 * block,
            dt,
            every: k,
            method: self.method,
        };
        // Mode λ adds c·q^b to block b's DFT, with q = e^{(λ − iω)·block}.
        let w = Complex::new(0.0, 2.0 * PI * freq_hz);
        let owed_modes = self
            .modes
            .iter()
            .map(|&l| owed(((l - w) * block).exp()))
            .fold(0.0, f64::max);
        let mut meter = Meter::new(
            self.input,
            self.output,
            dt * k as f64,
            m,
            m * cycles,
            owed_modes,
            self.tol,
        );
        let report = solver::solve(&program, &cfg, &mut meter);
        if let Outcome::Diverged { monitor, t } = report.outcome {
            return Err(Error::Diverged(format!(
                "the sweep diverged at {freq_hz} Hz: amplifier {} went non-finite or beyond {:e} V at t = {} s; \
                 try a smaller step",
                self.amplifiers.get(monitor).map_or("?", String::as_str),
                1e6 * program.overload,
                crate::number::format_time(t)
            )));
        }
        let Some(ratio) = meter.last else {
            return Err(Error::Input(format!(
                "{freq_hz} Hz: the run ended before one whole block was measured"
            )));
        };
        if !(ratio.re.is_finite() && ratio.im.is_finite()) {
            return Err(no_reference(
                &self.model.outputs[self.input],
                &self.source_id,
                freq_hz,
            ));
        }
        let (gain, phase_deg) = gain_phase(ratio);
        let overloads = report
            .amps
            .iter()
            .enumerate()
            .filter(|(_, a)| a.overloaded())
            .map(|(i, a)| (i, a.peak))
            .collect();
        Ok(Point {
            freq_hz,
            ratio,
            gain,
            phase_deg,
            time: meter.time,
            settled: meter.settled,
            error: meter.error,
            dt,
            steps: report.steps,
            overloads,
        })
    }
}

/// Measures every frequency, in parallel on rayon's current pool (install a one-thread pool to
/// run them one after another); `progress` is called once per finished point, from any thread.
pub fn sweep(
    plan: &Plan,
    freqs: &[f64],
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<Point>, Error> {
    freqs
        .par_iter()
        .map(|&f| {
            let p = plan.point(f);
            progress();
            p
        })
        .collect()
}

/// The measuring sink: a single-bin DFT of two channels over blocks of whole cycles, and the
/// settling rule over the blocks' ratios.
struct Meter {
    input: usize,
    output: usize,
    /// Sample interval.
    ds: f64,
    /// `e^{−2πij/m}`, one cycle of the kernel.
    kernel: Vec<Complex<f64>>,
    per_block: usize,
    /// `e^{2πij/S}` at sample `j` of the block (S samples), for the Hann window `1 − cos`,
    /// and its step.
    rot: Complex<f64>,
    rot_step: Complex<f64>,
    /// Samples taken (the next sample's index).
    count: usize,
    acc_in: Complex<f64>,
    acc_out: Complex<f64>,
    /// The last block's ratio, its change, and the ratio of the last two changes.
    last: Option<Complex<f64>>,
    delta: Option<Complex<f64>>,
    ratio: Option<Complex<f64>>,
    /// The least `|q/(1−q)|` the rule assumes, from the patch's own modes.
    owed_modes: f64,
    /// |Δ| of the last blocks, newest first.
    recent: [f64; 4],
    tol: f64,
    passes: usize,
    settled: bool,
    dead: bool,
    error: f64,
    /// Problem time measured so far (whole blocks).
    time: f64,
}

impl Meter {
    fn new(
        input: usize,
        output: usize,
        ds: f64,
        m: usize,
        per_block: usize,
        owed_modes: f64,
        tol: f64,
    ) -> Self {
        Meter {
            input,
            output,
            ds,
            kernel: (0..m)
                .map(|j| Complex::from_polar(1.0, -2.0 * PI * j as f64 / m as f64))
                .collect(),
            per_block,
            rot: Complex::new(1.0, 0.0),
            rot_step: Complex::from_polar(1.0, 2.0 * PI / per_block as f64),
            count: 0,
            acc_in: Complex::new(0.0, 0.0),
            acc_out: Complex::new(0.0, 0.0),
            last: None,
            delta: None,
            ratio: None,
            owed_modes,
            recent: [0.0; 4],
            tol,
            passes: 0,
            settled: false,
            dead: false,
            error: f64::INFINITY,
            time: 0.0,
        }
    }

    fn end_block(&mut self) {
        let r = self.acc_out / self.acc_in;
        self.acc_in = Complex::new(0.0, 0.0);
        self.acc_out = Complex::new(0.0, 0.0);
        self.rot = Complex::new(1.0, 0.0);
        self.time = self.count as f64 * self.ds;
        if !(r.re.is_finite() && r.im.is_finite()) {
            // No reference signal: nothing to wait for.
            self.last = Some(r);
            self.dead = true;
            return;
        }
        let Some(prev) = self.last.replace(r) else {
            return;
        };
        let d = r - prev;
        self.recent.rotate_right(1);
        self.recent[0] = d.norm();
        let Some(prev_d) = self.delta.replace(d) else {
            return;
        };
        let q = d / prev_d;
        let Some(prev_q) = self.ratio.replace(q) else {
            return;
        };
        // What a geometric transient of ratio q per block still owes: Δ·q/(1 − q).
        let owed = owed(q).max(owed(prev_q)).max(self.owed_modes);
        let big = self.recent.iter().fold(0.0, |a: f64, &b| a.max(b));
        self.error = if big == 0.0 {
            0.0
        } else {
            big * owed / r.norm()
        };
        if self.error < self.tol {
            self.passes += 1;
            self.settled = self.passes >= PASSES;
        } else {
            self.passes = 0;
        }
    }
}

impl Sink for Meter {
    fn sample(&mut self, t: f64, values: &[f64]) {
        // Only samples on the grid count (the solver also reports the final time).
        if (t - self.count as f64 * self.ds).abs() > 1e-6 * self.ds {
            return;
        }
        let w = self.kernel[self.count % self.kernel.len()] * (1.0 - self.rot.re);
        self.rot *= self.rot_step;
        self.acc_in += w * values[self.input];
        self.acc_out += w * values[self.output];
        self.count += 1;
        if self.count.is_multiple_of(self.per_block) {
            self.end_block();
        }
    }

    fn done(&self) -> bool {
        self.settled || self.dead
    }
}

fn no_reference(channel: &str, source: &str, freq_hz: f64) -> Error {
    ArgError::bad(
        Arg::Input,
        channel,
        format!(
            "the channel carries no signal from the generator {source} at {freq_hz} Hz, so there is \
             no reference for gain and phase; record the generator (or a signal it drives) and give \
             that channel as the input"
        ),
    )
    .into()
}

/// `|q/(1 − q)|`, the sum of a geometric tail relative to its first term, at most 999 (a
/// non-finite ratio, from a change of zero, counts as the most).
fn owed(q: Complex<f64>) -> f64 {
    let f = q.norm() / (Complex::new(1.0, 0.0) - q).norm();
    if f.is_finite() {
        f.min(999.0)
    } else {
        999.0
    }
}
