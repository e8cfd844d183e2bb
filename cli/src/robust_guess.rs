//! `vitrum robust --guess robust.json`: an earlier robust solution as the
//! zero-order scheme's start (its tube's centre at the nodes, its law, T).

use serde::Deserialize;
use std::path::Path;
use vitrum::Model;
use vitrum::ocp::OcpSpec;
use vitrum::tube::propagate::IntervalFeedback;
use vitrum::tube::start::RobustGuess;

/// The keys of `robust.json` a start needs.
#[derive(Deserialize)]
struct RobustFile {
    nodes: Option<Vec<Node>>,
    intervals: Option<Vec<Interval>>,
}

#[derive(Deserialize)]
struct Node {
    t: f64,
    q: Vec<f64>,
}

#[derive(Deserialize)]
struct Interval {
    v_ref: Vec<f64>,
    #[serde(rename = "K")]
    gain: Vec<Vec<f64>>,
}

/// Reads a start for `spec` from a `robust.json`; T is the last node's t.
/// Errors name the file and the field.
pub fn read_start<M: Model>(model: &M, path: &Path, spec: &OcpSpec) -> Result<RobustGuess, String> {
    let at = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
    let file: RobustFile = serde_json::from_str(&text).map_err(|e| at(&e))?;
    let (Some(nodes), Some(intervals)) = (file.nodes, file.intervals) else {
        return Err(at(
            &"no tube to start from (`nodes` and `intervals` are null)",
        ));
    };
    let time = nodes.last().map_or(f64::NAN, |node| node.t);
    let centres = nodes.into_iter().map(|node| node.q).collect();
    let law = intervals
        .into_iter()
        .map(|interval| IntervalFeedback {
            v_ref: interval.v_ref,
            gain: interval.gain.concat(),
        })
        .collect();
    RobustGuess::new(spec, (model.ns(), model.nq()), centres, law, time).map_err(|e| at(&e))
}
