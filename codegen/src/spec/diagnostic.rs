//! Spec errors: collected, then rendered with file, line, column and a caret.

use proc_macro2::Span;
use vitrum_diagnostic::{Snippet, render};

/// One error at a place in the spec.
#[derive(Clone, Debug)]
pub struct Diagnostic {
    /// Where the error is.
    pub span: Span,
    /// What is wrong, as a sentence.
    pub message: String,
}

impl Diagnostic {
    /// Renders the error as `path:line:col: error: message`, followed by the
    /// source line and a caret under the offending tokens (one line each, the
    /// last ending in `\n`).
    ///
    /// The span must come from lexing `source` outside a compiler context (see
    /// [`parse_str`](super::parse_str)), so that its position is a position in
    /// `source`.
    pub fn render(&self, source: &str, path: &str) -> String {
        let (start, end) = (self.span.start(), self.span.end());
        let width = if end.line == start.line {
            end.column.saturating_sub(start.column)
        } else {
            1
        };
        let place = Snippet::at(source, start.line, start.column + 1, width);
        format!("{}\n", render(path, &self.message, Some(&place)))
    }
}

/// All errors of one spec (users see every error at once, not just the first).
#[derive(Clone, Debug, Default)]
pub struct Diagnostics(Vec<Diagnostic>);

impl Diagnostics {
    /// No errors yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records an error.
    pub fn error(&mut self, span: Span, message: impl Into<String>) {
        self.0.push(Diagnostic {
            span,
            message: message.into(),
        });
    }

    /// Records every error of a `syn::Error` (which may hold several).
    pub fn syn(&mut self, err: syn::Error) {
        for e in err {
            self.error(e.span(), e.to_string());
        }
    }

    /// Whether no error was recorded.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The recorded errors.
    pub fn iter(&self) -> impl Iterator<Item = &Diagnostic> {
        self.0.iter()
    }

    /// `Ok(value)` if no error was recorded.
    pub fn finish<T>(self, value: T) -> Result<T, Diagnostics> {
        if self.is_empty() {
            Ok(value)
        } else {
            Err(self)
        }
    }

    /// Renders every error as `path:line:col: error: message`, followed by the
    /// source line and a caret under the offending tokens (see
    /// [`Diagnostic::render`]).
    pub fn render(&self, source: &str, path: &str) -> String {
        self.0.iter().map(|d| d.render(source, path)).collect()
    }

    /// All errors as one `syn::Error` carrying their spans (for specs written
    /// inline in a macro, where spans are real compiler spans).
    pub fn into_syn_error(self) -> syn::Error {
        let mut iter = self.0.into_iter();
        let first = iter.next().expect("at least one diagnostic");
        let mut err = syn::Error::new(first.span, first.message);
        for d in iter {
            err.combine(syn::Error::new(d.span, d.message));
        }
        err
    }
}
