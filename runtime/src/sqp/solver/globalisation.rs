//! Globalisation of the SQP step: the filter line search with a
//! second-order correction, and feasibility restoration where the filter
//! accepts no step of the QP.

use super::{Sqp, Step, Stop};
use crate::nlp::Nlp;
use crate::sqp::SqpStatus;
use crate::sqp::filter::{GAMMA_THETA, StepKind};
use crate::sqp::layout::Layout;
use crate::sqp::qp::QpStatus;
use crate::sqp::restoration::{Restoration, restoration_step};
use std::ops::ControlFlow::{self, Break, Continue};

impl Sqp<'_> {
    /// The filter line search: backtracking from the full step (after one
    /// second-order correction of it) until the filter accepts a trial point.
    /// The accepted α, with the point in `trial`; `None` if it accepts none,
    /// or if the elastic QP predicts no reduction of the violation (either ν
    /// is too small against ∇φ or x is a stationary point of the violation:
    /// restoration tells which).
    pub(super) fn line_search(
        &mut self,
        nlp: &mut impl Nlp,
        step: &Step,
        l1: f64,
        linf: f64,
    ) -> Option<f64> {
        let settings = self.settings;
        let (lay, point) = (&self.lay, &self.point);
        let stalled = step.elastic
            && linf > settings.feasibility_tolerance
            && !Layout::reduces_violation(
                l1,
                lay.linearised_violation(&point.c, &point.jac, &step.d),
            );
        if stalled {
            return None;
        }
        let here = (point.phi, l1);
        let slope = dot(&point.grad, &step.d);
        let full = self.try_step(nlp, &step.d, 1.0);
        let mut verdict = self.filter.accepts(here, slope, 1.0, full);
        if verdict.is_none() && full.1 >= l1 {
            verdict = self.second_order_correction(nlp, step, here, slope);
        }
        let mut alpha = 1.0;
        while verdict.is_none() {
            alpha *= 0.5;
            if alpha < settings.min_step {
                break;
            }
            let values = self.try_step(nlp, &step.d, alpha);
            verdict = self.filter.accepts(here, slope, alpha, values);
        }
        if verdict == Some(StepKind::Feasibility) {
            self.filter.augment(here);
        }
        verdict.map(|_| alpha)
    }

    /// Second-order correction against the Maratos effect (the full step
    /// raised the violation): the QP re-solved with the linearisation
    /// shifted to hit `c(x + d)` (in `trial_c`), and the filter's verdict on
    /// its full step.
    fn second_order_correction(
        &mut self,
        nlp: &mut impl Nlp,
        step: &Step,
        here: (f64, f64),
        slope: f64,
    ) -> Option<StepKind> {
        let (lay, point) = (&self.lay, &self.point);
        for (idx, &(r, col)) in lay.jac.iter().enumerate() {
            self.trial_c[r] -= point.jac[idx] * step.d[col];
        }
        for (r, &cv) in self.trial_c.iter().enumerate() {
            self.b[lay.qp_row(r)] = -cv;
        }
        lay.shifted_gradient(
            &point.grad,
            &point.jac,
            &self.b,
            &self.active,
            step.rho,
            &mut self.q,
        );
        let qp = self.qps.get(lay, step.elastic);
        if qp.solve(&self.p_values, &self.q, &self.a_values, &self.b) != QpStatus::Solved {
            return None;
        }
        let corrected = qp.x[..lay.n].to_vec();
        let values = self.try_step(nlp, &corrected, 1.0);
        self.filter.accepts(here, slope, 1.0, values)
    }

    /// Feasibility restoration: a step that only reduces the violation, to
    /// a point the filter (now holding this iterate) admits; its α, with the
    /// point in `trial`.
    pub(super) fn restore(
        &mut self,
        nlp: &mut impl Nlp,
        iteration: usize,
        l1: f64,
        linf: f64,
    ) -> ControlFlow<Stop, (f64, Restoration)> {
        let settings = self.settings;
        let qp = self.qps.get(&self.lay, true);
        let step = match restoration_step(&self.lay, qp, &self.point, settings) {
            Ok(step) => step,
            Err(status) => {
                return Break(Stop::numerical(format!(
                    "the QP solver failed in feasibility restoration at iteration {iteration} ({status:?})"
                )));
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
            let message = format!(
                "no step reduces the constraint violation {linf:.3e} (iteration {iteration}): {what}"
            );
            return Break(Stop { status, message });
        };
        self.filter.augment((self.point.phi, l1));
        let mut alpha = 1.0;
        while alpha >= settings.min_step {
            let (phi, theta) = self.try_step(nlp, &step.d, alpha);
            if theta <= (1.0 - GAMMA_THETA) * l1 && self.filter.admits((phi, theta)) {
                return Continue((alpha, step));
            }
            alpha *= 0.5;
        }
        Break(Stop::numerical(format!(
            "feasibility restoration found no step that reduces the violation {linf:.3e} \
             (iteration {iteration})"
        )))
    }

    /// φ and the ℓ₁ violation at the trial point `x + α step` (clamped into
    /// the bounds), which is left in `trial` with its constraints in `trial_c`.
    pub(super) fn try_step(&mut self, nlp: &mut impl Nlp, step: &[f64], alpha: f64) -> (f64, f64) {
        let (lay, x) = (&self.lay, &self.point.x);
        for i in 0..lay.n {
            self.trial[i] = (x[i] + alpha * step[i]).clamp(lay.lb[i], lay.ub[i]);
        }
        let phi = nlp.objective(&self.trial, &mut self.trial_grad);
        nlp.constraints(&self.trial, &mut self.trial_c, None);
        (phi, lay.violation(&self.trial_c).0)
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
