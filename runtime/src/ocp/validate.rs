//! Checking an [`OcpSpec`] before it is solved: every field against the
//! model, by the checks the scenario files use ([`super::check`]).

use super::check::{self, PER_COORDINATE, SpecError};
use super::problem::{OcpSpec, PathConstraints};
use crate::Model;
use crate::model::state_parts;

impl OcpSpec {
    /// Every problem of the spec for `model`, in field order: each state
    /// of `NS` finite entries (or free), every bound non-empty with as
    /// many as its part of the state has ([`state_parts`]) and `NQ` of v, `0 < time.0 ≤ time.1 < ∞`, at least one interval and one
    /// step, `initial_time` within `time`, backoffs of the transcription's
    /// sizes; then the fixed entries of both boundary states within their
    /// bounds and, where path constraints are imposed, a boundary state
    /// without free entries satisfying the pieces `c(s, 0) ≤ 0`. Empty
    /// when the spec can be solved.
    pub fn problems<M: Model>(&self, model: &M) -> Vec<SpecError> {
        let mut found = Vec::new();
        let parts = state_parts(model);
        let states = [("initial", &self.initial), ("target", &self.target)];
        for (name, s) in states {
            let what = "entries (one per state component)";
            if check::length(&mut found, name, s.len(), model.ns(), what) {
                for (part, range) in check::STATE_PARTS.iter().zip(&parts) {
                    let part_entries = &s[range.clone()];
                    let field = format!("{name}.{part}");
                    let n = range.len();
                    check::entries(&mut found, &field, part_entries, n, PER_COORDINATE);
                }
            }
        }
        let kinds = [
            ("theta", &self.theta, parts[0].len()),
            ("theta_dot", &self.theta_dot, parts[1].len()),
            ("u", &self.u, model.nq()),
            ("v", &self.v, model.nq()),
        ];
        for (field, bounds, n) in kinds {
            check::bounds(&mut found, field, bounds, n);
        }
        check::time_bounds(&mut found, "time", self.time);
        check::at_least_one(&mut found, "intervals", self.intervals, "interval");
        check::at_least_one(
            &mut found,
            "steps_per_interval",
            self.steps_per_interval,
            "step",
        );
        let initial_time = (self.initial_time, None);
        check::within(
            &mut found,
            "initial_time".into(),
            initial_time,
            "time",
            self.time,
        );
        if let Some(b) = &self.backoffs {
            let samples = (
                self.intervals * self.steps_per_interval + 1,
                "rows (one per sample)",
            );
            let intervals = (self.intervals, "rows (one per interval)");
            let sizes = [
                (
                    "backoffs.pieces",
                    &b.pieces,
                    samples,
                    model.piece_names().len(),
                ),
                ("backoffs.states", &b.states, samples, model.ns()),
                ("backoffs.inputs", &b.inputs, intervals, model.nq()),
            ];
            for (field, rows, (n, rows_are), width) in sizes {
                check::rows(&mut found, field, rows, (n, width), (rows_are, "entries"));
            }
        }
        if !found.is_empty() {
            return found;
        }
        for (name, s) in states {
            let bounds = [&self.theta[..], &self.theta_dot, &self.u];
            check::state_within(&mut found, name, s, bounds, "", |_| None);
            let fixed: Option<Vec<f64>> = s.iter().copied().collect();
            if let Some(s) = fixed
                && self.path_constraints != PathConstraints::Off
            {
                check::constraints_hold(&mut found, model, name, &s);
            }
        }
        found
    }

    /// `Ok` if the spec can be solved for `model`, else its first problem
    /// ([`OcpSpec::problems`] lists them all).
    pub fn validate<M: Model>(&self, model: &M) -> Result<(), SpecError> {
        SpecError::first(self.problems(model))
    }
}
