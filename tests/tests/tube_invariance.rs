//! Theorem 1 by Monte Carlo on the robust solution of every built-in model
//! whose scenario has a `[robust]` table (the zero-order scheme on it): the
//! tube's feedback law on the nonlinear plant keeps every trajectory inside
//! the tube and every path constraint satisfied for w(t) ∈ W — uniform in W
//! and piecewise constant at several switching rates, on the boundary of W,
//! and two greedy adversaries: one pushes the state outwards through the
//! tube's boundary as fast as W allows, one pushes the most active
//! constraint piece up ([`vitrum::closed_loop`]). Without noise the law
//! follows the tube's centre (that of the same law's tube left to run, not
//! moved back onto the plan at the interval starts).

mod common;

use vitrum::Model;
use vitrum::closed_loop::{Noise, TubeLaw};
use vitrum::scenario::Scenario;
use vitrum::tube::propagate::propagate;
use vitrum::tube::zero_order::{ZeroOrderStatus, solve_zero_order};
use vitrum_models::{BuiltIn, MODELS, WithModel, with_model};

#[test]
fn the_robust_tube_contains_every_simulated_trajectory_and_keeps_every_constraint() {
    let mut checked = Vec::new();
    for source in MODELS {
        let scenario = Scenario::from_toml_str(source.scenario, source.scenario_file).unwrap();
        if scenario.robust.is_some() {
            with_model(source.name, TubeKeeps { scenario, source }).unwrap();
            checked.push(source.name);
        }
    }
    assert!(checked.contains(&"youbot-glass"), "{checked:?}");
}

/// The check on one model: 210 runs of its tube's law.
struct TubeKeeps {
    scenario: Scenario,
    source: &'static BuiltIn,
}

impl WithModel for TubeKeeps {
    type Output = ();
    fn run<M: Model + Clone + 'static>(self, model: M) {
        let name = self.source.name;
        let mut model = model;
        let (spec, settings) = self.scenario.resolve_robust(&mut model).unwrap();
        let result = solve_zero_order(&model, &spec, &settings, None, |it| {
            eprintln!("{name}: {it:?}")
        })
        .unwrap();
        assert_eq!(
            result.status,
            ZeroOrderStatus::Solved,
            "{name}: {}",
            result.message
        );
        let tube = result.tube.unwrap();

        // Without noise the plant (adaptive Dormand–Prince) follows the centre
        // (RK4 with the tube's substeps) at every sample, nodes included —
        // checked on the same law's tube without the moves back onto the
        // plan, since at a move the plant is where the unmoved centre is.
        let unmoved = settings.propagation(&spec, result.nominal.time, None, None);
        let s0 = &result.nominal.node_s[0];
        let free = propagate(&model, &unmoved, s0, &settings.initial_shape, &result.law).unwrap();
        let mut plant = common::plant_of(&model, &spec, &settings, free.t[1] - free.t[0]);
        plant.record = true;
        let mut law = TubeLaw::new(&free, &result.law, spec.steps_per_interval).unwrap();
        let quiet = plant.run(&mut law, Noise::Zero, &mut common::rng(0));
        let mut gap: f64 = 0.0;
        let mut samples = 0;
        for (t, s) in &quiet.trajectory {
            if let Some(j) = free.t.iter().position(|tj| (tj - t).abs() <= 1e-12) {
                samples += 1;
                gap = (s.iter().zip(&free.q[j])).fold(gap, |g, (a, b)| g.max((a - b).abs()));
            }
        }
        eprintln!("{name}: noise-free: largest |x − q| at {samples} samples = {gap:.2e}");
        assert_eq!(samples, free.t.len(), "every sample is a check point");
        assert!(
            gap <= 1e-6,
            "{name}: the noise-free run leaves the centre by {gap:.2e}"
        );
        let moved =
            (tube.moves.iter().flat_map(|m| &m.offset)).fold(0.0_f64, |m, d| m.max(d.abs()));
        eprintln!("{name}: the centre's largest move onto the plan: {moved:.2e}");
        let worst =
            common::tube_law_campaign(&model, &spec, &tube, &result.law, &settings, 210, 11);
        eprintln!("{name}: over 210 runs: {worst:?}");
        assert_eq!(worst.failed_runs, 0, "{name}: {worst:?}");
        assert_eq!(
            worst.tube_escapes, 0,
            "{name}: runs left the tube: {worst:?}"
        );
        assert_eq!(
            worst.violating_runs, 0,
            "{name}: runs violated a path constraint: {worst:?}"
        );
        // The tube is not trivially large: the adversaries reach a sizeable
        // part of it.
        assert!(
            worst.max_excursion > Some(0.05),
            "{name}: the tube is far larger than any trajectory: {worst:?}"
        );
    }
}
