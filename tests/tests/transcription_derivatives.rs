//! The multiple-shooting NLP of the youBot with every path constraint after
//! every RK4 step, with hard and with soft rows: its rows, its constraint
//! Jacobian against central differences of the constraint values, and its
//! exact element Hessians, summed and one by one, against central
//! differences of the Lagrangian's gradient.

mod common;

use common::{
    assert_matches_finite_differences, central_difference, relative_step, rng, state,
    workspace_file,
};
use rand::RngExt;
use vitrum::Model;
use vitrum::nlp::Nlp;
use vitrum::ocp::{MultipleShooting, OcpSpec, PathConstraints};
use vitrum::scenario::Scenario;
use vitrum_models::YoubotGlass;

type M = YoubotGlass;

/// The case study on 2 intervals of 5 RK4 steps with `steps`, and θ̇ bounds
/// that are two-sided, one-sided and absent, so that every kind of bound row
/// (and a skipped infinite side) is exercised.
fn spec(m: &mut M) -> OcpSpec {
    let scenario = Scenario::load(workspace_file("models/youbot_glass.toml")).unwrap();
    let mut spec = scenario.resolve(m).unwrap();
    spec.intervals = 2;
    spec.steps_per_interval = 5;
    spec.path_constraints = PathConstraints::Steps;
    spec.theta_dot = vec![
        (-5.0, 5.0),
        (f64::NEG_INFINITY, 4.0),
        (f64::NEG_INFINITY, f64::INFINITY),
    ];
    spec
}

/// The NLP of `spec` with hard rows, and with soft ones.
fn both_nlps(m: &M, spec: OcpSpec) -> [MultipleShooting<'_, M>; 2] {
    [
        MultipleShooting::new(m, spec.clone()),
        MultipleShooting::new(m, spec).soften(10.0),
    ]
}

/// The NLPs whose Jacobians are checked: [`both_nlps`], and soft rows with
/// the path constraints at the nodes only and off (the rows these add, node
/// bounds and target, are linear: their Hessians are [`both_nlps`]').
fn checked_nlps(m: &M, spec: OcpSpec) -> Vec<MultipleShooting<'_, M>> {
    let soft_with = |path_constraints| {
        let spec = OcpSpec {
            path_constraints,
            ..spec.clone()
        };
        MultipleShooting::new(m, spec).soften(10.0)
    };
    let more = [PathConstraints::Nodes, PathConstraints::Off].map(soft_with);
    both_nlps(m, spec.clone()).into_iter().chain(more).collect()
}

/// A random point: node states within the bounds, |v| ≤ 20, T in
/// [0.08, 0.16], so that an RK4 step lasts 8–16 ms, as in the case study,
/// and slacks (if any) in [0, 0.1].
fn random_x(nlp: &MultipleShooting<M>, r: &mut rand_chacha::ChaCha8Rng) -> Vec<f64> {
    let mut x: Vec<f64> = (0..nlp.n_vars())
        .map(|_| r.random_range(0.0..0.1))
        .collect();
    for k in 0..=nlp.spec().intervals {
        x[nlp.s(k)..][..M::NS].copy_from_slice(&state(r));
        if k < nlp.spec().intervals {
            for i in 0..M::NQ {
                x[nlp.v(k) + i] = r.random_range(-20.0..20.0);
            }
        }
    }
    x[nlp.t()] = r.random_range(0.08..0.16);
    x
}

/// Random multipliers of `(g, h)`: in [−1, 1] on the equalities, [0, 1] on
/// the inequalities, none zero (so that every row's curvature counts).
fn random_multipliers(nlp: &MultipleShooting<M>, r: &mut rand_chacha::ChaCha8Rng) -> Vec<f64> {
    let n_eq = nlp.n_eq();
    (0..n_eq + nlp.n_ineq())
        .map(|i| {
            if i < n_eq {
                r.random_range(-1.0..1.0)
            } else {
                r.random_range(0.0..1.0)
            }
        })
        .collect()
}

/// A random point and multipliers, and the element Hessians of the
/// Lagrangian there.
fn hessians_at_random_point(
    nlp: &mut MultipleShooting<M>,
    r: &mut rand_chacha::ChaCha8Rng,
) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
    let x = random_x(nlp, r);
    let z = random_multipliers(nlp, r);
    let mut blocks = vec![Vec::new(); nlp.elements().len()];
    assert!(nlp.lagrangian_hessians(&x, &z, &mut blocks));
    (x, z, blocks)
}

/// The constraint values `(g, h)` at x.
fn values(nlp: &mut MultipleShooting<M>, x: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; nlp.n_eq() + nlp.n_ineq()];
    nlp.constraints(x, &mut c, None);
    c
}

/// The constraint Jacobian at x, dense (rows × variables, row-major).
fn dense_jacobian(nlp: &mut MultipleShooting<M>, x: &[f64]) -> Vec<f64> {
    let (m, n) = (nlp.n_eq() + nlp.n_ineq(), nlp.n_vars());
    let structure = nlp.jacobian_structure();
    let mut entries = vec![0.0; structure.len()];
    nlp.constraints(x, &mut vec![0.0; m], Some(&mut entries));
    let mut jac = vec![0.0; m * n];
    for (&(i, j), e) in structure.iter().zip(entries) {
        jac[i * n + j] += e;
    }
    jac
}

/// Rows: the pieces at the interior nodes (and the bounds there, when
/// soft), after each inner step the pieces and one row per finite side of
/// every θ, θ̇, u bound, and (when soft) two per given target component.
#[test]
fn every_finite_bound_and_piece_has_a_row_after_every_inner_step() {
    let mut m = M::default();
    let spec = spec(&mut m);
    let finite_sides = (spec.theta.iter().chain(&spec.theta_dot).chain(&spec.u))
        .flat_map(|&(lo, hi)| [lo, hi])
        .filter(|b| b.is_finite())
        .count();
    assert_eq!(finite_sides, 6 + 3 + 6);
    let nc = m.piece_names().len();
    let (n, steps) = (spec.intervals, spec.steps_per_interval);
    let [hard, soft] = both_nlps(&m, spec);
    let per_step = nc + finite_sides;
    assert_eq!(hard.n_ineq(), (n - 1) * nc + n * (steps - 1) * per_step);
    // Soft: the interior nodes' bounds are rows too, each interval has a slack
    // per kind of row, and each given target component two rows and a slack.
    let target = 2 * M::NS;
    assert_eq!(
        soft.n_ineq(),
        (n - 1) * per_step + n * (steps - 1) * per_step + target
    );
    assert_eq!(soft.n_vars(), hard.n_vars() + n * per_step + M::NS);
}

/// Each entry to 1e-6 of its row's largest (rounding in the model's
/// world-frame terms makes exact zeros differ by ~1e-6 of the row).
#[test]
fn jacobian_matches_central_differences_of_the_constraints() {
    let mut m = M::default();
    let spec = spec(&mut m);
    let mut r = rng(60);
    for mut nlp in checked_nlps(&m, spec) {
        let (rows, n) = (nlp.n_eq() + nlp.n_ineq(), nlp.n_vars());
        for _ in 0..3 {
            let x = random_x(&nlp, &mut r);
            let jac = dense_jacobian(&mut nlp, &x);
            for j in 0..n {
                let column =
                    central_difference(|x| values(&mut nlp, x), &x, j, relative_step(&x, j, 1e-6));
                for i in 0..rows {
                    let (a, fd) = (jac[i * n + j], column[i]);
                    let row_scale = jac[i * n..(i + 1) * n]
                        .iter()
                        .fold(1.0_f64, |m, a| m.max(a.abs()));
                    assert!(
                        (a - fd).abs() <= 1e-6 * row_scale,
                        "J[{i}][{j}] = {a}, finite difference {fd}"
                    );
                }
            }
        }
    }
}

/// `Σₑ` of the element Hessians of `L = T + zᵀ(g, h)` against central
/// differences of `∇L = e_T + Jᵀz`, with multipliers on every row (so that a
/// dropped path term, of the bounds' gradients or the pieces' Hessians,
/// shows).
#[test]
fn lagrangian_hessian_matches_central_differences_of_its_gradient() {
    let mut m = M::default();
    let spec = spec(&mut m);
    let mut r = rng(61);
    for mut nlp in both_nlps(&m, spec) {
        let (rows, n) = (nlp.n_eq() + nlp.n_ineq(), nlp.n_vars());
        let elements = nlp.elements();
        for _ in 0..3 {
            let (x, z, blocks) = hessians_at_random_point(&mut nlp, &mut r);
            let mut hess = vec![0.0; n * n];
            for (e, block) in elements.iter().zip(&blocks) {
                let w = e.vars.len();
                for (a, &va) in e.vars.iter().enumerate() {
                    for (b, &vb) in e.vars.iter().enumerate() {
                        hess[va * n + vb] += block[a * w + b];
                    }
                }
            }
            let t = nlp.t();
            let gradient = |x: &[f64]| {
                let jac = dense_jacobian(&mut nlp, x);
                let mut g: Vec<f64> = (0..n)
                    .map(|j| (0..rows).map(|i| z[i] * jac[i * n + j]).sum())
                    .collect();
                g[t] += 1.0;
                g
            };
            assert_matches_finite_differences(&hess, &x, gradient);
        }
    }
}

/// Each element's block alone against central differences of the gradient
/// of its own Lagrangian `Lₑ = Σ_{i∈e} zᵢ cᵢ` over its variables (the
/// objective T is linear): the SQP mirrors and convexifies the blocks one
/// by one, so a row's curvature in another element's block, which leaves
/// the sum over the elements unchanged, would change its steps.
#[test]
fn each_element_hessian_matches_central_differences_of_its_lagrangian() {
    let mut m = M::default();
    let spec = spec(&mut m);
    let mut r = rng(62);
    for mut nlp in both_nlps(&m, spec) {
        let n = nlp.n_vars();
        let elements = nlp.elements();
        for _ in 0..2 {
            let (x, z, blocks) = hessians_at_random_point(&mut nlp, &mut r);
            for (e, block) in elements.iter().zip(&blocks) {
                assert!(!e.objective, "the objective T has no curvature");
                let at = |y: &[f64]| {
                    let mut x = x.clone();
                    for (&v, &y) in e.vars.iter().zip(y) {
                        x[v] = y;
                    }
                    x
                };
                let gradient = |y: &[f64]| {
                    let jac = dense_jacobian(&mut nlp, &at(y));
                    (e.vars.iter())
                        .map(|&v| e.constraints.iter().map(|&i| z[i] * jac[i * n + v]).sum())
                        .collect()
                };
                let y: Vec<f64> = e.vars.iter().map(|&v| x[v]).collect();
                assert_matches_finite_differences(block, &y, gradient);
            }
        }
    }
}
