//! `vitrum mpc`: a controller for a real control loop. Reads one JSON
//! object per line on stdin, `{"t": seconds since the maneuver started,
//! "s": [NS]}`, and answers each with one line on stdout,
//! `{"v": [NQ], "replanned", "status", "T_remaining", "solve_seconds",
//! "done"}` (and `"message"` when a re-solve made no plan); a malformed line
//! gets `{"error": "..."}` and the controller goes on.

use crate::controllers::{ControllerKind, build};
use crate::report::status_name;
use crate::scenario_file::{ScenarioCommand, SpecArg, load_scenario, run_on_its_model};
use clap::Args;
use serde_json::{Value, json};
use std::io::{BufRead, Write};
use std::path::PathBuf;
use vitrum::Model;
use vitrum::closed_loop::{Answer, Stream};
use vitrum::scenario::Scenario;

/// Arguments of `vitrum mpc`.
#[derive(Args)]
pub struct MpcArgs {
    /// The scenario file (TOML); default: the built-in youBot + glass case
    /// study.
    #[arg(long)]
    scenario: Option<PathBuf>,
    #[command(flatten)]
    spec: SpecArg,
    /// The controller.
    #[arg(long, value_enum, default_value = "nominal")]
    controller: ControllerKind,
}

/// Runs `vitrum mpc` until stdin ends.
pub fn run(args: &MpcArgs) -> Result<(), String> {
    let scenario = load_scenario(args.scenario.as_deref())?;
    run_on_its_model(&scenario, args.spec.path.as_deref(), args)
}

impl ScenarioCommand for MpcArgs {
    fn run<M: Model + Clone + 'static>(&self, model: M, scenario: &Scenario) -> Result<(), String> {
        serve(model, scenario, self)
    }
}

fn serve<M: Model + Sync>(mut model: M, scenario: &Scenario, args: &MpcArgs) -> Result<(), String> {
    let (spec, settings) = scenario
        .resolve_robust(&mut model)
        .map_err(|e| e.to_string())?;
    eprint!("vitrum mpc ({}): ", args.controller.name());
    let built = build(args.controller, &model, &spec, &settings, &scenario.mpc)?;
    eprintln!(
        "ready after {:.2} s; one JSON line per measurement",
        built.plan_seconds
    );
    let mut stream = Stream::new(&model, built.controller);
    let stdout = std::io::stdout();
    for line in std::io::stdin().lock().lines() {
        let line = line.map_err(|e| format!("reading stdin: {e}"))?;
        if line.trim().is_empty() {
            continue;
        }
        let reply = match measurement(&line) {
            Ok((t, s)) => match stream.answer(t, &s) {
                Ok(answer) => answer_json(&answer),
                Err(e) => json!({ "error": e }),
            },
            Err(e) => json!({ "error": e }),
        };
        let mut out = stdout.lock();
        writeln!(out, "{reply}")
            .and_then(|()| out.flush())
            .map_err(|e| format!("writing stdout: {e}"))?;
    }
    Ok(())
}

/// `(t, s)` of one line, or what is wrong with it.
fn measurement(line: &str) -> Result<(f64, Vec<f64>), String> {
    let v: Value = serde_json::from_str(line).map_err(|e| format!("not JSON: {e}"))?;
    let t = v["t"].as_f64().ok_or("`t` must be a number")?;
    let s = (v["s"].as_array().ok_or("`s` must be an array of numbers")?)
        .iter()
        .map(|x| x.as_f64().ok_or("`s` must be an array of numbers"))
        .collect::<Result<Vec<f64>, _>>()?;
    Ok((t, s))
}

fn answer_json(a: &Answer) -> Value {
    let mut reply = json!({
        "v": a.v,
        "replanned": a.replanned,
        "status": a.status.map(status_name),
        "T_remaining": a.time_remaining,
        "solve_seconds": a.solve_seconds,
        "done": a.done,
    });
    if !a.message.is_empty() {
        reply["message"] = json!(a.message);
    }
    reply
}
