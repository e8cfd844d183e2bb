//! `vitrum nominal`: solve the nominal time-optimal OCP of a scenario and
//! write `nominal.json`, the finely re-simulated trajectory as CSV and the
//! figures (docs/problems.md).

use crate::figures::{self, Figure, Level, Series};
use crate::report::{pretty, short, status_name, tidy, write};
use crate::scenario_file::{
    ScenarioCommand, SpecArg, load_scenario, model_label, run_on_its_model,
};
use crate::starts::{chosen, parse_starts, print_starts, starts_json};
use clap::Args;
use serde_json::{Map, Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;
use vitrum::Model;
use vitrum::ocp::{
    Excursion, Guess, MultiStart, NominalSolution, OcpSpec, PathConstraints, solve_multistart,
};
use vitrum::scenario::Scenario;
use vitrum::sqp::{HessianStrategy, IterationLog, SqpSettings, SqpStatus};

/// RK4 substeps per integrator step of the re-simulation between the nodes.
const SUBSTEPS: usize = 10;

/// Arguments of `vitrum nominal`.
#[derive(Args)]
pub struct NominalArgs {
    /// The scenario file (TOML); default: the built-in youBot + glass case study.
    #[arg(long)]
    scenario: Option<PathBuf>,
    #[command(flatten)]
    spec: SpecArg,
    /// Drop the strain constraints (`path_constraints = off`: the θ, θ̇, u
    /// bounds then hold at the nodes only).
    #[arg(long)]
    no_strain: bool,
    /// Directory for nominal.json, nominal_trajectory.csv and the figures.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Start from an earlier solution: a nominal.json of the same scenario
    /// (its `T` and `nodes.s`, `nodes.v`).
    #[arg(long)]
    guess: Option<PathBuf>,
    /// The QPs' Hessian: `exact` (second-order adjoint of the generated
    /// derivatives, convexified) or `bfgs` (damped BFGS per interval).
    #[arg(long, default_value = "exact", value_parser = parse_hessian)]
    hessian: HessianStrategy,
    /// Solve from K starts in parallel and keep the lowest T: the `--guess`
    /// if given, then the scenario's `transcription.starts`, else initial
    /// times T₀·2^(±j/2) around its `initial_time` (default: 1, or every
    /// listed start).
    #[arg(long, value_name = "K", value_parser = parse_starts)]
    starts: Option<usize>,
}

/// A [`HessianStrategy`] by its kebab-case name.
fn parse_hessian(name: &str) -> Result<HessianStrategy, String> {
    serde_json::from_value(Value::String(name.into()))
        .map_err(|_| format!("`{name}` is not a Hessian strategy (exact, bfgs)"))
}

/// The part of a `nominal.json` that a warm start reads.
#[derive(serde::Deserialize)]
struct GuessFile {
    #[serde(rename = "T")]
    time: f64,
    nodes: GuessNodes,
}

#[derive(serde::Deserialize)]
struct GuessNodes {
    s: Vec<Vec<f64>>,
    v: Vec<Vec<f64>>,
}

/// Reads a warm start for `spec` from a `nominal.json`; errors name the file
/// and the field.
fn read_guess<M: Model>(model: &M, path: &Path, spec: &OcpSpec) -> Result<Guess, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
    let file: GuessFile =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    Guess::new(
        spec,
        model.ns(),
        model.nq(),
        file.nodes.s,
        file.nodes.v,
        file.time,
    )
    .map_err(|e| format!("{}: {e}", path.display()))
}

/// Runs `vitrum nominal`.
pub fn run(args: &NominalArgs) -> Result<(), String> {
    let scenario = load_scenario(args.scenario.as_deref())?;
    run_on_its_model(&scenario, args.spec.path.as_deref(), args)
}

impl ScenarioCommand for NominalArgs {
    fn run<M: Model + Clone + 'static>(&self, model: M, scenario: &Scenario) -> Result<(), String> {
        solve(model, scenario, self)
    }
}

/// Resolves the scenario on `model`, solves, writes every output.
fn solve<M: Model>(mut model: M, scenario: &Scenario, args: &NominalArgs) -> Result<(), String> {
    let mut spec = scenario.resolve(&mut model).map_err(|e| e.to_string())?;
    if args.no_strain {
        spec.path_constraints = PathConstraints::Off;
    }
    let guess = match &args.guess {
        Some(path) => Some(read_guess(&model, path, &spec)?),
        None => None,
    };
    let listed = scenario.transcription.starts.as_deref();
    let starts = chosen(args.starts, guess, listed, &spec)?;
    let parallel = starts.len() > 1;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create `{}`: {e}", args.out.display()))?;

    let source = scenario.source_path().unwrap_or("<scenario>");
    eprintln!(
        "vitrum nominal: {}, scenario {source}, N = {} intervals × {} RK4 steps, path constraints: {}",
        model_label(&model, scenario, args.spec.path.as_deref()),
        spec.intervals,
        spec.steps_per_interval,
        constraints_name(spec.path_constraints),
    );
    if parallel {
        eprintln!("solving from {} starts in parallel …", starts.len());
    } else {
        eprintln!(
            "{:>4}  {:>12}  {:>10}  {:>10}  {:>10}  {:>8}  {:>4}  {:>7}",
            "iter", "objective", "kkt", "violation", "step", "alpha", "qp", "δ"
        );
    }
    let settings = SqpSettings {
        hessian: args.hessian,
        ..SqpSettings::default()
    };
    let started = Instant::now();
    let result = solve_multistart(&model, &spec, starts, &settings, SUBSTEPS, |_, log| {
        if !parallel {
            progress(log)
        }
    })
    .map_err(|e| e.to_string())?;
    let solve_seconds = started.elapsed().as_secs_f64();
    if parallel {
        print_starts(&result);
    }
    let solution = &result.best;

    let fine_steps = spec.steps_per_interval * SUBSTEPS;
    let report = report_json(&model, &result, solve_seconds);
    let json_path = args.out.join("nominal.json");
    let json_text = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    write(&json_path, &(json_text + "\n"))?;
    let csv_path = args.out.join("nominal_trajectory.csv");
    write(&csv_path, &trajectory_csv(&model, solution, fine_steps))?;
    let mut written = vec![json_path, csv_path];
    for (stem, figure) in figures_of(&model, solution) {
        written.extend(figures::render(&figure, &args.out, stem)?);
    }

    print_summary(&model, &result, solve_seconds, &written);
    Ok(())
}

fn constraints_name(p: PathConstraints) -> &'static str {
    match p {
        PathConstraints::Nodes => "at the nodes",
        PathConstraints::Steps => "at every RK4 step",
        PathConstraints::Off => "off",
    }
}

/// One line per SQP iteration on stderr (`r`: a feasibility-restoration
/// step; δ: the Hessian's diagonal shift, `-` if none).
fn progress(log: &IterationLog) {
    let delta = if log.delta > 0.0 {
        format!("{:.1e}", log.delta)
    } else {
        "-".into()
    };
    eprintln!(
        "{:>4}  {:>12.6}  {:>10.3e}  {:>10.3e}  {:>10.3e}  {:>8.4}  {:>4}  {delta:>7}{}",
        log.iteration,
        log.objective,
        log.kkt_residual,
        log.constraint_violation,
        log.step,
        log.alpha,
        log.qp_iterations,
        if log.restoration { " r" } else { "" }
    );
}

fn measure_index<M: Model>(model: &M, name: &str) -> Option<usize> {
    model.measure_names().iter().position(|m| *m == name)
}

/// The strength τ: the bound of σx (`None` for a model without σx).
fn tau<M: Model>(model: &M, solution: &NominalSolution) -> Option<f64> {
    let k = measure_index(model, "sigma_x")?;
    solution.bounds.get(k).copied()
}

/// `nominal.json`: the status, `T`, the solver's figures, `nodes` (t, s, v)
/// of the best start (`solve_seconds`: of all starts together), `starts`
/// (every start, [`starts_json`]) and `best_start` (the winner's index),
/// and the path constraints on the fine re-simulation (every RK4 step split
/// in `SUBSTEPS`): `max_<measure>` and `tau` as before, and
///
/// ```text
/// "max_violation_between_nodes": the largest violation below (each in its own unit),
/// "between_nodes": {
///   "theta":     [{"min", "max", "lo", "hi", "violation"}, … one per joint],
///   "theta_dot": [… the same; lo, hi null where unbounded],
///   "u":         [… the same],
///   "<measure>": {"max", "bound", "violation"}, … one per constraint (sigma_x, sigma_y)
/// }
/// ```
///
/// with `violation = max(0, max − hi, lo − min)`. v is piecewise constant:
/// its bounds hold wherever they hold at the nodes, so it has no entry.
fn report_json<M: Model>(model: &M, result: &MultiStart, solve_seconds: f64) -> Value {
    let solution = &result.best;
    let mut out = Map::new();
    out.insert("status".into(), json!(status_name(solution.status)));
    let message = (solution.status != SqpStatus::Solved || !solution.message.is_empty())
        .then(|| solution.message.clone());
    out.insert("message".into(), json!(message));
    out.insert("T".into(), json!(solution.time));
    out.insert("iterations".into(), json!(solution.iterations));
    out.insert("solve_seconds".into(), json!(solve_seconds));
    out.insert("kkt_residual".into(), json!(solution.kkt_residual));
    out.insert("max_defect".into(), json!(solution.max_defect));
    let between = &solution.between_nodes;
    for (name, e) in model.measure_names().iter().zip(&between.measures) {
        out.insert(format!("max_{name}"), json!(e.max));
    }
    out.insert("tau".into(), json!(tau(model, solution)));
    out.insert(
        "max_violation_between_nodes".into(),
        json!(solution.max_violation_between_nodes),
    );
    let ranges = |es: &[Excursion]| -> Vec<Value> {
        es.iter()
            .map(|e| json!({"min": e.min, "max": e.max, "lo": e.lo, "hi": e.hi, "violation": e.violation()}))
            .collect()
    };
    let mut kinds = Map::new();
    kinds.insert("theta".into(), json!(ranges(&between.theta)));
    kinds.insert("theta_dot".into(), json!(ranges(&between.theta_dot)));
    kinds.insert("u".into(), json!(ranges(&between.u)));
    for (name, e) in model.measure_names().iter().zip(&between.measures) {
        kinds.insert(
            name.to_string(),
            json!({"max": e.max, "bound": e.hi, "violation": e.violation()}),
        );
    }
    out.insert("between_nodes".into(), Value::Object(kinds));
    out.insert(
        "nodes".into(),
        json!({"t": solution.node_t, "s": tidy(&solution.node_s), "v": tidy(&solution.node_v)}),
    );
    out.insert("starts".into(), starts_json(result));
    out.insert("best_start".into(), json!(result.winner));
    Value::Object(out)
}

/// The CSV header: t, θ, θ̇, u, v (the interval's control) and the measures;
/// explicit dynamics: t, x, u, v and the measures.
fn csv_header<M: Model>(model: &M) -> String {
    let mut columns = vec!["t".to_owned()];
    let [theta, theta_dot, u] = vitrum::state_parts(model).map(|r| r.len());
    let theta_name = if model.mechanical() { "theta" } else { "x" };
    for (part, n) in [
        (theta_name, theta),
        ("theta_dot", theta_dot),
        ("u", u),
        ("v", model.nq()),
    ] {
        columns.extend((1..=n).map(|i| format!("{part}{i}")));
    }
    columns.extend(model.measure_names().iter().map(|m| m.to_string()));
    columns.join(",")
}

/// The fine trajectory as CSV; `fine_steps` RK4 steps per interval.
fn trajectory_csv<M: Model>(model: &M, solution: &NominalSolution, fine_steps: usize) -> String {
    let fine = &solution.fine;
    let mut text = csv_header(model);
    text.push('\n');
    let zero = vec![0.0; model.nq()];
    for (i, ((t, s), m)) in fine.t.iter().zip(&fine.s).zip(&fine.measures).enumerate() {
        // Sample i > 0 ends a step of interval (i − 1) / fine_steps.
        let interval = i.saturating_sub(1) / fine_steps.max(1);
        let v = solution
            .node_v
            .get(interval.min(solution.node_v.len().saturating_sub(1)))
            .unwrap_or(&zero);
        let _ = write!(text, "{t}");
        for x in s.iter().chain(v).chain(m) {
            let _ = write!(text, ",{}", x + 0.0); // no "-0"
        }
        text.push('\n');
    }
    text
}

/// The figures `(file stem, figure)`: θ(t) and u(t) against their bounds
/// (dashed, in each joint's colour), and the constraints' quantities against
/// theirs.
pub(crate) fn figures_of<M: Model>(
    model: &M,
    solution: &NominalSolution,
) -> Vec<(&'static str, Figure)> {
    let parts = vitrum::state_parts(model);
    let fine = &solution.fine;
    let between = &solution.between_nodes;
    let nodes = || solution.node_t.iter().zip(&solution.node_s);
    let state =
        |caption: &str, y_label: &str, symbol: &str, offset: usize, bounds: &[Excursion]| Figure {
            caption: caption.to_owned(),
            x_label: "t (s)".into(),
            y_label: y_label.to_owned(),
            series: (0..bounds.len())
                .map(|i| Series {
                    name: format!("{symbol}{}", i + 1),
                    points: fine
                        .t
                        .iter()
                        .zip(&fine.s)
                        .map(|(&t, s)| (t, s[offset + i]))
                        .collect(),
                    markers: nodes().map(|(&t, s)| (t, s[offset + i])).collect(),
                })
                .collect(),
            levels: bound_levels(symbol, bounds),
            marker_label: Some("shooting nodes".into()),
            bundles: Vec::new(),
        };
    let (theta, torque) = if model.mechanical() {
        let theta = state("Joint angles θ(t)", "θ (rad)", "θ", 0, &between.theta);
        (
            theta,
            state(
                "Joint torques u(t)",
                "u (N·m)",
                "u",
                parts[2].start,
                &between.u,
            ),
        )
    } else {
        let x = state("States x(t)", "x", "x", 0, &between.theta);
        (
            x,
            state("Inputs u(t)", "u", "u", parts[2].start, &between.u),
        )
    };

    // Strains in kPa when the bounds are of that size (σ in Pa).
    let large = solution.bounds.iter().any(|b| b.abs() >= 1e3);
    let (scale, unit) = if large { (1e-3, " kPa") } else { (1.0, "") };
    let w0 = vec![0.0; model.nw()];
    let node_measures: Vec<Vec<f64>> = solution
        .node_s
        .iter()
        .map(|s| {
            let mut m = vec![0.0; model.measure_names().len()];
            model.measures(s, &w0, &mut m);
            m
        })
        .collect();
    let series = model
        .measure_names()
        .iter()
        .enumerate()
        .map(|(k, name)| Series {
            name: pretty(name),
            points: fine
                .t
                .iter()
                .zip(&fine.measures)
                .map(|(&t, m)| (t, scale * m[k]))
                .collect(),
            markers: solution
                .node_t
                .iter()
                .zip(&node_measures)
                .map(|(&t, m)| (t, scale * m[k]))
                .collect(),
        })
        .collect();
    let mut levels: Vec<Level> = Vec::new();
    for (k, &bound) in solution.bounds.iter().enumerate() {
        if levels.iter().any(|l| l.y == scale * bound) {
            continue;
        }
        let strength = model.measure_names()[k].starts_with("sigma_");
        let symbol = if strength {
            "τ".to_owned()
        } else {
            format!("bound of {}", pretty(&model.measure_names()[k]))
        };
        levels.push(Level {
            name: format!("{symbol} = {}{unit}", short(scale * bound)),
            y: scale * bound,
            series: None,
        });
    }
    let names: Vec<String> = model.measure_names().iter().map(|m| pretty(m)).collect();
    let strain = Figure {
        caption: format!(
            "{} against {}",
            names
                .iter()
                .map(|n| format!("{n}(t)"))
                .collect::<Vec<_>>()
                .join(", "),
            if levels.len() == 1 && levels[0].name.starts_with('τ') {
                "τ"
            } else {
                "the bounds"
            }
        ),
        x_label: "t (s)".into(),
        y_label: if large {
            format!("{} (kPa)", names.join(", "))
        } else {
            names.join(", ")
        },
        series,
        levels,
        marker_label: Some("shooting nodes".into()),
        bundles: Vec::new(),
    };
    vec![
        ("nominal_theta", theta),
        ("nominal_u", torque),
        ("nominal_sigma", strain),
    ]
}

/// The finite bounds of each `{symbol}ᵢ`, one legend entry per coordinate.
fn bound_levels(symbol: &str, bounds: &[Excursion]) -> Vec<Level> {
    let mut levels = Vec::new();
    for (i, e) in bounds.iter().enumerate() {
        let name = format!("{symbol}{} ∈ [{}, {}]", i + 1, short(e.lo), short(e.hi));
        let sides = [e.lo, e.hi].into_iter().filter(|y| y.is_finite());
        for (k, y) in sides.enumerate() {
            levels.push(Level {
                name: if k == 0 { name.clone() } else { String::new() },
                y,
                series: Some(i),
            });
        }
    }
    levels
}

/// The short summary on stdout.
fn print_summary<M: Model>(
    model: &M,
    result: &MultiStart,
    solve_seconds: f64,
    written: &[PathBuf],
) {
    let solution = &result.best;
    let status = status_name(solution.status);
    if solution.message.is_empty() {
        println!("status: {status}");
    } else {
        println!("status: {status} ({})", solution.message);
    }
    if result.starts.len() > 1 {
        let t0 = result.starts[result.winner].initial_time;
        println!(
            "best of {} starts: start {} (T₀ = {} s)",
            result.starts.len(),
            result.winner,
            short(t0)
        );
    }
    println!(
        "T = {:.6} s, {} iterations in {solve_seconds:.2} s, KKT residual {:.2e}, max defect {:.2e}",
        solution.time, solution.iterations, solution.kkt_residual, solution.max_defect
    );
    let between = &solution.between_nodes;
    let maxima: Vec<String> = (model.measure_names().iter().zip(&between.measures))
        .zip(&solution.bounds)
        .map(|((name, e), bound)| {
            format!(
                "max {} = {} (≤ {})",
                pretty(name),
                short(e.max),
                short(*bound)
            )
        })
        .collect();
    if !maxima.is_empty() {
        println!("{}", maxima.join(", "));
    }
    println!("violation between nodes: {}", violations(model, solution));
    let files: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    println!("wrote {}", files.join(", "));
}

/// The largest between-node violation of each kind of path constraint, with
/// the coordinate that reaches it: `θ 0.1608 rad (θ3), u 0 N·m, σx 8944, σy 0`
/// (θ̇ only where bounded); explicit dynamics: `x 0, u 0` (no units).
fn violations<M: Model>(model: &M, solution: &NominalSolution) -> String {
    let between = &solution.between_nodes;
    let worst = |symbol: &str, unit: &str, es: &[Excursion]| {
        let (i, v) =
            (es.iter().map(Excursion::violation).enumerate()).fold((0, 0.0), |best, (i, v)| {
                if v > best.1 { (i, v) } else { best }
            });
        let at = if v > 0.0 {
            format!(" ({symbol}{})", i + 1)
        } else {
            String::new()
        };
        format!("{symbol} {}{unit}{at}", short(v))
    };
    let ((theta, theta_unit), u_unit) = match model.mechanical() {
        true => (("θ", " rad"), " N·m"),
        false => (("x", ""), ""),
    };
    let mut parts = vec![worst(theta, theta_unit, &between.theta)];
    if between
        .theta_dot
        .iter()
        .any(|e| e.lo.is_finite() || e.hi.is_finite())
    {
        parts.push(worst("θ̇", " rad/s", &between.theta_dot));
    }
    parts.push(worst("u", u_unit, &between.u));
    for (name, e) in model.measure_names().iter().zip(&between.measures) {
        parts.push(format!("{} {}", pretty(name), short(e.violation())));
    }
    parts.join(", ")
}
