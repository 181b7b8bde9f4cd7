//! Diagnostics as data: the core returns them, only the edge renders them.

use crate::code::Code;
use crate::source::SourceMap;
use crate::span::Span;
use codespan_reporting::diagnostic::{Diagnostic as CsDiagnostic, Label};
use codespan_reporting::term::{self, termcolor::Buffer};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
/// How bad a diagnostic is.
pub enum Severity {
    /// The patch cannot be compiled or run.
    Error,
    /// Compiled, but probably not what was meant.
    Warning,
}

/// One located message. `code` names the error class (its text is stable: tests, docs, `--json`).
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// The class of the problem.
    pub code: Code,
    /// What is wrong, in one sentence.
    pub message: String,
    /// Where it is.
    pub span: Span,
    /// Secondary locations, e.g. the earlier declaration of a duplicate.
    pub labels: Vec<(Span, String)>,
    /// What to do about it, if there is a suggestion.
    pub hint: Option<String>,
}

impl Diagnostic {
    /// An error of class `code` at `span`.
    pub fn error(code: Code, span: Span, message: impl Into<String>) -> Self {
        Diagnostic {
            severity: Severity::Error,
            code,
            message: message.into(),
            span,
            labels: Vec::new(),
            hint: None,
        }
    }

    /// A warning of class `code` at `span`.
    pub fn warning(code: Code, span: Span, message: impl Into<String>) -> Self {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(code, span, message)
        }
    }

    /// The same diagnostic with a hint.
    pub fn with_hint(mut self, hint: impl Into<String>) -> Self {
        self.hint = Some(hint.into());
        self
    }

    /// The same diagnostic with a secondary location.
    pub fn with_label(mut self, span: Span, text: impl Into<String>) -> Self {
        self.labels.push((span, text.into()));
        self
    }

    /// Whether it is an error (the patch cannot run).
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// Diagnostics `render` shows; the rest are counted in one closing line, so that a file of
/// thousands of bad lines costs a screenful, not megabytes.
pub const MAX_SHOWN: usize = 50;

/// Renders diagnostics as `file:line:col`, the source line and a caret under the span; a
/// span in a subcircuit instance shows its definition's file (the instance lines are labels
/// added by the compiler, see [`SourceMap::origins`]). At most [`MAX_SHOWN`] are shown, then
/// `… and 5 980 more errors`.
pub fn render(files: &SourceMap, diagnostics: &[Diagnostic], color: bool) -> String {
    let mut buffer = if color {
        Buffer::ansi()
    } else {
        Buffer::no_color()
    };
    let config = term::Config::default();
    let (shown, rest) = diagnostics.split_at(diagnostics.len().min(MAX_SHOWN));
    for d in shown {
        let clamp = |s: Span| {
            let len = files.text(s.file).len();
            let end = s.end.min(len);
            s.start.min(end)..end
        };
        let mut labels = vec![Label::primary(d.span.file, clamp(d.span))];
        labels.extend(
            d.labels
                .iter()
                .map(|(s, t)| Label::secondary(s.file, clamp(*s)).with_message(t.clone())),
        );
        let base = match d.severity {
            Severity::Error => CsDiagnostic::error(),
            Severity::Warning => CsDiagnostic::warning(),
        };
        let notes = d.hint.iter().map(|h| format!("hint: {h}")).collect();
        let cs = base
            .with_code(d.code.as_str())
            .with_message(d.message.clone())
            .with_labels(labels)
            .with_notes(notes);
        // Writing into an in-memory buffer cannot fail for a well-formed span.
        let _ = term::emit(&mut buffer, &config, files, &cs);
    }
    let mut out = String::from_utf8_lossy(buffer.as_slice()).into_owned();
    if !rest.is_empty() {
        let errors = rest.iter().filter(|d| d.is_error()).count();
        let warnings = rest.len() - errors;
        let mut parts = Vec::new();
        for (n, what) in [(errors, "error"), (warnings, "warning")] {
            if n > 0 {
                parts.push(format!(
                    "{} more {what}{}",
                    thousands(n),
                    if n == 1 { "" } else { "s" }
                ));
            }
        }
        out.push_str(&format!("… and {} (not shown)\n\n", parts.join(" and ")));
    }
    out
}

/// `5980` → `5 980`: counts of thousands are read at a glance.
pub fn thousands(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    out
}
