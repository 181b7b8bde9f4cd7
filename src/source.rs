//! Loading a patch file: size cap, UTF-8 check, never modified.

use crate::error::Error;
use std::path::Path;

/// Patch files larger than this are refused (a generated 100 000-element patch is ~4 MB).
pub const MAX_PATCH_BYTES: u64 = 64 * 1024 * 1024;

#[derive(Clone, Debug)]
pub struct SourceFile {
    pub name: String,
    pub text: String,
}

impl SourceFile {
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Self {
        SourceFile {
            name: name.into(),
            text: text.into(),
        }
    }

    pub fn load(path: &Path) -> Result<Self, Error> {
        let name = path.display().to_string();
        let meta = std::fs::metadata(path).map_err(|e| Error::io(&name, e))?;
        if meta.is_dir() {
            return Err(Error::Input(format!(
                "{name}: is a directory, not a patch file"
            )));
        }
        if meta.len() > MAX_PATCH_BYTES {
            return Err(Error::Input(format!(
                "{name}: {} bytes is over the {} MiB limit for a patch file",
                meta.len(),
                MAX_PATCH_BYTES / (1024 * 1024)
            )));
        }
        let bytes = std::fs::read(path).map_err(|e| Error::io(&name, e))?;
        if bytes.contains(&0) {
            return Err(Error::Input(format!(
                "{name}: looks like a binary file (it contains NUL bytes), not a patch"
            )));
        }
        let text = String::from_utf8(bytes).map_err(|e| {
            let upto = &e.as_bytes()[..e.utf8_error().valid_up_to()];
            let line = upto.iter().filter(|&&b| b == b'\n').count() + 1;
            Error::Input(format!(
                "{name}:{line}: not valid UTF-8 text; save the patch as UTF-8"
            ))
        })?;
        // Editors on some systems start UTF-8 files with a byte-order mark; it is not text.
        let text = match text.strip_prefix('\u{feff}') {
            Some(rest) => rest.to_string(),
            None => text,
        };
        Ok(SourceFile { name, text })
    }

    /// 1-based line and column (in characters) of a byte offset. An offset past the end is the
    /// end; one inside a multi-byte character is that character.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let mut offset = offset.min(self.text.len());
        while !self.text.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        (line, before[line_start..].chars().count() + 1)
    }
}
