//! `vitrum simulate`: a Monte Carlo campaign of one controller in closed
//! loop with the nonlinear plant under w(t) ∈ W, optionally over the points
//! of a sweep (`--sweep`) or as one shard of many (`--shard I/N`); writes
//! per-run and summary statistics to `simulate_<controller>.json`, or a
//! shard's partial result for `vitrum merge`.

use crate::controllers::{ControllerKind, build};
use crate::partial::{Campaign, Partial, PointRuns, digest};
use crate::report::write;
use crate::run_record::{RunRecord, ViolationRecord, noise_name};
use crate::scenario_file::{ScenarioCommand, SpecArg, load_scenario, run_on_its_model};
use crate::shard::Shard;
use clap::Args;
use serde_json::{Map, Value, json};
use std::path::{Path, PathBuf};
use vitrum::Model;
use vitrum::closed_loop::{ClosedLoop, Noise, Summary, campaign};
use vitrum::ocp::OcpSpec;
use vitrum::scenario::{MpcTable, Scenario, Sweep};
use vitrum::tube::zero_order::ZeroOrderSettings;

/// Arguments of `vitrum simulate`.
#[derive(Args)]
pub struct SimulateArgs {
    /// The scenario file (TOML) with a `[robust]` table (its Q_w is W);
    /// default: the built-in youBot + glass case study.
    #[arg(long)]
    scenario: Option<PathBuf>,
    #[command(flatten)]
    spec: SpecArg,
    /// The controller in the loop.
    #[arg(long, value_enum)]
    controller: ControllerKind,
    /// Runs of the campaign (of each sweep point).
    #[arg(long, default_value_t = 200)]
    runs: usize,
    /// Run k draws its noise from a generator seeded by seed + k.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The noise: uniform in W (switching every 1, 5, 25 integrator
    /// steps of the first plan), on its boundary (every 1, 10), adversarial
    /// (pushing out of the tube, pushing the most active strain piece), or
    /// mixed (all of them); run k takes the family's (k mod len)-th kind.
    #[arg(long, default_value = "mixed", value_parser = ["uniform", "boundary", "adversarial", "mixed"])]
    noise: String,
    /// A sweep file (TOML): lists of values for keys of the scenario; the
    /// campaign runs at every point of their grid (docs/scale.md).
    #[arg(long)]
    sweep: Option<PathBuf>,
    /// Run only the I-th of N disjoint ranges of the campaign's runs and
    /// write them to simulate_<controller>.shard-I-of-N.json, for
    /// `vitrum merge` (docs/scale.md).
    #[arg(long, value_name = "I/N")]
    shard: Option<Shard>,
    /// Directory for the results.
    #[arg(long, default_value = "out")]
    out: PathBuf,
}

/// Runs `vitrum simulate`.
pub fn run(args: &SimulateArgs) -> Result<(), String> {
    let scenario = load_scenario(args.scenario.as_deref())?;
    run_on_its_model(&scenario, args.spec.path.as_deref(), args)
}

impl ScenarioCommand for SimulateArgs {
    fn run<M: Model + Clone + 'static>(&self, model: M, scenario: &Scenario) -> Result<(), String> {
        let sweep = match &self.sweep {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .map_err(|e| format!("cannot read the sweep file `{}`: {e}", path.display()))?;
                let path = path.display().to_string();
                Some(Sweep::from_toml_str(&text, &path).map_err(|e| e.to_string())?)
            }
            None => None,
        };
        simulate(model, scenario, sweep.as_ref(), self)
    }
}

fn simulate<M: Model + Clone + Sync>(
    model: M,
    scenario: &Scenario,
    sweep: Option<&Sweep>,
    args: &SimulateArgs,
) -> Result<(), String> {
    let noises = Noise::family(&args.noise).expect("clap checked the name");
    if args.runs == 0 {
        return Err("--runs must be at least 1".into());
    }
    let points = sweep.map_or(1, Sweep::points);
    points
        .checked_mul(args.runs)
        .ok_or("the sweep's points times --runs are too many to count")?;
    let resolved = resolve_points(&model, scenario, sweep)?;
    // Read before the runs, just after the model was read from the same files.
    let spec_digest = args.spec.digest()?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create `{}`: {e}", args.out.display()))?;
    let shard = args.shard.unwrap_or(Shard::WHOLE);
    let mut done = Vec::new();
    for (p, range) in shard.pieces(points, args.runs) {
        let (model, spec, settings, mpc) = &resolved[p];
        let built = build(args.controller, model, spec, settings, mpc)?;
        let plant = ClosedLoop::new(
            model,
            spec,
            &settings.disturbance,
            settings.substeps,
            built.step,
        )
        .ok_or("Q_w is not positive definite or s₀ is not fully given")?;
        let runs = with_progress(range.len(), |tick| {
            campaign(
                &plant,
                &built.controller,
                noises,
                range.clone(),
                args.seed,
                |_| tick(),
            )
        });
        let values = sweep.map_or_else(Map::new, |s| {
            (s.point(p).into_iter())
                .map(|(k, v)| (k.to_owned(), json!(v)))
                .collect()
        });
        done.push(PointRuns {
            point: p,
            values,
            noise_period: built.step,
            plan_seconds: built.plan_seconds,
            runs: (range.zip(&runs))
                .map(|(k, r)| RunRecord::new(k, r))
                .collect(),
        });
    }
    let partial = Partial {
        campaign: Campaign {
            controller: args.controller.name().into(),
            scenario_digest: digest(scenario.source_text().unwrap_or("")),
            spec_digest,
            sweep_digest: sweep.map(|s| digest(s.text())),
            points,
            noise: args.noise.clone(),
            seed: args.seed,
            runs: args.runs,
        },
        shard,
        scenario: scenario.source_path().unwrap_or("<scenario>").into(),
        sweep: sweep.map(|s| s.path().into()),
        points: done,
    };
    if args.shard.is_none() {
        return write_report(&partial, noises, &args.out);
    }
    let held: usize = partial.points.iter().map(|p| p.runs.len()).sum();
    println!(
        "shard {shard}: {held} of the campaign's {} runs",
        points * args.runs
    );
    let path = args.out.join(partial.file_name());
    let text = serde_json::to_string_pretty(&partial).map_err(|e| e.to_string())?;
    write(&path, &(text + "\n"))?;
    println!("wrote {}", path.display());
    Ok(())
}

/// The model, problem and re-planning period (intervals) of every point (the
/// scenario alone without a
/// sweep), all checked before any is planned; a point's errors at swept
/// keys are placed in the sweep file.
fn resolve_points<M: Model + Clone>(
    model: &M,
    scenario: &Scenario,
    sweep: Option<&Sweep>,
) -> Result<Vec<(M, OcpSpec, ZeroOrderSettings, MpcTable)>, String> {
    let Some(sweep) = sweep else {
        let mut model = model.clone();
        let (spec, settings) = scenario
            .resolve_robust(&mut model)
            .map_err(|e| e.to_string())?;
        return Ok(vec![(model, spec, settings, scenario.mpc.clone())]);
    };
    (0..sweep.points())
        .map(|p| {
            let point = sweep.scenario(scenario, p).map_err(|e| e.to_string())?;
            let mut model = model.clone();
            let (spec, settings) =
                (point.resolve_robust(&mut model)).map_err(|e| sweep.locate(p, e).to_string())?;
            Ok((model, spec, settings, point.mpc))
        })
        .collect()
}

/// Writes the report of a whole campaign (run at once, or merged from its
/// shards) to `out/simulate_<controller>.json` — without a sweep the
/// point's plan, summary and runs at the top level, with one under
/// `points` — and prints each point's summary.
pub fn write_report(whole: &Partial, noises: &[Noise], out: &Path) -> Result<(), String> {
    let c = &whole.campaign;
    let mut report = Map::new();
    report.insert("controller".into(), json!(c.controller));
    report.insert("scenario".into(), json!(whole.scenario));
    if let Some(sweep) = &whole.sweep {
        report.insert("sweep".into(), json!(sweep));
    }
    report.insert("noise".into(), json!(c.noise));
    report.insert("seed".into(), json!(c.seed));
    let mut points = Vec::new();
    for point in &whole.points {
        let summary = Summary::of(&point.runs(noises)?);
        let mut entry = Map::new();
        let mut label = c.controller.clone();
        if whole.sweep.is_some() {
            let values: Vec<String> = (point.values.iter())
                .map(|(k, v)| format!("{k} = {v}"))
                .collect();
            label += &format!(" at {}", values.join(", "));
            entry.insert("point".into(), json!(point.point));
            entry.insert("values".into(), json!(point.values));
        }
        print_summary(&label, &summary);
        entry.insert("noise_period".into(), json!(point.noise_period));
        entry.insert("plan_seconds".into(), json!(point.plan_seconds));
        entry.insert("summary".into(), summary_json(&summary, noises));
        entry.insert("runs".into(), json!(point.runs));
        points.push(entry);
    }
    if whole.sweep.is_some() {
        report.insert("points".into(), json!(points));
    } else {
        let [point] = <[_; 1]>::try_from(points)
            .map_err(|_| "a campaign without a sweep has one point".to_string())?;
        report.extend(point);
    }
    let path = out.join(format!("simulate_{}.json", c.controller));
    let text = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    write(&path, &(text + "\n"))?;
    println!("wrote {}", path.display());
    Ok(())
}

fn print_summary(label: &str, summary: &Summary) {
    println!(
        "{label}: {} runs, {} violated a path constraint ({} the strain), {} left the tube; max σ/τ = {:.4}; T median {:.6} s; re-solves median {:.1} ms, max {:.1} ms",
        summary.runs,
        summary.violating_runs,
        summary.piece_violating_runs,
        summary.tube_escapes,
        summary.max_measure_ratio,
        summary.arrival[1],
        1e3 * summary.solve_seconds[0],
        1e3 * summary.solve_seconds[2],
    );
}

/// Runs `work` with a progress bar of `runs` ticks.
pub fn with_progress<T>(runs: usize, work: impl FnOnce(&(dyn Fn() + Sync)) -> T) -> T {
    let bar = indicatif::ProgressBar::new(runs as u64).with_style(
        indicatif::ProgressStyle::with_template("Monte Carlo {bar:40} {pos}/{len} ({eta})")
            .expect("a valid template"),
    );
    let out = work(&|| bar.inc(1));
    bar.finish_and_clear();
    out
}

/// A campaign's statistics as JSON: the keys of `montecarlo.json` first
/// (`runs`, `violating_runs`, `tube_escapes`, `max_sigma_over_tau`,
/// `T_median`, `solve_seconds_median`), then the details.
pub fn summary_json(s: &Summary, noises: &[Noise]) -> Value {
    json!({
        "runs": s.runs,
        "violating_runs": s.violating_runs,
        "tube_escapes": s.tube_escapes,
        "max_sigma_over_tau": s.max_measure_ratio,
        "T_median": s.arrival[1],
        "solve_seconds_median": s.solve_seconds[0],
        "noises": noises.iter().copied().map(noise_name).collect::<Vec<_>>(),
        "violating_runs_by_kind": {
            "strain": s.piece_violating_runs,
            "theta": s.theta_violating_runs,
            "theta_dot": s.theta_dot_violating_runs,
            "torque": s.torque_violating_runs,
            "input": s.input_violating_runs,
        },
        "worst_violation": ViolationRecord::from(&s.violations),
        "max_excursion": s.max_excursion,
        "failed_runs": s.failed_runs,
        "T": { "min": s.arrival[0], "median": s.arrival[1], "max": s.arrival[2] },
        "replans": s.replans,
        "failed_replans": s.failed_replans,
        "solve_seconds": { "median": s.solve_seconds[0], "p99": s.solve_seconds[1], "max": s.solve_seconds[2] },
    })
}
