//! Shrinking-horizon time-optimal MPC on the nominal OCP (7).
//!
//! The plan has N intervals of equal length T/N. At the start of interval k the
//! OCP is solved again from the measured state, on the N − k intervals left
//! (T free, the same target and constraints, soft as below;
//! [`super::replan`]). Between
//! re-plans the plan's v is applied open loop. A re-solve that makes no
//! plan keeps the old one and the decision says why; with fewer intervals
//! than [`NominalMpc::min_intervals`] left (too few controls to meet the
//! target) the plan runs out open loop.
//!
//! Re-solves have soft path rows and target ([`NominalMpc::soft_penalty`],
//! [`MultipleShooting::soften`]). Noise pushes the state of a time-optimal
//! plan, which rides its constraints and its bounds on v, where the rows
//! and the target can hold only at a steep price in T, or not at all; a
//! hard re-solve's linearised problems are then inconsistent, and it ends
//! in elastic and restoration steps, often with no plan. A soft re-solve's
//! QPs stay consistent, and its plan weighs path excess and target miss
//! (each reported in the decision when above [`FEASIBLE_VIOLATION`]) against
//! T at the price ρ. The next re-plan starts from the state that plan
//! reaches, so a miss is corrected while intervals are left to re-plan.
//!
//! [`MultipleShooting::soften`]: crate::ocp::MultipleShooting::soften

use super::replan::{FEASIBLE_VIOLATION, Plan, replan_settings, resolve, timed};
use super::{Controller, Decision, Law};
use crate::Model;
use crate::ocp::{NominalSolution, OcpSpec};
use crate::sqp::SqpSettings;

/// The nominal MPC of one maneuver (clone it for another run).
pub struct NominalMpc<'m, M: Model> {
    model: &'m M,
    spec: OcpSpec,
    plan: Plan,
    /// The plan's next interval.
    next: usize,
    /// Pieces applied since the last re-solve.
    since: usize,
    /// Fewest intervals left on which a re-solve is tried.
    pub min_intervals: usize,
    /// Re-solve every this many intervals (≥ 1).
    pub replan_every: usize,
    /// The settings of the re-solves.
    pub settings: SqpSettings,
    /// The penalty ρ of the re-solves' soft rows per unit of a row (a
    /// fraction of its bound), [`MultipleShooting::soften`](crate::ocp::MultipleShooting::soften) (`None`, or a ρ
    /// that is not positive: hard rows).
    pub soft_penalty: Option<f64>,
}

/// The default [`NominalMpc::soft_penalty`], in seconds per unit of a row:
/// above the multipliers of the case study's optimum, so that its hard
/// optimum is the soft one (`tests/tests/soft_rows.rs`), and not much
/// larger: a large ρ on the target makes about as few plans under noise as
/// hard rows (bench/README.md, "Re-plans under noise").
pub const SOFT_PENALTY: f64 = 100.0;

// Not derived: that would ask `M: Clone`, and the model is borrowed.
impl<M: Model> Clone for NominalMpc<'_, M> {
    fn clone(&self) -> Self {
        NominalMpc {
            model: self.model,
            spec: self.spec.clone(),
            plan: self.plan.clone(),
            settings: self.settings.clone(),
            ..*self
        }
    }
}

impl<'m, M: Model> NominalMpc<'m, M> {
    /// The MPC of `spec` (its constant back-offs, if any, are dropped: they
    /// are per sample of the first plan), starting from its solution
    /// `first`; re-solves use `settings` with the limits of
    /// `replan`. `min_intervals` defaults to the fewest intervals
    /// whose controls and T can meet NS terminal equalities, ⌈(NS − 1)/NQ⌉.
    pub fn new(
        model: &'m M,
        spec: &OcpSpec,
        settings: &SqpSettings,
        first: &NominalSolution,
    ) -> Self {
        NominalMpc {
            model,
            spec: OcpSpec {
                backoffs: None,
                ..spec.clone()
            },
            plan: Plan::of(first),
            next: 0,
            since: 0,
            min_intervals: (model.ns() - 1).div_ceil(model.nq()),
            replan_every: 1,
            settings: replan_settings(settings),
            soft_penalty: Some(SOFT_PENALTY),
        }
    }
}

impl<M: Model> Controller for NominalMpc<'_, M> {
    fn decide(&mut self, t: f64, s: &[f64]) -> Decision {
        let left = self.plan.intervals() - self.next;
        let mut decision = Decision {
            law: Law {
                start: t,
                end: t,
                v_ref: vec![0.0; self.model.nq()],
                gain: Vec::new(),
                centre: Vec::new(),
                samples: self.spec.steps_per_interval,
                inverse_shapes: Vec::new(),
            },
            replanned: false,
            status: None,
            message: String::new(),
            solve_seconds: 0.0,
            arrival: self.plan.arrival(),
        };
        if left == 0 {
            return decision;
        }
        // The first plan was solved from s₀ itself.
        let due = t > self.plan.start && self.since >= self.replan_every;
        if due && left >= self.min_intervals {
            let tail = self.plan.tail_spec(&self.spec, self.next, s, None);
            let (model, settings) = (self.model, &self.settings);
            let soft = self.soft_penalty.filter(|rho| *rho > 0.0);
            let (plan, next) = (&self.plan, self.next);
            let mut slacks = (0.0, 0.0);
            let replanned = timed(&mut decision, t, || {
                let (status, (plan, largest)) =
                    resolve(model, plan, next, t, tail, soft, settings)?;
                slacks = largest;
                Ok((status, plan))
            });
            let (excess, miss) = slacks;
            if excess.max(miss) > FEASIBLE_VIOLATION {
                decision.message = format!(
                    "re-plan at t = {t:.6} s (soft rows) exceeds a path constraint by {excess:.2e} \
                     of its bound and misses the target by {miss:.2e} of a bound's width"
                );
            }
            self.since = 0;
            if let Some(plan) = replanned {
                self.plan = plan;
                self.next = 0;
                decision.arrival = self.plan.arrival();
            }
        }
        let k = self.next;
        decision.law.end = self.plan.interval_end(k);
        decision.law.v_ref = self.plan.v[k].clone();
        self.next += 1;
        self.since += 1;
        decision
    }
}
