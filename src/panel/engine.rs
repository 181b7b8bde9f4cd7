//! The computing thread: runs the patch with the panel's newest settings in the mode the
//! switch is in, and streams the rows to the browsers as they are computed. A change of
//! settings makes the run in progress stale (it stops at its next row) and the next run takes
//! whatever is newest, so dragging a pot never queues runs.

use super::state::{Last, Mode, Msg, Shared};
use crate::compiler::Compiled;
use crate::error::Error;
use crate::modes::Schedule;
use crate::setup::{PotRange, Request, Setup};
use crate::simulate;
use crate::solver::{Discard, Outcome};
use crate::trace::{ChannelMeta, Layout, Record, Row, Trace};
use serde::Serialize;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Rows per `rows` event of a run that is not paced: the whole run, thinned beyond this.
const MAX_ROWS: usize = 20_000;
/// A paced run sends what it has at this interval.
const FLUSH: Duration = Duration::from_millis(40);
/// Unpaced rep-op draws at most this often: a scope shows no more.
const MIN_REP: Duration = Duration::from_millis(40);

/// What one run is asked to do, taken under the lock.
struct Job {
    compiled: Arc<Compiled>,
    request: Request,
    mode: Mode,
    pace: Option<f64>,
    generation: u64,
    version: u64,
    title: String,
    file: String,
}

/// Runs until the server stops.
pub fn run(shared: Arc<Shared>) {
    let mut done_generation = u64::MAX;
    let mut rep = 0u32;
    let mut run_id = 0u64;
    let mut compiled: Option<(u64, Compiled)> = None;
    loop {
        let job = {
            let mut inner = shared.lock();
            loop {
                if shared.stop.load(Ordering::SeqCst) {
                    return;
                }
                let g = shared.generation.load(Ordering::SeqCst);
                let idle = match inner.mode {
                    Mode::Repop => false,
                    Mode::Hold => true,
                    Mode::Ic | Mode::Op => g == done_generation,
                };
                if !idle {
                    break;
                }
                inner = shared
                    .wake
                    .wait_timeout(inner, Duration::from_millis(200))
                    .unwrap_or_else(|e| e.into_inner())
                    .0;
            }
            let mut request = inner.request();
            if inner.mode == Mode::Repop {
                // Each repetition starts from IC: a plain OP for the OP time.
                request.schedule = Schedule::sequence(&[("op", inner.op_time)]).ok();
            }
            let c = &inner.loaded.compiled;
            Job {
                compiled: c.clone(),
                request,
                mode: inner.mode,
                pace: inner.realtime.then_some(inner.speed),
                generation: shared.generation.load(Ordering::SeqCst),
                version: inner.loaded.version,
                title: c
                    .graph
                    .title
                    .clone()
                    .unwrap_or_else(|| inner.loaded.file.name.clone()),
                file: inner.loaded.file.name.clone(),
            }
        };
        if compiled.as_ref().is_none_or(|(v, _)| *v != job.version) {
            compiled = Some((job.version, (*job.compiled).clone()));
        }
        let Some((_, c)) = compiled.as_mut() else {
            continue;
        };
        rep = if job.mode == Mode::Repop { rep + 1 } else { 0 };
        run_id += 1;
        let started = Instant::now();
        let ic_wait = {
            let inner = shared.lock();
            (job.mode == Mode::Repop && job.pace.is_some())
                .then(|| Duration::from_secs_f64(inner.ic_time / inner.speed))
        };
        match one(&shared, c, &job, run_id, rep) {
            Ok(()) => {}
            Err(e) => {
                let text = crate::cli::describe(&e, false);
                shared.send(Msg::new(
                    "fault",
                    &Fault {
                        run: run_id,
                        error: text,
                    },
                ));
            }
        }
        // Done with this generation unless it went stale meanwhile.
        if shared.generation.load(Ordering::SeqCst) == job.generation {
            done_generation = job.generation;
        }
        if job.mode == Mode::Repop {
            let rest = match (job.pace, ic_wait) {
                (Some(_), Some(ic)) => ic,
                _ => MIN_REP.saturating_sub(started.elapsed()),
            };
            wait(&shared, job.generation, rest);
        }
        if job.mode == Mode::Repop && done_generation != job.generation {
            rep = 0;
        }
    }
}

/// Sleeps up to `d`, less if the settings change or the server stops.
fn wait(shared: &Shared, generation: u64, d: Duration) {
    let until = Instant::now() + d;
    while Instant::now() < until {
        if shared.generation.load(Ordering::SeqCst) != generation
            || shared.stop.load(Ordering::SeqCst)
        {
            return;
        }
        std::thread::sleep((until - Instant::now()).min(Duration::from_millis(10)));
    }
}

#[derive(Serialize)]
struct Fault {
    run: u64,
    error: String,
}

#[derive(Serialize)]
struct RunStart<'a> {
    run: u64,
    rep: u32,
    mode: Mode,
    time: f64,
    channels: &'a [String],
}

#[derive(Serialize)]
struct Rows {
    run: u64,
    /// Problem time of each row.
    t: Vec<f64>,
    /// Per channel, its values at those rows.
    v: Vec<Vec<f64>>,
    /// The amplifiers (lamp order) beyond the reference at any of these rows.
    lit: Vec<usize>,
    /// The amplifiers' outputs in volts at the last of these rows.
    amps: Vec<f64>,
}

#[derive(Serialize)]
struct End {
    run: u64,
    rep: u32,
    mode: Mode,
    /// `completed`, `halted`, `diverged` or `stopped` (made stale by a newer setting).
    outcome: &'static str,
    /// Per amplifier: ever beyond the reference in this run.
    lamps: Vec<bool>,
    /// Per amplifier: the largest |output| in volts.
    peaks: Vec<f64>,
    /// Per channel: min, max, last.
    stats: Vec<[f64; 3]>,
    /// The summary `analog run` prints.
    summary: String,
    /// Settings the run used.
    pots: Vec<(String, f64)>,
    /// The CLI's warnings about the settings.
    warnings: Vec<String>,
}

/// One run (or, in IC, the initial conditions), streamed; a run that finishes becomes the
/// last run.
fn one(
    shared: &Shared,
    compiled: &mut Compiled,
    job: &Job,
    run_id: u64,
    rep: u32,
) -> Result<(), Error> {
    let setup = Setup::new(compiled, &job.request, PotRange::Machine)?;
    let channels = simulate::channel_meta(compiled);
    let names: Vec<String> = channels.iter().map(|c| c.name.clone()).collect();
    let start = Msg::new(
        "run",
        &RunStart {
            run: run_id,
            rep,
            mode: job.mode,
            time: setup.config().time * compiled.timescale(),
            channels: &names,
        },
    );
    shared.stream(start.clone(), true);
    let mut stream = Stream::new(shared, job, run_id, &channels, compiled.amplifiers.len());
    let run = simulate::record(compiled, &setup, &mut stream, &mut Discard)?;
    let stale = shared.generation.load(Ordering::SeqCst) != job.generation;
    let rows = stream.flush_all();
    let outcome = match run.report.outcome {
        _ if stale => "stopped",
        Outcome::Completed => "completed",
        Outcome::Halted { .. } => "halted",
        Outcome::Diverged { .. } => "diverged",
    };
    let lamps: Vec<bool> = match job.mode {
        Mode::Ic => stream.ever.clone(),
        _ => run
            .report
            .amps
            .iter()
            .map(|a| a.first_over.is_some())
            .collect(),
    };
    let peaks = run.report.amps.iter().map(|a| a.peak).collect();
    let stats = (0..channels.len())
        .map(|i| {
            run.tally
                .stats(i)
                .map_or([f64::NAN; 3], |s| [s.min, s.max, s.last])
        })
        .collect();
    let summary = crate::output::summary::summary(compiled, &job.file, &run);
    let end = Msg::new(
        "end",
        &End {
            run: run_id,
            rep,
            mode: job.mode,
            outcome,
            lamps,
            peaks,
            stats,
            summary,
            pots: run.pots.clone(),
            warnings: run.warnings.clone(),
        },
    );
    let last = (!stale).then(|| Last {
        events: [start]
            .into_iter()
            .chain(rows)
            .chain([end.clone()])
            .collect(),
        trace: stream.trace,
        title: job.title.clone(),
    });
    shared.finish(end, last);
    Ok(())
}

/// The recorder of a panel run: keeps the trace, paces it to the wall clock if asked, and
/// sends the rows as they come.
struct Stream<'a> {
    shared: &'a Shared,
    generation: u64,
    run: u64,
    pace: Option<f64>,
    ic_only: bool,
    /// Wall clock at machine time 0 (moved on by the time spent in HOLD).
    origin: Instant,
    last_flush: Instant,
    /// First row of the chunk not yet sent.
    sent: usize,
    /// The rows so far, every one.
    trace: Trace,
    /// Lamps lit since the last chunk, and ever.
    lit: Vec<bool>,
    ever: Vec<bool>,
    amps: Vec<f64>,
    full: bool,
}

impl<'a> Stream<'a> {
    fn new(shared: &'a Shared, job: &Job, run: u64, channels: &[ChannelMeta], amps: usize) -> Self {
        let now = Instant::now();
        Stream {
            shared,
            generation: job.generation,
            run,
            pace: job.pace.filter(|_| job.mode != Mode::Ic),
            ic_only: job.mode == Mode::Ic,
            origin: now,
            last_flush: now,
            sent: 0,
            trace: Trace::new(channels.to_vec()),
            lit: vec![false; amps],
            ever: vec![false; amps],
            amps: vec![0.0; amps],
            full: false,
        }
    }

    fn stale(&self) -> bool {
        self.shared.generation.load(Ordering::SeqCst) != self.generation
            || self.shared.stop.load(Ordering::SeqCst)
    }

    /// The rows from `self.sent` on as an event, thinned to `MAX_ROWS`.
    fn chunk(&mut self) -> Option<Arc<Msg>> {
        let n = self.trace.len();
        if self.sent >= n {
            return None;
        }
        let stride = (n - self.sent).div_ceil(MAX_ROWS).max(1);
        let idx: Vec<usize> = (self.sent..n)
            .step_by(stride)
            .chain((stride > 1 && !(n - 1 - self.sent).is_multiple_of(stride)).then_some(n - 1))
            .collect();
        let time = if self.trace.problem_time.len() == n {
            &self.trace.problem_time
        } else {
            &self.trace.time
        };
        let rows = Rows {
            run: self.run,
            t: idx.iter().map(|&i| time[i]).collect(),
            v: self
                .trace
                .columns
                .iter()
                .map(|c| idx.iter().map(|&i| c[i]).collect())
                .collect(),
            lit: (0..self.lit.len()).filter(|&i| self.lit[i]).collect(),
            amps: self.amps.clone(),
        };
        self.sent = n;
        self.lit.iter_mut().for_each(|l| *l = false);
        Some(Msg::new("rows", &rows))
    }

    /// Sends what is left; returns it (a paced run's earlier chunks are not kept).
    fn flush_all(&mut self) -> Vec<Arc<Msg>> {
        let paced = self.pace.is_some();
        let msg = match paced {
            // The browser that joins later gets the whole run at once.
            true => {
                let rest = self.chunk();
                if let Some(m) = rest {
                    self.shared.stream(m, false);
                }
                self.sent = 0;
                self.chunk()
            }
            false => {
                let m = self.chunk();
                if let Some(m) = &m {
                    self.shared.stream(m.clone(), false);
                }
                m
            }
        };
        msg.into_iter().collect()
    }

    /// Waits until the wall clock reaches machine time `t`; HOLD stops the clock.
    fn pace_to(&mut self, t: f64, speed: f64) {
        loop {
            if self.stale() {
                return;
            }
            if self.shared.holding.load(Ordering::SeqCst) {
                let held = Instant::now();
                std::thread::sleep(Duration::from_millis(10));
                self.origin += held.elapsed();
                continue;
            }
            let due = self.origin + Duration::from_secs_f64((t / speed).max(0.0));
            let now = Instant::now();
            if now >= due {
                return;
            }
            std::thread::sleep((due - now).min(Duration::from_millis(20)));
        }
    }
}

impl Record for Stream<'_> {
    fn begin(&mut self, layout: &Layout) {
        self.trace.begin(layout);
    }

    fn row(&mut self, row: &Row) {
        if self.full {
            return;
        }
        self.trace.row(row);
        for (i, &l) in row.lamps.iter().enumerate() {
            self.lit[i] |= l;
            self.ever[i] |= l;
        }
        self.amps.clear();
        self.amps.extend_from_slice(row.amps);
        if self.ic_only {
            self.full = true;
            return;
        }
        if let Some(speed) = self.pace {
            self.pace_to(row.t, speed);
            if self.last_flush.elapsed() >= FLUSH {
                self.last_flush = Instant::now();
                if let Some(m) = self.chunk() {
                    self.shared.stream(m, false);
                }
            }
        }
    }

    fn done(&self) -> bool {
        self.full || self.stale()
    }

    fn lamps(&self) -> bool {
        true
    }
}
