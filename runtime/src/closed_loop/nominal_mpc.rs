//! Shrinking-horizon time-optimal MPC on the nominal OCP (7).
//!
//! The plan has N pieces of equal length T/N. At the start of piece k the
//! OCP is solved again from the measured state, on the N − k pieces left
//! (T free, the same target and constraints), warm-started at the old
//! plan's tail. Without noise that tail is already a KKT point of the new
//! problem: (7)'s objective depends on T alone, so its stationarity
//! conditions in s and v are homogeneous in the multipliers, and the tail's
//! multipliers, scaled to meet the one in T, satisfy them; the closed loop
//! then follows the first plan. The re-solve starts from that tail and its
//! multipliers, so scaled, and its first step already has the exact Hessian. Between re-plans the plan's v is applied
//! open loop.
//!
//! A re-solve runs a limited number of SQP iterations, with a looser
//! feasibility tolerance than a cold solve ([`NominalMpc::settings`]). Its
//! last iterate replaces the plan if it is feasible (violation ≤
//! [`FEASIBLE_VIOLATION`]), whether or not it is a KKT point: a feasible
//! plan from the measured state is a better open-loop control than the old
//! plan, made for another state, and the decision reports the status. Else
//! the old plan is kept and the decision says why; with fewer pieces than
//! [`NominalMpc::min_pieces`] left (too few controls to meet the target)
//! the plan runs out open loop.

use super::{Controller, Decision, Law};
use crate::Model;
use crate::ocp::{Guess, MultipleShooting, NominalSolution, OcpSpec};
use crate::sqp::{self, SqpSettings, SqpStatus};
use std::time::Instant;

/// Largest constraint violation of a re-solve's last iterate that still
/// makes a plan (the RK4 model itself is not more accurate).
pub const FEASIBLE_VIOLATION: f64 = 1e-6;
/// The re-solves' iteration limit (the plant does not wait).
const REPLAN_ITERATIONS: usize = 30;

/// A plan: node states, controls and duration from a start time, and the
/// multipliers of the problem it solved (N pieces).
#[derive(Clone, Debug, PartialEq)]
struct Plan {
    start: f64,
    s: Vec<Vec<f64>>,
    v: Vec<Vec<f64>>,
    time: f64,
    multipliers: Vec<f64>,
}

impl Plan {
    fn pieces(&self) -> usize {
        self.v.len()
    }

    fn piece_end(&self, k: usize) -> f64 {
        self.start + self.time * (k + 1) as f64 / self.pieces() as f64
    }
}

/// The nominal MPC of one maneuver (clone it for another run).
pub struct NominalMpc<'m, M: Model> {
    model: &'m M,
    spec: OcpSpec,
    plan: Plan,
    /// The plan's next piece.
    next: usize,
    /// Pieces applied since the last re-solve.
    since: usize,
    /// Fewest pieces left on which a re-solve is tried.
    pub min_pieces: usize,
    /// Re-solve every this many pieces (≥ 1).
    pub replan_every: usize,
    /// The settings of the re-solves.
    pub settings: SqpSettings,
}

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
    /// `first`; re-solves use `settings` with the limits above. `min_pieces` defaults to the
    /// fewest pieces whose controls and T can meet NS terminal equalities,
    /// ⌈(NS − 1)/NQ⌉.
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
            plan: Plan {
                start: 0.0,
                s: first.node_s.clone(),
                v: first.node_v.clone(),
                time: first.time,
                multipliers: first.multipliers.clone(),
            },
            next: 0,
            since: 0,
            min_pieces: (M::NS - 1).div_ceil(M::NQ),
            replan_every: 1,
            settings: SqpSettings {
                feasibility_tolerance: FEASIBLE_VIOLATION,
                max_iterations: REPLAN_ITERATIONS,
                ..settings.clone()
            },
        }
    }

    /// Re-solves from state s at time t on the pieces the plan has left;
    /// the new plan and how its solve ended, or why it makes none.
    fn resolve(&self, t: f64, s: &[f64]) -> Result<(SqpStatus, Plan), (SqpStatus, String)> {
        let old = &self.plan;
        let left = old.pieces() - self.next;
        let remaining = old.time * left as f64 / old.pieces() as f64;
        let (lo, hi) = self.spec.time;
        let on = |pieces: usize, initial: Vec<Option<f64>>| OcpSpec {
            initial,
            pieces,
            time: (lo * pieces as f64 / self.spec.pieces as f64, hi),
            initial_time: old.time,
            ..self.spec.clone()
        };
        let spec = OcpSpec {
            initial_time: remaining,
            ..on(left, s.iter().map(|&x| Some(x)).collect())
        };
        let mut nodes = vec![s.to_vec()];
        nodes.extend_from_slice(&old.s[self.next + 1..]);
        let guess = Guess::new(
            &spec,
            M::NS,
            M::NQ,
            nodes,
            old.v[self.next..].to_vec(),
            remaining.clamp(spec.time.0, spec.time.1),
        )
        .map_err(|e| (SqpStatus::NumericalError, format!("the warm start: {e}")))?;
        // The old plan's problem, to carry its multipliers over.
        let old_initial = old.s[0].iter().map(|&x| Some(x)).collect();
        let multipliers = MultipleShooting::new(self.model, on(old.pieces(), old_initial))
            .tail_multipliers(&old.multipliers, self.next);
        let mut nlp = MultipleShooting::new(self.model, spec);
        nlp.warm_start(guess);
        nlp.warm_start_multipliers(&multipliers);
        let result = sqp::solve(&mut nlp, &self.settings, |_| {});
        if result.constraint_violation > FEASIBLE_VIOLATION {
            return Err((result.status, result.message));
        }
        let (s, v, time) = nlp.unpack(&result.x);
        Ok((
            result.status,
            Plan {
                start: t,
                s,
                v,
                time,
                multipliers: result.multipliers,
            },
        ))
    }
}

impl<M: Model> Controller for NominalMpc<'_, M> {
    fn decide(&mut self, t: f64, s: &[f64]) -> Decision {
        let left = self.plan.pieces() - self.next;
        let mut decision = Decision {
            law: Law {
                start: t,
                end: t,
                v_ref: vec![0.0; M::NQ],
                gain: Vec::new(),
                centre: Vec::new(),
                samples: self.spec.steps_per_piece,
                inverse_shapes: Vec::new(),
            },
            replanned: false,
            status: None,
            message: String::new(),
            solve_seconds: 0.0,
            arrival: self.plan.start + self.plan.time,
        };
        if left == 0 {
            return decision;
        }
        // The first plan was solved from s₀ itself.
        let due = t > self.plan.start && self.since >= self.replan_every;
        if due && left >= self.min_pieces {
            let clock = Instant::now();
            let outcome = self.resolve(t, s);
            decision.solve_seconds = clock.elapsed().as_secs_f64();
            self.since = 0;
            match outcome {
                Ok((status, plan)) => {
                    decision.status = Some(status);
                    decision.replanned = true;
                    self.plan = plan;
                    self.next = 0;
                    decision.arrival = self.plan.start + self.plan.time;
                }
                Err((status, message)) => {
                    decision.status = Some(status);
                    decision.message =
                        format!("re-plan at t = {t:.6} s kept the last plan: {message}");
                }
            }
        }
        let k = self.next;
        decision.law.end = self.plan.piece_end(k);
        decision.law.v_ref = self.plan.v[k].clone();
        self.next += 1;
        self.since += 1;
        decision
    }
}
