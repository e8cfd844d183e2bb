//! Shrinking-horizon robust tube MPC.
//!
//! The plan is a tube of Theorem 1 with its law µ = v_ref + K(x − q(t)),
//! which keeps every state that starts in the tube inside it and every
//! constraint met, whatever w(t) ∈ W does. At the start of interval k the
//! measured state is therefore in the tube, and the MPC tries to do better
//! from there: it re-plans on the N − k intervals left from a tube that starts
//! at the measured state with `Q = εI`, far smaller than the old tube's
//! cross-section, so its constraints need smaller backoffs and T can drop.
//!
//! A re-plan is a few steps of the zero-order scheme
//! ([`crate::tube::zero_order`]), warm-started: the nominal OCP on the
//! intervals left, tightened by the old tube's backoffs (times
//! [`RobustMpc::first_backoffs`] and `1 + margin`) and solved from the old
//! plan's tail ([`super::replan`]); the LQR law
//! along its optimum; that law's own tube from `E(x, εI)`, with Ω bounded
//! on it ([`crate::tube::verify`]); then the same again, tightened by that
//! smaller tube. A new plan replaces the old one only if it
//! passes on its own tube (every tightened constraint, the tube ending in
//! `E(s_T, Q_T)`, the
//! containment) and arrives no later (up to rounding); otherwise the old
//! plan, still valid, goes on and the decision says why. So every law applied is one of a
//! verified tube that contains the state, and the closed loop keeps the
//! guarantee of the first tube while it can only gain time.

use super::replan::{Plan, Replan, replan_settings, resolve, timed};
use super::{Controller, Decision, TubeLaw};
use crate::Model;
use crate::ocp::{Backoffs, OcpSpec, resimulate};
use crate::rk4::Rk4;
use crate::sqp::SqpStatus;
use crate::tube::propagate::{IntervalFeedback, Tube};
use crate::tube::verify::{Verdict, verify};
use crate::tube::zero_order::{ZeroOrder, ZeroOrderSettings, ZeroOrderStatus};
use crate::tube::zero_order::{feedback_law, tube_backoffs};

/// A new plan that arrives later than the current one by no more than this
/// fraction counts as arriving at the same time: near the end a re-plan
/// reproduces the current plan, and only rounding tells them apart.
const SAME_ARRIVAL: f64 = 1e-12;

/// A verified plan: its centre's nodes, its law on each interval and the
/// backoffs its tube needs at every sample.
#[derive(Clone, Debug)]
struct TubePlan {
    centre: Plan,
    laws: TubeLaw,
    backoffs: Backoffs,
}

impl TubePlan {
    /// The plan of `tube` (times from `start`) around `centre`, with the
    /// backoffs the tube needs.
    fn new(
        spec: &OcpSpec,
        centre: Plan,
        mut tube: Tube,
        backoffs: Backoffs,
        law: &[IntervalFeedback],
    ) -> Option<TubePlan> {
        tube.t.iter_mut().for_each(|t| *t += centre.start);
        let laws = TubeLaw::new(&tube, law, spec.steps_per_interval)?;
        Some(TubePlan {
            centre,
            laws,
            backoffs,
        })
    }

    /// The backoffs of intervals `next..`, times `factor`.
    fn tail_backoffs(&self, next: usize, steps: usize, factor: f64) -> Backoffs {
        let scaled = |rows: &[Vec<f64>]| -> Vec<Vec<f64>> {
            rows.iter()
                .map(|r| r.iter().map(|v| v * factor).collect())
                .collect()
        };
        Backoffs {
            pieces: scaled(&self.backoffs.pieces[next * steps..]),
            states: scaled(&self.backoffs.states[next * steps..]),
            inputs: scaled(&self.backoffs.inputs[next..]),
        }
    }
}

/// The robust tube MPC of one maneuver (clone it for another run).
pub struct RobustMpc<'m, M: Model> {
    model: &'m M,
    spec: OcpSpec,
    settings: ZeroOrderSettings,
    plan: TubePlan,
    /// The plan's next interval.
    next: usize,
    /// Pieces applied since the last re-plan.
    since: usize,
    /// Fewest intervals left on which a re-plan is tried.
    pub min_intervals: usize,
    /// Re-plan every this many intervals (≥ 1).
    pub replan_every: usize,
    /// Zero-order steps per re-plan (≥ 1; `replan`).
    pub iterations: usize,
    /// The first step of a re-plan is tightened by the current tube's
    /// backoffs times this (and `1 + margin`): the new tube starts at
    /// `E(x, εI)`, smaller than the current tube, which grew from an
    /// earlier one, so the current backoffs overstate what it needs, and
    /// from a state that the noise pushed towards a bound the re-solve
    /// often fails with them. Any positive value keeps the guarantee,
    /// which comes from the verdict on the new plan's own tube, not from
    /// this guess (bench/README.md, "The first step of a robust re-plan").
    pub first_backoffs: f64,
}

// Not derived: that would ask `M: Clone`, and the model is borrowed.
impl<M: Model> Clone for RobustMpc<'_, M> {
    fn clone(&self) -> Self {
        RobustMpc {
            model: self.model,
            spec: self.spec.clone(),
            settings: self.settings.clone(),
            plan: self.plan.clone(),
            ..*self
        }
    }
}

impl<'m, M: Model> RobustMpc<'m, M> {
    /// The MPC of `spec` starting from its solved zero-order tube `first`
    /// (`settings` are that solve's: the re-plans use its bounder, LQR
    /// weights, margin and `Q(0)`, and its SQP settings with the limits of
    /// `replan`); `None` unless `first` is solved with a tube.
    /// `min_intervals` defaults to ⌈(NS − 1)/NQ⌉, as for the nominal MPC.
    pub fn new(
        model: &'m M,
        spec: &OcpSpec,
        settings: &ZeroOrderSettings,
        first: &ZeroOrder,
    ) -> Option<Self> {
        let tube = match (first.status, &first.tube) {
            (ZeroOrderStatus::Solved, Some(tube)) => tube.clone(),
            _ => return None,
        };
        let spec = OcpSpec {
            backoffs: None,
            ..spec.clone()
        };
        let backoffs = tube_backoffs(model, &spec, &tube, &first.law);
        let plan = TubePlan::new(&spec, Plan::of(&first.nominal), tube, backoffs, &first.law)?;
        Some(RobustMpc {
            model,
            spec,
            settings: ZeroOrderSettings {
                sqp: replan_settings(&settings.sqp),
                ..settings.clone()
            },
            plan,
            next: 0,
            since: 0,
            min_intervals: (model.ns() - 1).div_ceil(model.nq()),
            replan_every: 1,
            iterations: 2,
            first_backoffs: 0.9,
        })
    }

    /// A verified plan from state x at time t on the intervals left that
    /// arrives no later than the current one, and how its nominal solve
    /// ended; or why there is none. Runs up to [`Self::iterations`]
    /// zero-order steps: the first tightened by the current tube's
    /// backoffs times [`Self::first_backoffs`], each next by the tube of
    /// the one before.
    fn replan(&self, t: f64, x: &[f64]) -> Replan<TubePlan> {
        let steps = self.spec.steps_per_interval;
        let factor = 1.0 + self.settings.margin;
        let mut best: Option<(SqpStatus, TubePlan)> = None;
        let mut why = None;
        let (mut from, mut next) = (&self.plan, self.next);
        let mut last;
        let mut scale = self.first_backoffs;
        for _ in 0..self.iterations.max(1) {
            let backoffs = from.tail_backoffs(next, steps, scale * factor);
            let (status, (plan, verdict)) = match self.step(t, x, &from.centre, next, backoffs) {
                Ok(step) => step,
                Err(e) => return best.ok_or(e),
            };
            scale = 1.0;
            let arrival = best
                .as_ref()
                .map_or(self.plan.centre.arrival(), |(_, b)| b.centre.arrival());
            if !verdict.passes() {
                why = Some((
                    status,
                    format!(
                        "its law fails on its own tube: check {:.2e}, terminal {:.3}, containment {:.3}",
                        verdict.check, verdict.terminal, verdict.containment
                    ),
                ));
            } else if plan.centre.arrival() > arrival * (1.0 + SAME_ARRIVAL) {
                why = Some((
                    status,
                    format!(
                        "its tightened optimum arrives at {:.6} s, after {:.6} s",
                        plan.centre.arrival(),
                        arrival
                    ),
                ));
            } else {
                best = Some((status, plan.clone()));
            }
            last = plan;
            (from, next) = (&last, 0);
        }
        best.ok_or_else(|| why.expect("one step ran"))
    }

    /// One zero-order step from state x at time t: the OCP on the intervals
    /// `next..` of `from` tightened by `backoffs`, solved from `from`'s
    /// tail; the LQR law along its optimum; that law's tube from
    /// `E(x, εI)` and its verdict.
    fn step(
        &self,
        t: f64,
        x: &[f64],
        from: &Plan,
        next: usize,
        backoffs: Backoffs,
    ) -> Replan<(TubePlan, Verdict)> {
        let steps = self.spec.steps_per_interval;
        let tail = from.tail_spec(&self.spec, next, x, Some(backoffs));
        let settings = &self.settings;
        let (status, (centre, _)) =
            resolve(self.model, from, next, t, tail.clone(), None, &settings.sqp)?;
        let keep = |message: String| (status, message);
        let rk4 = Rk4 {
            steps,
            h: 1.0 / (centre.intervals() * steps) as f64,
        };
        let samples = resimulate(self.model, &rk4, x, &centre.v, centre.time).s;
        let law = feedback_law(
            self.model,
            &tail,
            &samples,
            &centre.v,
            centre.time,
            &settings.lqr,
        );
        let checked =
            verify(self.model, &tail, settings, x, centre.time, &law, None).map_err(keep)?;
        let plan = TubePlan::new(&tail, centre, checked.tube, checked.backoffs, &law)
            .ok_or_else(|| keep("its tube has a Q that is not positive definite".into()))?;
        Ok((status, (plan, checked.verdict)))
    }
}

impl<M: Model> Controller for RobustMpc<'_, M> {
    fn decide(&mut self, t: f64, s: &[f64]) -> Decision {
        let intervals = self.plan.centre.intervals();
        let mut decision = Decision {
            law: self
                .plan
                .laws
                .interval(self.next.min(intervals - 1))
                .clone(),
            replanned: false,
            status: None,
            message: String::new(),
            solve_seconds: 0.0,
            arrival: self.plan.centre.arrival(),
        };
        if self.next == intervals {
            // Past the arrival: nothing left to follow.
            decision.law.start = t;
            decision.law.end = t;
            return decision;
        }
        // The first plan was made from s₀ itself.
        let due = t > self.plan.centre.start && self.since >= self.replan_every;
        if due && intervals - self.next >= self.min_intervals {
            let replanned = timed(&mut decision, t, || self.replan(t, s));
            self.since = 0;
            if let Some(plan) = replanned {
                self.plan = plan;
                self.next = 0;
                decision.arrival = self.plan.centre.arrival();
            }
        }
        decision.law = self.plan.laws.interval(self.next).clone();
        self.next += 1;
        self.since += 1;
        decision
    }
}
