//! Scenario errors: each problem with its key path and its place in the
//! file, rendered with the offending line and a caret.

use super::Origin;
use std::fmt;
use std::ops::Range;
use std::path::PathBuf;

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
    /// The offending line and the caret's width.
    snippet: Option<(String, usize)>,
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
        let place = origin.zip(span).map(|(o, span)| place(&o.text, span));
        Self {
            path,
            field,
            message,
            location: place.as_ref().map(|p| (p.0, p.1)),
            snippet: place.map(|p| (p.2, p.3)),
        }
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path)?;
        if let Some((line, column)) = self.location {
            write!(f, ":{line}:{column}")?;
        }
        write!(f, ": error: ")?;
        if !self.field.is_empty() {
            write!(f, "{}: ", self.field)?;
        }
        write!(f, "{}", self.message)?;
        if let (Some((line, column)), Some((text, width))) = (self.location, &self.snippet) {
            let gutter = line.to_string().len();
            let indent: String = text
                .chars()
                .take(column - 1)
                .map(|c| if c == '\t' { '\t' } else { ' ' })
                .collect();
            write!(f, "\n{:gutter$} |", "")?;
            write!(f, "\n{line} | {text}")?;
            write!(f, "\n{:gutter$} | {indent}{}", "", "^".repeat(*width))?;
        }
        Ok(())
    }
}

/// `(line, column, line text, caret width)` of a byte span of `text`.
fn place(text: &str, span: Range<usize>) -> (usize, usize, String, usize) {
    let start = floor_char_boundary(text, span.start.min(text.len()));
    let end = floor_char_boundary(text, span.end.clamp(start, text.len()));
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    let line = text[..start].matches('\n').count() + 1;
    let column = text[line_start..start].chars().count() + 1;
    let width = text[start..end.min(line_end)].chars().count().max(1);
    (
        line,
        column,
        text[line_start..line_end].trim_end_matches('\r').to_owned(),
        width,
    )
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}
