//! `vitrum merge`: the partial results of a sharded campaign
//! (`simulate --shard I/N`) combined into the report one unsharded
//! `vitrum simulate` writes — the same runs, and the summary recomputed
//! from them. Shards that do not make one campaign are refused: another
//! controller, scenario, sweep, noise, seed, run count or N, a shard
//! missing or given twice, runs other than the shard's, a point planned
//! differently.

use crate::partial::{Campaign, Partial, PointRuns, is_partial_name};
use crate::shard::Shard;
use crate::simulate::write_report;
use clap::Args;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use vitrum::closed_loop::Noise;

/// Arguments of `vitrum merge`.
#[derive(Args)]
pub struct MergeArgs {
    /// Directories holding the shards' `simulate_*.shard-*.json` (or those
    /// files themselves).
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Directory for simulate_<controller>.json.
    #[arg(long, default_value = "out")]
    out: PathBuf,
}

/// Runs `vitrum merge`.
pub fn run(args: &MergeArgs) -> Result<(), String> {
    let mut shards = Vec::new();
    for path in partial_files(&args.inputs)? {
        let partial = Partial::read(&path)?;
        shards.push((path, partial));
    }
    let (whole, noises) = merge(shards)?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create `{}`: {e}", args.out.display()))?;
    write_report(&whole, noises, &args.out)
}

/// The partial results among `inputs`: the files given, and those in the
/// directories given.
fn partial_files(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    for input in inputs {
        if !input.is_dir() {
            files.push(input.clone());
            continue;
        }
        let entries = std::fs::read_dir(input)
            .map_err(|e| format!("cannot read `{}`: {e}", input.display()))?;
        let mut found: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| (p.file_name().and_then(|n| n.to_str())).is_some_and(is_partial_name))
            .collect();
        if found.is_empty() {
            return Err(format!(
                "`{}` holds no partial results (simulate_*.shard-I-of-N.json)",
                input.display()
            ));
        }
        found.sort();
        files.extend(found);
    }
    Ok(files)
}

/// The campaign of `shards` (each with its file) as shard 1/1, and its
/// noise kinds.
fn merge(shards: Vec<(PathBuf, Partial)>) -> Result<(Partial, &'static [Noise]), String> {
    let show = |p: &Path| p.display().to_string();
    let (first_path, first) = shards.first().ok_or("no partial results to merge")?;
    let (first_path, campaign, count) = (
        first_path.clone(),
        first.campaign.clone(),
        first.shard.count,
    );
    let noises = Noise::family(&campaign.noise).ok_or_else(|| {
        format!(
            "`{}`: unknown noise family `{}`",
            show(&first_path),
            campaign.noise
        )
    })?;
    let mut by_index: BTreeMap<usize, (PathBuf, Partial)> = BTreeMap::new();
    for (path, partial) in shards {
        if let Some(field) = difference(&campaign, &partial) {
            return Err(format!(
                "`{}` is not of the campaign of `{}`: {field}",
                show(&path),
                show(&first_path)
            ));
        }
        if partial.shard.count != count {
            return Err(format!(
                "`{}` is shard {} of a campaign in {} shards, `{}` of one in {count}",
                show(&path),
                partial.shard,
                partial.shard.count,
                show(&first_path)
            ));
        }
        check_runs(&partial, noises).map_err(|e| format!("`{}`: {e}", show(&path)))?;
        if let Some((other, _)) = by_index.get(&partial.shard.index) {
            return Err(format!(
                "`{}` and `{}` are both shard {}",
                show(other),
                show(&path),
                partial.shard
            ));
        }
        by_index.insert(partial.shard.index, (path, partial));
    }
    if by_index.len() < count {
        let missing: Vec<String> = (1..=count)
            .filter(|i| !by_index.contains_key(i))
            .take(10)
            .map(|i| i.to_string())
            .collect();
        let more = if count - by_index.len() > missing.len() {
            ", …"
        } else {
            ""
        };
        return Err(format!(
            "shards {}{more} of {count} are missing (the campaign of `{}`)",
            missing.join(", "),
            show(&first_path)
        ));
    }
    let ordered: Vec<(PathBuf, Partial)> = by_index.into_values().collect();
    let mut points: Vec<(&Path, PointRuns)> = Vec::new();
    for (path, partial) in &ordered {
        for point in &partial.points {
            match points.last_mut() {
                Some((other, last)) if last.point == point.point => {
                    join(last, point)
                        .map_err(|e| format!("`{}` and `{}` {e}", show(other), show(path)))?;
                }
                _ => points.push((path, point.clone())),
            }
        }
    }
    let header = &ordered[0].1;
    let whole = Partial {
        campaign,
        shard: Shard::WHOLE,
        scenario: header.scenario.clone(),
        sweep: header.sweep.clone(),
        points: points.into_iter().map(|(_, p)| p).collect(),
    };
    Ok((whole, noises))
}

/// The first field in which `partial`'s campaign differs from `campaign`.
fn difference(campaign: &Campaign, partial: &Partial) -> Option<String> {
    let (a, b) = (
        serde_json::to_value(campaign).ok()?,
        serde_json::to_value(&partial.campaign).ok()?,
    );
    let (a, b) = (a.as_object()?, b.as_object()?);
    a.iter()
        .find(|(key, x)| b.get(*key) != Some(x))
        .map(|(key, x)| format!("its {key} is {}, not {x}", b[key]))
}

/// Whether the shard holds exactly its runs, in order, each under the
/// noise kind its k takes.
fn check_runs(partial: &Partial, noises: &[Noise]) -> Result<(), String> {
    let c = &partial.campaign;
    if c.points.checked_mul(c.runs).is_none() {
        return Err(format!(
            "{} points × {} runs are too many",
            c.points, c.runs
        ));
    }
    let wanted: Vec<(usize, Vec<usize>)> = (partial.shard.pieces(c.points, c.runs))
        .into_iter()
        .map(|(p, range)| (p, range.collect()))
        .collect();
    let held: Vec<(usize, Vec<usize>)> = (partial.points.iter())
        .map(|p| (p.point, p.runs.iter().map(|r| r.run).collect()))
        .collect();
    if held != wanted {
        return Err(format!(
            "shard {} of {} points × {} runs should hold {}; it holds {}",
            partial.shard,
            c.points,
            c.runs,
            describe(&wanted),
            describe(&held)
        ));
    }
    for point in &partial.points {
        point.runs(noises)?;
    }
    Ok(())
}

/// Runs by point, as `point 0: runs 2..4` (or how many, if not contiguous).
fn describe(runs: &[(usize, Vec<usize>)]) -> String {
    if runs.is_empty() {
        return "no runs".into();
    }
    let parts: Vec<String> = (runs.iter())
        .map(|(p, ks)| match (ks.first(), ks.last()) {
            (Some(&a), Some(&b)) if ks.windows(2).all(|w| w[1] == w[0] + 1) => {
                format!("point {p}: runs {a}..{}", b + 1)
            }
            _ => format!("point {p}: {} runs out of order", ks.len()),
        })
        .collect();
    parts.join(", ")
}

/// Appends `next`'s runs of a point to `into`'s, if both planned it alike
/// (the slower plan's time kept); else why not.
fn join(into: &mut PointRuns, next: &PointRuns) -> Result<(), String> {
    if into.noise_period.to_bits() != next.noise_period.to_bits() || into.values != next.values {
        return Err(format!(
            "planned point {} differently (noise period {} s against {} s): another build or machine?",
            into.point, into.noise_period, next.noise_period
        ));
    }
    into.plan_seconds = into.plan_seconds.max(next.plan_seconds);
    into.runs.extend(next.runs.iter().cloned());
    Ok(())
}
