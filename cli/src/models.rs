//! `vitrum models`: the built-in models, one line each — the name the
//! scenarios and `vitrum eval` use, the spec's model, its spec and scenario
//! files (in `models/`), and its sizes: states s = (θ, θ̇, u) (explicit
//! dynamics: s = (x, u)), inputs v = u̇,
//! disturbances w, smooth constraint pieces.

use vitrum::Model;
use vitrum_models::WithModel;

/// One built-in model's line.
struct Line {
    spec: String,
    states: usize,
    inputs: usize,
    disturbances: usize,
    pieces: Vec<String>,
}

/// The registry's visitor that describes the model it is given.
struct Describe;

impl WithModel for Describe {
    type Output = Line;
    fn run<M: Model + Clone + 'static>(self, model: M) -> Line {
        Line {
            spec: model.name().to_owned(),
            states: model.ns(),
            inputs: model.nq(),
            disturbances: model.nw(),
            pieces: model.piece_names().iter().map(|p| p.to_string()).collect(),
        }
    }
}

/// Runs `vitrum models`.
pub fn run() -> Result<(), String> {
    println!(
        "{:<17}  {:<16}  {:<24}  {:<22}  {:>6}  {:>6}  {:>12}  constraint pieces",
        "name", "spec", "spec file", "scenario", "states", "inputs", "disturbances"
    );
    for source in vitrum_models::MODELS {
        let m = vitrum_models::with_model(source.name, Describe).map_err(|e| e.to_string())?;
        println!(
            "{:<17}  {:<16}  {:<24}  {:<22}  {:>6}  {:>6}  {:>12}  {}: {}",
            source.name,
            m.spec,
            source.spec_file,
            source.scenario_file,
            m.states,
            m.inputs,
            m.disturbances,
            m.pieces.len(),
            m.pieces.join(", ")
        );
    }
    Ok(())
}
