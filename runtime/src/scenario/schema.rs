//! The serde schema of a scenario file: the tables and their keys as
//! written, before they are checked against a model.

use super::Origin;
use super::RobustTable;
use super::visitors::{bound, bound_list, entries, optional_bound_list, optional_entries};
use crate::ocp::{Bound, OcpSpec, PathConstraints};
use serde::Deserialize;
use std::collections::BTreeMap;

/// A scenario as written in its file (not yet checked against a model).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The CLI name of a built-in model (e.g. `youbot-glass`); may be left
    /// out when the model comes from elsewhere (a spec file read at run
    /// time, a model the caller passes to [`Scenario::resolve`]).
    #[serde(default)]
    pub model: Option<String>,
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
    /// The closed loop's settings.
    #[serde(default)]
    pub mpc: MpcTable,
    /// The file and its text, to place errors found by [`Scenario::resolve`].
    #[serde(skip)]
    pub(super) origin: Option<Origin>,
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
    /// Number N of control intervals, v constant on each (≥ 1); the key
    /// `pieces`, its old name, is accepted too.
    #[serde(alias = "pieces")]
    pub intervals: usize,
    /// The integrator inside each interval.
    pub integrator: Integrator,
    /// Integrator steps per interval (≥ 1); the key `steps_per_piece`, its
    /// old name, is accepted too.
    #[serde(alias = "steps_per_piece")]
    pub steps_per_interval: usize,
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

/// The `[mpc]` table: how the MPCs of `vitrum simulate`, `mpc` and `paper`
/// re-plan.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MpcTable {
    /// Re-plan at the start of every this many intervals of the current plan
    /// (≥ 1): the re-planning period is this many times its T/N.
    pub replan_every: usize,
    /// The penalty ρ of the nominal MPC's soft rows
    /// ([`NominalMpc::soft_penalty`](crate::closed_loop::NominalMpc::soft_penalty));
    /// 0 for hard rows.
    pub soft_penalty: f64,
}

impl Default for MpcTable {
    /// Re-plan at every interval, as the paper's MPC, with soft rows.
    fn default() -> Self {
        MpcTable {
            replan_every: 1,
            soft_penalty: crate::closed_loop::SOFT_PENALTY,
        }
    }
}

impl Default for Transcription {
    /// The paper's: N = 10 intervals of 10 RK4 steps, constraints at the
    /// nodes.
    fn default() -> Self {
        Self {
            intervals: OcpSpec::DEFAULT_INTERVALS,
            integrator: Integrator::Rk4,
            steps_per_interval: OcpSpec::DEFAULT_STEPS_PER_INTERVAL,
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

/// The renamed keys, as key paths `(name, old name)` in one table: the old
/// name is a serde alias of the new one (the `#[serde(alias)]`s above), and
/// errors are placed at whichever name the file writes.
pub(super) const RENAMED_KEYS: [(&str, &str); 2] = [
    ("transcription.intervals", "transcription.pieces"),
    (
        "transcription.steps_per_interval",
        "transcription.steps_per_piece",
    ),
];

fn default_time() -> Bound {
    OcpSpec::DEFAULT_TIME
}
