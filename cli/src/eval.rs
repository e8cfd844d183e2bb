//! `vitrum eval`: a model's functions at one state, as one JSON object.

use crate::view::{self, ModelView};
use clap::Args;
use serde_json::{Map, Value, json};
use std::path::PathBuf;

/// Arguments of `vitrum eval`.
#[derive(Args)]
pub struct EvalArgs {
    /// A built-in model (`youbot-glass`, see `vitrum models`); omit it when
    /// `--spec` is given.
    model: Option<String>,
    /// Evaluate this spec file through the interpreter instead (no recompilation).
    #[arg(long, conflicts_with = "model")]
    spec: Option<PathBuf>,
    /// The state s = (θ, θ̇, u), comma-separated, SI units (finite).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        value_parser = finite,
        required = true
    )]
    state: Vec<f64>,
    /// The disturbance w (default 0).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = finite)]
    w: Option<Vec<f64>>,
    /// Print compact JSON on one line (default: indented).
    #[arg(long)]
    json: bool,
}

/// A finite number: NaN and ±∞ are refused, the model's functions at them
/// would mean nothing.
fn finite(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(format!("`{text}` is not a finite number")),
        Err(e) => Err(format!("`{text}` is not a number: {e}")),
    }
}

/// Runs `vitrum eval`.
pub fn run(args: &EvalArgs) -> Result<(), String> {
    let view = match (&args.model, &args.spec) {
        (_, Some(path)) => view::spec(path)?,
        (Some(name), None) => view::built_in(name)?,
        (None, None) => {
            return Err("name a built-in model (e.g. `youbot-glass`) or pass `--spec FILE`".into());
        }
    };
    let (ns, nw, _) = view.dims();
    if args.state.len() != ns {
        return Err(format!(
            "--state needs {ns} values (θ, θ̇, u), got {}",
            args.state.len()
        ));
    }
    let w = args.w.clone().unwrap_or_else(|| vec![0.0; nw]);
    if w.len() != nw {
        return Err(format!("--w needs {nw} values, got {}", w.len()));
    }
    let out = evaluate(&view, &args.state, &w);
    let text = if args.json {
        serde_json::to_string(&out)
    } else {
        serde_json::to_string_pretty(&out)
    };
    println!("{}", text.map_err(|e| e.to_string())?);
    Ok(())
}

/// The JSON object of `vitrum eval`: f, gamma, h, M, F, each measure by
/// name, constraints (pieces by name), jac_s.
pub fn evaluate(view: &ModelView, s: &[f64], w: &[f64]) -> Value {
    let (ns, _, nq) = view.dims();
    let [pieces, measures, payloads] = view.names();
    let rows = |v: Vec<f64>, n: usize| -> Value { v.chunks(n).map(|r| json!(r)).collect() };
    let mut out = Map::new();
    out.insert("f".into(), json!(view.call("dynamics", s, w)));
    out.insert("gamma".into(), rows(view.call("mass_matrix", s, w), nq));
    out.insert("h".into(), json!(view.call("bias", s, w)));
    if !payloads.is_empty() {
        let loads = view.call("loads", s, w);
        out.insert("F".into(), json!(loads[0..3]));
        out.insert("M".into(), json!(loads[3..6]));
    }
    for (name, value) in measures.iter().zip(view.call("measures", s, w)) {
        out.insert(name.clone(), json!(value));
    }
    let constraints: Map<String, Value> = pieces
        .iter()
        .cloned()
        .zip(view.call("constraints", s, w).into_iter().map(|v| json!(v)))
        .collect();
    out.insert("constraints".into(), Value::Object(constraints));
    out.insert("jac_s".into(), rows(view.call("jac_s", s, w), ns));
    Value::Object(out)
}
