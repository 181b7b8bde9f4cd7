//! `include "lib/filters.patch"`: reads the files a patch includes, parses them and splices
//! their statements and definitions into one AST, every span numbered with its file.
//!
//! Search order for an include path: relative to the directory of the including file; then
//! the standard library built into the program (`patches/lib/` of the source tree, addressed
//! as `lib/NAME.patch`). A file already included is not read again (so two libraries may
//! both include a third); a file that includes itself, directly or through others, is an
//! `include-cycle` error, and a chain deeper than [`MAX_INCLUDE_DEPTH`] an `include-depth`
//! error (the walk recurses once per level, so the cap also bounds the stack).

use crate::code::Code;
use crate::diagnostic::Diagnostic;
use crate::parser::{self, Directive, Patch, Refile, Statement, Value};
use crate::source::{SourceFile, SourceMap};
use crate::span::{FileId, Span};
use std::path::{Path, PathBuf};

/// The standard library: (path as included, text), built into the program.
pub const LIBRARY: &[(&str, &str)] = &[(
    "lib/filters.patch",
    include_str!("../../patches/lib/filters.patch"),
)];

/// Files included inside included files, at most this deep (as subcircuits are capped by
/// `expand::MAX_DEPTH`); no real patch comes close, and 8000 levels would overflow the stack.
pub const MAX_INCLUDE_DEPTH: usize = 64;

/// The name the standard library's files are shown under in diagnostics.
const LIBRARY_PREFIX: &str = "<std>/";

/// Where a loaded file lives, for includes relative to it.
#[derive(Clone, Debug, PartialEq)]
enum Home {
    Disk(PathBuf),
    /// A directory of the built-in library (`lib`).
    Library(String),
}

struct Loader<'a> {
    sources: &'a mut SourceMap,
    errors: Vec<Diagnostic>,
    /// Identity keys of the files being included (the include chain).
    stack: Vec<(String, String)>,
    /// Identity keys of every file read so far.
    done: Vec<String>,
}

/// Parses file 0 of `sources` and every file it includes. Returns the merged AST (without
/// `include` lines) and the diagnostics: the patch's own parse errors first, unchanged.
pub fn load(sources: &mut SourceMap) -> (Patch, Vec<Diagnostic>) {
    let name = sources.name(0).to_string();
    let (patch, mut first) = parser::parse(sources.text(0));
    super::sniff::sniff(&name, sources.text(0), &mut first);
    let root = Path::new(&name);
    let key = identity(root).unwrap_or_else(|| name.clone());
    let home = Home::Disk(root.parent().map(Path::to_path_buf).unwrap_or_default());
    let mut loader = Loader {
        sources,
        errors: Vec::new(),
        stack: vec![(key.clone(), name)],
        done: vec![key],
    };
    let mut out = Patch::default();
    loader.splice(patch, &home, &mut out);
    first.append(&mut loader.errors);
    (out, first)
}

/// A disk file's identity: its canonical path (the same file reached by two paths is one).
fn identity(path: &Path) -> Option<String> {
    std::fs::canonicalize(path)
        .ok()
        .map(|p| p.display().to_string())
}

enum Found {
    Disk(PathBuf),
    Library(&'static str, &'static str),
}

impl Loader<'_> {
    /// Appends `patch`'s statements to `out`, replacing each `include` by the included file.
    fn splice(&mut self, patch: Patch, home: &Home, out: &mut Patch) {
        out.definitions.extend(patch.definitions);
        for stmt in patch.statements {
            match stmt {
                Statement::Directive(d) if d.keyword.node == "include" => {
                    self.include(&d, home, out)
                }
                other => out.statements.push(other),
            }
        }
    }

    fn include(&mut self, d: &Directive, home: &Home, out: &mut Patch) {
        let (path, at) = match d.args.as_slice() {
            [a] if a.key.is_none() => match &a.value.node {
                Value::Text(t) | Value::Word(t) => (t.clone(), a.value.span),
                _ => return self.bad_args(d),
            },
            _ => return self.bad_args(d),
        };
        let (found, tried) = find(home, &path);
        let Some(found) = found else {
            let names: Vec<&str> = LIBRARY.iter().map(|(n, _)| *n).collect();
            let hint = crate::suggest::did_you_mean(&path, names.iter().copied())
                .unwrap_or_else(|| format!("the standard library has: {}", names.join(", ")));
            self.errors.push(
                Diagnostic::error(
                    Code::MissingFile,
                    at,
                    format!("cannot find the included file `{path}`"),
                )
                .with_hint(format!("looked for {}; {hint}", tried.join(" and "))),
            );
            return;
        };
        if self.stack.len() > MAX_INCLUDE_DEPTH {
            return self.too_deep(at);
        }
        let (key, file, home) = match found {
            Found::Disk(p) => {
                let key = identity(&p).unwrap_or_else(|| p.display().to_string());
                if self.check_cycle(&key, at) {
                    return;
                }
                match SourceFile::load(&p) {
                    Ok(f) => {
                        let dir = p.parent().map(Path::to_path_buf).unwrap_or_default();
                        (key, f, Home::Disk(dir))
                    }
                    Err(e) => {
                        self.errors.push(Diagnostic::error(
                            Code::MissingFile,
                            at,
                            format!("cannot read the included file: {e}"),
                        ));
                        return;
                    }
                }
            }
            Found::Library(name, text) => {
                let key = format!("{LIBRARY_PREFIX}{name}");
                if self.check_cycle(&key, at) {
                    return;
                }
                let dir = Path::new(name)
                    .parent()
                    .map(|p| p.display().to_string())
                    .unwrap_or_default();
                (key.clone(), SourceFile::new(key, text), Home::Library(dir))
            }
        };
        if self.done.contains(&key) {
            return;
        }
        self.done.push(key.clone());
        let (mut patch, mut errors) = parser::parse(&file.text);
        super::sniff::sniff(&file.name, &file.text, &mut errors);
        let name = file.name.clone();
        let id: FileId = self.sources.add_file(file);
        patch.refile(id);
        for e in &mut errors {
            e.span.file = id;
            for (s, _) in &mut e.labels {
                s.file = id;
            }
        }
        self.errors.append(&mut errors);
        self.stack.push((key, name));
        self.splice(patch, &home, out);
        self.stack.pop();
    }

    /// Whether including `key` would close a cycle (and reports it).
    fn check_cycle(&mut self, key: &str, at: Span) -> bool {
        let Some(from) = self.stack.iter().position(|(k, _)| k == key) else {
            return false;
        };
        let mut chain: Vec<&str> = self.stack[from..].iter().map(|(_, n)| n.as_str()).collect();
        chain.push(&self.stack[from].1);
        self.errors.push(
            Diagnostic::error(
                Code::IncludeCycle,
                at,
                format!(
                    "`{}` includes itself: {}",
                    self.stack[from].1,
                    chain.join(" -> ")
                ),
            )
            .with_hint(
                "a file may include another only once along a chain; remove one of these includes",
            ),
        );
        true
    }

    /// The chain is over [`MAX_INCLUDE_DEPTH`]: one error, the chain shortened to its ends.
    fn too_deep(&mut self, at: Span) {
        const SHOWN: usize = 3;
        let names: Vec<&str> = self.stack.iter().map(|(_, n)| n.as_str()).collect();
        let chain = if names.len() <= 2 * SHOWN {
            names.join(" -> ")
        } else {
            format!(
                "{} -> ... -> {} ({} files)",
                names[..SHOWN].join(" -> "),
                names[names.len() - SHOWN..].join(" -> "),
                names.len()
            )
        };
        self.errors.push(
            Diagnostic::error(
                Code::IncludeDepth,
                at,
                format!("includes are nested more than {MAX_INCLUDE_DEPTH} deep: {chain}"),
            )
            .with_hint("include the files a patch needs from the patch itself, not each from the one before"),
        );
    }

    fn bad_args(&mut self, d: &Directive) {
        self.errors.push(
            Diagnostic::error(
                Code::Syntax,
                d.span,
                "`include` takes one file name in double quotes",
            )
            .with_hint("e.g. `include \"lib/filters.patch\"`"),
        );
    }
}

/// Looks `path` up relative to `home`, then in the built-in library. Also returns the places
/// tried, for the error when it is nowhere.
fn find(home: &Home, path: &str) -> (Option<Found>, Vec<String>) {
    let mut tried = Vec::new();
    match home {
        Home::Disk(dir) => {
            let p = dir.join(path);
            if p.is_file() {
                return (Some(Found::Disk(p)), tried);
            }
            tried.push(format!("`{}`", p.display()));
        }
        Home::Library(dir) => {
            let p = Path::new(dir).join(path).display().to_string();
            if let Some(&(n, t)) = LIBRARY.iter().find(|(n, _)| *n == p) {
                return (Some(Found::Library(n, t)), tried);
            }
        }
    }
    if let Some(&(n, t)) = LIBRARY.iter().find(|(n, _)| *n == path) {
        return (Some(Found::Library(n, t)), tried);
    }
    tried.push(format!("`{path}` in the standard library"));
    (None, tried)
}
