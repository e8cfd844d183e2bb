//! Theorem 1 by Monte Carlo on the case study's robust solution (the
//! zero-order scheme on the built-in scenario's `[robust]` table): the
//! tube's feedback law on the nonlinear plant keeps every trajectory inside
//! the tube and every path constraint satisfied for w(t) ∈ W — uniform in W
//! and piecewise constant at several switching rates, on the boundary of W,
//! and two greedy adversaries: one pushes the state outwards through the
//! tube's boundary as fast as W allows, one pushes the most active strain
//! piece up ([`vitrum::closed_loop`]).

mod common;

use vitrum::scenario::Scenario;
use vitrum::tube::zero_order::{ZeroOrderStatus, solve_zero_order};
use vitrum_models::YoubotGlass;

#[test]
fn the_robust_tube_contains_every_simulated_trajectory_and_keeps_every_constraint() {
    let mut model = YoubotGlass::default();
    let scenario =
        Scenario::from_toml_str(vitrum_models::YOUBOT_GLASS_SCENARIO, "youbot_glass.toml").unwrap();
    let (spec, settings) = scenario.resolve_robust(&mut model).unwrap();
    let result = solve_zero_order(&model, &spec, &settings, |it| eprintln!("{it:?}"));
    assert_eq!(result.status, ZeroOrderStatus::Solved, "{}", result.message);
    let tube = result.tube.unwrap();
    let worst = common::tube_law_campaign(&model, &spec, &tube, &result.law, &settings, 210, 11);
    eprintln!("over 210 runs: {worst:?}");
    assert_eq!(worst.failed_runs, 0, "{worst:?}");
    assert_eq!(worst.tube_escapes, 0, "runs left the tube: {worst:?}");
    assert_eq!(
        worst.violating_runs, 0,
        "runs violated a path constraint: {worst:?}"
    );
    // The tube is not trivially large: the adversaries reach a sizeable
    // part of it.
    assert!(
        worst.max_excursion > Some(0.05),
        "the tube is far larger than any trajectory: {worst:?}"
    );
}
