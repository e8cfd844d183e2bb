//! The SQP iteration: QP step, filter line search, exact or quasi-Newton
//! element Hessians.
//!
//! At an iterate x with multipliers z, the QP
//! `min ½ dᵀBd + ∇φᵀd` s.t. `g + J_g d = 0`, `h + J_h d ≤ 0`, `lb ≤ x + d ≤ ub`
//! gives a step d and new multipliers (its ℓ₁-elastic form when that is
//! inconsistent or nearly so). The step length α backtracks from 1 until the
//! [`Filter`] accepts `x + αd`. If it accepts none, or the elastic QP
//! predicts no reduction of the violation, a feasibility-restoration step
//! ([`restoration_step`](super::restoration::restoration_step)) is taken on
//! its reduction of the violation alone; where even that predicts none, x is
//! a stationary point of the violation: locally infeasible. B is the exact
//! Hessian, nearly feasible convexified on the null space of the active rows
//! (with δI if needed, [`Convexifier`]), else each Lagrangian element's
//! eigenvalues mirrored; or damped-BFGS blocks. The iteration stops when the KKT residual — stationarity of the
//! Lagrangian, primal feasibility and complementarity, each in ∞-norm — is
//! below the tolerance.
//!
//! An iteration is a sequence of methods of [`Sqp`], the state of a solve:
//! the QP step (here, its Hessian in [`hessian`]), the convergence test, the
//! line search or restoration ([`globalisation`]), and the move.

mod globalisation;
mod hessian;

use super::bfgs::DampedBfgs;
use super::convexify::Convexifier;
use super::filter::Filter;
use super::layout::Layout;
use super::point::Point;
use super::qp::{Qp, QpStatus};
use super::{HessianStrategy, IterationLog, SqpResult, SqpSettings, SqpStatus};
use crate::nlp::Nlp;
use std::ops::ControlFlow::{self, Break, Continue};

/// Solves `nlp` by SQP. `log` sees every iteration.
pub fn solve(
    nlp: &mut impl Nlp,
    settings: &SqpSettings,
    mut log: impl FnMut(&IterationLog),
) -> SqpResult {
    let mut sqp = Sqp::new(nlp, settings);
    if !sqp.point.is_finite() {
        let stop = Stop::numerical("the initial guess evaluates to NaN or ∞".into());
        return sqp.finish(stop, 0);
    }
    for iteration in 0..settings.max_iterations {
        if let Break(stop) = sqp.iteration(nlp, iteration, &mut log) {
            return sqp.finish(stop, iteration);
        }
    }
    let msg = format!("no convergence in {} iterations", settings.max_iterations);
    let stop = Stop {
        status: SqpStatus::MaxIterations,
        message: msg,
    };
    sqp.finish(stop, settings.max_iterations)
}

/// How a solve ends, and why when not solved.
struct Stop {
    status: SqpStatus,
    message: String,
}

impl Stop {
    fn numerical(message: String) -> Stop {
        Stop {
            status: SqpStatus::NumericalError,
            message,
        }
    }
}

/// The QP step of one iteration.
struct Step {
    d: Vec<f64>,
    /// Whether it comes from the elastic QP.
    elastic: bool,
    /// ρ and δ of the convexified Hessian (0: the blocks were made positive
    /// definite one by one).
    rho: f64,
    delta: f64,
    qp_iterations: u32,
}

/// The QPs of a solve: the plain one, and the elastic one built when first
/// needed.
struct Qps {
    plain: Qp,
    elastic: Option<Qp>,
}

impl Qps {
    fn get(&mut self, lay: &Layout, elastic: bool) -> &mut Qp {
        if elastic {
            self.elastic.get_or_insert_with(|| lay.qp(true))
        } else {
            &mut self.plain
        }
    }
}

/// The state of a solve between iterations, and the QP data of the
/// current one.
struct Sqp<'s> {
    settings: &'s SqpSettings,
    lay: Layout,
    qps: Qps,
    /// The iterate, its multipliers z (one per QP row) and the rows
    /// expected active in its QP.
    point: Point,
    z: Vec<f64>,
    active: Vec<bool>,
    next_active: Vec<bool>,
    filter: Filter,
    convexifier: Convexifier,
    /// The damped-BFGS element blocks, and the exact ones while the problem
    /// provides them.
    bfgs: Vec<DampedBfgs>,
    exact_blocks: Vec<Vec<f64>>,
    have_exact: bool,
    /// This iteration's QP: P, q, A (entry values) and b.
    p_values: Vec<f64>,
    q: Vec<f64>,
    a_values: Vec<f64>,
    b: Vec<f64>,
    /// The last trial point of the line search and its constraint values.
    trial: Vec<f64>,
    trial_c: Vec<f64>,
    trial_grad: Vec<f64>,
    h_values: Vec<f64>,
    row_term: Vec<f64>,
    grads_old: Vec<Vec<f64>>,
    grads_new: Vec<Vec<f64>>,
}

impl<'s> Sqp<'s> {
    /// The state at the initial guess (clamped into the bounds).
    fn new(nlp: &mut impl Nlp, settings: &'s SqpSettings) -> Self {
        let lay = Layout::new(nlp);
        let n = lay.n;
        let mut x0 = vec![0.0; n];
        nlp.initial_guess(&mut x0);
        for i in 0..n {
            x0[i] = x0[i].clamp(lay.lb[i], lay.ub[i]);
        }
        let point = Point::evaluate(nlp, &x0, lay.jac.len());
        Sqp {
            settings,
            qps: Qps {
                plain: lay.qp(false),
                elastic: None,
            },
            z: vec![0.0; lay.n_rows],
            active: vec![false; lay.n_rows],
            next_active: vec![false; lay.n_rows],
            filter: Filter::new(lay.violation(&point.c).0),
            convexifier: Convexifier::new(n, &lay.p_entries, lay.diagonal_entries()),
            bfgs: lay
                .elements
                .iter()
                .map(|e| DampedBfgs::new(e.vars.len(), settings.initial_hessian))
                .collect(),
            exact_blocks: vec![Vec::new(); lay.elements.len()],
            have_exact: settings.hessian == HessianStrategy::Exact,
            p_values: Vec::new(),
            q: Vec::new(),
            a_values: Vec::new(),
            b: Vec::new(),
            trial: point.x.clone(),
            trial_c: vec![0.0; point.c.len()],
            trial_grad: vec![0.0; n],
            h_values: Vec::new(),
            row_term: Vec::new(),
            grads_old: Vec::new(),
            grads_new: Vec::new(),
            point,
            lay,
        }
    }

    /// The result at the iterate with multipliers z; its KKT residual is
    /// recomputed there, so that it belongs to the returned iterate.
    fn finish(&self, stop: Stop, iterations: usize) -> SqpResult {
        let (lay, point) = (&self.lay, &self.point);
        let (_, violation) = lay.violation(&point.c);
        let kkt = lay
            .kkt_residual(&point.x, &point.grad, &point.c, &point.jac, &self.z)
            .max(violation);
        SqpResult {
            status: stop.status,
            x: point.x.clone(),
            objective: point.phi,
            multipliers: lay.constraint_multipliers(&self.z),
            iterations,
            kkt_residual: kkt,
            constraint_violation: violation,
            message: stop.message,
        }
    }

    /// One iteration: the QP step, the test for convergence, the filter line
    /// search (or feasibility restoration), then the move.
    fn iteration(
        &mut self,
        nlp: &mut impl Nlp,
        iteration: usize,
        log: &mut impl FnMut(&IterationLog),
    ) -> ControlFlow<Stop> {
        let settings = self.settings;
        let step = self.qp_step(nlp, iteration)?;

        // KKT residual at the current point with the QP's multipliers.
        let (lay, point) = (&self.lay, &self.point);
        let optimality = lay.kkt_residual(&point.x, &point.grad, &point.c, &point.jac, &self.z);
        let (l1, linf) = lay.violation(&point.c);
        let kkt = optimality.max(linf);
        let mut entry = IterationLog {
            iteration,
            objective: point.phi,
            kkt_residual: kkt,
            constraint_violation: linf,
            step: max_norm(&step.d),
            alpha: 0.0,
            qp_iterations: step.qp_iterations,
            delta: step.delta,
            restoration: false,
        };
        if optimality <= settings.tolerance && linf <= settings.feasibility_tolerance {
            log(&entry);
            return Break(Stop {
                status: SqpStatus::Solved,
                message: String::new(),
            });
        }

        let mut alpha = self.line_search(nlp, &step, l1, linf);
        if alpha.is_none() && linf > settings.feasibility_tolerance {
            let (restored, restoration) = self.restore(nlp, iteration, l1, linf)?;
            alpha = Some(restored);
            entry.step = max_norm(&restoration.d);
            entry.qp_iterations = restoration.qp_iterations;
            entry.restoration = true;
        }
        let Some(alpha) = alpha else {
            return Break(Stop::numerical(format!(
                "the filter line search found no acceptable step at iteration {iteration} (KKT residual {kkt:.3e})"
            )));
        };
        log(&IterationLog { alpha, ..entry });
        self.advance(nlp, iteration)
    }

    /// The QP at the current point: its step, and its multipliers in z
    /// (those of the QP without the active-row term) with the rows expected
    /// active in the next QP.
    fn qp_step(&mut self, nlp: &mut impl Nlp, iteration: usize) -> ControlFlow<Stop, Step> {
        let exact = self.exact_hessians(nlp, iteration);
        let (mut rho, mut delta) = self.convexify(exact);
        if rho == 0.0 {
            self.positive_hessian(exact);
        }
        let (lay, point) = (&self.lay, &self.point);
        lay.a_and_b(
            &point.x,
            &point.c,
            &point.jac,
            false,
            &mut self.a_values,
            &mut self.b,
        );
        self.q.clear();
        self.q.resize(lay.n, 0.0);
        lay.shifted_gradient(
            &point.grad,
            &point.jac,
            &self.b,
            &self.active,
            rho,
            &mut self.q,
        );
        let mut status = self
            .qps
            .plain
            .solve(&self.p_values, &self.q, &self.a_values, &self.b);
        if rho > 0.0 && status != QpStatus::Solved {
            // The active-row term can leave the QP too ill-conditioned for
            // Clarabel: retry with the mirrored blocks.
            (rho, delta) = (0.0, 0.0);
            self.positive_hessian(exact);
            self.q.copy_from_slice(&self.point.grad);
            status = self
                .qps
                .plain
                .solve(&self.p_values, &self.q, &self.a_values, &self.b);
        }
        // Elastic mode when the linearisation is inconsistent, or so nearly
        // so that the multipliers explode (SNOPT's rule) or Clarabel cannot
        // finish: the elastic QP is always feasible, and its multipliers are
        // bounded by its penalty ν, and so is the next exact Hessian.
        let elastic = match status {
            QpStatus::Solved => {
                self.lay.max_constraint_multiplier(&self.qps.plain.z) > self.settings.max_multiplier
            }
            QpStatus::Infeasible | QpStatus::Failed(_) => true,
            QpStatus::Unbounded => false,
        };
        if elastic {
            // Without the active-row term: its ρ ≫ ν would turn the exact ℓ₁
            // penalty into a quadratic one and unbound the multipliers.
            if rho > 0.0 {
                (rho, delta) = (0.0, 0.0);
                self.positive_hessian(exact);
            }
            status = self.elastic_qp(rho);
        }
        if status != QpStatus::Solved {
            let msg = format!("the QP solver failed at iteration {iteration} ({status:?})");
            return Break(Stop::numerical(msg));
        }
        let (lay, point) = (&self.lay, &self.point);
        let qp = self.qps.get(lay, elastic);
        let d = qp.x[..lay.n].to_vec();
        self.z.copy_from_slice(&qp.z[..lay.n_rows]);
        lay.unshift_multipliers(&point.jac, &d, &self.b, &self.active, rho, &mut self.z);
        lay.update_active(&self.z, &qp.s[..lay.n_rows], &mut self.next_active);
        Continue(Step {
            d,
            elastic,
            rho,
            delta,
            qp_iterations: qp.iterations,
        })
    }

    /// Solves the elastic QP `min … + ν Σ(p + m + t)` s.t. `g + J d = p − m`,
    /// `h + J d ≤ t`, extending this iteration's QP data by the elastic
    /// variables.
    fn elastic_qp(&mut self, rho: f64) -> QpStatus {
        let (lay, point, settings) = (&self.lay, &self.point, self.settings);
        let n_el = lay.n_elastic();
        let qp = self.qps.get(lay, true);
        let p_values = &mut self.p_values;
        p_values.extend(std::iter::repeat_n(settings.regularization, n_el));
        let (a_values, b) = (&mut self.a_values, &mut self.b);
        lay.a_and_b(&point.x, &point.c, &point.jac, true, a_values, b);
        lay.shifted_gradient(&point.grad, &point.jac, b, &self.active, rho, &mut self.q);
        self.q
            .extend(std::iter::repeat_n(settings.elastic_penalty, n_el));
        qp.solve(p_values, &self.q, a_values, b)
    }

    /// Moves to the accepted trial point, then (quasi-Newton) updates each
    /// element's block with the new multipliers.
    fn advance(&mut self, nlp: &mut impl Nlp, iteration: usize) -> ControlFlow<Stop> {
        let lay = &self.lay;
        let next = Point::evaluate(nlp, &self.trial, lay.jac.len());
        if !next.is_finite() {
            let msg = format!("the model evaluates to NaN or ∞ at iteration {iteration}");
            return Break(Stop::numerical(msg));
        }
        if !self.have_exact {
            let (point, z) = (&self.point, &self.z);
            lay.element_gradients(&point.grad, &point.jac, z, &mut self.grads_old);
            lay.element_gradients(&next.grad, &next.jac, z, &mut self.grads_new);
            for (e, el) in lay.elements.iter().enumerate() {
                let s: Vec<f64> = el.vars.iter().map(|&v| next.x[v] - point.x[v]).collect();
                let y: Vec<f64> = self.grads_new[e]
                    .iter()
                    .zip(&self.grads_old[e])
                    .map(|(a, b)| a - b)
                    .collect();
                self.bfgs[e].update(&s, &y);
            }
        }
        self.point = next;
        std::mem::swap(&mut self.active, &mut self.next_active);
        Continue(())
    }
}

/// `‖v‖∞`.
fn max_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}
