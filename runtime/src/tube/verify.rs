//! A robust solution checked on its own tube.
//!
//! The robust OCP (14) integrates the tube with one RK4 step per sample and
//! with Ω fixed from an earlier tube, so its answer — a law
//! `µ = v_ref + K(s − q)` with λ, κ per interval and a final time — is checked
//! apart from it: the tube of that law is integrated again with the
//! scenario's RK4 substeps and with Ω bounded on that tube itself
//! ([`super::propagate`]'s predictor–corrector), and the law passes when
//! - `check ≤` [`CHECK_TOLERANCE`]: every path constraint tightened by that
//!   tube holds at every sample (at the tube's centres, under the law's
//!   `v_ref`) and, with its rise ([`super::between`]), between them;
//! - `terminal ≤ 1`: the tube ends inside `E(s_T, Q_T)`, its centre's
//!   offset from s_T included ([`terminal_ratio`]);
//! - `containment ≤ 1`: every step's tube lies inside the one its Ω was
//!   computed on.

use super::propagate::{IntervalFeedback, Tube};
use super::zero_order::{ZeroOrderSettings, check, terminal_ratio, tube_backoffs, tube_of};
use crate::Model;
use crate::ocp::{Backoffs, OcpSpec};

/// A solution of (14) lies on its active rows, so its own tube meets them
/// only up to the solver's feasibility and the integrators' difference:
/// this fraction of a constraint's range (45 mPa of the glass's 45 kPa,
/// 5 µrad of a 5 rad joint range) is accepted.
pub const CHECK_TOLERANCE: f64 = 1e-6;

/// The three measures of a law on its own tube (each passes at ≤ 1, the
/// check at ≤ [`CHECK_TOLERANCE`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Verdict {
    /// Largest tightened path constraint, as a fraction of its range.
    pub check: f64,
    /// [`terminal_ratio`]: `λ_max(Q_T^{-1/2} Q(T) Q_T^{-1/2})` when the
    /// centre ends at s_T.
    pub terminal: f64,
    /// Largest containment of a step's tube in its Ω's tube.
    pub containment: f64,
}

impl Verdict {
    /// Whether the law holds its tube and the tube every constraint.
    pub fn passes(&self) -> bool {
        self.check <= CHECK_TOLERANCE && self.terminal <= 1.0 && self.containment <= 1.0
    }
}

/// A law's own tube, the backoffs it needs at every sample
/// ([`tube_backoffs`]) and the verdict.
#[derive(Clone, Debug)]
pub struct Checked {
    /// The tube.
    pub tube: Tube,
    /// Its backoffs, rises included.
    pub backoffs: Backoffs,
    /// The law on it.
    pub verdict: Verdict,
}

/// The tube of `law` (λ, κ per interval: `rates`, or by the trace rule) from
/// `E(s0, Q(0))` over `time`, and its verdict; or why there is no tube (it
/// diverges, or the bounder fails on it).
pub fn verify<M: Model>(
    model: &M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
    s0: &[f64],
    time: f64,
    law: &[IntervalFeedback],
    rates: Option<Vec<(f64, f64)>>,
) -> Result<Checked, String> {
    let tube = tube_of(model, spec, settings, s0, time, law, rates, None)?;
    let backoffs = tube_backoffs(model, spec, &tube, law);
    let v_ref: Vec<Vec<f64>> = law.iter().map(|interval| interval.v_ref.clone()).collect();
    let verdict = Verdict {
        check: check(model, spec, &tube.q, &v_ref, &backoffs),
        terminal: terminal_ratio(&tube, &settings.terminal, &spec.target),
        containment: tube.containment,
    };
    Ok(Checked {
        tube,
        backoffs,
        verdict,
    })
}
