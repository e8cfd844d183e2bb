//! A controller for a real control loop: answers a measured state at any
//! time with a control, re-planning when the time passes the plan's next
//! interval.

use super::{Controller, Decision, Law};
use crate::Model;
use crate::dopri5::Dopri5;
use crate::sqp::SqpStatus;

/// The answer to one measurement.
#[derive(Clone, Debug, PartialEq)]
pub struct Answer {
    /// The control v to apply now (NQ; zeros once done).
    pub v: Vec<f64>,
    /// Whether a re-solve replaced the plan for this answer.
    pub replanned: bool,
    /// The status of the re-solve run for this answer (`None`: none ran).
    pub status: Option<SqpStatus>,
    /// Why a re-solve made no plan (empty otherwise).
    pub message: String,
    /// Planned arrival minus t (s; ≤ 0 once done).
    pub time_remaining: f64,
    /// Wall time of the re-solve (s; 0 without one).
    pub solve_seconds: f64,
    /// Whether the planned arrival has passed.
    pub done: bool,
}

/// A [`Controller`] driven by measurements `(t, s)` at times of the
/// caller's choosing (non-decreasing): between decisions the current law
/// `µ(t, s) = v_ref + K(s − q(t))` is evaluated, its reference q integrated
/// from the law's start up to t (incrementally: microseconds per answer).
pub struct Stream<'m, M: Model, C: Controller> {
    model: &'m M,
    controller: C,
    /// The current decision, and its reference at `reference_time`.
    current: Option<Decision>,
    reference: Vec<f64>,
    reference_time: f64,
    step: f64,
    integrator: Dopri5,
}

impl<'m, M: Model, C: Controller> Stream<'m, M, C> {
    /// Streams `controller` for `model`.
    pub fn new(model: &'m M, controller: C) -> Self {
        Stream {
            model,
            controller,
            current: None,
            reference: Vec::new(),
            reference_time: 0.0,
            step: 0.0,
            integrator: Dopri5::default(),
        }
    }

    /// The control for state s (NS) measured at time t (s since the
    /// maneuver started); asks the controller for a decision when t has
    /// passed the current law's end. `Err` if s has the wrong length or a
    /// value that is not finite, or t is not finite or earlier than the
    /// last answer's.
    pub fn answer(&mut self, t: f64, s: &[f64]) -> Result<Answer, String> {
        if s.len() != self.model.ns() {
            return Err(format!(
                "s has {} entries, the model needs {}",
                s.len(),
                self.model.ns()
            ));
        }
        if let Some(i) = s.iter().position(|x| !x.is_finite()) {
            return Err(format!("s[{i}] is not finite"));
        }
        if !t.is_finite() {
            return Err("t is not finite".into());
        }
        if self.current.is_some() && t < self.reference_time {
            return Err(format!(
                "t = {t} s is earlier than the last measurement, {} s",
                self.reference_time
            ));
        }
        let mut answer = Answer {
            v: vec![0.0; self.model.nq()],
            replanned: false,
            status: None,
            message: String::new(),
            time_remaining: 0.0,
            solve_seconds: 0.0,
            done: false,
        };
        let due = self.current.as_ref().is_none_or(|d| t >= d.law.end);
        if due {
            let d = self.controller.decide(t, s);
            answer.replanned = d.replanned;
            answer.status = d.status;
            answer.message = d.message.clone();
            answer.solve_seconds = d.solve_seconds;
            self.reference = d.law.centre.clone();
            self.reference_time = d.law.start;
            self.step = 0.0;
            self.current = Some(d);
        }
        let d = self.current.as_ref().expect("decided");
        answer.time_remaining = d.arrival - t;
        if t >= d.arrival || d.law.end <= d.law.start {
            answer.done = true;
            self.reference_time = t;
            return Ok(answer);
        }
        if d.law.is_feedback() {
            self.advance_reference(t)?;
        } else {
            self.reference_time = t;
        }
        let law: &Law = &self.current.as_ref().expect("decided").law;
        let q = if law.is_feedback() {
            &self.reference[..]
        } else {
            s
        };
        law.control(s, q, &mut answer.v);
        Ok(answer)
    }

    /// Integrates the current law's reference `q̇ = f(q, 0) + G v_ref` to t.
    fn advance_reference(&mut self, t: f64) -> Result<(), String> {
        if t <= self.reference_time {
            return Ok(());
        }
        let law = &self.current.as_ref().expect("decided").law;
        let (m, nq, n) = (self.model, self.model.nq(), self.model.ns());
        let w0 = vec![0.0; self.model.nw()];
        let rate = |_: f64, q: &[f64], out: &mut [f64]| {
            m.dynamics(q, &w0, out);
            for i in 0..nq {
                out[n - nq + i] += law.v_ref[i];
            }
        };
        let (t0, reference) = (self.reference_time, &mut self.reference);
        self.integrator
            .solve(t0, reference, t, &mut self.step, rate, |_, _| {})
            .map_err(|e| format!("the plan's reference: {e}"))?;
        self.reference_time = t;
        Ok(())
    }
}
