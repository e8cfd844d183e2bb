//! Scenario files for the commands that solve one: the file given or the
//! built-in case study, and the command run on the model it names (the
//! located error for a model that is not built in).

use std::path::Path;
use vitrum::Model;
use vitrum::scenario::Scenario;
use vitrum_models::WithModel;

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

/// A subcommand that runs on a scenario's model, whichever it is.
pub trait ScenarioCommand {
    /// Runs on `model`: the built-in model `scenario` names, or a spec's.
    fn run<M: Model + Clone + 'static>(&self, model: M, scenario: &Scenario) -> Result<(), String>;
}

/// Runs `command` on the model `scenario` names — or, given `spec`, on the
/// model of that spec file, read and interpreted at run time (nothing is
/// compiled; the scenario's `model` is not used). A name that is not a
/// built-in model's is an error placed at `model = "…"` in the file.
pub fn run_on_its_model(
    scenario: &Scenario,
    spec: Option<&Path>,
    command: &impl ScenarioCommand,
) -> Result<(), String> {
    if let Some(path) = spec {
        return command.run(vitrum::Interpreted::from_file(path)?, scenario);
    }
    vitrum_models::with_model(&scenario.model, OnModel { command, scenario })
        .unwrap_or_else(|unknown| Err(scenario.error_at("model", unknown.to_string()).to_string()))
}

/// What a command's first line calls its model: the built-in name the
/// scenario gives, or the spec file it was read from.
pub fn model_label(scenario: &Scenario, spec: Option<&Path>) -> String {
    match spec {
        Some(path) => format!("the spec {} (interpreted)", path.display()),
        None => scenario.model.clone(),
    }
}

/// A [`ScenarioCommand`] with its scenario, as the registry's visitor.
struct OnModel<'a, C> {
    command: &'a C,
    scenario: &'a Scenario,
}

impl<C: ScenarioCommand> WithModel for OnModel<'_, C> {
    type Output = Result<(), String>;
    fn run<M: Model + Clone + 'static>(self, model: M) -> Self::Output {
        self.command.run(model, self.scenario)
    }
}
