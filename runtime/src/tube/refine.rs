//! The robust OCP (14) started from a zero-order solution: K, λ, κ become
//! variables again, Ω stays that of the zero-order tube.
//!
//! The zero-order solution is a feasible point of (14) up to the RK4 error
//! between the tube's substeps and the OCP's steps, so SQP starts nearly
//! feasible and lowers T from there. No outer Ω iteration follows yet: a
//! result is a point of (14) with the zero-order tube's Ω, not checked
//! against its own tube, and nothing calls it safe.

use super::transcription::{RobustSpec, TubeShooting};
use super::zero_order::{ZeroOrder, ZeroOrderSettings};
use crate::Model;
use crate::ocp::{OcpSpec, piece_scales};
use crate::sqp::{self, IterationLog, SqpResult, SqpSettings};

/// Runs SQP on (14) from `start` (a solved zero-order result of `spec` with
/// `settings`); `gain_bound` bounds each scaled gain `|K̃ᵢⱼ|`. Returns the
/// SQP result (T at [`TubeShooting::t`]) and the problem, for its layout.
/// `None` if `start` has no tube.
pub fn refine<'m, M: Model>(
    model: &'m M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
    start: &ZeroOrder,
    gain_bound: f64,
    sqp: &SqpSettings,
    log: impl FnMut(&IterationLog),
) -> Option<(SqpResult, TubeShooting<'m, M>)> {
    let tube = start.tube.as_ref()?;
    let mut nominal = spec.clone();
    nominal.backoffs = None;
    let robust = RobustSpec {
        nominal,
        disturbance: settings.disturbance.clone(),
        terminal: settings.terminal.clone(),
        epsilon: settings.initial_shape[0],
        gain_bound,
        lambda: settings.lambda,
        kappa: settings.kappa,
    };
    let mut nlp = TubeShooting::new(model, robust, &piece_scales(model));
    nlp.set_omega(tube);
    nlp.warm_start(tube, &start.law, start.nominal.time);
    let result = sqp::solve(&mut nlp, sqp, log);
    Some((result, nlp))
}
