//! One handler for Ctrl-C, SIGTERM and SIGHUP (ctrlc's `termination` feature), for the
//! whole CLI. During a `--realtime` run the first signal stops the run cleanly: the outputs
//! hold the run so far and the command exits 130. Anywhere else (or at a second signal) the
//! temporary output files are removed and the process exits 130 at once; no output is left
//! half-written. ctrlc does not say which signal came, so SIGTERM exits 130 too.

use crate::output::atomic;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::sync::OnceLock;

/// The exit code after a signal: 128 + SIGINT, as a shell reports a process Ctrl-C killed.
pub const INTERRUPTED: i32 = 130;

/// Set when a signal stopped a real-time run.
static STOP: OnceLock<Arc<AtomicBool>> = OnceLock::new();
/// A real-time run is in progress and will stop at `STOP`.
static LIVE: AtomicBool = AtomicBool::new(false);

fn stop_flag() -> &'static Arc<AtomicBool> {
    STOP.get_or_init(|| Arc::new(AtomicBool::new(false)))
}

/// Installs the handler; `false` if the platform refused it (signals then act as by default).
pub fn install() -> bool {
    let stop = stop_flag().clone();
    ctrlc::set_handler(move || {
        if LIVE.swap(false, Ordering::SeqCst) {
            stop.store(true, Ordering::SeqCst);
        } else {
            atomic::remove_temporaries_and_exit(INTERRUPTED);
        }
    })
    .is_ok()
}

/// The flag a real-time run polls; from now on the first signal sets it instead of exiting
/// (for the rest of the command: a signal while the outputs are written lets them finish).
pub fn live() -> Arc<AtomicBool> {
    LIVE.store(true, Ordering::SeqCst);
    stop_flag().clone()
}

/// Whether a signal stopped a real-time run.
pub fn stopped() -> bool {
    stop_flag().load(Ordering::SeqCst)
}
