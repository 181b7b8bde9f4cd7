//! Outputs are written whole or not at all: into a temporary file beside the target, then
//! renamed into place. [`Pending`] is the streaming form (open → write → commit; dropped
//! uncommitted, the temporary file is removed and the target left as it was).

use crate::error::Error;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// An output being written: a buffered temporary file beside its target.
pub struct Pending {
    path: PathBuf,
    out: BufWriter<tempfile::NamedTempFile>,
}

/// Opens `path` for writing: creates the temporary file beside it (or says why it cannot).
pub fn open(path: &Path) -> Result<Pending, Error> {
    let shown = path.display();
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(Error::Output(format!(
            "{shown}: the directory {} does not exist",
            dir.display()
        )));
    }
    let tmp = tempfile::Builder::new()
        .prefix(".analog-")
        .tempfile_in(dir)
        .map_err(|e| {
            Error::Output(format!(
                "{shown}: cannot create a file in {}: {e}",
                dir.display()
            ))
        })?;
    Ok(Pending {
        path: path.to_path_buf(),
        out: BufWriter::with_capacity(1 << 16, tmp),
    })
}

impl Pending {
    /// The target, for messages.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// An I/O error as an output error naming the target.
    pub fn error(&self, e: impl std::fmt::Display) -> Error {
        Error::Output(format!("{}: {e}", self.path.display()))
    }

    /// Flushes, syncs and renames the temporary file over the target.
    pub fn commit(self) -> Result<(), Error> {
        let shown = self.path.display().to_string();
        let fail = |e: &dyn std::fmt::Display| Error::Output(format!("{shown}: {e}"));
        let tmp = self.out.into_inner().map_err(|e| fail(e.error()))?;
        tmp.as_file().sync_all().map_err(|e| fail(&e))?;
        // A temporary file is private (0600); an output keeps the target's mode, or gets 0644.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode =
                std::fs::metadata(&self.path).map_or(0o644, |m| m.permissions().mode() & 0o777);
            let _ = tmp
                .as_file()
                .set_permissions(std::fs::Permissions::from_mode(mode));
        }
        tmp.persist(&self.path).map_err(|e| fail(&e.error))?;
        Ok(())
    }
}

impl Write for Pending {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.out.write(buf)
    }
    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        self.out.write_all(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

/// Writes `path` through `fill`; on any failure the target is left as it was.
pub fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), Error> {
    let mut out = open(path)?;
    fill(&mut out).map_err(|e| out.error(e))?;
    out.commit()
}

/// Writes bytes produced in memory (plots render to a buffer first).
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    write_atomically(path, |w| w.write_all(bytes))
}
