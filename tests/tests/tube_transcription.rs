//! The robust OCP's multiple shooting (`TubeShooting`) at the NLP level:
//! its constraint Jacobian against central differences of the constraints,
//! and the assembled element Hessians of the Lagrangian against central
//! differences of `Jᵀz` — for a small instance of the youBot case study
//! (2 intervals of 2 RK4 steps) at a perturbed tube.

mod common;

use common::{assert_columns_match, rng};
use rand::RngExt;
use vitrum::Model;
use vitrum::nlp::Nlp;
use vitrum::scenario::Scenario;
use vitrum::tube::bounder::Bounder;
use vitrum::tube::propagate::{IntervalFeedback, Propagation, propagate};
use vitrum::tube::transcription::{RobustSpec, TubeShooting};
use vitrum_models::YoubotGlass;

/// A difference step that shrinks with small variables (the tube's smallest
/// shape entries sit under square roots).
fn step(x: &[f64], j: usize) -> f64 {
    1e-5 * x[j].abs().max(1e-2)
}

#[test]
fn jacobian_and_lagrangian_hessian_match_differences() {
    let mut m = YoubotGlass::default();
    let scenario =
        Scenario::from_toml_str(vitrum_models::YOUBOT_GLASS_SCENARIO, "youbot_glass.toml").unwrap();
    let mut nominal = scenario.resolve(&mut m).unwrap();
    nominal.intervals = 2;
    nominal.steps_per_interval = 2;
    let n = YoubotGlass::NS;
    let spec = RobustSpec {
        nominal: nominal.clone(),
        disturbance: common::diag(&[0.25; 3]),
        terminal: common::diag(&[0.04, 0.04, 0.04, 0.5, 0.5, 0.5, 1.0, 1.0, 1.0]),
        epsilon: 1e-2,
        gain_bound: 100.0,
        lambda: (1e-3, 1e3),
        kappa: (1e-3, 1e3),
        margin: 0.01,
    };
    let s0: Vec<f64> = nominal.initial.iter().map(|v| v.unwrap()).collect();
    let mut r = rng(21);
    let law: Vec<IntervalFeedback> = (0..2)
        .map(|_| IntervalFeedback {
            v_ref: (0..3).map(|_| r.random_range(-0.2..0.2)).collect(),
            gain: (0..3 * n).map(|_| r.random_range(-0.1..0.1)).collect(),
        })
        .collect();
    let settings = Propagation {
        bounder: Bounder::interval(0),
        disturbance: spec.disturbance.clone(),
        interval_time: 0.004,
        steps_per_interval: 2,
        substeps: 1,
        inflation: 0.1,
        trace_weights: vec![1.0; n],
        lambda: (1e-3, 1e3),
        kappa: (1e-3, 1e3),
        rates: None,
        anchors: None,
    };
    let q0 = common::diag(&[1e-2; 9]);
    let tube = propagate(&m, &settings, &s0, &q0, &law).unwrap();
    let scale = vec![1.0 / 45e3; m.piece_names().len()];
    let mut nlp = TubeShooting::new(&m, spec, &scale);
    nlp.set_omega(&tube, &law);
    nlp.warm_start(&tube, &law, 0.008);
    let nv = nlp.n_vars();
    let mut x = vec![0.0; nv];
    nlp.initial_guess(&mut x);
    // Off the guess's structure: the nodes no longer match the intervals' ends.
    for v in x.iter_mut() {
        *v += 1e-3 * r.random_range(-1.0..1.0) * v.abs().max(1e-2);
    }
    let rows = nlp.n_eq() + nlp.n_ineq();
    let structure = nlp.jacobian_structure();
    let mut values = vec![0.0; rows];
    let mut entries = vec![0.0; structure.len()];
    nlp.constraints(&x, &mut values, Some(&mut entries));
    let mut dense = vec![0.0; rows * nv];
    for (&(i, j), v) in structure.iter().zip(&entries) {
        dense[i * nv + j] += v;
    }
    let mut f = |x: &[f64]| {
        let mut c = vec![0.0; rows];
        nlp.constraints(x, &mut c, None);
        c
    };
    assert_columns_match("∂c/∂x", &dense, nv, nv, &mut f, &x, |j| step(&x, j), 1e-6);
    // Lagrangian Hessian: Σ over elements, against differences of Jᵀz.
    let z: Vec<f64> = (0..rows).map(|_| r.random_range(-1.0..1.0)).collect();
    let elements = nlp.elements();
    let mut blocks = vec![Vec::new(); elements.len()];
    assert!(nlp.lagrangian_hessians(&x, &z, &mut blocks));
    let mut h = vec![0.0; nv * nv];
    for (e, b) in elements.iter().zip(&blocks) {
        let w = e.vars.len();
        for (a, &va) in e.vars.iter().enumerate() {
            for (c, &vc) in e.vars.iter().enumerate() {
                h[va * nv + vc] += b[a * w + c];
            }
        }
    }
    let mut grad = |x: &[f64]| {
        let mut c = vec![0.0; rows];
        let mut j = vec![0.0; structure.len()];
        nlp.constraints(x, &mut c, Some(&mut j));
        let mut g = vec![0.0; nv];
        for (&(i, col), v) in structure.iter().zip(&j) {
            g[col] += z[i] * v;
        }
        g
    };
    assert_columns_match(
        "∇²L",
        &h,
        nv,
        nv,
        &mut grad,
        &x,
        |j| 3.0 * step(&x, j),
        1e-5,
    );
}
