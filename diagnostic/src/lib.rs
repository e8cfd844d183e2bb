//! Located errors of Vitrum's input files (specs, scenarios), shown one way:
//!
//! ```text
//! youbot_glass.toml:21:25: error: bounds.theta[1]: empty bound: lo = 1.57 > hi = -1.13
//!    |
//! 21 | theta = [[-2.95, 2.95], [1.57, -1.13], [-2.88, 2.88]]  # rad
//!    |                         ^^^^^^^^^^^^^
//! ```
//!
//! A leaf crate, so that the spec compiler and the runtime (which does not
//! depend on the compiler) render their errors alike.

use std::ops::Range;

/// A place in a source text: the offending line and the caret under it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Snippet {
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
    /// The line's text (without its line break).
    pub text: String,
    /// The caret's width in characters (≥ 1).
    pub width: usize,
}

impl Snippet {
    /// The place of the byte span `span` of `source`: where it starts, with
    /// the caret up to its end or the end of its first line's text.
    /// Out-of-range offsets are clamped, and offsets inside a character
    /// moved to its start.
    pub fn of_span(source: &str, span: Range<usize>) -> Snippet {
        let start = floor_char_boundary(source, span.start.min(source.len()));
        let end = floor_char_boundary(source, span.end.clamp(start, source.len()));
        let line_start = source[..start].rfind('\n').map_or(0, |i| i + 1);
        let line_end = source[start..]
            .find('\n')
            .map_or(source.len(), |i| start + i);
        let text = source[line_start..line_end].trim_end_matches('\r');
        let caret_end = end.min(line_start + text.len()).max(start);
        Snippet {
            line: source[..start].matches('\n').count() + 1,
            column: source[line_start..start].chars().count() + 1,
            text: text.to_owned(),
            width: source[start..caret_end].chars().count().max(1),
        }
    }

    /// The place at 1-based `line` and `column` (in characters) of
    /// `source`, with a caret `width` characters wide (at least 1); an empty
    /// text for a line `source` does not have.
    pub fn at(source: &str, line: usize, column: usize, width: usize) -> Snippet {
        let text = line.checked_sub(1).and_then(|i| source.lines().nth(i));
        Snippet {
            line,
            column,
            text: text.unwrap_or("").to_owned(),
            width: width.max(1),
        }
    }
}

/// `path:line:col: error: message`, then the gutter, the line and the
/// caret, one line each (without a final newline); without a place,
/// `path: error: message`. The caret's indent keeps the line's tabs, so
/// that it stands under the text however tabs are shown.
pub fn render(path: &str, message: &str, place: Option<&Snippet>) -> String {
    let Some(p) = place else {
        return format!("{path}: error: {message}");
    };
    let gutter = p.line.to_string().len();
    let indent: String = (p.text.chars().take(p.column - 1))
        .map(|c| if c == '\t' { '\t' } else { ' ' })
        .collect();
    format!(
        "{path}:{}:{}: error: {message}\n{:gutter$} |\n{} | {}\n{:gutter$} | {indent}{}",
        p.line,
        p.column,
        "",
        p.line,
        p.text,
        "",
        "^".repeat(p.width)
    )
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_span_is_placed_by_line_and_character() {
        let source = "a = 1\nθ = [1.57, -1.13]\r\nc = 3\n";
        let start = source.find("[1.57").unwrap();
        let p = Snippet::of_span(source, start..start + "[1.57, -1.13]".len());
        assert_eq!((p.line, p.column, p.width), (2, 5, 13));
        assert_eq!(p.text, "θ = [1.57, -1.13]");
        let p = Snippet::of_span(source, start + 1..source.len() + 9);
        assert_eq!((p.line, p.column, p.width), (2, 6, 12));
        assert_eq!(Snippet::of_span(source, 1..1).width, 1);
        // Inside the two bytes of θ: its start.
        assert_eq!(Snippet::of_span(source, 7..8).column, 1);
    }

    #[test]
    fn errors_show_the_line_and_a_caret() {
        let p = Snippet::at("x\n\tlet y = z;\n", 2, 10, 1);
        assert_eq!(p.text, "\tlet y = z;");
        assert_eq!(
            render("m.vitrum", "unknown name `z`", Some(&p)),
            "m.vitrum:2:10: error: unknown name `z`\n  |\n2 | \tlet y = z;\n  | \t        ^"
        );
        assert_eq!(
            render("s.toml", "missing field `model`", None),
            "s.toml: error: missing field `model`"
        );
        assert_eq!(
            Snippet::at("x\n", 7, 1, 0),
            Snippet {
                line: 7,
                column: 1,
                text: String::new(),
                width: 1
            }
        );
    }
}
