//! Scenario files for the commands that solve one: the file given or the
//! built-in case study, and the located error for a model that is not built
//! in.

use crate::view::BUILT_IN;
use std::path::Path;
use vitrum::scenario::Scenario;

/// The name under which the built-in scenario is reported.
const BUILT_IN_SCENARIO: &str = "youbot_glass.toml (built in)";

/// The scenario file at `path` (default: the built-in case study).
pub fn load_scenario(path: Option<&Path>) -> Result<Scenario, String> {
    match path {
        Some(path) => Scenario::load(path),
        None => Scenario::from_toml_str(vitrum_models::YOUBOT_GLASS_SCENARIO, BUILT_IN_SCENARIO),
    }
    .map_err(|e| e.to_string())
}

/// The located error for a `model = "…"` that is not built in.
pub fn unknown_model(scenario: &Scenario, name: &str) -> String {
    let message = format!(
        "unknown model `{name}` (built-in models: {})",
        BUILT_IN.join(", ")
    );
    scenario.error_at("model", message).to_string()
}
