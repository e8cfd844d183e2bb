//! Scenario errors: each problem with its key path and its place in the
//! file, rendered with the offending line and a caret.

use super::Origin;
use std::fmt;
use std::ops::Range;
use std::path::PathBuf;
use vitrum_diagnostic::{Snippet, render};

/// A scenario that cannot be read, parsed or applied to its model.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read the scenario file `{}`: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The text is not TOML, or does not fit the scenario format (unknown or
    /// missing key, wrong type).
    #[error("{0}")]
    Parse(Box<Diagnostic>),
    /// The scenario does not fit its model: wrong lengths, empty bounds,
    /// unknown parameters, boundary states outside their bounds or violating
    /// a constraint. Every problem found is listed.
    #[error("{}", render_all(.0))]
    Invalid(Vec<Diagnostic>),
}

impl ScenarioError {
    /// The problems with their places (empty for [`ScenarioError::Read`]).
    pub fn diagnostics(&self) -> &[Diagnostic] {
        match self {
            ScenarioError::Read { .. } => &[],
            ScenarioError::Parse(d) => std::slice::from_ref(d),
            ScenarioError::Invalid(ds) => ds,
        }
    }
}

fn render_all(diagnostics: &[Diagnostic]) -> String {
    let parts: Vec<String> = diagnostics.iter().map(Diagnostic::to_string).collect();
    parts.join("\n")
}

/// One problem in a scenario, at a place in its file.
///
/// Displayed as `path:line:col: error: field: message`, then the line and a
/// caret under the offending text (without a final newline); without a
/// known place, as `path: error: field: message`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// The file, as given for messages.
    pub path: String,
    /// The offending key path (`bounds.theta[1]`); empty for the whole file.
    pub field: String,
    /// What is wrong, as a sentence.
    pub message: String,
    /// 1-based line and column (in characters) of the offending text.
    pub location: Option<(usize, usize)>,
    /// The offending line and the caret.
    snippet: Option<Snippet>,
}

impl Diagnostic {
    /// A diagnostic of `field`, placed at the byte `span` of the origin's text.
    pub(super) fn new(
        origin: Option<&Origin>,
        field: String,
        message: String,
        span: Option<Range<usize>>,
    ) -> Self {
        let path = origin.map_or_else(|| "<scenario>".to_owned(), |o| o.path.clone());
        let snippet = origin
            .zip(span)
            .map(|(o, span)| Snippet::of_span(&o.text, span));
        Self {
            path,
            field,
            message,
            location: snippet.as_ref().map(|p| (p.line, p.column)),
            snippet,
        }
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let message = if self.field.is_empty() {
            self.message.clone()
        } else {
            format!("{}: {}", self.field, self.message)
        };
        f.write_str(&render(&self.path, &message, self.snippet.as_ref()))
    }
}
