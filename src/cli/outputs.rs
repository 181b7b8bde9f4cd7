//! The outputs a command will write, checked before it runs: none coincides with another or
//! with an input (the patch, its included files, the machine profile, the golden trace), none
//! is a read-only file (without `--force`), every plot has a known format; `-` (standard
//! output) moves the human-readable report to standard error.

use crate::compiler::Compiled;
use crate::error::Error;
use crate::output::{atomic, stdout};
use std::path::{Path, PathBuf};

/// An output option and its value: (`--csv`, `o.csv`).
pub type Named<'a> = (&'static str, &'a Path);

/// Collects `(flag, Option<path>)` pairs into the outputs actually asked for.
pub fn asked<'a>(outputs: &[(&'static str, &'a Option<PathBuf>)]) -> Vec<Named<'a>> {
    outputs
        .iter()
        .filter_map(|(flag, p)| p.as_deref().map(|p| (*flag, p)))
        .collect()
}

/// What a path stands for, to compare two of them: the canonical path (for an output not
/// yet written, the canonical directory and the name), and on Unix the file's inode, so a
/// hard link to an input is caught as well.
#[derive(Debug)]
struct Identity {
    stdout: bool,
    path: Option<PathBuf>,
    inode: Option<(u64, u64)>,
}

impl Identity {
    fn of(p: &Path) -> Identity {
        if atomic::is_stdout(p) {
            return Identity {
                stdout: true,
                path: None,
                inode: None,
            };
        }
        let target = atomic::resolve(p).unwrap_or_else(|_| p.to_path_buf());
        let path = std::fs::canonicalize(&target).ok().or_else(|| {
            let dir = match target.parent() {
                Some(d) if !d.as_os_str().is_empty() => d,
                _ => Path::new("."),
            };
            Some(std::fs::canonicalize(dir).ok()?.join(target.file_name()?))
        });
        Identity {
            stdout: false,
            path,
            inode: inode(&target),
        }
    }

    fn same(&self, other: &Identity) -> bool {
        (self.stdout && other.stdout)
            || (self.path.is_some() && self.path == other.path)
            || (self.inode.is_some() && self.inode == other.inode)
    }
}

#[cfg(unix)]
fn inode(p: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(p).ok().map(|m| (m.dev(), m.ino()))
}
#[cfg(not(unix))]
fn inode(_: &Path) -> Option<(u64, u64)> {
    None
}

/// The files a compile read, described for a message: the patch, every included file, the
/// machine profile.
fn inputs(patch: &Path, compiled: &Compiled) -> Vec<(String, PathBuf)> {
    let mut v = vec![("the input patch".to_string(), patch.to_path_buf())];
    let files = &compiled.files;
    // File 0 is the patch; included files are the entries that are not subcircuit instances.
    for id in 1..files.len() {
        let id = id as crate::span::FileId;
        if files.origin(id).is_none() {
            let name = files.name(id);
            v.push((format!("the included file {name}"), PathBuf::from(name)));
        }
    }
    if let Some(m) = &compiled.graph.machine.file {
        v.push((format!("the machine profile {m}"), PathBuf::from(m)));
    }
    v
}

/// Everything checked before a command runs; `golden` is `--expect`'s file.
pub fn guard(
    patch: &Path,
    compiled: &Compiled,
    golden: Option<&Path>,
    outputs: &[Named],
    force: bool,
) -> Result<(), Error> {
    atomic::replace_read_only(force);
    let ids: Vec<Identity> = outputs.iter().map(|(_, p)| Identity::of(p)).collect();
    for (i, (flag, p)) in outputs.iter().enumerate() {
        for ((other, q), qid) in outputs[..i].iter().zip(&ids) {
            if ids[i].same(qid) {
                return Err(Error::Input(format!(
                    "{other} {} and {flag} {} are the same file: one would overwrite the other; \
                     give each output its own file",
                    q.display(),
                    p.display()
                )));
            }
        }
    }
    if let Some(g) = golden {
        let gid = Identity::of(g);
        for ((flag, p), id) in outputs.iter().zip(&ids) {
            if id.same(&gid) {
                return Err(Error::Input(format!(
                    "{flag} {} is the golden trace of --expect {}: the run would replace it and \
                     then compare with itself; write the trace to another file",
                    p.display(),
                    g.display()
                )));
            }
        }
    }
    for (what, input) in inputs(patch, compiled) {
        let iid = Identity::of(&input);
        for ((flag, p), id) in outputs.iter().zip(&ids) {
            if !id.stdout && id.same(&iid) {
                return Err(Error::Input(format!(
                    "{}: refusing to overwrite {what} with an output ({flag})",
                    p.display()
                )));
            }
        }
    }
    for (flag, p) in outputs {
        if flag.ends_with("plot") {
            check_plot_extension(flag, p)?;
        } else if atomic::is_stdout(p) {
            stdout::report_on_stderr();
        }
    }
    for (_, p) in outputs {
        atomic::check(p)?;
    }
    Ok(())
}

/// Fails before the run, not after it, when the plot format is unknown.
pub fn check_plot_extension(flag: &str, p: &Path) -> Result<(), Error> {
    let ext = p
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("png" | "svg") => Ok(()),
        _ if atomic::is_stdout(p) => Err(Error::Input(format!(
            "{flag} -: a plot is written to a file (.png or .svg); `-` (standard output) is for CSV"
        ))),
        _ => Err(Error::Input(format!(
            "{flag} {}: the plot format comes from the extension: .png or .svg",
            p.display()
        ))),
    }
}
