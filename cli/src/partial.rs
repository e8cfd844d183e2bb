//! A shard's partial result, `simulate_<controller>.shard-I-of-N.json`:
//! the campaign it belongs to and its runs of each sweep point, which
//! `vitrum merge` reads back (the whole campaign in memory is shard 1/1).

use crate::run_record::RunRecord;
use crate::shard::Shard;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::path::Path;
use vitrum::closed_loop::{Noise, Run};

/// What the shards of one campaign share: `vitrum merge` refuses shards
/// that differ in any of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Campaign {
    /// `--controller`.
    pub controller: String,
    /// [`digest`] of the scenario's text.
    pub scenario_digest: String,
    /// [`digest`] of the sweep file's text, if any.
    pub sweep_digest: Option<String>,
    /// [`digest`] of the texts of `--spec` and the files it includes, if
    /// given (`None` where a shard file lacks the key).
    #[serde(default)]
    pub spec_digest: Option<String>,
    /// Sweep points (1 without a sweep).
    pub points: usize,
    /// `--noise`.
    pub noise: String,
    /// `--seed`.
    pub seed: u64,
    /// `--runs`, per point.
    pub runs: usize,
}

/// A shard's runs.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Partial {
    /// The campaign.
    pub campaign: Campaign,
    /// Which part of it.
    pub shard: Shard,
    /// The scenario file as given (not compared: machines may hold it at
    /// different paths).
    pub scenario: String,
    /// The sweep file as given, if any.
    pub sweep: Option<String>,
    /// The points it ran runs of, in order.
    pub points: Vec<PointRuns>,
}

/// The runs of one sweep point, with its plan.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointRuns {
    /// Its index in the sweep (0 without one).
    pub point: usize,
    /// The swept key paths and their values here (none without a sweep).
    pub values: Map<String, Value>,
    /// The plan's RK4 step (s), the unit of the noise's switching: shards
    /// that planned alike agree on it to the bit.
    pub noise_period: f64,
    /// Wall time of the plan (s).
    pub plan_seconds: f64,
    /// Its runs, by increasing k.
    pub runs: Vec<RunRecord>,
}

impl PointRuns {
    /// The runs, each checked to have run under the kind its k takes.
    pub fn runs(&self, noises: &[Noise]) -> Result<Vec<Run>, String> {
        (self.runs.iter())
            .map(|r| r.to_run(noises[r.run % noises.len()]))
            .collect()
    }
}

impl Partial {
    /// Its file name in `--out`.
    pub fn file_name(&self) -> String {
        let Shard { index, count } = self.shard;
        format!(
            "simulate_{}.shard-{index}-of-{count}.json",
            self.campaign.controller
        )
    }

    /// Reads a partial result written by `simulate --shard`.
    pub fn read(path: &Path) -> Result<Partial, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| {
            format!(
                "`{}` is not a partial result of `vitrum simulate --shard`: {e}",
                path.display()
            )
        })
    }
}

/// Whether a file name is a partial result's.
pub fn is_partial_name(name: &str) -> bool {
    name.starts_with("simulate_") && name.contains(".shard-") && name.ends_with(".json")
}

/// A digest of a file's text, to tell one campaign's shards from another's:
/// 64-bit FNV-1a, stable across builds and machines (unlike std's hasher).
pub fn digest(text: &str) -> String {
    let hash = text.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    format!("{hash:016x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digests_are_fnv1a() {
        // The published FNV-1a 64 test vectors.
        assert_eq!(digest(""), "cbf29ce484222325");
        assert_eq!(digest("a"), "af63dc4c8601ec8c");
        assert_eq!(digest("foobar"), "85944171f73967e8");
    }
}
