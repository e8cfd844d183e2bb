//! The nominal time-optimal OCP (7), as the solver sees it.
//!
//! `min T` over `s(·), v(·), T` subject to `ṡ = f(s, 0) + G v`, `s(0) = s₀`,
//! `s(T) = s_T`, bounds on θ, u, v and T, and the model's smooth constraint
//! pieces `c(s) ≤ 0`.

/// Where the path constraints `c(s) ≤ 0` are imposed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum PathConstraints {
    /// At the shooting nodes (the usual choice; the solution may exceed the
    /// bound between nodes, which is reported).
    #[default]
    Nodes,
    /// At the nodes and after every integrator step inside each piece.
    Steps,
    /// Not imposed.
    Off,
}

/// A closed interval `[lo, hi]`.
pub type Bound = (f64, f64);

/// A fully resolved nominal OCP for a model with `NQ` coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct OcpSpec {
    /// Initial state s₀ = (θ, θ̇, u) (NS entries); `None` leaves a component
    /// free within its bounds.
    pub initial: Vec<Option<f64>>,
    /// Final state s_T (NS entries; `None`: free).
    pub target: Vec<Option<f64>>,
    /// Bounds of each θᵢ (NQ).
    pub theta: Vec<Bound>,
    /// Bounds of each θ̇ᵢ (NQ; `(-inf, inf)` for none).
    pub theta_dot: Vec<Bound>,
    /// Bounds of each uᵢ (NQ).
    pub u: Vec<Bound>,
    /// Bounds of each vᵢ = u̇ᵢ (NQ).
    pub v: Vec<Bound>,
    /// Bounds of the final time T (s).
    pub time: Bound,
    /// Number N of piecewise-constant control pieces.
    pub pieces: usize,
    /// RK4 steps per piece.
    pub steps_per_piece: usize,
    /// Where `c(s) ≤ 0` is imposed.
    pub path_constraints: PathConstraints,
    /// Initial guess of T (s).
    pub initial_time: f64,
}
