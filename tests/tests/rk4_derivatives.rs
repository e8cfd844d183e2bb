//! RK4 forward sensitivities and the second-order adjoint Hessian of a
//! youBot shooting interval against central finite differences.

mod common;

use common::{assert_columns_match, assert_matches_finite_differences, relative_step, rng, state};
use rand::RngExt;
use vitrum::Model;
use vitrum::rk4::{Rk4, Rk4Work, Trace, n_params};
use vitrum_models::YoubotGlass;

type M = YoubotGlass;
const NS: usize = M::NS;

/// End state of an interval as a function of p = (x₀, v, T).
fn end(m: &M, rk4: &Rk4, p: &[f64], sens: Option<&mut [f64]>, work: &mut Rk4Work) -> Vec<f64> {
    let mut x = vec![0.0; NS];
    rk4.interval(
        m,
        &p[..NS],
        &p[NS..NS + 3],
        p[NS + 3],
        &mut x,
        sens,
        work,
        |_, _, _| {},
    );
    x
}

/// The trace of an interval from p, recorded for the second-order adjoint.
fn recorded_trace(m: &M, rk4: &Rk4, p: &[f64], work: &mut Rk4Work) -> Trace {
    work.record = true;
    let mut s = vec![0.0; NS * n_params(m)];
    end(m, rk4, p, Some(&mut s), work);
    work.record = false;
    let mut trace = Trace::default();
    work.swap_trace(&mut trace);
    trace
}

/// A random p: a state within the bounds, |v| ≤ 20, T in [0.3, 1].
fn random_p(r: &mut rand_chacha::ChaCha8Rng) -> Vec<f64> {
    let mut p = state(r).to_vec();
    p.extend([0, 1, 2].map(|_| r.random_range(-20.0..20.0)));
    p.push(r.random_range(0.3..1.0));
    p
}

#[test]
fn sensitivities_match_finite_differences() {
    let m = M::default();
    let rk4 = Rk4 { steps: 10, h: 0.01 };
    let np = n_params(&m);
    let mut work = Rk4Work::new(&m);
    let mut r = rng(50);
    for _ in 0..20 {
        let p = random_p(&mut r);
        let mut s = vec![0.0; NS * np];
        end(&m, &rk4, &p, Some(&mut s), &mut work);
        assert_columns_match(
            "S",
            &s,
            np,
            np,
            |p| end(&m, &rk4, p, None, &mut work),
            &p,
            |j| relative_step(&p, j, 1e-6),
            1e-6,
        );
    }
}

#[test]
fn lagrangian_hessian_matches_finite_differences_of_the_adjoint_gradient() {
    let m = M::default();
    let rk4 = Rk4 { steps: 10, h: 0.01 };
    let np = n_params(&m);
    let mut work = Rk4Work::new(&m);
    let mut r = rng(51);
    for _ in 0..10 {
        let p = random_p(&mut r);
        let lambda: Vec<f64> = (0..NS).map(|_| r.random_range(-1.0..1.0)).collect();
        // ∇_p (λᵀ x_end) = Sᵀ λ.
        let grad = |p: &[f64], work: &mut Rk4Work| {
            let mut s = vec![0.0; NS * np];
            end(&m, &rk4, p, Some(&mut s), work);
            (0..np)
                .map(|j| (0..NS).map(|i| lambda[i] * s[i * np + j]).sum::<f64>())
                .collect::<Vec<f64>>()
        };
        let trace = recorded_trace(&m, &rk4, &p, &mut work);
        let mut hess = vec![0.0; np * np];
        rk4.lagrangian_hessian(&m, p[NS + 3], &lambda, &trace, |_, _| None, &mut hess);
        assert_matches_finite_differences(&hess, &p, |p| grad(p, &mut work));
    }
}

/// With path terms `Σⱼ μᵀc(x_j)` at the inner steps (the `steps` path
/// constraints): the second-order adjoint against central differences of
/// `∇_p ψ = Sᵀλ + Σⱼ S_jᵀ ∂c(x_j)ᵀμ`, c the model's strain pieces.
#[test]
fn lagrangian_hessian_with_path_terms_matches_finite_differences() {
    let m = M::default();
    let rk4 = Rk4 { steps: 4, h: 0.025 };
    let np = n_params(&m);
    let nc = m.piece_names().len();
    let nz = NS + M::NW;
    let mut work = Rk4Work::new(&m);
    let mut r = rng(52);
    let w0 = [0.0; M::NW];
    for _ in 0..5 {
        let p = random_p(&mut r);
        let lambda: Vec<f64> = (0..NS).map(|_| r.random_range(-1.0..1.0)).collect();
        let mu: Vec<f64> = (0..nc).map(|_| r.random_range(0.0..1e-4)).collect();
        // ∂c/∂x weighted by μ: μᵀ ∂c(x) (NS).
        let weighted_gradient = |x: &[f64]| {
            let mut jc = vec![0.0; nc * NS];
            m.constraint_jac(x, &w0, &mut jc);
            (0..NS)
                .map(|i| (0..nc).map(|k| mu[k] * jc[k * NS + i]).sum::<f64>())
                .collect::<Vec<f64>>()
        };
        let grad = |p: &[f64], work: &mut Rk4Work| {
            let mut g = vec![0.0; np];
            let mut s_end = vec![0.0; NS * np];
            let mut x = vec![0.0; NS];
            rk4.interval(
                &m,
                &p[..NS],
                &p[NS..NS + 3],
                p[NS + 3],
                &mut x,
                Some(&mut s_end),
                work,
                |j, xj, sj| {
                    if j < rk4.steps {
                        let (gc, sj) = (weighted_gradient(xj), sj.expect("sensitivities"));
                        for col in 0..np {
                            g[col] += (0..NS).map(|i| gc[i] * sj[i * np + col]).sum::<f64>();
                        }
                    }
                },
            );
            for col in 0..np {
                g[col] += (0..NS)
                    .map(|i| lambda[i] * s_end[i * np + col])
                    .sum::<f64>();
            }
            g
        };
        let trace = recorded_trace(&m, &rk4, &p, &mut work);
        let mut hess = vec![0.0; np * np];
        let path = |_: usize, x: &[f64]| {
            let mut hc = vec![0.0; nc * nz * nz];
            m.constraint_hessians(x, &w0, &mut hc);
            let h: Vec<f64> = (0..NS * NS)
                .map(|e| {
                    let (i, j) = (e / NS, e % NS);
                    (0..nc).map(|k| mu[k] * hc[k * nz * nz + i * nz + j]).sum()
                })
                .collect();
            Some((weighted_gradient(x), h))
        };
        rk4.lagrangian_hessian(&m, p[NS + 3], &lambda, &trace, path, &mut hess);
        assert_matches_finite_differences(&hess, &p, |p| grad(p, &mut work));
    }
}
