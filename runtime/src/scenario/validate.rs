//! Checking a scenario against its model ([`Scenario::resolve`]): every
//! problem found is collected, placed at its key path in the file.

use super::diagnostic::{Diagnostic, ScenarioError};
use super::key_path::{as_written, span_of};
use super::{BoundaryState, Origin, Scenario, Torque};
use crate::model::{Model, Parameters, state_parts};
use crate::ocp::check::{self, PER_COORDINATE, Problem, Report, STATE_PARTS};
use crate::ocp::{OcpSpec, holding_torques};
use toml::de::DeTable;

impl Scenario {
    /// Applies the scenario to `model` and checks it, giving the nominal OCP.
    ///
    /// Sets the `[parameters]` overrides on the model's current parameters,
    /// resolves `"gravity-holding"` torques as `u = −h(θ, 0)` (w = 0,
    /// [`holding_torques`]), and checks — by the checks of
    /// [`OcpSpec::validate`] — that every vector has NQ entries, every bound
    /// is non-empty, the time bounds are positive and finite, `intervals`
    /// and `steps_per_interval` are ≥ 1, so is `mpc.replan_every`,
    /// `initial_time` and every entry of a non-empty `starts` lie within
    /// `bounds.time`, the fixed entries of both boundary states lie within
    /// the θ, θ̇ and u bounds, and a boundary state without free entries
    /// satisfies the model's smooth constraint pieces `c(s, 0) ≤ 0`.
    /// Whether `model` is the model the scenario names is the caller's
    /// business.
    ///
    /// On error the model's parameters are left as they were, and every
    /// problem found is reported.
    pub fn resolve<M: Model>(&self, model: &mut M) -> Result<OcpSpec, ScenarioError> {
        let saved = model.params().clone();
        let result = self.resolve_unrestored(model);
        if result.is_err() {
            *model.params_mut() = saved;
        }
        result
    }

    /// An error at the key path `field` (`model`, `bounds.theta[1]`),
    /// placed at its value in the file or at its nearest parent written
    /// there (a renamed key named and placed as the file writes it): for
    /// what the caller checks itself, such as whether the model is one it
    /// knows.
    pub fn error_at(&self, field: &str, message: impl Into<String>) -> Diagnostic {
        let mut errors = Errors::new(self.origin.as_ref());
        errors.at_value(field.into(), message.into());
        errors.found.remove(0)
    }

    fn resolve_unrestored<M: Model>(&self, model: &mut M) -> Result<OcpSpec, ScenarioError> {
        let mut errors = Errors::new(self.origin.as_ref());
        let nq = model.nq();
        let parts = state_parts(model);
        let (n_theta, n_theta_dot) = (parts[0].len(), parts[1].len());

        for (name, &value) in &self.parameters {
            let field = format!("parameters.{name}");
            if !value.is_finite() {
                errors.report(field, Problem::NotFinite(value));
            } else if !model.params_mut().set_by_name(name, value) {
                let names = model.params().names();
                let known = match names.is_empty() {
                    true => "none".to_owned(),
                    false => names.join(", "),
                };
                errors.at_key(
                    field,
                    format!(
                        "the model {} has no parameter `{name}` (its parameters: {known})",
                        model.name()
                    ),
                );
            }
        }

        for (name, state) in [("initial", &self.initial), ("target", &self.target)] {
            let entries = |errors: &mut Errors, part: &str, x: &[Option<f64>], n: usize| {
                check::entries(errors, &format!("{name}.{part}"), x, n, PER_COORDINATE)
            };
            entries(&mut errors, "theta", &state.theta, n_theta);
            if let Some(theta_dot) = &state.theta_dot {
                entries(&mut errors, "theta_dot", theta_dot, n_theta_dot);
            }
            match &state.u {
                Torque::Values(u) => entries(&mut errors, "u", u, nq),
                Torque::GravityHolding if !model.mechanical() => errors.at_value(
                    format!("{name}.u"),
                    format!(
                        "\"gravity-holding\" needs a mechanism, but {} has explicit \
                         dynamics: give u as a list",
                        model.name()
                    ),
                ),
                Torque::GravityHolding => {}
            }
        }

        let b = &self.bounds;
        check::bounds(&mut errors, "bounds.theta", &b.theta, n_theta);
        if let Some(theta_dot) = &b.theta_dot {
            check::bounds(&mut errors, "bounds.theta_dot", theta_dot, n_theta_dot);
        }
        check::bounds(&mut errors, "bounds.u", &b.u, nq);
        check::bounds(&mut errors, "bounds.v", &b.v, nq);
        check::time_bounds(&mut errors, "bounds.time", b.time);

        let tr = &self.transcription;
        let (intervals, steps) = (
            "transcription.intervals",
            "transcription.steps_per_interval",
        );
        check::at_least_one(&mut errors, intervals, tr.intervals, "interval");
        check::at_least_one(&mut errors, steps, tr.steps_per_interval, "step");
        let initial_time =
            (tr.initial_time).unwrap_or_else(|| OcpSpec::default_initial_time(b.time));
        let given = tr
            .initial_time
            .map(|t| ("transcription.initial_time".to_owned(), t));
        let listed = (tr.starts.iter().flatten().enumerate())
            .map(|(i, &t)| (format!("transcription.starts[{i}]"), t));
        for (field, t) in given.into_iter().chain(listed) {
            check::within(&mut errors, field, (t, None), "bounds.time", b.time);
        }
        let replan_every = self.mpc.replan_every;
        let between = "interval between re-plans";
        check::at_least_one(&mut errors, "mpc.replan_every", replan_every, between);
        let (rho, finite) = (self.mpc.soft_penalty, |v: f64| {
            (0.0..f64::INFINITY).contains(&v)
        });
        check::needs(&mut errors, "mpc.soft_penalty", rho, finite, "0 ≤ ρ < inf");
        if let Some(starts) = &tr.starts {
            let field = "transcription.starts";
            check::at_least_one(&mut errors, field, starts.len(), "initial time");
        }
        errors.finish()?;

        let theta_dot = b
            .theta_dot
            .clone()
            .unwrap_or_else(|| vec![(f64::NEG_INFINITY, f64::INFINITY); n_theta_dot]);
        let initial = errors.boundary_state(model, "initial", &self.initial);
        let target = errors.boundary_state(model, "target", &self.target);
        errors.finish()?;
        for (name, state, s) in [
            ("initial", &self.initial, &initial),
            ("target", &self.target, &target),
        ] {
            let origin = |block: usize| match (STATE_PARTS[block], &state.u, &state.theta_dot) {
                ("u", Torque::GravityHolding, _) => Some("gravity-holding"),
                ("theta_dot", _, None) => Some("the default"),
                _ => None,
            };
            let bounds = [&b.theta[..], &theta_dot, &b.u];
            check::state_within(&mut errors, name, s, bounds, "bounds.", origin);
            let fixed: Option<Vec<f64>> = s.iter().copied().collect();
            if let Some(s) = fixed {
                check::constraints_hold(&mut errors, model, name, &s);
            }
        }
        errors.finish()?;

        Ok(OcpSpec {
            initial,
            target,
            theta: b.theta.clone(),
            theta_dot,
            u: b.u.clone(),
            v: b.v.clone(),
            time: b.time,
            intervals: tr.intervals,
            steps_per_interval: tr.steps_per_interval,
            path_constraints: tr.path_constraints,
            initial_time,
            backoffs: None,
        })
    }
}

/// The problems found so far, placed in the scenario's text.
pub(super) struct Errors<'a> {
    origin: Option<&'a Origin>,
    table: Option<DeTable<'a>>,
    found: Vec<Diagnostic>,
}

impl<'a> Errors<'a> {
    pub(super) fn new(origin: Option<&'a Origin>) -> Self {
        let table = origin
            .and_then(|o| DeTable::parse(&o.text).ok())
            .map(|t| t.into_inner());
        Self {
            origin,
            table,
            found: Vec::new(),
        }
    }

    fn push(&mut self, field: String, message: String, key: bool) {
        // A renamed key is named as the file writes it, and placed there.
        let field = match &self.table {
            Some(t) => as_written(t, &field),
            None => field,
        };
        let span = self.table.as_ref().and_then(|t| span_of(t, &field, key));
        self.found
            .push(Diagnostic::new(self.origin, field, message, span));
    }

    /// An error pointing at the field's value (or its nearest written parent).
    pub(super) fn at_value(&mut self, field: String, message: String) {
        self.push(field, message, false);
    }

    /// An error pointing at the field's key.
    fn at_key(&mut self, field: String, message: String) {
        self.push(field, message, true);
    }

    /// `s = (θ, θ̇, u)` of a boundary state whose lengths have been checked
    /// (`None`: free); a gravity-holding u needs every θ fixed (and a
    /// mechanism, checked before).
    fn boundary_state<M: Model>(
        &mut self,
        model: &M,
        name: &str,
        state: &BoundaryState,
    ) -> Vec<Option<f64>> {
        let [theta, velocities, u] = state_parts(model);
        let mut s = vec![Some(0.0); model.ns()];
        s[theta].copy_from_slice(&state.theta);
        if let Some(theta_dot) = &state.theta_dot {
            s[velocities].copy_from_slice(theta_dot);
        }
        match &state.u {
            Torque::GravityHolding => match state.theta.iter().position(Option::is_none) {
                Some(i) => self.at_value(
                    format!("{name}.u"),
                    format!(
                        "\"gravity-holding\" needs every θ fixed, but {name}.theta[{i}] is free"
                    ),
                ),
                None => {
                    let theta: Vec<f64> = state.theta.iter().flatten().copied().collect();
                    for (entry, h) in s[u].iter_mut().zip(holding_torques(model, &theta)) {
                        *entry = Some(h);
                    }
                }
            },
            Torque::Values(values) => s[u].copy_from_slice(values),
        }
        s
    }

    pub(super) fn finish(&mut self) -> Result<(), ScenarioError> {
        if self.found.is_empty() {
            Ok(())
        } else {
            Err(ScenarioError::Invalid(std::mem::take(&mut self.found)))
        }
    }
}

impl Report for Errors<'_> {
    /// Places a shared check's problem at its field's value.
    fn report(&mut self, field: String, problem: Problem) {
        self.at_value(field, problem.to_string());
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::MINIMAL;
    use super::*;

    #[test]
    fn shared_checks_are_placed_in_the_file() {
        let text = MINIMAL.replace("[[-3.0, 3.0], [-3.0, 3.0]]", "[[-inf, inf], [nan, 3.0]]");
        let s = Scenario::from_toml_str(&text, "s.toml").unwrap();
        let mut errors = Errors::new(s.origin.as_ref());
        check::bounds(&mut errors, "bounds.theta", &s.bounds.theta, 2);
        let found: Vec<_> = (errors.found.iter())
            .map(|d| (d.field.as_str(), d.message.as_str(), d.location))
            .collect();
        assert_eq!(
            found,
            [(
                "bounds.theta[1]",
                "a bound must not be NaN: [NaN, 3]",
                Some((14, 23))
            )]
        );
    }
}
