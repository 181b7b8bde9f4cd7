//! Standard output that a closed pipe ends quietly (`analog roots … | head -1`): once the
//! reader has gone, the rest of the report is dropped, nothing panics, and the command goes
//! on to write every file it was asked for and exit with the code it would have had.
//! Any other write error (a full disk behind `>`) is kept and reported at the end, exit 4.

use crate::error::Error;
use std::io::{self, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// The reader of standard output has gone (EPIPE).
static CLOSED: AtomicBool = AtomicBool::new(false);
/// The report goes to standard error because a CSV (`-`) holds standard output.
static REPORT_ON_STDERR: AtomicBool = AtomicBool::new(false);
/// The first write error other than a closed pipe, and what was being written.
static FAILED: Mutex<Option<(&str, io::Error)>> = Mutex::new(None);

/// Standard output as a `Write` that treats a closed pipe as the end of the stream: writes
/// after it succeed and go nowhere.
#[derive(Clone, Copy, Debug, Default)]
pub struct Stdout;

fn swallow_closed<T>(r: io::Result<T>, done: T) -> io::Result<T> {
    match r {
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => {
            CLOSED.store(true, Ordering::Relaxed);
            Ok(done)
        }
        other => other,
    }
}

impl Write for Stdout {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if is_closed() {
            return Ok(buf.len());
        }
        swallow_closed(io::stdout().lock().write(buf), buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        if is_closed() {
            return Ok(());
        }
        swallow_closed(io::stdout().lock().flush(), ())
    }
}

/// Whether standard output's reader has gone.
pub fn is_closed() -> bool {
    CLOSED.load(Ordering::Relaxed)
}

/// Sends the human-readable report to standard error from now on (a CSV holds stdout).
pub fn report_on_stderr() {
    REPORT_ON_STDERR.store(true, Ordering::Relaxed);
}

fn keep(e: io::Error, what: &'static str) {
    let mut failed = FAILED.lock().unwrap_or_else(|p| p.into_inner());
    failed.get_or_insert((what, e));
}

/// Where the human-readable report goes: standard output, or standard error when a CSV
/// holds standard output. Its errors are kept for [`finish`], never returned: a report that
/// cannot be shown must not stop the outputs that follow it.
#[derive(Clone, Copy, Debug, Default)]
pub struct Report;

impl Write for Report {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if REPORT_ON_STDERR.load(Ordering::Relaxed) {
            let _ = io::stderr().lock().write_all(buf);
        } else if let Err(e) = Stdout.write_all(buf) {
            keep(e, "standard output");
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        if !REPORT_ON_STDERR.load(Ordering::Relaxed) {
            if let Err(e) = Stdout.flush() {
                keep(e, "standard output");
            }
        }
        Ok(())
    }
}

/// Prints part of the report (what `print!` did), never panicking.
pub fn report(args: std::fmt::Arguments) {
    let _ = Report.write_fmt(args);
}

/// Prints to standard error (what `eprint!` did), ignoring a closed or broken stderr.
pub fn warn(args: std::fmt::Arguments) {
    let _ = io::stderr().lock().write_fmt(args);
}

/// Flushes standard output at the end of a command: a closed pipe is a quiet success, any
/// other failure an output error.
pub fn finish() -> Result<(), Error> {
    if let Err(e) = Stdout.flush() {
        keep(e, "standard output");
    }
    let failed = FAILED.lock().unwrap_or_else(|p| p.into_inner()).take();
    match failed {
        Some((what, e)) => Err(Error::output(what, e)),
        None => Ok(()),
    }
}
