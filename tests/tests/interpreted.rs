//! A spec solved without compiling it (`vitrum::Interpreted`): the same
//! optimum as its compiled twin, to the bit, from the same scenario — the
//! case study and the double integrator — and the scenario's parameters
//! reach it.
//! (Function by function, every built-in model is compared in
//! `built_in_models.rs`.)

mod common;

use common::workspace_file;
use vitrum::ocp::{NominalSolution, solve_nominal};
use vitrum::scenario::Scenario;
use vitrum::sqp::{SqpSettings, SqpStatus};
use vitrum::{Interpreted, Model, Parameters};
use vitrum_models::{DoubleIntegrator, YoubotGlass};

/// The nominal optimum of the scenario file `scenario` on `model`.
fn nominal<M: Model>(mut model: M, scenario: &str) -> NominalSolution {
    let scenario = Scenario::load(workspace_file(scenario)).unwrap();
    let spec = scenario.resolve(&mut model).unwrap();
    solve_nominal(&model, spec, None, &SqpSettings::default(), 10, |_| {}).unwrap()
}

fn interpreted(spec: &str) -> Interpreted {
    Interpreted::from_file(&workspace_file(spec)).unwrap_or_else(|e| panic!("{e}"))
}

/// Bitwise equality of two solutions' T, iterates, multipliers and
/// between-node report.
fn assert_same(a: &NominalSolution, b: &NominalSolution) {
    assert_eq!(a.status, SqpStatus::Solved);
    assert_eq!(a.status, b.status);
    assert_eq!(
        a.time.to_bits(),
        b.time.to_bits(),
        "T {} vs {}",
        a.time,
        b.time
    );
    assert_eq!(a.iterations, b.iterations);
    assert_eq!(a.node_s, b.node_s);
    assert_eq!(a.node_v, b.node_v);
    assert_eq!(a.kkt_residual.to_bits(), b.kkt_residual.to_bits());
    assert_eq!(a.multipliers, b.multipliers);
    let peaks = |s: &NominalSolution| -> Vec<f64> {
        s.between_nodes.measures.iter().map(|e| e.max).collect()
    };
    assert_eq!(peaks(a), peaks(b));
}

#[test]
fn the_case_study_interpreted_reaches_the_compiled_optimum_to_the_bit() {
    let m = interpreted("models/youbot_glass.vitrum");
    assert_eq!((m.name(), m.ns(), m.nq(), m.nw()), ("YoubotGlass", 9, 3, 3));
    let scenario = "models/youbot_glass.toml";
    let compiled = nominal(YoubotGlass::default(), scenario);
    assert_same(&compiled, &nominal(m, scenario));
    assert!(
        compiled.time > 0.79 && compiled.time < 0.81,
        "T = {}",
        compiled.time
    );
}

#[test]
fn explicit_dynamics_interpreted_reach_the_analytic_optimum() {
    // The minimum-time double integrator over 1 with |ẍ| ≤ 1: T* = 2.
    let scenario = "models/double_integrator.toml";
    let compiled = nominal(DoubleIntegrator::default(), scenario);
    let read = nominal(interpreted("models/double_integrator.vitrum"), scenario);
    assert_same(&compiled, &read);
    assert!((read.time - 2.0).abs() < 1e-6, "T = {}", read.time);
}

#[test]
fn a_scenario_sets_the_interpreted_model_s_parameters() {
    let mut m = interpreted("models/youbot_glass.vitrum");
    let mut c = YoubotGlass::default();
    let text = std::fs::read_to_string(workspace_file("models/youbot_glass.toml")).unwrap();
    let text = text.replacen("[parameters]\n", "[parameters]\nm3 = 0.7\n", 1);
    let scenario = Scenario::from_toml_str(&text, "changed.toml").unwrap();
    scenario.resolve(&mut m).unwrap();
    scenario.resolve(&mut c).unwrap();
    assert_eq!(m.params().by_name("m3"), Some(0.7));
    let (s, w) = (
        [0.3, -0.2, 0.9, 0.4, -1.0, 2.0, 1.0, -3.0, 0.5],
        [0.1, 0.0, -0.2],
    );
    let (mut a, mut b) = ([0.0; 9], [0.0; 9]);
    m.dynamics(&s, &w, &mut a);
    c.dynamics(&s, &w, &mut b);
    assert_eq!(a, b);
    let mut d = [0.0; 9];
    YoubotGlass::default().dynamics(&s, &w, &mut d);
    assert_ne!(a, d, "the parameter changes the dynamics");
}
