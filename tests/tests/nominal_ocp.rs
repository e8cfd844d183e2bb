//! The nominal time-optimal OCP on problems with known optima.

use vitrum::ocp::{OcpSpec, PathConstraints, solve_nominal};
use vitrum::sqp::{HessianStrategy, SqpSettings, SqpStatus};

vitrum::model! {
    /// A unit point mass on a line: θ̈ = u, u̇ = v.
    model PointMass {
        coordinates x[1];
        inputs force[1];
        body point { mass: 1.0, position: x[0] * ex }
    }
}

const FREE: (f64, f64) = (f64::NEG_INFINITY, f64::INFINITY);

fn spec(initial: [Option<f64>; 3], target: [Option<f64>; 3], v: f64, intervals: usize) -> OcpSpec {
    OcpSpec::builder()
        .initial(initial)
        .target(target)
        .theta([FREE])
        .u([FREE])
        .v([(-v, v)])
        .time((0.1, 20.0))
        .intervals(intervals)
        .steps_per_interval(4)
        .path_constraints(PathConstraints::Nodes)
        .initial_time(1.5)
        .build(&PointMass::default())
        .unwrap()
}

/// Double integrator in (θ̇, u): rest to rest over distance d with |u̇| ≤ 1
/// takes T* = 2√d, with one switch of v from +1 to −1 at T/2; with the exact
/// Hessian and with damped BFGS.
#[test]
fn double_integrator_is_bang_bang_with_t_equal_two_sqrt_d() {
    for hessian in [HessianStrategy::Exact, HessianStrategy::Bfgs] {
        double_integrator(&SqpSettings {
            hessian,
            ..SqpSettings::default()
        });
    }
}

fn double_integrator(settings: &SqpSettings) {
    let d = 1.7;
    let m = PointMass::default();
    let problem = spec(
        [Some(0.0), Some(0.0), Some(0.0)],
        [None, Some(d), Some(0.0)],
        1.0,
        20,
    );
    let sol = solve_nominal(&m, problem, None, settings, 4, |_| {}).unwrap();
    assert_eq!(
        sol.status,
        SqpStatus::Solved,
        "{:?}: {}",
        settings.hessian,
        sol.message
    );
    let t_star = 2.0 * d.sqrt();
    assert!(
        (sol.time - t_star).abs() < 1e-4,
        "T = {}, expected {t_star}",
        sol.time
    );
    for (k, v) in sol.node_v.iter().enumerate() {
        let expected = if k < 10 { 1.0 } else { -1.0 };
        assert!(
            (v[0] - expected).abs() < 1e-4,
            "v[{k}] = {}, expected {expected}",
            v[0]
        );
    }
    assert!(
        sol.kkt_residual <= 1e-6 && sol.max_defect <= 1e-9,
        "KKT {} defect {}",
        sol.kkt_residual,
        sol.max_defect
    );
}

/// Triple integrator: rest to rest (θ, θ̇, u all at rest) over d with
/// |u̇| ≤ J takes T* = (32 d / J)^{1/3}.
#[test]
fn triple_integrator_time_matches_the_closed_form() {
    let (d, jerk) = (1.0, 2.5);
    let m = PointMass::default();
    let problem = spec([Some(0.0); 3], [Some(d), Some(0.0), Some(0.0)], jerk, 20);
    let sol = solve_nominal(&m, problem, None, &SqpSettings::default(), 4, |_| {}).unwrap();
    assert_eq!(sol.status, SqpStatus::Solved, "{}", sol.message);
    let t_star = (32.0 * d / jerk).cbrt();
    assert!(
        (sol.time - t_star).abs() < 1e-3,
        "T = {}, expected {t_star}",
        sol.time
    );
    assert!(sol.max_defect <= 1e-9);
}

/// An impossible time bound gives the infeasible status, not a panic.
#[test]
fn an_infeasible_problem_reports_infeasible() {
    let m = PointMass::default();
    let mut problem = spec([Some(0.0); 3], [Some(1.0), Some(0.0), Some(0.0)], 1.0, 10);
    (problem.time, problem.initial_time) = ((0.1, 0.5), 0.5);
    let sol = solve_nominal(&m, problem, None, &SqpSettings::default(), 1, |_| {}).unwrap();
    assert_eq!(sol.status, SqpStatus::Infeasible, "{}", sol.message);
}
