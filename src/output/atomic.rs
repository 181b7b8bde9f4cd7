//! Outputs are written whole or not at all, and never clobber what the path stands for.
//!
//! Where an output goes depends on what its path names (after following symbolic links, so
//! a link keeps pointing at its file and the file gets the new content):
//!
//! - nothing yet, or a regular file with one link: a temporary file `.analog-XXXXXX` beside
//!   it, renamed over it at the end (atomic: a reader sees the old file or the new one);
//! - a regular file with several hard links: the content is made whole in a temporary file
//!   first, then copied into the file in place, the one way all its names see the new
//!   content (a rename would split the link);
//! - a character device, FIFO or other special file (`/dev/null`, `/dev/stdout`, a named
//!   pipe): written directly, never replaced by a regular file;
//! - `-`: standard output (a closed pipe ends it quietly, see [`super::stdout`]).
//!
//! A read-only file (no write permission bit, e.g. a 0444 golden trace) is refused unless
//! [`replace_read_only`] was set (`--force`); the replacement keeps the file's mode.
//!
//! Temporary files are registered while they exist, so that a signal handler can remove
//! them before the process exits ([`remove_temporaries_and_exit`]); the handler and the
//! final rename (or in-place copy) exclude each other, so an interrupted command leaves each
//! output as it was or whole.

use super::stdout;
use crate::error::{Error, OutputProblem};
use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};

/// `--force`: replace read-only files too.
static FORCE: AtomicBool = AtomicBool::new(false);

/// The temporary files that exist now, by id.
static TEMPORARIES: Mutex<Vec<(u64, PathBuf)>> = Mutex::new(Vec::new());
static NEXT_ID: AtomicU64 = AtomicU64::new(0);

fn temporaries() -> MutexGuard<'static, Vec<(u64, PathBuf)>> {
    TEMPORARIES.lock().unwrap_or_else(|p| p.into_inner())
}

/// Lets outputs replace read-only files (`--force`) for the rest of the process.
pub fn replace_read_only(yes: bool) {
    FORCE.store(yes, Ordering::Relaxed);
}

/// Removes every temporary output file, then exits with `code` (from a signal handler).
/// Holding the registry while exiting keeps a rename or in-place copy from starting.
pub fn remove_temporaries_and_exit(code: i32) -> ! {
    let held = temporaries();
    for (_, p) in held.iter() {
        let _ = fs::remove_file(p);
    }
    std::process::exit(code)
}

/// The standard-output path.
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// `path` with its symbolic links followed to the path that will be written (which may not
/// exist yet: a dangling link creates its target, as the shell's `>` does).
pub fn resolve(path: &Path) -> Result<PathBuf, Error> {
    let mut p = path.to_path_buf();
    // The kernel's own limit on nested links (ELOOP) is 40.
    for _ in 0..40 {
        match fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let link =
                    fs::read_link(&p).map_err(|e| Error::output(path.display().to_string(), e))?;
                p = match p.parent() {
                    Some(dir) => dir.join(link),
                    None => link,
                };
            }
            _ => return Ok(p),
        }
    }
    Err(Error::output(
        path.display().to_string(),
        OutputProblem::LinkLoop,
    ))
}

/// How an output path is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Strategy {
    Stdout,
    /// A special file: opened and written as it is.
    Direct,
    /// A temporary file renamed over the target (absent, or a file with one link).
    Replace,
    /// A temporary file copied into the target (a file with several hard links).
    InPlace,
}

struct Plan {
    target: PathBuf,
    strategy: Strategy,
    /// The mode the written file gets: the target's, or 0644 for a new file.
    #[cfg_attr(not(unix), allow(dead_code))]
    mode: u32,
}

fn plan(path: &Path) -> Result<Plan, Error> {
    if is_stdout(path) {
        return Ok(Plan {
            target: path.to_path_buf(),
            strategy: Strategy::Stdout,
            mode: 0,
        });
    }
    // A special file reached through links (`/dev/stdout` → `/proc/self/fd/1` → a pipe) is
    // opened by the name given: the kernel follows what `read_link` cannot.
    if let Ok(m) = fs::metadata(path) {
        if !m.is_file() && !m.is_dir() {
            return Ok(Plan {
                target: path.to_path_buf(),
                strategy: Strategy::Direct,
                mode: 0,
            });
        }
    }
    let target = resolve(path)?;
    let fail = |problem: OutputProblem| Error::Output {
        path: path.display().to_string(),
        link: (target != path).then(|| target.display().to_string()),
        problem,
    };
    let meta = match fs::metadata(&target) {
        Ok(m) => Some(m),
        Err(e) if e.kind() == io::ErrorKind::NotFound => None,
        Err(e) => return Err(fail(e.into())),
    };
    let Some(meta) = meta else {
        let dir = directory(&target);
        if !dir.is_dir() {
            return Err(fail(OutputProblem::NoDirectory(dir.display().to_string())));
        }
        return Ok(Plan {
            target,
            strategy: Strategy::Replace,
            mode: 0o644,
        });
    };
    if meta.is_dir() {
        return Err(fail(OutputProblem::Directory));
    }
    if !meta.is_file() {
        return Ok(Plan {
            target,
            strategy: Strategy::Direct,
            mode: 0,
        });
    }
    if meta.permissions().readonly() && !FORCE.load(Ordering::Relaxed) {
        let mode = cfg!(unix).then(|| mode_of(&meta) & 0o777);
        return Err(fail(OutputProblem::ReadOnly { mode }));
    }
    Ok(Plan {
        target,
        strategy: if links(&meta) > 1 {
            Strategy::InPlace
        } else {
            Strategy::Replace
        },
        mode: mode_of(&meta),
    })
}

#[cfg(unix)]
fn links(m: &fs::Metadata) -> u64 {
    std::os::unix::fs::MetadataExt::nlink(m)
}
#[cfg(not(unix))]
fn links(_: &fs::Metadata) -> u64 {
    1
}

#[cfg(unix)]
fn mode_of(m: &fs::Metadata) -> u32 {
    std::os::unix::fs::PermissionsExt::mode(&m.permissions()) & 0o7777
}
#[cfg(not(unix))]
fn mode_of(_: &fs::Metadata) -> u32 {
    0o644
}

fn directory(target: &Path) -> &Path {
    match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Refuses, before anything runs, an output that could not be written: a read-only file
/// (without `--force`), a directory, a missing directory.
pub fn check(path: &Path) -> Result<(), Error> {
    plan(path).map(|_| ())
}

enum Inner {
    Stdout(BufWriter<stdout::Stdout>),
    Direct(BufWriter<File>),
    Temporary(BufWriter<tempfile::NamedTempFile>),
}

/// An output being written: `create`, write through `Write`, then `commit`. Dropped without
/// `commit` (an error, a panic), it leaves the target as it was.
pub struct Output {
    shown: String,
    plan: Plan,
    inner: Option<Inner>,
    /// The registry entry of the temporary file, while there is one.
    id: Option<u64>,
}

impl Output {
    /// Opens the output `path` (see the module's documentation for what each kind of path gets).
    pub fn create(path: &Path) -> Result<Output, Error> {
        let shown = path.display().to_string();
        let plan = plan(path)?;
        let fail = |e: io::Error| Error::output(&shown, e);
        let (inner, id) = match plan.strategy {
            Strategy::Stdout => (Inner::Stdout(BufWriter::new(stdout::Stdout)), None),
            Strategy::Direct => {
                let f = fs::OpenOptions::new()
                    .write(true)
                    .open(&plan.target)
                    .map_err(fail)?;
                (Inner::Direct(BufWriter::new(f)), None)
            }
            Strategy::Replace | Strategy::InPlace => {
                let dir = directory(&plan.target);
                // Created and registered in one step, so a signal cannot leave it behind.
                let mut held = temporaries();
                let tmp = tempfile::Builder::new()
                    .prefix(".analog-")
                    .tempfile_in(dir)
                    .map_err(|source| {
                        let dir = dir.display().to_string();
                        Error::output(&shown, OutputProblem::CreateIn { dir, source })
                    })?;
                let id = NEXT_ID.fetch_add(1, Ordering::Relaxed);
                held.push((id, tmp.path().to_path_buf()));
                (Inner::Temporary(BufWriter::new(tmp)), Some(id))
            }
        };
        Ok(Output {
            shown,
            plan,
            inner: Some(inner),
            id,
        })
    }

    /// An I/O error while writing this output, as the error the CLI reports (exit 4).
    pub fn error(&self, e: io::Error) -> Error {
        Error::output(&self.shown, e)
    }

    /// Gives the output up: the target stays as it was (what dropping it does, said aloud).
    pub fn abort(self) {}

    /// Finishes the output: flushed, synced, and moved or copied into place.
    pub fn commit(mut self) -> Result<(), Error> {
        let inner = self.inner.take().expect("an output is committed once");
        let fail = |e: io::Error| Error::output(&self.shown, e);
        match inner {
            Inner::Stdout(mut w) => w.flush().map_err(fail),
            Inner::Direct(w) => {
                w.into_inner().map_err(|e| fail(e.into_error()))?;
                Ok(())
            }
            Inner::Temporary(w) => {
                let tmp = w.into_inner().map_err(|e| fail(e.into_error()))?;
                tmp.as_file().sync_all().map_err(fail)?;
                #[cfg(unix)]
                {
                    use std::os::unix::fs::PermissionsExt;
                    // A temporary file is private (0600); the output keeps the target's mode.
                    let _ = tmp
                        .as_file()
                        .set_permissions(fs::Permissions::from_mode(self.plan.mode));
                }
                let mut held = temporaries();
                let done = match self.plan.strategy {
                    Strategy::InPlace => {
                        let copied = copy_into(tmp.path(), &self.plan.target).map_err(fail);
                        // Removed while registered: a signal cannot find it unlisted.
                        drop(tmp);
                        copied
                    }
                    _ => tmp
                        .persist(&self.plan.target)
                        .map(|_| ())
                        .map_err(|e| fail(e.error)),
                };
                if let Some(id) = self.id.take() {
                    held.retain(|(i, _)| *i != id);
                }
                done
            }
        }
    }
}

/// Copies the finished content `from` into the existing file `to`, keeping its inode (and
/// so its other names). Overwrites first and truncates last, so the file is never shorter
/// than the new content while it is copied.
fn copy_into(from: &Path, to: &Path) -> io::Result<()> {
    let mut src = File::open(from)?;
    let mut dst = fs::OpenOptions::new().write(true).open(to)?;
    let n = io::copy(&mut src, &mut dst)?;
    dst.set_len(n)?;
    dst.sync_all()
}

impl Write for Output {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self.inner.as_mut() {
            Some(Inner::Stdout(w)) => w.write(buf),
            Some(Inner::Direct(w)) => w.write(buf),
            Some(Inner::Temporary(w)) => w.write(buf),
            None => Ok(0),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match self.inner.as_mut() {
            Some(Inner::Stdout(w)) => w.flush(),
            Some(Inner::Direct(w)) => w.flush(),
            Some(Inner::Temporary(w)) => w.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for Output {
    fn drop(&mut self) {
        // Aborted: the temporary file is removed (by `NamedTempFile`) and unregistered.
        let mut held = temporaries();
        drop(self.inner.take());
        if let Some(id) = self.id.take() {
            held.retain(|(i, _)| *i != id);
        }
    }
}

/// Writes `path` through `fill`; on any failure the target is left as it was.
pub fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), Error> {
    let mut out = Output::create(path)?;
    if let Err(e) = fill(&mut out).and_then(|_| out.flush()) {
        return Err(out.error(e));
    }
    out.commit()
}

/// Writes bytes produced in memory (plots render to a buffer first).
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    write_atomically(path, |w| w.write_all(bytes))
}
