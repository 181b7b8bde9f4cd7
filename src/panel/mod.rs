//! `analog panel`: the machine's front panel as a local web page. An HTTP server (axum on
//! tokio) serves the page from files built into the binary (`assets`), the state and the
//! settings (`api`), and streams the runs as server-sent events; a thread computes (`engine`),
//! the patch file is watched (`watch`), and pot settings are saved back into it (`save`).
//! Built only with the `panel` feature.

mod api;
mod assets;
mod engine;
pub mod save;
mod state;
mod watch;

use crate::compiler::Compiled;
use crate::error::Error;
use crate::setup::{PotRange, PotSlot, Quantity, Setup};
use crate::source::SourceFile;
use state::{Inner, Loaded, Mode, Shared};
use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

/// How to start the panel.
pub struct Options {
    /// The patch file (watched, and where a save writes).
    pub patch: PathBuf,
    /// How the patch compiles (the `--machine`, `--param`s, `--exact-pots`), kept for every
    /// reload.
    pub compile: crate::compiler::Options,
    /// Pot settings to start with (unsaved until a save).
    pub pots: Vec<(String, f64)>,
    /// Where to listen (port 0: any free port).
    pub addr: SocketAddr,
}

/// A running panel.
pub struct Panel {
    addr: SocketAddr,
    shared: Arc<Shared>,
    server: std::thread::JoinHandle<()>,
    engine: std::thread::JoinHandle<()>,
    _watcher: notify::RecommendedWatcher,
}

/// Starts the panel on a compiled patch (loaded by the caller, who has shown its warnings);
/// the `--pot` settings are checked first (an error names the pot).
pub fn start(file: SourceFile, compiled: Compiled, opts: Options) -> Result<Panel, Error> {
    let mut overrides = BTreeMap::new();
    for (id, v) in &opts.pots {
        overrides.insert(id.clone(), *v);
    }
    let request = crate::setup::Request {
        pots: opts.pots.clone(),
        ..Default::default()
    };
    Setup::new(&compiled, &request, PotRange::Machine)?;
    let op_time = state::patch_time(&compiled);
    let warnings = crate::diagnostic::render(&compiled.files, &compiled.warnings, false);
    let (tx, _) = tokio::sync::broadcast::channel(256);
    let shared = Arc::new(Shared {
        path: opts.patch.clone(),
        compile: opts.compile.clone(),
        inner: Mutex::new(Inner {
            loaded: Loaded {
                file,
                compiled: Arc::new(compiled),
                version: 1,
                warnings,
            },
            error: None,
            overrides,
            mode: Mode::Op,
            op_time,
            ic_time: (op_time * 0.05).min(0.1),
            realtime: false,
            speed: 1.0,
            last: None,
            live: Vec::new(),
            saved: None,
        }),
        wake: Condvar::new(),
        generation: AtomicU64::new(0),
        holding: AtomicBool::new(false),
        stop: AtomicBool::new(false),
        tx,
    });
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| Error::Input(format!("cannot start the server: {e}")))?;
    let listener = runtime
        .block_on(tokio::net::TcpListener::bind(opts.addr))
        .map_err(|e| {
            Error::Input(format!(
                "cannot listen on {}: {e}; --port 0 picks a free port",
                opts.addr
            ))
        })?;
    let addr = listener
        .local_addr()
        .map_err(|e| Error::Input(format!("cannot listen on {}: {e}", opts.addr)))?;
    let watcher = watch::start(shared.clone()).map_err(|e| {
        Error::Input(format!(
            "cannot watch {} for changes: {e}",
            opts.patch.display()
        ))
    })?;
    let app = api::router(shared.clone(), addr.ip().is_loopback());
    let s = shared.clone();
    let server = std::thread::spawn(move || {
        runtime.block_on(async move {
            let stopping = async move {
                while !s.stop.load(Ordering::SeqCst) {
                    tokio::time::sleep(Duration::from_millis(50)).await;
                }
            };
            let _ = axum::serve(listener, app)
                .with_graceful_shutdown(stopping)
                .await;
        });
        // Connections still open (a browser's keep-alive) end with the runtime.
        runtime.shutdown_timeout(Duration::from_secs(1));
    });
    let s = shared.clone();
    let engine = std::thread::spawn(move || engine::run(s));
    shared.changed();
    Ok(Panel {
        addr,
        shared,
        server,
        engine,
        _watcher: watcher,
    })
}

impl Panel {
    /// Where it listens.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Serves until `stop` is set, then stops cleanly: the event streams end, the server
    /// finishes the requests in progress, the computing thread its row.
    pub fn run_until(self, stop: &AtomicBool) {
        while !stop.load(Ordering::SeqCst) {
            std::thread::sleep(Duration::from_millis(50));
        }
        self.shared.stop.store(true, Ordering::SeqCst);
        self.shared.send(state::Msg::new("bye", &()));
        self.shared.wake.notify_all();
        let _ = self.engine.join();
        let _ = self.server.join();
    }
}

/// The words of a setting error on the panel.
fn word(q: Quantity) -> &'static str {
    match q {
        Quantity::Time => "the OP time",
        Quantity::Dt => "dt",
        Quantity::Interval => "the interval",
        Quantity::Timescale => "the time scale",
        Quantity::Pot => "pot",
    }
}

/// Sets a pot on the panel (as the machine's dial holds it); the value used, or why not.
fn set_pot(shared: &Shared, id: &str, value: f64) -> Result<f64, String> {
    let mut v = value;
    {
        let mut inner = shared.lock();
        let c = inner.loaded.compiled.clone();
        v = c.dial(v);
        PotSlot::find(&c, id).map_err(|e| e.describe(&word))?;
        let mut request = inner.request();
        request.pots.retain(|(p, _)| p != id);
        request.pots.push((id.to_string(), value));
        if !value.is_finite() || !(0.0..=1.0).contains(&value) {
            // The setup's own message, with its rule.
            Setup::new(&c, &request, PotRange::Machine).map_err(|e| e.describe(&word))?;
            return Err(format!("pot {id}: {value} is not a setting of 0 to 1"));
        }
        request.pots.last_mut().expect("pushed").1 = v;
        Setup::new(&c, &request, PotRange::Machine).map_err(|e| e.describe(&word))?;
        // Set back to the file's own setting: nothing to save for it.
        if c.pot(id).is_some_and(|p| p.setting == v) {
            inner.overrides.remove(id);
        } else {
            inner.overrides.insert(id.to_string(), v);
        }
        inner.saved = None;
    }
    shared.changed();
    shared.send_state();
    Ok(v)
}

/// Reads the patch file again: a patch that compiles replaces the running one (pots set on
/// the panel keep their settings unless the file changed them); one that does not leaves the
/// last good patch running and its errors on the page.
fn reload(shared: &Shared) {
    let file = SourceFile::load(&shared.path);
    {
        let inner = shared.lock();
        if let Ok(f) = &file {
            if f.text == inner.loaded.file.text && inner.error.is_none() {
                return;
            }
        }
    }
    let result = file.and_then(|f| {
        let c = crate::cli::compile(&f, &shared.compile)?;
        Ok((f, c))
    });
    {
        let mut inner = shared.lock();
        match result {
            Ok((f, c)) => install(&mut inner, f, c),
            Err(e) => inner.error = Some(crate::cli::describe(&e, false)),
        }
    }
    shared.changed();
    shared.send_state();
}

/// Makes a freshly compiled patch the running one.
fn install(inner: &mut Inner, file: SourceFile, c: Compiled) {
    let old = inner.loaded.compiled.clone();
    inner
        .overrides
        .retain(|id, _| match (old.pot(id), c.pot(id)) {
            (Some(a), Some(b)) => a.setting == b.setting,
            _ => false,
        });
    inner.loaded = Loaded {
        warnings: crate::diagnostic::render(&c.files, &c.warnings, false),
        file,
        compiled: Arc::new(c),
        version: inner.loaded.version + 1,
    };
    inner.error = None;
}

/// Writes the panel's unsaved pot settings into the patch file, atomically, changing only
/// those values. The file is read again first, so an edit made in an editor since is kept.
fn save(shared: &Shared) -> Result<String, String> {
    let mut inner = shared.lock();
    let settings: Vec<(String, f64)> = inner
        .overrides
        .iter()
        .map(|(k, v)| (k.clone(), *v))
        .collect();
    if settings.is_empty() {
        return Ok(format!(
            "{}: no pot changed, nothing written",
            shared.path.display()
        ));
    }
    let file = SourceFile::load(&shared.path).map_err(|e| crate::cli::describe(&e, false))?;
    let rewrite = save::rewrite(&file.text, &settings)?;
    crate::output::atomic::write_bytes(&shared.path, rewrite.text.as_bytes())
        .map_err(|e| crate::cli::describe(&e, false))?;
    let new = SourceFile::new(file.name.clone(), rewrite.text);
    let compiled = crate::cli::compile(&new, &shared.compile);
    inner.overrides.clear();
    match compiled {
        Ok(c) => install(&mut inner, new, c),
        Err(e) => inner.error = Some(crate::cli::describe(&e, false)),
    }
    let list: Vec<String> = rewrite
        .changed
        .iter()
        .map(|(id, old, new)| format!("{id} {old} → {new}"))
        .collect();
    let msg = format!("saved {}: {}", shared.path.display(), list.join(", "));
    inner.saved = Some(msg.clone());
    drop(inner);
    shared.changed();
    shared.send_state();
    Ok(msg)
}

/// An export of the current trace.
enum Export {
    Csv,
    Png,
}

/// The last finished run as CSV or PNG, through the library's writers.
fn export(shared: &Shared, what: Export) -> Result<Vec<u8>, String> {
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let inner = shared.lock();
    let Some(last) = &inner.last else {
        return Err("no run has finished yet".into());
    };
    let path = dir.path().join(match what {
        Export::Csv => "trace.csv",
        Export::Png => "trace.png",
    });
    let written = match what {
        Export::Csv => crate::output::csv::write(&path, &last.trace),
        Export::Png => crate::output::plot::write(
            &path,
            &last.title,
            &[crate::output::plot::Overlay {
                legend: String::new(),
                trace: &last.trace,
            }],
        ),
    };
    drop(inner);
    written.map_err(|e| crate::cli::describe(&e, false))?;
    std::fs::read(&path).map_err(|e| e.to_string())
}

/// The circuit diagram with the panel's settings.
fn diagram(shared: &Shared) -> Result<String, String> {
    let (mut c, request) = {
        let inner = shared.lock();
        ((*inner.loaded.compiled).clone(), inner.request())
    };
    let setup = Setup::new(&c, &request, PotRange::Machine).map_err(|e| e.describe(&word))?;
    setup.apply(&mut c).map_err(|e| e.describe(&word))?;
    Ok(crate::diagram::svg(&c, crate::diagram::Options::default()))
}
