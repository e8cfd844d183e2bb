//! Checking a scenario against its model ([`Scenario::resolve`]): every
//! problem found is collected, placed at its key path in the file.

use super::diagnostic::{Diagnostic, ScenarioError};
use super::key_path::span_of;
use super::{BoundaryState, Origin, Scenario, Torque};
use crate::model::{Model, Parameters};
use crate::ocp::{Bound, OcpSpec};
use toml::de::DeTable;

impl Scenario {
    /// Applies the scenario to `model` and checks it, giving the nominal OCP.
    ///
    /// Sets the `[parameters]` overrides on the model's current parameters,
    /// resolves `"gravity-holding"` torques as `u = −h(θ, 0)` (w = 0), and
    /// checks that every vector has NQ entries, every bound is non-empty, the
    /// time bounds are positive and finite, `pieces` and `steps_per_piece`
    /// are ≥ 1, so is `mpc.replan_every`, `initial_time` and every entry of a non-empty `starts` lie
    /// within `bounds.time`, the fixed entries of both boundary states lie
    /// within the θ, θ̇ and u bounds, and a boundary state without free
    /// entries satisfies the model's smooth constraint pieces `c(s, 0) ≤ 0`.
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
    /// there: for what the caller checks itself, such as whether the model
    /// is one it knows.
    pub fn error_at(&self, field: &str, message: impl Into<String>) -> Diagnostic {
        let mut errors = Errors::new(self.origin.as_ref());
        errors.at_value(field.into(), message.into());
        errors.found.remove(0)
    }

    fn resolve_unrestored<M: Model>(&self, model: &mut M) -> Result<OcpSpec, ScenarioError> {
        let mut errors = Errors::new(self.origin.as_ref());
        let nq = M::NQ;
        assert_eq!(M::NS, 3 * nq, "a model's state is (θ, θ̇, u)");

        for (name, &value) in &self.parameters {
            let field = format!("parameters.{name}");
            if !value.is_finite() {
                errors.at_value(field, format!("must be a finite number, got {value}"));
            } else if !model.params_mut().set_by_name(name, value) {
                let known = <M::Params as Parameters>::NAMES.join(", ");
                errors.at_key(
                    field,
                    format!(
                        "the model {} has no parameter `{name}` (its parameters: {known})",
                        M::NAME
                    ),
                );
            }
        }

        for (name, state) in [("initial", &self.initial), ("target", &self.target)] {
            errors.values(&format!("{name}.theta"), &state.theta, nq);
            if let Some(theta_dot) = &state.theta_dot {
                errors.values(&format!("{name}.theta_dot"), theta_dot, nq);
            }
            if let Torque::Values(u) = &state.u {
                errors.values(&format!("{name}.u"), u, nq);
            }
        }

        let b = &self.bounds;
        errors.bounds("bounds.theta", &b.theta, nq);
        if let Some(theta_dot) = &b.theta_dot {
            errors.bounds("bounds.theta_dot", theta_dot, nq);
        }
        errors.bounds("bounds.u", &b.u, nq);
        errors.bounds("bounds.v", &b.v, nq);
        let (t_lo, t_hi) = b.time;
        if !(t_lo > 0.0 && t_lo <= t_hi && t_hi.is_finite()) {
            errors.at_value(
                "bounds.time".into(),
                format!("the final time needs 0 < lo ≤ hi < inf, got [{t_lo}, {t_hi}]"),
            );
        }

        let tr = &self.transcription;
        if tr.pieces < 1 {
            errors.at_value(
                "transcription.pieces".into(),
                "needs at least 1 piece, got 0".into(),
            );
        }
        if tr.steps_per_piece < 1 {
            errors.at_value(
                "transcription.steps_per_piece".into(),
                "needs at least 1 step, got 0".into(),
            );
        }
        let initial_time = tr.initial_time.unwrap_or(1.0_f64.max(t_lo).min(t_hi));
        let given = tr
            .initial_time
            .map(|t| ("transcription.initial_time".to_owned(), t));
        let listed = (tr.starts.iter().flatten().enumerate())
            .map(|(i, &t)| (format!("transcription.starts[{i}]"), t));
        for (field, t) in given.into_iter().chain(listed) {
            if !(t_lo <= t && t <= t_hi) {
                errors.at_value(
                    field,
                    format!("{t} is outside bounds.time = [{t_lo}, {t_hi}]"),
                );
            }
        }
        if self.mpc.replan_every < 1 {
            errors.at_value(
                "mpc.replan_every".into(),
                "needs at least 1 piece between re-plans, got 0".into(),
            );
        }
        if tr.starts.as_ref().is_some_and(Vec::is_empty) {
            errors.at_value(
                "transcription.starts".into(),
                "needs at least one initial time, got none".into(),
            );
        }
        errors.finish()?;

        let theta_dot = b
            .theta_dot
            .clone()
            .unwrap_or_else(|| vec![(f64::NEG_INFINITY, f64::INFINITY); nq]);
        let initial = errors.boundary_state(model, "initial", &self.initial);
        let target = errors.boundary_state(model, "target", &self.target);
        errors.finish()?;
        for (name, state, s) in [
            ("initial", &self.initial, &initial),
            ("target", &self.target, &target),
        ] {
            let parts = [("theta", &b.theta), ("theta_dot", &theta_dot), ("u", &b.u)];
            for (block, (part, bounds)) in parts.into_iter().enumerate() {
                for (i, &(lo, hi)) in bounds.iter().enumerate() {
                    let Some(x) = s[block * nq + i] else { continue };
                    if !(lo <= x && x <= hi) {
                        let how = match (part, &state.u, &state.theta_dot) {
                            ("u", Torque::GravityHolding, _) => {
                                format!("{} (gravity-holding)", num(x))
                            }
                            ("theta_dot", _, None) => format!("{x} (the default)"),
                            _ => format!("{x}"),
                        };
                        errors.at_value(
                            format!("{name}.{part}[{i}]"),
                            format!("{how} is outside bounds.{part}[{i}] = [{lo}, {hi}]"),
                        );
                    }
                }
            }
            let fixed: Option<Vec<f64>> = s.iter().copied().collect();
            if let Some(s) = fixed {
                errors.constraints(model, name, &s);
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
            pieces: tr.pieces,
            steps_per_piece: tr.steps_per_piece,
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

    fn len(&mut self, field: &str, len: usize, nq: usize, what: &str) -> bool {
        if len != nq {
            self.at_value(
                field.into(),
                format!("needs {nq} {what} (one per coordinate), got {len}"),
            );
        }
        len == nq
    }

    fn values(&mut self, field: &str, x: &[Option<f64>], nq: usize) {
        if self.len(field, x.len(), nq, "entries") {
            for (i, x) in x.iter().enumerate() {
                if let Some(x) = x
                    && !x.is_finite()
                {
                    self.at_value(
                        format!("{field}[{i}]"),
                        format!("must be a finite number, got {x}"),
                    );
                }
            }
        }
    }

    fn bounds(&mut self, field: &str, bounds: &[Bound], nq: usize) {
        if self.len(field, bounds.len(), nq, "bounds") {
            for (i, &(lo, hi)) in bounds.iter().enumerate() {
                let problem = if lo.is_nan() || hi.is_nan() {
                    format!("a bound must not be NaN: [{lo}, {hi}]")
                } else if lo > hi {
                    format!("empty bound: lo = {lo} > hi = {hi}")
                } else if lo == f64::INFINITY || hi == f64::NEG_INFINITY {
                    format!("empty bound: [{lo}, {hi}]")
                } else {
                    continue;
                };
                self.at_value(format!("{field}[{i}]"), problem);
            }
        }
    }

    /// `s = (θ, θ̇, u)` of a boundary state whose lengths have been checked
    /// (`None`: free); a gravity-holding u needs every θ fixed.
    fn boundary_state<M: Model>(
        &mut self,
        model: &M,
        name: &str,
        state: &BoundaryState,
    ) -> Vec<Option<f64>> {
        let nq = M::NQ;
        let mut s = vec![Some(0.0); M::NS];
        s[..nq].copy_from_slice(&state.theta);
        if let Some(theta_dot) = &state.theta_dot {
            s[nq..2 * nq].copy_from_slice(theta_dot);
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
                    let mut at_rest = vec![0.0; M::NS];
                    for (x, theta) in at_rest.iter_mut().zip(&state.theta) {
                        *x = theta.unwrap_or_default();
                    }
                    let (w, mut h) = (vec![0.0; M::NW], vec![0.0; nq]);
                    model.bias(&at_rest, &w, &mut h);
                    for (u, h) in s[2 * nq..].iter_mut().zip(h) {
                        *u = Some(-h);
                    }
                }
            },
            Torque::Values(u) => s[2 * nq..].copy_from_slice(u),
        }
        s
    }

    /// Checks `c(s, 0) ≤ 0` for every smooth constraint piece.
    fn constraints<M: Model>(&mut self, model: &M, name: &str, s: &[f64]) {
        let w = vec![0.0; M::NW];
        let mut c = vec![0.0; M::CONSTRAINTS.len()];
        model.constraints(s, &w, &mut c);
        let (mut measure, mut bound) = (vec![0.0; M::MEASURES.len()], vec![0.0; M::MEASURES.len()]);
        model.measures(s, &w, &mut measure);
        model.bounds(s, &w, &mut bound);
        // The pieces `sigma_x[++]`, `sigma_x[+-]`, … of the constraint
        // `sigma_x` are adjacent: report each violated constraint once.
        let base = |k: usize| {
            M::CONSTRAINTS[k]
                .split('[')
                .next()
                .unwrap_or(M::CONSTRAINTS[k])
        };
        let pieces: Vec<usize> = (0..c.len()).collect();
        for group in pieces.chunk_by(|&a, &b| base(a) == base(b)) {
            let violated: Vec<String> = group
                .iter()
                .filter(|&&k| c[k] > 0.0 || c[k].is_nan())
                .map(|&k| format!("`{}` = {} > 0", M::CONSTRAINTS[k], num(c[k])))
                .collect();
            if violated.is_empty() {
                continue;
            }
            let constraint = base(group[0]);
            let detail = match M::MEASURES.iter().position(|m| *m == constraint) {
                Some(k) => format!(" ({constraint} = {} > {})", num(measure[k]), num(bound[k])),
                None => String::new(),
            };
            let violated = violated.join(" and ");
            self.at_value(
                name.into(),
                format!("the {name} state violates {violated}{detail}"),
            );
        }
    }

    pub(super) fn finish(&mut self) -> Result<(), ScenarioError> {
        if self.found.is_empty() {
            Ok(())
        } else {
            Err(ScenarioError::Invalid(std::mem::take(&mut self.found)))
        }
    }
}

/// A computed number, to 6 significant digits.
fn num(x: f64) -> String {
    let rounded: f64 = format!("{x:.5e}").parse().unwrap_or(x);
    if rounded == 0.0 || !rounded.is_finite() || (1e-4..1e9).contains(&rounded.abs()) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::MINIMAL;
    use super::*;

    #[test]
    fn nan_and_infinite_values_never_panic() {
        let text = MINIMAL
            .replace("[[-3.0, 3.0], [-3.0, 3.0]]", "[[-inf, inf], [nan, 3.0]]")
            .replace(
                "v = [[-20.0, 20.0], [-20.0, 20.0]]",
                "v = [[inf, inf], [-20.0, 20.0]]",
            );
        let s = Scenario::from_toml_str(&format!("{text}time = [nan, nan]\n"), "s.toml").unwrap();
        let mut errors = Errors::new(s.origin.as_ref());
        errors.bounds("bounds.theta", &s.bounds.theta, 2);
        errors.bounds("bounds.v", &s.bounds.v, 2);
        let found: Vec<_> = errors
            .found
            .iter()
            .map(|d| (d.field.as_str(), d.message.as_str()))
            .collect();
        assert_eq!(
            found,
            [
                ("bounds.theta[1]", "a bound must not be NaN: [NaN, 3]"),
                ("bounds.v[0]", "empty bound: [inf, inf]"),
            ]
        );
        assert!(s.bounds.time.0.is_nan());
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(num(31638.123456), "31638.1");
        assert_eq!(num(-4.699014525), "-4.69901");
        assert_eq!(num(1.5e-12), "1.5e-12");
        assert_eq!(num(0.0), "0");
    }
}
