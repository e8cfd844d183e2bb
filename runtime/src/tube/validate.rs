//! Checking the zero-order scheme's settings before a solve, by the checks
//! of [`crate::ocp::check`]; a scenario's `[robust]` table places the same
//! problems at its keys.

use super::zero_order::ZeroOrderSettings;
use crate::Model;
use crate::ocp::check::{self, Report, SpecError};

impl ZeroOrderSettings {
    /// Every problem of the settings for `model`, in field order: Q_w
    /// (nw × nw), Q(0) and Q_T (ns × ns) symmetric positive definite,
    /// `0 ≤ β < ∞`, at least one substep and one iteration, rate bounds
    /// `0 < lo ≤ hi < ∞`, positive weights of the sizes the model needs,
    /// `0 < fraction ≤ 1`, `0 ≤ margin < ∞`, `0 < time_tolerance < ∞`.
    /// Empty when the scheme can run.
    pub fn problems<M: Model>(&self, model: &M) -> Vec<SpecError> {
        let mut found = Vec::new();
        self.report(model, &mut found, |field| Some(field.to_owned()));
        found
    }

    /// Reports the problems of [`Self::problems`] into `r`, each under
    /// `name(field)`; a field `name` maps to `None` is not checked.
    pub(crate) fn report<M: Model>(
        &self,
        model: &M,
        r: &mut impl Report,
        name: impl Fn(&'static str) -> Option<String>,
    ) {
        let (ns, nq) = (model.ns(), model.nq());
        let positive_finite = |v: f64| v > 0.0 && v.is_finite();
        let non_negative_finite = |v: f64| v >= 0.0 && v.is_finite();
        let fraction = |v: f64| v > 0.0 && v <= 1.0;
        let matrices = [
            ("disturbance", &self.disturbance, model.nw()),
            ("initial_shape", &self.initial_shape, ns),
            ("terminal", &self.terminal, ns),
        ];
        for (field, m, n) in matrices {
            name(field).inspect(|f| check::spd(r, f, m, n));
        }
        name("inflation")
            .inspect(|f| check::needs(r, f, self.inflation, non_negative_finite, "0 ≤ β < inf"));
        name("substeps").inspect(|f| check::at_least_one(r, f, self.substeps, "step"));
        let weights = [
            ("trace_weights", &self.trace_weights, ns),
            ("lqr.state", &self.lqr.state, ns),
            ("lqr.input", &self.lqr.input, nq),
            ("lqr.terminal", &self.lqr.terminal, ns),
        ];
        for (field, w, n) in weights {
            name(field).inspect(|f| check::positive(r, f, w, n));
        }
        for (field, bounds) in [("lambda", self.lambda), ("kappa", self.kappa)] {
            name(field).inspect(|f| check::rate_bounds(r, f, bounds));
        }
        name("input_fraction")
            .inspect(|f| check::needs(r, f, self.input_fraction, fraction, "0 < fraction ≤ 1"));
        name("margin")
            .inspect(|f| check::needs(r, f, self.margin, non_negative_finite, "0 ≤ margin < inf"));
        name("time_tolerance").inspect(|f| {
            let needs = "0 < tolerance < inf";
            check::needs(r, f, self.time_tolerance, positive_finite, needs)
        });
        name("max_iterations")
            .inspect(|f| check::at_least_one(r, f, self.max_iterations, "iteration"));
    }
}
