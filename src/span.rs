//! Byte ranges into a patch's text, carried by every AST node.

use serde::Serialize;

/// Which text a span points into: an index into the compile's [`crate::source::SourceMap`].
/// File 0 is the patch itself; included files and each subcircuit instance get their own id
/// (an instance's text is its definition's file, so byte ranges alone cannot tell two
/// instances apart).
pub type FileId = u32;

/// A half-open byte range `start..end` into one source file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize)]
pub struct Span {
    /// Byte offset of the first byte.
    pub start: usize,
    /// Byte offset one past the last byte.
    pub end: usize,
    /// The file id in the compile's `SourceMap` (0 = the patch).
    pub file: FileId,
}

impl Span {
    /// A span in the patch itself (file 0).
    pub fn new(start: usize, end: usize) -> Self {
        Span {
            start,
            end,
            file: 0,
        }
    }

    /// The smallest span covering both (in the file of `self`).
    pub fn to(self, other: Span) -> Span {
        Span {
            start: self.start.min(other.start),
            end: self.end.max(other.end),
            file: self.file,
        }
    }

    /// The byte range, for slicing the file's text.
    pub fn range(self) -> std::ops::Range<usize> {
        self.start..self.end
    }
}

/// A value and where it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Spanned<T> {
    /// The value.
    pub node: T,
    /// Where it was written.
    pub span: Span,
}

impl<T> Spanned<T> {
    /// A value with its span.
    pub fn new(node: T, span: Span) -> Self {
        Spanned { node, span }
    }
}
