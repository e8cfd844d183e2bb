//! The SQP iteration: QP step, filter line search, exact or quasi-Newton
//! element Hessians.
//!
//! At an iterate x with multipliers z, the QP
//! `min ½ dᵀBd + ∇φᵀd` s.t. `g + J_g d = 0`, `h + J_h d ≤ 0`, `lb ≤ x + d ≤ ub`
//! gives a step d and new multipliers (its ℓ₁-elastic form when that is
//! inconsistent or nearly so). The step length α backtracks from 1 until the
//! [`Filter`] accepts `x + αd`. If it accepts none, or the elastic QP
//! predicts no reduction of the violation, a feasibility-restoration step
//! ([`restoration_step`]) is taken on its reduction of the violation alone;
//! where even that predicts none, x is a stationary point of the violation:
//! locally infeasible. B is the exact Hessian,
//! nearly feasible convexified on the null space of the active rows (with
//! δI if needed, [`Convexifier`]), else each Lagrangian element's
//! eigenvalues mirrored; or damped-BFGS blocks.
//! The iteration stops when the KKT residual — stationarity of the
//! Lagrangian, primal feasibility and complementarity, each in ∞-norm — is
//! below the tolerance.

use super::bfgs::DampedBfgs;
use super::convexify::Convexifier;
use super::filter::{Filter, GAMMA_THETA, StepKind};
use super::layout::Layout;
use super::qp::{Qp, QpStatus};
use super::restoration::restoration_step;
use super::{HessianStrategy, IterationLog, SqpResult, SqpSettings, SqpStatus};
use crate::nlp::Nlp;

/// Values of φ, ∇φ, (g, h) and their Jacobian at one point.
#[derive(Clone)]
pub(super) struct Point {
    pub x: Vec<f64>,
    pub phi: f64,
    pub grad: Vec<f64>,
    pub c: Vec<f64>,
    pub jac: Vec<f64>,
}

impl Point {
    pub(super) fn evaluate(nlp: &mut impl Nlp, x: &[f64], n_jac: usize) -> Point {
        let mut grad = vec![0.0; x.len()];
        let phi = nlp.objective(x, &mut grad);
        let mut c = vec![0.0; nlp.n_eq() + nlp.n_ineq()];
        let mut jac = vec![0.0; n_jac];
        nlp.constraints(x, &mut c, Some(&mut jac));
        Point {
            x: x.to_vec(),
            phi,
            grad,
            c,
            jac,
        }
    }

    fn is_finite(&self) -> bool {
        self.phi.is_finite()
            && self.c.iter().all(|v| v.is_finite())
            && self.jac.iter().all(|v| v.is_finite())
    }
}

/// Solves `nlp` by SQP. `log` sees every iteration.
pub fn solve(
    nlp: &mut impl Nlp,
    settings: &SqpSettings,
    mut log: impl FnMut(&IterationLog),
) -> SqpResult {
    let lay = Layout::new(nlp);
    let n = lay.n;
    let mut plain = Qp::new(
        n,
        lay.n_rows_zero,
        lay.n_rows - lay.n_rows_zero,
        &lay.p_entries,
        &lay.a_entries(false),
    );
    let mut elastic: Option<Qp> = None;
    let mut blocks: Vec<DampedBfgs> = lay
        .elements
        .iter()
        .map(|e| DampedBfgs::new(e.vars.len(), settings.initial_hessian))
        .collect();

    let mut x0 = vec![0.0; n];
    nlp.initial_guess(&mut x0);
    for i in 0..n {
        x0[i] = x0[i].clamp(lay.lb[i], lay.ub[i]);
    }
    let mut point = Point::evaluate(nlp, &x0, lay.jac.len());
    let mut filter = Filter::new(lay.violation(&point.c).0);
    let mut convexifier = Convexifier::new(n, &lay.p_entries, lay.diagonal_entries());
    let (mut row_term, mut h_values) = (Vec::new(), Vec::new());
    let mut active = vec![false; lay.n_rows];
    let mut next_active = active.clone();
    let mut z = vec![0.0; lay.n_rows];
    let (mut p_values, mut a_values, mut b) = (Vec::new(), Vec::new(), Vec::new());
    // A warm start's multipliers give the first QP its exact Hessian and
    // expected active rows: every equality, and the inequalities whose
    // multiplier exceeds their slack at x (the QP's b at d = 0).
    let mut warm_z = vec![0.0; lay.n_eq + lay.n_ineq];
    let warm = nlp.initial_multipliers(&mut warm_z);
    if warm {
        for (r, &zr) in warm_z.iter().enumerate() {
            z[lay.qp_row(r)] = zr;
        }
        lay.a_and_b(&point.x, &point.c, &point.jac, false, &mut a_values, &mut b);
        lay.update_active(&z, &b, &mut active);
    }
    let (mut grads_old, mut grads_new) = (Vec::new(), Vec::new());
    let mut trial_c = vec![0.0; point.c.len()];
    let mut trial_grad = vec![0.0; n];
    let mut kkt;
    let mut exact_blocks: Vec<Vec<f64>> = vec![Vec::new(); lay.elements.len()];
    let mut have_exact = settings.hessian == HessianStrategy::Exact;
    // The result at `point` with multipliers z; its KKT residual is
    // recomputed there, so that it belongs to the returned iterate.
    let finish = |status, point: &Point, z: &[f64], iterations, message: String| {
        let (_, violation) = lay.violation(&point.c);
        let kkt = lay
            .kkt_residual(&point.x, &point.grad, &point.c, &point.jac, z)
            .max(violation);
        SqpResult {
            status,
            x: point.x.clone(),
            objective: point.phi,
            multipliers: (0..lay.n_eq + lay.n_ineq)
                .map(|r| z[lay.qp_row(r)])
                .collect(),
            iterations,
            kkt_residual: kkt,
            constraint_violation: violation,
            message,
        }
    };
    if !point.is_finite() {
        return finish(
            SqpStatus::NumericalError,
            &point,
            &z,
            0,
            "the initial guess evaluates to NaN or ∞".into(),
        );
    }

    for iteration in 0..settings.max_iterations {
        // QP at the current point: exact element Hessians (made positive
        // definite) once multipliers exist, else the BFGS blocks.
        let zc: Vec<f64> = (0..lay.n_eq + lay.n_ineq)
            .map(|r| z[lay.qp_row(r)])
            .collect();
        let with_multipliers = iteration > 0 || warm;
        if have_exact && with_multipliers {
            have_exact = nlp.lagrangian_hessians(&point.x, &zc, &mut exact_blocks);
        }
        let exact = have_exact && with_multipliers;
        // Near feasibility the exact Hessian is convexified on the active
        // rows' null space (with δI if it has negative curvature there),
        // which keeps the Newton step; far from it, or if that fails, each
        // element block is mirrored.
        let (mut rho, mut delta) = (0.0, 0.0);
        if exact && lay.violation(&point.c).1 <= settings.local_violation {
            lay.assemble(|e| &exact_blocks[e], settings.regularization, &mut h_values);
            lay.active_row_term(&point.jac, &active, &mut row_term);
            if let Some(c) = convexifier.convexify(&h_values, &row_term, &mut p_values) {
                (rho, delta) = (c.rho, c.delta);
            }
        }
        // P from positive definite blocks: the exact ones mirrored, or BFGS.
        let positive_blocks = |exact_blocks: &mut Vec<Vec<f64>>, p_values: &mut Vec<f64>| {
            if exact {
                for (e, el) in lay.elements.iter().enumerate() {
                    mirror(&mut exact_blocks[e], el.vars.len(), settings.min_curvature);
                }
                lay.assemble(|e| &exact_blocks[e], settings.regularization, p_values);
            } else {
                lay.assemble(|e| blocks[e].matrix(), settings.regularization, p_values);
            }
        };
        if rho == 0.0 {
            positive_blocks(&mut exact_blocks, &mut p_values);
        }
        lay.a_and_b(&point.x, &point.c, &point.jac, false, &mut a_values, &mut b);
        let mut q = vec![0.0; n];
        lay.shifted_gradient(&point.grad, &point.jac, &b, &active, rho, &mut q);
        let mut status = plain.solve(&p_values, &q, &a_values, &b);
        if rho > 0.0 && status != QpStatus::Solved {
            // The active-row term can leave the QP too ill-conditioned for
            // Clarabel: retry with the mirrored blocks.
            (rho, delta) = (0.0, 0.0);
            positive_blocks(&mut exact_blocks, &mut p_values);
            q.copy_from_slice(&point.grad);
            status = plain.solve(&p_values, &q, &a_values, &b);
        }
        // Elastic mode when the linearisation is inconsistent, or so nearly
        // so that the multipliers explode (SNOPT's rule) or Clarabel cannot
        // finish: the elastic QP is always feasible, and its multipliers are
        // bounded by its penalty ν, and so is the next exact Hessian.
        let elastic_step = match status {
            QpStatus::Solved => lay.max_constraint_multiplier(&plain.z) > settings.max_multiplier,
            QpStatus::Infeasible | QpStatus::Failed(_) => true,
            QpStatus::Unbounded => false,
        };
        let qp: &mut Qp = if !elastic_step {
            &mut plain
        } else {
            // Elastic mode: min … + ν Σ(p + m + t) s.t. g + J d = p − m,
            // h + J d ≤ t.
            // Without the active-row term: its ρ ≫ ν would turn the exact ℓ₁
            // penalty into a quadratic one and unbound the multipliers.
            if rho > 0.0 {
                (rho, delta) = (0.0, 0.0);
                positive_blocks(&mut exact_blocks, &mut p_values);
            }
            let n_el = lay.n_elastic();
            let qp_el = elastic.get_or_insert_with(|| elastic_qp(&lay));
            p_values.extend(std::iter::repeat_n(settings.regularization, n_el));
            lay.a_and_b(&point.x, &point.c, &point.jac, true, &mut a_values, &mut b);
            lay.shifted_gradient(&point.grad, &point.jac, &b, &active, rho, &mut q);
            q.extend(std::iter::repeat_n(settings.elastic_penalty, n_el));
            status = qp_el.solve(&p_values, &q, &a_values, &b);
            qp_el
        };
        if status != QpStatus::Solved {
            let msg = format!("the QP solver failed at iteration {iteration} ({status:?})");
            return finish(SqpStatus::NumericalError, &point, &z, iteration, msg);
        }
        let d = qp.x[..n].to_vec();
        z.copy_from_slice(&qp.z[..lay.n_rows]);
        lay.unshift_multipliers(&point.jac, &d, &b, &active, rho, &mut z);
        lay.update_active(&z, &qp.s[..lay.n_rows], &mut next_active);
        let qp_iterations = qp.iterations;

        // KKT residual at the current point with the QP's multipliers.
        let optimality = lay.kkt_residual(&point.x, &point.grad, &point.c, &point.jac, &z);
        let (l1, linf) = lay.violation(&point.c);
        kkt = optimality.max(linf);
        let step_norm = d.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let entry = IterationLog {
            iteration,
            objective: point.phi,
            kkt_residual: kkt,
            constraint_violation: linf,
            step: step_norm,
            alpha: 0.0,
            qp_iterations,
            delta,
            restoration: false,
        };
        if optimality <= settings.tolerance && linf <= settings.feasibility_tolerance {
            log(&entry);
            return finish(SqpStatus::Solved, &point, &z, iteration, String::new());
        }

        // In elastic mode the QP trades the linearised violation against φ:
        // if it predicts no reduction, either ν is too small against ∇φ or x
        // is a stationary point of the violation; restoration tells which.
        let stalled = elastic_step
            && linf > settings.feasibility_tolerance
            && !Layout::reduces_violation(l1, lay.linearised_violation(&point.c, &point.jac, &d));
        // Backtracking from the full step (after one second-order correction
        // of it) until the filter accepts a trial point.
        let here = (point.phi, l1);
        let slope = dot(&point.grad, &d);
        let mut evaluate = |step: &[f64], alpha: f64, trial: &mut Vec<f64>, c: &mut Vec<f64>| {
            for i in 0..n {
                trial[i] = (point.x[i] + alpha * step[i]).clamp(lay.lb[i], lay.ub[i]);
            }
            let phi = nlp.objective(trial, &mut trial_grad);
            nlp.constraints(trial, c, None);
            (phi, lay.violation(c).0)
        };
        let mut trial = point.x.clone();
        let mut alpha = 1.0;
        let mut second_order = false;
        let mut verdict = None;
        if !stalled {
            let full = evaluate(&d, 1.0, &mut trial, &mut trial_c);
            verdict = filter.accepts(here, slope, 1.0, full);
            second_order = full.1 >= l1;
        }
        if verdict.is_none() && second_order {
            // Second-order correction against the Maratos effect (the full
            // step raised the violation): re-solve the QP with the
            // linearisation shifted to hit c(x + d).
            for (idx, &(r, col)) in lay.jac.iter().enumerate() {
                trial_c[r] -= point.jac[idx] * d[col];
            }
            for (r, &cv) in trial_c.iter().enumerate() {
                b[lay.qp_row(r)] = -cv;
            }
            lay.shifted_gradient(&point.grad, &point.jac, &b, &active, rho, &mut q);
            if qp.solve(&p_values, &q, &a_values, &b) == QpStatus::Solved {
                let corrected = qp.x[..n].to_vec();
                let values = evaluate(&corrected, 1.0, &mut trial, &mut trial_c);
                verdict = filter.accepts(here, slope, 1.0, values);
            }
        }
        while verdict.is_none() && !stalled {
            alpha *= 0.5;
            if alpha < settings.min_step {
                break;
            }
            let values = evaluate(&d, alpha, &mut trial, &mut trial_c);
            verdict = filter.accepts(here, slope, alpha, values);
        }
        let mut accepted = verdict.is_some();
        if verdict == Some(StepKind::Feasibility) {
            filter.augment(here);
        }
        let mut entry = entry;
        if !accepted && linf > settings.feasibility_tolerance {
            // Feasibility restoration: a step that only reduces the
            // violation, to a point the filter (now holding this iterate)
            // admits.
            let qp_el = elastic.get_or_insert_with(|| elastic_qp(&lay));
            let step = match restoration_step(&lay, qp_el, &point, settings) {
                Ok(step) => step,
                Err(status) => {
                    let msg = format!(
                        "the QP solver failed in feasibility restoration at iteration {iteration} ({status:?})"
                    );
                    return finish(SqpStatus::NumericalError, &point, &z, iteration, msg);
                }
            };
            let Some(step) = step else {
                // Just above the tolerance the QP's own accuracy decides.
                let (status, what) = if linf > 1e3 * settings.feasibility_tolerance {
                    (SqpStatus::Infeasible, "the problem is locally infeasible")
                } else {
                    (
                        SqpStatus::NumericalError,
                        "it stalls just above the feasibility tolerance",
                    )
                };
                let msg = format!(
                    "no step reduces the constraint violation {linf:.3e} (iteration {iteration}): {what}"
                );
                return finish(status, &point, &z, iteration, msg);
            };
            filter.augment(here);
            alpha = 1.0;
            while alpha >= settings.min_step {
                let (phi, theta) = evaluate(&step.d, alpha, &mut trial, &mut trial_c);
                if theta <= (1.0 - GAMMA_THETA) * l1 && filter.admits((phi, theta)) {
                    accepted = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted {
                let msg = format!(
                    "feasibility restoration found no step that reduces the violation {linf:.3e} \
                     (iteration {iteration})"
                );
                return finish(SqpStatus::NumericalError, &point, &z, iteration, msg);
            }
            entry.step = step.d.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            entry.qp_iterations = step.qp_iterations;
            entry.restoration = true;
        }
        if !accepted {
            let msg = format!(
                "the filter line search found no acceptable step at iteration {iteration} (KKT residual {kkt:.3e})"
            );
            return finish(SqpStatus::NumericalError, &point, &z, iteration, msg);
        }
        log(&IterationLog { alpha, ..entry });

        // Move, then (quasi-Newton) update each element's block with the new multipliers.
        let next = Point::evaluate(nlp, &trial, lay.jac.len());
        if !next.is_finite() {
            let msg = format!("the model evaluates to NaN or ∞ at iteration {iteration}");
            return finish(SqpStatus::NumericalError, &point, &z, iteration, msg);
        }
        if !have_exact {
            lay.element_gradients(&point.grad, &point.jac, &z, &mut grads_old);
            lay.element_gradients(&next.grad, &next.jac, &z, &mut grads_new);
            for (e, el) in lay.elements.iter().enumerate() {
                let s: Vec<f64> = el.vars.iter().map(|&v| next.x[v] - point.x[v]).collect();
                let y: Vec<f64> = grads_new[e]
                    .iter()
                    .zip(&grads_old[e])
                    .map(|(a, b)| a - b)
                    .collect();
                blocks[e].update(&s, &y);
            }
        }
        point = next;
        std::mem::swap(&mut active, &mut next_active);
    }
    let msg = format!("no convergence in {} iterations", settings.max_iterations);
    finish(
        SqpStatus::MaxIterations,
        &point,
        &z,
        settings.max_iterations,
        msg,
    )
}

/// The elastic QP: the variables d, then `(p, m, t) ≥ 0` (see [`Layout::a_entries`]).
pub(super) fn elastic_qp(lay: &Layout) -> Qp {
    let (n, n_el) = (lay.n, lay.n_elastic());
    let mut p_entries = lay.p_entries.clone();
    p_entries.extend((n..n + n_el).map(|i| (i, i)));
    Qp::new(
        n + n_el,
        lay.n_rows_zero,
        lay.n_rows - lay.n_rows_zero + n_el,
        &p_entries,
        &lay.a_entries(true),
    )
}

/// Makes a symmetric block positive definite by mirroring its eigenvalues:
/// `H = Q Λ Qᵀ → Q max(|Λ|, ε) Qᵀ` (acados' "mirror" regularisation keeps the
/// curvature's magnitude in every direction, so steps stay well scaled).
fn mirror(block: &mut [f64], n: usize, eps: f64) {
    let h = nalgebra::DMatrix::from_row_slice(n, n, block);
    let h = (&h + h.transpose()) * 0.5;
    let eig = h.symmetric_eigen();
    let lambda = eig.eigenvalues.map(|l| l.abs().max(eps));
    let fixed = &eig.eigenvectors
        * nalgebra::DMatrix::from_diagonal(&lambda)
        * eig.eigenvectors.transpose();
    for i in 0..n {
        for j in 0..n {
            block[i * n + j] = fixed[(i, j)];
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
