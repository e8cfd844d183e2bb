//! The lowered model: every quantity of a spec as expressions in one graph.
//!
//! Mechanics: state `s = (θ, θ̇, u)`, disturbance w,
//! `f(s, w) = (θ̇ [+ w], Γ⁻¹(h + u [+ w]), 0)`. Explicit dynamics: state
//! `s = (x, u)`, `f(s, w) = (der(x), der(u))` as written, `der(u) = 0` unless
//! given. Either way the runtime adds its control v to the rows of u
//! (`ṡ = f(s, w) + G v`, `G = [0; I]`).

use crate::graph::{Graph, Id};
use crate::payload::Loads;

/// Where the disturbance enters the dynamics.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum DisturbanceTarget {
    /// `θ' = θ̇ + w`.
    Velocity,
    /// `Γ θ̈ = h + u + w`.
    Torque,
    /// Explicit dynamics: w enters where the equations use it.
    Equations,
}

/// How a model's equations were given.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Dynamics {
    /// Derived from bodies (Euler–Lagrange): `s = (θ, θ̇, u)`.
    Mechanical,
    /// Written as `der(…)` items: `s = (x, u)`; Γ, h and the energies are
    /// zero, there are no points or payloads.
    Explicit,
}

/// A named parameter with its default value.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// Its name in the spec (and the `Params` field name).
    pub name: String,
    /// The spec's value.
    pub default: f64,
}

/// A payload's loads (θ̈ already replaced by the dynamics).
#[derive(Clone, Debug)]
pub struct PayloadLoads {
    /// The payload's name in the spec.
    pub name: String,
    /// F and M at the clamp, world frame, by exact integration.
    pub loads: Loads,
    /// The integrands of F and M at a symbolic body point (for quadrature checks).
    pub integrands: Loads,
    /// `[lower, upper]` of each body coordinate (expressions of parameters).
    pub extent: [[Id; 2]; 3],
}

/// One smooth constraint piece `value(s, w) ≤ 0`.
#[derive(Clone, Debug)]
pub struct Piece {
    /// `name` for a smooth constraint, `name[+-]` etc. for a lowered abs-sum.
    pub name: String,
    /// `lhs − rhs` with one sign choice per abs term.
    pub value: Id,
    /// The index, among its constraint's pieces, of an earlier piece whose
    /// negation this one is up to a constant (the signs of every abs term
    /// flipped, the smooth part free of states): both then have the same
    /// linearisation remainder, negated.
    pub negation: Option<usize>,
}

/// A constraint `measure ≤ bound` and its smooth pieces.
#[derive(Clone, Debug)]
pub struct Constraint {
    /// The constraint's name.
    pub name: String,
    /// The constrained quantity as written (may contain `abs`).
    pub measure: Id,
    /// The bound (parameters only).
    pub bound: Id,
    /// The smooth pieces, all `≤ 0` iff `measure ≤ bound`.
    pub pieces: Vec<Piece>,
}

/// A named declaration of several symbols (`theta[3]`).
#[derive(Clone, Debug, PartialEq)]
pub struct ArrayName {
    /// The declared name.
    pub name: String,
    /// How many.
    pub len: usize,
}

/// Everything a spec defines, lowered to expression graphs (the runtime's
/// `vitrum::Model` is the trait the generated code implements).
#[derive(Clone, Debug)]
pub struct SymbolicModel {
    /// The model's name (the generated type).
    pub name: String,
    /// The graph holding every expression below.
    pub graph: Graph,
    /// How the equations were given.
    pub dynamics: Dynamics,
    /// Coordinates θ, or the states x of explicit dynamics.
    pub coordinates: ArrayName,
    /// Inputs u (one generalised force per coordinate; explicit dynamics:
    /// any number of rate-controlled states).
    pub inputs: ArrayName,
    /// Disturbance w and where it enters (`None`: no disturbance).
    pub disturbance: Option<(ArrayName, DisturbanceTarget)>,
    /// Parameters, in declaration order.
    pub params: Vec<Parameter>,
    /// Mass matrix Γ (NQ×NQ, row-major).
    pub gamma: Vec<Id>,
    /// Bias h.
    pub bias: Vec<Id>,
    /// `f(s, w)` (NS entries).
    pub f: Vec<Id>,
    /// Kinetic and potential energy.
    pub energy: [Id; 2],
    /// World positions (3 each) of every body's centre of gravity, in
    /// declaration order (payloads at their centroid), then of every box
    /// payload's eight corners: what a drawing of the model needs.
    pub points: Vec<Id>,
    /// Payload loads.
    pub payloads: Vec<PayloadLoads>,
    /// Constraints.
    pub constraints: Vec<Constraint>,
}

impl SymbolicModel {
    /// Number of inputs (the runtime's controls v), NQ: one per coordinate
    /// of a mechanism.
    pub fn nq(&self) -> usize {
        self.inputs.len
    }
    /// Number of velocities in the state: n for a mechanism (θ̇), none for
    /// explicit dynamics.
    pub fn velocities(&self) -> usize {
        match self.dynamics {
            Dynamics::Mechanical => self.coordinates.len,
            Dynamics::Explicit => 0,
        }
    }
    /// State dimension: `n + n + NQ` (θ, θ̇, u) or `NX + NQ` (x, u).
    pub fn ns(&self) -> usize {
        self.coordinates.len + self.velocities() + self.inputs.len
    }
    /// Disturbance dimension.
    pub fn nw(&self) -> usize {
        self.disturbance.as_ref().map_or(0, |(d, _)| d.len)
    }
    /// All smooth constraint pieces, in order.
    pub fn pieces(&self) -> impl Iterator<Item = &Piece> {
        self.constraints.iter().flat_map(|c| &c.pieces)
    }
}
