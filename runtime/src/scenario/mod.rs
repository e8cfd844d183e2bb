//! Scenario files: a problem instance in TOML, read at run time.
//!
//! A scenario names a built-in model, overrides some of its parameters and
//! states the nominal time-optimal OCP (docs/problems.md): the boundary states,
//! the bounds and the transcription. [`Scenario::from_toml_str`] and
//! [`Scenario::load`] parse it (every table denies unknown keys, so a typo is
//! an error, not a silently ignored line); [`Scenario::resolve`] applies it to
//! a model and checks it against the model, giving the [`OcpSpec`] the
//! solver consumes.
//!
//! ```toml
//! model = "youbot-glass"             # the CLI name of a built-in model
//! description = "…"                  # optional
//!
//! [initial]                          # s(0) = (θ, θ̇, u), NQ entries each
//! theta = [0.0, 0.0, 0.5]
//! theta_dot = [0.0, 0.0, 0.0]        # optional, default 0
//! u = "gravity-holding"              # u = −h(θ, 0), or a list like theta
//!
//! [target]                           # s(T), the same keys; an entry "free"
//! theta = [1.5707963267948966, 0.0, 1.5707963267948966]
//! theta_dot = ["free", "free", 0.0]  # leaves it to the solver, within bounds
//! u = "gravity-holding"
//!
//! [bounds]                           # one [lo, hi] per coordinate; ±inf allowed
//! theta = [[-2.95, 2.95], [-1.13, 1.57], [-2.88, 2.88]]
//! theta_dot = [[-5.0, 5.0], [-5.0, 5.0], [-5.0, 5.0]]   # optional, default unbounded
//! u = [[-10.0, 10.0], [-10.0, 10.0], [-1.0, 1.0]]
//! v = [[-20.0, 20.0], [-20.0, 20.0], [-20.0, 20.0]]
//! time = [0.05, 10.0]                # optional, this default
//!
//! [transcription]                    # optional, these defaults
//! pieces = 10                        # N piecewise-constant control pieces
//! integrator = "rk4"
//! steps_per_piece = 10
//! path_constraints = "nodes"         # nodes | steps (also after every RK4 step) | off
//! initial_time = 1.0                 # guess of T; default 1 s clamped into `time`
//! starts = [0.8, 1.5, 2.0]           # optional: the guesses of T of a multi-start
//!
//! [parameters]                       # optional: spec parameters by name
//! tau = 45e3
//! ```
//!
//! Errors name the file, line and column, the field as a key path
//! (`bounds.theta[1]`) and show the line with a caret under the offending
//! text:
//!
//! ```text
//! youbot_glass.toml:21:25: error: bounds.theta[1]: empty bound: lo = 1.57 > hi = -1.13
//!    |
//! 21 | theta = [[-2.95, 2.95], [1.57, -1.13], [-2.88, 2.88]]  # rad
//!    |                         ^^^^^^^^^^^^^
//! ```
//!
//! Sections for the robust tube and for MPC will be added as new tables; a
//! table the format does not know yet is an error today.
//!
//! ```
//! use vitrum::scenario::Scenario;
//! let scenario = Scenario::from_toml_str(vitrum_models::YOUBOT_GLASS_SCENARIO, "youbot_glass.toml")?;
//! let mut model = vitrum_models::YoubotGlass::default();
//! let ocp = scenario.resolve(&mut model)?;
//! assert_eq!((ocp.pieces, ocp.steps_per_piece), (10, 10));
//! let u2 = ocp.initial[7].unwrap(); // the gravity-holding u₂(0)
//! assert!((u2 - 4.699).abs() < 1e-3);
//! # Ok::<(), vitrum::scenario::ScenarioError>(())
//! ```

mod robust;

pub use robust::{BounderName, Matrix, RobustTable};

use crate::model::{Model, Parameters};
use crate::ocp::{Bound, OcpSpec, PathConstraints};
use serde::{Deserialize, Deserializer};
use std::collections::BTreeMap;
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::de::{DeTable, DeValue};

/// A scenario as written in its file (not yet checked against a model).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The CLI name of a built-in model (e.g. `youbot-glass`).
    pub model: String,
    /// A sentence for reports.
    #[serde(default)]
    pub description: Option<String>,
    /// The initial state s(0).
    pub initial: BoundaryState,
    /// The final state s(T).
    pub target: BoundaryState,
    /// Bounds on the state, the control and the final time.
    pub bounds: Bounds,
    /// How the OCP is discretised.
    #[serde(default)]
    pub transcription: Transcription,
    /// Overrides of the model's spec parameters, by name.
    #[serde(default)]
    pub parameters: BTreeMap<String, f64>,
    /// The robust problem's data (`vitrum robust`), if any.
    #[serde(default)]
    pub robust: Option<RobustTable>,
    /// The file and its text, to place errors found by [`Scenario::resolve`].
    #[serde(skip)]
    origin: Option<Origin>,
}

/// A boundary state `(θ, θ̇, u)`; an entry `None` (written `"free"`) is left
/// to the solver within its bounds.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundaryState {
    /// Joint angles θ (NQ).
    #[serde(deserialize_with = "entries")]
    pub theta: Vec<Option<f64>>,
    /// Joint velocities θ̇ (NQ); `None` for 0.
    #[serde(default, deserialize_with = "optional_entries")]
    pub theta_dot: Option<Vec<Option<f64>>>,
    /// Joint torques u.
    pub u: Torque,
}

/// The torque part u of a boundary state.
#[derive(Clone, Debug, PartialEq)]
pub enum Torque {
    /// `"gravity-holding"`: `u = −h(θ, θ̇ = 0)`, the torque that holds the pose
    /// at rest (`θ̈ = 0`).
    GravityHolding,
    /// Given values (NQ; `None` for free).
    Values(Vec<Option<f64>>),
}

/// Bounds `[lo, hi]` per coordinate (±∞ for none).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Bounds of θ (NQ).
    #[serde(deserialize_with = "bound_list")]
    pub theta: Vec<Bound>,
    /// Bounds of θ̇ (NQ); `None` for unbounded.
    #[serde(default, deserialize_with = "optional_bound_list")]
    pub theta_dot: Option<Vec<Bound>>,
    /// Bounds of u (NQ).
    #[serde(deserialize_with = "bound_list")]
    pub u: Vec<Bound>,
    /// Bounds of the control v = u̇ (NQ).
    #[serde(deserialize_with = "bound_list")]
    pub v: Vec<Bound>,
    /// Bounds of the final time T (s), `0 < lo ≤ hi < ∞`.
    #[serde(default = "default_time", deserialize_with = "bound")]
    pub time: Bound,
}

/// The multiple-shooting transcription (docs/problems.md).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Transcription {
    /// Number N of piecewise-constant control pieces (≥ 1).
    pub pieces: usize,
    /// The integrator inside each piece.
    pub integrator: Integrator,
    /// Integrator steps per piece (≥ 1).
    pub steps_per_piece: usize,
    /// Where the path constraints (the pieces `c(s) ≤ 0`, the state bounds)
    /// are imposed.
    pub path_constraints: PathConstraints,
    /// Initial guess of T (s); `None` for 1 s clamped into `bounds.time`.
    pub initial_time: Option<f64>,
    /// The initial times (s) of a multi-start (`vitrum nominal` solves from
    /// each and keeps the best, [`crate::ocp::solve_multistart`]); `None`
    /// for the one start `initial_time`.
    pub starts: Option<Vec<f64>>,
}

impl Default for Transcription {
    /// The paper's: N = 10 pieces of 10 RK4 steps, constraints at the nodes.
    fn default() -> Self {
        Self {
            pieces: 10,
            integrator: Integrator::Rk4,
            steps_per_piece: 10,
            path_constraints: PathConstraints::Nodes,
            initial_time: None,
            starts: None,
        }
    }
}

/// An explicit Runge–Kutta integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// The classical 4th-order method.
    #[default]
    Rk4,
}

/// A scenario that cannot be read, parsed or applied to its model.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read the scenario file `{}`: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The text is not TOML, or does not fit the scenario format (unknown or
    /// missing key, wrong type).
    #[error("{0}")]
    Parse(Box<Diagnostic>),
    /// The scenario does not fit its model: wrong lengths, empty bounds,
    /// unknown parameters, boundary states outside their bounds or violating
    /// a constraint. Every problem found is listed.
    #[error("{}", render_all(.0))]
    Invalid(Vec<Diagnostic>),
}

impl ScenarioError {
    /// The problems with their places (empty for [`ScenarioError::Read`]).
    pub fn diagnostics(&self) -> &[Diagnostic] {
        match self {
            ScenarioError::Read { .. } => &[],
            ScenarioError::Parse(d) => std::slice::from_ref(d),
            ScenarioError::Invalid(ds) => ds,
        }
    }
}

fn render_all(diagnostics: &[Diagnostic]) -> String {
    let parts: Vec<String> = diagnostics.iter().map(Diagnostic::to_string).collect();
    parts.join("\n")
}

/// One problem in a scenario, at a place in its file.
///
/// Displayed as `path:line:col: error: field: message`, then the line and a
/// caret under the offending text (without a final newline); without a
/// known place, as `path: error: field: message`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// The file, as given for messages.
    pub path: String,
    /// The offending key path (`bounds.theta[1]`); empty for the whole file.
    pub field: String,
    /// What is wrong, as a sentence.
    pub message: String,
    /// 1-based line and column (in characters) of the offending text.
    pub location: Option<(usize, usize)>,
    /// The offending line and the caret's width.
    snippet: Option<(String, usize)>,
}

impl Diagnostic {
    fn new(
        origin: Option<&Origin>,
        field: String,
        message: String,
        span: Option<Range<usize>>,
    ) -> Self {
        let path = origin.map_or_else(|| "<scenario>".to_owned(), |o| o.path.clone());
        let place = origin.zip(span).map(|(o, span)| place(&o.text, span));
        Self {
            path,
            field,
            message,
            location: place.as_ref().map(|p| (p.0, p.1)),
            snippet: place.map(|p| (p.2, p.3)),
        }
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path)?;
        if let Some((line, column)) = self.location {
            write!(f, ":{line}:{column}")?;
        }
        write!(f, ": error: ")?;
        if !self.field.is_empty() {
            write!(f, "{}: ", self.field)?;
        }
        write!(f, "{}", self.message)?;
        if let (Some((line, column)), Some((text, width))) = (self.location, &self.snippet) {
            let gutter = line.to_string().len();
            let indent: String = text
                .chars()
                .take(column - 1)
                .map(|c| if c == '\t' { '\t' } else { ' ' })
                .collect();
            write!(f, "\n{:gutter$} |", "")?;
            write!(f, "\n{line} | {text}")?;
            write!(f, "\n{:gutter$} | {indent}{}", "", "^".repeat(*width))?;
        }
        Ok(())
    }
}

/// `(line, column, line text, caret width)` of a byte span of `text`.
fn place(text: &str, span: Range<usize>) -> (usize, usize, String, usize) {
    let start = floor_char_boundary(text, span.start.min(text.len()));
    let end = floor_char_boundary(text, span.end.clamp(start, text.len()));
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    let line = text[..start].matches('\n').count() + 1;
    let column = text[line_start..start].chars().count() + 1;
    let width = text[start..end.min(line_end)].chars().count().max(1);
    (
        line,
        column,
        text[line_start..line_end].trim_end_matches('\r').to_owned(),
        width,
    )
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Where a scenario came from (kept to place the errors of `resolve`).
#[derive(Clone)]
struct Origin {
    path: String,
    text: String,
}

impl fmt::Debug for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Origin")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

impl Scenario {
    /// Parses a scenario; `path` is only used in error messages.
    pub fn from_toml_str(text: &str, path: &str) -> Result<Scenario, ScenarioError> {
        let origin = Origin {
            path: path.to_owned(),
            text: text.to_owned(),
        };
        match toml::from_str::<Scenario>(text) {
            Ok(mut scenario) => {
                scenario.origin = Some(origin);
                Ok(scenario)
            }
            Err(e) => Err(ScenarioError::Parse(Box::new(parse_diagnostic(
                &e, &origin,
            )))),
        }
    }

    /// Reads and parses a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
            path: path.to_owned(),
            source,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The path given when the scenario was parsed.
    pub fn source_path(&self) -> Option<&str> {
        self.origin.as_ref().map(|o| o.path.as_str())
    }

    /// Applies the scenario to `model` and checks it, giving the nominal OCP.
    ///
    /// Sets the `[parameters]` overrides on the model's current parameters,
    /// resolves `"gravity-holding"` torques as `u = −h(θ, 0)` (w = 0), and
    /// checks that every vector has NQ entries, every bound is non-empty, the
    /// time bounds are positive and finite, `pieces` and `steps_per_piece`
    /// are ≥ 1, `initial_time` and every entry of a non-empty `starts` lie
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
struct Errors<'a> {
    origin: Option<&'a Origin>,
    table: Option<DeTable<'a>>,
    found: Vec<Diagnostic>,
}

impl<'a> Errors<'a> {
    fn new(origin: Option<&'a Origin>) -> Self {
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
    fn at_value(&mut self, field: String, message: String) {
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

    fn finish(&mut self) -> Result<(), ScenarioError> {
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

/// A `toml` error as a diagnostic, with the key path of the place it points at.
fn parse_diagnostic(e: &toml::de::Error, origin: &Origin) -> Diagnostic {
    let table = DeTable::parse(&origin.text).ok();
    match e.span() {
        // A missing top-level key is reported at 0..0: no line to show.
        Some(span) if span != (0..0) => {
            let mut field = String::new();
            if let Some(t) = &table {
                path_at(t.get_ref(), span.start, &mut field);
            }
            Diagnostic::new(Some(origin), field, e.message().to_owned(), Some(span))
        }
        _ => Diagnostic::new(Some(origin), String::new(), e.message().to_owned(), None),
    }
}

fn contains(span: Range<usize>, offset: usize) -> bool {
    span.contains(&offset) || span.start == offset
}

fn push_key(path: &mut String, key: &str) {
    if !path.is_empty() {
        path.push('.');
    }
    path.push_str(key);
}

/// Extends `path` by the keys and indices leading to the innermost entry of
/// `table` at byte `offset`; whether one was found.
fn path_at(table: &DeTable<'_>, offset: usize, path: &mut String) -> bool {
    for (key, value) in table {
        let len = path.len();
        push_key(path, key.get_ref());
        // Children first: a `[table]`'s span is its header, its keys follow.
        if value_path_at(value.get_ref(), offset, path)
            || contains(key.span(), offset)
            || contains(value.span(), offset)
        {
            return true;
        }
        path.truncate(len);
    }
    false
}

fn value_path_at(value: &DeValue<'_>, offset: usize, path: &mut String) -> bool {
    match value {
        DeValue::Table(t) => path_at(t, offset, path),
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                let len = path.len();
                path.push_str(&format!("[{i}]"));
                if value_path_at(item.get_ref(), offset, path) || contains(item.span(), offset) {
                    return true;
                }
                path.truncate(len);
            }
            false
        }
        _ => false,
    }
}

/// The span of the value (or, with `key`, the key) at a key path such as
/// `bounds.theta[1]`, or of its nearest parent written in the file.
fn span_of(table: &DeTable<'_>, field: &str, key: bool) -> Option<Range<usize>> {
    let mut found = None;
    let mut table = table;
    for part in field.split('.') {
        let (name, indices) = part.split_once('[').unwrap_or((part, ""));
        let Some((k, v)) = table.get_key_value(name) else {
            return found;
        };
        found = Some(if key && indices.is_empty() {
            k.span()
        } else {
            v.span()
        });
        let mut value = v.get_ref();
        for index in indices.split('[').filter(|s| !s.is_empty()) {
            let Ok(i) = index.trim_end_matches(']').parse::<usize>() else {
                return found;
            };
            let Some(item) = value.as_array().and_then(|items| items.get(i)) else {
                return found;
            };
            found = Some(item.span());
            value = item.get_ref();
        }
        match value.as_table() {
            Some(t) => table = t,
            None => return found,
        }
    }
    found
}

// ---- serde helpers -------------------------------------------------------

impl<'de> Deserialize<'de> for Torque {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Torque;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("\"gravity-holding\" or a list of numbers and \"free\"")
            }
            fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<Torque, E> {
                match s {
                    "gravity-holding" => Ok(Torque::GravityHolding),
                    _ => Err(E::invalid_value(serde::de::Unexpected::Str(s), &self)),
                }
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<Torque, A::Error> {
                let mut u = Vec::new();
                while let Some(Entry(x)) = seq.next_element()? {
                    u.push(x);
                }
                Ok(Torque::Values(u))
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// A state entry: a number, or `"free"`.
struct Entry(Option<f64>);

impl<'de> Deserialize<'de> for Entry {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = Entry;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number or \"free\"")
            }
            fn visit_f64<E: serde::de::Error>(self, x: f64) -> Result<Entry, E> {
                Ok(Entry(Some(x)))
            }
            fn visit_i64<E: serde::de::Error>(self, x: i64) -> Result<Entry, E> {
                Ok(Entry(Some(x as f64)))
            }
            fn visit_u64<E: serde::de::Error>(self, x: u64) -> Result<Entry, E> {
                Ok(Entry(Some(x as f64)))
            }
            fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<Entry, E> {
                match s {
                    "free" => Ok(Entry(None)),
                    _ => Err(E::invalid_value(serde::de::Unexpected::Str(s), &self)),
                }
            }
        }
        d.deserialize_any(Visitor)
    }
}

fn entries<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Option<f64>>, D::Error> {
    Ok(Vec::<Entry>::deserialize(d)?
        .into_iter()
        .map(|Entry(x)| x)
        .collect())
}

fn optional_entries<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<Option<f64>>>, D::Error> {
    entries(d).map(Some)
}

fn to_bound<E: serde::de::Error>(pair: &[f64]) -> Result<Bound, E> {
    match *pair {
        [lo, hi] => Ok((lo, hi)),
        _ => Err(E::custom(format!(
            "a bound is [lo, hi], got {} numbers",
            pair.len()
        ))),
    }
}

fn bound<'de, D: Deserializer<'de>>(d: D) -> Result<Bound, D::Error> {
    to_bound(&Vec::<f64>::deserialize(d)?)
}

fn bound_list<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Bound>, D::Error> {
    let pairs = Vec::<Vec<f64>>::deserialize(d)?;
    let mut bounds = Vec::with_capacity(pairs.len());
    for (i, pair) in pairs.iter().enumerate() {
        match **pair {
            [lo, hi] => bounds.push((lo, hi)),
            _ => {
                let n = pair.len();
                return Err(serde::de::Error::custom(format!(
                    "bound [{i}] has {n} numbers; a bound is [lo, hi]"
                )));
            }
        }
    }
    Ok(bounds)
}

fn optional_bound_list<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<Bound>>, D::Error> {
    bound_list(d).map(Some)
}

fn default_time() -> Bound {
    (0.05, 10.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
model = "two-link"

[initial]
theta = [0.0, 0.0]
u = "gravity-holding"

[target]
theta = [1.0, 0.0]
theta_dot = [0, "free"]
u = [0.0, 1.5]

[bounds]
theta = [[-3.0, 3.0], [-3.0, 3.0]]
u = [[-10.0, 10.0], [-10.0, 10.0]]
v = [[-20.0, 20.0], [-20.0, 20.0]]
"#;

    fn parse_err(text: &str) -> Diagnostic {
        match Scenario::from_toml_str(text, "s.toml") {
            Err(ScenarioError::Parse(d)) => *d,
            other => panic!("expected a parse error, got {other:?}"),
        }
    }

    #[test]
    fn minimal_scenario_takes_the_defaults() {
        let s = Scenario::from_toml_str(MINIMAL, "s.toml").unwrap();
        assert_eq!(s.model, "two-link");
        assert_eq!(s.initial.u, Torque::GravityHolding);
        assert_eq!(s.initial.theta_dot, None);
        assert_eq!(s.target.u, Torque::Values(vec![Some(0.0), Some(1.5)]));
        assert_eq!(s.target.theta_dot, Some(vec![Some(0.0), None]));
        assert_eq!(s.bounds.theta_dot, None);
        assert_eq!(s.bounds.time, (0.05, 10.0));
        assert_eq!(s.transcription, Transcription::default());
        assert!(s.parameters.is_empty());
        assert_eq!(s.source_path(), Some("s.toml"));
    }

    #[test]
    fn unknown_key_is_placed_with_line_and_column() {
        let d = parse_err(&MINIMAL.replace("v = [[", "vv = [["));
        assert_eq!(d.location, Some((16, 1)));
        assert_eq!(d.field, "bounds.vv");
        let text = d.to_string();
        assert!(
            text.starts_with("s.toml:16:1: error: bounds.vv: unknown field `vv`"),
            "{text}"
        );
        assert!(
            text.ends_with("16 | vv = [[-20.0, 20.0], [-20.0, 20.0]]\n   | ^^"),
            "{text}"
        );
    }

    #[test]
    fn unknown_section_is_an_error() {
        let d = parse_err(&format!("{MINIMAL}\n[mpc]\nhorizon = 10\n"));
        assert_eq!(d.field, "mpc");
        assert!(d.message.starts_with("unknown field `mpc`"), "{d}");
    }

    #[test]
    fn missing_keys_name_their_table() {
        let d = parse_err(&MINIMAL.replace("v = [[-20.0, 20.0], [-20.0, 20.0]]\n", ""));
        assert_eq!(
            (d.field.as_str(), d.message.as_str()),
            ("bounds", "missing field `v`")
        );
        let d = parse_err(&MINIMAL.replace("model = \"two-link\"\n", ""));
        assert_eq!((d.field.as_str(), d.location), ("", None));
        assert_eq!(d.to_string(), "s.toml: error: missing field `model`");
    }

    #[test]
    fn malformed_bounds_and_torques_are_errors() {
        let d = parse_err(&MINIMAL.replace("[-3.0, 3.0]]\nu", "[-3.0, 3.0, 1.0]]\nu"));
        assert_eq!(d.field, "bounds.theta");
        assert_eq!(d.message, "bound [1] has 3 numbers; a bound is [lo, hi]");
        let d = parse_err(&format!("{MINIMAL}time = [1.0]\n"));
        assert_eq!(d.field, "bounds.time");
        let d = parse_err(&MINIMAL.replace("\"gravity-holding\"", "\"gravity\""));
        assert_eq!(d.field, "initial.u");
        assert!(
            d.message
                .contains("expected \"gravity-holding\" or a list of numbers and \"free\""),
            "{d}"
        );
        let d = parse_err(&MINIMAL.replace("[0, \"free\"]", "[0, \"fre\"]"));
        assert_eq!(d.field, "target.theta_dot[1]");
        assert_eq!(
            d.message,
            "invalid value: string \"fre\", expected a number or \"free\""
        );
        let d = parse_err(&format!("{MINIMAL}[transcription]\nintegrator = \"rk5\"\n"));
        assert_eq!(d.field, "transcription.integrator");
        let d = parse_err(&format!(
            "{MINIMAL}[transcription]\npath_constraints = \"everywhere\"\n"
        ));
        assert!(
            d.message
                .contains("expected one of `nodes`, `steps`, `off`"),
            "{d}"
        );
    }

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
    fn toml_syntax_errors_are_placed() {
        let d = parse_err(&MINIMAL.replace("theta = [1.0, 0.0]", "theta = [1.0, 0.0"));
        assert!(d.location.is_some(), "{d}");
        assert!(d.to_string().starts_with("s.toml:"), "{d}");
    }

    #[test]
    fn key_paths_locate_values_keys_and_parents() {
        let text = "[bounds]\ntheta = [[1.0, 2.0], [3.0, 4.0]]\n[parameters]\ntau = 1.0\n";
        let table = DeTable::parse(text).unwrap().into_inner();
        let at = |field, key| span_of(&table, field, key).map(|s| &text[s]);
        assert_eq!(at("bounds.theta[1]", false), Some("[3.0, 4.0]"));
        assert_eq!(at("bounds.theta", false), Some("[[1.0, 2.0], [3.0, 4.0]]"));
        assert_eq!(
            at("bounds.theta[7]", false),
            Some("[[1.0, 2.0], [3.0, 4.0]]")
        );
        assert_eq!(at("bounds.time", false), Some("[bounds]"));
        assert_eq!(at("robust.epsilon", false), None);
        assert_eq!(at("parameters.tau", true), Some("tau"));
        assert_eq!(at("bounds", false), Some("[bounds]"));
        let mut path = String::new();
        assert!(path_at(&table, text.find("3.0").unwrap(), &mut path));
        assert_eq!(path, "bounds.theta[1][0]");
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(num(31638.123456), "31638.1");
        assert_eq!(num(-4.699014525), "-4.69901");
        assert_eq!(num(1.5e-12), "1.5e-12");
        assert_eq!(num(0.0), "0");
    }
}
