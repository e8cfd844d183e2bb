//! Scenario files for the commands that solve one: the file given or the
//! built-in case study, and the located error for a model that is not built
//! in.

use crate::view::BUILT_IN;
use std::path::Path;
use vitrum::scenario::{Scenario, ScenarioError};

/// The name under which the built-in scenario is reported.
const BUILT_IN_SCENARIO: &str = "youbot_glass.toml (built in)";

/// The scenario file at `path` (default: the built-in case study) and its text.
pub fn load_scenario(path: Option<&Path>) -> Result<(Scenario, String), String> {
    match path {
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|source| {
                ScenarioError::Read {
                    path: path.to_owned(),
                    source,
                }
                .to_string()
            })?;
            let name = path.display().to_string();
            let scenario = Scenario::from_toml_str(&text, &name).map_err(|e| e.to_string())?;
            Ok((scenario, text))
        }
        None => {
            let text = vitrum_models::YOUBOT_GLASS_SCENARIO;
            let scenario =
                Scenario::from_toml_str(text, BUILT_IN_SCENARIO).map_err(|e| e.to_string())?;
            Ok((scenario, text.to_owned()))
        }
    }
}

/// The located error for a `model = "…"` that is not built in.
pub fn unknown_model(scenario: &Scenario, text: &str, name: &str) -> String {
    let path = scenario.source_path().unwrap_or("<scenario>");
    let message = format!(
        "model: unknown model `{name}` (built-in models: {})",
        BUILT_IN.join(", ")
    );
    let Some((line, column, source, width)) = model_value_place(text) else {
        return format!("{path}: error: {message}");
    };
    let gutter = line.to_string().len();
    let indent = " ".repeat(column - 1);
    format!(
        "{path}:{line}:{column}: error: {message}\n{:gutter$} |\n{line} | {source}\n{:gutter$} | {indent}{}",
        "",
        "",
        "^".repeat(width)
    )
}

/// `(line, column, line text, width)` of the value of the top-level
/// `model = …` key (1-based line and column, in characters).
fn model_value_place(text: &str) -> Option<(usize, usize, &str, usize)> {
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        if trimmed.starts_with('[') {
            return None; // past the top-level keys
        }
        let key = trimmed
            .strip_prefix("model")
            .or_else(|| trimmed.strip_prefix("\"model\""));
        let Some(rest) = key.map(str::trim_start) else {
            continue;
        };
        let Some(value) = rest.strip_prefix('=').map(str::trim_start) else {
            continue;
        };
        let start = line.len() - value.len();
        let width = match value.chars().next() {
            Some(q @ ('"' | '\'')) => value[1..].find(q).map_or(value.len(), |end| end + 2),
            _ => value.find(char::is_whitespace).unwrap_or(value.len()),
        };
        let column = line[..start].chars().count() + 1;
        let width = value[..width].chars().count().max(1);
        return Some((i + 1, column, line.trim_end_matches('\r'), width));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_values_are_placed() {
        let text = "# c\nmodel  =  \"two-link\" # x\n[initial]\nmodel = 1\n";
        assert_eq!(
            model_value_place(text),
            Some((2, 11, "model  =  \"two-link\" # x", 10))
        );
        assert_eq!(model_value_place("[a]\nmodel = \"x\"\n"), None);
        assert_eq!(model_value_place("models = 1\n"), None);
    }
}
