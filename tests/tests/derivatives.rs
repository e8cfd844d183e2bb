//! Every generated derivative of the youBot model against central finite
//! differences of the generated function it differentiates.

mod common;

use common::{central_difference, disturbance, rng, state};
use vitrum::Model;
use vitrum_models::YoubotGlass;

type M = YoubotGlass;
const NS: usize = M::NS;
const NW: usize = M::NW;
const NZ: usize = NS + NW;
const STATES: usize = 100;
/// Relative tolerance of the derivative tests.
const TOL: f64 = 1e-6;
/// Step of the central differences (error ~ h² f''' ≈ 1e-10 relative here).
const H: f64 = 1e-5;

/// Evaluates `f(model, s, w, out)` at z = (s, w) into a fresh vector of `n`.
fn at(f: fn(&M, &[f64], &[f64], &mut [f64]), n: usize) -> impl Fn(&[f64]) -> Vec<f64> {
    move |z: &[f64]| {
        let mut out = vec![0.0; n];
        f(&M::default(), &z[..NS], &z[NS..], &mut out);
        out
    }
}

/// Asserts `analytic[i·cols + j] ≈ ∂value_i/∂z_j` for `j` in `columns`
/// (`scale_i` sets the magnitude that "relative" refers to).
fn check_jacobian(
    name: &str,
    value: &dyn Fn(&[f64]) -> Vec<f64>,
    analytic: &[f64],
    columns: std::ops::Range<usize>,
    z: &[f64],
) {
    let cols = columns.len();
    let first = columns.start;
    for j in columns {
        let fd = central_difference(value, z, j, H);
        for (i, d) in fd.iter().enumerate() {
            let a = analytic[i * cols + (j - first)];
            let row_scale = (0..cols)
                .map(|k| analytic[i * cols + k].abs())
                .fold(1.0, f64::max);
            assert!(
                (a - d).abs() <= TOL * row_scale,
                "{name}[{i}][{j}] = {a:e}, finite difference {d:e} (row scale {row_scale:e}) at z = {z:?}"
            );
        }
    }
}

fn z(seed: u64) -> Vec<Vec<f64>> {
    let mut r = rng(seed);
    (0..STATES)
        .map(|_| [state(&mut r).as_slice(), disturbance(&mut r).as_slice()].concat())
        .collect()
}

#[test]
fn jacobians_of_f_match_finite_differences() {
    let f = at(M::dynamics, NS);
    for z in z(10) {
        let js = at(M::jac_s, NS * NS)(&z);
        let jw = at(M::jac_w, NS * NW)(&z);
        check_jacobian("∂f/∂s", &f, &js, 0..NS, &z);
        check_jacobian("∂f/∂w", &f, &jw, NS..NZ, &z);
    }
}

#[test]
fn hessians_of_f_match_finite_differences_of_its_jacobians() {
    let rows = M::HESSIAN_ROWS;
    assert_eq!(rows, &[3, 4, 5], "only the acceleration rows are nonlinear");
    for z in z(11) {
        let hess = at(M::hessians, rows.len() * NZ * NZ)(&z);
        // ∇_z (∂fᵢ/∂z) from the generated ∂f/∂s and ∂f/∂w.
        let grad = |row: usize| {
            move |z: &[f64]| {
                let js = at(M::jac_s, NS * NS)(z);
                let jw = at(M::jac_w, NS * NW)(z);
                [&js[row * NS..(row + 1) * NS], &jw[row * NW..(row + 1) * NW]].concat()
            }
        };
        for (k, &row) in rows.iter().enumerate() {
            let block = &hess[k * NZ * NZ..(k + 1) * NZ * NZ];
            assert_symmetric(block, NZ);
            check_jacobian(&format!("∇²f{row}"), &grad(row), block, 0..NZ, &z);
        }
    }
}

#[test]
fn constraint_derivatives_match_finite_differences() {
    let np = M::CONSTRAINTS.len();
    let c = at(M::constraints, np);
    for z in z(12) {
        let jac = at(M::constraint_jac, np * NS)(&z);
        check_jacobian("∂c/∂s", &c, &jac, 0..NS, &z);
        let hess = at(M::constraint_hessians, np * NZ * NZ)(&z);
        for k in 0..np {
            let block = &hess[k * NZ * NZ..(k + 1) * NZ * NZ];
            assert_symmetric(block, NZ);
            // The s-columns against ∂c/∂s; w-columns against ∂²c/∂w∂z by
            // differencing c twice.
            let grad_s =
                |z: &[f64]| at(M::constraint_jac, np * NS)(z)[k * NS..(k + 1) * NS].to_vec();
            let s_rows: Vec<f64> = (0..NS)
                .flat_map(|i| block[i * NZ..i * NZ + NZ].to_vec())
                .collect();
            check_jacobian(
                &format!("∇²{}", M::CONSTRAINTS[k]),
                &grad_s,
                &s_rows,
                0..NZ,
                &z,
            );
            let ck = |z: &[f64]| vec![c(z)[k]];
            for i in NS..NZ {
                for j in 0..NZ {
                    let dci = |z: &[f64]| central_difference(ck, z, i, 1e-4);
                    let fd = central_difference(dci, &z, j, 1e-4)[0];
                    let a = block[i * NZ + j];
                    assert!(
                        (a - fd).abs() <= 1e-4 * a.abs().max(1.0),
                        "w-block {k} [{i}][{j}]: {a} vs {fd}"
                    );
                }
            }
        }
    }
}

fn assert_symmetric(block: &[f64], n: usize) {
    for i in 0..n {
        for j in 0..i {
            assert_eq!(
                block[i * n + j],
                block[j * n + i],
                "Hessian not symmetric at ({i}, {j})"
            );
        }
    }
}
