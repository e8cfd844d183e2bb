//! `vitrum robust`: the robust time-optimal problem of a scenario's
//! `[robust]` table by the zero-order scheme (docs/robust.md); writes
//! `robust.json`, the tube at every integrator step as CSV, and figures.

use crate::figures::{self, Figure, Level, Series};
use crate::report::{pretty, short, status_name as sqp_status_name, tidy, write};
use crate::robust_guess::read_start;
use crate::scenario_file::{
    ScenarioCommand, SpecArg, load_scenario, model_label, run_on_its_model,
};
use crate::simulate::{summary_json, with_progress};
use crate::starts::parse_starts;
use clap::Args;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;
use vitrum::Model;
use vitrum::closed_loop::{ClosedLoop, Noise, Summary, TubeLaw, campaign};
use vitrum::ocp::{Backoffs, OcpSpec, solve_nominal, spread_initial_times};
use vitrum::scenario::Scenario;
use vitrum::sqp::{IterationLog, SqpSettings, SqpStatus};
use vitrum::tube::bounder::Bounder;
use vitrum::tube::multistart::solve_zero_order_multistart;
use vitrum::tube::propagate::{IntervalFeedback, Tube};
use vitrum::tube::refine::{OmegaIteration, RefineSettings, refine};
use vitrum::tube::zero_order::{
    ZeroOrder, ZeroOrderIteration, ZeroOrderSettings, ZeroOrderStatus, solve_zero_order,
    tube_backoffs,
};

/// Arguments of `vitrum robust`.
#[derive(Args)]
pub struct RobustArgs {
    /// The scenario file (TOML) with a `[robust]` table; default: the
    /// built-in youBot + glass case study.
    #[arg(long)]
    scenario: Option<PathBuf>,
    #[command(flatten)]
    spec: SpecArg,
    /// Directory for robust.json, robust_tube.csv and the figures.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// After a solve, simulate this many runs of the tube's law on the
    /// nonlinear plant under w(t) ∈ W (in parallel; `monte_carlo` in
    /// robust.json).
    #[arg(long, default_value_t = 0)]
    monte_carlo: usize,
    /// After a solve, the robust OCP (14) with K, λ, κ free from the
    /// zero-order solution, at most this many SQP iterations per outer
    /// iteration; its law is checked on its own tube and, with
    /// --monte-carlo, simulated (experimental; `refined` in robust.json).
    #[arg(long, default_value_t = 0)]
    refine: usize,
    /// With --refine: at most this many solves of (14), Ω recomputed on the
    /// last law's tube between them; the passing law of lowest T is kept.
    #[arg(long, default_value_t = 20)]
    omega_iterations: usize,
    /// Run the zero-order scheme from K guesses of T in parallel (the
    /// scenario's initial_time, then spread around it as `vitrum nominal
    /// --starts`) and keep the solved one of lowest T; each start is a
    /// whole scheme (`starts` in robust.json).
    #[arg(long, value_name = "K", default_value_t = 1, value_parser = parse_starts)]
    starts: usize,
    /// Start the zero-order scheme from an earlier `robust.json` (its
    /// tube's centre, law and T), e.g. the solution for a smaller Q_w: its
    /// law's tube under this scenario tightens the first solve.
    #[arg(long, value_name = "FILE", conflicts_with = "starts")]
    guess: Option<PathBuf>,
}

/// Runs `vitrum robust`.
pub fn run(args: &RobustArgs) -> Result<(), String> {
    let scenario = load_scenario(args.scenario.as_deref())?;
    run_on_its_model(&scenario, args.spec.path.as_deref(), args)
}

impl ScenarioCommand for RobustArgs {
    fn run<M: Model + Clone + 'static>(&self, model: M, scenario: &Scenario) -> Result<(), String> {
        solve(model, scenario, self)
    }
}

fn solve<M: Model + Sync>(
    mut model: M,
    scenario: &Scenario,
    args: &RobustArgs,
) -> Result<(), String> {
    let (spec, settings) = scenario
        .resolve_robust(&mut model)
        .map_err(|e| e.to_string())?;
    let start = (args.guess.as_deref())
        .map(|path| read_start(&model, path, &spec))
        .transpose()?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create `{}`: {e}", args.out.display()))?;
    let source = scenario.source_path().unwrap_or("<scenario>");
    eprintln!(
        "vitrum robust: {}, scenario {source}, N = {} intervals × {} RK4 steps, zero-order scheme, bounder: {}",
        model_label(&model, scenario, args.spec.path.as_deref()),
        spec.intervals,
        spec.steps_per_interval,
        bounder_name(&settings.bounder)
    );
    eprintln!("nominal optimum of the same scenario …");
    let nominal = solve_nominal(&model, spec.clone(), None, &settings.sqp, 1, |_| {})
        .map_err(|e| e.to_string())?;
    let t_nominal = (nominal.status == SqpStatus::Solved).then_some(nominal.time);
    eprintln!(
        "  T_nominal = {}",
        t_nominal.map_or_else(
            || format!("none ({})", nominal.message),
            |t| format!("{t:.6} s")
        )
    );
    let started = Instant::now();
    let (result, starts) = if args.starts > 1 {
        let times = spread_initial_times(spec.initial_time, spec.time, args.starts);
        if times.len() < args.starts {
            let (lo, hi) = spec.time;
            return Err(format!(
                "--starts {}: bounds.time = [{lo}, {hi}] leaves room for {} initial time(s)",
                args.starts,
                times.len()
            ));
        }
        eprintln!(
            "the zero-order scheme from {} starts in parallel …",
            times.len()
        );
        let (mut all, best) = solve_zero_order_multistart(&model, &spec, &settings, &times)
            .map_err(|e| e.to_string())?;
        let report = robust_starts_json(&times, &all, best);
        for (t, r) in times.iter().zip(&all) {
            eprintln!(
                "  from T = {t:.4} s: {} T = {:.6} s ({} iterations)",
                status_name(r.status),
                r.nominal.time,
                r.iterations.len()
            );
        }
        (all.swap_remove(best.unwrap_or(0)), Some(report))
    } else {
        eprintln!(
            "{:>4}  {:>10}  {:>5}  {:>11}  {:>9}  {:>8}",
            "iter", "T", "sqp", "check", "terminal", "seconds"
        );
        if let Some(path) = &args.guess {
            eprintln!("from {} …", path.display());
        }
        let result = solve_zero_order(&model, &spec, &settings, start.as_ref(), |it| {
            progress(it, started.elapsed().as_secs_f64())
        })
        .map_err(|e| e.to_string())?;
        (result, None)
    };
    let solve_seconds = started.elapsed().as_secs_f64();

    let backoffs = result
        .tube
        .as_ref()
        .map(|tube| tube_backoffs(&model, &spec, tube, &result.law));
    let mut report = report_json(&model, &spec, &settings, &result, t_nominal, solve_seconds);
    if let Some(starts) = starts {
        report["starts"] = starts;
    }
    if let (Some(tube), true) = (&result.tube, args.monte_carlo > 0) {
        let summary = monte_carlo(
            &model,
            &spec,
            &settings,
            tube,
            &result.law,
            args.monte_carlo,
        )?;
        println!(
            "Monte Carlo: {} runs, {} left the tube, {} violated a constraint; largest (s − q)ᵀQ⁻¹(s − q) = {:.3}",
            args.monte_carlo,
            summary["tube_escapes"],
            summary["violating_runs"],
            summary["max_excursion"].as_f64().unwrap_or(f64::NAN)
        );
        report["monte_carlo"] = summary;
    }
    if args.refine > 0 && result.status == ZeroOrderStatus::Solved {
        report["refined"] = refined(&model, &spec, &settings, &result, args, t_nominal)?;
    }
    let json_path = args.out.join("robust.json");
    let json_text = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    write(&json_path, &(json_text + "\n"))?;
    let mut written = vec![json_path];
    if let (Some(tube), Some(backoffs)) = (&result.tube, &backoffs) {
        let csv_path = args.out.join("robust_tube.csv");
        write(&csv_path, &tube_csv(&model, tube, backoffs))?;
        written.push(csv_path);
        for (stem, figure) in figures_of(&model, tube, backoffs) {
            written.extend(figures::render(&figure, &args.out, stem)?);
        }
    }
    println!("status: {}", status_name(result.status));
    if !result.message.is_empty() {
        println!("  {}", result.message);
    }
    if let Some(t) = t_nominal
        && result.status == ZeroOrderStatus::Solved
    {
        println!(
            "T = {:.6} s against T_nominal = {t:.6} s: price {:+.2} %",
            result.nominal.time,
            100.0 * (result.nominal.time / t - 1.0)
        );
    }
    println!(
        "{} iterations in {solve_seconds:.1} s",
        result.iterations.len()
    );
    let files: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    println!("wrote {}", files.join(", "));
    Ok(())
}

/// `robust.json`'s `starts`: per start, in order, its `initial_time`,
/// `status`, `message` (null when solved), `T`, `iterations` and whether it
/// is the one kept (`best`).
fn robust_starts_json(times: &[f64], all: &[ZeroOrder], best: Option<usize>) -> Value {
    (times.iter().zip(all).enumerate())
        .map(|(k, (t, r))| {
            json!({
                "initial_time": t,
                "status": status_name(r.status),
                "message": (!r.message.is_empty()).then_some(&r.message),
                "T": r.nominal.time,
                "iterations": r.iterations.len(),
                "best": best == Some(k),
            })
        })
        .collect()
}

fn bounder_name(b: &Bounder) -> &'static str {
    match b {
        Bounder::Interval(_) => "interval (certified)",
        Bounder::Optimised(_) => "optimised (not certified)",
        Bounder::Paper => "paper",
    }
}

fn status_name(s: ZeroOrderStatus) -> &'static str {
    match s {
        ZeroOrderStatus::Solved => "solved",
        ZeroOrderStatus::Infeasible => "infeasible",
        ZeroOrderStatus::MaxIterations => "max-iterations",
        ZeroOrderStatus::NumericalError => "numerical-error",
    }
}

fn progress(it: &ZeroOrderIteration, seconds: f64) {
    let opt = |v: Option<f64>| v.map_or_else(|| "-".to_owned(), |v| format!("{v:.3e}"));
    eprintln!(
        "{:>4}  {:>10.6}  {:>5}  {:>11}  {:>9}  {:>8.1}",
        it.iteration,
        it.time,
        it.sqp_iterations,
        opt(it.check),
        opt(it.terminal),
        seconds
    );
}

/// `robust.json` (keys in docs/robust.md).
fn report_json<M: Model>(
    model: &M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
    result: &ZeroOrder,
    t_nominal: Option<f64>,
    solve_seconds: f64,
) -> Value {
    let (n, steps) = (model.ns(), spec.steps_per_interval);
    let solved = result.status == ZeroOrderStatus::Solved;
    let time = result.nominal.time;
    let rows = |m: &[f64], k: usize| -> Vec<Vec<f64>> {
        tidy(&m.chunks(k).map(<[f64]>::to_vec).collect::<Vec<_>>())
    };
    let last = result.iterations.last();
    let (nodes, intervals) = match &result.tube {
        Some(tube) => {
            let nodes: Vec<Value> = (0..=spec.intervals)
                .map(|k| {
                    let j = k * steps;
                    let step = j.min(tube.omega_n.len() - 1);
                    json!({
                        "t": tube.t[j],
                        "q": tidy(std::slice::from_ref(&tube.q[j]))[0],
                        "Q": rows(&tube.shape[j], n),
                        "omega_n": rows(&tube.omega_n[step], n),
                        "omega_c": tidy(std::slice::from_ref(&tube.omega_c[j.min(tube.omega_c.len() - 1)]))[0],
                    })
                })
                .collect();
            let intervals: Vec<Value> = result
                .law
                .iter()
                .enumerate()
                .map(|(k, interval)| {
                    let mean = |v: &[f64]| {
                        v[k * steps..(k + 1) * steps].iter().sum::<f64>() / steps as f64
                    };
                    json!({
                        "v_ref": interval.v_ref,
                        "K": rows(&interval.gain, n),
                        "lambda": mean(&tube.lambda),
                        "kappa": mean(&tube.kappa),
                        "lambda_steps": &tube.lambda[k * steps..(k + 1) * steps],
                        "kappa_steps": &tube.kappa[k * steps..(k + 1) * steps],
                    })
                })
                .collect();
            (json!(nodes), json!(intervals))
        }
        None => (Value::Null, Value::Null),
    };
    let iterations: Vec<Value> = result
        .iterations
        .iter()
        .map(|it| json!({"T": it.time, "sqp_iterations": it.sqp_iterations, "check": it.check, "terminal": it.terminal}))
        .collect();
    json!({
        "status": status_name(result.status),
        "message": result.message,
        "scheme": "zero-order",
        "bounder": bounder_name(&settings.bounder),
        "T": solved.then_some(time),
        "T_nominal": t_nominal,
        "price": t_nominal.filter(|_| solved).map(|t| time / t - 1.0),
        "iterations": result.iterations.len(),
        "omega_iterations": result.iterations.iter().filter(|it| it.check.is_some()).count(),
        "solve_seconds": solve_seconds,
        "kkt_residual": result.nominal.kkt_residual,
        "containment": result.tube.as_ref().map(|t| t.containment),
        "check": last.and_then(|it| it.check),
        "terminal": last.and_then(|it| it.terminal),
        "tau": model.measure_names().iter().position(|m| *m == "sigma_x").map(|k| result.nominal.bounds[k]),
        "Q_w": rows(&settings.disturbance, model.nw()),
        "Q_T": rows(&settings.terminal, n),
        "epsilon": settings.initial_shape[0],
        "nodes": nodes,
        "intervals": intervals,
        "history": iterations,
    })
}

/// Per measure, the largest backoff of its pieces at each sample.
fn measure_backoffs<M: Model>(model: &M, b: &Backoffs) -> Vec<Vec<f64>> {
    b.pieces
        .iter()
        .map(|pieces| {
            (0..model.measure_names().len())
                .map(|m| {
                    (model.piece_measures().iter().zip(pieces))
                        .filter(|(k, _)| **k == m)
                        .map(|(_, v)| *v)
                        .fold(0.0, f64::max)
                })
                .collect()
        })
        .collect()
}

fn measures_at<M: Model>(model: &M, q: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let w0 = vec![0.0; model.nw()];
    let (mut m, mut b) = (
        vec![0.0; model.measure_names().len()],
        vec![0.0; model.measure_names().len()],
    );
    model.measures(q, &w0, &mut m);
    model.measure_bounds(q, &w0, &mut b);
    (m, b)
}

/// `robust_tube.csv`: per sample t, q, √diag Q, and per measure its value
/// at the centre and its bound less the tube's backoff.
fn tube_csv<M: Model>(model: &M, tube: &Tube, b: &Backoffs) -> String {
    let n = model.ns();
    let mut out = String::from("t");
    for i in 0..n {
        write!(out, ",q{i}").unwrap();
    }
    for i in 0..n {
        write!(out, ",semi_axis{i}").unwrap();
    }
    for m in model.measure_names() {
        write!(out, ",{m},{m}_tightened_bound").unwrap();
    }
    out.push('\n');
    let backoff = measure_backoffs(model, b);
    for (j, q) in tube.q.iter().enumerate() {
        write!(out, "{}", tube.t[j]).unwrap();
        for v in q {
            write!(out, ",{v}").unwrap();
        }
        for i in 0..n {
            write!(out, ",{}", tube.shape[j][i * n + i].max(0.0).sqrt()).unwrap();
        }
        let (m, bound) = measures_at(model, q);
        for k in 0..m.len() {
            write!(out, ",{},{}", m[k], bound[k] - backoff[j][k]).unwrap();
        }
        out.push('\n');
    }
    out
}

/// Fig. 4 (each strain at the tube's centre with its band `± backoff`
/// against τ; none without constraints) and the joint angles (explicit
/// dynamics: the states x) with their tube band.
pub(crate) fn figures_of<M: Model>(
    model: &M,
    tube: &Tube,
    b: &Backoffs,
) -> Vec<(&'static str, Figure)> {
    let n = model.ns();
    let backoff = measure_backoffs(model, b);
    let measures: Vec<(Vec<f64>, Vec<f64>)> =
        tube.q.iter().map(|q| measures_at(model, q)).collect();
    let band = |name: String, centre: &dyn Fn(usize) -> f64, width: &dyn Fn(usize) -> f64| {
        let line = |sign: f64, label: String| Series {
            name: label,
            points: (0..tube.t.len())
                .map(|j| (tube.t[j], centre(j) + sign * width(j)))
                .collect(),
            markers: Vec::new(),
        };
        [
            line(0.0, name.clone()),
            line(1.0, format!("{name} + band")),
            line(-1.0, format!("{name} − band")),
        ]
    };
    let mut strain = Vec::new();
    for (k, m) in model.measure_names().iter().enumerate() {
        strain.extend(band(pretty(m), &|j| 1e-3 * measures[j].0[k], &|j| {
            1e-3 * backoff[j][k]
        }));
    }
    let tau = 1e-3
        * measures
            .first()
            .and_then(|m| m.1.first())
            .copied()
            .unwrap_or(0.0);
    let sigma = Figure {
        caption: "Strains at the tube's centre with their uncertainty band, against τ".into(),
        x_label: "t (s)".into(),
        y_label: "σ (kPa)".into(),
        series: strain,
        levels: vec![Level {
            name: format!("τ = {} kPa", short(tau)),
            y: tau,
            series: None,
        }],
        marker_label: None,
        bundles: Vec::new(),
    };
    let mut angles = Vec::new();
    let (symbol, caption, y_label) = match model.mechanical() {
        true => ("θ", "Joint angles", "θ (rad)"),
        false => ("x", "States", "x"),
    };
    for i in vitrum::state_parts(model)[0].clone() {
        angles.extend(band(
            format!("{symbol}{}", i + 1),
            &|j| tube.q[j][i],
            &|j| tube.shape[j][i * n + i].max(0.0).sqrt(),
        ));
    }
    let theta = Figure {
        caption: format!("{caption} at the tube's centre with the tube's semi-axes"),
        x_label: "t (s)".into(),
        y_label: y_label.into(),
        series: angles,
        levels: Vec::new(),
        marker_label: None,
        bundles: Vec::new(),
    };
    let sigma = (!model.measure_names().is_empty()).then_some(("robust_sigma", sigma));
    sigma.into_iter().chain([("robust_theta", theta)]).collect()
}

/// `runs` runs of the tube's law on the plant, cycling through every kind
/// of noise, run k seeded by k, with a progress bar: the JSON of
/// `vitrum simulate`'s summary.
fn monte_carlo<M: Model + Sync>(
    model: &M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
    tube: &Tube,
    law: &[IntervalFeedback],
    runs: usize,
) -> Result<Value, String> {
    let controller = TubeLaw::new(tube, law, spec.steps_per_interval)
        .ok_or("a Q of the tube is not positive definite: no Monte Carlo")?;
    let plant = ClosedLoop::new(
        model,
        spec,
        &settings.disturbance,
        settings.substeps,
        tube.t[1] - tube.t[0],
    )
    .ok_or("Q_w is not positive definite: no Monte Carlo")?;
    let noises = &Noise::MIXED;
    let all = with_progress(runs, |tick| {
        campaign(&plant, &controller, noises, 0..runs, 0, |_| tick())
    });
    Ok(summary_json(&Summary::of(&all), noises))
}

/// Scaled gains of (14) are bounded by this, `|K̃ᵢⱼ| = |Kᵢⱼ dⱼ|`; the
/// zero-order gains of the case study exceed it and are clamped (a larger
/// bound made SQP fail at once, see bench/README.md).
const GAIN_BOUND: f64 = 100.0;

/// (14)'s rows are imposed this far inside their bounds (a fraction of a
/// bound's half-width, of a piece's strength): the law's own tube,
/// integrated with the scenario's substeps, is checked on the same rows.
const REFINE_MARGIN: f64 = 3e-3;

/// (14) from the zero-order result as `args` ask (SQP iterations per outer
/// iteration, outer iterations); its law checked on its own tube and, with
/// --monte-carlo, simulated. Iterations on stderr, the outcome as JSON.
fn refined<M: Model + Sync>(
    model: &M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
    start: &ZeroOrder,
    args: &RobustArgs,
    t_nominal: Option<f64>,
) -> Result<Value, String> {
    eprintln!("(14) from the zero-order solution, K, λ, κ free (experimental):");
    let refine_settings = RefineSettings {
        gain_bound: GAIN_BOUND,
        omega_iterations: args.omega_iterations,
        margin: REFINE_MARGIN,
        sqp: SqpSettings {
            max_iterations: args.refine,
            ..settings.sqp.clone()
        },
    };
    let started = Instant::now();
    let sqp_log = |log: &IterationLog| {
        eprintln!(
            "{:>4}  T {:.6}  kkt {:.3e}  violation {:.3e}  δ {:.1e}",
            log.iteration, log.objective, log.kkt_residual, log.constraint_violation, log.delta
        )
    };
    let outer_log = |it: &OmegaIteration| match &it.verdict {
        Some(v) => eprintln!(
            "outer {}: T {:.6} after {} SQP iterations; on its own tube: check {:.3e}, terminal {:.3}, containment {:.3}",
            it.iteration, it.time, it.sqp_iterations, v.check, v.terminal, v.containment
        ),
        None => eprintln!(
            "outer {}: T {:.6}, its tube diverges",
            it.iteration, it.time
        ),
    };
    let Some(done) = refine(
        model,
        spec,
        settings,
        start,
        &refine_settings,
        sqp_log,
        outer_log,
    ) else {
        return Ok(Value::Null);
    };
    let solve_seconds = started.elapsed().as_secs_f64();
    let verified = done.verdict.is_some_and(|v| v.passes());
    println!(
        "(14) refined: {} after {} outer iterations, T = {:.6} s (violation {:.1e}; {})",
        sqp_status_name(done.result.status),
        done.iterations.len(),
        done.time,
        done.result.constraint_violation,
        if verified {
            "its own tube passes"
        } else {
            "its own tube fails"
        }
    );
    let mut report = json!({
        "status": sqp_status_name(done.result.status),
        "message": if done.message.is_empty() { &done.result.message } else { &done.message },
        "T": done.time,
        "price": t_nominal.map(|t| done.time / t - 1.0),
        "iterations": done.iterations.iter().map(|it| it.sqp_iterations).sum::<usize>(),
        "omega_iterations": done.iterations.len(),
        "kkt_residual": done.result.kkt_residual,
        "constraint_violation": done.result.constraint_violation,
        "solve_seconds": solve_seconds,
        "check": done.verdict.map(|v| v.check),
        "terminal": done.verdict.map(|v| v.terminal),
        "containment": done.verdict.map(|v| v.containment),
        "verified": verified,
        "history": done.iterations.iter().map(|it| json!({
            "T": it.time,
            "sqp_iterations": it.sqp_iterations,
            "kkt_residual": it.kkt_residual,
            "check": it.verdict.map(|v| v.check),
            "terminal": it.verdict.map(|v| v.terminal),
            "containment": it.verdict.map(|v| v.containment),
        })).collect::<Vec<_>>(),
    });
    let monte_carlo_runs = args.monte_carlo;
    if let (Some(tube), true) = (&done.tube, monte_carlo_runs > 0) {
        let summary = monte_carlo(model, spec, settings, tube, &done.law, monte_carlo_runs)?;
        println!(
            "Monte Carlo of (14)'s law: {} runs, {} left the tube, {} violated a constraint",
            monte_carlo_runs, summary["tube_escapes"], summary["violating_runs"]
        );
        report["monte_carlo"] = summary;
    }
    Ok(report)
}
