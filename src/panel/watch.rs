//! The patch file watched (notify): an edit saved in an editor reloads the panel. Editors
//! write in bursts (a temporary file, a rename), so a reload waits until the directory has
//! been quiet for `QUIET`. The directory is watched, not the file, so a file replaced by a
//! rename is still seen.

use super::state::Shared;
use notify::{RecursiveMode, Watcher};
use std::sync::atomic::Ordering;
use std::sync::mpsc;
use std::sync::Arc;
use std::time::Duration;

/// How long the file must be left alone before it is read.
const QUIET: Duration = Duration::from_millis(150);

/// Starts watching; the watcher lives as long as the returned value.
pub fn start(shared: Arc<Shared>) -> Result<notify::RecommendedWatcher, notify::Error> {
    let (tx, rx) = mpsc::channel();
    let name = shared.path.file_name().map(|n| n.to_os_string());
    let mut watcher = notify::recommended_watcher(move |ev: notify::Result<notify::Event>| {
        if let Ok(ev) = ev {
            if ev.paths.iter().any(|p| p.file_name() == name.as_deref()) {
                let _ = tx.send(());
            }
        }
    })?;
    let dir = match shared.path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => ".".into(),
    };
    watcher.watch(&dir, RecursiveMode::NonRecursive)?;
    std::thread::spawn(move || {
        while rx.recv().is_ok() {
            while rx.recv_timeout(QUIET).is_ok() {}
            if shared.stop.load(Ordering::SeqCst) {
                return;
            }
            super::reload(&shared);
        }
    });
    Ok(watcher)
}
