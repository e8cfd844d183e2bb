//! The youBot case study's nominal OCP (7), from the built-in scenario.

mod common;

use common::{RATE, THETA, TORQUE, workspace_file};
use vitrum::Model;
use vitrum::ocp::{Guess, NominalSolution, OcpSpec, PathConstraints, resimulate, solve_nominal};
use vitrum::rk4::Rk4;
use vitrum::scenario::Scenario;
use vitrum::sqp::{SqpSettings, SqpStatus};
use vitrum_models::YoubotGlass;

/// The model and the OCP of the built-in scenario (every path constraint at
/// every RK4 step). The IPOPT references
/// impose the path constraints at the nodes only, so every comparison with
/// them sets [`PathConstraints::Nodes`].
fn case_study() -> (YoubotGlass, OcpSpec) {
    let mut m = YoubotGlass::default();
    let scenario =
        Scenario::from_toml_str(vitrum_models::YOUBOT_GLASS_SCENARIO, "youbot_glass.toml").unwrap();
    let spec = scenario.resolve(&mut m).unwrap();
    (m, spec)
}

/// Solves the built-in scenario from the default guess (with the scenario's
/// or the given initial T), or from IPOPT's solution of `variant` if given.
fn solve_with(
    path_constraints: PathConstraints,
    ipopt_variant: Option<&str>,
    initial_time: Option<f64>,
) -> (YoubotGlass, NominalSolution) {
    let (m, mut spec) = case_study();
    spec.path_constraints = path_constraints;
    spec.initial_time = initial_time.unwrap_or(spec.initial_time);
    let guess = ipopt_variant.map(|variant| {
        let r = &ipopt_reference()[variant];
        let rows = |key: &str| -> Vec<Vec<f64>> { serde_json::from_value(r[key].clone()).unwrap() };
        let time = r["T_star"].as_f64().unwrap();
        Guess::new(
            &spec,
            YoubotGlass::NS,
            YoubotGlass::NQ,
            rows("s"),
            rows("v"),
            time,
        )
        .unwrap()
    });
    let sol = solve_nominal(&m, spec, guess, &SqpSettings::default(), 10, |_| {}).unwrap();
    (m, sol)
}

fn solve(path_constraints: PathConstraints) -> (YoubotGlass, NominalSolution) {
    solve_with(path_constraints, None, None)
}

/// IPOPT's solutions of the same transcription (`bench/ipopt/nominal_reference.json`).
fn ipopt_reference() -> serde_json::Value {
    let text =
        std::fs::read_to_string(workspace_file("bench/ipopt/nominal_reference.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// IPOPT's T* of a variant.
fn ipopt_time(variant: &str) -> f64 {
    ipopt_reference()[variant]["T_star"].as_f64().unwrap()
}

/// T within `rel` (relative) of IPOPT's T* for `variant`.
fn assert_time_near_ipopt(sol: &NominalSolution, variant: &str, rel: f64, context: &str) {
    let reference = ipopt_time(variant);
    assert!(
        (sol.time - reference).abs() <= rel * reference,
        "{context}: T = {}, IPOPT ({variant}) {reference}",
        sol.time
    );
}

/// T within 0.5 % of IPOPT's for `variant`: the spread of the minima the
/// SQP reaches from the starts of `bench/multistart.sh` (bench/README.md).
fn assert_near_ipopt(sol: &NominalSolution, variant: &str, context: &str) {
    assert_time_near_ipopt(sol, variant, 5e-3, context);
}

/// At IPOPT's KKT point of `variant`: T* to 1e-8 (IPOPT relaxes its bounds
/// by 1e-8 relative, which moves T* by 3e-9), and the between-node σx of the
/// fine re-simulation to 1e-5 (IPOPT's script: 100 substeps per interval, ours
/// 10 per RK4 step, i.e. the same grid).
fn assert_at_ipopts_kkt_point(sol: &NominalSolution, variant: &str, context: &str) {
    assert_time_near_ipopt(sol, variant, 1e-8, context);
    let between = ipopt_reference()[variant]["between_nodes"]["max_sigma_x_continuous"]
        .as_f64()
        .unwrap();
    assert!(
        (sol.between_nodes.measures[0].max - between).abs() <= 1e-5 * between,
        "{context}, {variant}: max σx between nodes {}, IPOPT's re-simulation {between}",
        sol.between_nodes.measures[0].max
    );
}

fn check_nodes(sol: &NominalSolution) {
    assert_eq!(sol.status, SqpStatus::Solved, "{}", sol.message);
    assert!(
        sol.kkt_residual <= 1e-6,
        "KKT residual {}",
        sol.kkt_residual
    );
    assert!(
        sol.max_defect <= 1e-9,
        "continuity defect {}",
        sol.max_defect
    );
    let tol = 1e-9;
    let within = |x: f64, (lo, hi): (f64, f64)| lo - tol <= x && x <= hi + tol;
    for s in &sol.node_s {
        for i in 0..3 {
            assert!(within(s[i], THETA[i]), "θ{i} = {} out of bounds", s[i]);
            assert!(
                within(s[6 + i], TORQUE[i]),
                "u{i} = {} out of bounds",
                s[6 + i]
            );
        }
    }
    for v in &sol.node_v {
        assert!(
            (0..3).all(|i| within(v[i], RATE[i])),
            "v = {v:?} out of bounds"
        );
    }
}

#[test]
fn strained_solve_converges_holds_the_strain_at_the_nodes_and_reports_between_nodes() {
    let (m, sol) = solve(PathConstraints::Nodes);
    check_nodes(&sol);
    let mut pieces = vec![0.0; m.piece_names().len()];
    for s in &sol.node_s {
        m.constraints(s, &[0.0; 3], &mut pieces);
        assert!(
            pieces.iter().all(|c| *c <= 1e-6),
            "strain piece violated at a node: {pieces:?}"
        );
    }
    // The between-node check is reported (docs/problems.md): here σx overshoots τ.
    assert!(sol.max_violation_between_nodes > 0.0);
    // Room above the iterations of the default settings (bench/README.md).
    assert!(sol.iterations <= 40, "{} iterations", sol.iterations);
    // From the same guess IPOPT reaches the same KKT point: T* to 1e-8 (its
    // bound relaxation moves T* by 3e-9) and the same between-node σx. Which
    // of the OCP's many minima a solver reaches depends on its whole path
    // (bench/README.md, multi-start table), so a change anywhere in the SQP
    // may move this solve to another, valid, minimum: then check
    // `bench/multistart.sh` before relaxing this to `assert_near_ipopt`.
    assert_at_ipopts_kkt_point(&sol, "a", "default guess");
}

#[test]
fn unstrained_solve_converges() {
    let (_, sol) = solve(PathConstraints::Off);
    check_nodes(&sol);
    // Without the strain constraint the plate is strained far above τ.
    assert!(
        sol.between_nodes.measures[0].max > 1.3 * sol.bounds[0],
        "σx max {}",
        sol.between_nodes.measures[0].max
    );
    assert_near_ipopt(&sol, "b", "default guess");
}

/// Started at IPOPT's solution, the SQP must find it a KKT point of its own
/// transcription and stay there.
#[test]
fn from_ipopts_solution_both_variants_stay_at_the_same_kkt_point() {
    for (variant, path_constraints) in [("a", PathConstraints::Nodes), ("b", PathConstraints::Off)]
    {
        let (_, sol) = solve_with(path_constraints, Some(variant), None);
        check_nodes(&sol);
        assert!(
            sol.iterations <= 3,
            "{variant}: {} iterations",
            sol.iterations
        );
        assert_at_ipopts_kkt_point(&sol, variant, "from IPOPT's solution");
    }
}

/// From guesses of T far from T* the SQP still converges (to one of the
/// local minima within 0.6 % of each other, see bench/ipopt/README.md). From
/// 0.5 s the linearised constraints are nearly inconsistent and the QP
/// multipliers explode; from 3 s the plain QP ends in Clarabel's
/// insufficient progress, and later the filter accepts no step of it:
/// these starts need the elastic QP and feasibility restoration.
#[test]
fn converges_from_initial_times_far_from_the_optimum() {
    for initial_time in [0.5, 3.0] {
        let (_, sol) = solve_with(PathConstraints::Nodes, None, Some(initial_time));
        check_nodes(&sol);
        assert_near_ipopt(&sol, "a", &format!("from T₀ = {initial_time}"));
    }
}

/// With T ≤ 0.6 s, below every local minimum (T* ≈ 0.80 s), no trajectory
/// exists: the solve must end infeasible (the restoration step finds no
/// reduction of the violation), at the time bound, not in a numerical error.
#[test]
fn a_time_bound_below_the_minimum_time_is_reported_infeasible() {
    let (m, mut spec) = case_study();
    spec.path_constraints = PathConstraints::Nodes;
    spec.time = (0.05, 0.6);
    spec.initial_time = 0.5;
    let sol = solve_nominal(&m, spec, None, &SqpSettings::default(), 10, |_| {}).unwrap();
    assert_eq!(sol.status, SqpStatus::Infeasible, "{}", sol.message);
    assert!((sol.time - 0.6).abs() < 1e-9, "T = {}", sol.time);
    assert!(sol.max_defect > 1e-2, "defect {}", sol.max_defect);
}

/// With the constraints at the nodes only, θ₃ of the optimum leaves its
/// bound 2.88 rad between the nodes. The report must say so, and agree with
/// an independent re-simulation of IPOPT's solution at the same KKT point
/// (the same fine grid: 10 RK4 substeps per integrator step).
#[test]
fn node_only_constraints_report_the_theta_excursion_between_nodes() {
    let (m, sol) = solve(PathConstraints::Nodes);
    check_nodes(&sol);
    assert_at_ipopts_kkt_point(&sol, "a", "default guess");
    let theta3 = sol.between_nodes.theta[2];
    assert_eq!((theta3.lo, theta3.hi), (-2.88, 2.88));
    assert!(theta3.max > 2.88 + 0.1, "max θ₃ = {}", theta3.max);
    assert_eq!(theta3.violation(), theta3.max - 2.88);
    assert!(sol.max_violation_between_nodes >= theta3.violation());

    let r = &ipopt_reference()["a"];
    let rows = |key: &str| -> Vec<Vec<f64>> { serde_json::from_value(r[key].clone()).unwrap() };
    let (s, v, time) = (rows("s"), rows("v"), r["T_star"].as_f64().unwrap());
    let fine = Rk4 {
        steps: 100,
        h: 1.0 / 1000.0,
    };
    let theirs = resimulate(&m, &fine, &s[0], &v, time);
    let max = theirs
        .s
        .iter()
        .map(|x| x[2])
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        (theta3.max - max).abs() <= 1e-5,
        "max θ₃ {} against {max} on IPOPT's solution",
        theta3.max
    );
}

/// With every path constraint also imposed after every RK4 step (the
/// scenario's default), the fine re-simulation keeps θ and u within their
/// bounds and the strain below τ, up to what the RK4 grid misses between
/// its steps (a peak between two steps; bench/README.md reports the
/// measured excess): 2e-4 rad, 2e-4 N·m, 3e-3 τ. The price in T is small:
/// within 0.5 % of the node-only optimum.
#[test]
fn every_path_constraint_at_every_rk4_step_holds_between_nodes() {
    let (_, sol) = solve(PathConstraints::Steps);
    check_nodes(&sol);
    let between = &sol.between_nodes;
    for (kind, es) in [("θ", &between.theta), ("u", &between.u)] {
        for (i, e) in es.iter().enumerate() {
            assert!(e.violation() <= 2e-4, "{kind}{}: {e:?}", i + 1);
        }
    }
    for (name, e) in YoubotGlass::default()
        .measure_names()
        .iter()
        .zip(&between.measures)
    {
        assert!(e.violation() <= 3e-3 * e.hi, "{name}: {e:?}");
    }
    assert_near_ipopt(&sol, "a", "every path constraint at every step");
}
