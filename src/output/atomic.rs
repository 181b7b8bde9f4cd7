//! Outputs are written whole or not at all: into a temporary file beside the target, then
//! renamed into place.

use crate::error::Error;
use std::io::Write;
use std::path::Path;

/// Writes `path` through `fill`; on any failure the target is left as it was.
pub fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), Error> {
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
    let mut tmp = tempfile::Builder::new()
        .prefix(".analog-")
        .tempfile_in(dir)
        .map_err(|e| {
            Error::Output(format!(
                "{shown}: cannot create a file in {}: {e}",
                dir.display()
            ))
        })?;
    {
        let mut buf = std::io::BufWriter::new(tmp.as_file_mut());
        fill(&mut buf).map_err(|e| Error::Output(format!("{shown}: {e}")))?;
        buf.flush()
            .map_err(|e| Error::Output(format!("{shown}: {e}")))?;
    }
    tmp.as_file()
        .sync_all()
        .map_err(|e| Error::Output(format!("{shown}: {e}")))?;
    // A temporary file is private (0600); an output keeps the target's mode, or gets 0644.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(path).map_or(0o644, |m| m.permissions().mode() & 0o777);
        let _ = tmp
            .as_file()
            .set_permissions(std::fs::Permissions::from_mode(mode));
    }
    tmp.persist(path)
        .map_err(|e| Error::Output(format!("{shown}: {}", e.error)))?;
    Ok(())
}

/// Writes bytes produced in memory (plots render to a buffer first).
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    write_atomically(path, |w| w.write_all(bytes))
}
