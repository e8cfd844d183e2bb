//! The SQP iteration: QP step, filter line search, exact or quasi-Newton
//! element Hessians.
//!
//! At an iterate x with multipliers z, the QP
//! `min ½ dᵀBd + ∇φᵀd` s.t. `g + J_g d = 0`, `h + J_h d ≤ 0`, `lb ≤ x + d ≤ ub`
//! gives a step d and new multipliers (its ℓ₁-elastic form when that is
//! inconsistent or nearly so). The step length α backtracks from 1 until the
//! [`Filter`] accepts `x + αd`. B is assembled from the exact Hessian of each
//! Lagrangian element, its eigenvalues mirrored, or from damped-BFGS blocks.
//! The iteration stops when the KKT residual — stationarity of the
//! Lagrangian, primal feasibility and complementarity, each in ∞-norm — is
//! below the tolerance.

use super::bfgs::DampedBfgs;
use super::filter::{Filter, StepKind};
use super::qp::{Qp, QpStatus};
use super::{HessianStrategy, IterationLog, SqpResult, SqpSettings, SqpStatus};
use crate::nlp::{Element, Nlp};

/// Where a variable's bound rows sit in the QP.
#[derive(Clone, Copy, Debug)]
enum BoundRow {
    Fixed(usize),
    Range {
        upper: Option<usize>,
        lower: Option<usize>,
    },
}

/// The QP layout of an NLP: rows of A, entries of P, element maps.
struct Layout {
    n: usize,
    n_eq: usize,
    n_ineq: usize,
    lb: Vec<f64>,
    ub: Vec<f64>,
    jac: Vec<(usize, usize)>,
    bound_rows: Vec<BoundRow>,
    /// First QP row of each block: eq, fixed, ineq, bound.
    ineq_row: usize,
    n_rows_zero: usize,
    n_rows: usize,
    elements: Vec<Element>,
    /// For each Jacobian entry: (element, position of its column in the element).
    entry_element: Vec<Option<(usize, usize)>>,
    /// P entries: element blocks (upper triangles), then the diagonal.
    p_entries: Vec<(usize, usize)>,
}

impl Layout {
    fn new(nlp: &impl Nlp) -> Layout {
        let (n, n_eq, n_ineq) = (nlp.n_vars(), nlp.n_eq(), nlp.n_ineq());
        let (mut lb, mut ub) = (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]);
        nlp.bounds(&mut lb, &mut ub);
        let fixed: Vec<usize> = (0..n).filter(|&i| lb[i] == ub[i]).collect();
        let n_rows_zero = n_eq + fixed.len();
        let ineq_row = n_rows_zero;
        let mut row = ineq_row + n_ineq;
        let mut bound_rows = Vec::with_capacity(n);
        let mut fixed_row = n_eq;
        for i in 0..n {
            if lb[i] == ub[i] {
                bound_rows.push(BoundRow::Fixed(fixed_row));
                fixed_row += 1;
                continue;
            }
            let mut next = |finite: bool| {
                finite.then(|| {
                    row += 1;
                    row - 1
                })
            };
            let upper = next(ub[i].is_finite());
            let lower = next(lb[i].is_finite());
            bound_rows.push(BoundRow::Range { upper, lower });
        }
        let elements = nlp.elements();
        let jac = nlp.jacobian_structure();
        let mut element_of_row = vec![None; n_eq + n_ineq];
        for (e, el) in elements.iter().enumerate() {
            for &c in &el.constraints {
                assert!(
                    element_of_row[c].is_none(),
                    "constraint {c} is in two elements"
                );
                element_of_row[c] = Some(e);
            }
        }
        let entry_element = jac
            .iter()
            .map(|&(r, c)| {
                let e = element_of_row[r]?;
                elements[e].vars.binary_search(&c).ok().map(|k| (e, k))
            })
            .collect();
        let mut p_entries = Vec::new();
        for el in &elements {
            for (a, &i) in el.vars.iter().enumerate() {
                for &j in &el.vars[a..] {
                    p_entries.push((i.min(j), i.max(j)));
                }
            }
        }
        p_entries.extend((0..n).map(|i| (i, i)));
        Layout {
            n,
            n_eq,
            n_ineq,
            lb,
            ub,
            jac,
            bound_rows,
            ineq_row,
            n_rows_zero,
            n_rows: row,
            elements,
            entry_element,
            p_entries,
        }
    }

    /// Number of elastic variables: `p, m ≥ 0` per equality, `t ≥ 0` per inequality.
    fn n_elastic(&self) -> usize {
        2 * self.n_eq + self.n_ineq
    }

    /// A entries: the Jacobian (its rows moved to their QP rows), ±1 for
    /// bounds; in elastic mode also `−p + m` on equality rows, `−t` on
    /// inequality rows and `−(p, m, t) ≤ 0` rows after the bounds.
    fn a_entries(&self, elastic: bool) -> Vec<(usize, usize)> {
        let mut a: Vec<(usize, usize)> =
            self.jac.iter().map(|&(r, c)| (self.qp_row(r), c)).collect();
        for (i, b) in self.bound_rows.iter().enumerate() {
            match *b {
                BoundRow::Fixed(r) => a.push((r, i)),
                BoundRow::Range { upper, lower } => {
                    a.extend(upper.map(|r| (r, i)));
                    a.extend(lower.map(|r| (r, i)));
                }
            }
        }
        if elastic {
            let n = self.n;
            for r in 0..self.n_eq {
                a.push((r, n + r));
                a.push((r, n + self.n_eq + r));
            }
            for r in 0..self.n_ineq {
                a.push((self.ineq_row + r, n + 2 * self.n_eq + r));
            }
            for k in 0..self.n_elastic() {
                a.push((self.n_rows + k, n + k));
            }
        }
        a
    }

    fn qp_row(&self, constraint: usize) -> usize {
        if constraint < self.n_eq {
            constraint
        } else {
            self.ineq_row + constraint - self.n_eq
        }
    }

    /// A values and b for the QP at x with constraint values c and Jacobian j
    /// (in `a_entries(elastic)` order).
    fn a_and_b(
        &self,
        x: &[f64],
        c: &[f64],
        j: &[f64],
        elastic: bool,
        a: &mut Vec<f64>,
        b: &mut Vec<f64>,
    ) {
        a.clear();
        a.extend_from_slice(j);
        b.clear();
        b.resize(
            self.n_rows + if elastic { self.n_elastic() } else { 0 },
            0.0,
        );
        for (r, &cv) in c.iter().enumerate() {
            b[self.qp_row(r)] = -cv;
        }
        for (i, bound) in self.bound_rows.iter().enumerate() {
            match *bound {
                BoundRow::Fixed(r) => {
                    a.push(1.0);
                    b[r] = self.lb[i] - x[i];
                }
                BoundRow::Range { upper, lower } => {
                    if let Some(r) = upper {
                        a.push(1.0);
                        b[r] = self.ub[i] - x[i];
                    }
                    if let Some(r) = lower {
                        a.push(-1.0);
                        b[r] = x[i] - self.lb[i];
                    }
                }
            }
        }
        if elastic {
            for _ in 0..self.n_eq {
                a.extend([-1.0, 1.0]);
            }
            a.extend(std::iter::repeat_n(-1.0, self.n_ineq + self.n_elastic()));
        }
    }

    /// Largest multiplier of a row of g or h (QP multipliers z).
    fn max_constraint_multiplier(&self, z: &[f64]) -> f64 {
        z[..self.n_eq]
            .iter()
            .chain(&z[self.ineq_row..self.ineq_row + self.n_ineq])
            .fold(0.0_f64, |m, v| m.max(v.abs()))
    }

    /// `‖g + J d‖₁ + ‖(h + J d)⁺‖₁`: the violation the QP step predicts.
    fn linearised_violation(&self, c: &[f64], jac: &[f64], d: &[f64]) -> f64 {
        let mut lin = c.to_vec();
        for (idx, &(r, col)) in self.jac.iter().enumerate() {
            lin[r] += jac[idx] * d[col];
        }
        self.violation(&lin).0
    }

    /// `‖g‖₁ + ‖h⁺‖₁` and `max(‖g‖∞, ‖h⁺‖∞)`.
    fn violation(&self, c: &[f64]) -> (f64, f64) {
        let viol = |r: usize, v: f64| if r < self.n_eq { v.abs() } else { v.max(0.0) };
        c.iter().enumerate().fold((0.0, 0.0), |(s, m), (r, &v)| {
            (s + viol(r, v), f64::max(m, viol(r, v)))
        })
    }

    /// Gradient of each element's Lagrangian at (x, multipliers z of the
    /// constraint rows), concatenated element by element.
    fn element_gradients(&self, grad_phi: &[f64], jac: &[f64], z: &[f64], out: &mut Vec<Vec<f64>>) {
        out.resize_with(self.elements.len(), Vec::new);
        for (e, el) in self.elements.iter().enumerate() {
            out[e].clear();
            out[e].resize(el.vars.len(), 0.0);
            if el.objective {
                for (k, &v) in el.vars.iter().enumerate() {
                    out[e][k] = grad_phi[v];
                }
            }
        }
        for (idx, &(r, _)) in self.jac.iter().enumerate() {
            if let Some((e, k)) = self.entry_element[idx] {
                out[e][k] += z[self.qp_row(r)] * jac[idx];
            }
        }
    }
}

/// Values of φ, ∇φ, (g, h) and their Jacobian at one point.
#[derive(Clone)]
struct Point {
    x: Vec<f64>,
    phi: f64,
    grad: Vec<f64>,
    c: Vec<f64>,
    jac: Vec<f64>,
}

impl Point {
    fn evaluate(nlp: &mut impl Nlp, x: &[f64], n_jac: usize) -> Point {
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
    let mut z = vec![0.0; lay.n_rows];
    let (mut p_values, mut a_values, mut b) = (Vec::new(), Vec::new(), Vec::new());
    let (mut grads_old, mut grads_new) = (Vec::new(), Vec::new());
    let mut trial_c = vec![0.0; point.c.len()];
    let mut trial_grad = vec![0.0; n];
    let mut kkt = f64::INFINITY;
    let mut exact_blocks: Vec<Vec<f64>> = vec![Vec::new(); lay.elements.len()];
    let mut have_exact = settings.hessian == HessianStrategy::Exact;
    let finish = |status, point: &Point, z: &[f64], iterations, kkt, message: String| {
        let (_, violation) = lay.violation(&point.c);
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
            kkt,
            "the initial guess evaluates to NaN or ∞".into(),
        );
    }

    for iteration in 0..settings.max_iterations {
        // QP at the current point: exact element Hessians (made positive
        // definite) once multipliers exist, else the BFGS blocks.
        let zc: Vec<f64> = (0..lay.n_eq + lay.n_ineq)
            .map(|r| z[lay.qp_row(r)])
            .collect();
        if have_exact && iteration > 0 {
            have_exact = nlp.lagrangian_hessians(&point.x, &zc, &mut exact_blocks);
        }
        let exact = have_exact && iteration > 0;
        p_values.clear();
        for (e, el) in lay.elements.iter().enumerate() {
            let k = el.vars.len();
            let m = if exact {
                mirror(&mut exact_blocks[e], k, settings.min_curvature);
                &exact_blocks[e][..]
            } else {
                blocks[e].matrix()
            };
            for a in 0..k {
                for c in a..k {
                    p_values.push(m[a * k + c]);
                }
            }
        }
        p_values.extend(std::iter::repeat_n(settings.regularization, n));
        lay.a_and_b(&point.x, &point.c, &point.jac, false, &mut a_values, &mut b);
        let mut status = plain.solve(&p_values, &point.grad, &a_values, &b);
        let mut q = point.grad.clone();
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
            let n_el = lay.n_elastic();
            let qp_el = elastic.get_or_insert_with(|| {
                let mut p_entries = lay.p_entries.clone();
                p_entries.extend((n..n + n_el).map(|i| (i, i)));
                let rows = lay.n_rows - lay.n_rows_zero + n_el;
                Qp::new(
                    n + n_el,
                    lay.n_rows_zero,
                    rows,
                    &p_entries,
                    &lay.a_entries(true),
                )
            });
            p_values.extend(std::iter::repeat_n(settings.regularization, n_el));
            q.extend(std::iter::repeat_n(settings.elastic_penalty, n_el));
            lay.a_and_b(&point.x, &point.c, &point.jac, true, &mut a_values, &mut b);
            status = qp_el.solve(&p_values, &q, &a_values, &b);
            qp_el
        };
        if status != QpStatus::Solved {
            let msg = format!("the QP solver failed at iteration {iteration} ({status:?})");
            return finish(SqpStatus::NumericalError, &point, &z, iteration, kkt, msg);
        }
        let d = qp.x[..n].to_vec();
        z.copy_from_slice(&qp.z[..lay.n_rows]);
        let qp_iterations = qp.iterations;

        // KKT residual at the current point with the QP's multipliers.
        let optimality = kkt_residual(&lay, &point, &z);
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
        };
        if optimality <= settings.tolerance && linf <= settings.feasibility_tolerance {
            log(&entry);
            return finish(SqpStatus::Solved, &point, &z, iteration, kkt, String::new());
        }

        let predicted = lay.linearised_violation(&point.c, &point.jac, &d);
        // In elastic mode the QP minimises the linearised violation: if it
        // predicts no reduction, x is a stationary point of the violation.
        if elastic_step
            && l1 > settings.feasibility_tolerance
            && l1 - predicted <= 1e-6 * l1.max(1e-3)
        {
            let msg = format!(
                "no step reduces the constraint violation {linf:.3e} (iteration {iteration}): \
                 the problem is locally infeasible"
            );
            return finish(SqpStatus::Infeasible, &point, &z, iteration, kkt, msg);
        }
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
        let mut verdict = filter.accepts(
            here,
            slope,
            1.0,
            evaluate(&d, 1.0, &mut trial, &mut trial_c),
        );
        if verdict.is_none() {
            // Second-order correction against the Maratos effect: re-solve
            // the QP with the linearisation shifted to hit c(x + d).
            for (idx, &(r, col)) in lay.jac.iter().enumerate() {
                trial_c[r] -= point.jac[idx] * d[col];
            }
            for (r, &cv) in trial_c.iter().enumerate() {
                b[lay.qp_row(r)] = -cv;
            }
            if qp.solve(&p_values, &q, &a_values, &b) == QpStatus::Solved {
                let corrected = qp.x[..n].to_vec();
                let values = evaluate(&corrected, 1.0, &mut trial, &mut trial_c);
                verdict = filter.accepts(here, slope, 1.0, values);
            }
        }
        while verdict.is_none() {
            alpha *= 0.5;
            if alpha < settings.min_step {
                break;
            }
            let values = evaluate(&d, alpha, &mut trial, &mut trial_c);
            verdict = filter.accepts(here, slope, alpha, values);
        }
        let accepted = verdict.is_some();
        let grow_filter = verdict == Some(StepKind::Feasibility);
        if grow_filter {
            filter.augment(here);
        }
        if !accepted && elastic_step {
            let msg = format!(
                "the constraint violation {linf:.3e} cannot be reduced further (iteration {iteration}): \
                 the problem is locally infeasible"
            );
            return finish(SqpStatus::Infeasible, &point, &z, iteration, kkt, msg);
        }
        if !accepted {
            let msg = format!(
                "the filter line search found no acceptable step at iteration {iteration} (KKT residual {kkt:.3e})"
            );
            return finish(SqpStatus::NumericalError, &point, &z, iteration, kkt, msg);
        }
        log(&IterationLog { alpha, ..entry });

        // Move, then (quasi-Newton) update each element's block with the new multipliers.
        let next = Point::evaluate(nlp, &trial, lay.jac.len());
        if !next.is_finite() {
            let msg = format!("the model evaluates to NaN or ∞ at iteration {iteration}");
            return finish(SqpStatus::NumericalError, &point, &z, iteration, kkt, msg);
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
    }
    let msg = format!("no convergence in {} iterations", settings.max_iterations);
    finish(
        SqpStatus::MaxIterations,
        &point,
        &z,
        settings.max_iterations,
        kkt,
        msg,
    )
}

/// `max(‖∇φ + Aᵀz‖∞, max|zᵢ hᵢ|, max|z_b · slack_b|)` at the point:
/// stationarity and complementarity (feasibility is checked separately).
fn kkt_residual(lay: &Layout, p: &Point, z: &[f64]) -> f64 {
    let mut stat = p.grad.clone();
    for (idx, &(r, c)) in lay.jac.iter().enumerate() {
        stat[c] += z[lay.qp_row(r)] * p.jac[idx];
    }
    let mut comp: f64 = 0.0;
    for (i, bound) in lay.bound_rows.iter().enumerate() {
        match *bound {
            BoundRow::Fixed(r) => stat[i] += z[r],
            BoundRow::Range { upper, lower } => {
                if let Some(r) = upper {
                    stat[i] += z[r];
                    comp = comp.max((z[r] * (lay.ub[i] - p.x[i])).abs());
                }
                if let Some(r) = lower {
                    stat[i] -= z[r];
                    comp = comp.max((z[r] * (p.x[i] - lay.lb[i])).abs());
                }
            }
        }
    }
    for r in 0..lay.n_ineq {
        comp = comp.max((z[lay.ineq_row + r] * p.c[lay.n_eq + r]).abs());
    }
    let stationarity = stat.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    stationarity.max(comp)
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
