//! `vitrum simulate`: a Monte Carlo campaign of one controller in closed
//! loop with the nonlinear plant under w(t) ∈ W; writes per-run and summary
//! statistics to `simulate_<controller>.json`.

use crate::controllers::{ControllerKind, build};
use crate::report::write;
use crate::scenario_file::{load_scenario, unknown_model};
use clap::Args;
use serde_json::{Value, json};
use std::path::PathBuf;
use vitrum::Model;
use vitrum::closed_loop::{ClosedLoop, Noise, Run, Summary, campaign};
use vitrum::scenario::Scenario;

/// Arguments of `vitrum simulate`.
#[derive(Args)]
pub struct SimulateArgs {
    /// The scenario file (TOML) with a `[robust]` table (its Q_w is W);
    /// default: the built-in youBot + glass case study.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// The controller in the loop.
    #[arg(long, value_enum)]
    controller: ControllerKind,
    /// Runs of the campaign.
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
    /// Directory for simulate_<controller>.json.
    #[arg(long, default_value = "out")]
    out: PathBuf,
}

/// Runs `vitrum simulate`.
pub fn run(args: &SimulateArgs) -> Result<(), String> {
    let scenario = load_scenario(args.scenario.as_deref())?;
    match scenario.model.as_str() {
        "youbot-glass" => simulate(vitrum_models::YoubotGlass::default(), &scenario, args),
        other => Err(unknown_model(&scenario, other)),
    }
}

fn simulate<M: Model + Sync>(
    mut model: M,
    scenario: &Scenario,
    args: &SimulateArgs,
) -> Result<(), String> {
    let (spec, settings) = scenario
        .resolve_robust(&mut model)
        .map_err(|e| e.to_string())?;
    let noises = Noise::family(&args.noise).expect("clap checked the name");
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create `{}`: {e}", args.out.display()))?;
    let name = args.controller.name();
    let built = build(
        args.controller,
        &model,
        &spec,
        &settings,
        scenario.mpc.replan_every,
    )?;
    let plant = ClosedLoop::new(
        &model,
        &spec,
        &settings.disturbance,
        settings.substeps,
        built.step,
    )
    .ok_or("Q_w is not positive definite or s₀ is not fully given")?;
    let runs = with_progress(args.runs, |tick| {
        campaign(
            &plant,
            &built.controller,
            noises,
            args.runs,
            args.seed,
            |_| tick(),
        )
    });
    let summary = Summary::of(&runs);
    println!(
        "{name}: {} runs, {} violated a path constraint ({} the strain), {} left the tube; max σ/τ = {:.4}; T median {:.6} s; re-solves median {:.1} ms, max {:.1} ms",
        summary.runs,
        summary.violating_runs,
        summary.piece_violating_runs,
        summary.tube_escapes,
        summary.max_measure_ratio,
        summary.arrival[1],
        1e3 * summary.solve_seconds[0],
        1e3 * summary.solve_seconds[2],
    );
    let report = json!({
        "controller": name,
        "scenario": scenario.source_path(),
        "noise": args.noise,
        "seed": args.seed,
        "noise_period": built.step,
        "plan_seconds": built.plan_seconds,
        "summary": summary_json(&summary, noises),
        "runs": runs.iter().enumerate().map(|(k, r)| run_json(k, r)).collect::<Vec<_>>(),
    });
    let path = args.out.join(format!("simulate_{name}.json"));
    let text = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    write(&path, &(text + "\n"))?;
    println!("wrote {}", path.display());
    Ok(())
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
        "noises": noises.iter().map(|n| format!("{n:?}")).collect::<Vec<_>>(),
        "violating_runs_by_kind": {
            "strain": s.piece_violating_runs,
            "theta": s.theta_violating_runs,
            "theta_dot": s.theta_dot_violating_runs,
            "torque": s.torque_violating_runs,
            "input": s.input_violating_runs,
        },
        "worst_violation": violations_json(&s.violations),
        "max_excursion": s.max_excursion,
        "failed_runs": s.failed_runs,
        "T": { "min": s.arrival[0], "median": s.arrival[1], "max": s.arrival[2] },
        "replans": s.replans,
        "failed_replans": s.failed_replans,
        "solve_seconds": { "median": s.solve_seconds[0], "p99": s.solve_seconds[1], "max": s.solve_seconds[2] },
    })
}

fn violations_json(v: &vitrum::closed_loop::Violations) -> Value {
    let finite = |x: f64| x.is_finite().then_some(x);
    json!({
        "strain": finite(v.pieces),
        "theta": finite(v.theta),
        "theta_dot": finite(v.theta_dot),
        "torque": finite(v.torque),
        "input": finite(v.input),
    })
}

fn run_json(k: usize, r: &Run) -> Value {
    json!({
        "run": k,
        "noise": format!("{:?}", r.noise),
        "T": r.arrival,
        "final_state": r.final_state,
        "violation": violations_json(&r.violations),
        "max_sigma_over_tau": r.measure_ratio,
        "excursion": r.excursion,
        "replans": r.replans,
        "failed_replans": r.failed_replans,
        "solve_seconds": r.solve_seconds,
        "error": r.error,
    })
}
