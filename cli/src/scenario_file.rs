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
/// compiled). A scenario's `model` that is not a built-in model's, or
/// missing without a spec, is an error placed at `model = "…"` in the file;
/// with a spec, one that names another model (or none of this build) gets
/// a note.
pub fn run_on_its_model(
    scenario: &Scenario,
    spec: Option<&Path>,
    command: &impl ScenarioCommand,
) -> Result<(), String> {
    let named = scenario.model.as_deref();
    let unknown = |e: String| scenario.error_at("model", e).to_string();
    let Some(path) = spec else {
        let name = named.ok_or_else(|| {
            unknown(
                "missing: name a built-in model (`vitrum models` lists them) or pass --spec FILE"
                    .into(),
            )
        })?;
        return vitrum_models::with_model(name, OnModel { command, scenario })
            .unwrap_or_else(|e| Err(unknown(e.to_string())));
    };
    let model = vitrum::Interpreted::from_file(path)?;
    // A scenario written for a built-in (or for one this build leaves
    // out) runs on the spec's model; a note says so where they differ.
    match named.map(|name| (name, vitrum_models::with_model(name, SpecName))) {
        Some((name, Ok(built_in))) if built_in != model.name() => eprintln!(
            "note: the scenario names `{name}` (model {built_in}); solving on {}'s model {}",
            path.display(),
            model.name()
        ),
        Some((name, Err(_))) => eprintln!(
            "note: the scenario names `{name}`, not a built-in model of this build; \
             solving on {}'s model {}",
            path.display(),
            model.name()
        ),
        _ => {}
    }
    command.run(model, scenario)
}

/// The registry's visitor that gives the spec name of a built-in model.
struct SpecName;

impl WithModel for SpecName {
    type Output = String;
    fn run<M: Model + Clone + 'static>(self, model: M) -> String {
        model.name().to_owned()
    }
}

/// What a command's first line calls its model: the built-in name the
/// scenario gives, or the spec's model and file.
pub fn model_label(model: &impl Model, scenario: &Scenario, spec: Option<&Path>) -> String {
    match (spec, &scenario.model) {
        (Some(path), _) => format!("{} (interpreted from {})", model.name(), path.display()),
        (None, Some(name)) => name.clone(),
        (None, None) => model.name().to_owned(),
    }
}

impl SpecArg {
    /// [`digest`](crate::partial::digest) of the texts of the spec and
    /// the files it includes, in the order they are read (`None` without
    /// a spec), so that shards of campaigns on different specs do not merge.
    pub fn digest(&self) -> Result<Option<String>, String> {
        let Some(path) = &self.path else {
            return Ok(None);
        };
        let (_, files) = vitrum_codegen::spec::parse_file(path, &path.display().to_string())
            .map_err(|e| e.to_string())?;
        // One digest per file, so that text moved across an include changes it.
        let mut each = String::new();
        for file in files.paths() {
            let text = std::fs::read_to_string(file)
                .map_err(|e| format!("cannot read `{}`: {e}", file.display()))?;
            each += &crate::partial::digest(&text);
        }
        Ok(Some(crate::partial::digest(&each)))
    }
}

/// The `--spec FILE` of the commands that solve a scenario.
#[derive(clap::Args)]
pub struct SpecArg {
    /// Solve on the model of this spec file instead of the built-in one the
    /// scenario names: read at run time and interpreted, nothing compiled
    /// (slower; for trying out a model while writing it). Needs --scenario.
    #[arg(long = "spec", value_name = "FILE", requires = "scenario")]
    pub path: Option<std::path::PathBuf>,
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
