//! The shrinking-horizon re-solve shared by the MPCs: the OCP (7), possibly
//! tightened by a tube's backoffs, solved again from a measured state on
//! the intervals a plan has left, warm-started at the plan's tail.
//!
//! The re-solve starts from the tail's nodes and controls without
//! multipliers. Its first QP has the quasi-Newton Hessian, whose short step
//! lands near the new problem's feasible set; that QP's multipliers then
//! give the exact Hessian. The old plan's multipliers, made for another
//! state, would give a poor first model of the new problem under noise
//! (bench/README.md, "Re-plans under noise").
//!
//! A re-solve runs at most [`REPLAN_ITERATIONS`] SQP iterations, with the
//! feasibility tolerance [`FEASIBLE_VIOLATION`] ([`replan_settings`]). Its
//! last iterate makes a plan if it is feasible, whether or not it is a KKT
//! point: a feasible plan from the measured state is a better control than
//! the old plan, made for another state.

use super::Decision;
use crate::Model;
use crate::ocp::{Backoffs, Guess, MultipleShooting, NominalSolution, OcpSpec};
use crate::sqp::{self, SqpSettings, SqpStatus};
use std::time::Instant;

/// Largest constraint violation of a re-solve's last iterate that still
/// makes a plan (the RK4 model itself is not more accurate).
pub const FEASIBLE_VIOLATION: f64 = 1e-6;
/// The re-solves' iteration limit (the plant does not wait).
const REPLAN_ITERATIONS: usize = 30;

/// How a re-plan ended: with its solve's status, a plan (and what comes
/// with it), or why it made none.
pub(super) type Replan<P> = Result<(SqpStatus, P), (SqpStatus, String)>;

/// The settings of a re-solve: `settings` with the limits above.
pub(super) fn replan_settings(settings: &SqpSettings) -> SqpSettings {
    SqpSettings {
        feasibility_tolerance: FEASIBLE_VIOLATION,
        max_iterations: REPLAN_ITERATIONS,
        ..settings.clone()
    }
}

/// A plan: node states, controls and duration from a start time (N
/// intervals).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Plan {
    pub start: f64,
    pub s: Vec<Vec<f64>>,
    pub v: Vec<Vec<f64>>,
    pub time: f64,
}

impl Plan {
    /// The plan of a solution, from time 0.
    pub fn of(solution: &NominalSolution) -> Plan {
        Plan {
            start: 0.0,
            s: solution.node_s.clone(),
            v: solution.node_v.clone(),
            time: solution.time,
        }
    }

    pub fn intervals(&self) -> usize {
        self.v.len()
    }

    /// The end of interval k (s, since the maneuver started).
    pub fn interval_end(&self, k: usize) -> f64 {
        self.start + self.time * (k + 1) as f64 / self.intervals() as f64
    }

    /// The plan's arrival time (s, since the maneuver started).
    pub fn arrival(&self) -> f64 {
        self.start + self.time
    }

    /// `spec` (the first plan's problem, without backoffs) on this plan's
    /// intervals `next..` from state s, tightened by `backoffs` if given (made
    /// for those intervals).
    pub fn tail_spec(
        &self,
        spec: &OcpSpec,
        next: usize,
        s: &[f64],
        backoffs: Option<Backoffs>,
    ) -> OcpSpec {
        let left = self.intervals() - next;
        let (lo, hi) = spec.time;
        OcpSpec {
            initial: s.iter().map(|&x| Some(x)).collect(),
            intervals: left,
            time: (lo * left as f64 / spec.intervals as f64, hi),
            initial_time: self.time * left as f64 / self.intervals() as f64,
            backoffs,
            ..spec.clone()
        }
    }
}

/// Re-solves `tail` (a [`Plan::tail_spec`] of `plan` from state s at its
/// interval `next`) at time t, with soft rows of penalty ρ if `soft` is
/// `Some(ρ)` ([`MultipleShooting::soften`]): the new plan, how its solve
/// ended and its largest slacks (path excess, target miss; 0 with hard
/// rows), or why it makes none.
pub(super) fn resolve<M: Model>(
    model: &M,
    plan: &Plan,
    next: usize,
    t: f64,
    tail: OcpSpec,
    soft: Option<f64>,
    settings: &SqpSettings,
) -> Replan<(Plan, (f64, f64))> {
    let mut nodes = vec![tail.initial.iter().map(|x| x.unwrap_or(0.0)).collect()];
    nodes.extend_from_slice(&plan.s[next + 1..]);
    let time = tail.initial_time.clamp(tail.time.0, tail.time.1);
    let guess = Guess::new(
        &tail,
        model.ns(),
        model.nq(),
        nodes,
        plan.v[next..].to_vec(),
        time,
    )
    .map_err(|e| (SqpStatus::NumericalError, format!("the warm start: {e}")))?;
    let mut nlp = MultipleShooting::new(model, tail);
    if let Some(penalty) = soft {
        nlp = nlp.soften(penalty);
    }
    nlp.warm_start(guess);
    let result = sqp::solve(&mut nlp, settings, |_| {});
    if result.constraint_violation > FEASIBLE_VIOLATION {
        return Err((result.status, result.message));
    }
    let (s, v, time) = nlp.unpack(&result.x);
    let plan = Plan {
        start: t,
        s,
        v,
        time,
    };
    Ok((result.status, (plan, nlp.largest_slacks(&result.x))))
}

/// Runs a re-plan at time t and records it in `decision` (its wall time,
/// status, and why it made no plan); the new plan, if any.
pub(super) fn timed<P>(
    decision: &mut Decision,
    t: f64,
    replan: impl FnOnce() -> Replan<P>,
) -> Option<P> {
    let clock = Instant::now();
    let outcome = replan();
    decision.solve_seconds = clock.elapsed().as_secs_f64();
    match outcome {
        Ok((status, plan)) => {
            decision.status = Some(status);
            decision.replanned = true;
            Some(plan)
        }
        Err((status, message)) => {
            decision.status = Some(status);
            decision.message = format!("re-plan at t = {t:.6} s kept the last plan: {message}");
            None
        }
    }
}
