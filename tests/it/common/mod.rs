//! Running the real binary from integration tests.
#![allow(dead_code)] // each test crate uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `analog` with `args` in the crate's root.
pub fn analog(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_analog"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs")
}

/// Runs `analog` with `args` (output discarded) and returns its exit code and its peak
/// resident memory in bytes, from the kernel's accounting of the child (`wait4`).
#[cfg(unix)]
#[allow(clippy::zombie_processes)] // waited for by `wait4`, which `Child` does not see
pub fn peak_rss(args: &[&str]) -> (i32, u64) {
    use std::process::Stdio;
    let child = Command::new(env!("CARGO_BIN_EXE_analog"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("the binary runs");
    let mut status = 0;
    // SAFETY: rusage is plain data; the pid is our own child, waited for once (never again
    // through `Child`).
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = unsafe { libc::wait4(child.id() as libc::pid_t, &mut status, 0, &mut usage) };
    assert_eq!(pid, child.id() as libc::pid_t, "wait4");
    let code = if libc::WIFEXITED(status) {
        libc::WEXITSTATUS(status)
    } else {
        -1
    };
    // Linux reports ru_maxrss in kilobytes.
    (code, usage.ru_maxrss as u64 * 1024)
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn code(o: &Output) -> i32 {
    o.status.code().expect("exited")
}

/// Writes `text` to `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Resolves `request` (pots within 0..1) and runs the patch with it.
pub fn run(
    c: &mut analog::compiler::Compiled,
    request: &analog::setup::Request,
) -> Result<analog::simulate::Run, analog::error::Error> {
    use analog::setup::{PotRange, Setup};
    let setup = Setup::new(c, request, PotRange::Machine)?;
    analog::simulate::run(c, &setup)
}

/// Compiles and runs `src` with its own settings (panics with the diagnostics if it fails).
pub fn simulate(src: &str) -> analog::simulate::Run {
    let file = analog::source::SourceFile::new("t.patch", src);
    let mut c = analog::compiler::compile(&file).unwrap_or_else(|e| panic!("{e:?}"));
    run(&mut c, &analog::setup::Request::default()).unwrap()
}

/// The value of `channel` at the sample at time `t`.
pub fn at(r: &analog::simulate::Run, channel: &str, t: f64) -> f64 {
    let i = r
        .trace
        .time
        .iter()
        .position(|&x| (x - t).abs() < 1e-9)
        .unwrap_or_else(|| panic!("no sample at {t}"));
    r.trace.column(channel).unwrap()[i]
}

pub fn close(a: f64, b: f64, tol: f64) {
    assert!((a - b).abs() <= tol, "{a} vs {b} (tolerance {tol})");
}

pub mod panel;
