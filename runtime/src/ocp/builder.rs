//! A checked construction of an [`OcpSpec`] in Rust: the boundary states
//! and bounds, the transcription's defaults, validated against the model.

use super::check::{Problem, Report, SpecError};
use super::problem::{Bound, OcpSpec, PathConstraints};
use crate::Model;
use crate::model::state_parts;

/// The parts of an [`OcpSpec`] given so far ([`OcpSpec::builder`]); its
/// [`build`](OcpBuilder::build) checks them against a model.
///
/// `initial`, `target` and the bounds of θ, u and v have no default; θ̇
/// is unbounded unless bounded, and the rest defaults as in a scenario
/// file: T ∈ [`OcpSpec::DEFAULT_TIME`], [`OcpSpec::DEFAULT_INTERVALS`]
/// intervals of [`OcpSpec::DEFAULT_STEPS_PER_INTERVAL`] RK4 steps, path
/// constraints at the nodes, the guess of T from
/// [`OcpSpec::default_initial_time`].
#[derive(Clone, Debug, PartialEq)]
pub struct OcpBuilder {
    initial: Option<Vec<Option<f64>>>,
    target: Option<Vec<Option<f64>>>,
    theta: Option<Vec<Bound>>,
    theta_dot: Option<Vec<Bound>>,
    u: Option<Vec<Bound>>,
    v: Option<Vec<Bound>>,
    time: Bound,
    intervals: usize,
    steps_per_interval: usize,
    path_constraints: PathConstraints,
    initial_time: Option<f64>,
}

/// A boundary state's entries: numbers, or `None` for free.
fn state(s: impl IntoIterator<Item = impl Into<Option<f64>>>) -> Option<Vec<Option<f64>>> {
    Some(s.into_iter().map(Into::into).collect())
}

/// `value`, or a [`Problem::Missing`] (and nothing) if not given.
fn given<T>(missing: &mut Vec<SpecError>, field: &str, value: Option<Vec<T>>) -> Vec<T> {
    if value.is_none() {
        missing.report(field.into(), Problem::Missing);
    }
    value.unwrap_or_default()
}

impl OcpSpec {
    /// An empty [`OcpBuilder`].
    pub fn builder() -> OcpBuilder {
        OcpBuilder {
            initial: None,
            target: None,
            theta: None,
            theta_dot: None,
            u: None,
            v: None,
            time: OcpSpec::DEFAULT_TIME,
            intervals: OcpSpec::DEFAULT_INTERVALS,
            steps_per_interval: OcpSpec::DEFAULT_STEPS_PER_INTERVAL,
            path_constraints: PathConstraints::default(),
            initial_time: None,
        }
    }
}

impl OcpBuilder {
    /// s₀ = (θ, θ̇, u), NS entries: numbers, or `None` for free
    /// (e.g. [`at_rest`](super::at_rest)).
    pub fn initial(mut self, s: impl IntoIterator<Item = impl Into<Option<f64>>>) -> Self {
        self.initial = state(s);
        self
    }

    /// s_T, as [`initial`](OcpBuilder::initial).
    pub fn target(mut self, s: impl IntoIterator<Item = impl Into<Option<f64>>>) -> Self {
        self.target = state(s);
        self
    }

    /// Bounds `[lo, hi]` of each θᵢ (NQ; ±∞ allowed).
    pub fn theta(mut self, bounds: impl Into<Vec<Bound>>) -> Self {
        self.theta = Some(bounds.into());
        self
    }

    /// Bounds of each θ̇ᵢ (default: unbounded).
    pub fn theta_dot(mut self, bounds: impl Into<Vec<Bound>>) -> Self {
        self.theta_dot = Some(bounds.into());
        self
    }

    /// Bounds of each torque uᵢ.
    pub fn u(mut self, bounds: impl Into<Vec<Bound>>) -> Self {
        self.u = Some(bounds.into());
        self
    }

    /// Bounds of each control vᵢ = u̇ᵢ.
    pub fn v(mut self, bounds: impl Into<Vec<Bound>>) -> Self {
        self.v = Some(bounds.into());
        self
    }

    /// Bounds of the final time T (s).
    pub fn time(mut self, bound: Bound) -> Self {
        self.time = bound;
        self
    }

    /// N control intervals (v is constant on each).
    pub fn intervals(mut self, intervals: usize) -> Self {
        self.intervals = intervals;
        self
    }

    /// RK4 steps per interval.
    pub fn steps_per_interval(mut self, steps: usize) -> Self {
        self.steps_per_interval = steps;
        self
    }

    /// Where the path constraints are imposed.
    pub fn path_constraints(mut self, where_: PathConstraints) -> Self {
        self.path_constraints = where_;
        self
    }

    /// The guess of T (s) the solver starts from.
    pub fn initial_time(mut self, time: f64) -> Self {
        self.initial_time = Some(time);
        self
    }

    /// The spec, if every field without a default is given and
    /// [`OcpSpec::validate`] accepts it for `model`; else the first
    /// problem, naming its field.
    pub fn build<M: Model>(self, model: &M) -> Result<OcpSpec, SpecError> {
        let mut missing = Vec::new();
        let initial = given(&mut missing, "initial", self.initial);
        let target = given(&mut missing, "target", self.target);
        let theta = given(&mut missing, "theta", self.theta);
        let u = given(&mut missing, "u", self.u);
        let v = given(&mut missing, "v", self.v);
        SpecError::first(missing)?;
        let free = (f64::NEG_INFINITY, f64::INFINITY);
        let spec = OcpSpec {
            initial,
            target,
            theta,
            theta_dot: (self.theta_dot).unwrap_or_else(|| vec![free; state_parts(model)[1].len()]),
            u,
            v,
            time: self.time,
            intervals: self.intervals,
            steps_per_interval: self.steps_per_interval,
            path_constraints: self.path_constraints,
            initial_time: (self.initial_time)
                .unwrap_or_else(|| OcpSpec::default_initial_time(self.time)),
            backoffs: None,
        };
        spec.validate(model)?;
        Ok(spec)
    }
}
