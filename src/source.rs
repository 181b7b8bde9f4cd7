//! Loading a patch file (size cap, UTF-8 check, never modified), and the map of every text a
//! compile read — the patch, its included files and one entry per subcircuit instance.

use crate::error::{Error, FileProblem};
use crate::span::{FileId, Span};
use codespan_reporting::files::{Error as FilesError, Files, SimpleFiles};
use std::ops::Range;
use std::path::Path;
use std::sync::Arc;

/// Patch files larger than this are refused (a generated 100 000-element patch is ~4 MB).
pub const MAX_PATCH_BYTES: u64 = 64 * 1024 * 1024;

#[derive(Clone, Debug)]
/// A patch's text and the name it is known by (its path, or any label) in diagnostics.
pub struct SourceFile {
    /// The name diagnostics show: the path as given.
    pub name: String,
    /// The whole text, checked UTF-8 with no NUL bytes when loaded.
    pub text: String,
}

impl SourceFile {
    /// A patch from text in memory, under `name`.
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Self {
        SourceFile {
            name: name.into(),
            text: text.into(),
        }
    }

    /// Reads a patch file, refusing directories, binary files, non-UTF-8 text and files over `MAX_PATCH_BYTES`.
    pub fn load(path: &Path) -> Result<Self, Error> {
        let name = path.display().to_string();
        let meta = std::fs::metadata(path).map_err(|e| Error::io(&name, e))?;
        if meta.is_dir() {
            return Err(Error::file(&name, None, FileProblem::Directory));
        }
        if meta.len() > MAX_PATCH_BYTES {
            let problem = FileProblem::TooLarge {
                bytes: meta.len(),
                limit_mib: MAX_PATCH_BYTES / (1024 * 1024),
            };
            return Err(Error::file(&name, None, problem));
        }
        let bytes = std::fs::read(path).map_err(|e| Error::io(&name, e))?;
        if bytes.contains(&0) {
            return Err(Error::file(&name, None, FileProblem::Binary));
        }
        let text = String::from_utf8(bytes).map_err(|e| {
            let upto = &e.as_bytes()[..e.utf8_error().valid_up_to()];
            let line = upto.iter().filter(|&&b| b == b'\n').count() + 1;
            Error::file(&name, Some(line), FileProblem::NotUtf8)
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
        line_col(&self.text, offset)
    }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

/// Where a subcircuit instance was written: the file id of an instance expansion maps to its
/// definition's text and remembers the instance line, so a diagnostic can name both.
#[derive(Clone, Debug, PartialEq)]
pub struct Origin {
    /// The instance line (in the file of the including level).
    pub at: Span,
    /// The instance's full name (`L1`, or `D1.L1` for an instance inside an instance).
    pub instance: String,
    /// The subcircuit definition it instantiates.
    pub subcircuit: String,
    /// Where each parameter's value was written: at the instance, or as the default.
    pub params: Vec<(String, Span)>,
}

#[derive(Clone, Debug)]
struct Entry {
    /// Index of the text in `texts`.
    text: usize,
    origin: Option<Origin>,
}

/// Every file id of one compile: file 0 is the patch; included files and subcircuit instances
/// follow. Texts are shared, so an instance costs an entry, not a copy of its file.
#[derive(Clone, Debug)]
pub struct SourceMap {
    texts: SimpleFiles<String, Arc<str>>,
    entries: Vec<Entry>,
}

impl Default for SourceMap {
    /// A map of one empty, nameless file.
    fn default() -> Self {
        SourceMap::new(&SourceFile::new("", ""))
    }
}

impl SourceMap {
    /// A map holding `root` as file 0.
    pub fn new(root: &SourceFile) -> Self {
        let mut map = SourceMap {
            texts: SimpleFiles::new(),
            entries: Vec::new(),
        };
        map.add_file(root.clone());
        map
    }

    /// Adds a file read by the compile (an include) and returns its id.
    pub fn add_file(&mut self, file: SourceFile) -> FileId {
        let text = self.texts.add(file.name, Arc::from(file.text));
        self.push(Entry { text, origin: None })
    }

    /// A new file id for one instance of a subcircuit defined in file `of`.
    pub fn add_instance(&mut self, of: FileId, origin: Origin) -> FileId {
        let text = self.entry(of).text;
        self.push(Entry {
            text,
            origin: Some(origin),
        })
    }

    fn push(&mut self, entry: Entry) -> FileId {
        self.entries.push(entry);
        FileId::try_from(self.entries.len() - 1).expect("fewer than 2^32 files and instances")
    }

    fn entry(&self, id: FileId) -> &Entry {
        // Ids only come from this map; an unknown one is the patch itself.
        self.entries
            .get(id as usize)
            .unwrap_or_else(|| &self.entries[0])
    }

    fn file(&self, id: FileId) -> &codespan_reporting::files::SimpleFile<String, Arc<str>> {
        self.texts
            .get(self.entry(id).text)
            .expect("every entry's text is in the map")
    }

    /// The name of file `id`: a path, or an instance's name.
    pub fn name(&self, id: FileId) -> &str {
        self.file(id).name()
    }

    /// The text of file `id`.
    pub fn text(&self, id: FileId) -> &str {
        self.file(id).source()
    }

    /// Which physical text a file id shows (instances of one definition share it).
    pub fn text_id(&self, id: FileId) -> usize {
        self.entry(id).text
    }

    /// The instance a file id expands, if it is one.
    pub fn origin(&self, id: FileId) -> Option<&Origin> {
        self.entry(id).origin.as_ref()
    }

    /// The instances around `id`, innermost first (empty outside subcircuits).
    pub fn origins(&self, id: FileId) -> Vec<&Origin> {
        let mut chain = Vec::new();
        let mut at = id;
        while let Some(o) = self.origin(at) {
            chain.push(o);
            if chain.len() > self.entries.len() {
                break;
            }
            at = o.at.file;
        }
        chain
    }

    /// 1-based line and column (in characters) of the start of `span` in its file.
    pub fn line_col(&self, span: Span) -> (usize, usize) {
        line_col(self.text(span.file), span.start)
    }

    /// Number of file ids (files and instances).
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether the map holds no file.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

impl<'a> Files<'a> for SourceMap {
    type FileId = FileId;
    type Name = &'a str;
    type Source = &'a str;

    fn name(&'a self, id: FileId) -> Result<&'a str, FilesError> {
        Ok(SourceMap::name(self, id))
    }

    fn source(&'a self, id: FileId) -> Result<&'a str, FilesError> {
        Ok(self.text(id))
    }

    fn line_index(&'a self, id: FileId, byte_index: usize) -> Result<usize, FilesError> {
        self.texts.line_index(self.entry(id).text, byte_index)
    }

    fn line_range(&'a self, id: FileId, line_index: usize) -> Result<Range<usize>, FilesError> {
        self.texts.line_range(self.entry(id).text, line_index)
    }
}
