//! The `[robust]` table of a scenario: the disturbance set, the terminal
//! ellipsoid and the choices of the robust scheme (docs/robust.md).
//!
//! ```toml
//! [robust]
//! disturbance = [0.0025, 0.0025, 0.0025]  # Q_w: its diagonal, or NW rows
//! terminal = [0.1, 0.1, 0.1, 4, 4, 4, 4, 4, 4]  # Q_T: diagonal or NS rows
//! epsilon = 1e-6        # Q(0) = ε I
//! bounder = "optimised" # or "interval" (certified), "paper"
//! ```

use super::validate::Errors;
use super::{Scenario, ScenarioError};
use crate::Model;
use crate::ocp::check;
use crate::ocp::{Bound, OcpSpec};
use crate::sqp::SqpSettings;
use crate::tube::bounder::{Bounder, OptimisedSettings};
use crate::tube::lqr::LqrWeights;
use crate::tube::zero_order::ZeroOrderSettings;
use serde::Deserialize;

/// A symmetric matrix as written: its diagonal, or its rows.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Matrix {
    /// A diagonal matrix.
    Diagonal(Vec<f64>),
    /// Every row.
    Rows(Vec<Vec<f64>>),
}

/// Which bounder gives Ω (see [`Bounder`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BounderName {
    /// Maximised remainders times a margin (not certified).
    #[default]
    Optimised,
    /// Interval Hessians over the tube's box (certified).
    Interval,
    /// The paper's recipe, for comparison.
    Paper,
}

/// The `[robust]` table.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustTable {
    /// `Q_w` (NW × NW).
    pub disturbance: Matrix,
    /// `Q_T` (NS × NS): the tube must end inside `E(s_T, Q_T)`.
    pub terminal: Matrix,
    /// `Q(0) = ε I`.
    #[serde(default = "default_epsilon")]
    pub epsilon: f64,
    /// The bounder.
    #[serde(default)]
    pub bounder: BounderName,
    /// β: Ω is computed on tubes inflated to `(1 + β) Q`.
    #[serde(default = "default_inflation")]
    pub inflation: f64,
    /// RK4 steps of the tube per integrator step of the OCP.
    #[serde(default = "default_substeps")]
    pub substeps: usize,
    /// The trace rule's weights (NS; default all 1).
    #[serde(default)]
    pub trace_weights: Option<Vec<f64>>,
    /// Bounds of λ.
    #[serde(
        default = "default_rate_bound",
        deserialize_with = "super::visitors::bound"
    )]
    pub lambda: Bound,
    /// Bounds of κ.
    #[serde(
        default = "default_rate_bound",
        deserialize_with = "super::visitors::bound"
    )]
    pub kappa: Bound,
    /// LQR state weights W (NS), also the terminal weights W_T.
    pub lqr_state: Vec<f64>,
    /// LQR input weights (NQ).
    pub lqr_input: Vec<f64>,
    /// The first nominal solve's input bounds, as a fraction of k_L.
    #[serde(default = "default_input_fraction")]
    pub input_fraction: f64,
    /// The OCP's backoffs are the tube's times `1 + margin`.
    #[serde(default = "default_margin")]
    pub margin: f64,
    /// The zero-order scheme stops once T moves by at most this fraction.
    #[serde(default = "default_time_tolerance")]
    pub time_tolerance: f64,
    /// Iterations of the zero-order scheme.
    #[serde(default = "default_iterations")]
    pub max_iterations: usize,
}

fn default_epsilon() -> f64 {
    1e-6
}
fn default_inflation() -> f64 {
    0.1
}
fn default_substeps() -> usize {
    1
}
fn default_rate_bound() -> Bound {
    (1e-3, 30.0)
}
fn default_input_fraction() -> f64 {
    0.5
}
fn default_margin() -> f64 {
    0.02
}
fn default_time_tolerance() -> f64 {
    0.01
}
fn default_iterations() -> usize {
    12
}

impl Scenario {
    /// The nominal OCP and the robust scheme's settings: [`Scenario::resolve`]
    /// and the `[robust]` table, checked — sizes, finite values, Q_w and
    /// Q_T symmetric positive definite, ε > 0, β ≥ 0, rate bounds
    /// `0 < lo ≤ hi < ∞`, positive weights, the fraction in (0, 1].
    pub fn resolve_robust<M: Model>(
        &self,
        model: &mut M,
    ) -> Result<(OcpSpec, ZeroOrderSettings), ScenarioError> {
        let spec = self.resolve(model)?;
        let mut errors = Errors::new(self.origin.as_ref());
        let Some(r) = &self.robust else {
            errors.at_value(
                "robust".into(),
                "the scenario has no [robust] table (Q_w, Q_T, …; see docs/robust.md)".into(),
            );
            return Err(errors.finish().unwrap_err());
        };
        let (ns, nw) = (model.ns(), model.nw());
        let disturbance = errors.matrix("robust.disturbance", &r.disturbance, nw);
        let terminal = errors.matrix("robust.terminal", &r.terminal, ns);
        let epsilon = |e: f64| e > 0.0 && e.is_finite();
        check::needs(
            &mut errors,
            "robust.epsilon",
            r.epsilon,
            epsilon,
            "0 < ε < inf",
        );
        errors.finish()?;
        let bounder = match r.bounder {
            BounderName::Optimised => Bounder::Optimised(OptimisedSettings::default()),
            BounderName::Interval => Bounder::interval(0),
            BounderName::Paper => Bounder::Paper,
        };
        let initial_shape = (0..ns * ns)
            .map(|k| if k % (ns + 1) == 0 { r.epsilon } else { 0.0 })
            .collect();
        let trace_weights = r.trace_weights.clone().unwrap_or_else(|| vec![1.0; ns]);
        let settings = ZeroOrderSettings {
            bounder,
            disturbance,
            initial_shape,
            terminal,
            inflation: r.inflation,
            substeps: r.substeps,
            trace_weights,
            lambda: r.lambda,
            kappa: r.kappa,
            lqr: LqrWeights {
                state: r.lqr_state.clone(),
                input: r.lqr_input.clone(),
                terminal: r.lqr_state.clone(),
            },
            input_fraction: r.input_fraction,
            margin: r.margin,
            time_tolerance: r.time_tolerance,
            max_iterations: r.max_iterations,
            sqp: SqpSettings::default(),
        };
        // The settings' checks, placed at the table's keys; Q(0) = εI is
        // checked as ε above, the LQR's terminal weights are its state weights.
        settings.report(model, &mut errors, |field| match field {
            "initial_shape" | "lqr.terminal" => None,
            "lqr.state" => Some("robust.lqr_state".into()),
            "lqr.input" => Some("robust.lqr_input".into()),
            field => Some(format!("robust.{field}")),
        });
        errors.finish()?;
        Ok((spec, settings))
    }
}

impl Errors<'_> {
    /// An n × n matrix, row-major, given as its diagonal or its rows
    /// (empty if of neither shape).
    fn matrix(&mut self, field: &str, m: &Matrix, n: usize) -> Vec<f64> {
        let full: Vec<f64> = match m {
            Matrix::Diagonal(d) if d.len() == n => (0..n * n)
                .map(|k| if k % (n + 1) == 0 { d[k / n] } else { 0.0 })
                .collect(),
            Matrix::Rows(rows) if rows.len() == n && rows.iter().all(|r| r.len() == n) => {
                rows.concat()
            }
            _ => {
                self.at_value(
                    field.into(),
                    format!("needs {n} numbers (the diagonal) or {n} rows of {n}"),
                );
                return Vec::new();
            }
        };
        full
    }
}
