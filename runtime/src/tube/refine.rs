//! The robust OCP (14) started from a zero-order solution: K, λ, κ become
//! variables again, and Ω follows the solution in an outer loop.
//!
//! The zero-order solution is a feasible point of (14) up to the RK4 error
//! between the tube's substeps and the OCP's steps, so SQP starts nearly
//! feasible and lowers T from there, with Ω the zero-order tube's. Each
//! outer iteration then checks the law SQP returns on its own tube
//! ([`super::verify`]), takes Ω from that tube and solves (14) again from
//! the last point. It stops at a KKT point of (14) whose law passes on its
//! own tube (Ω is then consistent), or when the outer iterations run out,
//! and returns the passing law of lowest T (else the last law): SQP moves the tube
//! away from the one its Ω was computed on, so a few SQP iterations per
//! outer iteration keep every law close to a valid Ω.

use super::propagate::{IntervalFeedback, Tube};
use super::transcription::{RobustSpec, TubeShooting};
use super::verify::{Verdict, verify};
use super::zero_order::{ZeroOrder, ZeroOrderSettings};
use crate::Model;
use crate::ocp::{OcpSpec, piece_scales};
use crate::sqp::{self, IterationLog, SqpResult, SqpSettings, SqpStatus};

/// How (14) is solved from a zero-order solution.
#[derive(Clone, Debug, PartialEq)]
pub struct RefineSettings {
    /// Bound on each scaled gain entry `|K̃ᵢⱼ|`.
    pub gain_bound: f64,
    /// Outer iterations (solves of (14) with Ω recomputed between them).
    pub omega_iterations: usize,
    /// [`RobustSpec::margin`].
    pub margin: f64,
    /// The SQP of each solve.
    pub sqp: SqpSettings,
}

/// One outer iteration: a solve of (14) and the check of its law.
#[derive(Clone, Debug, PartialEq)]
pub struct OmegaIteration {
    /// Outer iteration number (0-based).
    pub iteration: usize,
    /// T of the solve (s).
    pub time: f64,
    /// Its SQP iterations.
    pub sqp_iterations: usize,
    /// Its KKT residual.
    pub kkt_residual: f64,
    /// The law on its own tube (`None`: the tube diverged).
    pub verdict: Option<Verdict>,
}

/// The outcome of [`refine`].
#[derive(Clone, Debug, PartialEq)]
pub struct Refined {
    /// The last SQP result (T at [`TubeShooting::t`] of its problem).
    pub result: SqpResult,
    /// Its final time (s).
    pub time: f64,
    /// Its law.
    pub law: Vec<IntervalFeedback>,
    /// Its λ and κ per interval.
    pub rates: Vec<(f64, f64)>,
    /// The law's own tube (`None`: it has none).
    pub tube: Option<Tube>,
    /// That tube's verdict.
    pub verdict: Option<Verdict>,
    /// Every outer iteration.
    pub iterations: Vec<OmegaIteration>,
    /// Why the last law has no tube, when it has none.
    pub message: String,
}

/// Solves (14) for `spec` with `settings` from `start` (a solved
/// zero-order result of both). `log` sees every SQP iteration, `outer`
/// every outer one. `None` if `start` has no tube.
pub fn refine<M: Model>(
    model: &M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
    start: &ZeroOrder,
    refine: &RefineSettings,
    mut log: impl FnMut(&IterationLog),
    mut outer: impl FnMut(&OmegaIteration),
) -> Option<Refined> {
    let tube = start.tube.as_ref()?;
    let mut nominal = spec.clone();
    nominal.backoffs = None;
    let robust = RobustSpec {
        nominal,
        disturbance: settings.disturbance.clone(),
        terminal: settings.terminal.clone(),
        epsilon: settings.initial_shape[0],
        gain_bound: refine.gain_bound,
        lambda: settings.lambda,
        kappa: settings.kappa,
        margin: refine.margin,
    };
    let mut nlp = TubeShooting::new(model, robust, &piece_scales(model));
    nlp.set_omega(tube, &start.law);
    nlp.warm_start(tube, &start.law, start.nominal.time);
    let mut iterations = Vec::new();
    let mut best: Option<Refined> = None;
    let mut last = None;
    for iteration in 0..refine.omega_iterations.max(1) {
        let result = sqp::solve(&mut nlp, &refine.sqp, &mut log);
        let (law, rates) = nlp.law(&result.x);
        let time = result.x[nlp.t()];
        let s0 = &result.x[nlp.x(0)..nlp.x(0) + model.ns()];
        let checked = verify(model, spec, settings, s0, time, &law, Some(rates.clone()));
        let entry = OmegaIteration {
            iteration,
            time,
            sqp_iterations: result.iterations,
            kkt_residual: result.kkt_residual,
            verdict: checked.as_ref().ok().map(|c| c.verdict),
        };
        outer(&entry);
        iterations.push(entry);
        let (tube, verdict, message) = match checked {
            Ok(c) => (Some(c.tube), Some(c.verdict), String::new()),
            Err(message) => (None, None, message),
        };
        let passes = verdict.is_some_and(|v| v.passes());
        let converged = result.status == SqpStatus::Solved;
        if let Some(tube) = &tube {
            nlp.set_omega(tube, &law);
            nlp.set_guess(&result.x);
        }
        let refined = Refined {
            result,
            time,
            law,
            rates,
            tube,
            verdict,
            iterations: Vec::new(),
            message,
        };
        // Without a tube there is no new Ω: the next solve would be this one.
        let done = (passes && converged) || refined.tube.is_none();
        if passes
            && best
                .as_ref()
                .is_none_or(|b: &Refined| refined.time < b.time)
        {
            best = Some(refined.clone());
        }
        last = Some(refined);
        if done {
            break;
        }
    }
    // Every passing law is a valid robust law: the one of lowest T.
    let chosen = best.or(last).expect("one outer iteration ran");
    Some(Refined {
        iterations,
        ..chosen
    })
}
