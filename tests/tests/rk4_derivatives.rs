//! RK4 forward sensitivities and the second-order adjoint Hessian of a
//! youBot shooting piece against central finite differences.

mod common;

use common::{rng, state};
use rand::RngExt;
use vitrum::Model;
use vitrum::rk4::{Rk4, Rk4Work, Trace, n_params};
use vitrum_models::YoubotGlass;

type M = YoubotGlass;
const NS: usize = M::NS;

/// End state of a piece as a function of p = (x₀, v, T).
fn end(m: &M, rk4: &Rk4, p: &[f64], sens: Option<&mut [f64]>, work: &mut Rk4Work) -> Vec<f64> {
    let mut x = vec![0.0; NS];
    rk4.piece(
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
    let np = n_params::<M>();
    let mut work = Rk4Work::new::<M>();
    let mut r = rng(50);
    for _ in 0..20 {
        let p = random_p(&mut r);
        let mut s = vec![0.0; NS * np];
        end(&m, &rk4, &p, Some(&mut s), &mut work);
        for j in 0..np {
            let h = 1e-6 * p[j].abs().max(1.0);
            let (mut pp, mut pm) = (p.clone(), p.clone());
            pp[j] += h;
            pm[j] -= h;
            let (xp, xm) = (
                end(&m, &rk4, &pp, None, &mut work),
                end(&m, &rk4, &pm, None, &mut work),
            );
            for i in 0..NS {
                let fd = (xp[i] - xm[i]) / (2.0 * h);
                let a = s[i * np + j];
                assert!(
                    (a - fd).abs() <= 1e-6 * a.abs().max(1.0),
                    "S[{i}][{j}] = {a}, finite difference {fd}"
                );
            }
        }
    }
}

#[test]
fn lagrangian_hessian_matches_finite_differences_of_the_adjoint_gradient() {
    let m = M::default();
    let rk4 = Rk4 { steps: 10, h: 0.01 };
    let np = n_params::<M>();
    let mut work = Rk4Work::new::<M>();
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
        work.record = true;
        let mut s = vec![0.0; NS * np];
        end(&m, &rk4, &p, Some(&mut s), &mut work);
        work.record = false;
        let mut trace = Trace::default();
        work.swap_trace(&mut trace);
        let mut hess = vec![0.0; np * np];
        rk4.lagrangian_hessian(&m, p[NS + 3], &lambda, &trace, |_, _| None, &mut hess);
        let scale = hess.iter().fold(1.0_f64, |a, b| a.max(b.abs()));
        for j in 0..np {
            let h = 1e-5 * p[j].abs().max(1.0);
            let (mut pp, mut pm) = (p.clone(), p.clone());
            pp[j] += h;
            pm[j] -= h;
            let (gp, gm) = (grad(&pp, &mut work), grad(&pm, &mut work));
            for i in 0..np {
                let fd = (gp[i] - gm[i]) / (2.0 * h);
                let a = hess[i * np + j];
                assert!(
                    (a - fd).abs() <= 1e-6 * scale,
                    "H[{i}][{j}] = {a}, finite difference {fd} (scale {scale})"
                );
                assert!(
                    (a - hess[j * np + i]).abs() <= 1e-12 * scale,
                    "H not symmetric"
                );
            }
        }
    }
}
