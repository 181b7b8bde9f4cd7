//! What the panel shares between the HTTP handlers, the computing thread and the file
//! watcher: the last good patch, the settings on the panel, the mode, and the stream.

use crate::compiler::Compiled;
use crate::setup::{PotRange, Request, Setup};
use crate::source::SourceFile;
use crate::trace::Trace;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use tokio::sync::broadcast;

/// The mode-control switch of the panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Integrators at their initial conditions: the scope shows the held values.
    Ic,
    /// One run of the patch (its own `run`/`modes` settings).
    Op,
    /// The run stops where it is; OP goes on from there.
    Hold,
    /// Repetitive operation: IC then OP for the OP time, again and again.
    Repop,
}

/// One server-sent event: its name and its JSON data.
#[derive(Debug)]
pub struct Msg {
    /// `state`, `run`, `rows`, `end` or `bye`.
    pub event: &'static str,
    /// The JSON text.
    pub data: String,
}

impl Msg {
    /// An event of `data` serialised.
    pub fn new(event: &'static str, data: &impl Serialize) -> Arc<Msg> {
        Arc::new(Msg {
            event,
            data: serde_json::to_string(data).unwrap_or_else(|_| "null".into()),
        })
    }
}

/// The patch that runs: the last one that compiled.
#[derive(Clone)]
pub struct Loaded {
    /// Its text as read.
    pub file: SourceFile,
    /// Compiled with the panel's machine.
    pub compiled: Arc<Compiled>,
    /// Bumped at every successful load.
    pub version: u64,
    /// Its warnings, rendered as the CLI prints them (no colour).
    pub warnings: String,
}

/// The last finished run: replayed to a browser that connects, exported on request.
pub struct Last {
    /// Its `run`, `rows` and `end` events.
    pub events: Vec<Arc<Msg>>,
    /// Every row, for CSV and PNG export.
    pub trace: Trace,
    /// The run's title for a plot.
    pub title: String,
}

/// Everything behind the lock.
pub struct Inner {
    /// The patch running.
    pub loaded: Loaded,
    /// The rendered errors of the file as last read, while the last good patch keeps running.
    pub error: Option<String>,
    /// Pots set on the panel (or by `--pot`) since the file was last read or saved.
    pub overrides: BTreeMap<String, f64>,
    /// The mode switch.
    pub mode: Mode,
    /// Rep-op: machine seconds of OP per repetition.
    pub op_time: f64,
    /// Rep-op: machine seconds of IC between repetitions (paced runs only).
    pub ic_time: f64,
    /// Paced to the wall clock (`speed` machine seconds per second) or as fast as possible.
    pub realtime: bool,
    /// Machine seconds per wall-clock second of a paced run.
    pub speed: f64,
    /// The last finished run.
    pub last: Option<Last>,
    /// The events of the run in progress so far (`run`, `rows`): a browser that connects
    /// mid-run gets them first, so it misses nothing and sees nothing twice.
    pub live: Vec<Arc<Msg>>,
    /// A message of the last save, for the page.
    pub saved: Option<String>,
}

impl Inner {
    /// Every pot of the running patch with its setting on the panel, in patch order.
    pub fn settings(&self) -> Vec<(String, f64)> {
        self.loaded
            .compiled
            .pots
            .iter()
            .map(|p| {
                let v = self.overrides.get(&p.id).copied().unwrap_or(p.setting);
                (p.id.clone(), v)
            })
            .collect()
    }

    /// The request of a run with the panel's settings: the patch's own timing.
    pub fn request(&self) -> Request {
        Request {
            pots: self.settings(),
            ..Request::default()
        }
    }
}

/// Shared by every thread of the panel.
pub struct Shared {
    /// The patch file, as given.
    pub path: PathBuf,
    /// How the patch compiles (the `--machine`, `--param`s, `--exact-pots`), for every reload.
    pub compile: crate::compiler::Options,
    /// The state.
    pub inner: Mutex<Inner>,
    /// Wakes the computing thread.
    pub wake: Condvar,
    /// Bumped by every change that makes the computation running stale: it stops at its
    /// next row, and the computing thread takes the newest settings (latest wins).
    pub generation: AtomicU64,
    /// The HOLD switch: a paced run waits while it is set.
    pub holding: AtomicBool,
    /// The server is stopping.
    pub stop: AtomicBool,
    /// The event stream to every browser.
    pub tx: broadcast::Sender<Arc<Msg>>,
}

/// The OP time of the patch's own run (its `run time=`, or its schedule's total).
pub fn patch_time(compiled: &Compiled) -> f64 {
    Setup::new(compiled, &Request::default(), PotRange::Machine)
        .map(|s| s.config().time)
        .unwrap_or(1.0)
}

impl Shared {
    /// The state, even if a thread panicked while holding it.
    pub fn lock(&self) -> MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Marks the running computation stale and wakes the computing thread.
    pub fn changed(&self) {
        self.generation.fetch_add(1, Ordering::SeqCst);
        self.wake.notify_all();
    }

    /// Sends an event to every browser (none listening is fine).
    pub fn send(&self, msg: Arc<Msg>) {
        let _ = self.tx.send(msg);
    }

    /// Sends an event of the run in progress, kept for a browser that connects mid-run;
    /// `start` begins a new run.
    pub fn stream(&self, msg: Arc<Msg>, start: bool) {
        let mut inner = self.lock();
        if start {
            inner.live.clear();
        }
        inner.live.push(msg.clone());
        let _ = self.tx.send(msg);
    }

    /// Sends a run's `end`; a run that finished becomes the one replayed to a new browser.
    pub fn finish(&self, end: Arc<Msg>, last: Option<Last>) {
        let mut inner = self.lock();
        let _ = self.tx.send(end);
        if last.is_some() {
            inner.last = last;
        }
        inner.live.clear();
    }

    /// Subscribes a browser: the state, the last run and the run in progress so far, then
    /// everything sent from now on.
    pub fn subscribe(&self) -> (Vec<Arc<Msg>>, broadcast::Receiver<Arc<Msg>>) {
        let inner = self.lock();
        let rx = self.tx.subscribe();
        let mut first = vec![Msg::new("state", &view(&inner))];
        if let Some(last) = &inner.last {
            first.extend(last.events.iter().cloned());
        }
        first.extend(inner.live.iter().cloned());
        (first, rx)
    }

    /// Sends the state to every browser.
    pub fn send_state(&self) {
        let msg = Msg::new("state", &self.snapshot());
        self.send(msg);
    }

    /// The state as the page reads it.
    pub fn snapshot(&self) -> StateView {
        view(&self.lock())
    }
}

/// The state as the page reads it.
fn view(inner: &Inner) -> StateView {
    {
        let c = &inner.loaded.compiled;
        StateView {
            title: c.graph.title.clone(),
            file: inner.loaded.file.name.clone(),
            version: inner.loaded.version,
            pots: c
                .pots
                .iter()
                .map(|p| PotView {
                    id: p.id.clone(),
                    label: p.label.clone(),
                    value: inner.overrides.get(&p.id).copied().unwrap_or(p.setting),
                    patch: p.setting,
                })
                .collect(),
            channels: crate::simulate::channel_meta(c)
                .into_iter()
                .map(|m| ChannelView {
                    name: m.name,
                    unit: m.unit,
                    label: m.label,
                })
                .collect(),
            amplifiers: c.amplifiers.clone(),
            mode: inner.mode,
            op_time: inner.op_time,
            ic_time: inner.ic_time,
            realtime: inner.realtime,
            speed: inner.speed,
            error: inner.error.clone(),
            warnings: inner.loaded.warnings.clone(),
            saved: inner.saved.clone(),
            unsaved: inner.overrides.keys().cloned().collect(),
        }
    }
}

/// `GET /api/state` and the `state` event.
#[derive(Serialize)]
pub struct StateView {
    /// The patch's title.
    pub title: Option<String>,
    /// The patch file as given.
    pub file: String,
    /// The load count of the patch running.
    pub version: u64,
    /// Every pot.
    pub pots: Vec<PotView>,
    /// The recorder channels.
    pub channels: Vec<ChannelView>,
    /// The amplifiers with lamps, in lamp order.
    pub amplifiers: Vec<String>,
    /// The mode switch.
    pub mode: Mode,
    /// Rep-op OP time.
    pub op_time: f64,
    /// Rep-op IC time.
    pub ic_time: f64,
    /// Paced to the wall clock.
    pub realtime: bool,
    /// Pace, machine seconds per second.
    pub speed: f64,
    /// The errors of the file as last read (the last good patch runs).
    pub error: Option<String>,
    /// The running patch's warnings.
    pub warnings: String,
    /// The last save's message.
    pub saved: Option<String>,
    /// Pots changed on the panel and not yet saved.
    pub unsaved: Vec<String>,
}

/// A pot on the panel.
#[derive(Serialize)]
pub struct PotView {
    /// `Q15`.
    pub id: String,
    /// Its label.
    pub label: Option<String>,
    /// Its setting on the panel.
    pub value: f64,
    /// Its setting in the patch file.
    pub patch: f64,
}

/// A recorder channel.
#[derive(Serialize)]
pub struct ChannelView {
    /// Its name.
    pub name: String,
    /// Its physical unit.
    pub unit: String,
    /// Its label.
    pub label: Option<String>,
}
