//! Soft path rows and target (`MultipleShooting::soften`): where the hard
//! rows can hold, the hard optimum is the soft one (the penalty is exact);
//! where they cannot, the soft plan still arrives, and its slacks are the
//! excess that an independent simulation of the plan measures.

mod common;

use vitrum::Model;
use vitrum::nlp::Nlp;
use vitrum::ocp::{Guess, MultipleShooting, OcpSpec, PathConstraints, resimulate, solve_nominal};
use vitrum::scenario::Scenario;
use vitrum::sqp::{self, SqpResult, SqpSettings, SqpStatus};
use vitrum_models::{DoubleIntegrator, YoubotGlass};

/// The penalty of these tests (the nominal MPC's default).
const PENALTY: f64 = vitrum::closed_loop::SOFT_PENALTY;

/// Solves `spec` with soft rows, from `guess` if given.
fn solve_soft<'m, M: Model>(
    model: &'m M,
    spec: OcpSpec,
    guess: Option<Guess>,
) -> (MultipleShooting<'m, M>, SqpResult) {
    let mut nlp = MultipleShooting::new(model, spec).soften(PENALTY);
    if let Some(guess) = guess {
        nlp.warm_start(guess);
    }
    let result = sqp::solve(&mut nlp, &SqpSettings::default(), |_| {});
    assert!(result.constraint_violation <= 1e-9, "{}", result.message);
    (nlp, result)
}

/// The double integrator ẍ = a, |a| ≤ 1, from x = 0 moving at ẋ = 2 to
/// x = 1 at rest, with x ≤ 1.9 after every RK4 step. Every plan has
/// ẋ(t) ≥ 2 − t, so x(t) ≥ 2t − t²/2, which peaks at 2: the bound cannot
/// hold, and the hard problem has no solution. The soft one arrives, its
/// largest path slack is the largest excess (x − 1.9)/11.9 (11.9 the
/// bound's width) of its plan simulated again from x(0), and that excess
/// is at least the one of full braking at the same instants.
#[test]
fn a_bound_that_cannot_hold_is_exceeded_as_the_slacks_say() {
    let mut m = DoubleIntegrator::default();
    let scenario = Scenario::load(common::workspace_file("models/double_integrator.toml")).unwrap();
    let mut spec = scenario.resolve(&mut m).unwrap();
    spec.initial[1] = Some(2.0);
    spec.theta = vec![(-10.0, 1.9)];
    spec.intervals = 8;
    spec.path_constraints = PathConstraints::Steps;
    spec.initial_time = 5.0;

    let hard = solve_nominal(&m, spec.clone(), None, &SqpSettings::default(), 1, |_| {}).unwrap();
    assert_ne!(hard.status, SqpStatus::Solved, "x ≤ 1.9 cannot hold");

    let (nlp, result) = solve_soft(&m, spec, None);
    assert_eq!(result.status, SqpStatus::Solved, "{}", result.message);
    let (excess, miss) = nlp.largest_slacks(&result.x);
    assert!(miss < 1e-9, "the target missed by {miss}");
    let (_, v, time) = nlp.unpack(&result.x);
    let plan = resimulate(&m, &nlp.rk4(), &[0.0, 2.0], &v, time);
    let end = plan.s.last().unwrap();
    assert!(
        (end[0] - 1.0).abs() < 1e-9 && end[1].abs() < 1e-9,
        "ends at {end:?}"
    );
    let simulated = plan
        .s
        .iter()
        .map(|s| (s[0] - 1.9) / 11.9)
        .fold(0.0, f64::max);
    assert!(
        (excess - simulated).abs() < 1e-9,
        "slack {excess} against the simulated excess {simulated}"
    );
    let braking = (plan.t.iter())
        .map(|&t| (2.0 * t - t * t / 2.0 - 1.9) / 11.9)
        .fold(0.0, f64::max);
    assert!(
        excess >= braking - 1e-12,
        "excess {excess} below physics {braking}"
    );
}

/// The case study, whose hard rows hold: started at the hard optimum, the
/// soft problem stays there (its penalty is above every multiplier, so the
/// hard optimum is a KKT point of the soft problem), with no slack.
#[test]
fn the_hard_optimum_is_the_soft_one_where_the_rows_hold() {
    let mut m = YoubotGlass::default();
    let scenario =
        Scenario::from_toml_str(vitrum_models::YOUBOT_GLASS_SCENARIO, "youbot_glass.toml").unwrap();
    let spec = scenario.resolve(&mut m).unwrap();
    let hard = solve_nominal(&m, spec.clone(), None, &SqpSettings::default(), 1, |_| {}).unwrap();
    assert_eq!(hard.status, SqpStatus::Solved);
    let guess = Guess::new(
        &spec,
        YoubotGlass::NS,
        YoubotGlass::NQ,
        hard.node_s.clone(),
        hard.node_v.clone(),
        hard.time,
    )
    .unwrap();
    let (nlp, result) = solve_soft(&m, spec, Some(guess));
    assert_eq!(result.status, SqpStatus::Solved, "{}", result.message);
    let (_, _, time) = nlp.unpack(&result.x);
    assert!(
        (time - hard.time).abs() < 1e-9,
        "soft T {time} against hard {}",
        hard.time
    );
    let (excess, miss) = nlp.largest_slacks(&result.x);
    assert!(excess < 1e-9 && miss < 1e-9, "slacks {excess}, {miss}");
}

/// The soft problem's variables: s₀ fixed, the interior nodes free (their
/// bounds are rows), s_N within its bounds but not fixed (the target is
/// soft), the slacks after T, nonnegative, each costing ρ.
#[test]
fn soft_variables_and_their_bounds() {
    let mut m = DoubleIntegrator::default();
    let scenario = Scenario::load(common::workspace_file("models/double_integrator.toml")).unwrap();
    let spec = scenario.resolve(&mut m).unwrap();
    let (n, bounds) = (spec.intervals, spec.state_bounds());
    let mut soft = MultipleShooting::new(&m, spec.clone()).soften(PENALTY);
    let (mut lb, mut ub) = (vec![0.0; soft.n_vars()], vec![0.0; soft.n_vars()]);
    soft.bounds(&mut lb, &mut ub);
    let node = |k: usize| soft.s(k)..soft.s(k) + 2;
    for (i, value) in node(0).zip(&spec.initial) {
        assert_eq!((lb[i], ub[i]), (value.unwrap(), value.unwrap()));
    }
    for k in 1..n {
        assert!(node(k).all(|i| lb[i] == f64::NEG_INFINITY && ub[i] == f64::INFINITY));
    }
    for (i, &(lo, hi)) in node(n).zip(&bounds) {
        assert_eq!((lb[i], ub[i]), (lo, hi));
    }
    let slacks = soft.t() + 1..soft.n_vars();
    assert!(!slacks.is_empty());
    assert!((slacks.clone()).all(|i| lb[i] == 0.0 && ub[i] == f64::INFINITY));
    let mut x = vec![0.0; soft.n_vars()];
    soft.initial_guess(&mut x);
    x[slacks.start] = 0.25;
    let mut grad = vec![0.0; soft.n_vars()];
    let phi = soft.objective(&x, &mut grad);
    assert_eq!(phi, x[soft.t()] + PENALTY * 0.25);
    assert!(slacks.clone().all(|i| grad[i] == PENALTY));
}
